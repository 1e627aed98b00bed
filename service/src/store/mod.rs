//! The queue's storage: sweeps, cases, attempts, results and workers behind one trait, so
//! that the SQLite store (the embedded default) and the Postgres store (many hosts) behave
//! the same and pass the same test suite ([`suite`]). [`AnyStore`] picks one by the
//! database URL (`sqlite://FILE` or `postgres://USER@HOST/DB`).
//!
//! ## Time
//!
//! All times are milliseconds since the Unix epoch and are passed in by the caller (`now`),
//! which makes lease expiry and backoff testable without sleeping. Callers take `now` from
//! [`Store::now_ms`], the store's clock: for SQLite (one host) the local clock; for Postgres
//! the **database server's clock**, estimated in each process from an offset measured at
//! connect time (the sample with the shortest round trip of several) and refreshed every
//! minute. So every worker on every host stamps leases, heartbeats, backoffs and rescues on
//! one clock: a host whose clock runs fast cannot rescue live leases early, nor one that runs
//! slow keep dead leases alive, and no host needs NTP for the queue to be correct (only to
//! within the round-trip time, well under a heartbeat). The database's clock is not read in
//! SQL (`now()`) because then the suite could not drive time by hand.
//!
//! Every transition out of `running` is fenced by the lease token (see [`crate::lease`]).
use std::future::Future;

use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;

use crate::lease::{AfterFailure, CaseState, QueuePolicy};
use crate::model::{CaseOutput, Metrics, Outcome};
use crate::sweep::ValidatedSweep;

pub mod any;
pub mod postgres;
mod rows;
#[cfg(any(test, feature = "test-support"))]
pub mod scratch_schema;
pub mod sqlite;
#[cfg(any(test, feature = "test-support"))]
pub mod suite;

pub use any::AnyStore;
pub use postgres::PostgresStore;
pub use sqlite::SqliteStore;

/// Errors of a store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The lease token no longer matches: the lease expired and the case was rescued (and
    /// maybe run again), or it was cancelled. The caller's result is not recorded.
    #[error("case {case_id}: lease lost (expired and rescued, or the case left `running`); not recorded")]
    LeaseLost {
        /// The case.
        case_id: i64,
    },
    /// No such sweep or case.
    #[error("{what} {id} not found")]
    NotFound {
        /// `sweep` or `case`.
        what: &'static str,
        /// The id asked for.
        id: i64,
    },
    /// The database URL names no backend this build has, or a form it cannot use.
    #[error("database URL {url:?}: {reason}")]
    BadUrl {
        /// The URL given.
        url: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// The `Idempotency-Key` names a sweep created from another definition.
    #[error("idempotency-key: {key:?} was used for sweep {id} with another definition")]
    KeyReused {
        /// The key.
        key: String,
        /// The sweep created under it.
        id: i64,
    },
    /// A row that breaks the schema's invariants.
    #[error("stored data is inconsistent: {0}")]
    Corrupt(String),
    /// The database driver's error.
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
    /// A migration failed.
    #[error("migrations: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
}

/// The hold a worker has on a running case.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Lease {
    /// The case.
    pub case_id: i64,
    /// The fencing token given at claim time.
    pub token: String,
}

/// A case handed to a worker.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The lease to heartbeat and to complete with.
    pub lease: Lease,
    /// The sweep it belongs to.
    pub sweep_id: i64,
    /// 1 for the first attempt.
    pub attempt: u32,
    /// The resolved case, canonical JSON.
    pub input: String,
    /// Its input hash.
    pub input_hash: String,
    /// When the lease runs out unless renewed, ms.
    pub lease_expires_at: i64,
}

/// Answer to a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeartbeatAck {
    /// The user cancelled the sweep: stop the run and report it cancelled.
    pub cancel_requested: bool,
}

/// What a new sweep became.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
pub struct SweepCreated {
    /// The sweep's id.
    pub id: i64,
    /// Its number of cases.
    pub cases: u64,
    /// Cases completed at once by reusing a stored result with the same input hash.
    pub reused: u64,
    /// The sweep existed already: created earlier under the same `Idempotency-Key`.
    pub replayed: bool,
}

/// What cancelling a sweep did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
pub struct CancelSummary {
    /// Queued or retryable cases now cancelled.
    pub cancelled: u64,
    /// Running cases asked to stop (they become cancelled when their worker stops).
    pub stopping: u64,
}

/// Number of cases in each state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct StateCounts {
    /// Waiting.
    pub queued: u64,
    /// Leased.
    pub running: u64,
    /// Done.
    pub completed: u64,
    /// Waiting for a retry.
    pub retryable: u64,
    /// Failed for good.
    pub discarded: u64,
    /// Cancelled.
    pub cancelled: u64,
}

impl StateCounts {
    /// All cases.
    pub fn total(&self) -> u64 {
        self.queued + self.running + self.completed + self.retryable + self.discarded + self.cancelled
    }

    /// Cases in a terminal state.
    pub fn finished(&self) -> u64 {
        self.completed + self.discarded + self.cancelled
    }

    /// The count of one state.
    pub fn get(&self, s: CaseState) -> u64 {
        match s {
            CaseState::Queued => self.queued,
            CaseState::Running => self.running,
            CaseState::Completed => self.completed,
            CaseState::Retryable => self.retryable,
            CaseState::Discarded => self.discarded,
            CaseState::Cancelled => self.cancelled,
        }
    }
}

/// A sweep with its progress.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SweepSummary {
    /// Id.
    pub id: i64,
    /// Name.
    pub name: String,
    /// Priority (higher runs first).
    pub priority: i32,
    /// Attempts before discarding a case.
    pub max_attempts: u32,
    /// Submission time, ms since the epoch.
    pub created_at: i64,
    /// Cancellation time, ms since the epoch.
    pub cancelled_at: Option<i64>,
    /// Cases by state.
    pub counts: StateCounts,
    /// Completed cases whose result was reused from an earlier identical case.
    pub reused: u64,
    /// First case start, ms since the epoch.
    pub started_at: Option<i64>,
    /// Last case end, ms since the epoch (set once every case is terminal).
    pub finished_at: Option<i64>,
    /// Sum of the wall times of the cases this sweep computed (not reused), s.
    pub compute_time: f64,
    /// Mean wall time of a computed case, s.
    pub mean_case_time: Option<f64>,
    /// How the computed outcomes compare with the cases' reference outcomes.
    pub reference_agreement: ReferenceAgreement,
}

/// Computed outcomes against the reference outcomes some cases carry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, ToSchema)]
pub struct ReferenceAgreement {
    /// Cases that carry a reference outcome.
    pub with_reference: u64,
    /// Of those, the completed ones (compared).
    pub compared: u64,
    /// Of those, the ones whose computed outcome equals the reference.
    pub agree: u64,
}

impl ReferenceAgreement {
    /// Counts over `cases`.
    pub fn of<'a>(cases: impl IntoIterator<Item = &'a CaseRow>) -> ReferenceAgreement {
        let mut a = ReferenceAgreement::default();
        for c in cases {
            if c.reference_outcome.is_some() {
                a.with_reference += 1;
                if let Some(agrees) = c.agrees_with_reference {
                    a.compared += 1;
                    a.agree += u64::from(agrees);
                }
            }
        }
        a
    }

    /// `"9/9 agree with the reference"`, with the cases still without a result; `None`
    /// when no case carries a reference.
    pub fn sentence(&self) -> Option<String> {
        if self.with_reference == 0 {
            return None;
        }
        let mut s = format!("{}/{} agree with the reference", self.agree, self.compared);
        let waiting = self.with_reference - self.compared;
        if waiting > 0 {
            s.push_str(&format!(
                " ({waiting} more case{} with a reference not completed)",
                if waiting == 1 { "" } else { "s" }
            ));
        }
        Some(s)
    }
}

/// One case with its result, if any.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct CaseRow {
    /// Id.
    pub id: i64,
    /// Its sweep.
    pub sweep_id: i64,
    /// Position in the sweep, from 0.
    pub ordinal: u32,
    /// State.
    pub state: CaseState,
    /// Attempts started.
    pub attempt: u32,
    /// Impact speed, m/s.
    pub v0: f64,
    /// Angle below horizontal, degrees.
    pub beta: f64,
    /// Long-term shear modulus, Pa (`None` when rigid).
    pub shear_modulus: Option<f64>,
    /// Rigid sphere.
    pub rigid: bool,
    /// SHA-256 of the resolved case and model version.
    pub input_hash: String,
    /// The result was reused from an identical earlier case.
    pub reused: bool,
    /// Set while the user asked a running case to stop.
    pub cancel_requested: bool,
    /// Worker holding the lease.
    pub worker: Option<String>,
    /// Last error message.
    pub error: Option<String>,
    /// Not claimable before, ms since the epoch.
    pub available_at: i64,
    /// First start, ms.
    pub started_at: Option<i64>,
    /// End, ms.
    pub finished_at: Option<i64>,
    /// The metrics, once completed.
    pub metrics: Option<Metrics>,
    /// Wall time of the run that produced the result, s.
    pub wall_time: Option<f64>,
    /// Model version that produced the result.
    pub solver_version: Option<String>,
    /// The outcome a reference reports for this case.
    pub reference_outcome: Option<Outcome>,
    /// Where the reference outcome comes from.
    pub reference_source: Option<String>,
    /// Whether the computed outcome equals the reference outcome: `None` without a
    /// reference or before the case has a result.
    pub agrees_with_reference: Option<bool>,
}

/// A completed case's resolved input and, for a throw, the throw's metrics: what a design
/// ranking reads ([`crate::design`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRow {
    /// The case.
    pub case_id: i64,
    /// The resolved case, canonical JSON.
    pub input: String,
    /// The throw's metrics (`None` for one impact).
    pub throw: Option<crate::design::ThrowMetrics>,
}

/// One lease granted on a case.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct AttemptRow {
    /// 1-based.
    pub attempt: u32,
    /// Worker id (host, pid, slot).
    pub worker: String,
    /// Start, ms.
    pub started_at: i64,
    /// End, ms.
    pub finished_at: Option<i64>,
    /// completed, failed, lease_expired, released, cancelled; `None` while running.
    pub outcome: Option<String>,
    /// Error message.
    pub error: Option<String>,
}

/// A case with its inputs, time series and attempts.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct CaseDetail {
    /// The summary row.
    #[serde(flatten)]
    pub row: CaseRow,
    /// The resolved case.
    #[schema(value_type = Object)]
    pub input: Value,
    /// The result's time series.
    #[schema(value_type = Object)]
    pub time_series: Option<Value>,
    /// Every lease granted on it, oldest first.
    pub attempts: Vec<AttemptRow>,
}

/// Who a worker process is, as it registers with the queue.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct WorkerInfo {
    /// `host:pid`; its slots lease cases as `host:pid:slot`.
    pub id: String,
    /// Host name.
    pub host: String,
    /// Process id on that host.
    pub pid: u32,
    /// Concurrent cases it runs.
    pub slots: u32,
    /// The batch job it runs in, if any (Slurm `JOBID_TASKID`).
    pub job: Option<String>,
    /// The `ricochet` version it runs.
    pub version: String,
}

/// A case a worker is running now.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct RunningCase {
    /// The case.
    pub case_id: i64,
    /// Its sweep.
    pub sweep_id: i64,
    /// The slot holding the lease (`host:pid:slot`).
    pub slot: String,
    /// The attempt, from 1.
    pub attempt: u32,
    /// When this attempt started, ms since the epoch.
    pub since: i64,
    /// When its lease runs out unless renewed, ms since the epoch.
    pub lease_expires_at: i64,
}

/// A registered worker: who, since when, its last sign of life and what it runs.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, ToSchema)]
pub struct WorkerRow {
    /// Its identity.
    #[serde(flatten)]
    pub info: WorkerInfo,
    /// Registration time, ms since the epoch.
    pub started_at: i64,
    /// Last worker heartbeat, ms since the epoch.
    pub last_seen: i64,
    /// Clean exit time, ms (`None` while running, or if it was killed).
    pub stopped_at: Option<i64>,
    /// The cases its slots hold leases on, by case id.
    pub running: Vec<RunningCase>,
}

/// The queue's storage. Implementations must make `claim` atomic (no case leased twice),
/// and fence every transition out of `running` by the lease token.
pub trait Store: Clone + Send + Sync + 'static {
    /// The lease and backoff timing in force.
    fn policy(&self) -> QueuePolicy;

    /// The store's clock, ms since the epoch: what callers pass as `now` (see the module
    /// documentation). The default is this host's clock.
    fn now_ms(&self) -> i64 {
        crate::lease::now_ms()
    }

    /// Inserts a sweep and its cases in one transaction. A case whose input hash has a stored
    /// result is completed at once with that result (`reused`).
    fn create_sweep(
        &self,
        sweep: &ValidatedSweep,
        now: i64,
    ) -> impl Future<Output = Result<SweepCreated, StoreError>> + Send;

    /// Leases the next claimable case (queued, or retryable past its backoff; highest
    /// priority first, then oldest), after rescuing expired leases. A claimable case whose
    /// input hash gained a result meanwhile is completed by reuse and skipped.
    fn claim(&self, worker: &str, now: i64) -> impl Future<Output = Result<Option<Claim>, StoreError>> + Send;

    /// Renews the lease to `now + lease`.
    fn heartbeat(&self, lease: &Lease, now: i64) -> impl Future<Output = Result<HeartbeatAck, StoreError>> + Send;

    /// Records the result and completes the case.
    fn complete(
        &self,
        lease: &Lease,
        output: &CaseOutput,
        now: i64,
    ) -> impl Future<Output = Result<(), StoreError>> + Send;

    /// Records a failed attempt: retryable with backoff, or discarded.
    fn fail(
        &self,
        lease: &Lease,
        error: &str,
        permanent: bool,
        now: i64,
    ) -> impl Future<Output = Result<AfterFailure, StoreError>> + Send;

    /// Hands a case back unrun (worker shutting down): queued again, the attempt not
    /// counted; cancelled instead if cancellation was asked for.
    fn release(&self, lease: &Lease, now: i64) -> impl Future<Output = Result<(), StoreError>> + Send;

    /// The run stopped after a cancel request: the case becomes cancelled.
    fn mark_cancelled(&self, lease: &Lease, now: i64) -> impl Future<Output = Result<(), StoreError>> + Send;

    /// Rescues every running case whose lease expired before `now`; returns how many.
    fn rescue_expired(&self, now: i64) -> impl Future<Output = Result<u64, StoreError>> + Send;

    /// Cancels the sweep's queued and retryable cases and asks its running ones to stop.
    fn cancel_sweep(&self, sweep_id: i64, now: i64) -> impl Future<Output = Result<CancelSummary, StoreError>> + Send;

    /// Queues the sweep's discarded and cancelled cases again with fresh attempts.
    fn retry_sweep(&self, sweep_id: i64, now: i64) -> impl Future<Output = Result<u64, StoreError>> + Send;

    /// Every sweep, newest first.
    fn list_sweeps(&self) -> impl Future<Output = Result<Vec<SweepSummary>, StoreError>> + Send;

    /// One sweep.
    fn sweep(&self, sweep_id: i64) -> impl Future<Output = Result<SweepSummary, StoreError>> + Send;

    /// The sweep's cases in order.
    fn cases(&self, sweep_id: i64) -> impl Future<Output = Result<Vec<CaseRow>, StoreError>> + Send;

    /// One case with inputs and attempts but without its time series (`time_series` is
    /// `None`), and the id of the result whose series pieces ([`Store::series_chunks`]) hold
    /// the series, if it has one.
    fn case_head(&self, case_id: i64) -> impl Future<Output = Result<(CaseDetail, Option<i64>), StoreError>> + Send;

    /// Up to `count` pieces of a result's series (JSON text, at most [`SERIES_CHUNK`] bytes
    /// each) from piece `from` on, in order; their concatenation is the series' JSON.
    fn series_chunks(
        &self,
        result_id: i64,
        from: i64,
        count: i64,
    ) -> impl Future<Output = Result<Vec<String>, StoreError>> + Send;

    /// One case with inputs, time series and attempts (the series read whole: for callers
    /// that need its values; the API streams it instead).
    fn case(&self, case_id: i64) -> impl Future<Output = Result<CaseDetail, StoreError>> + Send {
        async move {
            let (mut detail, series) = self.case_head(case_id).await?;
            if let Some(result_id) = series {
                let mut text = String::new();
                let mut from = 0;
                loop {
                    let pieces = self.series_chunks(result_id, from, SERIES_BATCH).await?;
                    from += pieces.len() as i64;
                    let last = (pieces.len() as i64) < SERIES_BATCH;
                    pieces.iter().for_each(|p| text.push_str(p));
                    if last {
                        break;
                    }
                }
                detail.time_series = Some(
                    serde_json::from_str(&text)
                        .map_err(|e| StoreError::Corrupt(format!("case {case_id}: stored series: {e}")))?,
                );
            }
            Ok(detail)
        }
    }

    /// The sweep's completed cases in order, each with its resolved input and, for a throw,
    /// the throw's metrics.
    fn design_rows(&self, sweep_id: i64) -> impl Future<Output = Result<Vec<DesignRow>, StoreError>> + Send;

    /// Cases in each state over the whole queue.
    fn queue_counts(&self) -> impl Future<Output = Result<StateCounts, StoreError>> + Send;

    /// Records a worker process as started at `now` (again, if the id is known: a restart
    /// on a reused pid).
    fn register_worker(&self, info: &WorkerInfo, now: i64) -> impl Future<Output = Result<(), StoreError>> + Send;

    /// A worker's heartbeat: its `last_seen` becomes `now`. `false` if the id is unknown.
    fn worker_seen(&self, id: &str, now: i64) -> impl Future<Output = Result<bool, StoreError>> + Send;

    /// A worker exited cleanly at `now`.
    fn worker_stopped(&self, id: &str, now: i64) -> impl Future<Output = Result<(), StoreError>> + Send;

    /// Workers seen at or after `seen_after` (ms), most recently started first, each with
    /// the running cases its slots hold.
    fn list_workers(&self, seen_after: i64) -> impl Future<Output = Result<Vec<WorkerRow>, StoreError>> + Send;
}

/// Largest piece of a stored series, bytes of JSON text.
pub const SERIES_CHUNK: usize = 64 * 1024;

/// Pieces read per query when a series is streamed or assembled.
pub const SERIES_BATCH: i64 = 16;

/// `text` cut into pieces of at most [`SERIES_CHUNK`] bytes, each ending on a character
/// boundary, in order.
pub fn series_pieces(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = text;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let mut end = rest.len().min(SERIES_CHUNK);
        while !rest.is_char_boundary(end) {
            end -= 1;
        }
        let (piece, tail) = rest.split_at(end);
        rest = tail;
        Some(piece)
    })
}

/// Attaches running cases to their workers: a case leased by `host:pid:slot` belongs to
/// worker `host:pid`. Shared by the backends.
pub(crate) fn attach_running(workers: &mut [WorkerRow], running: Vec<RunningCase>) {
    for case in running {
        if let Some(w) = workers.iter_mut().find(|w| {
            case.slot
                .strip_prefix(w.info.id.as_str())
                .is_some_and(|rest| rest.starts_with(':'))
        }) {
            w.running.push(case);
        }
    }
    for w in workers {
        w.running.sort_by_key(|c| c.case_id);
    }
}
