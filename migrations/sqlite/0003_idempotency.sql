-- Idempotent submission: a sweep created with an `Idempotency-Key` header records it, and a
-- retry with the same key finds the sweep instead of creating another.
ALTER TABLE sweeps ADD COLUMN idempotency_key TEXT;
CREATE UNIQUE INDEX sweeps_by_idempotency_key ON sweeps (idempotency_key);
