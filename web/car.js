// Car page: estimate history with its 95 % interval band over a chosen period, and the latest
// estimated spectrum against the model's PSD at that estimate (log scale), refreshed live when
// the feed says the car has a new estimate.
"use strict";
const keyName = "paxsense.apiKey";
const carId = new URLSearchParams(location.search).get("id") || "";
let historyPlot = null, psdPlot = null;

function headers() {
  const k = localStorage.getItem(keyName);
  return k ? { Authorization: "Bearer " + k } : {};
}
async function getJson(path) {
  const res = await fetch(path, { headers: headers() });
  if (!res.ok) {
    const j = await res.json().catch(() => ({}));
    throw new Error(`${res.status}: ${(j.error && j.error.message) || res.statusText}`);
  }
  return res.json();
}
function width(el) { return Math.max(320, el.clientWidth || 800); }

async function loadHistory() {
  const hours = Number(document.querySelector("#period select").value);
  const since = new Date(Date.now() - hours * 3600e3).toISOString();
  // Final summaries' estimates only (one a ride; with the interim ones, 5-6 a ride, a busy car's
  // week would pass the limit).
  const j = await getJson(`/api/v1/cars/${encodeURIComponent(carId)}/estimates?since=${encodeURIComponent(since)}&final=true&limit=10000`);
  const est = j.estimates.reverse();  // oldest first
  // Plotted at the time each was computed (server clock), up to now, over the chosen period —
  // or from a little before the first estimate when the car's history is shorter than that (a
  // new car's minutes would otherwise be a sliver at the right edge).
  const x = est.map((e) => Date.parse(e.computed) / 1000);
  const data = [x, est.map((e) => e.passengers_low), est.map((e) => e.passengers_high), est.map((e) => e.passengers)];
  const el = document.getElementById("history");
  const now = Date.now() / 1000;
  const xmin = historyStart(x, now, hours * 3600);
  document.getElementById("period-note").textContent = xmin > now - hours * 3600 + 1
    ? `History since ${new Date(x[0] * 1000).toLocaleTimeString()}; ${est.length} ride${est.length === 1 ? "" : "s"}.` : "";
  const opts = {
    width: width(el), height: 280,
    scales: { x: { range: () => [xmin, Date.now() / 1000] } },
    series: [{},
      { label: "95 % low", stroke: "rgba(30,90,200,0.4)", width: 1 },
      { label: "95 % high", stroke: "rgba(30,90,200,0.4)", width: 1 },
      { label: "passengers", stroke: "#1e5ac8", width: 2, points: { show: true, size: 5 } }],
    bands: [{ series: [2, 1], fill: "rgba(30,90,200,0.15)" }],
    axes: [{ space: 90 }, { label: "passengers" }],
  };
  if (historyPlot) historyPlot.destroy();
  historyPlot = new uPlot(opts, data, el);
  el.dataset.points = String(est.length);
  el.dataset.xmin = String(xmin);
}

// The history chart's start (unix s): the period's start, or, when every estimate is later, the
// first estimate less a tenth of the span to now — at least ten minutes before now, so that a
// single ride is not drawn on a zero-width axis.
function historyStart(x, now, periodS) {
  const periodStart = now - periodS;
  if (!x.length || x[0] <= periodStart) return periodStart;
  const span = Math.max(now - x[0], 1);
  return Math.max(periodStart, Math.min(x[0] - 0.1 * span, now - 600));
}

async function loadFit() {
  const el = document.getElementById("psd");
  let j;
  try {
    j = await getJson(`/api/v1/cars/${encodeURIComponent(carId)}/fit`);
  } catch (e) {
    document.getElementById("fit-sub").textContent = "No estimate to explain yet.";
    return;
  }
  // Measured over the whole spectrum; the model over the estimator's band (null elsewhere).
  const model = new Map(j.band_frequency_hz.map((f, i) => [f.toFixed(6), j.model_psd[i]]));
  const data = [j.frequency_hz, j.psd.map((p) => (p > 0 ? p : null)), j.frequency_hz.map((f) => model.get(f.toFixed(6)) ?? null)];
  const e = j.estimate;
  document.getElementById("fit-sub").textContent =
    `Summary ${j.seq}${e.final ? "" : " (interim, the ride goes on)"}: ${Math.round(e.passengers)} passengers (${Math.round(e.passengers_low)}–${Math.round(e.passengers_high)}), ` +
    `${e.speed_kmh.toFixed(0)} km/h fitted; model band ${j.band_hz[0]}–${j.band_hz[1]} Hz; ${j.units}.` +
    (e.poor_fit ? ` The model fits this ride poorly (deviance ${e.deviance_per_bin.toFixed(1)} per bin, about 1 where it holds): the sensor's position or noise, ` +
      "or the car's class or calibration, is not what the model assumes, and this estimate is not to be trusted." : "");
  document.getElementById("fit-sub").classList.toggle("warn", !!e.poor_fit);
  const opts = {
    width: width(el), height: 320,
    scales: { x: { time: false }, y: { distr: 3 } },
    series: [{ label: "Hz" },
      { label: "measured PSD", stroke: "#444", width: 1 },
      { label: "model at estimate", stroke: "#d9480f", width: 2 }],
    axes: [{ label: "frequency (Hz)" }, { label: "PSD", size: 70, values: (u, v) => v.map((x) => (x == null ? "" : x.toExponential(0))) }],
  };
  if (psdPlot) psdPlot.destroy();
  psdPlot = new uPlot(opts, data, el);
  el.dataset.seq = String(j.seq);
}

async function loadCar() {
  const c = await getJson(`/api/v1/cars/${encodeURIComponent(carId)}`);
  document.getElementById("car-title").textContent = `car ${c.car_id}`;
  const d = c.device;
  document.getElementById("car-sub").textContent =
    `${c.label} · ${c.car_class} · train ${c.train_id || "—"}, position ${c.position ?? "—"} · ` +
    (d ? (deviceSilentNote(d) ? `${deviceSilentNote(d)}, ` : "") + `agent ${d.agent_version || "?"}, sensor ${d.sensor_status || "?"}, spool ${d.spool_depth ?? "?"}, drops ${d.drops ?? "?"}` +
      `, samples lost ${d.dropped_samples ?? "?"}` + (d.cpu_temp_c != null ? `, CPU ${d.cpu_temp_c.toFixed(0)} °C` : "") +
      (deviceClockNote(d) ? `, ${deviceClockNote(d)}` : "") + (deviceTokenNote(d) ? `, ${deviceTokenNote(d)}` : "") : "no device");
}

async function loadAll() {
  const status = document.getElementById("status");
  try {
    await loadCar();
    await loadHistory();
    await loadFit();
    status.textContent = `Updated ${new Date().toLocaleTimeString()}`;
  } catch (e) {
    status.textContent = String(e.message || e);
  }
}

document.querySelector("#period select").addEventListener("change", () => loadHistory().catch(() => {}));
if (!carId) document.getElementById("status").textContent = "Open this page as /car?id=CAR";
else {
  loadAll();
  const sel = { all: "1" };
  if (localStorage.getItem(keyName)) sel.key = localStorage.getItem(keyName);
  new PaxFeed(sel, { onCar: (c) => { if (c.car_id === carId) loadAll(); } });
}
