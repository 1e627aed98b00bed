-- migrations/sqlite/0006_throw_results.sql in Postgres types. The throw metrics of a result
-- whose case is a throw (a ball followed through every skip): at most one row per result,
-- absent for a single impact. A reused result brings its row along, as it brings its metrics.
CREATE TABLE throw_results (
    result_id    BIGINT           PRIMARY KEY REFERENCES results (id),
    skip_count   BIGINT           NOT NULL,  -- impacts that skipped
    throw_range  DOUBLE PRECISION NOT NULL,  -- m, first contact to last
    energy_left  DOUBLE PRECISION NOT NULL,  -- mechanical energy at the end over that at release
    duration     DOUBLE PRECISION NOT NULL,  -- s, release to the end
    end_reason   TEXT             NOT NULL CHECK (end_reason IN
                     ('sink', 'transitional', 'rolls', 'stopped', 'max-skips'))
);
