//! Results do not depend on the number of threads: the same run in rayon pools of 1 and 2
//! threads gives bit-identical fields and ledgers (docs/model/design.md section 4, "Speed").
//!
//! The seed's tank at 20 mm cells (40 x 12 x 5) with the seed's boundaries, physical sound
//! speed, hydrostatic water, a ball of water moving down at 5 m/s under the surface and a
//! point force pushing on the surface every step, so that the surface, the transport, the
//! coupling hook and every boundary kind do work.

use ricochet_solver::fluid::{Axis, Fluid, FluidConfig, FluidLedger};

fn run(threads: usize) -> (Fluid, FluidLedger) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut cfg = FluidConfig::seed_tank(0.02);
        // Small grid: force the pool so that the parallel passes are what is compared.
        cfg.parallel_min_cells = 0;
        let mut f = Fluid::new(cfg).unwrap();
        f.fill_box([-1.0, -1.0, -1.0], [2.0, 0.0, 2.0]);
        f.fill_hydrostatic().unwrap();
        f.set_velocity(Axis::Y, |p| {
            let d2 = (p[0] - 0.1f64).powi(2) + (p[1] + 0.04f64).powi(2) + p[2] * p[2];
            if d2 < 0.03f64.powi(2) { -5.0 } else { 0.0 }
        })
        .unwrap();
        for s in 0..150 {
            let x = 0.2 + 1e-3 * s as f64;
            f.add_point_force([x, 0.0, 0.01], [2.0, -30.0, 0.0]).unwrap();
            f.step(f.stable_dt()).unwrap();
        }
        let l = f.ledger();
        (f, l)
    })
}

/// Also the serial path (below `parallel_min_cells`) gives the same bits.
fn run_serial() -> Fluid {
    let mut cfg = FluidConfig::seed_tank(0.02);
    cfg.parallel_min_cells = usize::MAX;
    let mut f = Fluid::new(cfg).unwrap();
    f.fill_box([-1.0, -1.0, -1.0], [2.0, 0.0, 2.0]);
    f.fill_hydrostatic().unwrap();
    f.set_velocity(Axis::Y, |p| {
        let d2 = (p[0] - 0.1f64).powi(2) + (p[1] + 0.04f64).powi(2) + p[2] * p[2];
        if d2 < 0.03f64.powi(2) { -5.0 } else { 0.0 }
    })
    .unwrap();
    for s in 0..150 {
        let x = 0.2 + 1e-3 * s as f64;
        f.add_point_force([x, 0.0, 0.01], [2.0, -30.0, 0.0]).unwrap();
        f.step(f.stable_dt()).unwrap();
    }
    f
}

#[test]
fn one_and_two_threads_bit_identical() {
    let (a, la) = run(1);
    let (b, lb) = run(2);
    assert_eq!(a.mass(), b.mass(), "water mass differs");
    assert_eq!(a.water_fraction(), b.water_fraction(), "volume fraction differs");
    assert_eq!(a.pressure(), b.pressure(), "pressure differs");
    for axis in Axis::ALL {
        assert_eq!(a.velocity(axis), b.velocity(axis), "{axis:?} velocity differs");
    }
    assert_eq!(la, lb, "ledgers differ");
    let c = run_serial();
    assert_eq!(a.mass(), c.mass(), "serial path differs");
    assert_eq!(a.velocity(Axis::Y), c.velocity(Axis::Y), "serial path differs");
    assert_eq!(la, c.ledger(), "serial ledger differs");
    // The run did something: water moved and the force did work.
    assert!(la.kinetic_energy > 0.0 && la.external_work != 0.0);
    println!("ledger: {la:?}");
}
