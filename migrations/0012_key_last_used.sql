-- paxsense fleet database, version 12: when each API key was last used (to within
-- kKeyLastUsedStepMs, server/auth/auth.cpp), so that keys nobody uses can be found and revoked.
ALTER TABLE api_keys ADD COLUMN last_used_ms INTEGER;
