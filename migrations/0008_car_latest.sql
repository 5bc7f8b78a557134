-- paxsense fleet database, version 8: a car's latest summary and estimate in a row of their own.
-- The (car_id, id) indexes of version 6 cost one more index leaf page per car in every ingest
-- commit (two per upload, each rewritten into the WAL and again by the checkpoint); car_latest is
-- one small row per car, updated in the same transaction as the upload it points at.
CREATE TABLE car_latest (
  car_id       TEXT PRIMARY KEY REFERENCES cars(car_id),
  summary_id   INTEGER,
  estimate_id  INTEGER
) STRICT, WITHOUT ROWID;
INSERT INTO car_latest(car_id, summary_id, estimate_id)
  SELECT c.car_id,
         (SELECT max(s.id) FROM summaries s WHERE s.car_id = c.car_id),
         (SELECT max(e.id) FROM estimates e WHERE e.car_id = c.car_id)
  FROM cars c;
DROP INDEX summaries_car_latest;
DROP INDEX estimates_car_latest;
