//! A design study through the real service: throws queued as cases on a real SQLite store,
//! run by the worker pool, their skip counts and ranges stored, and read back ranked.
//!
//! * Bad design inputs are refused with 422 naming the field; nothing is created.
//! * A sweep of 16 reduced-order throws (two speeds, two angles, two shell moduli, the solid
//!   ball and a hollow one) completes; `GET /api/sweeps/{id}/ranking?metric=skip_count`
//!   orders every case by skips (ties by range); each stored skip count and range equals a
//!   throw recomputed here from the case's stored input, and each case's impact metrics are
//!   those of the throw's first impact. The design map over (wall, modulus) holds each cell's
//!   best. A bad metric, order or axis is a 400 JSON error naming the parameter.
//! * The sweep's page shows the ranked table and names the best case.
//! * Submitting the sweep again reuses every result, the throw metrics with them.
//! * A sweep of single impacts has no throw metrics (404 naming `metric`), ranks by an impact
//!   metric, and its stored inputs carry none of the new keys (their hashes are unchanged).
//! * The same study on a Postgres queue stores the same throw metrics as on SQLite, and a
//!   second sweep reuses them.
use std::time::Duration;

use ricochet_e2e::{TEST_POLICY, TestServer, get_json, run_on, sqlite_url, submit, wait_finished};
use ricochet_service::design::{self, Order};
use ricochet_service::store::scratch_schema::{ScratchSchema, test_postgres_url};
use ricochet_service::store::{PostgresStore, SqliteStore, Store};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::Scenario;
use ricochet_solver::throw::{ThrowSpec, throw};
use serde_json::{Value, json};

fn study() -> Value {
    json!({
        "name": "design study e2e",
        "scenario": { "model": "rom", "duration": 0.1 },
        "throw": { "max_skips": 60 },
        "grid": {
            "v0": [15.0, 30.0],
            "beta": [5.0, 12.0],
            "shear_modulus": [89170.0, 178340.0],
            "wall_thickness": [0.004],
            "solid": true,
        },
    })
}

async fn get(c: &reqwest::Client, url: &str) -> (u16, Option<String>, String) {
    let r = c.get(url).send().await.unwrap();
    let status = r.status().as_u16();
    let ctype = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .map(str::to_owned);
    (status, ctype, r.text().await.unwrap())
}

/// The error body of a 4xx answer: (status, field).
async fn error_of(c: &reqwest::Client, url: &str) -> (u16, String) {
    let (status, ctype, body) = get(c, url).await;
    assert!(
        ctype.as_deref().is_some_and(|t| t.starts_with("application/json")),
        "{url}: {ctype:?}"
    );
    let v: Value = serde_json::from_str(&body).unwrap();
    (status, v["error"]["field"].as_str().unwrap_or("").to_owned())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_design_study_is_queued_stored_and_ranked() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let base = srv.url.clone();

    // Bad design inputs: 422 naming the field.
    let bad = [
        (json!({"scenario": {"model": "synthetic"}}), "throw"),
        (json!({"throw": {"max_skips": 0}}), "throw.max_skips"),
        (
            json!({"throw": {"air_drag": {"drag_coefficient": 9.0}}}),
            "throw.air_drag.drag_coefficient",
        ),
        (json!({"throw": {"bounces": 3}}), "throw.bounces"),
        (json!({"grid": {"wall_thickness": [0.03]}}), "grid.wall_thickness"),
        (json!({"grid": {"spin": [0.0, 2e5]}}), "grid.spin[1]"),
        (json!({"grid": {"core_density": [1000.0]}}), "grid.core_density"),
        (
            json!({"grid": {"wall_thickness": [], "solid": true}}),
            "grid.wall_thickness",
        ),
    ];
    for (patch, field) in bad {
        let mut s = study();
        for (k, v) in patch.as_object().unwrap() {
            for (k2, v2) in v.as_object().unwrap() {
                s[k][k2] = v2.clone();
            }
        }
        let (status, body) = submit(&c, &base, &s).await;
        assert_eq!(status, 422, "{patch}: {body}");
        assert_eq!(body["error"]["field"], field, "{patch}: {body}");
    }
    assert_eq!(get_json(&c, &format!("{base}/api/sweeps")).await, json!([]));

    let (status, created) = submit(&c, &base, &study()).await;
    assert_eq!(status, 201, "{created}");
    assert_eq!(created["cases"], 16);
    let id = created["id"].as_i64().unwrap();
    let s = wait_finished(&c, &base, id, Duration::from_secs(300)).await;
    assert_eq!(s["counts"]["completed"], 16, "{s}");

    let ranking = get_json(&c, &format!("{base}/api/sweeps/{id}/ranking?metric=skip_count")).await;
    assert_eq!(ranking["metric"], "skip_count");
    assert_eq!(ranking["ranked"], 16);
    let rows = ranking["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 16);
    let varying: Vec<&str> = ranking["varying"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(varying, ["v0", "beta", "shear_modulus", "wall_thickness"]);
    let key = |r: &Value| {
        (
            r["throw"]["skip_count"].as_u64().unwrap(),
            r["throw"]["range"].as_f64().unwrap(),
        )
    };
    for (k, pair) in rows.windows(2).enumerate() {
        let (a, b) = (key(&pair[0]), key(&pair[1]));
        assert!(
            a.0 > b.0 || (a.0 == b.0 && a.1 >= b.1),
            "rows {k}, {}: {a:?} before {b:?}",
            k + 1
        );
        assert_eq!(pair[0]["rank"], k + 1);
    }
    let counts: std::collections::BTreeSet<u64> = rows.iter().map(|r| key(r).0).collect();
    assert!(counts.len() >= 3, "the designs differ in skips: {counts:?}");
    assert!(counts.iter().next_back().copied().unwrap() >= 10, "{counts:?}");
    let hollow = rows.iter().filter(|r| r["geometry"] == "hollow").count();
    assert_eq!(hollow, 8);
    assert!(
        rows.iter()
            .all(|r| (r["geometry"] == "hollow") == r["design"].get("wall_thickness").is_some())
    );

    // Every stored throw is the throw of the case's own stored input.
    for r in rows {
        let case = get_json(&c, &format!("{base}/api/cases/{}", r["case_id"])).await;
        let input = &case["input"];
        let scenario = Scenario::from_overrides(&input["scenario"]).unwrap();
        let spec: ThrowSpec = serde_json::from_value(input["throw"].clone()).unwrap();
        assert_eq!(spec.max_skips, 60);
        let t = throw(&scenario, &spec, &RunControl::default()).unwrap();
        assert_eq!(key(r), (t.skip_count as u64, t.range), "case {}", r["case_id"]);
        assert_eq!(r["throw"]["end"], serde_json::to_value(t.end).unwrap());
        let first = &t.impacts[0];
        assert_eq!(case["metrics"]["exit_speed"].as_f64(), Some(first.exit_speed));
        assert_eq!(case["metrics"]["collision_time"].as_f64(), Some(first.collision_time));
        assert_eq!(case["metrics"]["outcome"], first.outcome.name());
        let series = &case["time_series"]["throw"];
        assert_eq!(series["impacts"].as_array().unwrap().len(), t.impacts.len());
        assert!(series["trajectory"].as_array().unwrap().len() <= 2000);
    }
    let best = rows[0]["case_id"].as_i64().unwrap();
    let best_sentence = ranking["best"].as_str().unwrap();
    assert!(best_sentence.contains(&format!("case {best},")), "{best_sentence}");

    // By range, and smallest first.
    let by_range = get_json(&c, &format!("{base}/api/sweeps/{id}/ranking?metric=range&limit=5")).await;
    let ranges: Vec<f64> = by_range["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["value"].as_f64().unwrap())
        .collect();
    assert_eq!(ranges.len(), 5);
    assert!(ranges.windows(2).all(|w| w[0] >= w[1]), "{ranges:?}");
    let longest = rows.iter().map(|r| key(r).1).fold(f64::MIN, f64::max);
    assert_eq!(ranges[0], longest);
    let asc = get_json(
        &c,
        &format!("{base}/api/sweeps/{id}/ranking?metric=skip_count&order=asc&limit=1"),
    )
    .await;
    assert_eq!(
        asc["rows"][0]["value"].as_f64(),
        Some(*counts.iter().next().unwrap() as f64)
    );
    let (status, ctype, csv) = get(&c, &format!("{base}/api/sweeps/{id}/ranking?format=csv")).await;
    assert_eq!(status, 200);
    assert!(ctype.unwrap().starts_with("text/csv"));
    assert_eq!(csv.lines().count(), 17);
    assert!(csv.lines().nth(1).unwrap().starts_with(&format!("1,{best},")), "{csv}");

    // Bad parameters: 400 JSON naming them.
    for (q, field) in [
        ("ranking?metric=skips", "metric"),
        ("ranking?order=up", "order"),
        ("ranking?limit=0", "limit"),
        ("ranking?colour=red", "colour"),
        ("design-map?x=v0&y=wall", "y"),
        ("design-map?metric=height", "metric"),
    ] {
        let (status, got) = error_of(&c, &format!("{base}/api/sweeps/{id}/{q}")).await;
        assert_eq!((status, got.as_str()), (400, field), "{q}");
    }
    // The same axis twice is well-formed but has no map: 422, naming `y`.
    let (status, got) = error_of(&c, &format!("{base}/api/sweeps/{id}/design-map?x=beta&y=beta")).await;
    assert_eq!((status, got.as_str()), (422, "y"));
    assert_eq!(error_of(&c, &format!("{base}/api/sweeps/999/ranking")).await.0, 404);

    // The design map over (wall, modulus): each cell the best of its cases (the solid ball's
    // wall is 0).
    let map = get_json(
        &c,
        &format!("{base}/api/sweeps/{id}/design-map?x=wall_thickness&y=shear_modulus"),
    )
    .await;
    assert_eq!(map["xs"], json!([0.0, 0.004]));
    assert_eq!(map["ys"], json!([89170.0, 178340.0]));
    for (j, g) in [89170.0, 178340.0].iter().enumerate() {
        for (i, w) in [None, Some(0.004)].iter().enumerate() {
            let want = rows
                .iter()
                .filter(|r| r["design"]["shear_modulus"].as_f64() == Some(*g))
                .filter(|r| r["design"]["wall_thickness"].as_f64() == *w)
                .map(|r| key(r).0)
                .max()
                .unwrap();
            assert_eq!(map["cells"][j][i].as_f64(), Some(want as f64), "cell ({i}, {j})");
        }
    }
    let (status, ctype, svg) = get(&c, &format!("{base}/api/sweeps/{id}/design-map?format=svg")).await;
    assert_eq!(status, 200);
    assert_eq!(ctype.as_deref(), Some("image/svg+xml"));
    assert!(svg.starts_with("<svg") && svg.contains("best skip_count"), "{svg}");

    // The page: the ranked table, the best case named, the maps.
    let (status, _, page) = get(&c, &format!("{base}/sweeps/{id}")).await;
    assert_eq!(status, 200);
    assert!(page.contains("<table id=\"ranking\">"), "{page}");
    assert!(
        page.contains(&format!("id=\"best-design\" data-case=\"{best}\"")),
        "{page}"
    );
    assert!(
        page.contains(&format!("data-rank=\"1\" data-case=\"{best}\"")),
        "{page}"
    );
    assert!(page.contains("/design-map?x=v0&amp;y=beta&amp;format=svg"), "{page}");

    // Again: every result reused, throws and all.
    let (status, again) = submit(&c, &base, &study()).await;
    assert_eq!(status, 201, "{again}");
    assert_eq!(again["reused"], 16, "{again}");
    let id2 = again["id"].as_i64().unwrap();
    wait_finished(&c, &base, id2, Duration::from_secs(30)).await;
    let ranking2 = get_json(&c, &format!("{base}/api/sweeps/{id2}/ranking")).await;
    let pairs = |r: &Value| r["rows"].as_array().unwrap().iter().map(key).collect::<Vec<_>>();
    assert_eq!(pairs(&ranking2), pairs(&ranking));

    // Single impacts: no throw metrics, an impact metric ranks, the inputs unchanged.
    let single = json!({
        "name": "single impacts",
        "scenario": { "model": "rom" },
        "grid": { "v0": [15.0, 30.0], "beta": [12.0] },
    });
    let (status, created) = submit(&c, &base, &single).await;
    assert_eq!(status, 201, "{created}");
    let sid = created["id"].as_i64().unwrap();
    wait_finished(&c, &base, sid, Duration::from_secs(60)).await;
    let (status, field) = error_of(&c, &format!("{base}/api/sweeps/{sid}/ranking?metric=skip_count")).await;
    assert_eq!((status, field.as_str()), (404, "metric"));
    let by_exit = get_json(&c, &format!("{base}/api/sweeps/{sid}/ranking?metric=exit_speed")).await;
    assert_eq!(by_exit["ranked"], 2);
    assert!(by_exit["rows"][0]["throw"].is_null());
    let cases = get_json(&c, &format!("{base}/api/sweeps/{sid}/cases")).await;
    for k in cases.as_array().unwrap() {
        let case = get_json(&c, &format!("{base}/api/cases/{}", k["id"])).await;
        let input = case["input"].as_object().unwrap();
        let keys: Vec<&str> = input.keys().map(String::as_str).collect();
        assert_eq!(keys, ["beta", "rigid", "scenario", "shear_modulus", "v0"]);
        assert!(input["scenario"]["sphere"].get("geometry").is_none());
        assert!(case["time_series"].get("throw").is_none());
    }
    let (_, _, page) = get(&c, &format!("{base}/sweeps/{sid}")).await;
    assert!(!page.contains("id=\"ranking\""));
    srv.stop().await;
}

/// Runs a sweep on `store` with an in-process pool until every case is terminal; returns its
/// id and the ranking by skip count as (skips, range) per case ordinal.
async fn study_on<S: Store>(store: &S) -> (i64, Vec<(u32, u32, f64)>) {
    let id = run_on(store, &study(), Duration::from_secs(120)).await;
    let cases = store.cases(id).await.unwrap();
    let points = design::points(&cases, &store.design_rows(id).await.unwrap()).unwrap();
    let r = design::rank(id, "s", &points, "skip_count", Order::Desc, 100).unwrap();
    let ordinal = |case: i64| cases.iter().find(|c| c.id == case).unwrap().ordinal;
    let rows = r
        .rows
        .iter()
        .map(|row| {
            let t = row.throw.as_ref().unwrap();
            (ordinal(row.case_id), t.skip_count, t.range)
        })
        .collect();
    (id, rows)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_stores_the_same_throws_as_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    let sqlite = SqliteStore::open(&sqlite_url(dir.path(), "q.db"), TEST_POLICY)
        .await
        .unwrap();
    let (_, on_sqlite) = study_on(&sqlite).await;
    let schema = ScratchSchema::create(&test_postgres_url()).await;
    let pg = PostgresStore::open(schema.url(), TEST_POLICY).await.unwrap();
    let (first, on_pg) = study_on(&pg).await;
    assert_eq!(on_pg.len(), 16);
    assert_eq!(on_pg, on_sqlite);
    let (second, again) = study_on(&pg).await;
    assert_eq!(pg.sweep(second).await.unwrap().reused, 16);
    assert_eq!(again, on_pg);
    assert_ne!(first, second);
}
