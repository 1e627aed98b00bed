//! `ricochet throw` end to end: the ROM by default, the CEL when asked for by name
//! (`--model cel`), with its JSON report and its three output files.
//!
//! The binary: [`ricochet_e2e::ricochet_bin`] (built if stale, or `$RICOCHET_BIN`).
use std::process::Command;

use ricochet_e2e::ricochet_bin;
use serde_json::Value;

/// Without `--model` the throw is the ROM's, as before (the default scenario's `cel` does
/// not count as asking).
#[test]
fn a_throw_is_the_rom_by_default() {
    let o = Command::new(ricochet_bin())
        .args(["throw", "--v0", "25", "--beta", "10", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenario"]["model"], "rom");
    assert!(v["skip_count"].as_u64().unwrap() >= 3);
    assert_eq!(v["interface_work"], 0.0);
}

/// `--model cel` on the CI meshes (12.5 mm, sound speed 300 m/s): two CEL impacts and the
/// flight between them; the report says so (model, a landing still ringing, no vibration
/// dropped) and `--output` holds `throw.json`, `skips.csv` and `trajectory.svg`.
#[test]
fn a_cel_throw_runs_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("throw");
    let o = Command::new(ricochet_bin())
        .args([
            "throw",
            "--model",
            "cel",
            "--v0",
            "20",
            "--beta",
            "3",
            "--mesh-size",
            "0.0125",
        ])
        .args([
            "--sound-speed",
            "300",
            "--duration",
            "0.03",
            "--max-skips",
            "2",
            "--json",
            "--output",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenario"]["model"], "cel");
    let impacts = v["impacts"].as_array().unwrap();
    assert_eq!(impacts.len(), 2, "{v}");
    assert_eq!(v["end"], "max-skips");
    assert!(impacts[1]["landing_deformation"].as_f64().unwrap() > 0.0);
    assert_eq!(v["vibration_dropped"], 0.0);
    assert!(v["balance_error"].as_f64().unwrap() < 0.05);
    for f in ["throw.json", "skips.csv", "trajectory.svg"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("skips.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
}
