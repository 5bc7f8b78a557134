-- paxsense fleet database, version 5: credentials may expire. NULL: never.
ALTER TABLE api_keys ADD COLUMN expires_ms INTEGER;
ALTER TABLE devices ADD COLUMN expires_ms INTEGER;
