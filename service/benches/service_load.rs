//! Reads under load: a real server on 127.0.0.1 (SQLite file, in-process workers running ROM
//! cases) takes 50 concurrent sweep submissions and 200 concurrent reads (phase maps, case
//! lists, CSV, sweep status, a case with its series) at once; prints p50 and p99 per endpoint,
//! the errors, and checks that every submitted sweep is stored with all its cases.
//!
//! `cargo bench -p ricochet-service --bench service_load` (`-- --rounds N` for more rounds;
//! `--workers N` for the slots, default 2; `--readers N` for SQLite's reader connections,
//! default what `ricochet serve` takes on this machine). Figures: docs/benchmarks/service-load.md.
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ricochet_service::api::{self, AppState};
use ricochet_service::lease::QueuePolicy;
use ricochet_service::model::ModelRegistry;
use ricochet_service::store::{SqliteStore, Store};
use ricochet_service::worker::{WorkerConfig, WorkerPool};
use serde_json::{Value, json};

const POSTS: usize = 50;
const GETS: usize = 200;

fn rom_sweep(name: &str, n_v0: usize, n_beta: usize, offset: f64) -> Value {
    let v0: Vec<f64> = (0..n_v0).map(|i| 8.0 + offset + 2.0 * i as f64).collect();
    let beta: Vec<f64> = (0..n_beta).map(|j| 10.0 + 5.0 * j as f64).collect();
    json!({"name": name, "scenario": {"model": "rom"}, "grid": {"v0": v0, "beta": beta}})
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

#[tokio::main(flavor = "multi_thread")]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let rounds = arg("--rounds", 1);
    let slots = arg("--workers", 2);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let readers = arg(
        "--readers",
        ricochet_service::store::sqlite::readers_for(cores) as usize,
    ) as u32;
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("load.db").display());
    let policy = QueuePolicy::default();
    let store = SqliteStore::open_with(&url, policy, readers).await.unwrap();
    let models = Arc::new(ModelRegistry::standard());
    let pool = WorkerPool::start(store.clone(), models.clone(), WorkerConfig::new(slots, policy.lease));
    let mut state = AppState::new(store.clone());
    state.models = models;
    state.wake = Some(pool.waker());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        api::serve(listener, api::router(state), async {
            let _ = stop_rx.await;
        })
        .await
        .unwrap();
    });
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(256)
        .timeout(Duration::from_secs(120))
        .build()
        .unwrap();

    // Sweeps to read: 4 sweeps of 12 x 8 ROM cases, left to run while the load comes.
    let mut read_ids = Vec::new();
    for k in 0..4 {
        let r = client
            .post(format!("{base}/api/sweeps"))
            .json(&rom_sweep(&format!("read-{k}"), 12, 8, 0.1 * k as f64))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201);
        read_ids.push(r.json::<Value>().await.unwrap()["id"].as_i64().unwrap());
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let first_case = client
        .get(format!("{base}/api/sweeps/{}/cases?limit=1", read_ids[0]))
        .send()
        .await
        .unwrap()
        .json::<Value>()
        .await
        .unwrap()[0]["id"]
        .as_i64()
        .unwrap();

    let mut latencies: BTreeMap<&'static str, Vec<f64>> = BTreeMap::new();
    let mut errors = 0usize;
    let mut submitted: Vec<(i64, u64)> = Vec::new();
    let started = Instant::now();
    for round in 0..rounds {
        let mut tasks = Vec::new();
        for i in 0..POSTS {
            let c = client.clone();
            let b = base.clone();
            let body = rom_sweep(
                &format!("load-{round}-{i}"),
                3,
                2,
                0.01 * (round * POSTS + i) as f64 + 0.5,
            );
            tasks.push(tokio::spawn(async move {
                let t = Instant::now();
                let r = c.post(format!("{b}/api/sweeps")).json(&body).send().await;
                let dt = t.elapsed().as_secs_f64();
                let ok = match r {
                    Ok(r) if r.status() == 201 => r
                        .json::<Value>()
                        .await
                        .ok()
                        .map(|v| (v["id"].as_i64().unwrap_or(-1), v["cases"].as_u64().unwrap_or(0))),
                    _ => None,
                };
                ("POST /api/sweeps", dt, ok)
            }));
        }
        for i in 0..GETS {
            let c = client.clone();
            let id = read_ids[i % read_ids.len()];
            let (name, path): (&'static str, String) = match i % 5 {
                0 => (
                    "GET phase-map",
                    format!("/api/sweeps/{id}/phase-map?metric=energy_ratio"),
                ),
                1 => ("GET phase-map.svg", format!("/api/sweeps/{id}/phase-map.svg")),
                2 => ("GET cases", format!("/api/sweeps/{id}/cases")),
                3 => ("GET sweep", format!("/api/sweeps/{id}")),
                _ => ("GET case", format!("/api/cases/{first_case}")),
            };
            let url = format!("{base}{path}");
            tasks.push(tokio::spawn(async move {
                let t = Instant::now();
                let r = c.get(&url).send().await;
                let ok = match r {
                    Ok(r) if r.status().is_success() => r.bytes().await.ok().map(|_| (0, 0)),
                    _ => None,
                };
                (name, t.elapsed().as_secs_f64(), ok)
            }));
        }
        for t in tasks {
            let (name, dt, ok) = t.await.unwrap();
            latencies.entry(name).or_default().push(dt);
            match ok {
                None => errors += 1,
                Some((id, cases)) if name.starts_with("POST") => submitted.push((id, cases)),
                Some(_) => {}
            }
        }
    }
    let wall = started.elapsed().as_secs_f64();
    println!(
        "service_load: {rounds} round(s) of {POSTS} POSTs + {GETS} GETs at once, {slots} worker slots running ROM cases, {readers} SQLite readers"
    );
    println!(
        "{:<20} {:>6} {:>10} {:>10} {:>10}",
        "endpoint", "n", "p50 ms", "p99 ms", "max ms"
    );
    let mut all_gets = Vec::new();
    for (name, v) in &mut latencies {
        v.sort_by(f64::total_cmp);
        if name.starts_with("GET") {
            all_gets.extend_from_slice(v);
        }
        println!(
            "{:<20} {:>6} {:>10.1} {:>10.1} {:>10.1}",
            name,
            v.len(),
            1e3 * percentile(v, 50.0),
            1e3 * percentile(v, 99.0),
            1e3 * v.last().copied().unwrap_or(f64::NAN)
        );
    }
    all_gets.sort_by(f64::total_cmp);
    println!(
        "{:<20} {:>6} {:>10.1} {:>10.1}",
        "GET (all)",
        all_gets.len(),
        1e3 * percentile(&all_gets, 50.0),
        1e3 * percentile(&all_gets, 99.0)
    );
    println!("errors: {errors}; wall time of the load: {wall:.2} s");
    // Nothing lost: every accepted submission is stored with all its cases.
    let mut lost = 0;
    for (id, cases) in &submitted {
        let n = store.cases(*id).await.map(|c| c.len() as u64).unwrap_or(0);
        if n != *cases {
            lost += 1;
        }
    }
    println!(
        "submissions accepted: {} of {}; stored with every case: {}",
        submitted.len(),
        rounds * POSTS,
        submitted.len() - lost
    );
    let _ = stop_tx.send(());
    let _ = server.await;
    pool.shutdown().await;
    assert_eq!(errors, 0, "requests failed under load");
    assert_eq!(lost, 0, "submissions lost");
}
