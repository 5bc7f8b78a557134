-- paxsense fleet database, version 2: passenger estimates, one per accepted summary.
CREATE TABLE estimates (
  id               INTEGER PRIMARY KEY,
  car_id           TEXT NOT NULL REFERENCES cars(car_id),
  device_id        TEXT NOT NULL REFERENCES devices(device_id),
  seq              INTEGER NOT NULL,
  ride_seq         INTEGER NOT NULL,
  final            INTEGER NOT NULL,
  ride_start_ms    INTEGER NOT NULL,
  ride_end_ms      INTEGER NOT NULL,
  computed_ms      INTEGER NOT NULL,
  passengers       REAL NOT NULL,
  passengers_low   REAL NOT NULL,
  passengers_high  REAL NOT NULL,
  load_percent     REAL NOT NULL,
  occupancy_status TEXT NOT NULL,
  speed_kmh        REAL NOT NULL,
  n_avg            INTEGER NOT NULL,
  UNIQUE (device_id, seq)
) STRICT;
CREATE INDEX estimates_car_time ON estimates(car_id, ride_end_ms);
