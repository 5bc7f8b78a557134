-- paxsense fleet database, version 7: the rest of an agent's health, from its upload headers.
ALTER TABLE devices ADD COLUMN uptime_s INTEGER;
ALTER TABLE devices ADD COLUMN sensor_status TEXT;
ALTER TABLE devices ADD COLUMN dropped_samples INTEGER;
ALTER TABLE devices ADD COLUMN cpu_temp_c REAL;
