-- The throw metrics of a result whose case is a throw (a ball followed through every skip):
-- at most one row per result, absent for a single impact. A reused result brings its row
-- along, as it brings its metrics.
CREATE TABLE throw_results (
    result_id    INTEGER PRIMARY KEY REFERENCES results (id),
    skip_count   INTEGER NOT NULL,             -- impacts that skipped
    throw_range  REAL    NOT NULL,             -- m, first contact to last
    energy_left  REAL    NOT NULL,             -- mechanical energy at the end over that at release
    duration     REAL    NOT NULL,             -- s, release to the end
    end_reason   TEXT    NOT NULL CHECK (end_reason IN
                     ('sink', 'transitional', 'rolls', 'stopped', 'max-skips'))
);
