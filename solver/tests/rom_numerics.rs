//! Numerics and plumbing of the reduced-order model: energy ledger, time-step convergence,
//! smoothness in the parameters, the run API, cancellation, determinism and input checks.
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use ricochet_solver::metrics::{Outcome, Summary};
use ricochet_solver::rom::calibrate::{CalibrationCase, simulate_cases};
use ricochet_solver::rom::{RomClosure, run_with_closure, simulate};
use ricochet_solver::run::{RunControl, RunError, StopReason, run};
use ricochet_solver::scenario::{Extension, ModelKind, SOLVER_VERSION, Scenario};
use ricochet_solver::validation::table7::TABLE7;

fn scenario(v0: f64, beta: f64) -> Scenario {
    Scenario::impact_at(ModelKind::Rom, v0, beta)
}

fn summary(s: &Scenario, c: &RomClosure) -> Summary {
    run_with_closure(s, c, &RunControl::default()).unwrap().summary
}

/// Energy ledger: kinetic + strain + gravity + water work + viscous dissipation is
/// conserved to 5e-4 of the initial kinetic energy (RK4 at 30 steps per period of the stiff
/// side of the mode; the measured worst case is 1.3e-4, with friction whose regularised
/// slip law is the stiffest term), on Table 7, with a fast relaxation term (tau = 0.2 ms,
/// four times shorter than the step, integrated exactly) and with friction.
#[test]
fn energy_balance_holds() {
    let closure = RomClosure::default();
    for (v0, beta) in TABLE7.map(|c| (c.v0, c.beta)) {
        for ext in [
            None,
            Some(Extension::FastRelaxation { g: 0.3, tau: 2e-4 }),
            Some(Extension::InterfaceFriction { mu: 0.4 }),
        ] {
            let mut s = scenario(v0, beta);
            s.extensions.extend(ext);
            let m = summary(&s, &closure);
            assert!(
                m.energy_balance_error < 5e-4,
                "{v0} m/s {beta} deg {ext:?}: {}",
                m.energy_balance_error
            );
        }
    }
}

fn finer(c: &RomClosure) -> RomClosure {
    RomClosure {
        max_time_step: 0.5 * c.max_time_step,
        steps_per_period: 2.0 * c.steps_per_period,
        ..*c
    }
}

/// Halving the time step changes the metrics by less than 1e-3 (relative; 0.05 deg for the
/// exit angle) off the skip threshold, thirty times below the 3 % noise a fit sees: the
/// fixed-step RK4 with exact event location has no step-size artefacts at that level. At
/// extreme flattening (38.9 m/s, 30 deg: aspect ratio 13) the peak aspect ratio is resolved to
/// and the energy ratio 1e-2 only, the other metrics to 1e-3.
#[test]
fn metrics_converge_with_the_time_step() {
    let coarse = RomClosure::default();
    let fine = finer(&coarse);
    for (v0, beta) in [
        (20.7, 20.0),
        (28.2, 10.0),
        (24.0, 15.0),
        (12.7, 30.0),
        (16.2, 40.0),
        (38.9, 30.0),
    ] {
        let ar_tolerance = if v0 > 35.0 { 1e-2 } else { 1e-3 };
        let s = scenario(v0, beta);
        let (a, b) = (summary(&s, &coarse), summary(&s, &fine));
        assert_eq!(a.outcome, b.outcome);
        let rel = |x: f64, y: f64| ((x - y) / y).abs();
        assert!(
            rel(a.collision_time, b.collision_time) < 1e-3,
            "{v0}/{beta}: t_c {} vs {}",
            a.collision_time,
            b.collision_time
        );
        assert!(
            rel(a.deformation_time.unwrap(), b.deformation_time.unwrap()) < 1e-3,
            "{v0}/{beta}: t_d"
        );
        assert!(rel(a.exit_speed, b.exit_speed) < 1e-3, "{v0}/{beta}: exit speed");
        assert!((a.exit_angle - b.exit_angle).abs() < 0.05, "{v0}/{beta}: exit angle");
        assert!(
            rel(a.max_aspect_ratio, b.max_aspect_ratio) < ar_tolerance,
            "{v0}/{beta}: aspect ratio {} vs {}",
            a.max_aspect_ratio,
            b.max_aspect_ratio
        );
        assert!(
            rel(a.energy_ratio, b.energy_ratio) < ar_tolerance,
            "{v0}/{beta}: energy ratio"
        );
    }
}

/// A parameter scan: name, the extension at a value, and the range.
type Scan = (&'static str, fn(f64) -> Extension, f64, f64);

/// Smooth in the parameters: over a fine scan (81 values) of an extension parameter at a
/// sinking condition, no observable jumps: the largest change of the first difference is below
/// 0.35 of the largest first difference (a smooth curve gives O(1/80) times its relative
/// curvature, about 0.15 at a maximum; a jump of one step gives about 1), or below 1e-3 of the
/// observable itself, a thirtieth of the 3 % uncertainty a fit weighs it with: an observable
/// that barely moves over the scan (the sink's exit speed changes by 0.3 % under a 3 % speed
/// bias) shows integrator- and event-level wiggles of 1e-4 of its value, too small for a fit
/// to see.
#[test]
fn observables_are_smooth_in_extension_parameters() {
    let closure = RomClosure::default();
    let scans: [Scan; 4] = [
        ("g", |x| Extension::FastRelaxation { g: x, tau: 2e-3 }, 0.1, 0.4),
        ("alpha", |x| Extension::StrainStiffening { alpha: x }, 2.5, 6.0),
        ("mu", |x| Extension::InterfaceFriction { mu: x }, 0.0, 0.4),
        ("scale", |x| Extension::ImpactSpeedBias { scale: x }, 0.97, 1.03),
    ];
    let n = 81;
    for (name, make, lo, hi) in scans {
        let values: Vec<[f64; 5]> = (0..n)
            .map(|i| {
                let mut s = scenario(16.2, 40.0);
                s.extensions.push(make(lo + (hi - lo) * i as f64 / (n - 1) as f64));
                let m = summary(&s, &closure);
                assert_eq!(m.outcome, Outcome::Sink);
                [
                    m.collision_time,
                    m.deformation_time.unwrap(),
                    m.exit_speed,
                    m.exit_angle,
                    m.max_aspect_ratio,
                ]
            })
            .collect();
        for k in 0..5 {
            let d: Vec<f64> = values.windows(2).map(|w| w[1][k] - w[0][k]).collect();
            let dmax = d.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let d2 = d.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0_f64, f64::max);
            let size = values.iter().fold(0.0_f64, |m, v| m.max(v[k].abs()));
            assert!(
                d2 <= 0.35 * dmax + 1e-3 * size + 1e-12,
                "{name}: observable {k}: second difference {d2} vs {dmax}"
            );
        }
    }
}

/// `ricochet_solver::run::run` dispatches `model = "rom"` to the ROM and fills the report.
#[test]
fn run_dispatches_and_fills_the_report() {
    let mut s = scenario(20.7, 20.0);
    s.extensions.push(Extension::FastRelaxation { g: 0.2, tau: 1e-3 });
    let r = run(&s, &RunControl::default()).unwrap();
    assert_eq!(r.model, ModelKind::Rom);
    assert_eq!(r.scenario, s, "the scenario as given, extensions listed");
    assert_eq!(r.solver_version, SOLVER_VERSION);
    assert_eq!(r.sound_speed, s.water.sound_speed);
    assert_eq!(r.stop_reason, StopReason::Settled);
    // With the fast relaxation it is still at the surface 10 ms after contact and skips later.
    assert_eq!(r.summary.final_outcome, Some(Outcome::Skip));
    let t_obs = r.summary.first_contact_time.unwrap() + s.outputs.outcome_observation_delay;
    let t_read = r.summary.outcome_time.unwrap();
    assert!(
        t_read >= t_obs && t_read < t_obs + s.outputs.sample_interval,
        "outcome read at {t_read} s for t_obs {t_obs} s"
    );
    assert!(r.steps > 100 && r.wall_time > 0.0);
    assert_eq!(r.series.len(), r.series.aspect_ratio.len());
    assert!(r.summary.viscous_dissipation_check());
    assert_eq!(
        r.summary,
        Summary::evaluate(&r.series, 0.5 * s.sphere.mass() * 20.7 * 20.7).unwrap()
    );
    let times = &r.series.time;
    assert!(times.windows(2).all(|w| w[1] >= w[0]), "samples in time order");
}

trait DissipationCheck {
    fn viscous_dissipation_check(&self) -> bool;
}
impl DissipationCheck for Summary {
    fn viscous_dissipation_check(&self) -> bool {
        self.energy_to_water > 0.0 && self.kinetic_energy_retained < 1.0
    }
}

/// A set cancel flag stops the run with `Cancelled`.
#[test]
fn cancellation_is_cooperative() {
    let control = RunControl {
        cancel: Arc::new(AtomicBool::new(true)),
        progress: None,
    };
    let s = scenario(35.7, 40.0);
    match run(&s, &control) {
        Err(RunError::Cancelled { time }) => assert!(time > 0.0 && time < s.duration),
        other => panic!("expected cancellation, got {other:?}"),
    }
}

/// A rigid sphere has no deformation time and an aspect ratio of 1; `fluid_resolution`
/// changes nothing in the ROM.
#[test]
fn rigid_limit_and_fluid_resolution() {
    let closure = RomClosure::default();
    let mut s = scenario(28.2, 10.0);
    s.sphere.rigid = true;
    let m = summary(&s, &closure);
    assert_eq!(m.deformation_time, None);
    assert_eq!(m.max_aspect_ratio, 1.0);
    assert_eq!(m.energy_ratio, 0.0);
    let base = summary(&scenario(20.7, 30.0), &closure);
    let mut t = scenario(20.7, 30.0);
    t.extensions.push(Extension::FluidResolution { mesh_size: 0.003 });
    assert_eq!(summary(&t, &closure), base);
}

/// Runs are bit-identical in rayon pools of 1 and 2 threads.
#[test]
fn thread_count_does_not_change_results() {
    let cases: Vec<CalibrationCase> = TABLE7
        .iter()
        .map(|c| {
            let s = scenario(c.v0, c.beta);
            CalibrationCase {
                summary: summary(&s, &RomClosure::default()),
                scenario: s,
            }
        })
        .collect();
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let one = pool(1).install(|| simulate_cases(&cases, &RomClosure::default()).unwrap());
    let two = pool(2).install(|| simulate_cases(&cases, &RomClosure::default()).unwrap());
    assert_eq!(one, two);
    // The calibration runs each case over its target's window without stopping early
    // (`observation_window`), so the metrics equal the plain run's to rounding (the last
    // step ends at the target's final time, computed another way).
    for (c, s) in cases.iter().zip(&one) {
        let t = &c.summary;
        assert_eq!((t.outcome, t.final_outcome), (s.outcome, s.final_outcome));
        for (a, b) in [
            (t.collision_time, s.collision_time),
            (t.energy_ratio, s.energy_ratio),
            (t.exit_speed, s.exit_speed),
            (t.exit_angle, s.exit_angle),
            (t.max_aspect_ratio, s.max_aspect_ratio),
            (t.final_time, s.final_time),
        ] {
            assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-3), "{t:?}\n{s:?}");
        }
    }
}

/// Bad closure coefficients are rejected naming the field; a bad scenario too.
#[test]
fn invalid_inputs_are_named() {
    let closure = RomClosure {
        pressure_coefficient: -1.0,
        ..Default::default()
    };
    let err = run_with_closure(&scenario(20.0, 20.0), &closure, &RunControl::default()).unwrap_err();
    assert!(err.to_string().contains("rom.pressure_coefficient"), "{err}");
    let err = run_with_closure(&scenario(-3.0, 20.0), &RomClosure::default(), &RunControl::default()).unwrap_err();
    assert!(err.to_string().contains("impact.v0"), "{err}");
}

/// The grid step divides the sample interval, and the series holds every grid sample plus
/// the events; the simulation reports its step.
#[test]
fn step_divides_the_sample_interval() {
    let s = scenario(20.7, 20.0).effective();
    let sim = simulate(&s, &RomClosure::default(), &RunControl::default()).unwrap();
    let k = s.outputs.sample_interval / sim.time_step;
    assert!((k - k.round()).abs() < 1e-9 && k >= 1.0, "{k}");
    assert!(sim.time_step <= RomClosure::default().max_time_step);
}
