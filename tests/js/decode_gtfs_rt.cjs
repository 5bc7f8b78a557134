// Independent GTFS-realtime consumer for the tests: decodes a FeedMessage file with Google's
// gtfs-realtime-bindings (npm) and prints it as JSON (enums as names, 64-bit ints as numbers).
//   node tests/js/decode_gtfs_rt.cjs FILE.pb
"use strict";
const fs = require("node:fs");
const { transit_realtime: rt } = require("gtfs-realtime-bindings");

const file = process.argv[2];
if (!file) {
  console.error("usage: node decode_gtfs_rt.cjs FILE.pb");
  process.exit(2);
}
const msg = rt.FeedMessage.decode(fs.readFileSync(file));
const err = rt.FeedMessage.verify(msg);
if (err) {
  console.error("invalid FeedMessage: " + err);
  process.exit(1);
}
const obj = rt.FeedMessage.toObject(msg, { enums: String, longs: Number, defaults: false });
// Field presence matters (a carriage without data must carry -1, not leave it out).
for (const e of obj.entity || [])
  for (const c of (e.vehicle && e.vehicle.multiCarriageDetails) || [])
    c.hasOccupancyPercentage = Object.prototype.hasOwnProperty.call(c, "occupancyPercentage");
process.stdout.write(JSON.stringify(obj) + "\n");
