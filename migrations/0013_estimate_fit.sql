-- paxsense fleet database, version 13: how well the model explained each estimate's spectrum
-- (Estimate::deviance_per_bin, about 1 where the model holds; NULL for estimates made before)
-- and whether that was far enough above it to flag the estimate as a poor fit.
ALTER TABLE estimates ADD COLUMN deviance_per_bin REAL;
ALTER TABLE estimates ADD COLUMN poor_fit INTEGER NOT NULL DEFAULT 0;
