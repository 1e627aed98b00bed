//! `ricochet worker`: the worker loop as its own process, on this host or another, pulling
//! cases from the queue at `--database-url` (an SQLite file on this host, or a Postgres
//! server shared by many hosts). For batch jobs (`sweeps/slurm/`): `--idle-exit` ends a
//! drained worker, `--max-cases` bounds how much one job takes on.
use std::sync::Arc;
use std::time::Duration;

use clap::Args;
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::Store;
use ricochet_service::worker::{PoolStats, WorkerPool};

use super::common::{self, LimitArgs, QueueArgs};

/// Arguments of `ricochet worker`.
#[derive(Debug, Args)]
pub struct WorkerArgs {
    /// The queue's database: `sqlite://FILE` or `postgres://USER@HOST/DB`.
    #[arg(long, env = "RICOCHET_DATABASE_URL", default_value = common::DEFAULT_DATABASE_URL)]
    pub database_url: String,
    /// Concurrent cases (default: one per core).
    #[arg(long)]
    pub slots: Option<usize>,
    /// Exit after this many seconds without work (each slot; the process ends when all
    /// have): a drained worker leaves (default: run until stopped).
    #[arg(long)]
    pub idle_exit: Option<f64>,
    /// Claim at most this many cases in all, then exit once they are done (default: no
    /// limit).
    #[arg(long)]
    pub max_cases: Option<u64>,
    #[command(flatten)]
    pub queue: QueueArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Runs `ricochet worker`.
pub fn run(args: WorkerArgs) -> anyhow::Result<()> {
    common::init_tracing("info");
    common::runtime()?.block_on(async move {
        let slots = args.slots.unwrap_or_else(common::cores).max(1);
        // One connection per slot (claim, heartbeat and completion take turns) and one for
        // the worker heartbeat; opened as needed.
        let store = common::open_store(&args.database_url, args.queue.policy()?, slots as u32 + 1).await?;
        tracing::info!(
            backend = store.backend_name(),
            clock_offset_ms = store.clock_offset_ms(),
            "queue opened"
        );
        work(store, args).await
    })
}

async fn work<S: Store>(store: S, args: WorkerArgs) -> anyhow::Result<()> {
    let slots = args.slots.unwrap_or_else(common::cores).max(1);
    let mut config = args.queue.worker_config(slots)?;
    config.limits = args.limits.limits(slots)?;
    if let Some(s) = args.idle_exit {
        anyhow::ensure!(s.is_finite() && s >= 0.0, "--idle-exit: {s} is not a number of seconds");
        config.idle_exit = Some(Duration::from_secs_f64(s));
    }
    if let Some(n) = args.max_cases {
        anyhow::ensure!(n > 0, "--max-cases: must be at least 1");
        config.max_cases = Some(n);
    }
    let worker_id = config.worker_id.clone();
    let pool = WorkerPool::start(store, Arc::new(ModelRegistry::standard()), config);
    let stats = pool.stats();
    tracing::info!(worker = %worker_id, slots, database = %args.database_url, "worker started");
    println!("worker {worker_id} started with {slots} slot(s)");
    // Until every slot has gone idle and exited, or a signal asks the pool to stop (running
    // cases are then handed back).
    let stopper = pool.stopper();
    let signal = tokio::spawn(async move {
        common::shutdown_signal().await;
        stopper.stop();
    });
    pool.join().await;
    signal.abort();
    tracing::info!(
        worker = %worker_id,
        completed = PoolStats::get(&stats.completed),
        failed = PoolStats::get(&stats.failed),
        released = PoolStats::get(&stats.released),
        lease_lost = PoolStats::get(&stats.lease_lost),
        "worker stopped"
    );
    Ok(())
}
