//! End-to-end tests of `ricochet run`: the binary as a user runs it, a coarse CEL impact
//! with `--json` and `--output`, and bad input rejected with the field named.
//!
//! The binary: [`ricochet_e2e::ricochet_bin`] (built if stale, or `$RICOCHET_BIN`).
use std::process::Command;

use ricochet_e2e::ricochet_bin;
use serde_json::Value;

/// A coarse impact (12.5 mm meshes, 24 cells and 33 elements across the half sphere's
/// diameter; sound speed lowered to 300 m/s, 18 V0; 30 ms) runs end to end through
/// `ricochet run --json --output DIR`: the summary on stdout has every metric key in SI
/// units and the run's facts, the values are physical (energy ratio in (0, 1), a collision
/// time, energy balance error below 5 % of the initial kinetic energy), and the directory
/// holds the summary, the series, the slice pictures and the VTK files.
#[test]
fn coarse_impact_runs_end_to_end_with_json_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = Command::new(ricochet_bin())
        .args(["run", "--v0", "16.83", "--beta", "20", "--mesh-size", "0.0125"])
        .args(["--sound-speed", "300", "--duration", "0.03", "--json", "--movie"])
        .args(["--movie-interval", "0.005", "--output"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "outcome",
        "energy_ratio",
        "collision_time",
        "deformation_time",
        "exit_speed",
        "exit_angle",
        "max_aspect_ratio",
        "scenario",
        "steps",
        "wall_time",
        "sound_speed",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    let outcome = v["outcome"].as_str().unwrap();
    assert!(["skip", "transitional", "sink"].contains(&outcome), "{outcome}");
    let ratio = v["energy_ratio"].as_f64().unwrap();
    assert!(ratio > 0.0 && ratio < 1.0, "energy ratio {ratio}");
    assert!(v["collision_time"].as_f64().unwrap() > 1e-3, "{v}");
    assert!(v["steps"].as_u64().unwrap() > 100);
    assert_eq!(v["sound_speed"].as_f64().unwrap(), 300.0);
    assert_eq!(v["scenario"]["impact"]["v0"].as_f64().unwrap(), 16.83);
    assert_eq!(v["scenario"]["tank"]["mesh_size"].as_f64().unwrap(), 0.0125);
    assert!(v["energy_balance_error"].as_f64().unwrap() < 0.05, "{v}");
    for f in ["summary.json", "series.csv", "diagnostics.csv"] {
        assert!(out.join(f).exists(), "{f} not written");
    }
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().any(|n| n.starts_with("slice_") && n.ends_with(".png")),
        "{names:?}"
    );
    assert!(
        names.iter().any(|n| n.starts_with("water_") && n.ends_with(".vtk")),
        "{names:?}"
    );
    assert!(
        names.iter().any(|n| n.starts_with("sphere_") && n.ends_with(".vtu")),
        "{names:?}"
    );
    assert!(names.iter().any(|n| n == "sphere.pvd"), "{names:?}");
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.lines().count() > 20, "{} rows", series.lines().count());
    let png = std::fs::read(out.join(names.iter().find(|n| n.ends_with(".png")).unwrap())).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // The movie: a frame every 5 ms of the run, all of one size.
    let end = v["final_time"].as_f64().unwrap();
    let mut decoder = gif::DecodeOptions::new()
        .read_info(std::fs::File::open(out.join("impact.gif")).unwrap())
        .unwrap();
    let size = (decoder.width(), decoder.height());
    assert!(size.0 > 600 && size.1 > 300, "{size:?}");
    let mut frames = 0;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), size);
        frames += 1;
    }
    assert_eq!(frames, 1 + (end / 0.005 + 1e-6).floor() as usize, "frames over {end} s");
    let files = v["files"].as_array().unwrap();
    assert!(
        files.iter().any(|f| f.as_str().unwrap().ends_with("impact.gif")),
        "{files:?}"
    );
    let svg = std::fs::read_to_string(out.join("trajectory.svg")).unwrap();
    for label in [
        "time (ms)",
        "height above the surface (mm)",
        "path angle",
        "energy ratio",
    ] {
        assert!(svg.contains(label), "trajectory.svg lacks `{label}`");
    }
}

/// A ROM run writes its summary, series and trajectory plot; `--movie` is refused for the
/// ROM (no water to draw) and without `--output`, naming what is missing.
#[test]
fn rom_run_plots_its_trajectory_and_movie_needs_the_cel() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rom");
    let o = Command::new(ricochet_bin())
        .args(["run", "--model", "rom", "--v0", "20.7", "--beta", "20", "--output"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("trajectory.svg")).unwrap();
    for label in ["ROM: V0 = 20.7 m/s", "time (ms)", "centre height", "kinetic", "strain"] {
        assert!(svg.contains(label), "trajectory.svg lacks `{label}`");
    }
    for (args, needs) in [
        (vec!["--model", "rom", "--movie", "--output", "x"], "CEL"),
        (vec!["--movie"], "--output"),
        (
            vec!["--movie", "--movie-interval", "0", "--output", "x"],
            "--movie-interval",
        ),
    ] {
        let o = Command::new(ricochet_bin())
            .arg("run")
            .args(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needs), "{args:?}: `{err}` does not name {needs}");
    }
}

/// Bad input is rejected before anything runs, and the message names the field.
#[test]
fn bad_flags_are_rejected_naming_the_field() {
    let cases: [(&[&str], &str); 4] = [
        (&["--v0", "-3"], "impact.v0"),
        (&["--v0", "30", "--sound-speed", "200"], "water.sound_speed"),
        (&["--mesh-size", "0.5"], "mesh_size"),
        (&["--friction", "sticky"], "--friction"),
    ];
    for (args, field) in cases {
        let o = Command::new(ricochet_bin())
            .arg("run")
            .args(args)
            .arg("--json")
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?} was accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(field), "{args:?}: `{err}` does not name {field}");
        assert!(o.stdout.is_empty(), "{args:?} printed a result");
    }
}
