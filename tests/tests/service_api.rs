//! End-to-end tests of the sweep service's REST API: a real server on 127.0.0.1:0 over a
//! real SQLite file, with in-process workers running the synthetic test model.
use std::collections::HashSet;
use std::time::Duration;

use ricochet_e2e::{TestServer, get_json, submit, wait_finished, wait_for};
use ricochet_service::model::{CancelFlag, CaseRunner, ModelRegistry, ResolvedCase};
use ricochet_service::store::Store;
use serde_json::{Value, json};

fn grid_sweep(name: &str) -> Value {
    json!({
        "name": name,
        "scenario": { "model": "synthetic" },
        "grid": { "v0": [10.0, 20.0, 30.0, 40.0], "beta": [10.0, 20.0, 30.0], "shear_modulus": [89170.0, 300000.0], "rigid": true },
    })
}

/// A sweep submitted over HTTP completes, and every cell of its phase maps (each metric,
/// each stiffness) equals the metric of the same resolved case run directly through the
/// model, exactly (the synthetic model is deterministic closed-form code: tolerance 0).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submitted_sweep_completes_and_phase_maps_match_direct_runs() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let (status, created) = submit(&c, &srv.url, &grid_sweep("grid")).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    assert_eq!(created["cases"], 36);
    let s = wait_finished(&c, &srv.url, id, Duration::from_secs(30)).await;
    assert_eq!(s["counts"]["completed"], 36, "{s}");
    assert_eq!(s["progress"], 1.0);

    let models = ModelRegistry::standard();
    for stiffness in ["89170", "300000", "rigid"] {
        for metric in ["outcome", "energy_ratio", "collision_time", "deformation_time"] {
            let map = get_json(
                &c,
                &format!(
                    "{}/api/sweeps/{id}/phase-map?metric={metric}&shear_modulus={stiffness}",
                    srv.url
                ),
            )
            .await;
            assert_eq!(map["v0"], json!([10.0, 20.0, 30.0, 40.0]));
            assert_eq!(map["beta"], json!([10.0, 20.0, 30.0]));
            for (i, row) in map["cells"].as_array().unwrap().iter().enumerate() {
                for (j, cell) in row.as_array().unwrap().iter().enumerate() {
                    let case_id = cell["case_id"].as_i64().unwrap();
                    let detail = srv.store.case(case_id).await.unwrap();
                    assert_eq!(detail.row.v0, map["v0"][j].as_f64().unwrap());
                    assert_eq!(detail.row.beta, map["beta"][i].as_f64().unwrap());
                    let case: ResolvedCase = serde_json::from_value(detail.input).unwrap();
                    let direct = models.run(&case, &CancelFlag::new()).unwrap().metrics;
                    let expected = match metric {
                        "outcome" => json!(direct.outcome.name()),
                        m => direct.value(m).map_or(Value::Null, |v| json!(v)),
                    };
                    assert_eq!(cell["value"], expected, "{metric} at {stiffness}, beta {i}, v0 {j}");
                }
            }
        }
    }
    // Several stiffnesses and none chosen: the lowest modulus, with every stiffness listed;
    // a stiffness the sweep does not have: 404 naming shear_modulus.
    let first = get_json(&c, &format!("{}/api/sweeps/{id}/phase-map", srv.url)).await;
    let listed = first["stiffnesses"].as_array().unwrap();
    assert!(listed.len() > 1, "{first}");
    assert_eq!(first["stiffness"], listed[0], "{first}");
    let r = c
        .get(format!("{}/api/sweeps/{id}/phase-map?shear_modulus=123456", srv.url))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.json::<Value>().await.unwrap()["error"]["field"], "shear_modulus");
    // The SVG picture and the CSV table.
    let r = c
        .get(format!("{}/api/sweeps/{id}/phase-map.svg?shear_modulus=rigid", srv.url))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    assert!(r.text().await.unwrap().starts_with("<svg"));
    let csv = c
        .get(format!("{}/api/sweeps/{id}/cases?format=csv", srv.url))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(csv.lines().count(), 37);
    assert!(csv.starts_with("case_id,ordinal,state,v0,beta"));
    // A case with its time series and attempts.
    let cases = get_json(&c, &format!("{}/api/sweeps/{id}/cases", srv.url)).await;
    let first = cases[0]["id"].as_i64().unwrap();
    let d = get_json(&c, &format!("{}/api/cases/{first}", srv.url)).await;
    assert_eq!(d["time_series"]["t"].as_array().unwrap().len(), 11);
    assert_eq!(d["attempts"][0]["outcome"], "completed");
    srv.stop().await;
}

/// Submitting a finished sweep again reuses every result: completed at once, no compute
/// time, identical metrics, and no case claimed by a worker.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn resubmitting_a_finished_sweep_reuses_every_result() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let (_, first) = submit(&c, &srv.url, &grid_sweep("once")).await;
    let a = first["id"].as_i64().unwrap();
    wait_finished(&c, &srv.url, a, Duration::from_secs(30)).await;
    let (status, again) = submit(&c, &srv.url, &grid_sweep("twice")).await;
    assert_eq!(status, 201);
    assert_eq!(
        (again["cases"].as_u64(), again["reused"].as_u64()),
        (Some(36), Some(36))
    );
    let b = again["id"].as_i64().unwrap();
    let s = get_json(&c, &format!("{}/api/sweeps/{b}", srv.url)).await;
    assert_eq!(s["status"], "finished");
    assert_eq!(s["compute_time"], 0.0);
    let ca = get_json(&c, &format!("{}/api/sweeps/{a}/cases", srv.url)).await;
    let cb = get_json(&c, &format!("{}/api/sweeps/{b}/cases", srv.url)).await;
    for (x, y) in ca.as_array().unwrap().iter().zip(cb.as_array().unwrap()) {
        assert_eq!(x["input_hash"], y["input_hash"]);
        assert_eq!(x["metrics"], y["metrics"]);
        assert_eq!(y["reused"], true);
        assert_eq!(y["attempt"], 0, "a reused case is never claimed");
    }
    srv.stop().await;
}

/// Cancelling stops queued cases at once and running ones within a heartbeat or two
/// (0.2 s heartbeats, the synthetic model checks its flag every 10 ms); retry queues them
/// again and they complete.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_queued_and_running_cases_and_retry_finishes_them() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let sweep = json!({"name": "slow", "scenario": {"model": "synthetic", "synthetic_delay": 30.0},
        "grid": {"v0": [10.0, 11.0, 12.0], "beta": [20.0, 30.0]}});
    let (_, created) = submit(&c, &srv.url, &sweep).await;
    let id = created["id"].as_i64().unwrap();
    wait_for(&c, &srv.url, id, Duration::from_secs(10), |s| {
        s["counts"]["running"] == 2
    })
    .await;
    let t = std::time::Instant::now();
    let r: Value = c
        .post(format!("{}/api/sweeps/{id}/cancel", srv.url))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        (r["cancelled"].as_u64(), r["stopping"].as_u64()),
        (Some(4), Some(2)),
        "{r}"
    );
    let s = wait_finished(&c, &srv.url, id, Duration::from_secs(5)).await;
    assert!(
        t.elapsed() < Duration::from_secs(3),
        "running cases took {:?} to stop",
        t.elapsed()
    );
    assert_eq!(s["status"], "cancelled");
    assert_eq!(s["counts"]["cancelled"], 6);
    assert_eq!(s["counts"]["completed"], 0);

    // The same sweep made quick, cancelled early, then retried to completion.
    let quick = json!({"name": "quick", "scenario": {"model": "synthetic", "synthetic_delay": 0.2},
        "grid": {"v0": [10.0, 11.0, 12.0, 13.0], "beta": [20.0]}});
    let (_, created) = submit(&c, &srv.url, &quick).await;
    let q = created["id"].as_i64().unwrap();
    c.post(format!("{}/api/sweeps/{q}/cancel", srv.url))
        .send()
        .await
        .unwrap();
    wait_finished(&c, &srv.url, q, Duration::from_secs(5)).await;
    let r: Value = c
        .post(format!("{}/api/sweeps/{q}/retry", srv.url))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let s = wait_finished(&c, &srv.url, q, Duration::from_secs(10)).await;
    assert_eq!(
        s["counts"]["completed"].as_u64().unwrap() + s["counts"]["discarded"].as_u64().unwrap(),
        4
    );
    assert_eq!(s["counts"]["completed"], 4, "{s} after retry {r}");
    srv.stop().await;
}

/// Posts a body larger than the server's limit over a raw connection, reading the answer
/// while the body is still being written. The server answers 413 from the declared length and
/// closes without reading the rest, so an HTTP client that writes the whole body first can see
/// a broken pipe instead of the answer (a race, not a server fault); this reads the answer the
/// way a careful client does. Returns the status and the JSON body.
async fn post_past_the_limit(base: &str, ctype: &str, body: &str) -> (u16, Value) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let addr = base.trim_start_matches("http://");
    let stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let (mut rd, mut wr) = stream.into_split();
    let request = format!(
        "POST /api/sweeps HTTP/1.1\r\nHost: {addr}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\n\
         Connection: close\r\n\r\n{body}",
        body.len()
    );
    // The write may fail once the server has answered and closed; only the answer matters.
    let writer = tokio::spawn(async move { wr.write_all(request.as_bytes()).await.ok() });
    let mut answer = Vec::new();
    tokio::time::timeout(Duration::from_secs(20), rd.read_to_end(&mut answer))
        .await
        .expect("no answer within 20 s")
        .ok();
    writer.abort();
    let text = String::from_utf8_lossy(&answer);
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no status line in {text:?}"));
    let json = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, serde_json::from_str(json).unwrap_or(Value::Null))
}

/// Malformed, oversized, non-finite, out-of-range and otherwise bad submissions are
/// answered 4xx with a JSON message naming the field, and the queue stays empty.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_submissions_get_4xx_naming_the_field_and_leave_the_queue_unchanged() {
    let srv = TestServer::start(1).await;
    let c = reqwest::Client::new();
    let ok_head = r#"{"name": "x", "scenario": {"model": "synthetic"}, "#;
    let big_list: Vec<String> = (0..150_000).map(|i| format!("{}", 1.0 + f64::from(i) * 1e-6)).collect();
    let oversized = format!(r#"{ok_head}"grid": {{"v0": [{}], "beta": [20]}}}}"#, big_list.join(","));
    let cases: Vec<(String, &str, u16, &str)> = vec![
        (r#"{"name": "x", "grid": {"v0": [10"#.into(), "application/json", 400, "grid.v0[0]"),
        (format!(r#"{ok_head}"grid": {{"v0": [10, NaN], "beta": [20]}}}}"#), "application/json", 422, "grid.v0[1]"),
        (format!(r#"{ok_head}"cases": [{{"v0": 1e999, "beta": 20}}]}}"#), "application/json", 422, "cases[0].v0"),
        (format!(r#"{ok_head}"grid": {{"v0": [10], "beta": [120]}}}}"#), "application/json", 422, "grid.beta[0]"),
        (format!(r#"{ok_head}"grid": {{"v0": [-5], "beta": [20]}}}}"#), "application/json", 422, "grid.v0[0]"),
        (format!(r#"{ok_head}"grid": {{"v0": [10], "beta": [20], "shear_modulus": [0]}}}}"#), "application/json", 422, "grid.shear_modulus[0]"),
        (format!(r#"{ok_head}"cases": [{{"v0": "fast", "beta": 20}}]}}"#), "application/json", 422, "cases[0].v0"),
        (format!(r#"{ok_head}"grid": {{"v0": [10], "beta": [20], "colour": 1}}}}"#), "application/json", 422, "grid.colour"),
        (r#"{"scenario": {"model": "synthetic"}, "cases": [{"v0": 10, "beta": 20}]}"#.into(), "application/json", 422, "name"),
        (r#"{"name": "x", "scenario": {"model": "warp"}, "cases": [{"v0": 10, "beta": 20}]}"#.into(), "application/json", 422, "scenario.model"),
        (r#"{"name": "x", "scenario": {"model": "rom", "sphere": {"radius": 3.0}}, "cases": [{"v0": 10, "beta": 20}]}"#.into(), "application/json", 422, "scenario.sphere.radius"),
        (format!(r#"{ok_head}"grid": {{"v0": [{}], "beta": [{}], "shear_modulus": [1e5, 2e5]}}}}"#,
            (1..=100).map(|i| i.to_string()).collect::<Vec<_>>().join(","),
            (1..=90).map(|i| i.to_string()).collect::<Vec<_>>().join(",")), "application/json", 422, "grid"),
        (oversized, "application/json", 413, "body"),
        ("name = 'x'\n[scenario]\nmodel = 'synthetic'\n[grid]\nv0 = [10.0, nan]\nbeta = [20.0]\n".into(), "application/toml", 422, "grid.v0[1]"),
        (r#"{"name": "x"}"#.into(), "text/plain", 415, "content-type"),
        ("[1, 2]".into(), "application/json", 422, ""),
    ];
    for (body, ctype, status, field) in &cases {
        let (got, v) = if *status == 413 {
            post_past_the_limit(&srv.url, ctype, body).await
        } else {
            let r = c
                .post(format!("{}/api/sweeps", srv.url))
                .header("content-type", *ctype)
                .body(body.clone())
                .send()
                .await
                .unwrap();
            let got = r.status().as_u16();
            (got, r.json().await.unwrap_or(Value::Null))
        };
        let shown: String = body.chars().take(80).collect();
        assert_eq!(got, *status, "{shown}: {v}");
        let message = v["error"]["message"].as_str().unwrap_or_default();
        assert!(!message.is_empty(), "{shown}: no message in {v}");
        if field.is_empty() {
            assert!(v["error"]["field"].is_null(), "{shown}: {v}");
        } else {
            assert_eq!(v["error"]["field"], *field, "{shown}: {v}");
            assert!(
                message.contains(field),
                "{shown}: the message does not name {field}: {message}"
            );
        }
    }
    // Other client mistakes are 4xx JSON too.
    for (url, status) in [
        ("/api/sweeps/999", 404),
        ("/api/sweeps/abc", 400),
        ("/api/cases/999", 404),
        ("/api/sweeps/1/phase-map?metric=speed", 400),
        ("/api/sweeps/1/cases?format=xml", 400),
        ("/api/sweeps/1/cases?colour=red", 400),
        ("/api/nothing", 404),
    ] {
        let r = c.get(format!("{}{url}", srv.url)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), status, "{url}");
        let v: Value = r.json().await.unwrap();
        assert!(v["error"]["message"].is_string(), "{url}: {v}");
    }
    let r = c
        .post(format!("{}/api/sweeps/12/cancel", srv.url))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    // Nothing reached the queue.
    let list = get_json(&c, &format!("{}/api/sweeps", srv.url)).await;
    assert_eq!(list, json!([]));
    let h = get_json(&c, &format!("{}/healthz", srv.url)).await;
    assert_eq!(
        h["queue"],
        json!({"queued": 0, "running": 0, "completed": 0, "retryable": 0, "discarded": 0, "cancelled": 0})
    );
    srv.stop().await;
}

/// Fifty sweeps submitted at the same moment are all accepted (201) and all completed, each
/// case exactly once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_concurrent_submissions_are_all_accepted_and_completed() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let mut tasks = Vec::new();
    for k in 0..50 {
        let (c, url) = (c.clone(), srv.url.clone());
        tasks.push(tokio::spawn(async move {
            let v0 = 10.0 + f64::from(k) * 0.5;
            let sweep = json!({"name": format!("concurrent-{k}"), "scenario": {"model": "synthetic"},
                "grid": {"v0": [v0], "beta": [20.0, 30.0]}});
            submit(&c, &url, &sweep).await
        }));
    }
    let mut ids = HashSet::new();
    for t in tasks {
        let (status, body) = t.await.unwrap();
        assert_eq!(status, 201, "{body}");
        ids.insert(body["id"].as_i64().unwrap());
    }
    assert_eq!(ids.len(), 50);
    for &id in &ids {
        let s = wait_finished(&c, &srv.url, id, Duration::from_secs(60)).await;
        assert_eq!(s["counts"]["completed"], 2, "{s}");
        for case in get_json(&c, &format!("{}/api/sweeps/{id}/cases", srv.url))
            .await
            .as_array()
            .unwrap()
        {
            let d = srv.store.case(case["id"].as_i64().unwrap()).await.unwrap();
            let completed = d
                .attempts
                .iter()
                .filter(|a| a.outcome.as_deref() == Some("completed"))
                .count();
            assert_eq!(completed, 1, "case {} completed {completed} times", d.row.id);
        }
    }
    let h = get_json(&c, &format!("{}/healthz", srv.url)).await;
    assert_eq!(h["queue"]["completed"], 100);
    srv.stop().await;
}

/// The OpenAPI document lists every route of the API.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn openapi_lists_every_route() {
    let srv = TestServer::start(0).await;
    let c = reqwest::Client::new();
    let doc = get_json(&c, &format!("{}/api/openapi.json", srv.url)).await;
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    for path in [
        "/api/sweeps",
        "/api/sweeps/{id}",
        "/api/sweeps/{id}/cases",
        "/api/sweeps/{id}/cancel",
        "/api/sweeps/{id}/retry",
        "/api/sweeps/{id}/phase-map",
        "/api/sweeps/{id}/phase-map.svg",
        "/api/cases/{id}",
        "/api/workers",
        "/healthz",
    ] {
        assert!(doc["paths"][path].is_object(), "OpenAPI lacks {path}");
    }
    assert!(doc["components"]["schemas"]["SweepSpec"].is_object());
    // The document's example submission is accepted, and the bounds it states are the
    // validation's: a grid value past the stated maximum is refused naming the field.
    let example = &doc["paths"]["/api/sweeps"]["post"]["requestBody"]["content"]["application/json"]["example"];
    let (status, created) = submit(&c, &srv.url, example).await;
    assert_eq!(status, 201, "{example} -> {created}");
    let max_v0 = doc["components"]["schemas"]["Grid"]["properties"]["v0"]["items"]["maximum"]
        .as_f64()
        .unwrap();
    let mut over = example.clone();
    over["grid"]["v0"] = json!([max_v0 * 1.01]);
    let (status, e) = submit(&c, &srv.url, &over).await;
    assert_eq!(status, 422, "{e}");
    assert_eq!(e["error"]["field"], "grid.v0[0]", "{e}");
    srv.stop().await;
}

/// `GET /api/workers` on the embedded SQLite queue: the in-process pool is listed as one
/// alive worker of this process (host, pid, slots, version, a recent heartbeat), with the
/// case its slot is running while it runs and none after; after the pool stops it is
/// listed `stopped`. A bad `within` or an unknown parameter is a 400 naming it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn workers_are_listed_with_identity_heartbeat_and_running_case() {
    let srv = TestServer::start(1).await;
    let c = reqwest::Client::new();
    let sweep = json!({"name": "workers", "scenario": {"model": "synthetic", "synthetic_delay": 1.0},
        "cases": [{"v0": 12.0, "beta": 20.0}]});
    let (status, created) = submit(&c, &srv.url, &sweep).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let start = std::time::Instant::now();
    let running = loop {
        let ws = get_json(&c, &format!("{}/api/workers", srv.url)).await;
        let ws = ws.as_array().unwrap().clone();
        assert_eq!(ws.len(), 1, "{ws:?}");
        if !ws[0]["running"].as_array().unwrap().is_empty() {
            break ws[0].clone();
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the case never showed as running: {ws:?}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let pid = std::process::id();
    assert_eq!(running["pid"], pid, "{running}");
    assert_eq!(
        running["id"],
        format!("{}:{pid}", running["host"].as_str().unwrap()),
        "{running}"
    );
    assert_eq!(
        (running["status"].as_str(), running["slots"].as_u64()),
        (Some("alive"), Some(1)),
        "{running}"
    );
    assert_eq!(running["version"], env!("CARGO_PKG_VERSION"), "{running}");
    assert!(running["seen_ago"].as_f64().unwrap() < 5.0, "{running}");
    let case = &running["running"][0];
    assert_eq!(
        (case["sweep_id"].as_i64(), case["attempt"].as_u64()),
        (Some(id), Some(1)),
        "{running}"
    );
    assert_eq!(
        case["slot"],
        format!("{}:0", running["id"].as_str().unwrap()),
        "{running}"
    );

    wait_finished(&c, &srv.url, id, Duration::from_secs(30)).await;
    let ws = get_json(&c, &format!("{}/api/workers", srv.url)).await;
    assert!(ws[0]["running"].as_array().unwrap().is_empty(), "{ws}");
    for (query, field) in [
        ("within=soon", "within"),
        ("within=-1", "within"),
        ("colour=blue", "colour"),
    ] {
        let r = c.get(format!("{}/api/workers?{query}", srv.url)).send().await.unwrap();
        assert_eq!(r.status().as_u16(), 400, "{query}");
        let v: Value = r.json().await.unwrap();
        assert_eq!(v["error"]["field"], field, "{query}: {v}");
    }
    let store = srv.store.clone();
    srv.stop().await;
    let ws = store.list_workers(0).await.unwrap();
    assert_eq!(ws.len(), 1, "{ws:?}");
    assert!(ws[0].stopped_at.is_some(), "a clean stop is recorded: {ws:?}");
}
