//! `ricochet serve`: the REST API, the HTML pages and (unless `--workers 0`) a worker pool,
//! on one store.
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use clap::Args;
use ricochet_service::api::security::Security;
use ricochet_service::api::{self, AppState};
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::any::Backend;
use ricochet_service::store::{Store, sqlite};
use ricochet_service::worker::WorkerPool;

use super::common::{self, LimitArgs, QueueArgs};

/// Arguments of `ricochet serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free one; the chosen address is printed).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// The queue's database: `sqlite://FILE` (this host) or `postgres://USER@HOST/DB`
    /// (shared with workers on other hosts).
    #[arg(long, env = "RICOCHET_DATABASE_URL", default_value = common::DEFAULT_DATABASE_URL)]
    pub database_url: String,
    /// In-process worker slots (default: one per core; 0 for an API-only server).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Most cases per sweep.
    #[arg(long, default_value_t = 10_000)]
    pub max_cases: usize,
    /// Largest request body, bytes.
    #[arg(long, default_value_t = api::DEFAULT_BODY_LIMIT)]
    pub body_limit: usize,
    /// A file holding the access token (one line): every `/api` call and page then needs it.
    #[arg(long, conflicts_with = "token")]
    pub token_file: Option<std::path::PathBuf>,
    /// The access token itself (prefer the environment variable or --token-file: command
    /// lines are visible to other users).
    #[arg(long, env = "RICOCHET_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Database connections for the API's reads: SQLite's reader connections beside its
    /// one writer (default four per core, 4 to 32: reads are CPU work, so more only queue
    /// on the cores), or the Postgres pool (default the worker slots + 8).
    #[arg(long)]
    pub db_connections: Option<u32>,
    /// Serve a non-loopback address without a token.
    #[arg(long)]
    pub insecure: bool,
    /// A host name clients use to reach this server (repeatable; `*` for any). Default:
    /// the bind address, localhost, the loopback addresses and this host's name.
    #[arg(long = "allowed-host")]
    pub allowed_hosts: Vec<String>,
    #[command(flatten)]
    pub queue: QueueArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The token from `--token-file` or `--token`/`RICOCHET_TOKEN`, checked: at least 16
/// printable ASCII characters.
pub fn read_token(file: Option<&std::path::Path>, value: Option<&str>) -> anyhow::Result<Option<String>> {
    let (token, source) = match (file, value) {
        (Some(p), _) => (
            std::fs::read_to_string(p)
                .map_err(|e| anyhow::anyhow!("--token-file {}: {e}", p.display()))?
                .trim()
                .to_owned(),
            "--token-file",
        ),
        (None, Some(v)) => (v.trim().to_owned(), "--token / RICOCHET_TOKEN"),
        (None, None) => return Ok(None),
    };
    anyhow::ensure!(
        token.len() >= 16 && token.bytes().all(|b| b.is_ascii_graphic()),
        "{source}: the token must be at least 16 printable ASCII characters without spaces"
    );
    Ok(Some(token))
}

/// Runs `ricochet serve`.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    common::init_tracing("info");
    common::runtime()?.block_on(async move {
        let connections = match args.db_connections {
            Some(n) => {
                anyhow::ensure!(n >= 1, "--db-connections: must be at least 1");
                n
            }
            None => default_connections(&args.database_url, args.workers),
        };
        let store = common::open_store(&args.database_url, args.queue.policy()?, connections).await?;
        serve(store, args).await
    })
}

/// The default of `--db-connections`: SQLite's readers for this machine's cores
/// ([`sqlite::readers_for`]; the in-process workers write through the one writer), or for
/// Postgres the worker slots' connections plus 8 for the API's reads.
pub fn default_connections(database_url: &str, workers: Option<usize>) -> u32 {
    match Backend::of_url(database_url) {
        Ok(Backend::Sqlite) => sqlite::readers_for(common::cores()),
        _ => workers.unwrap_or_else(common::cores) as u32 + 8,
    }
}

async fn serve<S: Store>(store: S, args: ServeArgs) -> anyhow::Result<()> {
    let token = read_token(args.token_file.as_deref(), args.token.as_deref())?;
    anyhow::ensure!(
        token.is_some() || args.bind.ip().is_loopback() || args.insecure,
        "--bind {}: a non-loopback address needs a token (--token-file or RICOCHET_TOKEN), or --insecure",
        args.bind
    );
    let security = Arc::new(Security {
        token,
        allowed_hosts: Security::default_hosts(&args.bind, &args.allowed_hosts),
    });
    let models = Arc::new(ModelRegistry::standard());
    let slots = args.workers.unwrap_or_else(common::cores);
    // Admission uses the budget of this server's slots (one, for an API-only server).
    let limits = args.limits.limits(slots.max(1))?;
    let pool = (slots > 0).then(|| -> anyhow::Result<WorkerPool> {
        let mut config = args.queue.worker_config(slots)?;
        config.limits = limits;
        Ok(WorkerPool::start(store.clone(), models.clone(), config))
    });
    let pool = pool.transpose()?;
    // Rescue expired leases even when no in-process worker claims (API-only servers).
    let reaper = {
        let store = store.clone();
        let every = (store.policy().lease / 2).max(Duration::from_millis(100));
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(every).await;
                match store.rescue_expired(store.now_ms()).await {
                    Ok(0) => {}
                    Ok(n) => tracing::warn!("rescued {n} case(s) with expired leases"),
                    Err(e) => tracing::error!("rescue failed: {e}"),
                }
            }
        })
    };
    let mut state = AppState::new(store.clone());
    state.models = models;
    state.limits.max_cases = args.max_cases;
    state.limits.cost = limits;
    state.body_limit = args.body_limit;
    state.wake = pool.as_ref().map(WorkerPool::waker);
    state.security = security;
    let listener = tokio::net::TcpListener::bind(args.bind).await?;
    let addr = listener.local_addr()?;
    tracing::info!(workers = slots, database = %args.database_url, "listening on http://{addr}");
    // Tests and scripts read the address from this line.
    println!("listening on http://{addr}");
    api::serve(listener, api::router(state), common::shutdown_signal()).await?;
    tracing::info!("HTTP server stopped; stopping workers (running cases are handed back)");
    if let Some(pool) = pool {
        pool.shutdown().await;
    }
    reaper.abort();
    tracing::info!("stopped");
    Ok(())
}
