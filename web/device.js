// A car's device as the pages describe it, shared by the dashboard and the car page.
"use strict";

// What is wrong with a device's clock, or null: an agent's rides are timed by its clock, and a
// Raspberry Pi (no real-time clock) runs on the time it saved at shutdown until NTP sets it.
// d: the car view's device ({clock_offset_s, clock_synchronized}).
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
