//! Throw benchmark: the CPU time of one reduced-order throw of 20+ skips on one core.
//!
//! `cargo bench -p ricochet-solver --bench throw`
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::throw::{ThrowSpec, throw};

/// CPU time of the calling thread (s), from /proc/thread-self/schedstat (ns on the CPU):
/// the machine is shared, so wall time alone would count other processes' time slices.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
        .map_or(0.0, |ns| ns * 1e-9)
}

fn main() {
    // The seed's ball thrown fast and flat: many skips.
    let mut s = Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    };
    s.impact.v0 = std::env::var("THROW_V0")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(35.0);
    s.impact.beta = std::env::var("THROW_BETA")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4.0);
    let spec = ThrowSpec::default();
    let control = RunControl::default();
    let first = throw(&s, &spec, &control).expect("the throw runs");
    let reps = 10;
    let c0 = thread_cpu_seconds();
    let w0 = std::time::Instant::now();
    for _ in 0..reps {
        let r = throw(&s, &spec, &control).expect("the throw runs");
        assert_eq!(r.skip_count, first.skip_count);
    }
    let cpu = (thread_cpu_seconds() - c0) / reps as f64;
    let wall = w0.elapsed().as_secs_f64() / reps as f64;
    println!(
        "throw V0 {} m/s, beta {} deg: {} skips over {:.2} m (ends {:?}); {:.1} ms CPU, {:.1} ms wall per throw",
        s.impact.v0,
        s.impact.beta,
        first.skip_count,
        first.range,
        first.end,
        1e3 * cpu,
        1e3 * wall
    );
}
