-- paxsense fleet database, version 11: a device's token can be replaced while the device keeps its
-- id (its spooled summaries stay its own); the token it replaced goes on working until
-- previous_token_until_ms, so that the car's agent can take the new one without a gap.
ALTER TABLE devices ADD COLUMN previous_token_sha256 TEXT;
ALTER TABLE devices ADD COLUMN previous_token_until_ms INTEGER;
CREATE UNIQUE INDEX devices_previous_token ON devices(previous_token_sha256) WHERE previous_token_sha256 IS NOT NULL;
