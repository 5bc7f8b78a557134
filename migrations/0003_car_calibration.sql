-- paxsense fleet database, version 3: a car's calibration (JSON of common/estimate/calibration.hpp).
ALTER TABLE cars ADD COLUMN calibration TEXT;
