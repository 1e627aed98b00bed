//! `ricochet run [SCENARIO] [flags]`: one impact, from a scenario file (TOML, or JSON by
//! extension) and/or flags; prints the metrics (or, with `--json`, the summary as JSON on
//! stdout in SI units) and writes outputs into `--output DIR` (with `--movie`, also the
//! impact's animation `impact.gif`).
//!
//! Flags override the file. `--mesh-size` sets both meshes (sphere and tank); set
//! `sphere.mesh_size` and `tank.mesh_size` in a scenario file to make them differ.
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use clap::Args;
use ricochet_solver::cel::output::OutputOptions;
use ricochet_solver::run::{Progress, RunControl, RunReport};
use ricochet_solver::scenario::{Extension, ModelKind, Scenario, merge_json};
use serde_json::{Value, json};

/// Arguments of `ricochet run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (TOML; `.json` for JSON). Defaults: the seed case (docs/model/design.md section 3).
    pub scenario: Option<PathBuf>,
    /// Impact speed V0 (m/s).
    #[arg(long, allow_negative_numbers = true)]
    pub v0: Option<f64>,
    /// Impact angle below the horizontal (degrees).
    #[arg(long, allow_negative_numbers = true)]
    pub beta: Option<f64>,
    /// Long-term small-strain shear modulus of the sphere (Pa).
    #[arg(long, allow_negative_numbers = true)]
    pub shear_modulus: Option<f64>,
    /// Rigid sphere (the rigid-sphere limit).
    #[arg(long)]
    pub rigid: bool,
    /// Specific gravity of the sphere (density over 1000 kg/m^3).
    #[arg(long, allow_negative_numbers = true)]
    pub specific_gravity: Option<f64>,
    /// Element and cell size of both meshes (m).
    #[arg(long, allow_negative_numbers = true)]
    pub mesh_size: Option<f64>,
    /// Simulated time (s).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Sound speed of the water (m/s); at least 10 V0. Default: the physical 1483 m/s.
    #[arg(long, allow_negative_numbers = true)]
    pub sound_speed: Option<f64>,
    /// Interface friction: `none`, `coulomb:MU` or `no-slip`.
    #[arg(long)]
    pub friction: Option<String>,
    /// The impact model: `cel` (the coupled simulation) or `rom` (reduced-order).
    #[arg(long, value_parser = ["cel", "rom"])]
    pub model: Option<String>,
    /// A model extension `NAME:param=value,...` (repeatable), e.g.
    /// `fast_relaxation:g=0.3,tau=0.002`.
    #[arg(long = "extension")]
    pub extensions: Vec<String>,
    /// Write the summary, time series, trajectory plot, slice pictures and VTK files into
    /// this directory.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Also write `impact.gif` into `--output DIR`: the z = 0 slice as an animation, one
    /// frame every `--movie-interval` of simulated time (CEL only).
    #[arg(long)]
    pub movie: bool,
    /// Simulated time between the movie's frames (s).
    #[arg(long, default_value_t = 5e-4, allow_negative_numbers = true)]
    pub movie_interval: f64,
    /// Print the summary as JSON on stdout (no progress bar).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub limits: super::common::LimitArgs,
}

fn read_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let s = if path.extension().is_some_and(|e| e == "json") {
        Scenario::from_json_str(&text)
    } else {
        Scenario::from_toml_str(&text)
    };
    s.with_context(|| format!("in {}", path.display()))
}

fn friction_value(text: &str) -> anyhow::Result<Value> {
    let t = text.trim();
    Ok(match t {
        "none" | "frictionless" => json!({ "kind": "none" }),
        "no-slip" | "noslip" | "rough" => json!({ "kind": "no-slip" }),
        _ => match t.split_once(':') {
            Some(("coulomb", mu)) => {
                let mu: f64 = mu
                    .trim()
                    .parse()
                    .map_err(|_| anyhow::anyhow!("--friction: `{mu}` is not a number (coulomb:MU)"))?;
                json!({ "kind": "coulomb", "mu": mu })
            }
            _ => bail!("--friction: `{t}` is not one of none, coulomb:MU, no-slip"),
        },
    })
}

/// The scenario the flags describe: the file (or the defaults) with the flags merged over it,
/// validated (errors name the field).
pub fn scenario_from_args(args: &RunArgs) -> anyhow::Result<Scenario> {
    let base = match &args.scenario {
        Some(p) => read_scenario(p)?,
        None => Scenario::default(),
    };
    let mut value = serde_json::to_value(&base)?;
    let mut over = serde_json::Map::new();
    let mut set = |path: &[&str], v: Value| {
        let mut node = &mut over;
        for key in &path[..path.len() - 1] {
            node = node
                .entry(key.to_string())
                .or_insert_with(|| json!({}))
                .as_object_mut()
                .expect("an object");
        }
        node.insert(path[path.len() - 1].to_string(), v);
    };
    if let Some(v) = args.v0 {
        set(&["impact", "v0"], json!(v));
    }
    if let Some(v) = args.beta {
        set(&["impact", "beta"], json!(v));
    }
    if let Some(v) = args.shear_modulus {
        set(&["sphere", "shear_modulus"], json!(v));
    }
    if args.rigid {
        set(&["sphere", "rigid"], json!(true));
    }
    if let Some(v) = args.specific_gravity {
        set(&["sphere", "density"], json!(1000.0 * v));
    }
    if let Some(v) = args.mesh_size {
        set(&["sphere", "mesh_size"], json!(v));
        set(&["tank", "mesh_size"], json!(v));
    }
    if let Some(v) = args.duration {
        set(&["duration"], json!(v));
    }
    if let Some(v) = args.sound_speed {
        set(&["water", "sound_speed"], json!(v));
    }
    if let Some(f) = &args.friction {
        set(&["coupling", "friction"], friction_value(f)?);
    }
    if let Some(m) = &args.model {
        set(&["model"], json!(m));
    }
    if !args.extensions.is_empty() {
        let mut list = base.extensions.clone();
        for e in &args.extensions {
            list.push(Extension::parse(e).with_context(|| format!("--extension {e}"))?);
        }
        set(&["extensions"], serde_json::to_value(list)?);
    }
    merge_json(&mut value, &Value::Object(over))?;
    let mut s: Scenario = serde_json::from_value(value).context("invalid scenario")?;
    // Snapshots after the end of a shortened run are dropped rather than rejected.
    s.drop_snapshots_after_end();
    s.validate()?;
    Ok(s)
}

/// The summary as JSON: the metrics at the top level (SI units), then the run's facts.
pub fn summary_json(r: &RunReport, extra: &[(&str, Value)]) -> Value {
    let m = &r.summary;
    let mut v = json!({
        "outcome": m.outcome,
        "outcome_time": m.outcome_time,
        "final_outcome": m.final_outcome,
        "energy_ratio": m.energy_ratio,
        "collision_time": m.collision_time,
        "deformation_time": m.deformation_time,
        "exit_speed": m.exit_speed,
        "exit_angle": m.exit_angle,
        "max_aspect_ratio": m.max_aspect_ratio,
        "energy_to_water": m.energy_to_water,
        "kinetic_energy_retained": m.kinetic_energy_retained,
        "energy_balance_error": m.energy_balance_error,
        "first_contact_time": m.first_contact_time,
        "final_time": m.final_time,
        "stop_reason": r.stop_reason,
        "model": r.model,
        "steps": r.steps,
        "wall_time": r.wall_time,
        "sound_speed": r.sound_speed,
        "solver_version": r.solver_version,
        "scenario": r.scenario,
    });
    for (k, x) in extra {
        v[*k] = x.clone();
    }
    v
}

/// Most frames a movie may have (a frame of the GIF is about 40 kB).
const MAX_MOVIE_FRAMES: f64 = 2000.0;

/// Runs `ricochet run`.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let scenario = scenario_from_args(&args)?;
    if args.movie {
        if args.output.is_none() {
            bail!("--movie writes impact.gif into --output DIR: give --output");
        }
        if scenario.model != ModelKind::Cel {
            bail!("--movie draws the water around the sphere: it needs the CEL model (--model cel)");
        }
        if !(args.movie_interval > 0.0 && args.movie_interval.is_finite()) {
            bail!(
                "--movie-interval must be a positive time (s), not {}",
                args.movie_interval
            );
        }
        let frames = (scenario.duration / args.movie_interval).floor() + 1.0;
        if frames > MAX_MOVIE_FRAMES {
            bail!(
                "--movie-interval {} s gives {frames} frames over {} s; at most {MAX_MOVIE_FRAMES} (raise the interval)",
                args.movie_interval,
                scenario.duration
            );
        }
    }
    // The same admission as the service's: a run that would not fit is refused up front.
    ricochet_service::admission::check(&scenario, &args.limits.limits(1)?)
        .map_err(|e| anyhow::anyhow!("{}", e.to_string().trim_start_matches("scenario.")))?;
    let control = RunControl::default();
    let bar = (!args.json && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {msg}")
                .expect("a valid template"),
        );
        b
    });
    let control = match &bar {
        Some(b) => {
            let b = b.clone();
            RunControl {
                progress: Some(Arc::new(move |p: Progress| {
                    b.set_position((1000.0 * p.time / p.duration).round() as u64);
                    b.set_message(format!("t = {:.2} ms, {} steps", p.time * 1e3, p.steps));
                })),
                ..control
            }
        }
        None => control,
    };
    if !args.json {
        eprintln!(
            "running {} impact: V0 = {} m/s, beta = {} deg, {}, mesh {} mm / {} mm, c = {} m/s, {} ms",
            scenario.model.name(),
            scenario.impact.v0,
            scenario.impact.beta,
            if scenario.sphere.rigid {
                "rigid sphere".to_string()
            } else {
                format!("G = {} Pa", scenario.sphere.shear_modulus)
            },
            scenario.sphere.mesh_size * 1e3,
            scenario.tank.mesh_size * 1e3,
            scenario.water.sound_speed,
            scenario.duration * 1e3
        );
    }
    let (report, extra) = match scenario.model {
        ModelKind::Cel => {
            let outputs = args.output.as_deref().map(|dir| OutputOptions {
                dir: dir.to_path_buf(),
                movie_interval: args.movie.then_some(args.movie_interval),
            });
            let r = ricochet_solver::cel::run_with_outputs(&scenario, &control, outputs.as_ref())?;
            let files: Vec<String> = r.files.iter().map(|p| p.display().to_string()).collect();
            let extra = vec![
                ("max_leakage_ratio", json!(r.max_leakage_ratio)),
                ("mass_error", json!(r.mass_error)),
                ("files", json!(files)),
            ];
            (r.report, extra)
        }
        ModelKind::Rom => {
            let r = ricochet_solver::run::run(&scenario, &control)?;
            let mut files = Vec::new();
            if let Some(dir) = &args.output {
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                let summary = dir.join("summary.json");
                std::fs::write(&summary, serde_json::to_string_pretty(&summary_json(&r, &[]))?)
                    .with_context(|| format!("writing {}", summary.display()))?;
                let series = dir.join("series.csv");
                std::fs::write(&series, r.series.to_csv()).with_context(|| format!("writing {}", series.display()))?;
                let plot = dir.join("trajectory.svg");
                let title = format!(
                    "ROM: V0 = {} m/s, beta = {} deg: {}",
                    scenario.impact.v0,
                    scenario.impact.beta,
                    r.summary.outcome.name()
                );
                ricochet_solver::output::plots::write_trajectory_svg(
                    &r.series,
                    scenario.effective().initial_kinetic_energy(),
                    &title,
                    &plot,
                )
                .map_err(|e| anyhow::anyhow!("writing {}: {e}", plot.display()))?;
                files = [summary, series, plot]
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
            }
            (r, vec![("files", json!(files))])
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary_json(&report, &extra))?);
        return Ok(());
    }
    let m = &report.summary;
    let opt = |v: Option<f64>, scale: f64| v.map_or("-".to_string(), |x| format!("{:.2}", x * scale));
    println!(
        "outcome            {} (read at {} ms; at the end: {})",
        m.outcome.name(),
        opt(m.outcome_time, 1e3),
        m.final_outcome.map_or("-", |o| o.name())
    );
    println!("energy ratio       {:.4}", m.energy_ratio);
    println!("collision time     {:.2} ms", m.collision_time * 1e3);
    println!("deformation time   {} ms", opt(m.deformation_time, 1e3));
    println!("exit speed         {:.3} m/s", m.exit_speed);
    println!("exit angle         {:.2} deg", m.exit_angle);
    println!("max aspect ratio   {:.3}", m.max_aspect_ratio);
    println!("energy to water    {:.3} J", m.energy_to_water);
    println!(
        "energy balance     {:.2e} of the initial kinetic energy",
        m.energy_balance_error
    );
    println!(
        "stopped            {:?} at {:.2} ms after {} steps, {:.1} s wall, c = {} m/s",
        report.stop_reason,
        m.final_time * 1e3,
        report.steps,
        report.wall_time,
        report.sound_speed
    );
    if let Some(dir) = &args.output {
        println!("outputs in         {}", dir.display());
    }
    Ok(())
}
