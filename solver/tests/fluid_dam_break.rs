//! Collapse of a water column (dam break), n^2 = 2, against Martin & Moyce (1952):
//! `data/reference/martin-moyce-1952-surge-front.csv` (surge front Z = x/a against
//! T = t sqrt(2g/a)) and `martin-moyce-1952-column-height.csv` (residual height at the wall
//! H = h/(2a) against tau = t sqrt(g/a)). The set-up is
//! [`ricochet_solver::validation::dam_break`]: a = 57.15 mm, a closed tank 8a x 2.4a, one
//! cell across z, no-slip floor and back wall, c = 40 m/s, run to tau = 4.2.
//!
//! Tolerances (data/reference/README.md): H within 0.05; Z within 0.15 for 1 <= T <= 3.3,
//! compared after the gate-release time shift dT = 0.175 added to the simulated T. The shift
//! is a literature value used by published VOF validations of this case (Lethe's
//! `dam-break-2d` example, `time_correction = 0.175`; interFoam validations) for the
//! experiment's gate, which took a finite time to open where the model releases the column at
//! once; it is NOT fitted here. The unshifted lead of the front is printed beside it
//! (0.29 at a/20: docs/validation/dam-break.md explains it). The front's late speed must be
//! within 15 % of the data's (a figure no time shift changes) and below the frictionless
//! shallow-water bound dZ/dT = 2; water mass is conserved to 1e-9.
//!
//! Other grids, wall conditions, sound speeds and releases: `ricochet probe dam-break`.
use ricochet_solver::validation::dam_break::{Comparison, DamBreakSetup, GATE_RELEASE_SHIFT, compare, run};

fn print(label: &str, c: &Comparison) {
    for p in &c.height {
        println!(
            "{label} tau {:.2}: H exp {:.2}, sim {:.3}",
            p.tau, p.measured, p.simulated
        );
    }
    for p in &c.front {
        println!(
            "{label} T {:.2}: Z exp {:.2}, sim at T - {GATE_RELEASE_SHIFT} {:.3}, unshifted {:.3}",
            p.big_t, p.measured, p.shifted, p.simulated
        );
    }
    println!(
        "{label}: worst |dH| {:.3}; worst |dZ| after dT = {GATE_RELEASE_SHIFT}: {:.3}; unshifted lead {:.3} \
         (shortfall {:.3}); dZ/dT over 2..3.3 {:.3} (data {:.3}); mass drift {:.1e}",
        c.worst_h, c.worst_shifted, c.lead, c.shortfall, c.slope_sim, c.slope_exp, c.mass_drift
    );
}

fn check(setup: &DamBreakSetup, label: &str) -> Comparison {
    let c = compare(&run(setup).unwrap());
    print(label, &c);
    assert!(c.worst_h <= 0.05, "{label}: column height off by {}", c.worst_h);
    assert!(
        c.worst_shifted <= 0.15,
        "{label}: surge front off by {} after the gate-release shift",
        c.worst_shifted
    );
    let speed_error = (c.slope_sim / c.slope_exp - 1.0).abs();
    assert!(
        speed_error <= 0.15,
        "{label}: front speed {} against {} in the data",
        c.slope_sim,
        c.slope_exp
    );
    assert!(
        c.slope_sim < 2.0,
        "{label}: front faster than the shallow-water bound: {}",
        c.slope_sim
    );
    assert!(c.mass_drift < 1e-9, "{label}: mass drift {}", c.mass_drift);
    c
}

/// CI resolution, a/20 (160 x 48 x 1 cells), run to tau = 4.2 (about 6000 steps).
#[test]
fn dam_break_martin_moyce() {
    check(&DamBreakSetup::default(), "a/20");
}

/// Finer, a/40 (320 x 96 x 1 cells):
/// `cargo test --release -p ricochet-solver --test fluid_dam_break -- --ignored fine`.
#[test]
#[ignore]
fn dam_break_martin_moyce_fine() {
    check(
        &DamBreakSetup {
            cells_per_a: 40,
            ..DamBreakSetup::default()
        },
        "a/40",
    );
}

/// Robustness of the front at a/20 to perturbations that should not matter (step fraction
/// 0.7-0.8, lowered sound speed 39-60 m/s): the unshifted lead may move by at most 0.02.
/// `cargo test --release -p ricochet-solver --test fluid_dam_break -- --ignored sensitivity`.
#[test]
#[ignore]
fn dam_break_sensitivity() {
    let mut leads = Vec::new();
    for (c, cfl) in [
        (40.0, 0.8),
        (40.0, 0.79),
        (40.0, 0.78),
        (40.0, 0.7),
        (41.0, 0.8),
        (39.0, 0.8),
        (60.0, 0.8),
    ] {
        let setup = DamBreakSetup {
            sound_speed: c,
            cfl,
            ..DamBreakSetup::default()
        };
        let cmp = compare(&run(&setup).unwrap());
        println!(
            "a/20 c {c} cfl {cfl}: unshifted lead {:.3}, worst |dH| {:.3}",
            cmp.lead, cmp.worst_h
        );
        leads.push(cmp.lead);
    }
    let lo = leads.iter().copied().fold(f64::MAX, f64::min);
    let hi = leads.iter().copied().fold(f64::MIN, f64::max);
    assert!(hi - lo <= 0.02, "front lead not robust: {lo}..{hi}");
}
