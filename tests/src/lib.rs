//! Helpers shared by the end-to-end tests: a real server on 127.0.0.1:0 over a real SQLite
//! file (in-process, or the `ricochet` binary as a child process), waiting for sweeps, and
//! locating the binary.
//!
//! The process tests run `target/<profile>/ricochet`, built (or found fresh) by
//! [`ricochet_bin`].
#![warn(missing_docs)]
use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ricochet_service::api::{self, AppState};
use ricochet_service::lease::{CaseState, QueuePolicy};
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::{SqliteStore, Store};
use ricochet_service::worker::{WorkerConfig, WorkerPool};
use serde_json::{Value, json};

/// Queue timing for tests: 1 s leases, heartbeats every 0.2 s, 100 ms backoff.
pub const TEST_POLICY: QueuePolicy = QueuePolicy {
    lease: Duration::from_secs(1),
    backoff_base: Duration::from_millis(100),
    backoff_cap: Duration::from_millis(400),
};

/// The same timing as `ricochet` flags.
pub const TEST_QUEUE_FLAGS: [&str; 8] = [
    "--lease-seconds",
    "1",
    "--heartbeat-seconds",
    "0.2",
    "--backoff-seconds",
    "0.1",
    "--poll-seconds",
    "0.05",
];

/// `sqlite://<dir>/<name>`.
pub fn sqlite_url(dir: &Path, name: &str) -> String {
    format!("sqlite://{}", dir.join(name).display())
}

/// An in-process server: the API on a real port over a real SQLite file, with a pool.
#[derive(Debug)]
pub struct TestServer {
    /// `http://127.0.0.1:PORT`.
    pub url: String,
    /// The store (for checks that go behind the API).
    pub store: SqliteStore,
    /// The database URL.
    pub database_url: String,
    /// The scratch folder holding the database.
    pub dir: tempfile::TempDir,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    server: Option<tokio::task::JoinHandle<()>>,
    pool: Option<WorkerPool>,
}

impl TestServer {
    /// Starts a server with `slots` in-process worker slots (0: API only).
    pub async fn start(slots: usize) -> TestServer {
        let dir = tempfile::tempdir().unwrap();
        let database_url = sqlite_url(dir.path(), "queue.db");
        let store = SqliteStore::open(&database_url, TEST_POLICY).await.unwrap();
        let models = Arc::new(ModelRegistry::standard());
        let pool = (slots > 0).then(|| {
            let mut c = WorkerConfig::new(slots, TEST_POLICY.lease);
            c.poll = Duration::from_millis(50);
            WorkerPool::start(store.clone(), models.clone(), c)
        });
        let mut state = AppState::new(store.clone());
        state.models = models;
        state.wake = pool.as_ref().map(WorkerPool::waker);
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let url = format!("http://{}", listener.local_addr().unwrap());
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let server = tokio::spawn(async move {
            api::serve(listener, api::router(state), async {
                let _ = rx.await;
            })
            .await
            .unwrap();
        });
        TestServer {
            url,
            store,
            database_url,
            dir,
            stop: Some(tx),
            server: Some(server),
            pool,
        }
    }

    /// Stops the HTTP server and the pool (handing running cases back).
    pub async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(s) = self.server.take() {
            let _ = s.await;
        }
        if let Some(p) = self.pool.take() {
            p.shutdown().await;
        }
    }
}

/// Validates `sweep` and runs it on `store` with an in-process pool of two slots until every
/// case is terminal (at most `timeout`); returns its id.
pub async fn run_on<S: Store>(store: &S, sweep: &Value, timeout: Duration) -> i64 {
    let models = Arc::new(ModelRegistry::standard());
    let validated = ricochet_service::sweep::validate(sweep, &models, &ricochet_service::sweep::Limits::default())
        .unwrap_or_else(|e| panic!("{sweep}: {e}"));
    let id = store.create_sweep(&validated, store.now_ms()).await.unwrap().id;
    let mut config = WorkerConfig::new(2, TEST_POLICY.lease);
    config.poll = Duration::from_millis(20);
    let pool = WorkerPool::start(store.clone(), models, config);
    let start = Instant::now();
    while store.sweep(id).await.unwrap().finished_at.is_none() {
        assert!(start.elapsed() < timeout, "sweep {id} did not finish");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    pool.shutdown().await;
    id
}

/// POSTs a JSON sweep; returns (status, body).
pub async fn submit(client: &reqwest::Client, base: &str, sweep: &Value) -> (u16, Value) {
    let r = client
        .post(format!("{base}/api/sweeps"))
        .json(sweep)
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

/// GETs JSON.
pub async fn get_json(client: &reqwest::Client, url: &str) -> Value {
    let r = client.get(url).send().await.unwrap();
    assert!(r.status().is_success(), "GET {url}: {}", r.status());
    r.json().await.unwrap()
}

/// Polls `GET /api/sweeps/{id}` until `done(sweep)` holds; panics after `timeout`.
pub async fn wait_for(
    client: &reqwest::Client,
    base: &str,
    id: i64,
    timeout: Duration,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    loop {
        let s = get_json(client, &format!("{base}/api/sweeps/{id}")).await;
        if done(&s) {
            return s;
        }
        assert!(start.elapsed() < timeout, "sweep {id} not there after {timeout:?}: {s}");
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
}

/// Waits until every case of the sweep is in a terminal state.
pub async fn wait_finished(client: &reqwest::Client, base: &str, id: i64, timeout: Duration) -> Value {
    wait_for(client, base, id, timeout, |s| {
        s["status"] == "finished" || s["status"] == "cancelled"
    })
    .await
}

/// The `ricochet` binary of this test's profile (`target/<profile>/ricochet`), built once
/// per test process with `cargo build -p ricochet-service --bin ricochet` (a no-op when it
/// is fresh), so the processes tested are always the current code. `RICOCHET_BIN` overrides.
pub fn ricochet_bin() -> PathBuf {
    static BIN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BIN.get_or_init(|| {
        if let Ok(p) = std::env::var("RICOCHET_BIN") {
            return PathBuf::from(p);
        }
        let exe = std::env::current_exe().unwrap();
        // target/<profile>/deps/<test> -> target/<profile>/ricochet
        let profile_dir = exe.parent().and_then(Path::parent).unwrap().to_path_buf();
        let bin = profile_dir.join(format!("ricochet{}", std::env::consts::EXE_SUFFIX));
        let mut build = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        // Without the variables cargo sets for a running test (CARGO_PKG_*, CARGO_MANIFEST_DIR,
        // LD_LIBRARY_PATH...): build scripts that watch the environment would otherwise see a
        // change and rebuild half the dependency tree.
        for (key, _) in std::env::vars_os() {
            let k = key.to_string_lossy();
            let keep = matches!(k.as_ref(), "CARGO_HOME" | "CARGO_TARGET_DIR" | "CARGO_BUILD_JOBS");
            if (k.starts_with("CARGO_") && !keep) || k == "LD_LIBRARY_PATH" || k == "OUT_DIR" {
                build.env_remove(&key);
            }
        }
        build.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).args([
            "build",
            "-q",
            "-p",
            "ricochet-service",
            "--bin",
            "ricochet",
        ]);
        if profile_dir.file_name().is_some_and(|n| n == "release") {
            build.arg("--release");
        }
        if let Some(target) = profile_dir.parent() {
            build.arg("--target-dir").arg(target);
        }
        let status = build.status().expect("cargo runs");
        assert!(status.success(), "building the ricochet binary failed");
        assert!(bin.exists(), "{} missing after the build", bin.display());
        bin
    })
    .clone()
}

/// A child process killed (SIGKILL) when dropped.
#[derive(Debug)]
pub struct Proc {
    /// The child.
    pub child: Child,
}

impl Proc {
    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends a signal by name (`TERM`, `KILL`) with `kill(1)`.
    pub fn signal(&self, name: &str) {
        let ok = Command::new("kill")
            .arg(format!("-{name}"))
            .arg(self.pid().to_string())
            .status()
            .unwrap();
        assert!(ok.success(), "kill -{name} {} failed", self.pid());
    }

    /// Waits for the exit, at most `timeout`; returns whether it exited successfully.
    pub fn wait_exit(&mut self, timeout: Duration) -> bool {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.success();
            }
            assert!(
                start.elapsed() < timeout,
                "process {} still running after {timeout:?}",
                self.pid()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The children's log level: `RICOCHET_TEST_LOG`, default `warn` (lease rescues and
/// errors still show).
fn child_log_level() -> String {
    std::env::var("RICOCHET_TEST_LOG").unwrap_or_else(|_| "warn".to_owned())
}

/// Spawns `ricochet serve --bind 127.0.0.1:0 ...args` and returns it with its base URL
/// (read from its `listening on` line). Its logs go to the test's stderr.
pub fn spawn_serve(args: &[&str]) -> (Proc, String) {
    let mut child = Command::new(ricochet_bin())
        .arg("serve")
        .args(["--bind", "127.0.0.1:0"])
        .args(args)
        .env("RUST_LOG", child_log_level())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let mut lines = BufReader::new(stdout).lines();
    let url = loop {
        let line = lines.next().expect("serve exited before listening").unwrap();
        if let Some(u) = line.strip_prefix("listening on ") {
            break u.trim().to_owned();
        }
    };
    // Keep draining stdout so the child never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    (Proc { child }, url)
}

/// Spawns `ricochet worker ...args`.
pub fn spawn_worker(args: &[&str]) -> Proc {
    let child = Command::new(ricochet_bin())
        .arg("worker")
        .args(args)
        .env("RUST_LOG", child_log_level())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    Proc { child }
}

/// Whether Debian's chromium is installed.
pub fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser"].iter().find_map(|name| {
        std::env::var_os("PATH")
            .and_then(|paths| std::env::split_paths(&paths).map(|p| p.join(name)).find(|p| p.exists()))
    })
}

/// A sweep of `n` synthetic cases (v0 = 10, 11, ... m/s at 20 degrees), each sleeping
/// `delay` s, as JSON.
pub fn slow_sweep(name: &str, n: u32, delay: f64) -> Value {
    let v0: Vec<f64> = (0..n).map(|i| 10.0 + f64::from(i)).collect();
    json!({"name": name, "scenario": {"model": "synthetic", "synthetic_delay": delay}, "grid": {"v0": v0, "beta": [20.0]}})
}

/// Asserts that the sweep has `total` cases, every one completed, each by exactly one
/// attempt that ended `completed`; returns per case the outcomes of its attempts, oldest
/// first. Works on either backend.
pub async fn assert_each_completed_once<S: Store>(store: &S, sweep: i64, total: usize) -> HashMap<i64, Vec<String>> {
    let cases = store.cases(sweep).await.unwrap();
    assert_eq!(cases.len(), total);
    let mut outcomes = HashMap::new();
    for c in &cases {
        assert_eq!(c.state, CaseState::Completed, "case {}: {:?}", c.id, c.error);
        let d = store.case(c.id).await.unwrap();
        let o: Vec<String> = d
            .attempts
            .iter()
            .map(|a| a.outcome.clone().unwrap_or_default())
            .collect();
        assert_eq!(
            o.iter().filter(|x| *x == "completed").count(),
            1,
            "case {}: attempts {o:?}",
            c.id
        );
        outcomes.insert(c.id, o);
    }
    outcomes
}
