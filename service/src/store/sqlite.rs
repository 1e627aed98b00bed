//! The SQLite store: the embedded default.
//!
//! - WAL journal (readers never block the writer), `synchronous = NORMAL`, a busy timeout
//!   so that several processes (a server and `ricochet worker`s on one host) wait for the
//!   lock instead of failing.
//! - One writer: all writes of a process go through a pool of exactly one connection;
//!   reads use a separate pool.
//! - Every multi-statement write runs in `BEGIN IMMEDIATE`, which takes the database's write
//!   lock at the start: a claim reads and updates the queue under that lock, so no two
//!   workers, in this process or another, can lease the same case, and no transaction can
//!   deadlock upgrading a read lock.
//!
//! Migrations live in `migrations/sqlite/` and run on open.
use std::str::FromStr;
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Row, SqliteConnection, SqlitePool};

use super::rows::{self, case_row, sweep_summary, u32_of, u64_of};
use super::series_pieces;
use super::{
    CancelSummary, CaseDetail, CaseRow, Claim, DesignRow, HeartbeatAck, Lease, StateCounts, Store, StoreError,
    SweepCreated, SweepSummary, WorkerInfo, WorkerRow,
};
use crate::lease::{AfterFailure, CaseState, QueuePolicy, new_token};
use crate::model::CaseOutput;
use crate::sweep::ValidatedSweep;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../migrations/sqlite");

/// Reader connections unless told otherwise: [`readers_for`] two cores.
pub const DEFAULT_READERS: u32 = 8;

/// The reader connections a server on `cores` cores opens beside its one writer: four per
/// core, at least 4 and at most 32. Each reader is a connection with its own thread and
/// page cache (about 2 MiB). A read of SQLite is CPU work on pages the OS has cached, so
/// readers past a few per core only queue on the cores; too few make every GET wait behind
/// the longest read (a 10,000-case CSV, a phase map being built) for a free connection.
/// The load bench (docs/benchmarks/service-load.md) measured 2, 4, 8 and 16 readers on two
/// cores under 50 concurrent POSTs and 200 concurrent GETs.
pub fn readers_for(cores: usize) -> u32 {
    (4 * cores).clamp(4, 32) as u32
}

/// How long a connection waits for another process's write lock.
const BUSY_TIMEOUT: Duration = Duration::from_secs(30);

/// The SQLite store (cheap to clone: the pools are shared).
#[derive(Debug, Clone)]
pub struct SqliteStore {
    writer: SqlitePool,
    reader: SqlitePool,
    policy: QueuePolicy,
}

impl SqliteStore {
    /// Opens (creating if missing) the database at `url` (`sqlite://path.db`,
    /// `sqlite:///abs/path.db`) and runs the migrations, with [`DEFAULT_READERS`] reader
    /// connections.
    pub async fn open(url: &str, policy: QueuePolicy) -> Result<SqliteStore, StoreError> {
        SqliteStore::open_with(url, policy, DEFAULT_READERS).await
    }

    /// As [`SqliteStore::open`], with at most `readers` reader connections (at least one;
    /// opened as needed) beside the one writer. In WAL mode readers do not wait for each
    /// other nor for the writer, so the pool bounds how many reads run at once: a server
    /// sizes it for its concurrent GETs, a worker process needs few.
    pub async fn open_with(url: &str, policy: QueuePolicy, readers: u32) -> Result<SqliteStore, StoreError> {
        if url.contains(":memory:") || url.contains("mode=memory") {
            return Err(StoreError::BadUrl {
                url: url.to_owned(),
                reason: "an in-memory SQLite database cannot be shared by the writer and the readers; give a file"
                    .into(),
            });
        }
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true);
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .acquire_timeout(Duration::from_secs(120))
            .connect_with(options.clone())
            .await?;
        // Two processes opening a fresh file at once both try to apply the migrations; the
        // loser fails on `table already exists` and, on a second look, finds them applied.
        let mut tries = 0;
        loop {
            match MIGRATOR.run(&writer).await {
                Ok(()) => break,
                Err(e) if tries < 3 => {
                    tracing::warn!("migration attempt {} failed ({e}); retrying", tries + 1);
                    tries += 1;
                    tokio::time::sleep(Duration::from_millis(200)).await;
                }
                Err(e) => return Err(e.into()),
            }
        }
        let reader = SqlitePoolOptions::new()
            .max_connections(readers.max(1))
            .min_connections(0)
            .acquire_timeout(Duration::from_secs(120))
            .connect_with(options)
            .await?;
        Ok(SqliteStore { writer, reader, policy })
    }

    /// Closes both pools (checkpointing the WAL).
    pub async fn close(&self) {
        self.reader.close().await;
        self.writer.close().await;
    }
}

/// Rescues expired leases inside the caller's write transaction.
async fn rescue_in(conn: &mut SqliteConnection, policy: &QueuePolicy, now: i64) -> Result<u64, StoreError> {
    let expired = sqlx::query(
        "SELECT id, attempt, max_attempts, cancel_requested, lease_token FROM cases
         WHERE state = 'running' AND lease_expires_at < ?",
    )
    .bind(now)
    .fetch_all(&mut *conn)
    .await?;
    for row in &expired {
        let id: i64 = row.get("id");
        let attempt = u32_of(row.get("attempt"));
        let max_attempts = u32_of(row.get("max_attempts"));
        let cancel: bool = row.get::<i64, _>("cancel_requested") != 0;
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
            "UPDATE cases SET state = ?, available_at = ?, lease_token = NULL, lease_expires_at = NULL,
               worker = NULL, last_error = ?, finished_at = ? WHERE id = ?",
        )
        .bind(state.as_str())
        .bind(available_at)
        .bind(&error)
        .bind(finished)
        .bind(id)
        .execute(&mut *conn)
        .await?;
        sqlx::query(
            "UPDATE attempts SET finished_at = ?, outcome = 'lease_expired', error = ?
             WHERE case_id = ? AND lease_token = ? AND finished_at IS NULL",
        )
        .bind(now)
        .bind(&error)
        .bind(id)
        .bind(token)
        .execute(&mut *conn)
        .await?;
    }
    Ok(expired.len() as u64)
}

async fn result_for_hash(conn: &mut SqliteConnection, hash: &str) -> Result<Option<i64>, StoreError> {
    Ok(sqlx::query_scalar("SELECT id FROM results WHERE input_hash = ?")
        .bind(hash)
        .fetch_optional(&mut *conn)
        .await?)
}

/// Closes the open attempt row of a lease.
async fn end_attempt(
    conn: &mut SqliteConnection,
    lease: &Lease,
    outcome: &str,
    error: Option<&str>,
    now: i64,
) -> Result<(), StoreError> {
    sqlx::query(
        "UPDATE attempts SET finished_at = ?, outcome = ?, error = ?
         WHERE case_id = ? AND lease_token = ? AND finished_at IS NULL",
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
    COALESCE(SUM(c.state = 'queued'), 0) AS n_queued,
    COALESCE(SUM(c.state = 'running'), 0) AS n_running,
    COALESCE(SUM(c.state = 'completed'), 0) AS n_completed,
    COALESCE(SUM(c.state = 'retryable'), 0) AS n_retryable,
    COALESCE(SUM(c.state = 'discarded'), 0) AS n_discarded,
    COALESCE(SUM(c.state = 'cancelled'), 0) AS n_cancelled,
    COALESCE(SUM(c.reused), 0) AS n_reused,
    MIN(c.started_at) AS started_at,
    CASE WHEN SUM(c.state IN ('queued', 'running', 'retryable')) = 0 THEN MAX(c.finished_at) END AS finished_at,
    COALESCE(SUM(CASE WHEN c.reused = 0 THEN r.wall_time END), 0.0) AS compute_time,
    AVG(CASE WHEN c.reused = 0 THEN r.wall_time END) AS mean_case_time,
    COALESCE(SUM(c.reference_outcome IS NOT NULL), 0) AS n_reference,
    COALESCE(SUM(c.reference_outcome IS NOT NULL AND c.state = 'completed' AND r.outcome IS NOT NULL), 0) AS n_compared,
    COALESCE(SUM(c.state = 'completed' AND c.reference_outcome = r.outcome), 0) AS n_agree
    FROM sweeps s LEFT JOIN cases c ON c.sweep_id = s.id LEFT JOIN results r ON r.id = c.result_id";

impl Store for SqliteStore {
    fn policy(&self) -> QueuePolicy {
        self.policy
    }

    async fn create_sweep(&self, sweep: &ValidatedSweep, now: i64) -> Result<SweepCreated, StoreError> {
        let spec = serde_json::to_string(&sweep.spec).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        if let Some(key) = &sweep.idempotency_key {
            // Writers are serialised by BEGIN IMMEDIATE: the look-up and the insert below
            // cannot interleave with another submission's.
            let found = sqlx::query("SELECT id, spec FROM sweeps WHERE idempotency_key = ?")
                .bind(key)
                .fetch_optional(&mut *tx)
                .await?;
            if let Some(row) = found {
                let (id, stored): (i64, String) = (row.get("id"), row.get("spec"));
                if stored != spec {
                    return Err(StoreError::KeyReused { key: key.clone(), id });
                }
                let counts =
                    sqlx::query("SELECT COUNT(*) AS n, COALESCE(SUM(reused), 0) AS r FROM cases WHERE sweep_id = ?")
                        .bind(id)
                        .fetch_one(&mut *tx)
                        .await?;
                tx.commit().await?;
                return Ok(SweepCreated {
                    id,
                    cases: counts.get::<i64, _>("n") as u64,
                    reused: counts.get::<i64, _>("r") as u64,
                    replayed: true,
                });
            }
        }
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO sweeps (name, spec, priority, max_attempts, created_at, idempotency_key)
             VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
        )
        .bind(&sweep.spec.name)
        .bind(&spec)
        .bind(sweep.spec.priority)
        .bind(sweep.max_attempts)
        .bind(now)
        .bind(&sweep.idempotency_key)
        .fetch_one(&mut *tx)
        .await?;
        let mut reused = 0;
        for (ordinal, c) in sweep.cases.iter().enumerate() {
            let result = result_for_hash(&mut tx, &c.input_hash).await?;
            let state = if result.is_some() {
                CaseState::Completed
            } else {
                CaseState::Queued
            };
            reused += u64::from(result.is_some());
            sqlx::query(
                "INSERT INTO cases (sweep_id, ordinal, state, priority, input, input_hash, v0, beta, shear_modulus,
                   rigid, max_attempts, available_at, result_id, reused, finished_at, reference_outcome, reference_source)
                 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            )
            .bind(id)
            .bind(ordinal as i64)
            .bind(state.as_str())
            .bind(sweep.spec.priority)
            .bind(&c.input)
            .bind(&c.input_hash)
            .bind(c.case.v0)
            .bind(c.case.beta)
            .bind(if c.case.rigid { None } else { c.case.shear_modulus })
            .bind(c.case.rigid)
            .bind(sweep.max_attempts)
            .bind(now)
            .bind(result)
            .bind(result.is_some())
            .bind(result.map(|_| now))
            .bind(c.reference.as_ref().map(|r| r.outcome.name()))
            .bind(c.reference.as_ref().map(|r| r.source.as_str()))
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(SweepCreated {
            id,
            cases: sweep.cases.len() as u64,
            reused,
            replayed: false,
        })
    }

    async fn claim(&self, worker: &str, now: i64) -> Result<Option<Claim>, StoreError> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        rescue_in(&mut tx, &self.policy, now).await?;
        loop {
            let Some(row) = sqlx::query(
                "SELECT id, sweep_id, attempt, input, input_hash FROM cases
                 WHERE state IN ('queued', 'retryable') AND available_at <= ?
                 ORDER BY priority DESC, id ASC LIMIT 1",
            )
            .bind(now)
            .fetch_optional(&mut *tx)
            .await?
            else {
                tx.commit().await?;
                return Ok(None);
            };
            let id: i64 = row.get("id");
            let hash: String = row.get("input_hash");
            if let Some(result_id) = result_for_hash(&mut tx, &hash).await? {
                // An identical case finished since this one was queued: reuse its result.
                sqlx::query(
                    "UPDATE cases SET state = 'completed', result_id = ?, reused = 1, finished_at = ?, last_error = NULL
                     WHERE id = ?",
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
                "UPDATE cases SET state = 'running', attempt = ?, lease_token = ?, lease_expires_at = ?, worker = ?,
                   started_at = COALESCE(started_at, ?) WHERE id = ?",
            )
            .bind(attempt)
            .bind(&token)
            .bind(expires)
            .bind(worker)
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
            sqlx::query(
                "INSERT INTO attempts (case_id, attempt, worker, lease_token, started_at) VALUES (?, ?, ?, ?, ?)",
            )
            .bind(id)
            .bind(attempt)
            .bind(worker)
            .bind(&token)
            .bind(now)
            .execute(&mut *tx)
            .await?;
            tx.commit().await?;
            return Ok(Some(Claim {
                lease: Lease { case_id: id, token },
                sweep_id: row.get("sweep_id"),
                attempt,
                input: row.get("input"),
                input_hash: hash,
                lease_expires_at: expires,
            }));
        }
    }

    async fn heartbeat(&self, lease: &Lease, now: i64) -> Result<HeartbeatAck, StoreError> {
        let cancel: Option<i64> = sqlx::query_scalar(
            "UPDATE cases SET lease_expires_at = ? WHERE id = ? AND lease_token = ? AND state = 'running'
             RETURNING cancel_requested",
        )
        .bind(now + self.policy.lease_ms())
        .bind(lease.case_id)
        .bind(&lease.token)
        .fetch_optional(&self.writer)
        .await?;
        match cancel {
            Some(c) => Ok(HeartbeatAck {
                cancel_requested: c != 0,
            }),
            None => Err(StoreError::LeaseLost { case_id: lease.case_id }),
        }
    }

    async fn complete(&self, lease: &Lease, output: &CaseOutput, now: i64) -> Result<(), StoreError> {
        let series = output.time_series.as_ref().map(|v| v.to_string());
        let m = &output.metrics;
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let hash: Option<String> = sqlx::query_scalar(
            "UPDATE cases SET state = 'completed', lease_token = NULL, lease_expires_at = NULL, finished_at = ?,
               last_error = NULL WHERE id = ? AND lease_token = ? AND state = 'running' RETURNING input_hash",
        )
        .bind(now)
        .bind(lease.case_id)
        .bind(&lease.token)
        .fetch_optional(&mut *tx)
        .await?;
        let Some(hash) = hash else {
            return Err(StoreError::LeaseLost { case_id: lease.case_id });
        };
        // Another identical case may have stored this hash first: keep that one.
        let inserted = sqlx::query(
            "INSERT INTO results (input_hash, solver_version, outcome, energy_ratio, collision_time,
               collision_time_censored, deformation_time, exit_speed, exit_angle, max_aspect_ratio, wall_time,
               created_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (input_hash) DO NOTHING",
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
        .execute(&mut *tx)
        .await?
        .rows_affected()
            == 1;
        let result_id = result_for_hash(&mut tx, &hash)
            .await?
            .ok_or_else(|| StoreError::Corrupt(format!("result for {hash} vanished")))?;
        if inserted && let Some(text) = &series {
            for (seq, piece) in series_pieces(text).enumerate() {
                sqlx::query("INSERT INTO series_chunks (result_id, seq, body) VALUES (?, ?, ?)")
                    .bind(result_id)
                    .bind(seq as i64)
                    .bind(piece)
                    .execute(&mut *tx)
                    .await?;
            }
        }
        if inserted && let Some(t) = &output.throw {
            sqlx::query(
                "INSERT INTO throw_results (result_id, skip_count, throw_range, energy_left, duration, end_reason)
                 VALUES (?, ?, ?, ?, ?, ?)",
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
        sqlx::query("UPDATE cases SET result_id = ? WHERE id = ?")
            .bind(result_id)
            .bind(lease.case_id)
            .execute(&mut *tx)
            .await?;
        end_attempt(&mut tx, lease, "completed", None, now).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn fail(&self, lease: &Lease, error: &str, permanent: bool, now: i64) -> Result<AfterFailure, StoreError> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let row = sqlx::query(
            "SELECT attempt, max_attempts FROM cases WHERE id = ? AND lease_token = ? AND state = 'running'",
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
            "UPDATE cases SET state = ?, available_at = ?, lease_token = NULL, lease_expires_at = NULL, worker = NULL,
               last_error = ?, finished_at = ? WHERE id = ?",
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
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let done = sqlx::query(
            "UPDATE cases SET
               state = CASE WHEN cancel_requested = 1 THEN 'cancelled' ELSE 'queued' END,
               finished_at = CASE WHEN cancel_requested = 1 THEN ? END,
               attempt = attempt - 1, lease_token = NULL, lease_expires_at = NULL, worker = NULL, available_at = ?
             WHERE id = ? AND lease_token = ? AND state = 'running'",
        )
        .bind(now)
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
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let done = sqlx::query(
            "UPDATE cases SET state = 'cancelled', finished_at = ?, lease_token = NULL, lease_expires_at = NULL,
               worker = NULL WHERE id = ? AND lease_token = ? AND state = 'running'",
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
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let n = rescue_in(&mut tx, &self.policy, now).await?;
        tx.commit().await?;
        Ok(n)
    }

    async fn cancel_sweep(&self, sweep_id: i64, now: i64) -> Result<CancelSummary, StoreError> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, ?) WHERE id = ?")
            .bind(now)
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                what: "sweep",
                id: sweep_id,
            });
        }
        let cancelled = sqlx::query(
            "UPDATE cases SET state = 'cancelled', finished_at = ? WHERE sweep_id = ? AND state IN ('queued', 'retryable')",
        )
        .bind(now)
        .bind(sweep_id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let stopping = sqlx::query("UPDATE cases SET cancel_requested = 1 WHERE sweep_id = ? AND state = 'running'")
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        Ok(CancelSummary { cancelled, stopping })
    }

    async fn retry_sweep(&self, sweep_id: i64, now: i64) -> Result<u64, StoreError> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let found = sqlx::query("UPDATE sweeps SET cancelled_at = NULL WHERE id = ?")
            .bind(sweep_id)
            .execute(&mut *tx)
            .await?;
        if found.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                what: "sweep",
                id: sweep_id,
            });
        }
        let n = sqlx::query(
            "UPDATE cases SET state = 'queued', attempt = 0, cancel_requested = 0, available_at = ?, last_error = NULL,
               finished_at = NULL WHERE sweep_id = ? AND state IN ('discarded', 'cancelled')",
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
            .fetch_all(&self.reader)
            .await?;
        Ok(rows.iter().map(sweep_summary).collect())
    }

    async fn sweep(&self, sweep_id: i64) -> Result<SweepSummary, StoreError> {
        let row = sqlx::query(&format!("{SWEEP_SUMMARY} WHERE s.id = ? GROUP BY s.id"))
            .bind(sweep_id)
            .fetch_optional(&self.reader)
            .await?;
        row.as_ref().map(sweep_summary).ok_or(StoreError::NotFound {
            what: "sweep",
            id: sweep_id,
        })
    }

    async fn cases(&self, sweep_id: i64) -> Result<Vec<CaseRow>, StoreError> {
        let exists: Option<i64> = sqlx::query_scalar("SELECT id FROM sweeps WHERE id = ?")
            .bind(sweep_id)
            .fetch_optional(&self.reader)
            .await?;
        if exists.is_none() {
            return Err(StoreError::NotFound {
                what: "sweep",
                id: sweep_id,
            });
        }
        let rows = sqlx::query(&format!(
            "SELECT {CASE_COLUMNS} FROM cases c LEFT JOIN results r ON r.id = c.result_id
             WHERE c.sweep_id = ? ORDER BY c.ordinal"
        ))
        .bind(sweep_id)
        .fetch_all(&self.reader)
        .await?;
        rows.iter().map(case_row).collect()
    }

    async fn design_rows(&self, sweep_id: i64) -> Result<Vec<DesignRow>, StoreError> {
        // As for the cases, a sweep without completed cases is an empty list, an unknown one
        // is not found.
        self.sweep(sweep_id).await?;
        let rows = sqlx::query(&format!(
            "{} WHERE c.sweep_id = ? AND c.state = 'completed' ORDER BY c.ordinal",
            rows::DESIGN_ROWS
        ))
        .bind(sweep_id)
        .fetch_all(&self.reader)
        .await?;
        Ok(rows.iter().map(rows::design_row).collect())
    }

    async fn case_head(&self, case_id: i64) -> Result<(CaseDetail, Option<i64>), StoreError> {
        let row = sqlx::query(&format!(
            "SELECT {CASE_COLUMNS}, c.input, c.result_id AS series_of,
               EXISTS (SELECT 1 FROM series_chunks s WHERE s.result_id = c.result_id) AS has_series
             FROM cases c LEFT JOIN results r ON r.id = c.result_id WHERE c.id = ?"
        ))
        .bind(case_id)
        .fetch_optional(&self.reader)
        .await?
        .ok_or(StoreError::NotFound {
            what: "case",
            id: case_id,
        })?;
        let attempts = sqlx::query(
            "SELECT attempt, worker, started_at, finished_at, outcome, error FROM attempts WHERE case_id = ? ORDER BY id",
        )
        .bind(case_id)
        .fetch_all(&self.reader)
        .await?;
        rows::case_head(case_id, &row, &attempts)
    }

    async fn series_chunks(&self, result_id: i64, from: i64, count: i64) -> Result<Vec<String>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT body FROM series_chunks WHERE result_id = ? AND seq >= ? ORDER BY seq LIMIT ?")
                .bind(result_id)
                .bind(from)
                .bind(count)
                .fetch_all(&self.reader)
                .await?,
        )
    }

    async fn queue_counts(&self) -> Result<StateCounts, StoreError> {
        let rows = sqlx::query("SELECT state, COUNT(*) AS n FROM cases GROUP BY state")
            .fetch_all(&self.reader)
            .await?;
        let mut c = StateCounts::default();
        for r in rows {
            let n = u64_of(r.get("n"));
            match CaseState::parse(r.get("state")) {
                Some(CaseState::Queued) => c.queued = n,
                Some(CaseState::Running) => c.running = n,
                Some(CaseState::Completed) => c.completed = n,
                Some(CaseState::Retryable) => c.retryable = n,
                Some(CaseState::Discarded) => c.discarded = n,
                Some(CaseState::Cancelled) => c.cancelled = n,
                None => return Err(StoreError::Corrupt("unknown case state".into())),
            }
        }
        Ok(c)
    }

    async fn register_worker(&self, info: &WorkerInfo, now: i64) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO workers (id, host, pid, slots, job, version, started_at, last_seen)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?)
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
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    async fn worker_seen(&self, id: &str, now: i64) -> Result<bool, StoreError> {
        let done = sqlx::query("UPDATE workers SET last_seen = ? WHERE id = ?")
            .bind(now)
            .bind(id)
            .execute(&self.writer)
            .await?;
        Ok(done.rows_affected() > 0)
    }

    async fn worker_stopped(&self, id: &str, now: i64) -> Result<(), StoreError> {
        sqlx::query("UPDATE workers SET last_seen = ?, stopped_at = ? WHERE id = ?")
            .bind(now)
            .bind(now)
            .bind(id)
            .execute(&self.writer)
            .await?;
        Ok(())
    }

    async fn list_workers(&self, seen_after: i64) -> Result<Vec<WorkerRow>, StoreError> {
        let mut workers: Vec<WorkerRow> = sqlx::query(&rows::workers_query("?"))
            .bind(seen_after)
            .fetch_all(&self.reader)
            .await?
            .iter()
            .map(rows::worker_row)
            .collect();
        let running = sqlx::query(rows::RUNNING_CASES)
            .fetch_all(&self.reader)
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

    async fn fresh() -> (tempfile::TempDir, SqliteStore) {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("q.db").display());
        let store = SqliteStore::open(&url, crate::store::suite::POLICY).await.unwrap();
        (dir, store)
    }

    crate::store_suite!(fresh);

    /// A database written before the series pieces existed (its series inline in
    /// `results`) keeps its series through the migration.
    #[tokio::test]
    async fn the_migration_moves_inline_series_to_pieces() {
        use crate::store::suite::{INLINE_SERIES_ROWS, SERIES_PIECES_MIGRATION, inline_series_moved_to_pieces};
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("q.db").display());
        let before = sqlx::migrate::Migrator {
            migrations: std::borrow::Cow::Owned(MIGRATOR.migrations[..SERIES_PIECES_MIGRATION - 1].to_vec()),
            ..sqlx::migrate::Migrator::DEFAULT
        };
        let options = SqliteConnectOptions::from_str(&url).unwrap().create_if_missing(true);
        let pool = SqlitePoolOptions::new().connect_with(options).await.unwrap();
        before.run(&pool).await.unwrap();
        for sql in INLINE_SERIES_ROWS {
            sqlx::query(sql).execute(&pool).await.unwrap();
        }
        pool.close().await;
        let store = SqliteStore::open(&url, crate::store::suite::POLICY).await.unwrap();
        inline_series_moved_to_pieces(&store).await;
    }

    #[tokio::test]
    async fn memory_urls_are_refused() {
        let e = SqliteStore::open("sqlite::memory:", QueuePolicy::default())
            .await
            .unwrap_err();
        assert!(matches!(e, StoreError::BadUrl { .. }), "{e}");
    }

    /// Two stores on one file (two processes' worth of pools) claiming concurrently never
    /// lease one case twice: BEGIN IMMEDIATE serialises the claims across connections.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn two_handles_on_one_file_never_share_a_case() {
        let (dir, a) = fresh().await;
        let url = format!("sqlite://{}", dir.path().join("q.db").display());
        let b = SqliteStore::open(&url, crate::store::suite::POLICY).await.unwrap();
        crate::store::suite::concurrent_claims_are_exclusive_across(&a, &b).await;
    }
}
