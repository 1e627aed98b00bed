//! The shipped ROM closure is the calibration against the CEL runs it names
//! (`sweeps/rom-calibration-cel.toml`: the seed's Table 7 at 6 mm, c = 400 m/s; the targets
//! are `data/calibration/cel-table7-6mm.json`). If the ROM's physics or its defaults change
//! without a recalibration, these tests say so.
use ricochet_solver::rom::RomClosure;
use ricochet_solver::rom::calibrate::{cases_from_json, evaluate, fit, simulate_cases};

const TARGETS: &str = include_str!("../../data/calibration/cel-table7-6mm.json");
/// The coefficients the shipped calibration fitted (the pressure coefficient stays at the
/// rigid-sphere value that reproduces the seed's equation 1; the disc exponent was scanned
/// from 0.5 to 2 and sits at its lower bound, 0.5).
const FITTED: [&str; 2] = ["flattening_stiffness_scale", "disc_pressure_coefficient"];

/// The closure before the CEL calibration, for the before/after comparison.
fn uncalibrated() -> RomClosure {
    RomClosure {
        flattening_stiffness_scale: 0.12,
        disc_pressure_coefficient: 1.17,
        disc_transition_exponent: 2.0,
        ..Default::default()
    }
}

/// The defaults are the optimum of the shipped targets: a refit from them moves neither
/// coefficient by more than 5 % (the optimum is shallow: fits from four starts land within
/// 0.45-0.48 and 1.51-1.60 at costs 1555-1559) nor lowers the cost by more than 1 %; and they
/// fit the CEL far better than the closure before.
#[test]
fn defaults_are_the_fit_to_the_shipped_cel_targets() {
    let cases = cases_from_json(TARGETS).unwrap();
    assert_eq!(cases.len(), 9, "the nine Table 7 cases");
    let shipped = RomClosure::default();
    let report = fit(&cases, &shipped, &FITTED).unwrap();
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
    for (name, value) in FITTED.iter().zip(&report.values) {
        let d = shipped.get(name).unwrap();
        assert!((value / d - 1.0).abs() < 0.05, "{name}: refit {value}, shipped {d}");
    }
    assert!(
        report.after.cost > 0.99 * report.before.cost,
        "a refit lowers the cost from {} to {}: recalibrate",
        report.before.cost,
        report.after.cost
    );
    let before = evaluate(&cases, &uncalibrated()).unwrap();
    println!("uncalibrated: {before:?}\nshipped: {:?}", report.before);
    assert!(
        report.before.cost < 0.5 * before.cost,
        "{before:?} vs {:?}",
        report.before
    );
}

/// With the shipped closure the ROM has every CEL target's outcome, and ranks the skips' exit
/// speeds nearly in the CEL's order (Spearman >= 0.9). The ROM's skips leave 2-65 % faster
/// than the CEL's (it gives the water less energy; README, "The reduced-order model"): the
/// 75 % bound only keeps that gap from growing unseen.
#[test]
fn shipped_closure_agrees_with_the_cel_outcomes() {
    let cases = cases_from_json(TARGETS).unwrap();
    let roms = simulate_cases(&cases, &RomClosure::default()).unwrap();
    println!("| V0 (m/s) | beta (deg) | CEL 6 mm | ROM | t_c CEL (ms) | t_c ROM | exit CEL (m/s) | exit ROM |");
    for (c, r) in cases.iter().zip(&roms) {
        let t = &c.summary;
        println!(
            "| {} | {} | {} | {} | {:.1} | {:.1} | {:.2} | {:.2} |",
            c.scenario.impact.v0,
            c.scenario.impact.beta,
            t.outcome.name(),
            r.outcome.name(),
            t.collision_time * 1e3,
            r.collision_time * 1e3,
            t.exit_speed,
            r.exit_speed
        );
    }
    let mut skips = Vec::new();
    for (c, r) in cases.iter().zip(&roms) {
        let (v0, beta) = (c.scenario.impact.v0, c.scenario.impact.beta);
        assert_eq!(r.outcome, c.summary.outcome, "{v0} m/s, {beta} deg");
        if r.outcome == ricochet_solver::metrics::Outcome::Skip {
            let e = r.exit_speed / c.summary.exit_speed - 1.0;
            assert!(e.abs() < 0.75, "{v0} m/s, {beta} deg: exit speed off by {e}");
            skips.push((c.summary.exit_speed, r.exit_speed));
        }
    }
    assert!(skips.len() >= 3, "{skips:?}");
    let rank = |key: fn(&(f64, f64)) -> f64| -> Vec<f64> {
        skips
            .iter()
            .map(|a| skips.iter().filter(|b| key(b) < key(a)).count() as f64)
            .collect()
    };
    let (rc, rr) = (rank(|p| p.0), rank(|p| p.1));
    let n = skips.len() as f64;
    let d2: f64 = rc.iter().zip(&rr).map(|(a, b)| (a - b) * (a - b)).sum();
    let spearman = 1.0 - 6.0 * d2 / (n * (n * n - 1.0));
    assert!(
        spearman >= 0.9,
        "exit speeds ranked differently (Spearman {spearman}): {skips:?}"
    );
}
