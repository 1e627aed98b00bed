//! The Postgres store: one queue shared by workers on many hosts.
//!
//! The same tables and state machine as the SQLite store ([`super::sqlite`]), and the same
//! test suite. What differs is how writers are kept apart:
//!
//! - A claim is one short transaction: `SELECT ... ORDER BY priority DESC, id LIMIT 1
//!   FOR UPDATE OF c SKIP LOCKED` locks the next claimable case (a concurrent claimer skips
//!   the locked row and takes the next one instead of waiting), then the lease is written
//!   and the attempt recorded; the commit releases the row. So claimers never block each
//!   other and no case is leased twice.
//! - Every transition out of `running` is a single `UPDATE ... WHERE id = $1 AND
//!   lease_token = $2 AND state = 'running'`: the row lock serialises it against a
//!   concurrent rescue, and under READ COMMITTED the `WHERE` is re-checked on the row as
//!   the rescue left it, so a late worker's heartbeat or completion finds the token gone
//!   (fenced) instead of overwriting the rescued case.
//! - Rescue locks the expired rows with `FOR UPDATE SKIP LOCKED` (a row a heartbeat is
//!   renewing at that moment is skipped, not waited for) and is preceded by a cheap
//!   existence check, so the common case (nothing expired) costs one indexed read.
//! - Results are keyed by input hash with `ON CONFLICT DO NOTHING`: two identical cases
//!   completing at once store one result and both point at it.
//!
//! Durability: each case costs two durable commits (claim, completion), one WAL flush
//! (`fdatasync`, ~2.7 ms on the project's disk) each, which bounds one worker with a trivial
//! model at ~100 cases/s (concurrent workers share flushes). The store does not relax this;
//! a URL may (`options=-c synchronous_commit=off`): a server crash then forgets the last
//! transitions, whose cases the leases rescue and run again, still fenced (see README,
//! "Scale-out", for the figures).
//!
//! Times are the callers' `now` (see [`super`]); [`PostgresStore::now_ms`] is the database
//! server's clock as seen from this process, so every host stamps leases on one clock.
//!
//! The tables live in the connection's current schema: the first entry of `search_path`,
//! which a URL sets with `?options=-c%20search_path%3DNAME` (created if missing). Migrations
//! live in `migrations/postgres/` and run on open; sqlx holds an advisory lock while it
//! migrates, so many workers starting at once are safe.
use std::str::FromStr;
use std::sync::Arc;
use std::sync::atomic::{AtomicI64, Ordering};
use std::time::{Duration, Instant};

use sqlx::postgres::{PgConnectOptions, PgPoolOptions};
use sqlx::{ConnectOptions, Connection, PgConnection, PgPool, Row};

use super::rows::{self, case_row, sweep_summary, u32_of, u64_of};
use super::series_pieces;
use super::{
    CancelSummary, CaseDetail, CaseRow, Claim, DesignRow, HeartbeatAck, Lease, StateCounts, Store, StoreError,
    SweepCreated, SweepSummary, WorkerInfo, WorkerRow,
};
use crate::lease::{AfterFailure, CaseState, QueuePolicy, new_token};
use crate::model::CaseOutput;
use crate::sweep::ValidatedSweep;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../migrations/postgres");

/// Connections per process unless told otherwise: a worker slot uses one at a time (claim,
/// heartbeat, completion in turn), the worker heartbeat one more.
pub const DEFAULT_MAX_CONNECTIONS: u32 = 8;

/// How often the estimate of the database clock is refreshed.
const CLOCK_RESYNC: Duration = Duration::from_secs(60);

/// Round trips sampled per clock estimate (the shortest one wins).
const CLOCK_SAMPLES: usize = 5;

/// The database server's clock as seen from this process: `local + offset`, with the offset
/// measured NTP-style (the server's time against the midpoint of the round trip).
#[derive(Debug, Default)]
struct DbClock {
    /// Server clock minus local clock, ms.
    offset: AtomicI64,
    /// Local time of the last measurement, ms.
    synced_at: AtomicI64,
}

impl DbClock {
    fn now(&self) -> i64 {
        crate::lease::now_ms() + self.offset.load(Ordering::Relaxed)
    }

    /// Measures the offset; keeps the previous one if the database does not answer.
    async fn sync(&self, pool: &PgPool) -> Result<(), StoreError> {
        let mut best: Option<(Duration, i64)> = None;
        let mut conn = pool.acquire().await?;
        for _ in 0..CLOCK_SAMPLES {
            let t0 = Instant::now();
            let local0 = crate::lease::now_ms();
            let server: f64 = sqlx::query_scalar("SELECT (EXTRACT(EPOCH FROM clock_timestamp()) * 1000)::float8")
                .fetch_one(&mut *conn)
                .await?;
            let rtt = t0.elapsed();
            let mid = local0 as f64 + rtt.as_secs_f64() * 500.0;
            let offset = (server - mid).round() as i64;
            if best.is_none_or(|(r, _)| rtt < r) {
                best = Some((rtt, offset));
            }
        }
        if let Some((_, offset)) = best {
            self.offset.store(offset, Ordering::Relaxed);
            self.synced_at.store(crate::lease::now_ms(), Ordering::Relaxed);
        }
        Ok(())
    }

    fn stale(&self) -> bool {
        crate::lease::now_ms() - self.synced_at.load(Ordering::Relaxed) > CLOCK_RESYNC.as_millis() as i64
    }
}

/// The Postgres store (cheap to clone: the pool and the clock are shared).
#[derive(Debug, Clone)]
pub struct PostgresStore {
    pool: PgPool,
    policy: QueuePolicy,
    clock: Arc<DbClock>,
}

impl PostgresStore {
    /// Connects to `url` (`postgres://USER@HOST:PORT/DB`, optionally
    /// `?options=-c%20search_path%3DSCHEMA`) with up to [`DEFAULT_MAX_CONNECTIONS`]
    /// connections and runs the migrations.
    pub async fn open(url: &str, policy: QueuePolicy) -> Result<PostgresStore, StoreError> {
        PostgresStore::open_with(url, policy, DEFAULT_MAX_CONNECTIONS).await
    }

    /// As [`PostgresStore::open`], with at most `max_connections` connections (opened as
    /// needed, closed after 10 idle minutes).
    pub async fn open_with(url: &str, policy: QueuePolicy, max_connections: u32) -> Result<PostgresStore, StoreError> {
        let options = PgConnectOptions::from_str(url).map_err(|e| StoreError::BadUrl {
            url: url.to_owned(),
            reason: e.to_string(),
        })?;
        ensure_schema(&options).await?;
        let pool = PgPoolOptions::new()
            .max_connections(max_connections.max(1))
            .min_connections(0)
            .acquire_timeout(Duration::from_secs(60))
            .connect_with(options)
            .await?;
        MIGRATOR.run(&pool).await?;
        let clock = Arc::new(DbClock::default());
        clock.sync(&pool).await?;
        Ok(PostgresStore { pool, policy, clock })
    }

    /// Server clock minus this host's clock, ms, as last measured.
    pub fn clock_offset_ms(&self) -> i64 {
        self.clock.offset.load(Ordering::Relaxed)
    }

    /// The connection pool (for checks that go behind the store, such as the tests').
    pub fn pool(&self) -> &PgPool {
        &self.pool
    }

    /// Closes the pool.
    pub async fn close(&self) {
        self.pool.close().await;
    }

    async fn resync_if_stale(&self) {
        if self.clock.stale()
            && let Err(e) = self.clock.sync(&self.pool).await
        {
            tracing::warn!("could not read the database clock (keeping the last offset): {e}");
        }
    }
}

/// Creates the schema `search_path` names first, if the connection has no current schema
/// (`current_schema()` is NULL when none of `search_path` exists).
async fn ensure_schema(options: &PgConnectOptions) -> Result<(), StoreError> {
    let mut conn = options.connect().await?;
    let current: Option<String> = sqlx::query_scalar("SELECT current_schema()")
        .fetch_one(&mut conn)
        .await?;
    if current.is_none() {
        let path: String = sqlx::query_scalar("SELECT current_setting('search_path')")
            .fetch_one(&mut conn)
            .await?;
        let first = path
            .split(',')
            .map(|s| s.trim().trim_matches('"'))
            .find(|s| !s.is_empty() && *s != "$user")
            .ok_or_else(|| StoreError::Corrupt(format!("search_path {path:?} names no schema to create the queue in")))?
            .to_owned();
        tracing::info!(schema = %first, "creating the queue's schema");
        sqlx::query(&format!("CREATE SCHEMA IF NOT EXISTS {}", quote_ident(&first)))
            .execute(&mut conn)
            .await?;
    }
    conn.close().await?;
    Ok(())
}

/// An SQL identifier, double-quoted.
pub(crate) fn quote_ident(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// Rescues expired leases; returns how many. Its own short transaction.
async fn rescue(pool: &PgPool, policy: &QueuePolicy, now: i64) -> Result<u64, StoreError> {
    // The common case, nothing expired, without a transaction.
    let any: bool =
        sqlx::query_scalar("SELECT EXISTS (SELECT 1 FROM cases WHERE state = 'running' AND lease_expires_at < $1)")
            .bind(now)
            .fetch_one(pool)
            .await?;
    if !any {
        return Ok(0);
    }
    let mut tx = pool.begin().await?;
    let expired = sqlx::query(
        "SELECT id, attempt, max_attempts, cancel_requested, lease_token FROM cases
         WHERE state = 'running' AND lease_expires_at < $1 FOR UPDATE SKIP LOCKED",
    )
    .bind(now)
    .fetch_all(&mut *tx)
    .await?;
    for row in &expired {
        let id: i64 = row.get("id");
        let attempt = u32_of(row.get("attempt"));
        let max_attempts = u32_of(row.get("max_attempts"));
        let cancel: bool = row.get("cancel_requested");
        let token: Option<String> = row.get("lease_token");
        let error = format!("attempt {attempt}: lease expired (no heartbeat); the worker is presumed dead");
        let (state, available_at, finished) = if cancel {
            (CaseState::Cancelled, now, Some(now))
        } else {
            match policy.after_failure(attempt, max_attempts, false, now) {
                AfterFailure::Retryable { available_at } => (CaseState::Retryable, available_at, None),
                AfterFailure::Discarded => (CaseState::Discarded, now, Some(now)),
            }
        };
        tracing::warn!(case_id = id, attempt, "rescued expired lease: now {}", state.as_str());
        sqlx::query(
            "UPDATE cases SET state = $1, available_at = $2, lease_token = NULL, lease_expires_at = NULL,
               worker = NULL, last_error = $3, finished_at = $4 WHERE id = $5",
        )
        .bind(state.as_str())
        .bind(available_at)
        .bind(&error)
        .bind(finished)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        sqlx::query(
            "UPDATE attempts SET finished_at = $1, outcome = 'lease_expired', error = $2
             WHERE case_id = $3 AND lease_token = $4 AND finished_at IS NULL",
        )
        .bind(now)
        .bind(&error)
        .bind(id)
        .bind(token)
        .execute(&mut *tx)
        .await?;
    }
    tx.commit().await?;
    Ok(expired.len() as u64)
}

/// Closes the open attempt row of a lease.
async fn end_attempt(
    conn: &mut PgConnection,
    lease: &Lease,
    outcome: &str,
    error: Option<&str>,
    now: i64,
) -> Result<(), StoreError> {
    sqlx::query(
        "UPDATE attempts SET finished_at = $1, outcome = $2, error = $3
         WHERE case_id = $4 AND lease_token = $5 AND finished_at IS NULL",
    )
    .bind(now)
    .bind(outcome)
    .bind(error)
    .bind(lease.case_id)
    .bind(&lease.token)
    .execute(&mut *conn)
    .await?;
    Ok(())
}

const CASE_COLUMNS: &str = "c.id, c.sweep_id, c.ordinal, c.state, c.attempt, c.v0, c.beta, c.shear_modulus, c.rigid,
    c.input_hash, c.reused, c.cancel_requested, c.worker, c.last_error, c.available_at, c.started_at, c.finished_at,
    c.reference_outcome, c.reference_source,
    r.outcome, r.energy_ratio, r.collision_time, r.collision_time_censored, r.deformation_time, r.exit_speed,
    r.exit_angle, r.max_aspect_ratio, r.wall_time, r.solver_version";

const SWEEP_SUMMARY: &str = "SELECT s.id, s.name, s.priority, s.max_attempts, s.created_at, s.cancelled_at,
    COUNT(c.id) FILTER (WHERE c.state = 'queued') AS n_queued,
    COUNT(c.id) FILTER (WHERE c.state = 'running') AS n_running,
    COUNT(c.id) FILTER (WHERE c.state = 'completed') AS n_completed,
    COUNT(c.id) FILTER (WHERE c.state = 'retryable') AS n_retryable,
    COUNT(c.id) FILTER (WHERE c.state = 'discarded') AS n_discarded,
    COUNT(c.id) FILTER (WHERE c.state = 'cancelled') AS n_cancelled,
    COUNT(c.id) FILTER (WHERE c.reused) AS n_reused,
    MIN(c.started_at) AS started_at,
    CASE WHEN COUNT(c.id) > 0 AND COUNT(c.id) FILTER (WHERE c.state IN ('queued', 'running', 'retryable')) = 0
         THEN MAX(c.finished_at) END AS finished_at,
    COALESCE(SUM(r.wall_time) FILTER (WHERE NOT c.reused), 0.0::float8) AS compute_time,
    AVG(r.wall_time) FILTER (WHERE NOT c.reused) AS mean_case_time,
    COUNT(c.id) FILTER (WHERE c.reference_outcome IS NOT NULL) AS n_reference,
    COUNT(c.id) FILTER (WHERE c.reference_outcome IS NOT NULL AND c.state = 'completed' AND r.outcome IS NOT NULL)
      AS n_compared,
    COUNT(c.id) FILTER (WHERE c.state = 'completed' AND c.reference_outcome = r.outcome) AS n_agree
    FROM sweeps s LEFT JOIN cases c ON c.sweep_id = s.id LEFT JOIN results r ON r.id = c.result_id";

fn not_found_sweep(id: i64) -> StoreError {
    StoreError::NotFound { what: "sweep", id }
}

impl Store for PostgresStore {
    fn policy(&self) -> QueuePolicy {
        self.policy
    }

    fn now_ms(&self) -> i64 {
        self.clock.now()
    }

    async fn create_sweep(&self, sweep: &ValidatedSweep, now: i64) -> Result<SweepCreated, StoreError> {
        let spec = serde_json::to_string(&sweep.spec).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        let hashes: Vec<String> = sweep.cases.iter().map(|c| c.input_hash.clone()).collect();
        let mut tx = self.pool.begin().await?;
        // With a key, a concurrent submission of the same key waits on the unique index and
        // then inserts nothing; the sweep it made is looked up instead.
        let inserted: Option<i64> = sqlx::query_scalar(
            "INSERT INTO sweeps (name, spec, priority, max_attempts, created_at, idempotency_key)
             VALUES ($1, $2, $3, $4, $5, $6)
             ON CONFLICT (idempotency_key) DO NOTHING
             RETURNING id",
        )
        .bind(&sweep.spec.name)
        .bind(&spec)
        .bind(i64::from(sweep.spec.priority))
        .bind(i64::from(sweep.max_attempts))
        .bind(now)
        .bind(&sweep.idempotency_key)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(id) = inserted else {
            tx.rollback().await?;
            let key = sweep.idempotency_key.clone().unwrap_or_default();
            let row = sqlx::query(
                "SELECT s.id, s.spec, (SELECT COUNT(*) FROM cases c WHERE c.sweep_id = s.id) AS n,
                   (SELECT COUNT(*) FROM cases c WHERE c.sweep_id = s.id AND c.reused) AS r
                 FROM sweeps s WHERE s.idempotency_key = $1",
            )
            .bind(&key)
            .fetch_one(&self.pool)
            .await?;
            let id: i64 = row.get("id");
            if row.get::<String, _>("spec") != spec {
                return Err(StoreError::KeyReused { key, id });
            }
            return Ok(SweepCreated {
                id,
                cases: u64_of(row.get::<i64, _>("n")),
                reused: u64_of(row.get::<i64, _>("r")),
                replayed: true,
            });
        };
        // All cases in one statement: arrays unnested into rows, each joined with the stored
        // result of its input hash (if any), which completes it at once by reuse.
        let n = sweep.cases.len();
        let mut ordinals = Vec::with_capacity(n);
        let mut inputs = Vec::with_capacity(n);
        let mut v0s = Vec::with_capacity(n);
        let mut betas = Vec::with_capacity(n);
        let mut moduli: Vec<Option<f64>> = Vec::with_capacity(n);
        let mut rigids = Vec::with_capacity(n);
        let mut ref_outcomes: Vec<Option<&str>> = Vec::with_capacity(n);
        let mut ref_sources: Vec<Option<&str>> = Vec::with_capacity(n);
        for (ordinal, c) in sweep.cases.iter().enumerate() {
            ordinals.push(ordinal as i64);
            inputs.push(c.input.clone());
            v0s.push(c.case.v0);
            betas.push(c.case.beta);
            moduli.push(if c.case.rigid { None } else { c.case.shear_modulus });
            rigids.push(c.case.rigid);
            ref_outcomes.push(c.reference.as_ref().map(|r| r.outcome.name()));
            ref_sources.push(c.reference.as_ref().map(|r| r.source.as_str()));
        }
        let reused: i64 = sqlx::query_scalar(
            "WITH inserted AS (
               INSERT INTO cases (sweep_id, ordinal, state, priority, input, input_hash, v0, beta, shear_modulus,
                 rigid, max_attempts, available_at, result_id, reused, finished_at, reference_outcome, reference_source)
               SELECT $1, k.ordinal, CASE WHEN r.id IS NULL THEN 'queued' ELSE 'completed' END, $2, k.input, k.hash,
                 k.v0, k.beta, k.g, k.rigid, $3, $4, r.id, r.id IS NOT NULL, CASE WHEN r.id IS NOT NULL THEN $4::bigint END,
                 k.ref_outcome, k.ref_source
               FROM UNNEST($5::bigint[], $6::text[], $7::text[], $8::float8[], $9::float8[], $10::float8[], $11::bool[],
                   $12::text[], $13::text[])
                 AS k (ordinal, input, hash, v0, beta, g, rigid, ref_outcome, ref_source)
               LEFT JOIN results r ON r.input_hash = k.hash
               ORDER BY k.ordinal
               RETURNING reused)
             SELECT COUNT(*) FILTER (WHERE reused) FROM inserted",
        )
        .bind(id)
        .bind(i64::from(sweep.spec.priority))
        .bind(i64::from(sweep.max_attempts))
        .bind(now)
        .bind(&ordinals)
        .bind(&inputs)
        .bind(&hashes)
        .bind(&v0s)
        .bind(&betas)
        .bind(&moduli)
        .bind(&rigids)
        .bind(&ref_outcomes)
        .bind(&ref_sources)
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(SweepCreated {
            id,
            cases: n as u64,
            reused: u64_of(reused),
            replayed: false,
        })
    }

    async fn claim(&self, worker: &str, now: i64) -> Result<Option<Claim>, StoreError> {
        self.resync_if_stale().await;
        rescue(&self.pool, &self.policy, now).await?;
        let mut tx = self.pool.begin().await?;
        loop {
            // The next claimable case, locked; rows other claimers hold are skipped.
            let Some(row) = sqlx::query(
                "SELECT c.id, c.sweep_id, c.attempt, c.input, c.input_hash, r.id AS result_id
                 FROM cases c LEFT JOIN results r ON r.input_hash = c.input_hash
                 WHERE c.state IN ('queued', 'retryable') AND c.available_at <= $1
                 ORDER BY c.priority DESC, c.id ASC LIMIT 1 FOR UPDATE OF c SKIP LOCKED",
            )
            .bind(now)
            .fetch_optional(&mut *tx)
            .await?
            else {
                tx.commit().await?;
                return Ok(None);
            };
            let id: i64 = row.get("id");
            if let Some(result_id) = row.get::<Option<i64>, _>("result_id") {
                // An identical case finished since this one was queued: reuse its result.
                sqlx::query(
                    "UPDATE cases SET state = 'completed', result_id = $1, reused = TRUE, finished_at = $2,
                       last_error = NULL WHERE id = $3",
                )
                .bind(result_id)
                .bind(now)
                .bind(id)
                .execute(&mut *tx)
                .await?;
                continue;
            }
            let token = new_token();
            let attempt = u32_of(row.get::<i64, _>("attempt")) + 1;
            let expires = now + self.policy.lease_ms();
            sqlx::query(
                "WITH leased AS (
                   UPDATE cases SET state = 'running', attempt = $1, lease_token = $2, lease_expires_at = $3,
                     worker = $4, started_at = COALESCE(started_at, $5) WHERE id = $6 RETURNING id)
                 INSERT INTO attempts (case_id, attempt, worker, lease_token, started_at)
                 SELECT id, $1, $4, $2, $5 FROM leased",
            )
            .bind(i64::from(attempt))
            .bind(&token)
            .bind(expires)
            .bind(worker)
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
            tx.commit().await?;
            return Ok(Some(Claim {
                lease: Lease { case_id: id, token },
                sweep_id: row.get("sweep_id"),
                attempt,
                input: row.get("input"),
                input_hash: row.get("input_hash"),
                lease_expires_at: expires,
            }));
        }
    }

    async fn heartbeat(&self, lease: &Lease, now: i64) -> Result<HeartbeatAck, StoreError> {
        let cancel: Option<bool> = sqlx::query_scalar(
            "UPDATE cases SET lease_expires_at = $1 WHERE id = $2 AND lease_token = $3 AND state = 'running'
             RETURNING cancel_requested",
        )
        .bind(now + self.policy.lease_ms())
        .bind(lease.case_id)
        .bind(&lease.token)
        .fetch_optional(&self.pool)
        .await?;
        match cancel {
            Some(c) => Ok(HeartbeatAck { cancel_requested: c }),
            None => Err(StoreError::LeaseLost { case_id: lease.case_id }),
        }
    }

    async fn complete(&self, lease: &Lease, output: &CaseOutput, now: i64) -> Result<(), StoreError> {
        let series = output.time_series.as_ref().map(|v| v.to_string());
        let m = &output.metrics;
        let mut tx = self.pool.begin().await?;
        let hash: Option<String> = sqlx::query_scalar(
            "UPDATE cases SET state = 'completed', lease_token = NULL, lease_expires_at = NULL, finished_at = $1,
               last_error = NULL WHERE id = $2 AND lease_token = $3 AND state = 'running' RETURNING input_hash",
        )
        .bind(now)
        .bind(lease.case_id)
        .bind(&lease.token)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(hash) = hash else {
            return Err(StoreError::LeaseLost { case_id: lease.case_id });
        };
        // Another identical case may have stored this hash first: keep that one. (Under READ
        // COMMITTED the conflict check waits for a concurrent insert of the same hash, and the
        // next statement sees whichever row won.)
        let inserted: Option<i64> = sqlx::query_scalar(
            "INSERT INTO results (input_hash, solver_version, outcome, energy_ratio, collision_time,
               collision_time_censored, deformation_time, exit_speed, exit_angle, max_aspect_ratio, wall_time,
               created_at)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12) ON CONFLICT (input_hash) DO NOTHING
             RETURNING id",
        )
        .bind(&hash)
        .bind(&output.solver_version)
        .bind(m.outcome.name())
        .bind(m.energy_ratio)
        .bind(m.collision_time)
        .bind(m.collision_time_censored)
        .bind(m.deformation_time)
        .bind(m.exit_speed)
        .bind(m.exit_angle)
        .bind(m.max_aspect_ratio)
        .bind(output.wall_time)
        .bind(now)
        .fetch_optional(&mut *tx)
        .await?;
        if let (Some(result_id), Some(text)) = (inserted, &series) {
            for (seq, piece) in series_pieces(text).enumerate() {
                sqlx::query("INSERT INTO series_chunks (result_id, seq, body) VALUES ($1, $2, $3)")
                    .bind(result_id)
                    .bind(seq as i64)
                    .bind(piece)
                    .execute(&mut *tx)
                    .await?;
            }
        }
        if let (Some(result_id), Some(t)) = (inserted, &output.throw) {
            sqlx::query(
                "INSERT INTO throw_results (result_id, skip_count, throw_range, energy_left, duration, end_reason)
                 VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(result_id)
            .bind(i64::from(t.skip_count))
            .bind(t.range)
            .bind(t.energy_left)
            .bind(t.duration)
            .bind(&t.end)
            .execute(&mut *tx)
            .await?;
        }
        let linked =
            sqlx::query("UPDATE cases SET result_id = r.id FROM results r WHERE r.input_hash = $1 AND cases.id = $2")
                .bind(&hash)
                .bind(lease.case_id)
                .execute(&mut *tx)
                .await?;
        if linked.rows_affected() == 0 {
            return Err(StoreError::Corrupt(format!("result for {hash} vanished")));
        }
        end_attempt(&mut tx, lease, "completed", None, now).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn fail(&self, lease: &Lease, error: &str, permanent: bool, now: i64) -> Result<AfterFailure, StoreError> {
        let mut tx = self.pool.begin().await?;
        let row = sqlx::query(
            "SELECT attempt, max_attempts FROM cases WHERE id = $1 AND lease_token = $2 AND state = 'running'
             FOR UPDATE",
        )
        .bind(lease.case_id)
        .bind(&lease.token)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = row else {
            return Err(StoreError::LeaseLost { case_id: lease.case_id });
        };
        let attempt = u32_of(row.get("attempt"));
        let after = self
            .policy
            .after_failure(attempt, u32_of(row.get("max_attempts")), permanent, now);
        let (state, available_at, finished) = match after {
            AfterFailure::Retryable { available_at } => (CaseState::Retryable, available_at, None),
            AfterFailure::Discarded => (CaseState::Discarded, now, Some(now)),
        };
        sqlx::query(
            "UPDATE cases SET state = $1, available_at = $2, lease_token = NULL, lease_expires_at = NULL,
               worker = NULL, last_error = $3, finished_at = $4 WHERE id = $5",
        )
        .bind(state.as_str())
        .bind(available_at)
        .bind(error)
        .bind(finished)
        .bind(lease.case_id)
        .execute(&mut *tx)
        .await?;
        end_attempt(&mut tx, lease, "failed", Some(error), now).await?;
        tx.commit().await?;
        Ok(after)
    }

    async fn release(&self, lease: &Lease, now: i64) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE cases SET
               state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END,
               finished_at = CASE WHEN cancel_requested THEN $1::bigint END,
               attempt = attempt - 1, lease_token = NULL, lease_expires_at = NULL, worker = NULL, available_at = $1
             WHERE id = $2 AND lease_token = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.case_id)
        .bind(&lease.token)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            return Err(StoreError::LeaseLost { case_id: lease.case_id });
        }
        end_attempt(&mut tx, lease, "released", Some("handed back at worker shutdown"), now).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn mark_cancelled(&self, lease: &Lease, now: i64) -> Result<(), StoreError> {
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE cases SET state = 'cancelled', finished_at = $1, lease_token = NULL, lease_expires_at = NULL,
               worker = NULL WHERE id = $2 AND lease_token = $3 AND state = 'running'",
        )
        .bind(now)
        .bind(lease.case_id)
        .bind(&lease.token)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() == 0 {
            return Err(StoreError::LeaseLost { case_id: lease.case_id });
        }
        end_attempt(&mut tx, lease, "cancelled", None, now).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn rescue_expired(&self, now: i64) -> Result<u64, StoreError> {
        rescue(&self.pool, &self.policy, now).await
    }

    async fn cancel_sweep(&self, sweep_id: i64, now: i64) -> Result<CancelSummary, StoreError> {
        let mut tx = self.pool.begin().await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, $1) WHERE id = $2")
            .bind(now)
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Err(not_found_sweep(sweep_id));
        }
        // A case a claimer holds locked is waited for, then re-checked: it is running by then
        // and the next statement flags it.
        let cancelled = sqlx::query(
            "UPDATE cases SET state = 'cancelled', finished_at = $1
             WHERE sweep_id = $2 AND state IN ('queued', 'retryable')",
        )
        .bind(now)
        .bind(sweep_id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let stopping =
            sqlx::query("UPDATE cases SET cancel_requested = TRUE WHERE sweep_id = $1 AND state = 'running'")
                .bind(sweep_id)
                .execute(&mut *tx)
                .await?
                .rows_affected();
        tx.commit().await?;
        Ok(CancelSummary { cancelled, stopping })
    }

    async fn retry_sweep(&self, sweep_id: i64, now: i64) -> Result<u64, StoreError> {
        let mut tx = self.pool.begin().await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = NULL WHERE id = $1")
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Err(not_found_sweep(sweep_id));
        }
        let n = sqlx::query(
            "UPDATE cases SET state = 'queued', attempt = 0, cancel_requested = FALSE, available_at = $1,
               last_error = NULL, finished_at = NULL WHERE sweep_id = $2 AND state IN ('discarded', 'cancelled')",
        )
        .bind(now)
        .bind(sweep_id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(n)
    }

    async fn list_sweeps(&self) -> Result<Vec<SweepSummary>, StoreError> {
        let rows = sqlx::query(&format!("{SWEEP_SUMMARY} GROUP BY s.id ORDER BY s.id DESC"))
            .fetch_all(&self.pool)
            .await?;
        Ok(rows.iter().map(sweep_summary).collect())
    }

    async fn sweep(&self, sweep_id: i64) -> Result<SweepSummary, StoreError> {
        let row = sqlx::query(&format!("{SWEEP_SUMMARY} WHERE s.id = $1 GROUP BY s.id"))
            .bind(sweep_id)
            .fetch_optional(&self.pool)
            .await?;
        row.as_ref().map(sweep_summary).ok_or(not_found_sweep(sweep_id))
    }

    async fn cases(&self, sweep_id: i64) -> Result<Vec<CaseRow>, StoreError> {
        let exists: Option<i64> = sqlx::query_scalar("SELECT id FROM sweeps WHERE id = $1")
            .bind(sweep_id)
            .fetch_optional(&self.pool)
            .await?;
        if exists.is_none() {
            return Err(not_found_sweep(sweep_id));
        }
        let rows = sqlx::query(&format!(
            "SELECT {CASE_COLUMNS} FROM cases c LEFT JOIN results r ON r.id = c.result_id
             WHERE c.sweep_id = $1 ORDER BY c.ordinal"
        ))
        .bind(sweep_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(case_row).collect()
    }

    async fn design_rows(&self, sweep_id: i64) -> Result<Vec<DesignRow>, StoreError> {
        // As for the cases, a sweep without completed cases is an empty list, an unknown one
        // is not found.
        self.sweep(sweep_id).await?;
        let rows = sqlx::query(&format!(
            "{} WHERE c.sweep_id = $1 AND c.state = 'completed' ORDER BY c.ordinal",
            rows::DESIGN_ROWS
        ))
        .bind(sweep_id)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows.iter().map(rows::design_row).collect())
    }

    async fn case_head(&self, case_id: i64) -> Result<(CaseDetail, Option<i64>), StoreError> {
        let row = sqlx::query(&format!(
            "SELECT {CASE_COLUMNS}, c.input, c.result_id AS series_of,
               EXISTS (SELECT 1 FROM series_chunks s WHERE s.result_id = c.result_id) AS has_series
             FROM cases c LEFT JOIN results r ON r.id = c.result_id WHERE c.id = $1"
        ))
        .bind(case_id)
        .fetch_optional(&self.pool)
        .await?
        .ok_or(StoreError::NotFound {
            what: "case",
            id: case_id,
        })?;
        let attempts = sqlx::query(
            "SELECT attempt, worker, started_at, finished_at, outcome, error FROM attempts WHERE case_id = $1
             ORDER BY id",
        )
        .bind(case_id)
        .fetch_all(&self.pool)
        .await?;
        rows::case_head(case_id, &row, &attempts)
    }

    async fn series_chunks(&self, result_id: i64, from: i64, count: i64) -> Result<Vec<String>, StoreError> {
        Ok(sqlx::query_scalar(
            "SELECT body FROM series_chunks WHERE result_id = $1 AND seq >= $2 ORDER BY seq LIMIT $3",
        )
        .bind(result_id)
        .bind(from)
        .bind(count)
        .fetch_all(&self.pool)
        .await?)
    }

    async fn queue_counts(&self) -> Result<StateCounts, StoreError> {
        let rows = sqlx::query("SELECT state, COUNT(*) AS n FROM cases GROUP BY state")
            .fetch_all(&self.pool)
            .await?;
        let mut c = StateCounts::default();
        for r in rows {
            let n = u64_of(r.get("n"));
            let state: String = r.get("state");
            match CaseState::parse(&state) {
                Some(CaseState::Queued) => c.queued = n,
                Some(CaseState::Running) => c.running = n,
                Some(CaseState::Completed) => c.completed = n,
                Some(CaseState::Retryable) => c.retryable = n,
                Some(CaseState::Discarded) => c.discarded = n,
                Some(CaseState::Cancelled) => c.cancelled = n,
                None => return Err(StoreError::Corrupt(format!("unknown case state {state:?}"))),
            }
        }
        Ok(c)
    }

    async fn register_worker(&self, info: &WorkerInfo, now: i64) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO workers (id, host, pid, slots, job, version, started_at, last_seen)
             VALUES ($1, $2, $3, $4, $5, $6, $7, $7)
             ON CONFLICT (id) DO UPDATE SET host = excluded.host, pid = excluded.pid, slots = excluded.slots,
               job = excluded.job, version = excluded.version, started_at = excluded.started_at,
               last_seen = excluded.last_seen, stopped_at = NULL",
        )
        .bind(&info.id)
        .bind(&info.host)
        .bind(i64::from(info.pid))
        .bind(i64::from(info.slots))
        .bind(&info.job)
        .bind(&info.version)
        .bind(now)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn worker_seen(&self, id: &str, now: i64) -> Result<bool, StoreError> {
        let done = sqlx::query("UPDATE workers SET last_seen = $1 WHERE id = $2")
            .bind(now)
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(done.rows_affected() > 0)
    }

    async fn worker_stopped(&self, id: &str, now: i64) -> Result<(), StoreError> {
        sqlx::query("UPDATE workers SET last_seen = $1, stopped_at = $1 WHERE id = $2")
            .bind(now)
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    async fn list_workers(&self, seen_after: i64) -> Result<Vec<WorkerRow>, StoreError> {
        let mut workers: Vec<WorkerRow> = sqlx::query(&rows::workers_query("$1"))
            .bind(seen_after)
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(rows::worker_row)
            .collect();
        let running = sqlx::query(rows::RUNNING_CASES)
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(rows::running_case)
            .collect();
        super::attach_running(&mut workers, running);
        Ok(workers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::scratch_schema::{ScratchSchema, test_postgres_url};

    /// A store in a schema of its own, dropped with the guard.
    async fn fresh() -> (ScratchSchema, PostgresStore) {
        let schema = ScratchSchema::create(&test_postgres_url()).await;
        let store = PostgresStore::open(schema.url(), crate::store::suite::POLICY)
            .await
            .unwrap();
        (schema, store)
    }

    crate::store_suite!(fresh);

    /// A database written before the series pieces existed (its series inline in
    /// `results`) keeps its series through the migration.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_migration_moves_inline_series_to_pieces() {
        use crate::store::suite::{INLINE_SERIES_ROWS, SERIES_PIECES_MIGRATION, inline_series_moved_to_pieces};
        let schema = ScratchSchema::create(&test_postgres_url()).await;
        let before = sqlx::migrate::Migrator {
            migrations: std::borrow::Cow::Owned(MIGRATOR.migrations[..SERIES_PIECES_MIGRATION - 1].to_vec()),
            ..sqlx::migrate::Migrator::DEFAULT
        };
        let options = PgConnectOptions::from_str(schema.url()).unwrap();
        ensure_schema(&options).await.unwrap();
        let pool = PgPoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .unwrap();
        before.run(&pool).await.unwrap();
        for sql in INLINE_SERIES_ROWS {
            // The ids are identity columns (`GENERATED ALWAYS`): the rows name theirs.
            let sql = sql.replacen("VALUES (", "OVERRIDING SYSTEM VALUE VALUES (", 1);
            sqlx::query(&sql).execute(&pool).await.unwrap();
        }
        pool.close().await;
        let store = PostgresStore::open(schema.url(), crate::store::suite::POLICY)
            .await
            .unwrap();
        inline_series_moved_to_pieces(&store).await;
        store.close().await;
    }

    /// Two stores (two processes' worth of pools) claiming concurrently never lease one
    /// case twice: `FOR UPDATE SKIP LOCKED` hands each claimer a different row.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn two_pools_on_one_queue_never_share_a_case() {
        let (schema, a) = fresh().await;
        let b = PostgresStore::open(schema.url(), crate::store::suite::POLICY)
            .await
            .unwrap();
        crate::store::suite::concurrent_claims_are_exclusive_across(&a, &b).await;
    }

    /// The estimated database clock agrees with the server's `clock_timestamp()` read
    /// afterwards: the server's reading lies in [before, after] of the estimate, widened by
    /// the 1 ms rounding of each and 5 ms of scheduling slack. (Here client and server share a
    /// host, so the offset itself is near 0; the check is on the mechanism.)
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_clock_is_the_databases() {
        let (_schema, s) = fresh().await;
        let before = s.now_ms();
        let server: f64 = sqlx::query_scalar("SELECT (EXTRACT(EPOCH FROM clock_timestamp()) * 1000)::float8")
            .fetch_one(s.pool())
            .await
            .unwrap();
        let after = s.now_ms();
        assert!(
            (before - 6) as f64 <= server && server <= (after + 6) as f64,
            "estimate [{before}, {after}] vs server {server} (offset {} ms)",
            s.clock_offset_ms()
        );
    }

    /// A URL naming a schema that does not exist gets it created, and the queue's tables
    /// land in it (not in `public`).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_search_path_schema_is_created_and_used() {
        let schema = ScratchSchema::create(&test_postgres_url()).await;
        let inner = format!("{}_inner", schema.name());
        let url = crate::store::scratch_schema::with_search_path(&test_postgres_url(), &inner);
        let s = PostgresStore::open(&url, crate::store::suite::POLICY).await.unwrap();
        let tables: Vec<String> = sqlx::query_scalar(
            "SELECT table_name::text FROM information_schema.tables WHERE table_schema = $1 ORDER BY 1",
        )
        .bind(&inner)
        .fetch_all(s.pool())
        .await
        .unwrap();
        s.close().await;
        let mut admin = PgConnection::connect(&test_postgres_url()).await.unwrap();
        sqlx::query(&format!("DROP SCHEMA {} CASCADE", quote_ident(&inner)))
            .execute(&mut admin)
            .await
            .unwrap();
        for t in ["_sqlx_migrations", "attempts", "cases", "results", "sweeps", "workers"] {
            assert!(tables.iter().any(|x| x == t), "{t} missing from {tables:?}");
        }
    }
}
