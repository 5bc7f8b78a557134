-- paxsense fleet database, version 1: cars, devices, API keys, trains, summaries.
-- Applied by server/store/migrations.cpp inside one transaction; PRAGMA user_version = 1 after.

CREATE TABLE cars (
  car_id      TEXT PRIMARY KEY,
  label       TEXT NOT NULL,
  car_class   TEXT NOT NULL,
  created_ms  INTEGER NOT NULL,
  retired_ms  INTEGER
) STRICT;

-- One active (not revoked) device per car; tokens are stored only as SHA-256 hex.
CREATE TABLE devices (
  device_id     TEXT PRIMARY KEY,
  car_id        TEXT NOT NULL REFERENCES cars(car_id),
  token_sha256  TEXT NOT NULL UNIQUE,
  created_ms    INTEGER NOT NULL,
  revoked_ms    INTEGER,
  last_seen_ms  INTEGER,
  agent_version TEXT,
  spool_depth   INTEGER,
  drops         INTEGER
) STRICT;
CREATE UNIQUE INDEX devices_one_active_per_car ON devices(car_id) WHERE revoked_ms IS NULL;

CREATE TABLE api_keys (
  key_id      TEXT PRIMARY KEY,
  key_sha256  TEXT NOT NULL UNIQUE,
  role        TEXT NOT NULL CHECK (role IN ('viewer', 'admin')),
  label       TEXT NOT NULL,
  created_ms  INTEGER NOT NULL,
  revoked_ms  INTEGER
) STRICT;

CREATE TABLE trains (
  train_id    TEXT PRIMARY KEY,
  updated_ms  INTEGER NOT NULL
) STRICT;

-- Consist in the direction of travel: position 1 is the leading car. A car is in one train.
CREATE TABLE train_cars (
  train_id  TEXT NOT NULL REFERENCES trains(train_id) ON DELETE CASCADE,
  position  INTEGER NOT NULL CHECK (position >= 1),
  car_id    TEXT NOT NULL UNIQUE REFERENCES cars(car_id),
  PRIMARY KEY (train_id, position)
) STRICT;

-- Every accepted summary, as its wire bytes plus the fields queries need. (device_id, seq) is
-- the idempotency key.
CREATE TABLE summaries (
  id             INTEGER PRIMARY KEY,
  device_id      TEXT NOT NULL REFERENCES devices(device_id),
  seq            INTEGER NOT NULL,
  car_id         TEXT NOT NULL REFERENCES cars(car_id),
  ride_seq       INTEGER NOT NULL,
  final          INTEGER NOT NULL,
  ride_start_ms  INTEGER NOT NULL,
  ride_end_ms    INTEGER NOT NULL,
  received_ms    INTEGER NOT NULL,
  n_avg          INTEGER NOT NULL,
  rms_mps2       REAL NOT NULL,
  wire           BLOB NOT NULL,
  UNIQUE (device_id, seq)
) STRICT;
CREATE INDEX summaries_car_time ON summaries(car_id, ride_end_ms);
