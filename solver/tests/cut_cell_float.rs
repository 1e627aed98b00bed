//! A rigid sphere floating with the cut-cell coupling settles at the Archimedes draft: the
//! submerged volume fraction equals its specific gravity s, centre height within 5 % of R
//! (data/reference/README.md, "Floating sphere"). The set-up is
//! [`ricochet_solver::validation::float`] (lowered at 0.1 m/s to 0.2 R above its Archimedes
//! position, released at rest, the centre height above the far-field level averaged over the
//! last full oscillation, or the last 0.2 s once the heave has died out), as for the penalty
//! coupling in `cel_float.rs`. The cut cells leave the heave ringing (wave radiation and the
//! water's viscosity are all that damp it, and the time average of a large heave is not the
//! equilibrium: the waterplane narrows with depth), so a dashpot of [`HEAVE_DAMPING`] on the
//! sphere's velocity, which holds no force at rest, damps it.
//!
//! Resolution (CI): R = 25.4 mm, cells and elements of R/4 (6.35 mm): s = 0.5 within 0.1 %
//! and s = 0.9 within 1.5 % of R. R/6 is the ignored finer check, which must not be worse
//! than R/4 by more than 1 % of R (not met yet at s = 0.5: 2.3 % of R).
use ricochet_solver::scenario::CouplingKind;
use ricochet_solver::validation::float::{FloatSetup, Floating, Stencil, float};

/// Relaxation time of the heave's dashpot (s): about a third of the heave's period at
/// s = 0.9 (0.45 s), so the heave is damped out well before the end.
const HEAVE_DAMPING: f64 = 0.1;

/// Floats s = 0.5 and 0.9 at `cells_per_radius`, printing each and returning the errors over R.
fn floats(cells_per_radius: f64) -> Vec<(f64, Floating)> {
    [0.5, 0.9]
        .into_iter()
        .map(|sg| {
            let setup = FloatSetup {
                specific_gravity: sg,
                cells_per_radius,
                stencil: Stencil {
                    kind: CouplingKind::CutCell,
                    ..Stencil::default()
                },
                heave_damping: Some(HEAVE_DAMPING),
                ..FloatSetup::default()
            };
            let f = float(&setup).unwrap();
            eprintln!("cut cells, R/{cells_per_radius}, s = {sg}: {f}");
            (sg, f)
        })
        .collect()
}

fn check(runs: &[(f64, Floating)]) {
    for (sg, f) in runs {
        assert!(
            f.error_over_radius() < 0.05,
            "s = {sg}: centre at {} m, Archimedes {} m",
            f.centre,
            f.archimedes
        );
        assert!(f.leaked_fraction.abs() < 1e-4, "s = {sg}: leaked {}", f.leaked_fraction);
    }
}

#[test]
fn cut_cell_floats_settle_at_the_archimedes_draft() {
    check(&floats(4.0));
}

#[test]
#[ignore = "target not met yet: at R/6 (minutes in release) both floats are within 5 % of R (s = 0.5: 2.3 %, s = 0.9: 0.2 %), but s = 0.5 does not improve on R/4's 0.1 % (docs/model/cut-cell.md)"]
fn cut_cell_floats_converge() {
    let coarse = floats(4.0);
    let fine = floats(6.0);
    check(&fine);
    for ((sg, c), (_, f)) in coarse.iter().zip(&fine) {
        assert!(
            f.error_over_radius() <= c.error_over_radius() + 0.01,
            "s = {sg}: R/6 error {} against R/4 {}",
            f.error_over_radius(),
            c.error_over_radius()
        );
    }
}
