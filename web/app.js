// Operator dashboard: the fleet table (GET /api/v1/cars once, then live over the feed with
// ?all=1), sortable by any column; admin actions with an admin key. The key is kept in this
// browser's localStorage (or given once as ?key=).
"use strict";
const keyName = "paxsense.apiKey";
const qs = new URLSearchParams(location.search);
if (qs.get("key")) localStorage.setItem(keyName, qs.get("key"));
const cars = new Map();  // car_id → car (REST/feed car view)
let sortKey = "car_id", sortDir = 1, feed = null;

function apiKey() { return localStorage.getItem(keyName) || ""; }
function authHeaders(extra) {
  const h = Object.assign({}, extra || {});
  if (apiKey()) h["Authorization"] = "Bearer " + apiKey();
  return h;
}
function ago(iso) {
  if (!iso) return "never";
  const s = Math.max(0, Math.round((Date.now() - Date.parse(iso)) / 1000));
  if (s < 90) return s + " s ago";
  if (s < 5400) return Math.round(s / 60) + " min ago";
  return new Date(iso).toLocaleString();
}
const STATUS_WORDS = { EMPTY: "empty", MANY_SEATS_AVAILABLE: "many seats", FEW_SEATS_AVAILABLE: "few seats",
  STANDING_ROOM_ONLY: "standing room", CRUSHED_STANDING_ROOM_ONLY: "crowded", FULL: "full" };

function sortValue(c, k) {
  const e = c.estimate, d = c.device;
  switch (k) {
    case "passengers": return e ? e.passengers : -1;
    case "load": return e ? e.load_percent : -1;
    case "status": return e ? e.load_percent : -1;
    case "last_upload": return c.last_upload ? Date.parse(c.last_upload) : 0;
    case "spool": return d && d.spool_depth != null ? d.spool_depth : -1;
    case "drops": return d && d.drops != null ? d.drops : -1;
    case "version": return d && d.agent_version ? d.agent_version : "";
    case "position": return c.position ?? 1e9;
    case "train_id": return (c.train_id || "~") + String(c.position ?? 0).padStart(3, "0");
    default: return c[k] ?? "";
  }
}

function cell(text, cls) {
  const td = document.createElement("td");
  td.textContent = text;
  if (cls) td.className = cls;
  return td;
}

function render() {
  const tbody = document.querySelector("#cars tbody");
  const list = [...cars.values()].filter((c) => !c.retired);
  list.sort((a, b) => {
    const x = sortValue(a, sortKey), y = sortValue(b, sortKey);
    return (x < y ? -1 : x > y ? 1 : a.car_id < b.car_id ? -1 : 1) * sortDir;
  });
  tbody.replaceChildren();
  for (const c of list) {
    const tr = document.createElement("tr");
    tr.dataset.car = c.car_id;
    const e = c.estimate, d = c.device;
    const link = document.createElement("td");
    const a = document.createElement("a");
    a.href = "/car?id=" + encodeURIComponent(c.car_id);
    a.textContent = c.label && c.label !== c.car_id ? `${c.car_id} (${c.label})` : c.car_id;
    link.append(a);
    tr.append(link, cell(c.train_id || "—"), cell(c.position ?? "—"),
      cell(e ? `${Math.round(e.passengers)} (${Math.round(e.passengers_low)}–${Math.round(e.passengers_high)})` + (e.poor_fit ? " · poor fit" : "") : c.estimate_status || "no estimate yet",
        e ? (e.poor_fit ? "num warn" : "num") : "none"),
      cell(e ? `${e.load_percent.toFixed(0)} %` : "—", "num"),
      cell(e ? STATUS_WORDS[e.occupancy_status] || e.occupancy_status : "no data", e ? "st-" + e.occupancy_status : "none"),
      cell(ago(c.last_upload), c.last_upload ? "" : "none"),
      cell(d && d.spool_depth != null ? String(d.spool_depth) : "—", "num"),
      cell(d && d.drops != null ? String(d.drops) : "—", d && d.drops > 0 ? "num warn" : "num"),
      cell(d ? [deviceSilentNote(d), d.agent_version || "?", d.sensor_status, d.cpu_temp_c != null ? `${d.cpu_temp_c.toFixed(0)} °C` : null, deviceClockNote(d), deviceTokenNote(d)].filter(Boolean).join(" · ") : "no device",
        !d ? "none" : d.silent || d.sensor_fault || deviceClockNote(d) || deviceTokenNote(d) ? "warn" : ""));
    tbody.append(tr);
  }
  for (const th of document.querySelectorAll("#cars th")) {
    th.setAttribute("aria-sort", th.dataset.sort === sortKey ? (sortDir > 0 ? "ascending" : "descending") : "none");
  }
  document.getElementById("cars").hidden = false;
  document.getElementById("status").textContent = `${list.length} cars`;
}

async function load() {
  const status = document.getElementById("status");
  let res;
  try {
    res = await fetch("/api/v1/cars", { headers: authHeaders() });
  } catch (e) {
    status.textContent = "Server unreachable — retrying.";
    return setTimeout(load, 5000);
  }
  if (res.status === 401 || res.status === 403) {
    document.getElementById("key-form").hidden = false;
    status.textContent = "An API key is needed.";
    return;
  }
  if (!res.ok) {
    status.textContent = "Server error " + res.status + " — retrying.";
    return setTimeout(load, 5000);
  }
  const body = await res.json();
  cars.clear();
  for (const c of body.cars) cars.set(c.car_id, c);
  render();
  if (!feed) startFeed();
}

function startFeed() {
  const sel = { all: "1" };
  if (apiKey()) sel.key = apiKey();
  const state = document.getElementById("feed-state");
  feed = new PaxFeed(sel, {
    onSnapshot: (m) => {
      for (const t of m.trains) for (const c of t.cars) cars.set(c.car_id, Object.assign(cars.get(c.car_id) || {}, c));
      for (const c of m.cars_without_train || []) cars.set(c.car_id, Object.assign(cars.get(c.car_id) || {}, c));
      render();
    },
    onCar: (c) => { cars.set(c.car_id, Object.assign(cars.get(c.car_id) || {}, c)); render(); },
    onTrain: (t) => { for (const c of t.cars) cars.set(c.car_id, Object.assign(cars.get(c.car_id) || {}, c)); render(); },
    onState: (s) => {
      state.textContent = { live: "Live", stale: "Feed silent — data may be old", lost: "Feed lost — reconnecting", connecting: "Connecting…" }[s];
      state.className = "feed-" + s;
    },
  });
}

for (const th of document.querySelectorAll("#cars th")) {
  th.tabIndex = 0;
  const go = () => {
    if (sortKey === th.dataset.sort) sortDir = -sortDir;
    else sortKey = th.dataset.sort, sortDir = 1;
    render();
  };
  th.addEventListener("click", go);
  th.addEventListener("keydown", (e) => { if (e.key === "Enter") go(); });
}

document.getElementById("key").addEventListener("submit", (e) => {
  e.preventDefault();
  localStorage.setItem(keyName, document.getElementById("key-input").value.trim());
  document.getElementById("key-form").hidden = true;
  load();
});

// Admin actions.
async function admin(method, path, body) {
  const out = document.getElementById("admin-out");
  const res = await fetch(path, { method, headers: authHeaders({ "Content-Type": "application/json" }), body: body === undefined ? undefined : JSON.stringify(body) });
  const j = await res.json().catch(() => ({}));
  out.textContent = res.ok ? "" : `${res.status}: ${(j.error && j.error.message) || res.statusText}`;
  out.className = res.ok ? "ok" : "err";
  return res.ok ? j : null;
}
function form(id, fn) {
  document.getElementById(id).addEventListener("submit", async (e) => {
    e.preventDefault();
    const f = Object.fromEntries(new FormData(e.target).entries());
    await fn(f, e.target);
  });
}
form("f-car", async (f) => {
  const j = await admin("POST", "/api/v1/cars", { car_id: f.car_id.trim(), label: f.label.trim(), car_class: f.car_class });
  if (j) { document.getElementById("admin-out").textContent = `Registered car ${j.car_id}.`; load(); }
});
form("f-device", async (f) => {
  const j = await admin("POST", `/api/v1/cars/${encodeURIComponent(f.car_id.trim())}/devices`);
  if (j) document.getElementById("admin-out").textContent = `Device ${j.device_id} for car ${f.car_id}. Token (shown once, put it in the agent's token file):\n${j.token}`;
});
form("f-token", async (f) => {
  const j = await admin("POST", `/api/v1/devices/${encodeURIComponent(f.device_id.trim())}/token`);
  if (j) document.getElementById("admin-out").textContent =
    `New token for device ${j.device_id} of car ${j.car_id} (shown once, put it in the agent's token file; ` +
    `the old token works until ${j.previous_token_valid_until ? new Date(j.previous_token_valid_until).toLocaleString() : "now"}):\n${j.token}`;
});
form("f-train", async (f) => {
  const list = f.cars.split(/[\s,]+/).filter(Boolean);
  const j = await admin("PUT", `/api/v1/trains/${encodeURIComponent(f.train_id.trim())}`, { cars: list });
  if (j) { document.getElementById("admin-out").textContent = `Train ${j.train_id}: ${list.join(" → ")}.`; load(); }
});
form("f-cal", async (f, el) => {
  const out = document.getElementById("admin-out");
  let body;
  try { body = JSON.parse(f.body); } catch (e) { out.textContent = "The calibration must be JSON."; return; }
  // The fit takes about half a second per labelled ride on the server; say so while it runs.
  const button = el.querySelector("button");
  const rides = Array.isArray(body.rides) ? body.rides.length : 0;
  out.className = "";
  out.textContent = `Fitting ${f.car_id.trim()}'s calibration on ${rides} labelled ride${rides === 1 ? "" : "s"} (about ${Math.max(1, Math.round(rides / 2))} s)…`;
  button.disabled = true;
  try {
    const j = await admin("POST", `/api/v1/cars/${encodeURIComponent(f.car_id.trim())}/calibration`, body);
    if (j) out.textContent = `Calibrated ${j.car_id}: ${JSON.stringify(j.calibration)}`;
  } finally {
    button.disabled = false;
  }
});

document.getElementById("cal-remove").addEventListener("click", async () => {
  const car = document.querySelector('#f-cal input[name="car_id"]').value.trim();
  const out = document.getElementById("admin-out");
  if (!car) { out.className = "err"; out.textContent = "Give the car id."; return; }
  const j = await admin("DELETE", `/api/v1/cars/${encodeURIComponent(car)}/calibration`);
  if (j) out.textContent = j.removed ? `Removed ${j.car_id}'s calibration: its next estimates use its class's model.` : `${j.car_id} had no calibration.`;
});
async function listKeys() {
  const j = await admin("GET", "/api/v1/keys");
  if (!j) return;
  const rows = j.keys.map((k) => {
    const state = k.revoked ? `revoked ${k.revoked}` : k.active ? (k.expires ? `active until ${k.expires}` : "active") : `expired ${k.expires}`;
    return `${k.key_id}  ${k.role.padEnd(6)}  ${(k.label || "(no label)").padEnd(24)}  created ${k.created}  ${state}  ` +
      (k.last_used ? `last used ${k.last_used}` : "never used");
  });
  document.getElementById("admin-out").textContent = `${j.keys.length} key${j.keys.length === 1 ? "" : "s"} (the keys themselves are never shown again):\n${rows.join("\n")}`;
}
document.getElementById("keys-list").addEventListener("click", listKeys);
form("f-keys", async (f) => {
  const j = await admin("POST", "/api/v1/keys", { role: "viewer", label: f.label.trim() });
  if (j) document.getElementById("admin-out").textContent = `Viewer key ${j.key_id} (shown once; give it to the display or app that reads):\n${j.key}`;
});
document.getElementById("keys-revoke").addEventListener("click", async () => {
  const id = document.querySelector('#f-keys input[name="key_id"]').value.trim();
  const out = document.getElementById("admin-out");
  if (!id) { out.className = "err"; out.textContent = "Give the key id (List keys shows them)."; return; }
  const j = await admin("DELETE", `/api/v1/keys/${encodeURIComponent(id)}`);
  if (j) out.textContent = `Revoked ${j.key_id}: requests with it are refused from now on.`;
});

load();
setInterval(() => { if (cars.size) render(); }, 5000);  // keeps "N s ago" current
// The devices' health (silent, sensor, spool) changes without a feed event: the list again each minute.
setInterval(() => { if (cars.size && document.visibilityState !== "hidden") load(); }, 60000);
