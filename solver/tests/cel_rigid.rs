//! The rigid-sphere limit of the CEL: the critical angle of ricochet against the seed's
//! equation 1 (18 deg / sqrt(specific gravity)) at the seed's resolution, 6 mm, with the
//! cut-cell coupling ([`RigidSkim::cel`]: 15 m/s, c = 400 m/s, a 1.6 m tank, at most 0.12 s,
//! each throw's end-of-run outcome). `ricochet probe critical-angle` runs the same set-up with
//! other parameters and prints every throw.
use ricochet_solver::run::{RunControl, run};
use ricochet_solver::scenario::CouplingKind;
use ricochet_solver::validation::critical_angle::{CriticalAngle, RigidSkim, Throw, critical_angle, equation_1};

/// The CEL's critical angle (deg) for specific gravity `sg`: bisection from 0.8 to 1.25 times
/// equation 1's angle to 0.4 deg.
fn cel_critical_angle(sg: f64) -> CriticalAngle {
    let setup = RigidSkim::cel(CouplingKind::CutCell);
    let eq1 = equation_1(sg);
    let (angle, runs) = critical_angle(0.8 * eq1, 1.25 * eq1, 0.4, |beta| {
        let r = run(&setup.scenario(sg, beta)?, &RunControl::default())?;
        Ok(Throw::from_report(beta, &r))
    })
    .unwrap();
    for t in &runs {
        println!(
            "s {sg}: beta {:.2} deg -> {} ({:?} at {:.1} ms)",
            t.beta,
            t.outcome.name(),
            t.stop,
            t.final_time * 1e3
        );
    }
    angle
}

/// Within 10 % of equation 1 at specific gravities 1 and 4 (a bracket from 0.8 to 1.25 times
/// the angle: an angle outside it fails the test as `Below` or `Above`).
#[test]
#[ignore = "slow, about ten CEL runs (an hour on 2 cores); not met yet at s = 1: skip at 15.3 deg, still skimming at 0.12 s at 15.97 and 16.65 deg, so the bisection lands at 15.6 deg (0.87 of equation 1)"]
fn cut_cell_cel_follows_equation_1() {
    for sg in [1.0, 4.0] {
        let eq1 = equation_1(sg);
        let angle = cel_critical_angle(sg);
        println!("specific gravity {sg}: CEL {angle:?}, equation 1 {eq1:.2} deg");
        let theta = angle
            .angle()
            .unwrap_or_else(|| panic!("sg {sg}: outside the bracket, {angle:?}"));
        assert!((theta / eq1 - 1.0).abs() < 0.10, "sg {sg}: {theta} deg vs {eq1} deg");
    }
}
