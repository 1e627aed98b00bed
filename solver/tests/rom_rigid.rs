//! Rigid spheres: the critical angle of ricochet (the seed's equation 1).
use ricochet_solver::metrics::Outcome;
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::validation::table7::TABLE7;

/// A rigid sphere of specific gravity `sg` at 40 m/s and angle `beta` (deg). The tank is
/// lengthened to 20 m and the run to 1 s so that slow, long skims end in a settled outcome
/// rather than at the seed tank's end: equation 1 is a statement about the ricochet itself.
fn rigid(sg: f64, beta: f64) -> Scenario {
    let mut s = Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    };
    s.sphere.rigid = true;
    s.sphere.density = 1000.0 * sg;
    s.impact.v0 = 40.0;
    s.impact.beta = beta;
    s.tank.length = 20.0;
    s.duration = 1.0;
    s
}

/// Whether the sphere ricochets at all: the end-of-run outcome (`final_outcome`), not the
/// snapshot 10 ms after contact. Near the critical angle a rigid sphere skims for far longer
/// than 10 ms before it leaves, and equation 1 is about whether it leaves.
fn skips(closure: &RomClosure, sg: f64, beta: f64) -> bool {
    let r = run_with_closure(&rigid(sg, beta), closure, &RunControl::default()).unwrap();
    r.summary.final_outcome == Some(Outcome::Skip)
}

/// The largest angle (deg) that still skips, by bisection between 1 and 45 deg to 0.05 deg.
pub fn critical_angle(closure: &RomClosure, sg: f64) -> f64 {
    let (mut lo, mut hi) = (1.0, 45.0);
    assert!(skips(closure, sg, lo) && !skips(closure, sg, hi));
    while hi - lo > 0.05 {
        let mid = 0.5 * (lo + hi);
        if skips(closure, sg, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Equation 1 of the seed (Birkhoff et al. 1944; Johnson and Reid 1975): rigid spheres skip
/// below theta_c = 18 deg / sqrt(specific gravity). The brief's tolerance: 10 % for specific
/// gravity 1 to 8 at high speed (40 m/s: Froude number V^2 / (g R) = 6400, gravity
/// negligible, as the equation assumes).
#[test]
fn critical_angle_follows_equation_1() {
    let closure = RomClosure::default();
    for sg in [1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0] {
        let theta = critical_angle(&closure, sg);
        let eq1 = 18.0 / f64::sqrt(sg);
        println!("specific gravity {sg}: critical angle {theta:.2} deg, equation 1 {eq1:.2} deg");
        assert!((theta / eq1 - 1.0).abs() < 0.10, "sg {sg}: {theta} vs {eq1}");
    }
}

/// The seed's reference check: a rigid sphere of specific gravity 1.05 (equation 1: 17.6 deg)
/// does not skip at 20, 30 or 40 deg at any Table 7 speed, neither 10 ms after contact nor at
/// the end.
#[test]
fn rigid_seed_sphere_does_not_skip_at_table_7() {
    let closure = RomClosure::default();
    for (v0, beta) in TABLE7.map(|c| (c.v0, c.beta)) {
        let mut s = Scenario {
            model: ModelKind::Rom,
            ..Default::default()
        };
        s.sphere.rigid = true;
        s.impact.v0 = v0;
        s.impact.beta = beta;
        let r = run_with_closure(&s, &closure, &RunControl::default()).unwrap();
        for o in [r.summary.outcome, r.summary.final_outcome.unwrap()] {
            assert_ne!(o, Outcome::Skip, "rigid sphere skipped at {v0} m/s, {beta} deg");
        }
    }
}
