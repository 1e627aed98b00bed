//! Speed of the water update at the seed's tank and 6 mm cells (133 x 42 x 17 cells):
//! prints nanoseconds per cell-step for 1 and 2 rayon threads.
//!
//! Run: `cargo bench -p ricochet-solver --bench fluid` (optional arguments: steps per run,
//! repetitions, cell size in m, sides: `seed` (default), or `closed`, `noslip`, `mixed` to
//! check that an optimisation leaves the results of the other side kinds unchanged). Each thread count runs `repetitions` times, alternating, and the best time
//! is reported (the machine is shared: the best run is the least disturbed one).
//! The tank holds 0.15 m of water at rest (hydrostatic) with 0.10 m of void above, and a
//! ball of water 25.4 mm in radius just under the surface at x = 0.10 m moves down at 5 m/s,
//! so that the surface, the transport and the boundaries all do work. Physical sound speed.

use std::time::Instant;

use ricochet_solver::fluid::{Axis, Boundaries, BoundaryKind as K, Fluid, FluidConfig};

/// The side kinds named by the fourth argument.
fn sides(name: &str) -> Boundaries {
    let all = |k| Boundaries {
        x: [k; 2],
        y: [k; 2],
        z: [k; 2],
    };
    match name {
        "closed" => Boundaries::closed(),
        "noslip" => all(K::NoSlipWall),
        "mixed" => Boundaries {
            x: [K::NoSlipWall, K::Open],
            y: [K::SlipWall, K::Open],
            z: [K::FreeInflowOutflow, K::NoInflowOutflow],
        },
        _ => Boundaries::seed_tank(),
    }
}

fn tank(h: f64, b: Boundaries) -> Fluid {
    let mut cfg = FluidConfig::seed_tank(h);
    cfg.boundaries = b;
    let mut f = Fluid::new(cfg).unwrap();
    f.fill_box([-1.0, -1.0, -1.0], [2.0, 0.0, 2.0]);
    f.fill_hydrostatic().unwrap();
    let (c, r) = ([0.10, -0.03, 0.0], 0.0254);
    f.set_velocity(Axis::Y, |p| {
        let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
        if d2 < r * r { -5.0 } else { 0.0 }
    })
    .unwrap();
    f
}

/// CPU time of this process so far (s), from `/proc/self/stat` (Linux; `None` elsewhere).
fn cpu_time() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // Fields 14 and 15 of the file (utime, stime), counted after the command name.
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn run(threads: usize, steps: usize, h: f64, b: Boundaries) -> (f64, Option<f64>, [usize; 3], Fluid) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut f = tank(h, b);
        let n = f.grid().n;
        for _ in 0..10 {
            let dt = f.stable_dt();
            f.step(dt).unwrap();
        }
        let c0 = cpu_time();
        let t0 = Instant::now();
        for _ in 0..steps {
            let dt = f.stable_dt();
            f.step(dt).unwrap();
        }
        let el = t0.elapsed().as_secs_f64();
        let cpu = cpu_time().zip(c0).map(|(b, a)| b - a);
        let cells = (n[0] * n[1] * n[2]) as f64;
        let per = |t: f64| t * 1e9 / (cells * steps as f64);
        (per(el), cpu.map(per), n, f)
    })
}

/// FNV-1a hash of the bits of the water mass, volume fraction, pressure and velocities: a
/// change in any bit of the result changes it, so an optimisation can be checked to leave
/// the results unchanged.
fn checksum(f: &Fluid) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let fields = [f.mass(), f.water_fraction(), f.pressure()]
        .into_iter()
        .chain(Axis::ALL.iter().map(|&a| f.velocity(a)));
    for field in fields {
        for v in field {
            for b in v.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// FNV-1a hash of the bits of the books ([`ricochet_solver::fluid::FluidLedger`]): viscous
/// dissipation, side mass in and out, flushed mass, energies, momentum, largest speed. The
/// running sums depend on the order of the additions, so this checks that an optimisation
/// keeps that order too.
fn books_checksum(f: &Fluid) -> u64 {
    let l = f.ledger();
    let vals = [
        l.water_mass,
        l.kinetic_energy,
        l.compression_energy,
        l.potential_energy,
        l.viscous_dissipation,
        l.boundary_mass_out,
        l.boundary_mass_in,
        l.mass_flushed,
        l.max_speed,
        l.momentum[0],
        l.momentum[1],
        l.momentum[2],
    ];
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in vals {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let nums: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let steps = nums.first().copied().unwrap_or(300);
    let reps = nums.get(1).copied().unwrap_or(3).max(1);
    // Optional third argument: the cell size (m), default the seed's 6 mm.
    let h: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0.006);
    let b = sides(args.get(3).map_or("seed", String::as_str));
    let (mut t1, mut c1, n, f1) = run(1, steps, h, b);
    let (mut t2, mut c2, _, f2) = run(2, steps, h, b);
    let min_opt = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    };
    for _ in 1..reps {
        let r1 = run(1, steps, h, b);
        t1 = t1.min(r1.0);
        c1 = min_opt(c1, r1.1);
        let r2 = run(2, steps, h, b);
        t2 = t2.min(r2.0);
        c2 = min_opt(c2, r2.1);
    }
    let same = f1.mass() == f2.mass() && Axis::ALL.iter().all(|&a| f1.velocity(a) == f2.velocity(a));
    println!(
        "fluid update, seed tank at {} mm ({} x {} x {} cells), {steps} steps, best of {reps}, c = {} m/s",
        h * 1e3,
        n[0],
        n[1],
        n[2],
        f1.eos().c
    );
    let cpu = |c: Option<f64>| c.map_or(String::new(), |c| format!(", CPU time {c:.1} ns per cell-step"));
    println!("  1 thread : {t1:.1} ns per cell-step (wall){}", cpu(c1));
    println!(
        "  2 threads: {t2:.1} ns per cell-step (wall, speed-up {:.2}x){}",
        t1 / t2,
        cpu(c2)
    );
    println!("  (wall times on a shared machine include other processes; CPU time does not)");
    println!("  results bit-identical for 1 and 2 threads: {same}");
    println!(
        "  checksum of the fields after {} steps: {:016x}",
        steps + 10,
        checksum(&f1)
    );
    println!("  checksum of the books: {:016x}", books_checksum(&f1));
}
