//! Reference outcomes and censored collision times through the real service.
//!
//! * A sweep whose cases carry reference outcomes: the sweep summary counts the agreements,
//!   the case list (JSON, CSV, HTML page) and the outcome phase map (JSON, CSV, SVG) show
//!   them per case, and a bad reference value is rejected naming the field. The synthetic
//!   model's outcomes are closed-form, so the expected count is known (1 of 2 agree); the
//!   seed's Table 7 file runs with the reduced-order model, and every count must match the
//!   per-case comparison.
//! * A case whose run ends while the sphere is still in contact (a reduced-order run cut at
//!   4 ms) stores a censored collision time: marked in the case list (JSON, CSV), the
//!   collision-time phase map (JSON, CSV) and drawn hatched with ">= T" in its SVG; a case
//!   run to its end is not censored.
//! * The same two sweeps on a Postgres queue store and read back the same marks.
//! * `ricochet sweep sweeps/seed-table7.toml` prints each case's reference and the count.
use std::process::Command;
use std::time::Duration;

use ricochet_e2e::{TEST_POLICY, TestServer, get_json, submit, wait_finished};
use ricochet_service::model::Outcome;
use ricochet_service::store::scratch_schema::{ScratchSchema, test_postgres_url};
use ricochet_service::store::{PostgresStore, Store};
use serde_json::{Value, json};

/// Two synthetic cases: at (40 m/s, 30 deg) the model skips, at (10 m/s, 30 deg) it sinks
/// (`synthetic_metrics`); both references say skip, so one agrees. A third case has none.
fn reference_sweep() -> Value {
    json!({
        "name": "with references",
        "scenario": { "model": "synthetic" },
        "reference_source": "a made-up table",
        "cases": [
            { "v0": 40.0, "beta": 30.0, "reference_outcome": "skip" },
            { "v0": 10.0, "beta": 30.0, "reference_outcome": "skip", "reference_source": "another table" },
            { "v0": 20.0, "beta": 30.0 },
        ],
    })
}

/// Two reduced-order cases at the seed's V_H 20 deg: one cut at 4 ms, still in contact
/// (censored), one over the default 100 ms, which leaves the water (not censored).
fn censoring_sweeps() -> [Value; 2] {
    let case = json!([{ "v0": 28.2, "beta": 20.0, "shear_modulus": 89170.0 }]);
    [
        json!({ "name": "cut short", "scenario": { "model": "rom", "duration": 0.004 }, "cases": case }),
        json!({ "name": "full length", "scenario": { "model": "rom" }, "cases": case }),
    ]
}

fn csv_rows(text: &str) -> Vec<std::collections::HashMap<String, String>> {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    lines
        .map(|l| {
            // The test data has no quoted commas except in sources, which come last.
            let fields: Vec<&str> = l.splitn(header.len(), ',').collect();
            header
                .iter()
                .cloned()
                .zip(fields.iter().map(|f| f.trim_matches('"').to_owned()))
                .collect()
        })
        .collect()
}

async fn text(c: &reqwest::Client, url: &str) -> String {
    let r = c.get(url).send().await.unwrap();
    assert!(r.status().is_success(), "GET {url}: {}", r.status());
    r.text().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reference_outcomes_show_per_case_agreement_and_the_count() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let base = srv.url.clone();

    // A bad value: 422 naming the field; nothing created.
    let mut bad = reference_sweep();
    bad["cases"][1]["reference_outcome"] = json!("skipped");
    let (status, body) = submit(&c, &base, &bad).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["error"]["field"], "cases[1].reference_outcome", "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .unwrap()
            .contains("skip, transitional, sink"),
        "{body}"
    );
    let mut unsourced = reference_sweep();
    unsourced.as_object_mut().unwrap().remove("reference_source");
    let (status, body) = submit(&c, &base, &unsourced).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["error"]["field"], "cases[0].reference_outcome", "{body}");
    assert_eq!(get_json(&c, &format!("{base}/api/sweeps")).await, json!([]));

    let (status, created) = submit(&c, &base, &reference_sweep()).await;
    assert_eq!(status, 201, "{created}");
    let id = created["id"].as_i64().unwrap();
    let s = wait_finished(&c, &base, id, Duration::from_secs(30)).await;
    assert_eq!(
        s["reference_agreement"],
        json!({ "with_reference": 2, "compared": 2, "agree": 1 }),
        "{s}"
    );

    let cases = get_json(&c, &format!("{base}/api/sweeps/{id}/cases")).await;
    let got: Vec<(Value, Value, Value, Value)> = cases
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            (
                k["metrics"]["outcome"].clone(),
                k["reference_outcome"].clone(),
                k["reference_source"].clone(),
                k["agrees_with_reference"].clone(),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            (json!("skip"), json!("skip"), json!("a made-up table"), json!(true)),
            (json!("sink"), json!("skip"), json!("another table"), json!(false)),
            (json!("transitional"), Value::Null, Value::Null, Value::Null),
        ]
    );
    let csv = text(&c, &format!("{base}/api/sweeps/{id}/cases?format=csv")).await;
    let rows = csv_rows(&csv);
    let agrees: Vec<&str> = rows.iter().map(|r| r["agrees_with_reference"].as_str()).collect();
    assert_eq!(agrees, vec!["true", "false", ""], "{csv}");
    assert_eq!(rows[1]["reference_outcome"], "skip");

    // The outcome phase map: per-cell agreement, the count, the disagreeing cell framed.
    let map = get_json(&c, &format!("{base}/api/sweeps/{id}/phase-map")).await;
    assert_eq!(map["reference_agreement"]["agree"], 1, "{map}");
    assert_eq!(map["reference_sources"], json!(["a made-up table", "another table"]));
    // Row beta = 30, columns v0 = 10, 20, 40.
    let cells: Vec<Value> = map["cells"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["agrees_with_reference"].clone())
        .collect();
    assert_eq!(cells, vec![json!(false), Value::Null, json!(true)]);
    let svg = text(&c, &format!("{base}/api/sweeps/{id}/phase-map.svg")).await;
    assert!(svg.contains("1/2 agree with the reference"), "{svg}");
    assert_eq!(svg.matches(r#"class="disagrees""#).count(), 1, "{svg}");
    assert!(svg.contains("✗ ref: skip") && svg.contains("✓ reference"), "{svg}");
    let map_csv = text(&c, &format!("{base}/api/sweeps/{id}/phase-map?format=csv")).await;
    let map_rows = csv_rows(&map_csv);
    assert_eq!(
        map_rows
            .iter()
            .map(|r| r["agrees_with_reference"].as_str())
            .collect::<Vec<_>>(),
        vec!["false", "", "true"],
        "{map_csv}"
    );

    // The HTML page: the count and each case's reference.
    let page = text(&c, &format!("{base}/sweeps/{id}")).await;
    assert!(
        page.contains(r#"id="reference-agreement" data-agree="1" data-compared="2" data-with-reference="2""#),
        "{page}"
    );
    assert!(page.contains("1/2 agree with the reference"), "{page}");
    assert!(page.contains("skip ✗") && page.contains("skip ✓"), "{page}");

    // The seed's Table 7 as shipped, with the reduced-order model: nine references, and the
    // count equals the per-case comparison.
    let toml = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps/seed-table7.toml")).unwrap();
    let r = c
        .post(format!("{base}/api/sweeps"))
        .header("content-type", "application/toml")
        .body(toml)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let t7 = r.json::<Value>().await.unwrap()["id"].as_i64().unwrap();
    let s = wait_finished(&c, &base, t7, Duration::from_secs(120)).await;
    let cases = get_json(&c, &format!("{base}/api/sweeps/{t7}/cases")).await;
    let agree = cases
        .as_array()
        .unwrap()
        .iter()
        .filter(|k| k["metrics"]["outcome"] == k["reference_outcome"])
        .count();
    assert_eq!(s["reference_agreement"]["with_reference"], 9, "{s}");
    assert_eq!(s["reference_agreement"]["compared"], 9, "{s}");
    assert_eq!(s["reference_agreement"]["agree"], agree as u64, "{s}");
    let svg = text(&c, &format!("{base}/api/sweeps/{t7}/phase-map.svg")).await;
    assert!(svg.contains(&format!("{agree}/9 agree with the reference")), "{svg}");
    assert_eq!(svg.matches(r#"class="disagrees""#).count(), 9 - agree, "{svg}");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_ending_in_contact_reports_a_censored_collision_time() {
    let srv = TestServer::start(2).await;
    let c = reqwest::Client::new();
    let base = srv.url.clone();
    let mut ids = Vec::new();
    for sweep in censoring_sweeps() {
        let (status, created) = submit(&c, &base, &sweep).await;
        assert_eq!(status, 201, "{created}");
        let id = created["id"].as_i64().unwrap();
        wait_finished(&c, &base, id, Duration::from_secs(60)).await;
        ids.push(id);
    }
    for (id, censored) in [(ids[0], true), (ids[1], false)] {
        let cases = get_json(&c, &format!("{base}/api/sweeps/{id}/cases")).await;
        let m = &cases[0]["metrics"];
        assert_eq!(m["collision_time_censored"], censored, "{m}");
        let t_c = m["collision_time"].as_f64().unwrap();
        if censored {
            // Contact from the first ROM sample to the cut.
            assert!(t_c > 0.003 && t_c <= 0.004, "{m}");
        } else {
            assert!(t_c > 0.004, "{m}");
        }
        let csv = text(&c, &format!("{base}/api/sweeps/{id}/cases?format=csv")).await;
        assert_eq!(
            csv_rows(&csv)[0]["collision_time_censored"],
            censored.to_string(),
            "{csv}"
        );
        let map = get_json(&c, &format!("{base}/api/sweeps/{id}/phase-map?metric=collision_time")).await;
        assert_eq!(map["cells"][0][0]["censored"], censored, "{map}");
        let map_csv = text(
            &c,
            &format!("{base}/api/sweeps/{id}/phase-map?metric=collision_time&format=csv"),
        )
        .await;
        assert_eq!(csv_rows(&map_csv)[0]["censored"], censored.to_string(), "{map_csv}");
        let svg = text(
            &c,
            &format!("{base}/api/sweeps/{id}/phase-map.svg?metric=collision_time"),
        )
        .await;
        let shown = format!("&gt;= {:.3}", t_c * 1e3);
        assert_eq!(svg.contains(r#"class="censored""#), censored, "{svg}");
        assert_eq!(svg.contains(&shown), censored, "{svg}");
        // The outcome map never hatches.
        let outcome = text(&c, &format!("{base}/api/sweeps/{id}/phase-map.svg")).await;
        assert!(!outcome.contains(r#"class="censored""#));
        let page = text(&c, &format!("{base}/sweeps/{id}")).await;
        assert_eq!(page.contains("≥ "), censored);
    }
    srv.stop().await;
}

/// Runs a sweep on `store` with an in-process pool until every case is terminal.
async fn run_on<S: Store>(store: &S, sweep: &Value) -> i64 {
    ricochet_e2e::run_on(store, sweep, Duration::from_secs(60)).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_stores_references_and_censoring() {
    let schema = ScratchSchema::create(&test_postgres_url()).await;
    let store = PostgresStore::open(schema.url(), TEST_POLICY).await.unwrap();
    let id = run_on(&store, &reference_sweep()).await;
    let s = store.sweep(id).await.unwrap();
    assert_eq!(
        (
            s.reference_agreement.with_reference,
            s.reference_agreement.compared,
            s.reference_agreement.agree
        ),
        (2, 2, 1)
    );
    let cases = store.cases(id).await.unwrap();
    assert_eq!(cases[1].reference_outcome, Some(Outcome::Skip));
    assert_eq!(cases[1].reference_source.as_deref(), Some("another table"));
    assert_eq!(cases[1].agrees_with_reference, Some(false));
    assert_eq!(cases[2].reference_outcome, None);
    let [cut, full] = censoring_sweeps();
    for (sweep, censored) in [(cut, true), (full, false)] {
        let id = run_on(&store, &sweep).await;
        let m = store.cases(id).await.unwrap()[0].metrics.clone().unwrap();
        assert_eq!(m.collision_time_censored, censored, "{m:?}");
    }
}

/// `ricochet sweep` on the shipped Table 7 file prints each case's reference with its
/// agreement, and the count.
#[test]
fn sweep_command_prints_the_reference_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let db = ricochet_e2e::sqlite_url(dir.path(), "queue.db");
    let o = Command::new(ricochet_e2e::ricochet_bin())
        .arg("sweep")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps/seed-table7.toml"))
        .args(["--database-url", &db, "--workers", "2", "--out"])
        .arg(dir.path().join("maps"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}\n{}", String::from_utf8_lossy(&o.stderr));
    // The table's rows: case id, V0, beta, G, state, ...
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| {
            let cols: Vec<&str> = l.split_whitespace().collect();
            cols.len() > 5 && cols[0].parse::<u64>().is_ok() && cols[4] == "completed"
        })
        .collect();
    assert_eq!(rows.len(), 9, "{out}");
    let agree = rows.iter().filter(|l| l.contains(" agrees ")).count();
    let differ = rows.iter().filter(|l| l.contains(" DIFFERS ")).count();
    assert_eq!(agree + differ, 9, "{out}");
    assert!(out.contains(&format!("{agree}/9 agree with the reference")), "{out}");
    let svg = std::fs::read_to_string(dir.path().join("maps/seed-table7-89170-outcome.svg")).unwrap();
    assert!(svg.contains(&format!("{agree}/9 agree with the reference")), "{svg}");
}
