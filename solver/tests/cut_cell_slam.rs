//! A rigid sphere driven vertically into still water at constant speed V with the cut-cell
//! coupling: the slamming coefficient C = F / (1/2 rho V^2 pi R^2) against the penetration
//! h/R, compared with `data/reference/sphere-slam-shiffman-spencer.csv` (Shiffman & Spencer
//! 1945).
//!
//! Tolerances (the reference's): peak C = 1.06 +- 0.2, reached at 0.07 <= h/R <= 0.3 (the
//! reference puts it at 0.10-0.20, widened by half a coarse cell on each side);
//! C(0.5) = 0.55 +- 0.15 from R/12 on (at R/6 it is reported, one cell off); and the
//! peak's error does not grow with resolution. All three are asserted in CI at R/6 and R/12.
//! The force is averaged over bins of one cell (at least 0.05 in h/R).
//!
//! R = 20 mm, cells of R/6 and R/12 (CI; R/24 is the ignored full-resolution check) in a half
//! box 5R x 3.75R x 2.5R, V = 5 m/s, no gravity (the coefficient is for Froude -> infinity),
//! sound speed 20 V = 100 m/s (Mach 0.05). The sphere is rigid with a specific gravity of
//! 1e6, so the water cannot slow it.
use ricochet_solver::scenario::CouplingKind;
use ricochet_solver::validation::interpolate;
use ricochet_solver::validation::reference::shiffman_spencer_slam;
use ricochet_solver::validation::slam::{SlamSetup, binned, run};

/// (h/R, C) samples of one constant-speed entry with cells of R / `cells_per_radius`; checks
/// on the way that the water's mass is exact and that the water's obstruction impulse is
/// minus the sphere's (in x and y).
fn slam(cells_per_radius: usize) -> Vec<(f64, f64)> {
    let setup = SlamSetup {
        cells_per_radius,
        coupling: CouplingKind::CutCell,
        ..SlamSetup::default()
    };
    let mut m0 = None;
    let mut books = (0.0, [0.0; 3], [0.0; 3], 0u64);
    let entry = run(&setup, |sim, _| {
        let l = sim.water().ledger();
        let closed = l.water_mass + l.boundary_mass_out - l.boundary_mass_in + l.mass_flushed;
        let m0 = *m0.get_or_insert(closed);
        let cut = sim.cut_cell().unwrap().ledger();
        let wi = sim.water().obstruction_impulse();
        // The sphere books its impulse one step late (the force of the step just taken).
        let late: [f64; 3] = std::array::from_fn(|a| {
            cut.impulse_on_solid[a] + cut.force_on_solid[a] * (sim.time() / sim.steps() as f64)
        });
        books = ((closed - m0) / m0, wi, late, sim.steps());
    })
    .unwrap();
    let v = setup.speed;
    assert!(
        (entry.final_velocity + v).abs() < 1e-5 * v,
        "the sphere was slowed: {}",
        entry.final_velocity
    );
    let (dm, water, sphere, steps) = books;
    eprintln!(
        "R/{cells_per_radius}: water mass change {dm:.1e} over {steps} steps; impulse water {water:?} sphere {sphere:?} N s"
    );
    // Exact up to round-off: at most 1e-14 of the mass per step (measured 3e-16 at R/6,
    // 1.2e-15 at R/12 and 5e-15 at R/24 per step: the finer the grid, the more cut cells'
    // sums lose their ulps each step).
    assert!(
        dm.abs() < 1e-14 * steps as f64,
        "water mass off by {dm:.2e} over {steps} steps"
    );
    // x and y only: along z the symmetry plane z = 0 takes the water's push on the half
    // sphere's flat side (the mirror half's), which the half model's water does not carry.
    let scale = sphere[1].abs();
    for a in 0..2 {
        assert!(
            (water[a] + sphere[a]).abs() < 0.02 * scale,
            "impulse {a}: water {} sphere {}",
            water[a],
            sphere[a]
        );
    }
    entry.samples
}

/// (peak C, its h/R, C(0.5)) of an entry at R / `cpr`, printed against the reference.
fn check(cpr: usize) -> (f64, f64, f64) {
    let table = shiffman_spencer_slam();
    // Bins of one cell (at least 0.05 in h/R): the coarse grids' force steps as the surface
    // crosses cells.
    let curve = binned(&slam(cpr), (1.0 / cpr as f64).max(0.05));
    for (x, c) in &curve {
        eprintln!(
            "R/{cpr}: h/R {x:.3}  C {c:.3}  reference {:.3}",
            interpolate(&table, *x)
        );
    }
    let (x_peak, c_peak) = curve
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let c_half = interpolate(&curve, 0.5);
    eprintln!("R/{cpr}: peak C {c_peak:.3} at h/R {x_peak:.3}, C(0.5) {c_half:.3}");
    (c_peak, x_peak, c_half)
}

/// The peak: 1.06 +- 0.2, at 0.07 <= h/R <= 0.3.
fn assert_peak(cpr: usize, (c_peak, x_peak, _): (f64, f64, f64)) {
    assert!((c_peak - 1.06).abs() <= 0.2, "R/{cpr}: peak C {c_peak} vs 1.06 +- 0.2");
    assert!(
        (0.07..=0.3).contains(&x_peak),
        "R/{cpr}: peak at h/R {x_peak}, expected 0.10-0.20"
    );
}

/// The tail (from R/12 on): C(0.5) = 0.55 +- 0.15.
fn assert_tail(cpr: usize, (_, _, c_half): (f64, f64, f64)) {
    assert!(
        (c_half - 0.55).abs() <= 0.15,
        "R/{cpr}: C(0.5) = {c_half} vs 0.55 +- 0.15"
    );
}

#[test]
fn cut_cell_slamming_matches_shiffman_spencer_and_converges() {
    let coarse = check(6);
    let fine = check(12);
    assert_peak(6, coarse);
    assert_peak(12, fine);
    assert_tail(12, fine);
    assert!(
        (fine.0 - 1.06).abs() <= (coarse.0 - 1.06).abs() + 0.05,
        "the peak moves away from the reference with resolution: {} -> {}",
        coarse.0,
        fine.0
    );
}

#[test]
#[ignore = "full resolution (R/24): about two minutes"]
fn cut_cell_slamming_matches_shiffman_spencer_at_r24() {
    let fine = check(24);
    assert_peak(24, fine);
    assert_tail(24, fine);
}
