// Fleet list: GET /api/v1/cars every 5 s. Shows "no estimate yet" until the server estimates.
"use strict";
const keyName = "paxsense.apiKey";

function cell(text, cls) {
  const td = document.createElement("td");
  td.textContent = text;
  if (cls) td.className = cls;
  return td;
}

function ago(iso) {
  if (!iso) return "never";
  const s = Math.max(0, Math.round((Date.now() - Date.parse(iso)) / 1000));
  if (s < 90) return s + " s ago";
  if (s < 5400) return Math.round(s / 60) + " min ago";
  return new Date(iso).toLocaleString();
}

async function refresh() {
  const status = document.getElementById("status");
  const headers = {};
  const key = localStorage.getItem(keyName);
  if (key) headers["Authorization"] = "Bearer " + key;
  let res;
  try {
    res = await fetch("/api/v1/cars", { headers });
  } catch (e) {
    status.textContent = "Server unreachable — retrying.";
    return;
  }
  if (res.status === 401 || res.status === 403) {
    document.getElementById("key-form").hidden = false;
    status.textContent = "An API key is needed.";
    return;
  }
  if (!res.ok) {
    status.textContent = "Server error " + res.status + " — retrying.";
    return;
  }
  const body = await res.json();
  const tbody = document.querySelector("#cars tbody");
  tbody.replaceChildren();
  for (const c of body.cars) {
    const tr = document.createElement("tr");
    const s = c.latest_summary;
    tr.append(
      cell(c.car_id), cell(c.label), cell(c.train_id || "—"), cell(c.position ?? "—"), cell(c.car_class),
      cell(ago(c.last_upload), c.last_upload ? "" : "none"),
      cell(s ? `${s.duration_s.toFixed(0)} s, ${s.n_avg} averages${s.final ? "" : " (in progress)"}` : "no ride yet", s ? "" : "none"),
      cell(c.estimate ? `${Math.round(c.estimate.passengers)} (${Math.round(c.estimate.passengers_low)}–${Math.round(c.estimate.passengers_high)}), ${c.estimate.load_percent.toFixed(0)} %, ${c.estimate.occupancy_status.replaceAll("_", " ").toLowerCase()}` : c.estimate_status, c.estimate ? "" : "none"),
      cell(c.device ? `${c.device.agent_version || "?"}, spool ${c.device.spool_depth ?? "?"}` : "no device", c.device ? "" : "none"));
    tbody.append(tr);
  }
  document.getElementById("cars").hidden = false;
  status.textContent = `${body.cars.length} cars · updated ${new Date().toLocaleTimeString()}`;
}

document.getElementById("key").addEventListener("submit", (e) => {
  e.preventDefault();
  localStorage.setItem(keyName, document.getElementById("key-input").value.trim());
  document.getElementById("key-form").hidden = true;
  refresh();
});
refresh();
setInterval(refresh, 5000);
