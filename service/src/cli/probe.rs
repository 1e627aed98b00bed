//! `ricochet probe ...`: the reference checks run with parameters of your choosing, printed
//! as tables. The tests run the same set-ups ([`ricochet_solver::validation`]) at fixed
//! parameters and assert; these commands are for exploring around them.
//!
//! ```text
//! ricochet probe slam [--cells-per-radius 24] [--sound-speed 100] [--half-box 2.5]
//!     [--penalty-factor F] [--damping-ratio Z] [--single-spring] [--sample-offset S]
//!     [--wet-on W] [--png DIR]
//! ricochet probe float [--specific-gravity 0.5,0.9] [--cells-per-radius 4] [--single-spring]
//!     [--sample-offset S] [--duration 1.2]
//! ricochet probe held [--drafts 1.0,1.6,1.8,2.0,2.5] [--cells-per-radius 4] [--hold 0.6]
//!     [--single-spring] [--sample-offset S] [--trace]
//! ricochet probe dam-break [--cells-per-a 20] [--slip | --floor-only] [--sound-speed 40]
//!     [--cfl 0.8] [--b1 0.06] [--from-rest] [--tau-end 4.2] [--table]
//! ricochet probe critical-angle [--specific-gravity 1,2,4] [--model cel|rom]
//!     [--coupling cut-cell|penalty] [--v0 V] [--tank-length L] [--duration T]
//!     [--bracket 0.7,1.3] [--tolerance 0.5]
//! ```
//!
//! Each list flag (`--cells-per-a 10,20,40`) runs one case per value and prints one line each.
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, ensure};
use clap::{Args, Subcommand};
use ricochet_solver::run::RunControl;
use ricochet_solver::scenario::CouplingKind;
use ricochet_solver::validation::critical_angle::{self, CriticalAngle, RigidSkim, Throw};
use ricochet_solver::validation::dam_break::{self, DamBreakSetup, GATE_RELEASE_SHIFT, LAYERS};
use ricochet_solver::validation::float::{self, FloatSetup, HeldSetup, Stencil};
use ricochet_solver::validation::reference::shiffman_spencer_slam;
use ricochet_solver::validation::{interpolate, slam};

/// Arguments of `ricochet probe`.
#[derive(Debug, Args)]
pub struct ProbeArgs {
    #[command(subcommand)]
    command: ProbeCommand,
}

#[derive(Debug, Subcommand)]
enum ProbeCommand {
    /// A rigid sphere driven into still water at 5 m/s: the slamming coefficient against
    /// h/R beside Shiffman & Spencer (1945).
    Slam(SlamArgs),
    /// A rigid sphere lowered, released and floating: its centre height against Archimedes.
    Float(FloatArgs),
    /// A rigid sphere held at imposed drafts: its coupling force against the buoyancy.
    Held(HeldArgs),
    /// Collapse of a water column against Martin & Moyce (1952).
    DamBreak(DamBreakArgs),
    /// A rigid sphere thrown at shallow angles: its critical angle of ricochet by bisection,
    /// against the seed's equation 1 (18 deg / sqrt(specific gravity)).
    CriticalAngle(CriticalAngleArgs),
}

/// The coupling flags shared by the sphere probes.
#[derive(Debug, Args)]
struct StencilArgs {
    /// The coupling method: `penalty` or `cut-cell`.
    #[arg(long, value_parser = parse_coupling, default_value = "penalty")]
    coupling: CouplingKind,
    /// The single-spring coupling option instead of the default split stencil.
    #[arg(long)]
    single_spring: bool,
    /// Stencil offset of the coupling points (cells) [default: the coupling's].
    #[arg(long, value_name = "CELLS")]
    sample_offset: Option<f64>,
}

impl StencilArgs {
    fn stencil(&self) -> Stencil {
        Stencil {
            kind: self.coupling,
            split: !self.single_spring,
            sample_offset: self.sample_offset,
        }
    }
}

fn parse_coupling(v: &str) -> Result<CouplingKind, String> {
    match v {
        "penalty" => Ok(CouplingKind::Penalty),
        "cut-cell" => Ok(CouplingKind::CutCell),
        other => Err(format!("expected penalty or cut-cell, got {other}")),
    }
}

#[derive(Debug, Args)]
struct SlamArgs {
    /// Cells per sphere radius (R = 20 mm).
    #[arg(long, default_value_t = 24)]
    cells_per_radius: usize,
    /// Lowered sound speed of the water (m/s).
    #[arg(long, default_value_t = 100.0)]
    sound_speed: f64,
    /// Half width of the box over R.
    #[arg(long, default_value_t = 2.5)]
    half_box: f64,
    /// Penalty factor of the coupling [default: the scenario's].
    #[arg(long)]
    penalty_factor: Option<f64>,
    /// Damping ratio of the coupling [default: the scenario's].
    #[arg(long)]
    damping_ratio: Option<f64>,
    #[command(flatten)]
    stencil: StencilArgs,
    /// Water fraction at which a coupling point becomes wet [default: the coupling's].
    #[arg(long)]
    wet_on: Option<f64>,
    /// Write a z = 0 slice picture every 0.05 R of penetration into this directory.
    #[arg(long, value_name = "DIR")]
    png: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct FloatArgs {
    /// Specific gravities to float (comma-separated, each in (0, 1)).
    #[arg(long, value_delimiter = ',', default_value = "0.5,0.9")]
    specific_gravity: Vec<f64>,
    /// R over the cell and element size (R = 25.4 mm).
    #[arg(long, default_value_t = 4.0)]
    cells_per_radius: f64,
    #[command(flatten)]
    stencil: StencilArgs,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.2)]
    duration: f64,
    /// Relaxation time of a dashpot on the heave after the release (s): damps the heave
    /// without a force at rest [default: none].
    #[arg(long, value_name = "SECONDS")]
    heave_damping: Option<f64>,
    /// Print a line every 50 steps after the release.
    #[arg(long)]
    trace: bool,
}

#[derive(Debug, Args)]
struct HeldArgs {
    /// Imposed depths of the lowest point, over R (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1.0,1.6,1.8,2.0,2.5")]
    drafts: Vec<f64>,
    /// R over the cell and element size (R = 25.4 mm).
    #[arg(long, default_value_t = 4.0)]
    cells_per_radius: f64,
    /// Time held still after the lowering (s); the last 0.3 s are averaged.
    #[arg(long, default_value_t = 0.6)]
    hold: f64,
    #[command(flatten)]
    stencil: StencilArgs,
    /// Print a line every 50 steps.
    #[arg(long)]
    trace: bool,
}

#[derive(Debug, Args)]
struct DamBreakArgs {
    /// Cells per column width a (comma-separated: one run each).
    #[arg(long, value_delimiter = ',', default_value = "20")]
    cells_per_a: Vec<usize>,
    /// Slip floor and back wall (default: both no-slip).
    #[arg(long, conflicts_with = "floor_only")]
    slip: bool,
    /// No-slip floor, slip back wall.
    #[arg(long)]
    floor_only: bool,
    /// Lowered sound speed (m/s).
    #[arg(long, default_value_t = 40.0)]
    sound_speed: f64,
    /// Step fraction of the stable step.
    #[arg(long, default_value_t = 0.8)]
    cfl: f64,
    /// Linear bulk viscosity b1.
    #[arg(long, default_value_t = 0.06)]
    b1: f64,
    /// Start the column from p = 0 instead of its hydrostatic pressure.
    #[arg(long)]
    from_rest: bool,
    /// End of the run in tau = t sqrt(g / a).
    #[arg(long, default_value_t = 4.2)]
    tau_end: f64,
    /// Also print each run's point-by-point table against the data.
    #[arg(long)]
    table: bool,
}

#[derive(Debug, Args)]
struct CriticalAngleArgs {
    /// Specific gravities of the rigid sphere (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    specific_gravity: Vec<f64>,
    /// The model: `cel` (the set-up of `RigidSkim::cel`) or `rom` (`RigidSkim::rom`).
    #[arg(long, value_parser = ["cel", "rom"], default_value = "cel")]
    model: String,
    /// The CEL's coupling: `penalty` or `cut-cell`.
    #[arg(long, value_parser = parse_coupling, default_value = "cut-cell")]
    coupling: CouplingKind,
    /// Impact speed (m/s) [default: the set-up's].
    #[arg(long)]
    v0: Option<f64>,
    /// Tank length (m) [default: the set-up's].
    #[arg(long)]
    tank_length: Option<f64>,
    /// Longest simulated time per throw (s) [default: the set-up's].
    #[arg(long)]
    duration: Option<f64>,
    /// The bisection's bracket as fractions of equation 1's angle.
    #[arg(long, value_delimiter = ',', default_value = "0.7,1.3")]
    bracket: Vec<f64>,
    /// Bisection tolerance (deg).
    #[arg(long, default_value_t = 0.5)]
    tolerance: f64,
}

/// Runs `ricochet probe`.
pub fn run(args: ProbeArgs) -> anyhow::Result<()> {
    match args.command {
        ProbeCommand::Slam(a) => slam_probe(a),
        ProbeCommand::Float(a) => float_probe(a),
        ProbeCommand::Held(a) => held_probe(a),
        ProbeCommand::DamBreak(a) => dam_break_probe(a),
        ProbeCommand::CriticalAngle(a) => critical_angle_probe(a),
    }
}

fn critical_angle_probe(a: CriticalAngleArgs) -> anyhow::Result<()> {
    ensure!(
        !a.specific_gravity.is_empty(),
        "--specific-gravity: give at least one value"
    );
    ensure!(
        a.bracket.len() == 2,
        "--bracket: give two fractions of equation 1's angle, low,high"
    );
    let mut setup = if a.model == "rom" {
        RigidSkim::rom()
    } else {
        RigidSkim::cel(a.coupling)
    };
    setup.v0 = a.v0.unwrap_or(setup.v0);
    setup.tank_length = a.tank_length.unwrap_or(setup.tank_length);
    setup.duration = a.duration.unwrap_or(setup.duration);
    let model = match (a.model.as_str(), a.coupling) {
        ("rom", _) => "rom",
        (_, CouplingKind::Penalty) => "cel with the penalty coupling",
        (_, CouplingKind::CutCell) => "cel with the cut-cell coupling",
    };
    println!(
        "{model}: rigid sphere R = 25.4 mm at {} m/s, tank {} m, at most {} s per throw",
        setup.v0, setup.tank_length, setup.duration
    );
    println!(
        "{:>5}  {:>10}  {:>14}  {:>8}",
        "s", "eq. 1 (deg)", "critical (deg)", "ratio"
    );
    for &sg in &a.specific_gravity {
        let eq1 = critical_angle::equation_1(sg);
        let started = Instant::now();
        let (angle, runs) =
            critical_angle::critical_angle(a.bracket[0] * eq1, a.bracket[1] * eq1, a.tolerance, |beta| {
                let r = ricochet_solver::run::run(&setup.scenario(sg, beta)?, &RunControl::default())?;
                let t = Throw::from_report(beta, &r);
                println!(
                    "        beta {beta:6.2} deg: {} ({:?} at {:.1} ms)",
                    t.outcome.name(),
                    t.stop,
                    t.final_time * 1e3
                );
                Ok(t)
            })
            .with_context(|| format!("specific gravity {sg}"))?;
        let shown = match angle {
            CriticalAngle::Found { skips, fails } => format!("{skips:.2}-{fails:.2}"),
            CriticalAngle::Below(b) => format!("< {b:.2}"),
            CriticalAngle::Above(b) => format!("> {b:.2}"),
        };
        let ratio = angle.angle().map_or("-".to_owned(), |t| format!("{:.3}", t / eq1));
        println!(
            "{sg:>5.2}  {eq1:>10.2}  {shown:>14}  {ratio:>8}   ({} runs, {:.0} s)",
            runs.len(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn slam_probe(a: SlamArgs) -> anyhow::Result<()> {
    let setup = slam::SlamSetup {
        cells_per_radius: a.cells_per_radius,
        sound_speed: a.sound_speed,
        half_box: a.half_box,
        penalty_factor: a.penalty_factor,
        damping_ratio: a.damping_ratio,
        coupling: a.stencil.coupling,
        single_spring: a.stencil.single_spring,
        sample_offset: a.stencil.sample_offset,
        wet_on: a.wet_on,
        ..slam::SlamSetup::default()
    };
    if let Some(dir) = &a.png {
        std::fs::create_dir_all(dir).with_context(|| format!("--png {}", dir.display()))?;
    }
    let mut last_png = -1i64;
    let mut png_error = None;
    let entry = slam::run(&setup, |sim, depth| {
        let Some(dir) = &a.png else { return };
        let k = (depth / 0.05).floor() as i64;
        if depth > 0.0 && k != last_png && png_error.is_none() {
            last_png = k;
            let path = dir.join(format!("slam_{k:02}.png"));
            if let Err(e) = ricochet_solver::cel::output::write_slice_png(sim, &path) {
                png_error = Some(format!("{}: {e}", path.display()));
            }
        }
    })?;
    if let Some(e) = png_error {
        anyhow::bail!("--png: {e}");
    }
    let table = shiffman_spencer_slam();
    let curve = slam::binned(&entry.samples, 0.05);
    println!("{:>6}  {:>7}  {:>9}", "h/R", "C", "reference");
    for (x, c) in &curve {
        println!("{x:>6.3}  {c:>7.3}  {:>9.3}", interpolate(&table, *x));
    }
    let f = slam::figures(&curve);
    println!(
        "peak C {:.3} at h/R {:.3} (reference 1.06 at 0.10-0.20); C(0.5) {:.3} (reference 0.55); final speed {:.6} m/s",
        f.peak, f.peak_depth, f.at_half_radius, -entry.final_velocity
    );
    Ok(())
}

fn float_probe(a: FloatArgs) -> anyhow::Result<()> {
    ensure!(
        !a.specific_gravity.is_empty(),
        "--specific-gravity: give at least one value"
    );
    println!(
        "{:>4}  {:>11}  {:>14}  {:>9}  {:>10}  {:>13}  {:>9}",
        "s", "centre (mm)", "Archimedes (mm)", "error/R", "swing (mm)", "window (s)", "leaked/V"
    );
    for &sg in &a.specific_gravity {
        let setup = FloatSetup {
            specific_gravity: sg,
            cells_per_radius: a.cells_per_radius,
            stencil: a.stencil.stencil(),
            duration: a.duration,
            heave_damping: a.heave_damping,
        };
        let f = float::float_traced(&setup, |t| {
            if a.trace {
                println!(
                    "  t {:.4} s  centre {:+.2} mm  v {:+.4} m/s  force / weight {:.4}",
                    t.time,
                    t.centre * 1e3,
                    t.velocity,
                    t.force / t.weight
                );
            }
        })
        .with_context(|| format!("specific gravity {sg}"))?;
        println!(
            "{sg:>4.2}  {:>11.2}  {:>14.2}  {:>9.3}  {:>10.2}  {:>6.3}-{:<6.3}{}  {:>9.2e}",
            f.centre * 1e3,
            f.archimedes * 1e3,
            f.error_over_radius(),
            f.swing * 1e3,
            f.window.0,
            f.window.1,
            if f.damped_out { "*" } else { " " },
            f.leaked_fraction
        );
    }
    println!("(* the heave had died out: the window is the last 0.2 s)");
    Ok(())
}

fn held_probe(a: HeldArgs) -> anyhow::Result<()> {
    ensure!(!a.drafts.is_empty(), "--drafts: give at least one value");
    for &u in &a.drafts {
        let setup = HeldSetup {
            draft: u,
            cells_per_radius: a.cells_per_radius,
            hold: a.hold,
            stencil: a.stencil.stencil(),
        };
        let r = float::held(&setup, |t| {
            if a.trace {
                println!(
                    "    t {:.3} s  centre {:.3} mm  level {:.3} mm  Fy {:.4} N  bottom-W {:.4} N  g*deficit {:.4} N  leaked {:.2e} kg  wet {}",
                    t.time,
                    t.centre * 1e3,
                    t.level * 1e3,
                    t.force,
                    t.bottom_minus_weight,
                    t.deficit_weight,
                    t.leaked,
                    t.wet_points
                );
            }
        })
        .with_context(|| format!("draft {u}"))?;
        println!(
            "R/h {} draft {u:.2} R: Fy / (rho g V_sub) = {:.4}, rho g D / Fy = {:.4}, D / V_sub = {:.4} (V_sub/V {:.3}), leaked / V_sub {:.2e}",
            a.cells_per_radius,
            r.buoyancy_ratio(),
            r.void_ratio(),
            r.void / r.submerged,
            r.submerged / r.volume,
            r.leaked / r.submerged
        );
        println!(
            "  Fy {:.4} N (last 0.15 s {:.4}); bottom - weight of water {:.4} N; g x mass deficit of near columns {:.4} N",
            r.force, r.force_late, r.bottom_minus_weight, r.deficit_weight
        );
        let bands: Vec<String> = r
            .bands
            .iter()
            .map(|(b, p, h)| format!("{b:+.2}R: {p:.3}/{h:.3}"))
            .collect();
        println!(
            "  vertical force of wet points by depth band (penalty / hydrostatic, N): {}",
            bands.join("  ")
        );
        let inside: Vec<String> = r.inside.iter().map(|(b, f)| format!("{b:+.2}R: {f:.4}")).collect();
        println!(
            "  water inside the ball at the end, over V, by height from the centre: {}; above the level near the ball {:.4}",
            inside.join(" "),
            r.above_level
        );
    }
    Ok(())
}

fn dam_break_probe(a: DamBreakArgs) -> anyhow::Result<()> {
    ensure!(!a.cells_per_a.is_empty(), "--cells-per-a: give at least one value");
    let walls = if a.slip {
        "slip"
    } else if a.floor_only {
        "no-slip floor"
    } else {
        "no-slip floor and back wall"
    };
    println!(
        "walls: {walls}; c {} m/s, cfl {}, b1 {}, {} start; front figures over 1 <= T <= 3.3",
        a.sound_speed,
        a.cfl,
        a.b1,
        if a.from_rest { "p = 0" } else { "hydrostatic" }
    );
    println!(
        "{:>5}  {:>13}  {:>9}  {:>10}  {:>23}  {:>6}  {:>8}  {:>9}",
        "grid",
        format!("|dZ| T+{GATE_RELEASE_SHIFT}"),
        "lead",
        "shortfall",
        format!(
            "layer {:.2}/{:.2}/{:.2} mm",
            LAYERS[0] * 1e3,
            LAYERS[1] * 1e3,
            LAYERS[2] * 1e3
        ),
        "dZ/dT",
        "|dH|",
        "mass"
    );
    for &n in &a.cells_per_a {
        let setup = DamBreakSetup {
            cells_per_a: n,
            sound_speed: a.sound_speed,
            cfl: a.cfl,
            b1: a.b1,
            no_slip_floor: !a.slip,
            no_slip_back: !a.slip && !a.floor_only,
            hydrostatic: !a.from_rest,
            tau_end: a.tau_end,
        };
        let c = dam_break::compare(&dam_break::run(&setup).with_context(|| format!("a/{n}"))?);
        if a.table {
            println!("  a/{n}: T, Z measured, Z simulated at T - {GATE_RELEASE_SHIFT}, unshifted, layers");
            for p in &c.front {
                println!(
                    "    {:.2}  {:.2}  {:.3}  {:.3}  {:.3} {:.3} {:.3}",
                    p.big_t, p.measured, p.shifted, p.simulated, p.layers[0], p.layers[1], p.layers[2]
                );
            }
            println!("  a/{n}: tau, H measured, H simulated");
            for p in &c.height {
                println!("    {:.2}  {:.2}  {:.3}", p.tau, p.measured, p.simulated);
            }
        }
        println!(
            "{:>5}  {:>13.3}  {:>+9.3}  {:>10.3}  {:>+7.3} {:>+7.3} {:>+7.3}  {:>6.3}  {:>8.3}  {:>9.1e}",
            format!("a/{n}"),
            c.worst_shifted,
            c.lead,
            c.shortfall,
            c.layer_lead[0],
            c.layer_lead[1],
            c.layer_lead[2],
            c.slope_sim,
            c.worst_h,
            c.mass_drift
        );
    }
    println!("(data: front speed dZ/dT {:.3})", {
        let s = ricochet_solver::validation::reference::martin_moyce_surge_front();
        (interpolate(&s, 3.3) - interpolate(&s, 2.0)) / 1.3
    });
    Ok(())
}
