-- Reference outcomes and censored collision times: the same columns and meanings as
-- migrations/sqlite/0005_reference_and_censoring.sql, in Postgres types.
--
-- A case may carry the outcome a reference reports for the same impact (a paper's table, an
-- experiment) and where that outcome comes from; the case list, the phase maps and
-- `ricochet sweep` compare it with the computed outcome. The reference is not part of the
-- input hash: two cases that differ only in their reference are the same computation.
ALTER TABLE cases
    ADD COLUMN reference_outcome TEXT CHECK (reference_outcome IN ('skip', 'transitional', 'sink')),
    ADD COLUMN reference_source TEXT;

-- A run that ended while the sphere was still in contact with the water knows only a lower
-- bound of its collision time: t_c >= the stored value. Results stored before this column
-- existed are marked from their time series (the last sample's contact flag) where it was kept:
-- one piece each, as migration 0004 moved them.
ALTER TABLE results ADD COLUMN collision_time_censored BOOLEAN NOT NULL DEFAULT FALSE;
UPDATE results SET collision_time_censored = TRUE
    WHERE id IN (
        SELECT c.result_id FROM series_chunks c
        WHERE c.seq = 0 AND c.body LIKE '{%' AND (c.body::jsonb #>> '{series,contact,-1}') = '1'
          AND NOT EXISTS (SELECT 1 FROM series_chunks d WHERE d.result_id = c.result_id AND d.seq > 0));
