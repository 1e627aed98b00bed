//! Calibration of the ROM closure on synthetic targets: made with the ROM itself at a known
//! closure, so the fit must recover it. (The fit to the real CEL targets is checked in
//! `rom_cel_calibration.rs`.)
use ricochet_solver::rom::RomClosure;
use ricochet_solver::rom::calibrate::{CalibrationCase, CalibrationError, cases_from_json, fit, simulate_cases};
use ricochet_solver::run::{RunControl, run};
use ricochet_solver::scenario::{ModelKind, Scenario};

/// Conditions spread over the skip and sink regimes (none on the skip threshold, where an
/// outcome flip would make the residuals jump).
const CONDITIONS: [(f64, f64); 8] = [
    (20.7, 10.0),
    (28.2, 10.0),
    (16.0, 15.0),
    (24.0, 15.0),
    (12.7, 30.0),
    (14.28, 40.0),
    (16.2, 40.0),
    (30.0, 45.0),
];

fn scenario(v0: f64, beta: f64) -> Scenario {
    Scenario::impact_at(ModelKind::Cel, v0, beta)
}

/// The closure that makes the targets: every coefficient stated, so the test does not move
/// when the shipped defaults are recalibrated.
fn truth() -> RomClosure {
    RomClosure {
        pressure_coefficient: 0.22,
        disc_pressure_coefficient: 1.17,
        disc_transition_exponent: 2.0,
        flattening_stiffness_scale: 0.15,
        modal_mass_scale: 1.3,
        ..Default::default()
    }
}

/// The starting point of a fit of `names`: the truth with those coefficients at the shipped
/// defaults (the others are known).
fn start(names: &[&str]) -> RomClosure {
    let mut c = truth();
    for name in names {
        c.set(name, RomClosure::default().get(name).unwrap());
    }
    c
}

fn synthetic_cases() -> Vec<CalibrationCase> {
    let scenarios: Vec<Scenario> = CONDITIONS.iter().map(|&(v, b)| scenario(v, b)).collect();
    let placeholder: Vec<CalibrationCase> = scenarios
        .iter()
        .map(|s| CalibrationCase {
            scenario: s.clone(),
            summary: run(
                &Scenario {
                    model: ModelKind::Rom,
                    ..s.clone()
                },
                &RunControl::default(),
            )
            .unwrap()
            .summary,
        })
        .collect();
    let summaries = simulate_cases(&placeholder, &truth()).unwrap();
    scenarios
        .into_iter()
        .zip(summaries)
        .map(|(scenario, summary)| CalibrationCase { scenario, summary })
        .collect()
}

/// From the default closure, a Levenberg-Marquardt fit of three coefficients (the sphere's
/// pressure coefficient, the flattening stiffness and the modal mass) recovers the values
/// that made the targets to 1e-3 relative (no noise, so only the optimiser's tolerance is
/// left), and the objective falls by more than 1e6 times.
#[test]
fn fit_recovers_known_closure() {
    let cases = synthetic_cases();
    let names = ["pressure_coefficient", "flattening_stiffness_scale", "modal_mass_scale"];
    let report = fit(&cases, &start(&names), &names).unwrap();
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
    let t = truth();
    for (name, value) in names.iter().zip(&report.values) {
        let expected = t.get(name).unwrap();
        assert!((value / expected - 1.0).abs() < 1e-3, "{name}: {value} vs {expected}");
    }
    assert!(
        report.after.cost < 1e-6 * report.before.cost,
        "{:?} -> {:?}",
        report.before,
        report.after
    );
    assert_eq!(report.after.outcome_agreement, cases.len());
}

/// With 3 % Gaussian noise on the targets' speeds and times (the seed's camera uncertainty),
/// the fit still lands within 10 % of the truth and its residuals are of the noise's size
/// (rms below 2 in units of the 3-5 % scales).
#[test]
fn fit_with_noisy_targets() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let noise = Normal::new(0.0, 0.03).unwrap();
    let mut cases = synthetic_cases();
    for c in &mut cases {
        let m = &mut c.summary;
        m.collision_time *= 1.0 + noise.sample(&mut rng);
        m.exit_speed *= 1.0 + noise.sample(&mut rng);
        if let Some(td) = m.deformation_time.as_mut() {
            *td *= 1.0 + noise.sample(&mut rng);
        }
    }
    let names = ["pressure_coefficient", "flattening_stiffness_scale"];
    let report = fit(&cases, &start(&names), &names).unwrap();
    let t = truth();
    for (name, value) in names.iter().zip(&report.values) {
        let expected = t.get(name).unwrap();
        println!("{name}: fitted {value}, truth {expected}");
        assert!((value / expected - 1.0).abs() < 0.10, "{name}: {value} vs {expected}");
    }
    let a = report.after;
    assert!(a.collision_time < 2.0 && a.exit_speed < 2.0, "{a:?}");
}

/// Cases read from JSON (a list of RunReport-like objects: extra fields ignored); bad input
/// and unknown coefficients are errors that say what is wrong.
#[test]
fn json_input_and_errors() {
    let cases = synthetic_cases();
    let reports: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| serde_json::json!({"model": "cel", "scenario": c.scenario, "summary": c.summary, "steps": 10}))
        .collect();
    let parsed = cases_from_json(&serde_json::to_string(&reports).unwrap()).unwrap();
    assert_eq!(parsed.len(), cases.len());
    for (p, c) in parsed.iter().zip(&cases) {
        // serde_json's float parsing may differ from the printed value in the last place.
        assert_eq!(p.scenario, c.scenario);
        assert_eq!(p.summary.outcome, c.summary.outcome);
        assert!((p.summary.collision_time / c.summary.collision_time - 1.0).abs() < 1e-15);
        assert!((p.summary.max_aspect_ratio / c.summary.max_aspect_ratio - 1.0).abs() < 1e-15);
    }
    assert!(matches!(
        cases_from_json("{\"not\": \"a list\"}"),
        Err(CalibrationError::Parse(_))
    ));
    let err = fit(&cases, &RomClosure::default(), &["max_time_step"]).unwrap_err();
    assert!(err.to_string().contains("max_time_step"), "{err}");
    assert!(matches!(
        fit(&[], &RomClosure::default(), &["modal_mass_scale"]),
        Err(CalibrationError::NoCases)
    ));
}
