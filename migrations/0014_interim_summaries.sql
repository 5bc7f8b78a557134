-- paxsense fleet database, version 14: interim summaries deleted once their ride's final summary
-- is stored (Store::delete_superseded_interims; an interim summary is the ride so far, and the
-- final one holds the whole ride), and their estimates by retention
-- (Store::delete_interim_estimates_computed_before; final summaries' estimates are kept).
-- Building the indexes and the count reads both tables once.
--
-- The interim summaries by id: the rows that sweep has still to look at, so that it reads neither
-- the whole table nor a mark of its own.
CREATE INDEX summaries_interim ON summaries(id) WHERE final = 0;
-- Rows stored, kept by every write that adds or deletes summaries: with rows deleted from the
-- middle of the table its id range no longer tells, and COUNT(*) reads every row.
CREATE TABLE row_counts (
  name  TEXT PRIMARY KEY,
  n     INTEGER NOT NULL
) STRICT, WITHOUT ROWID;
INSERT INTO row_counts(name, n) SELECT 'summaries', COUNT(*) FROM summaries;
-- The estimates of interim summaries by id, oldest first: what retention deletes.
CREATE INDEX estimates_interim ON estimates(id) WHERE final = 0;
