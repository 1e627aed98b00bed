//! Tests of the data format and of the selection machinery with a closed-form forward
//! model (each extension has its own signature); the tests with the physical models are in
//! `solver/tests/diagnosis_*.rs`.
use super::*;
use crate::metrics::{Outcome, Summary};
use crate::run::RunError;
use crate::scenario::{Friction, LawSpec};

/// y = f(conditions, extension) in closed form, smooth in every parameter.
struct ClosedForm;

impl ForwardModel for ClosedForm {
    fn label(&self) -> String {
        "closed form".into()
    }
    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, RunError>> {
        scenarios
            .iter()
            .map(|s| {
                let e = s.effective();
                let v = e.impact.v0;
                let g = e.sphere.shear_modulus;
                let alpha = match e.sphere.law {
                    LawSpec::Ogden { alpha } => alpha,
                    LawSpec::NeoHookean => 2.0,
                };
                let fast = e
                    .sphere
                    .prony
                    .terms
                    .iter()
                    .filter(|t| t.tau < 0.1)
                    .map(|t| t.g * (-t.tau / 0.01).exp())
                    .sum::<f64>();
                let mu = match e.coupling.friction {
                    Friction::Coulomb { mu } => mu,
                    _ => 0.0,
                };
                let nu = e.sphere.poisson_ratio;
                let soft = (89_170.0 / g).sqrt();
                let exit_angle = 0.6 * e.impact.beta - 25.0 * mu - 3.0;
                let outcome = if exit_angle > 8.0 {
                    Outcome::Skip
                } else if exit_angle > 0.0 {
                    Outcome::Transitional
                } else {
                    Outcome::Sink
                };
                Ok(Summary {
                    outcome,
                    outcome_time: Some(0.011),
                    final_outcome: Some(outcome),
                    energy_ratio: 0.3,
                    collision_time: 0.008 * (20.0 / v).sqrt() * (1.0 + 0.3 * mu),
                    collision_time_censored: false,
                    deformation_time: Some(0.005 * soft * (1.0 - 0.3 * fast) * (1.0 + 6.0 * (nu - 0.475))),
                    exit_speed: v * (0.8 - 0.5 * fast - 0.2 * mu),
                    exit_angle,
                    max_aspect_ratio: 1.0 + 0.02 * v * soft * (2.0 / alpha).powf(0.7),
                    energy_to_water: 0.0,
                    kinetic_energy_retained: 0.5,
                    energy_balance_error: 0.0,
                    first_contact_time: Some(0.001),
                    final_time: 0.1,
                })
            })
            .collect()
    }
}

fn data_with(truth: &[Extension], seed: u64) -> MeasuredData {
    let base = Scenario::default();
    let cond = realistic_conditions(36, seed, &base);
    synthesize(&ClosedForm, &base, &cond, truth, NoiseModel::default(), seed + 100)
}

/// A hidden cause is named with its parameter, and the null case names nothing.
#[test]
fn hidden_cause_is_found_and_null_names_nothing() {
    let base = Scenario::default();
    let opts = DiagnoseOptions::for_model(crate::scenario::ModelKind::Rom);
    let truths = [
        Extension::InterfaceFriction { mu: 0.15 },
        Extension::ImpactSpeedBias { scale: 1.05 },
        Extension::StrainStiffening { alpha: 4.0 },
    ];
    for (k, truth) in truths.iter().enumerate() {
        let data = data_with(&[*truth], 10 + k as u64);
        let d = diagnose(&ClosedForm, &base, &data, &opts).unwrap();
        assert_eq!(
            d.cause.as_deref(),
            Some(truth.name()),
            "{}: {}",
            truth.name(),
            d.verdict
        );
        let (_, expected) = truth.parameters()[0];
        let got = d.parameters[0].value;
        assert!(
            (got - expected).abs() < 0.15 * expected.abs().max(0.1),
            "{}: {got} vs {expected}",
            truth.name()
        );
        assert!(d.gain.after < d.gain.before);
    }
    for seed in [1, 2] {
        let data = data_with(&[], seed);
        let d = diagnose(&ClosedForm, &base, &data, &opts).unwrap();
        assert_eq!(d.cause, None, "null data: {}", d.verdict);
        assert!(d.tie.is_empty(), "null data: {}", d.verdict);
    }
}

#[test]
fn measured_csv_round_trip_and_errors_name_line_and_column() {
    let data = data_with(&[], 3);
    let text = data.to_csv();
    let back = MeasuredData::from_csv_str(&text, "x.csv").unwrap();
    assert_eq!(back.impacts.len(), data.impacts.len());
    assert!((back.impacts[4].v0 - data.impacts[4].v0).abs() < 1e-12);
    let cases = [
        ("v0,beta\n10,20\nabc,20\n", 3, "v0", "not a number"),
        ("v0\n10\n", 1, "beta", "missing"),
        ("v0,beta,exit_speed\n10,20,3\n", 1, "exit_speed", "_sigma"),
        (
            "v0,beta,exit_speed,exit_speed_sigma\n10,20,3,\n",
            2,
            "exit_speed_sigma",
            "uncertainty",
        ),
        ("v0,beta,outcome\n10,20,bounce\n", 2, "outcome", "not one of"),
        ("v0,beta,colour\n10,20,red\n", 1, "colour", "unknown column"),
        ("v0,beta\n10,20,5\n", 2, "-", "fields"),
        ("v0,beta\n10,95\n", 2, "beta", "outside"),
        ("v0,beta\n10,inf\n", 2, "beta", "not finite"),
        ("v0,beta,v0_sigma\n10,20,0.3\n10,20,-0.3\n", 3, "v0_sigma", "positive"),
        ("v0,beta,v0_sigma\n10,20,12\n", 2, "v0_sigma", "below V0"),
        ("v0,beta,v0_sigma\n10,20,fast\n", 2, "v0_sigma", "not a number"),
        ("v0,beta,beta_sigma\n10,20,45\n", 2, "beta_sigma", "outside"),
        ("v0,beta,beta_sigma\n10,20,-1\n", 2, "beta_sigma", "outside"),
    ];
    for (text, line, column, reason) in cases {
        let e = MeasuredData::from_csv_str(text, "t.csv").unwrap_err();
        assert_eq!((e.line, e.column.as_str()), (line, column), "{text:?}: {e}");
        assert!(e.reason.contains(reason), "{text:?}: {e}");
    }
}

/// The condition columns: blank means 3 % of V0 and an exact angle; given values round-trip.
#[test]
fn condition_uncertainties_default_and_round_trip() {
    let d = MeasuredData::from_csv_str("v0,beta,v0_sigma,beta_sigma\n20,30,,\n10,20,0.2,1.5\n", "c.csv").unwrap();
    assert!((d.impacts[0].v0_sigma() - 0.6).abs() < 1e-12);
    assert_eq!(d.impacts[0].beta_sigma(), 0.0);
    assert_eq!((d.impacts[1].v0_sigma(), d.impacts[1].beta_sigma()), (0.2, 1.5));
    let back = MeasuredData::from_csv_str(&d.to_csv(), "back.csv").unwrap();
    assert_eq!(back.impacts[1].v0_sigma, Some(0.2));
    assert_eq!(back.impacts[1].beta_sigma, Some(1.5));
    assert_eq!(back.impacts[0].v0_sigma, None);
    // Without condition columns the CSV keeps its former layout.
    let plain = data_with(&[], 4).to_csv();
    assert!(plain.starts_with("v0,beta,shear_modulus,"), "{}", &plain[..40]);
}

/// The propagated variance is the first-order term for a linear observable (exit speed
/// 0.8 V0 in the closed form: (0.8 s_V0)^2) and an impact at an outcome threshold gets a
/// larger chance of a disagreeing outcome.
#[test]
fn condition_errors_propagate_sensitivities() {
    let base = Scenario::default();
    let text = "v0,beta,v0_sigma,beta_sigma,outcome,exit_speed,exit_speed_sigma\n20,40,0.5,,skip,16,0.5\n20,5.0,0.5,1,transitional,16,0.5\n";
    let data = MeasuredData::from_csv_str(text, "t.csv").unwrap();
    let impacts: Vec<&MeasuredImpact> = data.impacts.iter().collect();
    let centre = predict(&ClosedForm, &base, &impacts, &[]);
    let mut runs = 0;
    let terms = condition_sensitivities(&ClosedForm, &base, &[], &impacts, &centre, &mut runs);
    assert_eq!(runs, 2 + 4, "sigma points: 2 for V0 alone, 4 with beta");
    let k = Observable::ALL
        .iter()
        .position(|o| *o == Observable::ExitSpeed)
        .unwrap();
    assert!(
        (terms[0].variance[k] - (0.8_f64 * 0.5).powi(2)).abs() < 1e-9,
        "{:?}",
        terms[0]
    );
    // Exit angle 0.6 beta - 3: 0 deg at beta = 5, so beta +- 1 deg crosses 0 (sink below).
    assert!(!terms[0].near_threshold());
    assert!(terms[1].near_threshold(), "{:?}", terms[1]);
    let eff = with_condition_errors(&impacts, &terms);
    assert!((eff[0].get(Observable::ExitSpeed).unwrap().sigma - (0.25_f64 + 0.16).sqrt()).abs() < 1e-9);
    assert!((eff[0].outcome_sigma - 0.05).abs() < 1e-15);
    assert!(eff[1].outcome_sigma > 0.1, "{}", eff[1].outcome_sigma);
    assert_eq!((terms[0].failed_points, terms[1].failed_points), (0, 0));
}

/// A sigma point the model cannot run (here above 35 m/s) is counted as failed and left out:
/// its side adds no variance and does not count in the share of flipped outcomes.
#[test]
fn failed_sigma_points_are_counted_and_left_out() {
    let base = Scenario::default();
    // beta = 5 deg is at the closed form's sink threshold (exit angle 0: the centre sinks):
    // beta + 1 is transitional, beta - 1 and V0 - 1 sink; V0 + 1 = 35.5 m/s fails.
    let text = "v0,beta,v0_sigma,beta_sigma,outcome\n34.5,5.0,1,1,transitional\n";
    let data = MeasuredData::from_csv_str(text, "t.csv").unwrap();
    let impacts: Vec<&MeasuredImpact> = data.impacts.iter().collect();
    let model = Counting(Default::default());
    let centre = predict(&model, &base, &impacts, &[]);
    let mut runs = 0;
    let terms = condition_sensitivities(&model, &base, &[], &impacts, &centre, &mut runs);
    assert_eq!(runs, 4);
    assert_eq!(terms[0].failed_points, 1, "{:?}", terms[0]);
    // One flip among the three points run.
    assert!((terms[0].outcome_flips - 1.0 / 3.0).abs() < 1e-12, "{:?}", terms[0]);
}

/// The Student-t law: pseudo-residuals square to rho, small residuals are nearly Gaussian,
/// large ones grow only logarithmically and are listed as outliers.
#[test]
fn student_t_is_robust_and_names_outliers() {
    let t = ErrorModel::StudentT { nu: 4.0 };
    for r in [-7.0, -1.0, 0.0, 0.3, 2.0, 40.0] {
        assert!((t.pseudo(r).powi(2) - t.rho(r)).abs() < 1e-9);
        assert_eq!(
            t.pseudo(r).signum(),
            if r == 0.0 { 0.0_f64.signum() } else { r.signum() }
        );
    }
    assert!((t.rho(0.01) / (1.25 * 0.0001) - 1.0).abs() < 1e-3);
    assert!(t.rho(40.0) < 30.0 && ErrorModel::Gaussian.rho(40.0) == 1600.0);
    assert!((t.weight(12.0_f64.sqrt()) - OUTLIER_WEIGHT).abs() < 1e-12);
    let text = "v0,beta,exit_speed,exit_speed_sigma\n20,30,16,0.5\n20,30,26,0.5\n";
    let data = MeasuredData::from_csv_str(text, "o.csv").unwrap();
    let impacts: Vec<&MeasuredImpact> = data.impacts.iter().collect();
    let preds = predict(&ClosedForm, &Scenario::default(), &impacts, &[]);
    let out = likelihood::outliers(&impacts, &preds, t);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].0, 1);
    assert!((out[0].1 + 20.0).abs() < 1e-9);
    assert!(likelihood::outliers(&impacts, &preds, ErrorModel::Gaussian).is_empty());
}

/// Two hidden causes are both named by the forward selection, and one cause stops at one.
#[test]
fn forward_selection_names_two_causes_and_stops_at_one() {
    let base = Scenario::default();
    let opts = DiagnoseOptions::for_model(crate::scenario::ModelKind::Rom);
    let two = [
        Extension::InterfaceFriction { mu: 0.15 },
        Extension::StrainStiffening { alpha: 4.0 },
    ];
    let d = diagnose(&ClosedForm, &base, &data_with(&two, 21), &opts).unwrap();
    let mut named = d.causes.clone();
    named.sort();
    assert_eq!(named, ["interface_friction", "strain_stiffening"], "{}", d.verdict);
    assert_eq!(d.selection.len(), 2);
    assert_eq!(d.parameters.len(), 2);
    let one = diagnose(&ClosedForm, &base, &data_with(&two[..1], 22), &opts).unwrap();
    assert_eq!(one.causes, ["interface_friction"], "{}", one.verdict);
    assert_eq!(one.selection[1].added, None);
}

#[test]
fn parameter_transform_is_bounded_and_invertible() {
    let p = ParamSpace {
        name: "tau",
        lo: 2e-4,
        hi: 0.05,
        baseline: 0.0,
        log: true,
    };
    for u in [-30.0, -2.0, 0.0, 3.0, 30.0] {
        let v = p.value(u);
        assert!((2e-4..=0.05).contains(&v));
        if u.abs() > 10.0 {
            continue;
        }
        let h = 1e-6;
        let fd = (p.value(u + h) - p.value(u - h)) / (2.0 * h);
        assert!((fd - p.derivative(u)).abs() <= 1e-6 * fd.abs().max(1e-12));
    }
}

/// Counts the scenarios it is handed; fails every impact faster than 35 m/s.
struct Counting(std::sync::atomic::AtomicUsize);

impl ForwardModel for Counting {
    fn label(&self) -> String {
        "counting".into()
    }
    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, RunError>> {
        self.0.fetch_add(scenarios.len(), std::sync::atomic::Ordering::Relaxed);
        ClosedForm
            .run_batch(scenarios)
            .into_iter()
            .zip(scenarios)
            .map(|(r, s)| {
                if s.impact.v0 > 35.0 {
                    Err(RunError::Numerical {
                        time: 0.001,
                        message: "too fast".into(),
                    })
                } else {
                    r
                }
            })
            .collect()
    }
}

/// The cache runs each distinct scenario once (within a batch and across batches), returns
/// the inner model's results unchanged, and does not remember failures.
#[test]
fn cached_forward_runs_each_distinct_scenario_once() {
    let scenario = |v0: f64, ext: &[Extension]| {
        let mut s = Scenario::default();
        s.impact.v0 = v0;
        s.extensions = ext.to_vec();
        s
    };
    let bias = [Extension::ImpactSpeedBias { scale: 0.95 }];
    let batch = vec![
        scenario(20.0, &[]),
        scenario(20.0, &bias),
        scenario(20.0, &[]),
        scenario(30.0, &[]),
        scenario(38.0, &[]),
        scenario(38.0, &[]),
    ];
    let cached = CachedForward::new(Counting(Default::default()));
    let first = cached.run_batch(&batch);
    // 4 distinct scenarios handed on; the copies share the results.
    assert_eq!(cached.inner_calls(), 4);
    assert_eq!((cached.requested(), cached.computed()), (6, 4));
    let direct = ClosedForm.run_batch(&batch);
    for (k, (a, b)) in first.iter().zip(&direct).enumerate().take(4) {
        assert_eq!(a.as_ref().unwrap(), b.as_ref().unwrap(), "scenario {k}");
    }
    // The bias changes the run: not confused with the baseline at the same recorded V0.
    assert_ne!(first[0].as_ref().unwrap(), first[1].as_ref().unwrap());
    assert!(first[4].as_ref().unwrap_err().to_string().contains("too fast"));
    assert!(first[5].as_ref().unwrap_err().to_string().contains("too fast"));
    // Again: only the failed scenario runs again.
    let second = cached.run_batch(&batch);
    assert_eq!((cached.requested(), cached.computed()), (12, 5));
    assert_eq!(cached.inner_calls(), 5);
    assert_eq!(second[3].as_ref().unwrap(), first[3].as_ref().unwrap());
}

/// The cache keys a scenario by the run it stands for (its extensions applied): a coupling
/// reached through a switch on the other coupling's base is the same run as that coupling's
/// base, and different runs stay apart.
#[test]
fn cached_forward_keys_by_the_scenario_as_run() {
    use crate::scenario::CouplingKind;
    let with = |kind: CouplingKind, ext: &[Extension]| {
        let mut s = Scenario::default();
        s.coupling.kind = kind;
        s.extensions = ext.to_vec();
        s
    };
    let batch = vec![
        with(CouplingKind::CutCell, &[]),
        with(CouplingKind::Penalty, &[Extension::CutCellCoupling]),
        with(CouplingKind::Penalty, &[]),
        with(CouplingKind::CutCell, &[Extension::PenaltyCoupling]),
        with(CouplingKind::CutCell, &[Extension::InterfaceFriction { mu: 0.2 }]),
    ];
    let cached = CachedForward::new(Counting(Default::default()));
    cached.run_batch(&batch);
    // Cut cells, penalty, cut cells with friction.
    assert_eq!((cached.requested(), cached.computed()), (5, 3));
    // Later batches reuse them through either spelling.
    cached.run_batch(&[
        with(CouplingKind::Penalty, &[]),
        with(CouplingKind::Penalty, &[Extension::CutCellCoupling]),
    ]);
    assert_eq!(cached.computed(), 3);
}

/// A switch without parameters is scored with k = 0 and gets no profile plot in the report
/// (one point), which says so; a fitted candidate gets its profile.
#[test]
fn a_switch_is_scored_and_reported_without_a_profile() {
    let base = Scenario::default();
    let mut opts = DiagnoseOptions::for_model(crate::scenario::ModelKind::Cel);
    opts.candidates = vec!["cut_cell_coupling".into(), "interface_friction".into()];
    opts.max_causes = 1;
    let data = data_with(&[], 3);
    let d = diagnose(&ClosedForm, &base, &data, &opts).unwrap();
    let switch = d.candidates.iter().find(|c| c.name == "cut_cell_coupling").unwrap();
    // The closed form ignores the coupling: the switch is the baseline, with k = 0.
    assert_eq!(switch.score.parameters, 0);
    assert!(switch.delta_bic.abs() < 1e-9, "{}", switch.delta_bic);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("report");
    write_report(&d, &data, &dir).unwrap();
    assert!(dir.join("profile-interface_friction.svg").exists());
    assert!(!dir.join("profile-cut_cell_coupling.svg").exists());
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(summary.contains("none for `cut_cell_coupling` (a switch"), "{summary}");
}

impl CachedForward<Counting> {
    fn inner_calls(&self) -> usize {
        self.inner().0.load(std::sync::atomic::Ordering::Relaxed)
    }
}
