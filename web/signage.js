// Platform display for one train (?train=ID) or a line's next train(s) (?line=ID&next=1).
// Shows each car in order of travel with colour, word and icon; "updated N s ago"; a stale or
// lost feed greys the cars and says so. ?key=KEY when the server is not in public signage mode;
// ?stale=S: a car's estimate older than S seconds (default 600) counts as no data, and so does
// one flagged poor_fit (the model does not explain its spectrum).
"use strict";

const LEVELS = {
  EMPTY: ["seats", "Seats"],
  MANY_SEATS_AVAILABLE: ["seats", "Seats"],
  FEW_SEATS_AVAILABLE: ["few", "Few seats"],
  STANDING_ROOM_ONLY: ["standing", "Standing room"],
  CRUSHED_STANDING_ROOM_ONLY: ["crowded", "Crowded"],
  FULL: ["full", "Full"],
};
const NODATA = ["nodata", "No data"];
// Simple pictograms (white or black via currentColor), one per level.
const ICONS = {
  seats: '<path d="M20 10h14v30h20v14H20z"/><path d="M18 58h40v8H18zM22 66h6v22h-6zM48 66h6v22h-6z"/>',
  few: '<circle cx="30" cy="14" r="8"/><path d="M22 26h16v26h16v10H22z"/><path d="M60 40h22v8H60zM64 48h5v36h-5z"/>',
  standing: '<circle cx="50" cy="12" r="9"/><path d="M40 26h20v32h-6v34h-8V58h-6z"/>',
  crowded: '<circle cx="25" cy="16" r="8"/><circle cx="50" cy="12" r="9"/><circle cx="75" cy="16" r="8"/>' +
    '<path d="M17 28h16v62h-16zM41 24h18v68H41zM67 28h16v62H67z"/>',
  full: '<circle cx="50" cy="50" r="38" fill="none" stroke="currentColor" stroke-width="10"/><path d="M24 44h52v12H24z"/>',
  nodata: '<path d="M36 34a14 14 0 1 1 20 13c-4 2-6 5-6 9v4" fill="none" stroke="currentColor" stroke-width="9"/><circle cx="50" cy="78" r="6"/>',
};

const params = new URLSearchParams(location.search);
const staleAfterS = Number(params.get("stale")) > 0 ? Number(params.get("stale")) : 600;
const selection = {};
for (const k of ["train", "line", "next", "key"]) if (params.get(k)) selection[k] = params.get(k);
if (!selection.train && !selection.line) document.getElementById("updated").textContent = "Add ?train=ID or ?line=ID to the address";

let trains = [];  // [{train_id, line_id, cars:[car]}] in display order
let feed = null;

function level(car) {
  // A feed that went quiet shows nothing as current: old data must not pass for live.
  if (feed && (feed.state === "stale" || feed.state === "lost")) return ["nodata", "No live data"];
  const e = car.estimate;
  if (!e || !e.computed) return NODATA;
  if ((Date.now() - Date.parse(e.computed)) / 1000 > staleAfterS) return NODATA;
  // An estimate the model explains poorly (a sensor fault or misconfiguration) is not shown.
  if (e.poor_fit) return NODATA;
  return LEVELS[e.occupancy_status] || NODATA;
}

function ageText(s) {
  if (s < 90) return `${Math.round(s)} s ago`;
  if (s < 5400) return `${Math.round(s / 60)} min ago`;
  return `${Math.round(s / 3600)} h ago`;
}

function render() {
  const main = document.getElementById("trains");
  main.replaceChildren();
  let newest = 0;
  for (const t of trains) {
    const sec = document.createElement("section");
    sec.className = "train";
    sec.dataset.train = t.train_id;
    const h = document.createElement("h2");
    h.textContent = `Train ${t.train_id}` + (t.line_id ? ` · line ${t.line_id}` : "");
    const row = document.createElement("div");
    row.className = "cars";
    for (const c of t.cars) {
      const [cls, word] = level(c);
      const div = document.createElement("div");
      div.className = "car " + cls;
      div.dataset.car = c.car_id;
      div.dataset.level = cls;
      div.dataset.seq = c.estimate ? String(c.estimate.seq) : "";
      div.setAttribute("role", "img");
      div.setAttribute("aria-label", `Car ${c.label || c.car_id}: ${word}`);
      const num = document.createElement("div");
      num.className = "num";
      num.textContent = `Car ${c.label || c.car_id}`;
      const icon = document.createElementNS("http://www.w3.org/2000/svg", "svg");
      icon.setAttribute("viewBox", "0 0 100 100");
      icon.setAttribute("fill", "currentColor");
      icon.setAttribute("aria-hidden", "true");
      icon.innerHTML = ICONS[cls];
      const w = document.createElement("div");
      w.className = "word";
      w.textContent = word;
      const text = document.createElement("div");
      text.className = "text";
      text.append(num, w);
      const age = document.createElement("div");
      age.className = "age";
      if (c.estimate && c.estimate.computed) {
        const t0 = Date.parse(c.estimate.computed);
        newest = Math.max(newest, t0);
        age.textContent = cls === "nodata" ? `last ${ageText((Date.now() - t0) / 1000)}` : "";
      }
      text.append(age);
      div.append(icon, text);
      row.append(div);
    }
    sec.append(h, row);
    main.append(sec);
  }
  const title = document.getElementById("title");
  title.textContent = trains.length === 1 ? `Train ${trains[0].train_id}` : selection.line ? `Line ${selection.line}` : "Trains";
  const upd = document.getElementById("updated");
  const st = feed ? feed.state : "connecting";
  if (st === "live") upd.textContent = newest ? `Updated ${ageText((Date.now() - newest) / 1000)}` : "Live · no estimates yet";
  else if (st === "stale") upd.textContent = `No live data for ${ageText(feed.silenceS()).replace(" ago", "")}`;
  else upd.textContent = st === "lost" ? "Reconnecting…" : "Connecting…";
  document.getElementById("banner").hidden = st === "live" || st === "connecting";
  document.body.className = st;
}

function legend() {
  const seen = new Set();
  const parts = [];
  for (const [cls, word] of [...Object.values(LEVELS), NODATA])
    if (!seen.has(cls)) seen.add(cls), parts.push(word);
  document.getElementById("legend").textContent = parts.join(" · ");
}

function upsertCar(car) {
  for (const t of trains) {
    const i = t.cars.findIndex((c) => c.car_id === car.car_id);
    if (i >= 0) t.cars[i] = car;
  }
  render();
}

legend();
if (selection.train || selection.line) {
  feed = new PaxFeed(selection, {
    onSnapshot: (m) => { trains = m.trains; render(); },
    onCar: upsertCar,
    onTrain: (t) => {
      const i = trains.findIndex((x) => x.train_id === t.train_id);
      if (i >= 0) trains[i] = t;
      render();
    },
    onTrainRemoved: (id) => { trains = trains.filter((t) => t.train_id !== id); render(); },
    onState: render,
  });
}
setInterval(render, 1000);
