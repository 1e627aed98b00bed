//! The OpenAPI document describes the server: Schemathesis (from PyPI) runs every check over
//! its examples, coverage, fuzzing and stateful phases, with a fixed seed, against a real
//! server on 127.0.0.1:0 with workers and a token, and must find nothing; accepted
//! submissions run to completed cases (the server has the `rom` and `synthetic` models, so
//! every accepted case takes milliseconds).
//!
//! Runs when Schemathesis is installed (`st` on PATH, or the `schemathesis` module of
//! `python3`); under `CI=true` a missing Schemathesis is a failure (`.ci/run` installs it
//! with `python3 -m pip install schemathesis==4.32.5`, or pipx, when it is missing).
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

use ricochet_e2e::{TEST_POLICY, sqlite_url};
use ricochet_service::api::security::Security;
use ricochet_service::api::{self, AppState};
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::{SqliteStore, Store};
use ricochet_service::worker::{WorkerConfig, WorkerPool};

const TOKEN: &str = "schemathesis-token-0123456789";

/// The command that runs Schemathesis: `st` on PATH, else `python3 -m schemathesis.cli`
/// where `python3` has the module (a `pip install --user` whose scripts are off PATH).
fn schemathesis() -> Option<Command> {
    let on_path = std::env::var_os("PATH")
        .and_then(|paths| std::env::split_paths(&paths).map(|p| p.join("st")).find(|p| p.exists()));
    if let Some(st) = on_path {
        return Some(Command::new(st));
    }
    let module = Command::new("python3")
        .args(["-c", "import schemathesis.cli"])
        .output()
        .is_ok_and(|o| o.status.success());
    module.then(|| {
        let mut c = Command::new("python3");
        c.args(["-m", "schemathesis.cli"]);
        c
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_nothing_and_submissions_complete() {
    let Some(mut st) = schemathesis() else {
        assert!(
            std::env::var("CI").map_or(true, |v| v != "true"),
            "CI=true and Schemathesis is not installed: neither `st` on PATH nor python3's \
             `schemathesis` module. .ci/run installs it with `python3 -m pip install schemathesis==4.32.5` \
             (or pipx) and says above why that failed (no pip, or PyPI not reachable)."
        );
        eprintln!("NOTICE: schemathesis (st) is not installed; skipping the OpenAPI conformance run");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let store = SqliteStore::open(&sqlite_url(dir.path(), "q.db"), TEST_POLICY)
        .await
        .unwrap();
    let mut models = ModelRegistry::empty();
    models.register(Arc::new(ricochet_service::synthetic::SyntheticModel));
    models.register(Arc::new(ricochet_service::solver_model::SolverModel::new(
        ricochet_solver::scenario::ModelKind::Rom,
    )));
    let models = Arc::new(models);
    let mut config = WorkerConfig::new(2, TEST_POLICY.lease);
    config.poll = Duration::from_millis(50);
    let pool = WorkerPool::start(store.clone(), models.clone(), config);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let mut state = AppState::new(store.clone());
    state.models = models;
    state.wake = Some(pool.waker());
    state.security = Arc::new(Security {
        token: Some(TOKEN.into()),
        allowed_hosts: Security::default_hosts(&addr, &[]),
    });
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        api::serve(listener, api::router(state), async {
            let _ = rx.await;
        })
        .await
        .unwrap();
    });
    let base = format!("http://{addr}");
    let report = dir.path().join("st");
    // The positive-data check takes the documented 422 besides its usual answers: 422 is the
    // server's word for values the schema admits but the model's own checks refuse (rules
    // across fields, such as a cell size against the sphere's radius) or the admission limits
    // refuse (a case's cost estimate, the cases per sweep), which depend on the server's
    // settings and which no JSON Schema states. Every other check keeps its defaults.
    let config = dir.path().join("schemathesis.toml");
    std::fs::write(
        &config,
        "[checks.positive_data_acceptance]\n\
         expected-statuses = [\"2xx\", \"3xx\", \"401\", \"403\", \"404\", \"409\", \"422\", \"429\", \"5xx\"]\n",
    )
    .unwrap();
    let run = {
        let base = base.clone();
        let report = report.clone();
        tokio::task::spawn_blocking(move || {
            st.arg("--config-file")
                .arg(&config)
                .args(["run", &format!("{base}/api/openapi.json")])
                .args(["--checks", "all", "--phases", "examples,coverage,fuzzing,stateful"])
                .args(["--seed", "20261221", "--max-examples", "30", "--workers", "2"])
                .args([
                    "--generation-deterministic",
                    "--max-time",
                    "60",
                    "--request-timeout",
                    "20",
                ])
                .args(["-H", &format!("Authorization: Bearer {TOKEN}")])
                .arg("--report-dir")
                .arg(&report)
                .env("NO_COLOR", "1")
                .output()
                .expect("st runs")
        })
        .await
        .unwrap()
    };
    let out = format!(
        "{}\n{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    // Schemathesis's summary (shown with --nocapture, and above a failure).
    eprintln!("{out}");
    // Accepted submissions run to completed cases (the queue need not drain: generated
    // sweeps may hold thousands of cases).
    let sweeps = store.list_sweeps().await.unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    loop {
        let c = store.queue_counts().await.unwrap();
        if c.completed > 0 || c.queued + c.running + c.retryable == 0 || std::time::Instant::now() > deadline {
            break;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let counts = store.queue_counts().await.unwrap();
    let _ = tx.send(());
    let _ = server.await;
    pool.shutdown().await;
    assert!(run.status.success(), "schemathesis found failures:\n{out}");
    assert!(!sweeps.is_empty(), "no generated submission was accepted:\n{out}");
    assert!(counts.completed > 0, "no accepted case completed: {counts:?}");
}
