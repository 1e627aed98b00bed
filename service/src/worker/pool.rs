//! A pool of worker slots: each claims a case, runs it (see [`super::runner`]), and claims
//! the next, sleeping for a poll interval (or until woken) when the queue is empty.
//! Shutdown asks every running model to stop and hands its case back to the queue.
//!
//! The pool registers itself in the store as a worker (host, pid, slots, batch job) and
//! renews its `last_seen` every heartbeat interval, so `GET /api/workers` shows who is alive
//! and what each slot runs; a clean exit is recorded as such.
//!
//! For batch jobs a pool can stop by itself: a slot exits after `idle_exit` without work
//! (the queue drained), and the pool after `max_cases` claims in all; the process ends when
//! every slot has stopped.
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use tokio::sync::{Notify, watch};
use tokio::task::JoinHandle;
use tracing::Instrument;

use super::runner::{CaseEnd, run_claim};
use crate::model::CaseRunner;
use crate::store::{Store, WorkerInfo};

/// Settings of a pool.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Concurrent cases (slots).
    pub slots: usize,
    /// Prefix of the worker ids recorded with each attempt (`host:pid`); the slot number is
    /// appended.
    pub worker_id: String,
    /// Time between heartbeats (well under the store's lease).
    pub heartbeat: Duration,
    /// Time between claims while the queue is empty.
    pub poll: Duration,
    /// Stop a slot after this long without work (`None`: run until shut down).
    pub idle_exit: Option<Duration>,
    /// Stop claiming after this many claims over all slots (`None`: no limit). Running
    /// cases finish first.
    pub max_cases: Option<u64>,
    /// Limits on a case's estimated cost, checked again before each run
    /// ([`crate::admission`]); a case over them is discarded with the reason.
    pub limits: ricochet_solver::cost::CostLimits,
}

impl WorkerConfig {
    /// `slots` slots, heartbeats at a third of `lease`, polls every 250 ms.
    pub fn new(slots: usize, lease: Duration) -> WorkerConfig {
        WorkerConfig {
            slots,
            worker_id: default_worker_id(),
            heartbeat: lease / 3,
            poll: Duration::from_millis(250),
            idle_exit: None,
            max_cases: None,
            limits: crate::admission::default_limits(slots),
        }
    }
}

/// This host's name: `/etc/hostname`, else `$HOSTNAME`, else `localhost`.
pub fn host_name() -> String {
    std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|h| h.trim().to_owned())
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".to_owned())
}

/// The batch job this process runs in: Slurm's `ARRAYJOB_TASK` for an array task, else the
/// job id; `None` outside Slurm.
pub fn batch_job() -> Option<String> {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (Some(job), Some(task)) => Some(format!("{job}_{task}")),
        _ => var("SLURM_JOB_ID"),
    }
}

/// `host:pid`.
pub fn default_worker_id() -> String {
    format!("{}:{}", host_name(), std::process::id())
}

/// Counters of a pool's cases by how they ended.
#[derive(Debug, Default)]
pub struct PoolStats {
    /// Claims granted.
    pub claimed: AtomicU64,
    /// Results stored.
    pub completed: AtomicU64,
    /// Failures recorded (panics included).
    pub failed: AtomicU64,
    /// Cancelled on request.
    pub cancelled: AtomicU64,
    /// Handed back at shutdown.
    pub released: AtomicU64,
    /// Dropped because the lease was lost.
    pub lease_lost: AtomicU64,
    /// Claims reserved against `max_cases` (granted, or being attempted).
    reserved: AtomicU64,
}

impl PoolStats {
    /// Reads a counter.
    pub fn get(c: &AtomicU64) -> u64 {
        c.load(Ordering::Relaxed)
    }
}

/// A running pool.
#[derive(Debug)]
pub struct WorkerPool {
    shutdown: Arc<watch::Sender<bool>>,
    tasks: Vec<JoinHandle<()>>,
    presence: JoinHandle<()>,
    slots_done: Arc<Notify>,
    wake: Arc<Notify>,
    stats: Arc<PoolStats>,
}

impl WorkerPool {
    /// Starts `config.slots` slots on the current tokio runtime.
    pub fn start<S: Store>(store: S, runner: Arc<dyn CaseRunner>, config: WorkerConfig) -> WorkerPool {
        let (shutdown, rx) = watch::channel(false);
        let wake = Arc::new(Notify::new());
        let stats = Arc::new(PoolStats::default());
        let tasks = (0..config.slots)
            .map(|slot| {
                let worker = format!("{}:{slot}", config.worker_id);
                tokio::spawn(slot_loop(
                    store.clone(),
                    Arc::clone(&runner),
                    config.clone(),
                    worker,
                    rx.clone(),
                    Arc::clone(&wake),
                    Arc::clone(&stats),
                ))
            })
            .collect();
        let slots_done = Arc::new(Notify::new());
        let info = WorkerInfo {
            id: config.worker_id.clone(),
            host: host_name(),
            pid: std::process::id(),
            slots: u32::try_from(config.slots).unwrap_or(u32::MAX),
            job: batch_job(),
            version: env!("CARGO_PKG_VERSION").to_owned(),
        };
        let presence = tokio::spawn(presence_loop(store, info, config.heartbeat, Arc::clone(&slots_done)));
        WorkerPool {
            shutdown: Arc::new(shutdown),
            tasks,
            presence,
            slots_done,
            wake,
            stats,
        }
    }

    /// Wakes idle slots to claim at once (after a submission or a retry).
    pub fn waker(&self) -> Arc<Notify> {
        Arc::clone(&self.wake)
    }

    /// The counters.
    pub fn stats(&self) -> Arc<PoolStats> {
        Arc::clone(&self.stats)
    }

    /// Asks every slot to stop: running models are asked to stop and their cases handed
    /// back (or recorded, if they finish first). Returns when every slot has stopped.
    pub async fn shutdown(self) {
        let _ = self.shutdown.send(true);
        self.join().await;
    }

    /// A handle that asks the pool to shut down (as [`WorkerPool::shutdown`] does) from
    /// elsewhere, for instance a signal handler, while [`WorkerPool::join`] waits.
    pub fn stopper(&self) -> Stopper {
        Stopper(Arc::clone(&self.shutdown))
    }

    /// Waits until every slot has stopped (idle exit, `max_cases`, or after a
    /// [`Stopper::stop`]), then records the worker as stopped.
    pub async fn join(self) {
        for t in self.tasks {
            let _ = t.await;
        }
        self.slots_done.notify_one();
        let _ = self.presence.await;
    }
}

/// Asks a pool to shut down.
#[derive(Debug, Clone)]
pub struct Stopper(Arc<watch::Sender<bool>>);

impl Stopper {
    /// Running models are asked to stop and their cases handed back; idle slots exit.
    pub fn stop(&self) {
        let _ = self.0.send(true);
    }
}

/// Registers the worker, renews its `last_seen` every `every` until the slots are done, then
/// records the clean stop. Store errors are logged, never fatal: presence is for people.
async fn presence_loop<S: Store>(store: S, info: WorkerInfo, every: Duration, done: Arc<Notify>) {
    let mut registered = match store.register_worker(&info, store.now_ms()).await {
        Ok(()) => true,
        Err(e) => {
            tracing::warn!(worker = %info.id, "could not register the worker: {e}");
            false
        }
    };
    loop {
        tokio::select! {
            _ = done.notified() => break,
            _ = tokio::time::sleep(every) => {}
        }
        let now = store.now_ms();
        let seen = if registered {
            store.worker_seen(&info.id, now).await
        } else {
            Ok(false)
        };
        match seen {
            Ok(true) => {}
            // Unknown (not registered yet, or the row was removed): register again.
            Ok(false) => registered = store.register_worker(&info, now).await.is_ok(),
            Err(e) => tracing::warn!(worker = %info.id, "worker heartbeat failed: {e}"),
        }
    }
    if let Err(e) = store.worker_stopped(&info.id, store.now_ms()).await {
        tracing::warn!(worker = %info.id, "could not record the worker's stop: {e}");
    }
}

/// Reserves one claim against `max_cases`; `false` once the budget is spent.
fn reserve(stats: &PoolStats, max_cases: Option<u64>) -> bool {
    match max_cases {
        None => true,
        Some(max) => {
            if stats.reserved.fetch_add(1, Ordering::Relaxed) < max {
                true
            } else {
                stats.reserved.fetch_sub(1, Ordering::Relaxed);
                false
            }
        }
    }
}

/// Gives back a reservation that did not become a claim.
fn unreserve(stats: &PoolStats, max_cases: Option<u64>) {
    if max_cases.is_some() {
        stats.reserved.fetch_sub(1, Ordering::Relaxed);
    }
}

async fn slot_loop<S: Store>(
    store: S,
    runner: Arc<dyn CaseRunner>,
    config: WorkerConfig,
    worker: String,
    mut shutdown: watch::Receiver<bool>,
    wake: Arc<Notify>,
    stats: Arc<PoolStats>,
) {
    let mut idle_since = tokio::time::Instant::now();
    loop {
        if *shutdown.borrow() {
            break;
        }
        if !reserve(&stats, config.max_cases) {
            tracing::info!(worker = %worker, "claimed --max-cases cases over all slots; exiting");
            break;
        }
        let claimed = store.claim(&worker, store.now_ms()).await;
        if !matches!(claimed, Ok(Some(_))) {
            unreserve(&stats, config.max_cases);
        }
        match claimed {
            Ok(Some(claim)) => {
                stats.claimed.fetch_add(1, Ordering::Relaxed);
                // At ERROR level so the span (and its case id) is kept at any log filter.
                let span = tracing::error_span!(
                    "case",
                    case_id = claim.lease.case_id,
                    sweep_id = claim.sweep_id,
                    attempt = claim.attempt,
                    worker = %worker
                );
                let end = run_claim(&store, &runner, claim, config.heartbeat, &config.limits, &mut shutdown)
                    .instrument(span)
                    .await;
                let counter = match end {
                    CaseEnd::Completed => &stats.completed,
                    CaseEnd::Failed(_) => &stats.failed,
                    CaseEnd::Cancelled => &stats.cancelled,
                    CaseEnd::Released => &stats.released,
                    CaseEnd::LeaseLost | CaseEnd::StoreError(_) => &stats.lease_lost,
                };
                counter.fetch_add(1, Ordering::Relaxed);
                idle_since = tokio::time::Instant::now();
            }
            Ok(None) => {
                if config.idle_exit.is_some_and(|d| idle_since.elapsed() >= d) {
                    tracing::info!(worker = %worker, "idle; exiting");
                    break;
                }
                tokio::select! {
                    _ = tokio::time::sleep(config.poll) => {}
                    _ = wake.notified() => {}
                    _ = shutdown.changed() => {}
                }
            }
            Err(e) => {
                tracing::error!(worker = %worker, "claim failed: {e}");
                tokio::select! {
                    _ = tokio::time::sleep(config.poll) => {}
                    _ = shutdown.changed() => {}
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lease::{CaseState, QueuePolicy, now_ms};
    use crate::model::{CancelFlag, CaseOutput, ModelRegistry, ResolvedCase, RunError};
    use crate::store::SqliteStore;
    use crate::store::suite::synthetic_sweep;

    /// Panics for v0 < 11 m/s, runs the synthetic model otherwise.
    struct PanicsBelow11;
    impl CaseRunner for PanicsBelow11 {
        fn run(&self, case: &ResolvedCase, cancel: &CancelFlag) -> Result<CaseOutput, RunError> {
            assert!(case.v0 >= 11.0, "deliberate test panic at v0 = {}", case.v0);
            ModelRegistry::standard().run(case, cancel)
        }
    }

    async fn store(policy: QueuePolicy) -> (tempfile::TempDir, SqliteStore) {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("w.db").display());
        (dir, SqliteStore::open(&url, policy).await.unwrap())
    }

    async fn wait_terminal(s: &SqliteStore, sweep: i64) {
        for _ in 0..500 {
            let c = s.sweep(sweep).await.unwrap().counts;
            if c.finished() == c.total() {
                return;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        panic!(
            "sweep {sweep} did not finish: {:?}",
            s.sweep(sweep).await.unwrap().counts
        );
    }

    /// A panicking case is discarded with the panic message; the same slot goes on to
    /// complete the other cases (one slot, so the panic and the rest share it).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_panic_fails_the_case_not_the_worker() {
        let (_d, s) = store(QueuePolicy::default()).await;
        let sw = s
            .create_sweep(
                &synthetic_sweep("p", &[(10.0, 20.0), (12.0, 20.0), (13.0, 20.0)], 0, 1),
                now_ms(),
            )
            .await
            .unwrap();
        let pool = WorkerPool::start(
            s.clone(),
            Arc::new(PanicsBelow11),
            WorkerConfig::new(1, Duration::from_secs(30)),
        );
        wait_terminal(&s, sw.id).await;
        let stats = pool.stats();
        pool.shutdown().await;
        let cases = s.cases(sw.id).await.unwrap();
        assert_eq!(cases[0].state, CaseState::Discarded);
        assert!(
            cases[0].error.as_deref().unwrap().contains("deliberate test panic"),
            "{:?}",
            cases[0].error
        );
        assert_eq!(
            (cases[1].state, cases[2].state),
            (CaseState::Completed, CaseState::Completed)
        );
        assert_eq!(PoolStats::get(&stats.failed), 1);
        assert_eq!(PoolStats::get(&stats.completed), 2);
    }

    /// Shutdown mid-case hands the case back: queued again, attempt not counted, the
    /// attempt recorded as released; and it takes far less than the 30 s model delay.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn shutdown_hands_running_cases_back() {
        let (_d, s) = store(QueuePolicy::default()).await;
        let v = serde_json::json!({"name": "slow", "scenario": {"model": "synthetic", "synthetic_delay": 30.0},
            "cases": [{"v0": 10.0, "beta": 20.0}, {"v0": 11.0, "beta": 20.0}]});
        let sweep = crate::sweep::validate(&v, &ModelRegistry::standard(), &crate::sweep::Limits::default()).unwrap();
        let sw = s.create_sweep(&sweep, now_ms()).await.unwrap();
        let pool = WorkerPool::start(
            s.clone(),
            Arc::new(ModelRegistry::standard()),
            WorkerConfig::new(2, Duration::from_secs(30)),
        );
        for _ in 0..500 {
            if s.sweep(sw.id).await.unwrap().counts.running == 2 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let t = std::time::Instant::now();
        pool.shutdown().await;
        assert!(t.elapsed() < Duration::from_secs(5), "shutdown took {:?}", t.elapsed());
        let cases = s.cases(sw.id).await.unwrap();
        for c in &cases {
            assert_eq!((c.state, c.attempt), (CaseState::Queued, 0));
            let d = s.case(c.id).await.unwrap();
            assert_eq!(d.attempts.len(), 1);
            assert_eq!(d.attempts[0].outcome.as_deref(), Some("released"));
        }
    }

    /// Cancelling a sweep reaches a running model through the heartbeat and its flag.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn cancel_reaches_the_running_model() {
        let policy = QueuePolicy {
            lease: Duration::from_millis(300),
            ..QueuePolicy::default()
        };
        let (_d, s) = store(policy).await;
        let v = serde_json::json!({"name": "slow", "scenario": {"model": "synthetic", "synthetic_delay": 30.0},
            "cases": [{"v0": 10.0, "beta": 20.0}, {"v0": 11.0, "beta": 20.0}]});
        let sweep = crate::sweep::validate(&v, &ModelRegistry::standard(), &crate::sweep::Limits::default()).unwrap();
        let sw = s.create_sweep(&sweep, now_ms()).await.unwrap();
        let pool = WorkerPool::start(
            s.clone(),
            Arc::new(ModelRegistry::standard()),
            WorkerConfig::new(1, policy.lease),
        );
        for _ in 0..500 {
            if s.sweep(sw.id).await.unwrap().counts.running == 1 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let t = std::time::Instant::now();
        let summary = s.cancel_sweep(sw.id, now_ms()).await.unwrap();
        assert_eq!((summary.cancelled, summary.stopping), (1, 1));
        wait_terminal(&s, sw.id).await;
        assert!(t.elapsed() < Duration::from_secs(3), "cancel took {:?}", t.elapsed());
        assert_eq!(s.sweep(sw.id).await.unwrap().counts.cancelled, 2);
        assert_eq!(PoolStats::get(&pool.stats().cancelled), 1);
        pool.shutdown().await;
    }
}
