// The web pages in a real browser: Debian's chromium, headless, driven by playwright-core,
// against a real server with a simulated fleet of real agents.
//   node tests/js/browser_test.mjs BUILD_DIR
// Checks: the signage shows the train's cars in order, changes when a new estimate arrives,
// turns visibly stale when the feed stops, fits 1920x1080 and 1080x1920 without scrollbars,
// each card's lines centred (landscape) or at one left edge (portrait); the dashboard lists the
// fleet, sorts, keeps a phone's width (the table scrolls in its box), registers a car, and the
// car page draws its charts; an
// estimate the model explains poorly is flagged on both; no console errors anywhere. Screenshots go to BUILD_DIR/screenshots/ (look at them).
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import { Fleet, until } from "./fleet.mjs";

const build = path.resolve(process.argv[2] || "build");
const shots = path.join(build, "screenshots");
fs.mkdirSync(shots, { recursive: true });
const HEARTBEAT_S = 1;
const ORDER = ["car-103", "car-101", "car-104", "car-102"];

const fleet = new Fleet(build, "browser");
let browser;
let car201Token;  // car-201's device token, once the dashboard has issued and replaced it
const problems = [];
let failed = false;

function watch(page, name) {
  page.on("console", (m) => { if (m.type() === "error") problems.push(`${name}: console error: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`${name}: page error: ${e.message}`));
  page.on("requestfailed", (r) => { if (!r.url().includes("/api/v1/feed")) problems.push(`${name}: request failed: ${r.url()}`); });
}

async function step(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    console.log(`ok   ${name} (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
  } catch (e) {
    failed = true;
    console.log(`FAIL ${name}: ${e.stack || e}`);
  }
}

async function noScrollbars(page) {
  const d = await page.evaluate(() => ({ sw: document.documentElement.scrollWidth, cw: document.documentElement.clientWidth,
    sh: document.documentElement.scrollHeight, ch: document.documentElement.clientHeight }));
  assert.ok(d.sw <= d.cw && d.sh <= d.ch, `scrollable content: ${JSON.stringify(d)}`);
}

try {
  await fleet.startServer(["--public-feed", "--feed-heartbeat", String(HEARTBEAT_S)]);
  await fleet.addCars(ORDER);
  await fleet.admin("PUT", "/api/v1/trains/T1", { cars: ORDER });
  await fleet.admin("PUT", "/api/v1/lines/L1", { name: "Red line", trains: ["T1"] });
  browser = await chromium.launch({
    executablePath: "/usr/bin/chromium", headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-quic",
      "--no-first-run", "--disable-sync"],
  });
  const ctx = await browser.newContext({ ignoreHTTPSErrors: true, viewport: { width: 1920, height: 1080 } });
  const sign = await ctx.newPage();
  watch(sign, "signage");

  await step("signage shows the train's cars in order of travel, 'No data' before any estimate", async () => {
    await sign.goto(`${fleet.url}/signage?train=T1`);
    await sign.waitForSelector(".car", { timeout: 15000 });
    const cars = await sign.$$eval(".car", (els) => els.map((e) => e.dataset.car));
    assert.deepEqual(cars, ORDER);
    const words = await sign.$$eval(".car .word", (els) => els.map((e) => e.textContent));
    assert.deepEqual(words, ORDER.map(() => "No data"));
    assert.equal(await sign.$$eval(".car svg", (els) => els.length), 4, "an icon per car");
    assert.match(await sign.textContent("#updated"), /Live/);
  });

  fleet.startAgents(ORDER);
  let firstSeq = {};
  await step("signage changes when a new estimate arrives (word, icon and colour, never colour alone)", async () => {
    await until("a car with an estimate on the signage", async () =>
      (await sign.$$eval(".car", (els) => els.filter((e) => e.dataset.level !== "nodata").length)) > 0, 120000);
    firstSeq = Object.fromEntries(await sign.$$eval(".car", (els) => els.map((e) => [e.dataset.car, e.dataset.seq])));
    const c = await sign.$eval('.car:not([data-level="nodata"])', (e) => ({ word: e.querySelector(".word").textContent,
      icon: e.querySelector("svg").innerHTML.length, label: e.getAttribute("aria-label"), bg: getComputedStyle(e).backgroundColor }));
    assert.ok(["Seats", "Few seats", "Standing room", "Crowded", "Full"].includes(c.word), c.word);
    assert.ok(c.icon > 20 && c.label.includes(c.word), JSON.stringify(c));
    assert.match(await sign.textContent("#updated"), /Updated \d+ s ago/);
    // A later estimate (a new summary seq) replaces it live.
    await until("a newer estimate on the signage", async () => {
      const now = Object.fromEntries(await sign.$$eval(".car", (els) => els.map((e) => [e.dataset.car, e.dataset.seq])));
      return Object.keys(now).some((k) => now[k] && firstSeq[k] && now[k] !== firstSeq[k]);
    }, 120000);
    await noScrollbars(sign);
    // Each card's lines (car number, word) centred on the card, not only the block they make.
    const off = await sign.$$eval(".car", (els) => els.map((e) => {
      const card = e.getBoundingClientRect(), mid = card.left + card.width / 2;
      return [".num", ".word"].map((q) => {
        const r = document.createRange();
        r.selectNodeContents(e.querySelector(q));
        const b = r.getBoundingClientRect();
        return Math.round(Math.abs(b.left + b.width / 2 - mid));
      });
    }));
    assert.ok(off.flat().every((d) => d <= 3), `lines centred on their cards (px off centre): ${JSON.stringify(off)}`);
    await sign.screenshot({ path: path.join(shots, "signage-1920x1080.png") });
  });

  await step("signage portrait 1080x1920 and line selection (?line=L1&next=1)", async () => {
    // A context of its own, created portrait, rather than resizing a page of the landscape one:
    // the layout is then portrait from the first frame.
    const portrait = await browser.newContext({ ignoreHTTPSErrors: true, viewport: { width: 1080, height: 1920 } });
    try {
      const p = await portrait.newPage();
      watch(p, "signage-portrait");
      await p.goto(`${fleet.url}/signage?line=L1&next=1`);
      await p.waitForSelector(".car", { timeout: 15000 });
      assert.deepEqual(await p.$$eval(".car", (els) => els.map((e) => e.dataset.car)), ORDER);
      const layout = () => p.evaluate(() => ({ w: innerWidth, h: innerHeight, portrait: matchMedia("(orientation: portrait)").matches,
        tops: [...document.querySelectorAll(".car")].map((e) => Math.round(e.getBoundingClientRect().top)) }));
      const stacked = (l) => l.portrait && l.tops.every((t, i) => i === 0 || t > l.tops[i - 1]);
      let seen = await layout();
      if (!stacked(seen)) {
        console.log(`     portrait layout not there at first: ${JSON.stringify(seen)}`);
        await p.screenshot({ path: path.join(shots, "signage-1080x1920-first.png") });
        try {
          await until("the portrait layout", async () => stacked(seen = await layout()), 5000);
        } catch (e) { /* reported below with what was seen */ }
      }
      assert.ok(stacked(seen), `portrait stacks cars top to bottom: ${JSON.stringify(seen)}`);
      // Portrait: each card's number and word start at one left edge, beside the icon.
      const lefts = await p.$$eval(".car", (els) => els.map((e) => [".num", ".word"].map((q) => {
        const r = document.createRange();
        r.selectNodeContents(e.querySelector(q));
        return Math.round(r.getBoundingClientRect().left);
      })));
      assert.ok(lefts.every(([a, b]) => Math.abs(a - b) <= 1), `portrait lines left-aligned: ${JSON.stringify(lefts)}`);
      await noScrollbars(p);
      await p.screenshot({ path: path.join(shots, "signage-1080x1920.png") });
    } finally {
      await portrait.close();
    }
  });

  await step("signage turns visibly stale when the feed stops, and live again when it returns", async () => {
    fleet.server.kill("SIGSTOP");
    try {
      await until("the stale state", async () => (await sign.getAttribute("body", "class")) === "stale", 3 * HEARTBEAT_S * 1000 + 5000);
      assert.equal(await sign.isVisible("#banner"), true);
      assert.match(await sign.textContent("#updated"), /No live data/);
      assert.deepEqual(await sign.$$eval(".car .word", (els) => els.map((e) => e.textContent)), ORDER.map(() => "No live data"));
      const filter = await sign.$eval(".car", (e) => getComputedStyle(e).filter);
      assert.match(filter, /grayscale/);
      await sign.screenshot({ path: path.join(shots, "signage-stale.png") });
    } finally {
      fleet.server.kill("SIGCONT");
    }
    await until("live again", async () => (await sign.getAttribute("body", "class")) === "live", 30000);
  });

  const dash = await ctx.newPage();
  watch(dash, "dashboard");
  await step("dashboard lists the fleet live and sorts by a column", async () => {
    await dash.setViewportSize({ width: 1600, height: 1000 });
    await dash.goto(`${fleet.url}/?key=${fleet.adminKey}`);
    await dash.waitForSelector("#cars tbody tr", { timeout: 15000 });
    assert.equal(await dash.$$eval("#cars tbody tr", (r) => r.length), 4);
    await until("feed live on the dashboard", async () => (await dash.textContent("#feed-state")) === "Live", 15000);
    await dash.click('th[data-sort="position"]');
    assert.deepEqual(await dash.$$eval("#cars tbody tr", (r) => r.map((x) => x.dataset.car)), ORDER);
    await dash.click('th[data-sort="position"]');
    assert.deepEqual(await dash.$$eval("#cars tbody tr", (r) => r.map((x) => x.dataset.car)), [...ORDER].reverse());
    await until("an estimate in the table", async () => (await dash.$$eval("#cars tbody tr td:nth-child(4)", (t) => t.filter((x) => /^\d+ \(\d+–\d+\)$/.test(x.textContent)).length)) > 0, 60000);
    // The device cell names a clock that is off or not synchronised (web/device.js), and the cell
    // of each car agrees with what the API says of its device.
    const notes = await dash.evaluate(() => [deviceClockNote({ clock_offset_s: -12000, clock_synchronized: false }),
      deviceClockNote({ clock_offset_s: 300 }), deviceClockNote({ clock_offset_s: 0.2, clock_synchronized: false }),
      deviceClockNote({ clock_offset_s: -0.4, clock_synchronized: true }), deviceClockNote(null)]);
    assert.deepEqual(notes, ["clock 3.3 h behind", "clock 5 min ahead", "clock not synchronised", null, null]);
    // A token's expiry is named from two weeks before it (web/device.js).
    const tokens = await dash.evaluate(() => {
      const now = Date.parse("2027-03-01T12:00:00Z"), at = (days) => new Date(now + days * 86400000).toISOString();
      return [deviceTokenNote({ expires: at(-1) }, now), deviceTokenNote({ expires: at(0.1) }, now), deviceTokenNote({ expires: at(9.4) }, now),
        deviceTokenNote({ expires: at(15) }, now), deviceTokenNote({ expires: null }, now), deviceTokenNote(null, now)];
    });
    assert.deepEqual(tokens, ["token expired", "token expires in 2 h", "token expires in 9 d", null, null, null]);
    const cars = await fleet.admin("GET", "/api/v1/cars");
    for (const c of cars.cars.filter((x) => x.device && x.device.clock_synchronized != null)) {
      const text = await dash.textContent(`#cars tbody tr[data-car="${c.car_id}"] td:last-child`);
      assert.equal(/clock not synchronised/.test(text), c.device.clock_synchronized === false && Math.abs(c.device.clock_offset_s) < 60, `${c.car_id}: ${text}`);
    }
    // On a phone the table scrolls sideways in its own box; the page itself does not.
    await dash.setViewportSize({ width: 390, height: 844 });
    const phone = await dash.evaluate(() => ({ page: document.documentElement.scrollWidth, view: document.documentElement.clientWidth,
      table: document.querySelector("#cars").scrollWidth, box: document.querySelector(".table-wrap").clientWidth }));
    assert.ok(phone.page <= phone.view && phone.table > phone.box, `phone width: ${JSON.stringify(phone)}`);
    await dash.screenshot({ path: path.join(shots, "dashboard-390.png") });
    await dash.setViewportSize({ width: 1600, height: 1000 });
  });

  await step("dashboard admin: register a car and issue its token (shown once)", async () => {
    await dash.click("#admin summary");
    await dash.fill('#f-car input[name="car_id"]', "car-201");
    await dash.fill('#f-car input[name="label"]', "201");
    await dash.click("#f-car button");
    await dash.waitForSelector('#cars tbody tr[data-car="car-201"]', { timeout: 10000 });
    await dash.fill('#f-device input[name="car_id"]', "car-201");
    await dash.click("#f-device button");
    await until("the token", async () => /Token \(shown once/.test(await dash.textContent("#admin-out")), 10000);
    let token201 = (await dash.textContent("#admin-out")).split("\n")[1].trim();
    // The token replaced from the page: the same device, a new token, the old one still working.
    const dev201 = (await fleet.admin("GET", "/api/v1/cars/car-201")).device.device_id;
    await dash.fill('#f-token input[name="device_id"]', dev201);
    await dash.click("#f-token button");
    await until("the new token", async () => /^New token for device \S+ of car car-201 \(shown once/.test(await dash.textContent("#admin-out")), 10000);
    const replaced = (await dash.textContent("#admin-out")).split("\n")[1].trim();
    assert.notEqual(replaced, token201);
    assert.equal((await fleet.request("POST", "/api/v1/heartbeat", undefined, token201)).status, 200, "the old token within its grace");
    assert.equal((await fleet.request("POST", "/api/v1/heartbeat", undefined, replaced)).status, 200, "the new token");
    assert.equal((await fleet.admin("GET", "/api/v1/cars/car-201")).device.device_id, dev201);
    token201 = replaced;
    car201Token = replaced;
    await dash.fill('#f-train input[name="train_id"]', "T2");
    await dash.fill('#f-train input[name="cars"]', "car-201");
    await dash.click("#f-train button");
    await until("the consist", async () => /Train T2/.test(await dash.textContent("#admin-out")), 10000);
    const t2 = await fleet.admin("GET", "/api/v1/trains/T2");
    assert.deepEqual(t2.cars.map((c) => c.car_id), ["car-201"]);
    // A calibration goes to the API; the server's refusal of a one-ride calibration is shown.
    await dash.fill('#f-cal input[name="car_id"]', "car-101");
    await dash.fill('#f-cal textarea[name="body"]', '{"rides":[{"seq":1,"passengers":10}]}');
    const mark = problems.length;
    await dash.click("#f-cal button");
    await until("the calibration answer", async () => /^400: 'rides' must be an array of 2-50/.test(await dash.textContent("#admin-out")), 10000);
    assert.equal(await dash.$eval("#f-cal button", (b) => b.disabled), false, "the button is usable again after the answer");
    // Chromium logs the deliberate 400 as a console error; that one (and only that) is expected.
    const logged = problems.splice(mark).filter((p) => !/dashboard: console error: .*status of 400/.test(p));
    problems.push(...logged);
    // Removing a calibration the car does not have says so.
    await dash.click("#cal-remove");
    await until("the removal answer", async () => /^car-101 had no calibration\.$/.test(await dash.textContent("#admin-out")), 10000);
    // Keys: a viewer key made (shown once), listed with the server's own admin key, revoked.
    await dash.fill('#f-keys input[name="label"]', "platform display");
    await dash.click("#f-keys button");
    await until("the new key", async () => /^Viewer key key-\S+ \(shown once/.test(await dash.textContent("#admin-out")), 10000);
    const made = (await dash.textContent("#admin-out")).split("\n")[1];
    await dash.click("#keys-list");
    await until("the key list", async () => /platform display/.test(await dash.textContent("#admin-out")), 10000);
    const listed = await dash.textContent("#admin-out");
    assert.match(listed, /admin\s+initial admin key/);
    assert.ok(!listed.includes(made) && !listed.includes(fleet.adminKey), "the list never shows a key");
    const key = (await fleet.admin("GET", "/api/v1/keys")).keys.find((k) => k.label === "platform display");
    assert.equal(key.active, true);
    await dash.fill('#f-keys input[name="key_id"]', key.key_id);
    await dash.click("#keys-revoke");
    await until("the revocation", async () => (await dash.textContent("#admin-out")).startsWith(`Revoked ${key.key_id}`), 10000);
    assert.ok((await fleet.admin("GET", "/api/v1/keys")).keys.find((k) => k.key_id === key.key_id).revoked);
    await dash.click("#keys-list");
    await until("the list after", async () => new RegExp(`${key.key_id}.*revoked`).test(await dash.textContent("#admin-out")), 10000);
    // The new car's agent has nothing to upload and a failed sensor: its heartbeat says so, and
    // the car's row on the dashboard warns of it.
    const hb = await fleet.request("POST", "/api/v1/heartbeat", undefined, token201, { "X-Paxsense-Sensor": "failed: i2c read: Remote I/O error" });
    assert.equal(hb.status, 200, hb.body);
    await dash.goto(`${fleet.url}/?key=${fleet.adminKey}`);
    const row201 = '#cars tbody tr[data-car="car-201"] td:last-child';
    await dash.waitForSelector(row201, { timeout: 15000 });
    assert.match(await dash.textContent(row201), /failed: i2c read: Remote I\/O error/);
    assert.ok((await dash.getAttribute(row201, "class")).split(" ").includes("warn"));
    // A silent device is named with how long (web/device.js).
    const silent = await dash.evaluate(() => {
      const now = Date.parse("2027-03-01T12:00:00Z"), at = (s) => new Date(now - s * 1000).toISOString();
      return [deviceSilentNote({ silent: true, last_seen: at(1200) }, now), deviceSilentNote({ silent: true, last_seen: at(3 * 86400) }, now),
        deviceSilentNote({ silent: false, last_seen: at(1200) }, now), deviceSilentNote({ silent: true, last_seen: null }, now), deviceSilentNote(null, now)];
    });
    assert.deepEqual(silent, ["silent for 20 min", "silent for 3 days", null, null, null]);
    await dash.screenshot({ path: path.join(shots, "dashboard.png"), fullPage: true });
  });

  await step("an estimate the model explains poorly is flagged on the dashboard and the car page", async () => {
    // A ride of a sensor above the bogie, summarised as if it were at the centre (an agent
    // configured with the wrong position_m), uploaded as car-201's device.
    const dev201 = (await fleet.admin("GET", "/api/v1/cars/car-201")).device.device_id;
    const csv = path.join(fleet.dir, "bogie.csv"), bin = path.join(fleet.dir, "bogie.bin");
    const cli = path.join(build, "tools/paxsense");
    execFileSync(cli, ["simulate", "--passengers", "120", "--speed-kmh", "60", "--length-m", "1800", "--position", "bogie", "--out", csv]);
    execFileSync(cli, ["summarize", csv, "--car-id", "car-201", "--device-id", dev201, "--position-m", "0", "--start-utc", new Date(Date.now() - 300000).toISOString(), "--binary", bin]);
    const up = await fleet.request("POST", "/api/v1/summaries", fs.readFileSync(bin), car201Token, { "Content-Type": "application/vnd.paxsense.summary" });
    assert.ok(up.status >= 200 && up.status < 300, `upload: ${up.status} ${up.body}`);
    const est = (await fleet.admin("GET", "/api/v1/cars/car-201")).estimate;
    assert.ok(est && est.poor_fit === true && est.deviance_per_bin > 5, JSON.stringify(est));
    await dash.goto(`${fleet.url}/?key=${fleet.adminKey}`);
    const cell201 = '#cars tbody tr[data-car="car-201"] td:nth-child(4)';
    await until("the poor fit on the dashboard", async () => /poor fit/.test(await dash.textContent(cell201)), 15000);
    assert.ok((await dash.getAttribute(cell201, "class")).split(" ").includes("warn"));
    // Cars whose rides the model explains are not flagged.
    const others = await dash.$$eval("#cars tbody tr:not([data-car=\"car-201\"]) td:nth-child(4)", (t) => t.map((x) => x.textContent));
    assert.ok(others.every((t) => !/poor fit/.test(t)), others.join(" | "));
    await dash.screenshot({ path: path.join(shots, "dashboard-poor-fit.png"), fullPage: true });
    const car = await ctx.newPage();
    watch(car, "car-201");
    await car.goto(`${fleet.url}/car?id=car-201`);
    await until("the car page's warning", async () => /fits this ride poorly/.test(await car.textContent("#fit-sub")), 15000);
    assert.ok((await car.getAttribute("#fit-sub", "class")).split(" ").includes("warn"));
    await car.screenshot({ path: path.join(shots, "car-poor-fit.png"), fullPage: true });
    await car.close();
    // Riders are not shown it: the signage says 'No data' for the car (train T2 holds car-201),
    // and GTFS-realtime has no occupancy for it.
    const t2 = await ctx.newPage();
    watch(t2, "signage T2");
    await t2.goto(`${fleet.url}/signage?train=T2`);
    await t2.waitForSelector('.car[data-car="car-201"]', { timeout: 15000 });
    await until("the signage's seq of the estimate", async () => (await t2.getAttribute('.car[data-car="car-201"]', "data-seq")) === String(est.seq), 15000);
    assert.equal(await t2.getAttribute('.car[data-car="car-201"]', "data-level"), "nodata");
    assert.equal(await t2.textContent('.car[data-car="car-201"] .word'), "No data");
    await t2.close();
    const rt = JSON.parse((await fleet.request("GET", "/gtfs-rt/vehicle-positions.pb?format=json")).body);
    const cd = rt.entity.find((x) => x.id === "T2").vehicle.multi_carriage_details.find((x) => x.id === "car-201");
    assert.equal(cd.occupancy_status, "NO_DATA_AVAILABLE", JSON.stringify(cd));
  });

  await step("car page draws the estimate history and the PSD against the model", async () => {
    const withEst = (await fleet.admin("GET", "/api/v1/cars")).cars.find((c) => c.estimate);
    assert.ok(withEst, "a car with an estimate");
    const car = await ctx.newPage();
    watch(car, "car");
    await car.setViewportSize({ width: 1400, height: 1000 });
    await car.goto(`${fleet.url}/car?id=${withEst.car_id}`);
    await car.waitForSelector("#history canvas", { timeout: 15000 });
    await car.waitForSelector("#psd canvas", { timeout: 15000 });
    const points = Number(await car.getAttribute("#history", "data-points"));
    assert.ok(points >= 1);
    // One point a ride: no more than the car's final estimates (read after the page, so there may be more).
    const finals = (await fleet.admin("GET", `/api/v1/cars/${withEst.car_id}/estimates?final=true&limit=10000`)).estimates;
    assert.ok(finals.every((e) => e.final) && points <= finals.length, `${points} points, ${finals.length} final estimates`);
    // This car's history is minutes old: the chart starts shortly before it, not 6 hours back.
    const xmin = Number(await car.getAttribute("#history", "data-xmin"));
    const firstEst = finals.at(-1);  // the oldest
    const t0 = Date.parse(firstEst.computed) / 1000;
    assert.ok(xmin <= t0 && xmin > Date.now() / 1000 - 3600, `history starts at ${xmin}, first estimate ${t0}`);
    assert.match(await car.textContent("#period-note"), /^History since .+; \d+ rides?\.$/);
    assert.ok(Number(await car.getAttribute("#psd", "data-seq")) >= 1);
    // The canvases are drawn (not blank).
    const ink = await car.$$eval("canvas", (cs) => cs.map((c) => {
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
      return n;
    }));
    assert.ok(ink.length >= 2 && ink.every((n) => n > 1000), `canvas ink ${ink}`);
    assert.match(await car.textContent("#fit-sub"), /passengers/);
    await car.screenshot({ path: path.join(shots, "car.png"), fullPage: true });
  });

  await step("transferred size of the pages", async () => {
    const sizes = {};
    for (const p of ["/signage", "/signage.js", "/signage.css", "/feed.js", "/", "/app.js", "/device.js", "/style.css", "/car", "/car.js",
      "/vendor/uPlot.iife.min.js", "/vendor/uPlot.min.css"]) {
      const r = await fleet.request("GET", p);
      assert.equal(r.status, 200, p);
      sizes[p] = Buffer.byteLength(r.body);
    }
    const sum = (ks) => ks.reduce((a, k) => a + sizes[k], 0);
    console.log(`     signage: ${sum(["/signage", "/signage.js", "/signage.css", "/feed.js"])} B; dashboard: ${sum(["/", "/app.js", "/device.js", "/style.css", "/feed.js"])} B; ` +
      `car page: ${sum(["/car", "/car.js", "/device.js", "/style.css", "/feed.js", "/vendor/uPlot.iife.min.js", "/vendor/uPlot.min.css"])} B (uncompressed)`);
  });

  await step("no console errors on any page", async () => {
    assert.deepEqual(problems, []);
  });
} catch (e) {
  failed = true;
  console.log("FAIL setup: " + (e.stack || e));
} finally {
  if (browser) await browser.close();
  if (failed) console.log("server log (tail):\n" + fleet.log().split("\n").slice(-30).join("\n"));
  await fleet.stop();
}
process.exit(failed ? 1 : 0);
