//! What the `ricochet` subcommands share: queue timing flags, the database URL (which picks
//! the store: SQLite or Postgres), tracing, the runtime and the shutdown signal.
use std::time::Duration;

use clap::Args;
use ricochet_service::lease::QueuePolicy;
use ricochet_service::store::AnyStore;
use ricochet_solver::cost::CostLimits;

/// The default database: an SQLite file in the working directory.
pub const DEFAULT_DATABASE_URL: &str = "sqlite://ricochet.db";

/// Queue timing, shared by `serve`, `worker` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct QueueArgs {
    /// Lease length, s: a case whose worker sent no heartbeat for this long is rescued. The
    /// server and every worker of one queue use the same value.
    #[arg(long, default_value_t = QueuePolicy::default().lease.as_secs_f64())]
    pub lease_seconds: f64,
    /// Heartbeat interval, s (default: a third of the lease).
    #[arg(long)]
    pub heartbeat_seconds: Option<f64>,
    /// Backoff after a first failed attempt, s (doubling per attempt).
    #[arg(long, default_value_t = QueuePolicy::default().backoff_base.as_secs_f64())]
    pub backoff_seconds: f64,
    /// Longest backoff, s.
    #[arg(long, default_value_t = QueuePolicy::default().backoff_cap.as_secs_f64())]
    pub backoff_cap_seconds: f64,
    /// Time between claims while the queue is empty, s.
    #[arg(long, default_value_t = 0.25)]
    pub poll_seconds: f64,
}

fn secs(name: &str, s: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        s.is_finite() && s > 0.0,
        "--{name}: {s} is not a positive number of seconds"
    );
    Ok(Duration::from_secs_f64(s))
}

impl QueueArgs {
    /// The policy these flags give.
    pub fn policy(&self) -> anyhow::Result<QueuePolicy> {
        Ok(QueuePolicy {
            lease: secs("lease-seconds", self.lease_seconds)?,
            backoff_base: secs("backoff-seconds", self.backoff_seconds)?,
            backoff_cap: secs("backoff-cap-seconds", self.backoff_cap_seconds)?,
        })
    }

    /// A worker configuration with `slots` slots.
    pub fn worker_config(&self, slots: usize) -> anyhow::Result<ricochet_service::worker::WorkerConfig> {
        let policy = self.policy()?;
        let mut c = ricochet_service::worker::WorkerConfig::new(slots, policy.lease);
        if let Some(h) = self.heartbeat_seconds {
            c.heartbeat = secs("heartbeat-seconds", h)?;
        }
        anyhow::ensure!(
            c.heartbeat < policy.lease,
            "--heartbeat-seconds must be shorter than --lease-seconds"
        );
        c.poll = secs("poll-seconds", self.poll_seconds)?;
        Ok(c)
    }
}

/// Limits on each case's estimated cost (`ricochet_service::admission`), shared by
/// `serve`, `worker`, `sweep` and `run`.
#[derive(Debug, Clone, Args)]
pub struct LimitArgs {
    /// Peak memory per case, MB (default: half of this host's memory shared among the
    /// worker slots).
    #[arg(long)]
    pub max_case_memory_mb: Option<u64>,
    /// Time steps per case.
    #[arg(long, default_value_t = CostLimits::default().max_steps)]
    pub max_case_steps: u64,
    /// Samples of a case's time series.
    #[arg(long, default_value_t = CostLimits::default().max_series_samples)]
    pub max_series_samples: u64,
}

impl LimitArgs {
    /// The limits for `slots` concurrent cases on this host.
    pub fn limits(&self, slots: usize) -> anyhow::Result<CostLimits> {
        let mut l = ricochet_service::admission::default_limits(slots);
        if let Some(mb) = self.max_case_memory_mb {
            anyhow::ensure!(mb >= 1, "--max-case-memory-mb: must be at least 1");
            l.max_memory = mb.saturating_mul(1_000_000);
        }
        anyhow::ensure!(self.max_case_steps >= 1, "--max-case-steps: must be at least 1");
        anyhow::ensure!(self.max_series_samples >= 2, "--max-series-samples: must be at least 2");
        l.max_steps = self.max_case_steps;
        l.max_series_samples = self.max_series_samples;
        Ok(l)
    }
}

/// Opens the store a URL names (`sqlite://FILE` or `postgres://USER@HOST/DB`) with at most
/// `max_connections` Postgres connections, or SQLite reader connections beside its writer.
pub async fn open_store(url: &str, policy: QueuePolicy, max_connections: u32) -> anyhow::Result<AnyStore> {
    let store = AnyStore::open(url, policy, max_connections)
        .await
        .map_err(|e| anyhow::anyhow!("--database-url {url}: {e}"))?;
    if store.clock_offset_ms().abs() > 1000 {
        tracing::warn!(
            "this host's clock is {} ms behind the database's; the queue uses the database's",
            store.clock_offset_ms()
        );
    }
    Ok(store)
}

/// Logs to stderr at `RUST_LOG` (default `default_level`); panics are logged too, inside
/// the span of the case that panicked.
pub fn init_tracing(default_level: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .try_init();
    std::panic::set_hook(Box::new(|info| tracing::error!("panic: {info}")));
}

/// A multi-threaded tokio runtime.
pub fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread().enable_all().build()?)
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received");
}

/// One worker slot per core.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Reads a sweep file: TOML by default, JSON for `.json`.
pub fn read_sweep_value(path: &std::path::Path) -> anyhow::Result<serde_json::Value> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let parsed = if path.extension().is_some_and(|e| e == "json") {
        ricochet_service::json_input::parse_json(&text)
    } else {
        ricochet_service::json_input::parse_toml(&text)
    };
    parsed.map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// How a client reaches a server that has a token: `--token-file` or `RICOCHET_TOKEN`.
#[derive(Debug, Clone, Args)]
pub struct ClientAuthArgs {
    /// A file holding the server's access token.
    #[arg(long, conflicts_with = "token")]
    pub token_file: Option<std::path::PathBuf>,
    /// The server's access token.
    #[arg(long, env = "RICOCHET_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
}

impl ClientAuthArgs {
    /// An HTTP client that sends `Authorization: Bearer <token>` when a token is given.
    pub fn client(&self) -> anyhow::Result<reqwest::Client> {
        let token = match (&self.token_file, &self.token) {
            (Some(p), _) => Some(
                std::fs::read_to_string(p)
                    .map_err(|e| anyhow::anyhow!("--token-file {}: {e}", p.display()))?
                    .trim()
                    .to_owned(),
            ),
            (None, Some(t)) => Some(t.trim().to_owned()),
            (None, None) => None,
        };
        let mut headers = reqwest::header::HeaderMap::new();
        if let Some(t) = token {
            let mut v = reqwest::header::HeaderValue::from_str(&format!("Bearer {t}"))
                .map_err(|_| anyhow::anyhow!("the token holds characters a header cannot carry"))?;
            v.set_sensitive(true);
            headers.insert(reqwest::header::AUTHORIZATION, v);
        }
        Ok(reqwest::Client::builder().default_headers(headers).build()?)
    }
}
