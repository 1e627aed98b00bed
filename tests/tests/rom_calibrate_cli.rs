//! End-to-end: `ricochet rom calibrate` on a tiny synthetic target. The targets are the ROM
//! itself at a known closure, so the test is quick and its answer known
//! (`--target-model rom --target-closure`): the command must run the sweep's cases, recover
//! the closure, write it as TOML, save the targets, and fit the saved targets (`--results`)
//! to the same values. Bad flags fail naming the flag and the reason.
use std::path::Path;
use std::process::{Command, Output};

use ricochet_e2e::ricochet_bin;
use ricochet_solver::rom::RomClosure;
use ricochet_solver::rom::calibrate::cases_from_json;
use serde_json::Value;

/// Four conditions well inside the skip and sink regimes of the seed sphere (an outcome
/// flip on the threshold would make the residuals jump).
const SWEEP: &str = r#"
name = "calibration-e2e"
[scenario]
model = "rom"
[[cases]]
v0 = 20.7
beta = 10.0
[[cases]]
v0 = 28.2
beta = 10.0
[[cases]]
v0 = 12.7
beta = 30.0
[[cases]]
v0 = 16.2
beta = 40.0
"#;

/// The known closure the targets are made with.
const TRUTH: &str = "pressure_coefficient = 0.22\nflattening_stiffness_scale = 0.15\n";

fn ricochet(args: &[&str], cwd: &Path) -> Output {
    Command::new(ricochet_bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("running ricochet")
}

fn report(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "ricochet failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is the JSON report")
}

fn value_of(report: &Value, name: &str) -> f64 {
    let names = report["parameters"].as_array().unwrap();
    let k = names.iter().position(|n| n == name).unwrap();
    report["values"][k].as_f64().unwrap()
}

#[test]
fn calibrate_recovers_a_synthetic_closure_and_rejects_bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("sweep.toml"), SWEEP).unwrap();
    std::fs::write(d.join("truth.toml"), TRUTH).unwrap();
    let fit = "pressure_coefficient,flattening_stiffness_scale";

    // Run the sweep as the target, fit from the default closure.
    let out = ricochet(
        &[
            "rom",
            "calibrate",
            "--sweep",
            "sweep.toml",
            "--target-model",
            "rom",
            "--target-closure",
            "truth.toml",
            "--fit",
            fit,
            "--save-results",
            "targets.json",
            "--out",
            "fitted.toml",
            "--json",
        ],
        d,
    );
    let r = report(&out);
    assert_eq!(r["cases"], 4);
    for (name, truth) in [("pressure_coefficient", 0.22), ("flattening_stiffness_scale", 0.15)] {
        let v = value_of(&r, name);
        assert!((v / truth - 1.0).abs() < 1e-3, "{name}: {v} vs {truth}");
    }
    let (before, after) = (
        r["before"]["cost"].as_f64().unwrap(),
        r["after"]["cost"].as_f64().unwrap(),
    );
    assert!(before > 1.0 && after < 1e-6 * before, "cost {before} -> {after}");
    assert_eq!(r["after"]["outcome_agreement"], 4);

    // The fitted closure file is a closure with the fitted values and the other defaults.
    let text = std::fs::read_to_string(d.join("fitted.toml")).unwrap();
    assert!(text.starts_with("# ROM closure fitted by `ricochet rom calibrate` to 4 case(s)"));
    let key = |name: &str| -> f64 {
        let line = text.lines().find(|l| l.starts_with(&format!("{name} = "))).unwrap();
        line.split_once(" = ").unwrap().1.parse().unwrap()
    };
    assert!((key("pressure_coefficient") / 0.22 - 1.0).abs() < 1e-3, "{text}");
    assert_eq!(key("modal_mass_scale"), RomClosure::default().modal_mass_scale);
    let fields = text
        .lines()
        .filter(|l| !l.starts_with('#') && l.contains(" = "))
        .count();
    assert_eq!(fields, 10, "every closure coefficient is written: {text}");

    // The saved targets: four cases with the ROM's summaries; fitting them again (from the
    // fitted file as the start, with the tables printed) gives the same closure.
    let saved = cases_from_json(&std::fs::read_to_string(d.join("targets.json")).unwrap()).unwrap();
    assert_eq!(saved.len(), 4);
    assert_eq!(saved[2].scenario.impact.v0, 12.7);
    let out = ricochet(
        &["rom", "calibrate", "--results", "targets.json", "--fit", fit, "--json"],
        d,
    );
    let again = report(&out);
    for name in ["pressure_coefficient", "flattening_stiffness_scale"] {
        assert!(
            (value_of(&again, name) / value_of(&r, name) - 1.0).abs() < 1e-9,
            "{name}"
        );
    }
    assert!(d.join("rom-closure.toml").exists(), "the default --out");
    let out = ricochet(
        &[
            "rom",
            "calibrate",
            "--results",
            "targets.json",
            "--initial",
            "fitted.toml",
            "--fit",
            "pressure_coefficient",
            "--out",
            "refit.toml",
        ],
        d,
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("RMS residual") && table.contains("outcomes agreeing") && table.contains("4/4"),
        "{table}"
    );

    // Bad input: the flag and the reason are named.
    let bad = |args: &[&str], words: &[&str]| {
        let out = ricochet(args, d);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        for w in words {
            assert!(err.contains(w), "{args:?}: `{w}` not in {err}");
        }
    };
    bad(
        &["rom", "calibrate", "--results", "targets.json", "--fit", "bogus"],
        &["--fit", "bogus", "pressure_coefficient"],
    );
    bad(&["rom", "calibrate", "--results", "missing.json"], &["missing.json"]);
    bad(
        &[
            "rom",
            "calibrate",
            "--sweep",
            "sweep.toml",
            "--target-closure",
            "truth.toml",
        ],
        &["--target-closure", "--target-model rom"],
    );
    bad(
        &[
            "rom",
            "calibrate",
            "--results",
            "targets.json",
            "--save-results",
            "x.json",
        ],
        &["--save-results", "--sweep"],
    );
    std::fs::write(d.join("bad-closure.toml"), "pressure_coefficient = -1.0\n").unwrap();
    bad(
        &[
            "rom",
            "calibrate",
            "--results",
            "targets.json",
            "--initial",
            "bad-closure.toml",
        ],
        &["--initial", "rom.pressure_coefficient"],
    );
    bad(&["rom", "calibrate"], &["--sweep", "--results"]);
}
