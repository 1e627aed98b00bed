//! A rigid sphere driven vertically into still water at constant speed V: the slamming
//! coefficient C = F / (1/2 rho V^2 pi R^2) against the penetration h/R, compared with
//! Shiffman & Spencer (1945), `data/reference/sphere-slam-shiffman-spencer.csv`.
//!
//! Tolerances (data/reference/README.md): peak C = 1.06 +- 0.2, reached at 0.07 <= h/R <= 0.25
//! (the reference puts it at 0.10-0.20; one cell is 0.06 R here, so the window is widened by
//! half a cell on each side); C(0.5) = 0.55 +- 0.15.
//!
//! Resolution (CI, [`SlamSetup::default`]): R = 20 mm, cells of R/24 = 0.83 mm around it in
//! a half box 5R x 3.75R x 2.5R, V = 5 m/s, no gravity (the coefficient is for Froude ->
//! infinity), sound speed lowered to 20 V = 100 m/s (Mach 0.05). The sphere is rigid with a
//! specific gravity of 1e6, so the water cannot slow it (its speed stays constant to 1e-5).
//! The force is averaged over bins of 0.05 in h/R (the penalty force carries cell-crossing
//! noise of a few percent). Other resolutions, couplings and boxes: `ricochet probe slam`.
use ricochet_solver::validation::interpolate;
use ricochet_solver::validation::reference::shiffman_spencer_slam;
use ricochet_solver::validation::slam::{SlamSetup, binned, figures, run};

#[test]
fn rigid_sphere_slamming_coefficient_matches_shiffman_spencer() {
    let setup = SlamSetup::default();
    let table = shiffman_spencer_slam();
    let entry = run(&setup, |_, _| {}).unwrap();
    let v = setup.speed;
    assert!(
        (entry.final_velocity + v).abs() < 1e-5 * v,
        "the sphere was slowed: {}",
        entry.final_velocity
    );
    let curve = binned(&entry.samples, 0.05);
    for (x, c) in &curve {
        eprintln!("h/R {x:.3}  C {c:.3}  reference {:.3}", interpolate(&table, *x));
    }
    let f = figures(&curve);
    eprintln!("peak C {:.3} at h/R {:.3}", f.peak, f.peak_depth);
    assert!((f.peak - 1.06).abs() <= 0.2, "peak C {} vs 1.06 +- 0.2", f.peak);
    assert!(
        (0.07..=0.25).contains(&f.peak_depth),
        "peak at h/R {}, expected 0.10-0.20",
        f.peak_depth
    );
    let c_half = f.at_half_radius;
    assert!((c_half - 0.55).abs() <= 0.15, "C(0.5) = {c_half} vs 0.55 +- 0.15");
}
