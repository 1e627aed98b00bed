//! End-to-end test of `ricochet diagnose` on the seed's own measurements
//! (`data/measured/seed-table7.csv`) with the ROM through the queue (SQLite, in-process
//! workers), and of a bad condition value rejected with its line and column.
use std::process::Command;

use ricochet_e2e::{ricochet_bin, sqlite_url};
use serde_json::Value;

fn seed_table7() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/measured/seed-table7.csv")
}

/// The nine outcomes go through the queue; the result carries the condition terms of every
/// impact, the outlier list, the selection steps, and the report has a likelihood profile
/// per candidate.
#[test]
fn seed_table7_through_the_queue() {
    let dir = tempfile::tempdir().unwrap();
    let queue = sqlite_url(dir.path(), "q.db");
    let report = dir.path().join("report");
    let o = Command::new(ricochet_bin())
        .args([
            "diagnose",
            "--model",
            "rom",
            "--json",
            "--workers",
            "2",
            "--queue",
            &queue,
        ])
        .arg("--report")
        .arg(&report)
        .arg("--measured")
        .arg(seed_table7())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "diagnose failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).expect("diagnose --json prints JSON");
    assert_eq!(v["impacts"].as_u64(), Some(9));
    let conditions = v["conditions"].as_array().expect("conditions");
    assert_eq!(conditions.len(), 9);
    // v0_sigma 3 % and beta_sigma 1 deg: 4 sigma points per impact, on top of the baseline.
    assert!(v["forward_runs"].as_u64().unwrap() >= 9 * 5);
    assert!(v["outliers"].is_array());
    assert!(!v["selection"].as_array().unwrap().is_empty());
    assert!(v["verdict"].as_str().is_some_and(|s| !s.is_empty()));
    let candidates = v["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 5, "the ROM's five candidates: {v}");
    for c in candidates {
        let name = c["name"].as_str().unwrap();
        let svg = std::fs::read_to_string(report.join(format!("profile-{name}.svg"))).expect("profile written");
        assert!(svg.contains("<svg") && svg.contains("delta BIC"), "{name}");
    }
    let summary = std::fs::read_to_string(report.join("summary.md")).unwrap();
    assert!(summary.contains("outliers"), "{summary}");
}

/// A negative `v0_sigma` is rejected naming the file's line and the column.
#[test]
fn bad_condition_uncertainty_names_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.csv");
    std::fs::write(
        &file,
        "# two impacts\nv0,beta,v0_sigma,beta_sigma,outcome\n20,30,0.6,1,skip\n18,30,-0.5,1,sink\n",
    )
    .unwrap();
    let o = Command::new(ricochet_bin())
        .args(["diagnose", "--model", "rom", "--measured"])
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a negative v0_sigma was accepted");
    assert!(
        err.contains("line 4") && err.contains("`v0_sigma`") && err.contains("positive"),
        "{err}"
    );
}
