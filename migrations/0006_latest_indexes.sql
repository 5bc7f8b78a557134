-- paxsense fleet database, version 6: a car's latest summary and estimate by index.
-- "WHERE car_id = ? ORDER BY id DESC LIMIT 1" used (car_id, ride_end_ms) and sorted all of the
-- car's rows (1.8 ms per lookup at 2 500 rows per car, growing with history; bench/capacity/
-- growth_bench); with (car_id, id) it reads one index entry.
CREATE INDEX summaries_car_latest ON summaries(car_id, id);
CREATE INDEX estimates_car_latest ON estimates(car_id, id);
