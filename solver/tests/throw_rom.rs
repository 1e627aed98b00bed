//! A throw of many skips with the reduced-order model: the first impact is the single run,
//! the energy books close, a rigid ball above equation 1's critical angle makes no skip, and
//! the skips come closer together downrange.
use ricochet_solver::metrics::Outcome;
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::throw::{AirDrag, ThrowEnd, ThrowSpec, throw, trajectory_svg};

fn scenario(v0: f64, beta: f64) -> Scenario {
    let mut s = Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    };
    s.impact.v0 = v0;
    s.impact.beta = beta;
    s
}

/// The throw's first impact is `ricochet run` of the same scenario (the ROM), to the bit.
#[test]
fn first_impact_equals_the_single_run() {
    let s = scenario(20.7, 20.0);
    let t = throw(&s, &ThrowSpec::default(), &RunControl::default()).unwrap();
    let run = ricochet_solver::run::run(&s, &RunControl::default()).unwrap();
    let first = &t.impacts[0];
    assert_eq!(first.outcome, run.summary.outcome);
    assert_eq!(first.exit_speed, run.summary.exit_speed);
    assert_eq!(first.exit_angle, run.summary.exit_angle);
    assert_eq!(first.collision_time, run.summary.collision_time);
    assert_eq!(first.energy_ratio, run.summary.energy_ratio);
}

/// Energy books close over the whole throw: in vacuum to the impacts' own integration
/// error, with air drag to the flight's RK4 and landing interpolation (1e-3).
#[test]
fn energy_books_close_over_the_throw() {
    let s = scenario(25.0, 10.0);
    let t = throw(&s, &ThrowSpec::default(), &RunControl::default()).unwrap();
    println!(
        "vacuum: {} skips, range {:.2} m, end {:?}, balance {:.2e}",
        t.skip_count, t.range, t.end, t.balance_error
    );
    assert!(t.skip_count >= 3);
    assert!(t.balance_error < 1e-5, "balance error {}", t.balance_error);
    assert!(t.energy_left < 1.0 && t.energy_left > 0.0);
    let drag = ThrowSpec {
        air_drag: Some(AirDrag::default()),
        ..ThrowSpec::default()
    };
    let td = throw(&s, &drag, &RunControl::default()).unwrap();
    println!(
        "drag: {} skips, range {:.2} m, drag work {:.3e} J, balance {:.2e}",
        td.skip_count, td.range, td.air_drag_work, td.balance_error
    );
    assert!(td.air_drag_work > 0.0);
    assert!(td.balance_error < 1e-3, "balance error {}", td.balance_error);
    assert!(td.range < t.range, "drag must shorten the throw");
}

/// A rigid ball of specific gravity 1.05 at 25 deg, above equation 1's critical angle
/// 18 deg / sqrt(1.05) = 17.6 deg, does not skip: one impact, no skip, even at 40 m/s.
#[test]
fn rigid_ball_above_the_critical_angle_makes_no_skip() {
    for v0 in [15.0, 40.0] {
        let mut s = scenario(v0, 25.0);
        s.sphere.rigid = true;
        let t = throw(&s, &ThrowSpec::default(), &RunControl::default()).unwrap();
        assert_eq!(t.skip_count, 0, "V0 {v0}: {:?}", t.impacts);
        assert_eq!(t.impacts.len(), 1);
        assert_ne!(t.impacts[0].outcome, Outcome::Skip);
    }
}

/// Skip spacing shrinks downrange as the ball loses speed: every spacing shorter than the
/// one before, and the landing speed falling.
#[test]
fn skip_spacing_shrinks_downrange() {
    let s = scenario(25.0, 10.0);
    let t = throw(&s, &ThrowSpec::default(), &RunControl::default()).unwrap();
    let spacing: Vec<f64> = t.impacts.iter().filter_map(|s| s.spacing).collect();
    println!("spacing {spacing:?}");
    assert!(spacing.len() >= 3);
    for w in spacing.windows(2) {
        assert!(w[1] < w[0], "spacing grew: {spacing:?}");
    }
    for w in t.impacts.windows(2) {
        assert!(w[1].impact_speed < w[0].impact_speed);
    }
    // Outputs: CSV has a row per impact, the picture marks each.
    assert_eq!(t.to_csv().lines().count(), t.impacts.len() + 1);
    let svg = trajectory_svg(&t);
    assert_eq!(svg.matches("<circle").count(), t.impacts.len());
    assert!(matches!(
        t.end,
        ThrowEnd::Sink | ThrowEnd::Transitional | ThrowEnd::Rolls | ThrowEnd::Stopped
    ));
}

/// Bad throw settings name the field.
#[test]
fn bad_throw_settings_name_the_field() {
    let bad = ThrowSpec {
        max_skips: 0,
        ..ThrowSpec::default()
    };
    let e = throw(&scenario(20.0, 10.0), &bad, &RunControl::default()).unwrap_err();
    assert!(e.to_string().contains("throw.max_skips"), "{e}");
}

/// A small design study: every combination thrown, the ranking ordered by the metric, the
/// phase map drawn, and a ball both hollow and cored refused naming the axis.
#[test]
fn design_study_ranks_its_throws() {
    use ricochet_solver::throw::DesignStudy;
    let study = DesignStudy::from_toml_str(
        r#"
name = "small"
metric = "skip_count"
include_solid = true
[axes]
v0 = [15.0, 25.0]
beta = [8.0, 12.0]
wall_thickness = [0.004]
"#,
    )
    .unwrap();
    let report = study.run(&RunControl::default()).unwrap();
    assert_eq!(report.rows.len(), 2 * 2 * 2);
    let rank = report.ranking();
    for w in rank.windows(2) {
        assert!(report.rows[w[0]].skip_count >= report.rows[w[1]].skip_count);
    }
    // Each row is the throw of its own scenario.
    let r = &report.rows[rank[0]];
    let again = throw(&r.case.scenario, &study.throw, &RunControl::default()).unwrap();
    assert_eq!(again.skip_count, r.skip_count);
    assert!(report.rows.iter().any(|r| r.case.geometry == "hollow"));
    assert!(report.rows.iter().any(|r| r.case.geometry == "solid"));
    let svg = report.phase_map_svg("v0", "beta").unwrap();
    assert_eq!(svg.matches("<rect").count(), 1 + 4);
    assert!(report.phase_map_svg("v0", "colour").is_err());
    let bad = DesignStudy::from_toml_str(
        "name = \"x\"\n[axes]\nwall_thickness = [0.004]\ncore_radius = [0.01]\ncore_density = [7800.0]\n",
    )
    .unwrap();
    let e = bad.cases().unwrap_err().to_string();
    assert!(e.contains("axes.core_radius"), "{e}");
    let bad = DesignStudy::from_toml_str("name = \"x\"\n[axes]\nwall_thickness = [0.03]\n").unwrap();
    let e = bad.cases().unwrap_err().to_string();
    assert!(e.contains("sphere.geometry.wall_thickness"), "{e}");
}

/// The ROM's hollow ball is lighter and softer than the solid one: less mass, a lower
/// thick-shell n = 2 frequency than Lamb's, and a cored ball with the shell's own material
/// throws as the solid ball.
#[test]
fn rom_hollow_and_cored_balls() {
    use ricochet_solver::rom::shell::geometry_stiffness_scale;
    use ricochet_solver::scenario::{BallGeometry, CoreMaterial};
    let mut s = scenario(20.0, 10.0);
    let solid = s.sphere.clone();
    s.sphere.geometry = BallGeometry::Hollow {
        wall_thickness: 0.004,
        cavity_pressure: 101_325.0,
    };
    assert!(s.sphere.mass() < solid.mass());
    let k = geometry_stiffness_scale(&s.sphere);
    assert!(k > 0.0 && k < 1.0, "hollow stiffness scale {k}");
    s.sphere.geometry = BallGeometry::Cored {
        core_radius: 0.0127,
        core: CoreMaterial::Elastomer {
            shear_modulus: solid.shear_modulus,
            density: solid.density,
        },
    };
    assert_eq!(geometry_stiffness_scale(&s.sphere), 1.0);
    let a = throw(&s, &ThrowSpec::default(), &RunControl::default()).unwrap();
    let b = throw(&scenario(20.0, 10.0), &ThrowSpec::default(), &RunControl::default()).unwrap();
    assert_eq!(a.skip_count, b.skip_count);
    assert!((a.range / b.range - 1.0).abs() < 1e-9, "{} vs {}", a.range, b.range);
    s.sphere.geometry = BallGeometry::Cored {
        core_radius: 0.0127,
        core: CoreMaterial::Rigid { density: 7800.0 },
    };
    assert!(geometry_stiffness_scale(&s.sphere) > 1.0);
    assert!(s.sphere.mass() > solid.mass());
}

/// The shipped design studies validate, run, and name a best design that skips; prints the
/// ranked table (`--ignored --nocapture`), and with `RICOCHET_STUDY_OUT=DIR` writes the
/// phase maps there.
#[test]
#[ignore]
fn shipped_design_studies_run() {
    use ricochet_solver::throw::DesignStudy;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps/design");
    for (file, x, y) in [
        ("design-study-rom.toml", "v0", "beta"),
        ("design-study-rom.toml", "wall_thickness", "shear_modulus"),
        ("design-study-cored-rom.toml", "core_radius", "core_density"),
    ] {
        let text = std::fs::read_to_string(format!("{dir}/{file}")).unwrap();
        let study = DesignStudy::from_toml_str(&text).unwrap();
        let report = study.run(&RunControl::default()).unwrap();
        println!("{file}: {} throws in {:.1} s", report.rows.len(), report.wall_time);
        print!("{}", report.ranking_table(10));
        let best = &report.rows[report.ranking()[0]];
        assert!(best.skip_count >= 1);
        if let Ok(out) = std::env::var("RICOCHET_STUDY_OUT") {
            let stem = file.trim_end_matches(".toml");
            std::fs::write(format!("{out}/{stem}-{x}-{y}.svg"), report.phase_map_svg(x, y).unwrap()).unwrap();
        }
    }
}

/// `[sphere.geometry]`: a solid ball serialises without it (input hashes of solid scenarios
/// unchanged), hollow and cored balls parse from TOML, bad values name the field, and a rigid
/// core is refused by the FE ball naming the field.
#[test]
fn sphere_geometry_in_the_scenario() {
    let solid = Scenario::default();
    assert!(!solid.canonical_json().contains("geometry"));
    let hollow = Scenario::from_toml_str("[sphere.geometry]\nkind = \"hollow\"\nwall_thickness = 0.004\n").unwrap();
    assert!(hollow.canonical_json().contains("\"wall_thickness\":0.004"));
    assert_ne!(hollow.input_hash(), solid.input_hash());
    let (ball, materials, gas) = hollow.sphere.fe_ball().unwrap();
    assert_eq!(materials.len(), 1);
    assert!(gas.is_some() && !ball.mesh.cavity_faces.is_empty());
    let e = Scenario::from_toml_str("[sphere.geometry]\nkind = \"hollow\"\nwall_thickness = 0.03\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("sphere.geometry.wall_thickness"), "{e}");
    let cored = Scenario::from_toml_str(
        "[sphere.geometry]\nkind = \"cored\"\ncore_radius = 0.01\ncore = { kind = \"rigid\", density = 7800.0 }\n",
    )
    .unwrap();
    let e = cored.sphere.fe_ball().unwrap_err().to_string();
    assert!(e.contains("sphere.geometry.core.kind"), "{e}");
    let e = Scenario::from_toml_str(
        "[sphere.geometry]\nkind = \"cored\"\ncore_radius = 0.01\ncore = { kind = \"elastomer\", shear_modulus = 1.0, density = 1000.0 }\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sphere.geometry.core.shear_modulus"), "{e}");
}
