//! Rigid spheres: the critical angle of ricochet (the seed's equation 1).
use ricochet_solver::metrics::Outcome;
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::validation;
use ricochet_solver::validation::critical_angle::{RigidSkim, Throw, equation_1};
use ricochet_solver::validation::table7::TABLE7;

/// The largest angle (deg) that still skips at the end of the run (equation 1 is about
/// whether the sphere ricochets at all), by bisection between 1 and 45 deg to 0.05 deg on
/// [`RigidSkim::rom`]: 40 m/s in a 20 m tank for 1 s, so that slow, long skims end in a
/// settled outcome rather than at the seed tank's end.
pub fn critical_angle(closure: &RomClosure, sg: f64) -> f64 {
    let setup = RigidSkim::rom();
    let (angle, runs) = validation::critical_angle::critical_angle(1.0, 45.0, 0.05, |beta| {
        let r = run_with_closure(&setup.scenario(sg, beta)?, closure, &RunControl::default())?;
        Ok(Throw::from_report(beta, &r))
    })
    .unwrap();
    angle
        .angle()
        .unwrap_or_else(|| panic!("sg {sg}: {angle:?} after {runs:?}"))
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
        let eq1 = equation_1(sg);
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
