// A car's device as the pages describe it, shared by the dashboard and the car page.
"use strict";

// What is wrong with a device's clock, or null: an agent's rides are timed by its clock, and a
// Raspberry Pi (no real-time clock) runs on the time it saved at shutdown until NTP sets it.
// d: the car view's device ({clock_offset_s, clock_synchronized}).
// Its token's expiry when it is past or within two weeks of `now` (ms), or null: a car whose
// token has expired uploads nothing until an admin issues a new one.
function deviceTokenNote(d, now = Date.now()) {
  if (!d || !d.expires) return null;
  const left = Date.parse(d.expires) - now;
  if (!(left <= 14 * 86400000)) return null;
  if (left <= 0) return "token expired";
  return left < 86400000 ? `token expires in ${Math.max(1, Math.round(left / 3600000))} h` : `token expires in ${Math.round(left / 86400000)} d`;
}

function deviceClockNote(d) {
  if (!d) return null;
  const off = d.clock_offset_s;
  if (off != null && Math.abs(off) >= 60) {
    const s = Math.abs(off);
    const size = s < 5400 ? `${Math.round(s / 60)} min` : s < 172800 ? `${(s / 3600).toFixed(1)} h` : `${Math.round(s / 86400)} days`;
    return `clock ${size} ${off < 0 ? "behind" : "ahead"}`;
  }
  if (d.clock_synchronized === false) return "clock not synchronised";
  return null;
}
