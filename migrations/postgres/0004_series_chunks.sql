-- A result's time series in pieces of at most 64 KiB of JSON text, in order (`seq` from 0),
-- so that a reader streams a long series piece by piece instead of loading it whole. The
-- series stored inline before (`results.time_series`) moves here as one piece.
CREATE TABLE series_chunks (
    result_id  BIGINT  NOT NULL REFERENCES results (id),
    seq        BIGINT  NOT NULL,
    body       TEXT    NOT NULL,
    PRIMARY KEY (result_id, seq)
);
INSERT INTO series_chunks (result_id, seq, body)
    SELECT id, 0, time_series FROM results WHERE time_series IS NOT NULL;
UPDATE results SET time_series = NULL;
