//! The model extensions in the ROM (docs/model/design.md section 7): each must change the observables
//! measurably and in its own way, so that the diagnosis can tell them apart.
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::{RunControl, RunReport};
use ricochet_solver::scenario::{Extension, ModelKind, Scenario};

/// The Table 7 conditions off the diagonal (the diagonal sits on the skip threshold, where
/// any change flips the outcome; these test the continuous response).
const CONDITIONS: [(f64, f64); 6] = [
    (20.7, 20.0),
    (28.2, 20.0),
    (12.7, 30.0),
    (38.9, 30.0),
    (14.28, 40.0),
    (16.2, 40.0),
];

/// One extension of each kind, at a moderate value of its parameter.
fn extensions() -> [Extension; 5] {
    [
        Extension::FastRelaxation { g: 0.3, tau: 2e-3 },
        Extension::StrainStiffening { alpha: 6.0 },
        Extension::InterfaceFriction { mu: 0.3 },
        Extension::Compressibility { poisson_ratio: 0.35 },
        Extension::ImpactSpeedBias { scale: 1.05 },
    ]
}

const NAMES: [&str; 5] = ["t_c", "t_d", "exit speed", "exit angle", "max AR"];

fn run(v0: f64, beta: f64, ext: Option<Extension>) -> RunReport {
    let mut s = Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    };
    s.impact.v0 = v0;
    s.impact.beta = beta;
    s.extensions.extend(ext);
    run_with_closure(&s, &RomClosure::default(), &RunControl::default()).unwrap()
}

fn observables(r: &RunReport) -> [f64; 5] {
    let m = &r.summary;
    [
        m.collision_time,
        m.deformation_time.unwrap(),
        m.exit_speed,
        m.exit_angle,
        m.max_aspect_ratio,
    ]
}

/// Relative changes of the five observables at every condition, condition-major.
fn signature(ext: Extension) -> Vec<f64> {
    let mut out = Vec::new();
    for (v0, beta) in CONDITIONS {
        let (a, b) = (
            observables(&run(v0, beta, None)),
            observables(&run(v0, beta, Some(ext))),
        );
        out.extend((0..5).map(|k| (b[k] - a[k]) / a[k].abs()));
    }
    out
}

/// Each extension changes at least one observable by more than the 3 % measurement noise
/// (the seed's camera uncertainty, section 6) at two or more of the six conditions, and the
/// five extensions change them in different ways: the cosine between any two signatures
/// (relative changes of all observables at all conditions) is below 0.9.
#[test]
fn extensions_have_measurable_distinct_effects() {
    let signatures: Vec<(Extension, Vec<f64>)> = extensions().into_iter().map(|e| (e, signature(e))).collect();
    for (e, s) in &signatures {
        println!("{}:", e.name());
        let mut measurable = 0;
        for (c, (v0, beta)) in CONDITIONS.iter().enumerate() {
            let row = &s[5 * c..5 * c + 5];
            let text: Vec<String> = row
                .iter()
                .zip(NAMES)
                .map(|(d, n)| format!("{n} {:+.1} %", 100.0 * d))
                .collect();
            println!("  {v0} m/s, {beta} deg: {}", text.join(", "));
            if row.iter().any(|d| d.abs() > 0.03) {
                measurable += 1;
            }
        }
        assert!(measurable >= 2, "{}: measurable at {measurable} conditions", e.name());
    }
    for i in 0..signatures.len() {
        for j in i + 1..signatures.len() {
            let (a, b) = (&signatures[i].1, &signatures[j].1);
            let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            let cos = dot / (a.iter().map(|x| x * x).sum::<f64>().sqrt() * b.iter().map(|x| x * x).sum::<f64>().sqrt());
            println!("cos({}, {}) = {cos:.3}", signatures[i].0.name(), signatures[j].0.name());
            assert!(
                cos.abs() < 0.9,
                "{} and {} look alike: {cos}",
                signatures[i].0.name(),
                signatures[j].0.name()
            );
        }
    }
}

/// `impact_speed_bias` is exactly an impact at the true speed V0 / scale.
#[test]
fn speed_bias_is_an_impact_at_the_true_speed() {
    let biased = run(20.7, 20.0, Some(Extension::ImpactSpeedBias { scale: 1.04 }));
    let truth = run(20.7 / 1.04, 20.0, None);
    assert_eq!(biased.summary, truth.summary);
}

/// Interface friction slows the sphere and spins it towards rolling (negative spin about z
/// for motion along +x), more with a larger coefficient; frictionless impacts do not spin.
#[test]
fn friction_slows_and_spins() {
    let spin = |r: &RunReport| *r.series.spin.last().unwrap();
    let base = run(28.2, 20.0, None);
    assert_eq!(spin(&base), 0.0);
    let mut last_speed = base.summary.exit_speed;
    let mut last_spin = 0.0;
    for mu in [0.1, 0.2, 0.4] {
        let r = run(28.2, 20.0, Some(Extension::InterfaceFriction { mu }));
        assert!(
            r.summary.exit_speed < last_speed,
            "mu {mu}: exit speed {}",
            r.summary.exit_speed
        );
        assert!(spin(&r) < last_spin, "mu {mu}: spin {}", spin(&r));
        last_speed = r.summary.exit_speed;
        last_spin = spin(&r);
    }
}

/// A fast relaxation term dissipates energy during the impact (more than 1 % of the initial
/// kinetic energy at g = 0.3, tau = 2 ms, near the n = 2 period), while the seed's Prony
/// series (every tau >= 0.66 s) dissipates less than 0.1 %.
#[test]
fn fast_relaxation_dissipates() {
    let dissipated = |r: &RunReport| *r.series.viscous_dissipation.last().unwrap() / r.series.kinetic[0];
    let seed = run(28.2, 20.0, None);
    let fast = run(28.2, 20.0, Some(Extension::FastRelaxation { g: 0.3, tau: 2e-3 }));
    println!(
        "dissipated: seed {:.2e}, fast {:.2e}",
        dissipated(&seed),
        dissipated(&fast)
    );
    assert!(dissipated(&seed) < 1e-3);
    assert!(dissipated(&fast) > 1e-2);
}
