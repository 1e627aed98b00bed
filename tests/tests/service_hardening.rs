//! The service under hostile input: a real server on 127.0.0.1:0 over a real SQLite file with
//! in-process workers. Cases that would take a worker down are refused at submission with the
//! field named; a case stored over the limits is discarded by the worker while the server
//! keeps serving; the token, Origin, Host and content-type rules hold; every error is the
//! JSON error body; idempotent submission, duplicate keys, names and bounds.
use std::sync::Arc;
use std::time::Duration;

use ricochet_e2e::{TEST_POLICY, ricochet_bin, sqlite_url, wait_finished, wait_for};
use ricochet_service::api::security::Security;
use ricochet_service::api::{self, AppState};
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::{SqliteStore, Store};
use ricochet_service::sweep::{self, Limits};
use ricochet_service::worker::{WorkerConfig, WorkerPool};
use ricochet_solver::cost::CostLimits;
use serde_json::{Value, json};

const TOKEN: &str = "s3cret-token-for-tests-0123456789";

struct Server {
    url: String,
    addr: std::net::SocketAddr,
    store: SqliteStore,
    _dir: tempfile::TempDir,
    stop: tokio::sync::oneshot::Sender<()>,
    server: tokio::task::JoinHandle<()>,
    pool: Option<WorkerPool>,
}

/// A server with `slots` worker slots, these limits, and this security policy.
async fn start(slots: usize, limits: CostLimits, security: Security) -> Server {
    let dir = tempfile::tempdir().unwrap();
    let store = SqliteStore::open(&sqlite_url(dir.path(), "q.db"), TEST_POLICY)
        .await
        .unwrap();
    let models = Arc::new(ModelRegistry::standard());
    let pool = (slots > 0).then(|| {
        let mut c = WorkerConfig::new(slots, TEST_POLICY.lease);
        c.poll = Duration::from_millis(50);
        c.limits = limits;
        WorkerPool::start(store.clone(), models.clone(), c)
    });
    let mut state = AppState::new(store.clone());
    state.models = models;
    state.limits.cost = limits;
    state.wake = pool.as_ref().map(WorkerPool::waker);
    state.security = Arc::new(security);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        api::serve(listener, api::router(state), async {
            let _ = rx.await;
        })
        .await
        .unwrap();
    });
    Server {
        url: format!("http://{addr}"),
        addr,
        store,
        _dir: dir,
        stop: tx,
        server,
        pool,
    }
}

impl Server {
    async fn stop(self) {
        let _ = self.stop.send(());
        let _ = self.server.await;
        if let Some(p) = self.pool {
            p.shutdown().await;
        }
    }
}

async fn post(c: &reqwest::Client, url: &str, body: &Value) -> (u16, Value) {
    let r = c.post(url).json(body).send().await.unwrap();
    let status = r.status().as_u16();
    (status, r.json().await.unwrap_or(Value::Null))
}

fn one_case(scenario: Value) -> Value {
    json!({"name": "bomb", "scenario": scenario, "cases": [{"v0": 16.83, "beta": 20.0}]})
}

/// Each case of the issue that took the process down or grew without bound is refused at
/// submission with a 422 naming the field, the estimate and the limit; nothing is stored.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bombs_are_refused_at_submission_naming_the_field() {
    let srv = start(0, CostLimits::default(), Security::default()).await;
    let c = reqwest::Client::new();
    let bombs = [
        (
            json!({"model": "cel", "tank": {"mesh_size": 0.00025}}),
            "scenario.tank.mesh_size",
        ),
        (
            json!({"model": "cel", "tank": {"mesh_size": 1e-4}}),
            "scenario.tank.mesh_size",
        ),
        (
            json!({"model": "rom", "duration": 10.0, "outputs": {"sample_interval": 1e-7}}),
            "scenario.outputs.sample_interval",
        ),
        (
            json!({"model": "cel", "duration": 10.0, "outputs": {"sample_interval": 1e-7}}),
            "scenario.outputs.sample_interval",
        ),
        (
            json!({"model": "rom", "gravity": 0.0, "duration": 10.0, "tank": {"length": 100.0}}),
            "scenario.outputs.sample_interval",
        ),
        (json!({"model": "cel", "duration": 10.0}), "scenario.duration"),
    ];
    for (scenario, field) in bombs {
        let (status, body) = post(&c, &format!("{}/api/sweeps", srv.url), &one_case(scenario.clone())).await;
        assert_eq!(status, 422, "{scenario}: {body}");
        assert_eq!(body["error"]["field"], field, "{scenario}: {body}");
        let msg = body["error"]["message"].as_str().unwrap();
        assert!(msg.contains("needs about") && msg.contains("the limit is"), "{msg}");
    }
    // The gravity-free ROM case in the long tank at the default duration fits and is accepted.
    let (status, body) = post(
        &c,
        &format!("{}/api/sweeps", srv.url),
        &one_case(json!({"model": "rom", "gravity": 0.0, "tank": {"length": 100.0}})),
    )
    .await;
    assert_eq!(status, 201, "{body}");
    assert_eq!(srv.store.list_sweeps().await.unwrap().len(), 1);
    srv.stop().await;
}

/// A case stored over the worker's limits (by an older build, or under other limits) is
/// discarded with the reason before it runs; the server goes on serving and running cases.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stored_case_over_the_limits_is_discarded_and_the_server_keeps_serving() {
    let srv = start(1, CostLimits::default(), Security::default()).await;
    let c = reqwest::Client::new();
    let huge = Limits {
        cost: CostLimits {
            max_memory: u64::MAX,
            max_steps: u64::MAX,
            max_series_samples: u64::MAX,
        },
        ..Limits::default()
    };
    let v = one_case(json!({"model": "cel", "tank": {"mesh_size": 0.00025}}));
    let validated = sweep::validate(&v, &ModelRegistry::standard(), &huge).unwrap();
    let created = srv.store.create_sweep(&validated, srv.store.now_ms()).await.unwrap();
    let s = wait_finished(&c, &srv.url, created.id, Duration::from_secs(30)).await;
    assert_eq!(s["counts"]["discarded"], 1, "{s}");
    let cases: Value = c
        .get(format!("{}/api/sweeps/{}/cases", srv.url, created.id))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let err = cases[0]["error"].as_str().unwrap_or_default();
    assert!(
        err.contains("scenario.tank.mesh_size") && err.contains("the limit is"),
        "{cases}"
    );
    // Still serving, and still running cases.
    let h = c.get(format!("{}/healthz", srv.url)).send().await.unwrap();
    assert_eq!(h.status(), 200);
    let (status, ok) = post(
        &c,
        &format!("{}/api/sweeps", srv.url),
        &json!({"name": "after", "scenario": {"model": "rom"}, "cases": [{"v0": 16.83, "beta": 20.0}]}),
    )
    .await;
    assert_eq!(status, 201, "{ok}");
    let s = wait_finished(&c, &srv.url, ok["id"].as_i64().unwrap(), Duration::from_secs(60)).await;
    assert_eq!(s["counts"]["completed"], 1, "{s}");
    srv.stop().await;
}

/// With a token: `/api` needs the bearer token (401 without, 401 with a wrong one), the
/// pages need the cookie that `?token=` hands off, `/healthz` stays open.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_token_is_required_when_set_and_refused_when_wrong() {
    let srv = start(
        0,
        CostLimits::default(),
        Security {
            token: Some(TOKEN.into()),
            allowed_hosts: Vec::new(),
        },
    )
    .await;
    let c = reqwest::Client::builder()
        .redirect(reqwest::redirect::Policy::none())
        .build()
        .unwrap();
    let r = c.get(format!("{}/api/sweeps", srv.url)).send().await.unwrap();
    assert_eq!(r.status(), 401);
    assert_eq!(r.headers()["www-authenticate"], "Bearer");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["error"]["field"], "authorization");
    let r = c
        .get(format!("{}/api/sweeps", srv.url))
        .bearer_auth("wrong-token-wrong-token")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    let r = c
        .get(format!("{}/api/sweeps", srv.url))
        .bearer_auth(TOKEN)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(
        c.get(format!("{}/healthz", srv.url)).send().await.unwrap().status(),
        200
    );
    // A page: the login form without the cookie; ?token= sets it and redirects.
    let r = c.get(format!("{}/", srv.url)).send().await.unwrap();
    assert_eq!(r.status(), 401);
    assert!(r.text().await.unwrap().contains("action=\"/login\""));
    let r = c.get(format!("{}/?token={TOKEN}", srv.url)).send().await.unwrap();
    assert_eq!(r.status(), 303);
    assert_eq!(r.headers()["location"], "/");
    let cookie = r.headers()["set-cookie"].to_str().unwrap().to_owned();
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    let pair = cookie.split(';').next().unwrap().to_owned();
    let r = c
        .get(format!("{}/", srv.url))
        .header("cookie", &pair)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    // The login form's POST sets the same cookie.
    let r = c
        .post(format!("{}/login", srv.url))
        .header("content-type", "application/x-www-form-urlencoded")
        .body(format!("token={TOKEN}&next=%2Fsweeps%2F1"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 303);
    assert_eq!(r.headers()["location"], "/sweeps/1");
    let r = c
        .get(format!("{}/?token=nope-nope-nope-nope", srv.url))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    srv.stop().await;
}

/// Browser safety: a cross-origin POST, a POST without a JSON content type (a `no-cors`
/// text POST, a form) and a foreign Host are refused; every answer carries the security
/// headers; 404 and 405 are the JSON error body.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cross_origin_content_type_and_host_are_refused_and_errors_are_json() {
    let hosts = Security::default_hosts(&"127.0.0.1:0".parse().unwrap(), &[]);
    let srv = start(
        0,
        CostLimits::default(),
        Security {
            token: None,
            allowed_hosts: hosts,
        },
    )
    .await;
    let c = reqwest::Client::new();
    let sweep = json!({"name": "x", "scenario": {"model": "synthetic"}, "cases": [{"v0": 10.0, "beta": 20.0}]});
    let url = format!("{}/api/sweeps", srv.url);
    let r = c
        .post(&url)
        .header("origin", "http://evil.example")
        .json(&sweep)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
    assert_eq!(r.json::<Value>().await.unwrap()["error"]["field"], "origin");
    let r = c
        .post(format!("{}/api/sweeps/1/cancel", srv.url))
        .header("sec-fetch-site", "cross-site")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
    for ctype in [None, Some("text/plain"), Some("application/x-www-form-urlencoded")] {
        let mut req = c.post(&url).body(sweep.to_string());
        if let Some(t) = ctype {
            req = req.header("content-type", t);
        }
        let r = req.send().await.unwrap();
        assert_eq!(r.status(), 415, "{ctype:?}");
        assert_eq!(r.json::<Value>().await.unwrap()["error"]["field"], "content-type");
    }
    // Same origin is fine.
    let r = c
        .post(&url)
        .header("origin", srv.url.clone())
        .json(&sweep)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert!(
        r.headers()["content-security-policy"]
            .to_str()
            .unwrap()
            .contains("frame-ancestors 'none'")
    );
    assert_eq!(r.headers()["x-content-type-options"], "nosniff");
    // A foreign Host (DNS rebinding).
    let r = c
        .get(format!("{}/api/sweeps", srv.url))
        .header("host", format!("rebind.example:{}", srv.addr.port()))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
    assert_eq!(r.json::<Value>().await.unwrap()["error"]["field"], "host");
    // 405 and 404: the JSON error body.
    for (method, path, status) in [
        (reqwest::Method::DELETE, "/api/sweeps", 405),
        (reqwest::Method::PUT, "/api/sweeps/1", 405),
        (reqwest::Method::GET, "/api/sweeps/1/cancel", 405),
        (reqwest::Method::GET, "/api/nothing-here", 404),
    ] {
        let r = c
            .request(method.clone(), format!("{}{path}", srv.url))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), status, "{method} {path}");
        assert!(
            r.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("application/json")
        );
        let body: Value = r.json().await.unwrap();
        assert_eq!(body["error"]["status"], status, "{body}");
        assert!(!body["error"]["message"].as_str().unwrap().is_empty());
    }
    srv.stop().await;
}

/// `serve` refuses a non-loopback address without a token unless `--insecure`.
#[test]
fn serve_refuses_a_public_bind_without_a_token() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(ricochet_bin())
        .args(["serve", "--bind", "0.0.0.0:0", "--workers", "0", "--database-url"])
        .arg(sqlite_url(dir.path(), "q.db"))
        .env_remove("RICOCHET_TOKEN")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("needs a token") && err.contains("--insecure"), "{err}");
}

/// Submission rules: an Idempotency-Key retry returns the same sweep (200) and creates
/// nothing; duplicate keys are refused naming the key; names without bidirectional controls;
/// physical lower bounds; non-finite numbers get the status of other bad values; readable
/// numbers; a finished sweep stays finished when cancelled.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_duplicate_keys_names_bounds_and_cancelling_a_finished_sweep() {
    let srv = start(1, CostLimits::default(), Security::default()).await;
    let c = reqwest::Client::new();
    let url = format!("{}/api/sweeps", srv.url);
    let sweep = json!({"name": "once", "scenario": {"model": "synthetic"}, "cases": [{"v0": 10.0, "beta": 20.0}]});
    let send = |key: &'static str, body: Value| {
        let c = c.clone();
        let url = url.clone();
        async move {
            let r = c
                .post(&url)
                .header("idempotency-key", key)
                .json(&body)
                .send()
                .await
                .unwrap();
            (r.status().as_u16(), r.json::<Value>().await.unwrap())
        }
    };
    let (s1, a) = send("key-1", sweep.clone()).await;
    let (s2, b) = send("key-1", sweep.clone()).await;
    assert_eq!((s1, s2), (201, 200), "{a} {b}");
    assert_eq!(a["id"], b["id"]);
    assert_eq!(b["replayed"], true);
    assert_eq!(srv.store.list_sweeps().await.unwrap().len(), 1);
    let (s3, e) = send(
        "key-1",
        json!({"name": "other", "scenario": {"model": "synthetic"}, "cases": [{"v0": 11.0, "beta": 20.0}]}),
    )
    .await;
    assert_eq!(s3, 422, "{e}");
    assert_eq!(e["error"]["field"], "idempotency-key");

    let raw = |text: &'static str| {
        let c = c.clone();
        let url = url.clone();
        async move {
            let r = c
                .post(&url)
                .header("content-type", "application/json")
                .body(text)
                .send()
                .await
                .unwrap();
            (r.status().as_u16(), r.json::<Value>().await.unwrap())
        }
    };
    let (s, e) =
        raw(r#"{"name": "a", "name": "b", "scenario": {"model": "synthetic"}, "cases": [{"v0": 10, "beta": 20}]}"#)
            .await;
    assert_eq!((s, e["error"]["field"].as_str()), (400, Some("name")), "{e}");
    assert!(e["error"]["message"].as_str().unwrap().contains("duplicate key"));
    let (s, e) = raw(r#"{"name": "x", "scenario": {"model": "synthetic"}, "cases": [{"v0": NaN, "beta": 20}]}"#).await;
    assert_eq!((s, e["error"]["field"].as_str()), (422, Some("cases[0].v0")), "{e}");
    let (s, e) =
        raw(r#"{"name": "x", "scenario": {"model": "synthetic"}, "cases": [{"v0": 5e-324, "beta": 20}]}"#).await;
    assert_eq!((s, e["error"]["field"].as_str()), (422, Some("cases[0].v0")), "{e}");
    let (s, e) =
        raw(r#"{"name": "x", "scenario": {"model": "synthetic"}, "cases": [{"v0": 1e308, "beta": 20}]}"#).await;
    assert_eq!(s, 422);
    let msg = e["error"]["message"].as_str().unwrap();
    assert!(msg.contains("1e308") && msg.len() < 200, "{msg}");
    let (s, e) = post(
        &c,
        &url,
        &json!({"name": "evil\u{202E}txt.exe", "scenario": {"model": "synthetic"}, "cases": [{"v0": 10.0, "beta": 20.0}]}),
    )
    .await;
    assert_eq!((s, e["error"]["field"].as_str()), (422, Some("name")), "{e}");

    // Cancelling a finished sweep leaves it finished.
    let id = a["id"].as_i64().unwrap();
    wait_finished(&c, &srv.url, id, Duration::from_secs(30)).await;
    let r = c.post(format!("{url}/{id}/cancel")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let s = wait_for(&c, &srv.url, id, Duration::from_secs(5), |_| true).await;
    assert_eq!(s["status"], "finished", "{s}");
    srv.stop().await;
}
