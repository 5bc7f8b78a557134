-- paxsense fleet database, version 9: a car's devices by index, for the lookups of one summary or
-- estimate by (car, seq). Those went through (car_id, ride_end_ms) and read every row of the car
-- (44 ms at 15 000 summaries per car); through the car's devices they use (device_id, seq).
CREATE INDEX devices_car ON devices(car_id);
