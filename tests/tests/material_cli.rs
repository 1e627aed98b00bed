//! End-to-end: the built `ricochet` binary fits the shipped Dragon Skin 10 data.
//!
//! The binary: [`ricochet_e2e::ricochet_bin`] (built if stale, or `$RICOCHET_BIN`).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ricochet_e2e::ricochet_bin;
use serde_json::Value;

fn repo_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn run(args: &[&str], cwd: &Path) -> Output {
    Command::new(ricochet_bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("running ricochet")
}

fn shipped(name: &str) -> String {
    repo_root().join("data/materials").join(name).display().to_string()
}

fn json_stdout(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "ricochet failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn within(v: &Value, expected: f64, tol: f64) -> bool {
    v.as_f64().is_some_and(|x| (x / expected - 1.0).abs() < tol)
}

/// `--json` output of the uniaxial fit parses and holds Table 2 within 2 % (the bar),
/// and the plot is an SVG where `--plot` said.
#[test]
fn uniaxial_fit_json_holds_table_2_and_writes_the_plot() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("figure-2.svg");
    let out = run(
        &[
            "material",
            "fit",
            "--uniaxial",
            &shipped("dragon-skin-10-uniaxial.csv"),
            "--json",
            "--plot",
            svg.to_str().unwrap(),
        ],
        dir.path(),
    );
    let v = json_stdout(&out);
    assert_eq!(v["kind"], "uniaxial");
    assert_eq!(v["points"], 1201);
    assert!(within(&v["neo_hookean"]["mu"], 89_170.0, 0.02), "{}", v["neo_hookean"]);
    assert_eq!(v["neo_hookean"]["max_strain"], 1.0);
    assert!(v["neo_hookean"]["validity"]["max"].as_f64().unwrap() <= 1.0);
    assert!(
        v["neo_hookean"]["beyond_range"]["relative_at_largest_strain"]
            .as_f64()
            .unwrap()
            < -0.5
    );
    assert!(within(&v["ogden"]["mu"], 55_307.0, 0.02), "{}", v["ogden"]);
    assert!(within(&v["ogden"]["alpha"], 2.8156, 0.02), "{}", v["ogden"]);
    assert!(v["ogden"]["quality"]["r_squared"].as_f64().unwrap() > 0.99);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("Ogden N=1"), "not the plot");
    assert_eq!(v["plot"], svg.display().to_string());

    // One model only; the default plot goes to the current directory.
    let out = run(
        &[
            "material",
            "fit",
            "--uniaxial",
            &shipped("dragon-skin-10-uniaxial.csv"),
            "--model",
            "neo-hookean",
            "--max-strain",
            "0.5",
            "--json",
        ],
        dir.path(),
    );
    let v = json_stdout(&out);
    assert!(v["ogden"].is_null());
    assert_eq!(v["neo_hookean"]["max_strain"], 0.5);
    assert!(dir.path().join("dragon-skin-10-uniaxial-fit.svg").exists());
}

/// `--json` output of the relaxation fit parses and holds Table 3 within 2 %.
#[test]
fn relaxation_fit_json_holds_table_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &[
            "material",
            "fit",
            "--relaxation",
            &shipped("dragon-skin-10-relaxation.csv"),
            "--terms",
            "3",
            "--ramp-time",
            "0.0101",
            "--json",
            "--no-plot",
        ],
        dir.path(),
    );
    let v = json_stdout(&out);
    assert_eq!(v["kind"], "relaxation");
    assert!(v["plot"].is_null());
    let terms = v["prony"]["terms"].as_array().unwrap();
    let table = [(0.19605, 0.66032), (0.15283, 9.3863), (0.083333, 251.37)];
    assert_eq!(terms.len(), 3);
    for (t, (g, tau)) in terms.iter().zip(table) {
        assert!(
            within(&t["g"], g, 0.02) && within(&t["tau"], tau, 0.02),
            "{t} vs ({g}, {tau})"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "--no-plot wrote a file"
    );
}

/// The human-readable output names the parameters and the quality.
#[test]
fn text_output_names_parameters_and_quality() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(
        &[
            "material",
            "fit",
            "--relaxation",
            &shipped("dragon-skin-10-relaxation.csv"),
            "--ramp-time",
            "0.0101",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["g_1 = ", "tau_3 = ", "residual RMS", "R^2", "valid for t =", "plot: "] {
        assert!(text.contains(needle), "missing `{needle}` in:\n{text}");
    }
    assert!(dir.path().join("dragon-skin-10-relaxation-fit.svg").exists());
}

/// A malformed file fails with a non-zero status and a message naming the line and problem.
#[test]
fn malformed_file_fails_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "# a comment\nstretch,nominal_stress_pa\n1.0,0\n1.1,NaN\n1.2,30000\n",
    )
    .unwrap();
    let out = run(
        &["material", "fit", "--uniaxial", bad.to_str().unwrap(), "--no-plot"],
        dir.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 4") && err.contains("`NaN` is not finite"), "{err}");

    std::fs::write(&bad, "time_s,g\n0.1,1.0\n0.2,0.9\n0.15,0.8\n").unwrap();
    let out = run(
        &["material", "fit", "--relaxation", bad.to_str().unwrap(), "--no-plot"],
        dir.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 4") && err.contains("does not increase"), "{err}");

    // Too few points for 3 terms (7 parameters) is a fit error, also non-zero.
    std::fs::write(&bad, "time_s,g\n0.1,1.0\n0.2,0.9\n0.4,0.8\n").unwrap();
    let out = run(
        &["material", "fit", "--relaxation", bad.to_str().unwrap(), "--no-plot"],
        dir.path(),
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("3 point(s)") && err.contains("at least 8 needed"), "{err}");
}

/// `ricochet material synth --check` confirms the shipped files are the generator's output.
#[test]
fn synth_check_confirms_the_shipped_files() {
    let out = run(
        &[
            "material",
            "synth",
            "--check",
            "--out",
            &repo_root().join("data/materials").display().to_string(),
        ],
        &repo_root(),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
