-- paxsense fleet database, version 10: each device's clock against the server's at its last
-- upload (its rides are timed by it), and whether its kernel held that clock as synchronised.
ALTER TABLE devices ADD COLUMN clock_offset_ms INTEGER;
ALTER TABLE devices ADD COLUMN clock_synced INTEGER;
