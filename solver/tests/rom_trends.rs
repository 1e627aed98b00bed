//! Trends of the compliant sphere with the ratio of its shear modulus to the water's dynamic
//! pressure, G / (rho V0^2) (Belden et al. 2016, the Truscott lab's scaling).
use ricochet_solver::metrics::Outcome;
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};

fn scenario(v0: f64, beta: f64, modulus_factor: f64) -> Scenario {
    let mut s = Scenario::impact_at(ModelKind::Rom, v0, beta);
    s.sphere.shear_modulus *= modulus_factor;
    s
}

/// t_c / t_d falls as G / (rho V0^2) falls, down to the floor t_c / t_d ~ 2, and depends on
/// G and V0 through that ratio. Shallow impacts (10 deg, all skipping) on a grid of four
/// moduli (0.5 to 4 times the seed's) and six speeds (8 to 40 m/s), kept where
/// G / (rho V0^2) <= 0.5: above that the peak flattening is below 1 % and the shared
/// definition of t_d (the first aspect-ratio peak reaching half the largest) picks a ringing
/// peak of the mode rather than the flattening.
/// * On 0.1 <= G / (rho V0^2) <= 0.5: Spearman rank correlation between G / (rho V0^2) and
///   t_c / t_d above 0.95, and a growth from the lowest to the highest of at least 3/4 of a
///   square-root law's (the Truscott lab's scaling);
/// * below 0.1 the flattening peaks near mid-contact (t_c / t_d 2.1-2.3 with the CEL-calibrated
///   closure): the ratio stays at or above 1.9 there, a floor, not a further fall;
/// * impacts with the same G / (rho V0^2) (modulus and V0^2 both doubled or quadrupled)
///   have t_c / t_d within 15 % of each other: the collapse on the scaling variable.
#[test]
fn collision_over_deformation_time_scales_with_modulus_over_pressure() {
    let closure = RomClosure::default();
    let mut points = Vec::new();
    for factor in [0.5, 1.0, 2.0, 4.0] {
        for v0 in [8.0, 12.0, 16.0, 20.0, 28.0, 40.0] {
            let s = scenario(v0, 10.0, factor);
            let m = run_with_closure(&s, &closure, &RunControl::default()).unwrap().summary;
            assert_eq!(m.final_outcome, Some(Outcome::Skip), "G x{factor}, {v0} m/s");
            let pi = s.sphere.shear_modulus / (s.water.density * v0 * v0);
            let ratio = m.collision_time / m.deformation_time.unwrap();
            println!(
                "G/(rho V0^2) = {pi:.4}: t_c {:.2} ms, t_d {:.2} ms, t_c/t_d {ratio:.2}",
                m.collision_time * 1e3,
                m.deformation_time.unwrap() * 1e3
            );
            if pi <= 0.5 {
                points.push((pi, ratio, factor, v0));
            }
        }
    }
    let rank = |values: Vec<f64>| {
        let mut idx: Vec<usize> = (0..values.len()).collect();
        idx.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut r = vec![0.0; values.len()];
        for (k, &i) in idx.iter().enumerate() {
            r[i] = k as f64;
        }
        r
    };
    for &(pi, ratio, ..) in points.iter().filter(|p| p.0 < 0.1) {
        assert!(ratio >= 1.9, "G/(rho V0^2) {pi}: t_c/t_d {ratio} below the floor");
    }
    let trend: Vec<_> = points.iter().copied().filter(|p| p.0 >= 0.1).collect();
    let rx = rank(trend.iter().map(|p| p.0).collect());
    let ry = rank(trend.iter().map(|p| p.1).collect());
    let n = trend.len() as f64;
    let d2: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - b) * (a - b)).sum();
    let spearman = 1.0 - 6.0 * d2 / (n * (n * n - 1.0));
    assert!(spearman > 0.95, "Spearman {spearman}");
    let lo = trend.iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let hi = trend.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let sqrt_law = (hi.0 / lo.0).sqrt();
    assert!(
        hi.1 / lo.1 > 0.75 * sqrt_law,
        "t_c/t_d from {} to {} over G/(rho V0^2) {} to {} (square-root law: x{sqrt_law})",
        lo.1,
        hi.1,
        lo.0,
        hi.0
    );
    // Same G / (rho V0^2): (2G, 2^0.5 V) is not on the grid, but (4G, 2V) is.
    for &(pi, ratio, factor, v0) in &points {
        if let Some(&(_, other, ..)) = points.iter().find(|p| p.2 == 4.0 * factor && p.3 == 2.0 * v0) {
            assert!(
                (other / ratio - 1.0).abs() < 0.15,
                "G/(rho V0^2) {pi}: {ratio} vs {other}"
            );
        }
    }
}

/// The largest skipping angle (deg) at `v0` by bisection on [5, 60] deg to 0.05 deg. Skipping
/// is the end-of-run outcome (`final_outcome`): whether the sphere ricochets at all, as in
/// equation 1 (`rom_rigid.rs`); near the critical angle the skim lasts far longer than the
/// 10 ms after which the shared outcome is read.
fn critical_angle(closure: &RomClosure, v0: f64, factor: f64, rigid: bool) -> f64 {
    let skips = |beta: f64| {
        let mut s = scenario(v0, beta, factor);
        s.sphere.rigid = rigid;
        run_with_closure(&s, closure, &RunControl::default())
            .unwrap()
            .summary
            .final_outcome
            == Some(Outcome::Skip)
    };
    let (mut lo, mut hi) = (5.0, 60.0);
    assert!(skips(lo) && !skips(hi));
    while hi - lo > 0.05 {
        let mid = 0.5 * (lo + hi);
        if skips(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Softer spheres skip at steeper angles: at 28.2 m/s the critical angle falls strictly as
/// the modulus rises (0.75, 1, 2, 4, 16 times the seed's), no compliant sphere skips less
/// steeply than the rigid sphere of the same density (to the 0.05 deg of the bisection), and
/// the stiffest one approaches it (within 3 deg).
#[test]
fn softer_spheres_skip_at_steeper_angles() {
    let closure = RomClosure::default();
    let rigid = critical_angle(&closure, 28.2, 1.0, true);
    let mut previous = f64::INFINITY;
    let mut last = 0.0;
    for factor in [0.75, 1.0, 2.0, 4.0, 16.0] {
        let theta = critical_angle(&closure, 28.2, factor, false);
        println!("G x{factor}: critical angle {theta:.2} deg (rigid {rigid:.2} deg)");
        assert!(theta < previous, "G x{factor}: {theta} not below {previous}");
        assert!(theta > rigid - 0.05, "G x{factor}: {theta} below rigid {rigid}");
        previous = theta;
        last = theta;
    }
    assert!(last - rigid < 3.0, "stiffest {last} vs rigid {rigid}");
}
