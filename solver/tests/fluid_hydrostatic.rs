//! Hydrostatic tank: the water at rest stays at rest, with `p = rho g depth` and the bottom
//! carrying the weight (reference: `data/reference/README.md`, "Hydrostatic tank":
//! pressure within 1 %, spurious speed below 1 mm/s after 0.2 s, bottom force = weight).

use ricochet_solver::fluid::{Axis, Boundaries, BoundaryKind, Fluid, FluidConfig, SoundSpeed};

const G: f64 = 9.81;

/// A 0.10 m x 0.20 m x 0.02 m tank, 10 mm cells, water 0.155 m deep up to y = 0, which lies
/// in the middle of a cell row (so the surface cells are half full).
fn tank(boundaries: Boundaries, sound: SoundSpeed) -> Fluid {
    let mut cfg = FluidConfig::new([0.0, -0.155, 0.0], 0.01, [10, 20, 2]);
    cfg.boundaries = boundaries;
    cfg.water.sound_speed = sound;
    let mut f = Fluid::new(cfg).unwrap();
    f.fill_box([0.0, -1.0, 0.0], [0.1, 0.0, 0.02]);
    f.fill_hydrostatic().unwrap();
    f
}

/// Largest speed on any face next to a cell holding water (m/s).
fn max_water_speed(f: &Fluid) -> f64 {
    let g = *f.grid();
    let mut worst = 0.0f64;
    for k in 0..g.nz() {
        for j in 0..g.ny() {
            for i in 0..g.nx() {
                if f.mass()[g.cell_index(i, j, k)] <= 0.0 {
                    continue;
                }
                for (a, axis) in Axis::ALL.iter().enumerate() {
                    let mut c = [i, j, k];
                    for _ in 0..2 {
                        let v = f.velocity(*axis)[g.face_index(*axis, c[0], c[1], c[2])];
                        worst = worst.max(v.abs());
                        c[a] += 1;
                    }
                }
            }
        }
    }
    worst
}

fn check(boundaries: Boundaries, sound: SoundSpeed, label: &str) {
    let mut f = tank(boundaries, sound);
    let mass0 = f.ledger().water_mass;
    while f.time() < 0.2 {
        let dt = f.stable_dt().min(0.2 - f.time() + 1e-12);
        f.step(dt).unwrap();
    }
    let g = *f.grid();
    // Pressure against rho0 g depth, depth to the surface y = 0, in every full cell.
    let mut worst_p = 0.0f64;
    for k in 0..g.nz() {
        for j in 0..g.ny() {
            for i in 0..g.nx() {
                let c = g.cell_centre(i, j, k);
                if c[1] > -0.006 {
                    continue;
                }
                let p = f.pressure()[g.cell_index(i, j, k)];
                let exact = 1000.0 * G * (-c[1]);
                worst_p = worst_p.max((p - exact).abs() / exact);
            }
        }
    }
    let speed = max_water_speed(&f);
    let led = f.ledger();
    let weight = led.water_mass * G;
    let bottom = f.wall_force(Axis::Y, false);
    println!(
        "{label}: worst pressure error {worst_p:.2e}, max speed {speed:.2e} m/s, bottom {bottom:.6} N vs weight {weight:.6} N, mass drift {:.2e}",
        (led.water_mass - mass0) / mass0
    );
    assert!(worst_p < 0.01, "{label}: pressure off by {worst_p}");
    assert!(speed < 1e-3, "{label}: spurious speed {speed} m/s");
    assert!(
        (bottom - weight).abs() < 1e-3 * weight,
        "{label}: bottom {bottom} N, weight {weight} N"
    );
}

/// The seed's boundaries (non-reflecting sides and bottom, open top, symmetry), physical
/// sound speed. Tolerances: the reference's 1 % on pressure and 1 mm/s on speed; the bottom
/// force equals the weight to 0.1 %.
#[test]
fn hydrostatic_tank_seed_boundaries_physical_c() {
    check(Boundaries::seed_tank(), SoundSpeed::Physical, "seed, c0");
}

/// Closed slip walls with a lowered sound speed (c = 20 m/s; the test is not about sound).
/// The water is compressed by up to 0.4 % at the bottom, inside the 1 % pressure tolerance.
#[test]
fn hydrostatic_tank_closed_lowered_c() {
    let mut b = Boundaries::closed();
    b.y[1] = BoundaryKind::Open;
    check(
        b,
        SoundSpeed::Lowered {
            c: 20.0,
            max_flow_speed: 1.0,
        },
        "closed, c = 20",
    );
}
