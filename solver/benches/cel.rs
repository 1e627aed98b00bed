//! Benchmarks and full-resolution figures of the CEL solver (`harness = false`; they print
//! tables). Run one part with `cargo bench -p ricochet-solver --bench cel -- PART [flags]`:
//!
//! * `seed` (default): the seed case (V_L = 16.83 m/s, beta = 20 deg, compliant sphere, 6 mm
//!   meshes, physical sound speed 1483 m/s), 100 ms simulated unless the sphere leaves the
//!   water box first; prints the wall time (Abaqus/Explicit: about 50 minutes on 8 cores).
//! * `table7`: the nine cases of the seed's Table 7 at 6 mm, with the outcome the seed reports
//!   (docs/model/design.md section 3) beside each.
//! * `mesh`: the seed case at 24, 12 and 6 mm (add `--fine` for 3 mm).
//! * `rigid`: a rigid sphere of specific gravity 1.05 at 20 deg, 20.7 m/s, 6 mm.
//!
//! Flags: `--c M/S` sound speed (default physical), `--h M` mesh size (default 6 mm),
//! `--duration S` (default 0.1), `--settle` (stop once the outcome is settled),
//! `--out DIR` (write each case's outputs under DIR), `--water-h M` (water cells apart from the
//! sphere's mesh), `--coupling penalty|cut-cell|both` (default: the scenario's default; `both`
//! runs every case with each, one row each, for the cost comparison).
use std::io::Write;
use std::path::PathBuf;

use ricochet_solver::cel::{CelReport, run_detailed};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::{CouplingKind, Scenario};

struct Flags {
    part: String,
    sound_speed: f64,
    mesh: f64,
    duration: f64,
    settle: bool,
    fine: bool,
    out: Option<PathBuf>,
    water_mesh: Option<f64>,
    couplings: Vec<CouplingKind>,
}

fn flags() -> Flags {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let value = |k: &str| args.iter().position(|a| a == k).and_then(|i| args.get(i + 1)).cloned();
    let num = |k: &str, d: f64| value(k).map_or(d, |v| v.parse().expect("a number"));
    let part = args
        .iter()
        .find(|a| ["seed", "table7", "mesh", "rigid"].contains(&a.as_str()))
        .cloned()
        .unwrap_or_else(|| "seed".into());
    Flags {
        part,
        sound_speed: num("--c", 1483.0),
        mesh: num("--h", 0.006),
        duration: num("--duration", 0.1),
        settle: args.iter().any(|a| a == "--settle"),
        fine: args.iter().any(|a| a == "--fine"),
        out: value("--out").map(PathBuf::from),
        water_mesh: value("--water-h").map(|v| v.parse().expect("a number")),
        couplings: match value("--coupling").as_deref() {
            None => vec![CouplingKind::default()],
            Some("penalty") => vec![CouplingKind::Penalty],
            Some("cut-cell") => vec![CouplingKind::CutCell],
            Some("both") => vec![CouplingKind::Penalty, CouplingKind::CutCell],
            Some(other) => panic!("--coupling: expected penalty, cut-cell or both, got {other}"),
        },
    }
}

fn scenario(f: &Flags, v0: f64, beta: f64, h: f64) -> Scenario {
    let mut s = Scenario::default();
    s.impact.v0 = v0;
    s.impact.beta = beta;
    s.sphere.mesh_size = h;
    s.tank.mesh_size = f.water_mesh.unwrap_or(h);
    s.water.sound_speed = f.sound_speed;
    s.duration = f.duration;
    s.stop_when_settled = f.settle;
    s.outputs.snapshot_times.retain(|&t| t <= f.duration);
    s
}

const HEADER: &str = "| case | V0 (m/s) | beta (deg) | h (mm) | outcome | seed reports | energy ratio | t_c (ms) | t_d (ms) | exit speed (m/s) | exit angle (deg) | max AR | energy to water (J) | energy error | leakage | stop | steps | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|";

fn row(name: &str, s: &Scenario, expected: &str, r: &CelReport) -> String {
    let m = &r.report.summary;
    format!(
        "| {name} | {:.2} | {:.0} | {:.1} | {} | {expected} | {:.3} | {:.1} | {} | {:.2} | {:.1} | {:.2} | {:.2} | {:.1e} | {:.1e} | {:?} at {:.1} ms | {} | {:.0} |",
        s.impact.v0,
        s.impact.beta,
        s.tank.mesh_size * 1e3,
        m.outcome.name(),
        m.energy_ratio,
        m.collision_time * 1e3,
        m.deformation_time.map_or("-".into(), |t| format!("{:.1}", t * 1e3)),
        m.exit_speed,
        m.exit_angle,
        m.max_aspect_ratio,
        m.energy_to_water,
        m.energy_balance_error,
        r.max_leakage_ratio,
        r.report.stop_reason,
        m.final_time * 1e3,
        r.report.steps,
        r.report.wall_time
    )
}

fn run(f: &Flags, name: &str, s: &Scenario, expected: &str) {
    for &kind in &f.couplings {
        let mut s = s.clone();
        s.coupling.kind = kind;
        let label = if f.couplings.len() > 1 {
            format!("{name} ({})", coupling_name(kind))
        } else {
            name.to_string()
        };
        run_one(f, &label, &s, expected);
    }
}

fn coupling_name(kind: CouplingKind) -> &'static str {
    match kind {
        CouplingKind::Penalty => "penalty",
        CouplingKind::CutCell => "cut-cell",
    }
}

fn run_one(f: &Flags, name: &str, s: &Scenario, expected: &str) {
    let out = f.out.as_ref().map(|d| d.join(name.replace(' ', "-")));
    match run_detailed(s, &RunControl::default(), out.as_deref()) {
        Ok(r) => println!("{}", row(name, s, expected, &r)),
        Err(e) => println!(
            "| {name} | {:.2} | {:.0} | {:.1} | failed: {e} |",
            s.impact.v0,
            s.impact.beta,
            s.tank.mesh_size * 1e3
        ),
    }
    std::io::stdout().flush().ok();
}

fn main() {
    let f = flags();
    println!(
        "CEL benchmark `{}`: coupling {:?}, sound speed {} m/s, duration {} ms, stop when settled: {}, threads {}",
        f.part,
        f.couplings.iter().map(|&k| coupling_name(k)).collect::<Vec<_>>(),
        f.sound_speed,
        f.duration * 1e3,
        f.settle,
        rayon::current_num_threads()
    );
    println!("{HEADER}");
    match f.part.as_str() {
        "table7" => {
            for c in ricochet_solver::validation::table7::TABLE7 {
                let (name, v0, beta, expected) = (c.name, c.v0, c.beta, c.outcome.name());
                let s = scenario(&f, v0, beta, f.mesh);
                if s.water.sound_speed < 10.0 * v0 {
                    println!("| {name} | skipped: sound speed below 10 V0 |");
                    continue;
                }
                run(&f, name, &s, expected);
            }
        }
        "mesh" => {
            let mut sizes = vec![0.024, 0.012, 0.006];
            if f.fine {
                sizes.push(0.003);
            }
            for h in sizes {
                let s = scenario(&f, 16.83, 20.0, h);
                run(&f, &format!("seed {:.0} mm", h * 1e3), &s, "transitional");
            }
        }
        "rigid" => {
            let mut s = scenario(&f, 20.70, 20.0, f.mesh);
            s.sphere.rigid = true;
            run(&f, "rigid s=1.05", &s, "no skip (eq. 1: 17.6 deg)");
        }
        _ => {
            let s = scenario(&f, 16.83, 20.0, f.mesh);
            run(&f, "seed", &s, "transitional");
        }
    }
}
