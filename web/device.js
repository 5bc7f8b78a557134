// A car's device as the pages describe it, shared by the dashboard and the car page.
"use strict";

// A duration of s ≥ 60 seconds in words: "5 min", "3.3 h", "4 days".
function durationWords(s) {
  return s < 5400 ? `${Math.round(s / 60)} min` : s < 172800 ? `${(s / 3600).toFixed(1)} h` : `${Math.round(s / 86400)} days`;
}

// How long the server has not heard from a device the server calls silent (no upload and no
// heartbeat within its --device-silent-after: the agent, its power or its network is down), or
// null. An agent with nothing to upload still sends a heartbeat every few minutes.
function deviceSilentNote(d, now = Date.now()) {
  if (!d || !d.silent || !d.last_seen) return null;
  return `silent for ${durationWords(Math.max(60, (now - Date.parse(d.last_seen)) / 1000))}`;
}

// Its token's expiry when it is past or within two weeks of `now` (ms), or null: a car whose
// token has expired uploads nothing until an admin issues a new one.
function deviceTokenNote(d, now = Date.now()) {
  if (!d || !d.expires) return null;
  const left = Date.parse(d.expires) - now;
  if (!(left <= 14 * 86400000)) return null;
  if (left <= 0) return "token expired";
  return left < 86400000 ? `token expires in ${Math.max(1, Math.round(left / 3600000))} h` : `token expires in ${Math.round(left / 86400000)} d`;
}

// What is wrong with a device's clock, or null: an agent's rides are timed by its clock, and a
// Raspberry Pi (no real-time clock) runs on the time it saved at shutdown until NTP sets it.
// d: the car view's device ({clock_offset_s, clock_synchronized}).
function deviceClockNote(d) {
  if (!d) return null;
  const off = d.clock_offset_s;
  if (off != null && Math.abs(off) >= 60) return `clock ${durationWords(Math.abs(off))} ${off < 0 ? "behind" : "ahead"}`;
  if (d.clock_synchronized === false) return "clock not synchronised";
  return null;
}
