-- paxsense fleet database, version 4: lines (an ordered set of trains running on one route).
CREATE TABLE lines (
  line_id     TEXT PRIMARY KEY,
  name        TEXT NOT NULL,
  updated_ms  INTEGER NOT NULL
) STRICT;
CREATE TABLE line_trains (
  line_id   TEXT NOT NULL REFERENCES lines(line_id) ON DELETE CASCADE,
  train_id  TEXT NOT NULL UNIQUE REFERENCES trains(train_id) ON DELETE CASCADE,
  PRIMARY KEY (line_id, train_id)
) STRICT;
