//! Reduced-order model benchmark: impacts per second on one core, and a 100 x 100 x 5 phase
//! map (V0 x beta x shear modulus) over the rayon pool.
//!
//! `cargo bench -p ricochet-solver --bench rom`
use std::time::Instant;

use rayon::prelude::*;
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::validation::table7::TABLE7;

fn scenario(v0: f64, beta: f64, modulus_factor: f64) -> Scenario {
    let mut s = Scenario::impact_at(ModelKind::Rom, v0, beta);
    s.sphere.shear_modulus *= modulus_factor;
    s
}

/// CPU time of the calling thread (s), from /proc/thread-self/schedstat (ns on the CPU):
/// the machine is shared, so wall time alone would count other processes' time slices.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// Runs `cases` one after the other on this thread; returns (impacts per CPU second,
/// impacts per wall second, total steps).
fn throughput(cases: &[Scenario], closure: &RomClosure) -> (f64, f64, u64) {
    let control = RunControl::default();
    let (wall, cpu) = (Instant::now(), thread_cpu_seconds());
    let mut steps = 0;
    for s in cases {
        steps += run_with_closure(s, closure, &control).unwrap().steps;
    }
    let n = cases.len() as f64;
    (
        n / (thread_cpu_seconds() - cpu),
        n / wall.elapsed().as_secs_f64(),
        steps,
    )
}

fn main() {
    let closure = RomClosure::default();
    // Warm up (tables, caches).
    let _ = throughput(&[scenario(20.0, 20.0, 1.0)], &closure);

    let table7: Vec<Scenario> = (0..50)
        .flat_map(|_| TABLE7.iter().map(|c| scenario(c.v0, c.beta, 1.0)))
        .collect();
    let (rate, wall_rate, steps) = throughput(&table7, &closure);
    println!(
        "Table 7 (9 cases x 50), one core: {rate:.0} impacts per CPU second ({wall_rate:.0} per wall second), {:.0} steps/impact, {:.0} ns/step",
        steps as f64 / table7.len() as f64,
        1e9 / (rate * steps as f64 / table7.len() as f64)
    );

    let grid: Vec<Scenario> = (0..40)
        .flat_map(|i| (0..40).map(move |j| scenario(5.0 + 35.0 * i as f64 / 39.0, 5.0 + 55.0 * j as f64 / 39.0, 1.0)))
        .collect();
    let (rate, wall_rate, steps) = throughput(&grid, &closure);
    println!(
        "phase map 40 x 40 (V0 5-40 m/s, beta 5-60 deg), one core: {rate:.0} impacts per CPU second ({wall_rate:.0} per wall second), {:.0} steps/impact",
        steps as f64 / grid.len() as f64
    );

    let rigid: Vec<Scenario> = grid
        .iter()
        .map(|s| {
            let mut r = s.clone();
            r.sphere.rigid = true;
            r
        })
        .collect();
    let (rate, wall_rate, _) = throughput(&rigid, &closure);
    println!("rigid spheres, same map, one core: {rate:.0} impacts per CPU second ({wall_rate:.0} per wall second)");

    // A new material per impact: the cold path (modal table built from the law).
    let cold: Vec<Scenario> = (0..200)
        .map(|k| {
            let mut s = scenario(20.0, 20.0, 1.0);
            s.sphere.law = ricochet_solver::scenario::LawSpec::Ogden {
                alpha: 2.0 + 0.01 * k as f64,
            };
            s
        })
        .collect();
    let (rate, wall_rate, _) = throughput(&cold, &closure);
    println!(
        "Ogden law new per impact (table built each time), one core: {rate:.0} impacts per CPU second ({wall_rate:.0} per wall second)"
    );

    let map: Vec<Scenario> = (0..100)
        .flat_map(|i| {
            (0..100).flat_map(move |j| {
                [0.5, 1.0, 2.0, 4.0, 8.0]
                    .map(|g| scenario(5.0 + 35.0 * i as f64 / 99.0, 5.0 + 55.0 * j as f64 / 99.0, g))
            })
        })
        .collect();
    let threads = rayon::current_num_threads();
    let start = Instant::now();
    let skips: usize = map
        .par_iter()
        .map(|s| {
            let r = run_with_closure(s, &closure, &RunControl::default()).unwrap();
            usize::from(r.summary.outcome == ricochet_solver::metrics::Outcome::Skip)
        })
        .sum();
    let wall = start.elapsed().as_secs_f64();
    println!(
        "phase map 100 x 100 x 5 (V0 x beta x G), {threads} threads: {} impacts in {wall:.1} s ({:.0} impacts/s), {skips} skips",
        map.len(),
        map.len() as f64 / wall
    );
}
