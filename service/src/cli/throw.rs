//! `ricochet throw [SCENARIO] [flags]`: one ball followed from its first impact through every
//! skip and flight (the reduced-order model, [`ricochet_solver::throw`]); prints the table of
//! impacts and the throw's totals (or, with `--json`, the report as JSON on stdout), and writes
//! `throw.json`, `skips.csv` and `trajectory.svg` into `--output DIR`.
//!
//! The scenario flags are those of `ricochet run`. The model is the ROM unless the CEL is
//! asked for by name, with `--model cel` or `model = "cel"` in the scenario file: then every
//! impact is a CEL run and the deformable ball flies between them
//! ([`ricochet_solver::throw::cel`]; minutes per impact, not milliseconds). The default
//! scenario's model (`cel`) does not count as asking.
use anyhow::Context;
use clap::Args;
use ricochet_solver::run::RunControl;
use ricochet_solver::throw::{AirDrag, DesignStudy, ThrowReport, ThrowSpec, throw, trajectory_svg};

use super::run::{RunArgs, scenario_from_args};

/// Arguments of `ricochet throw`.
#[derive(Debug, Args)]
pub struct ThrowArgs {
    /// The scenario and its flags, as `ricochet run`.
    #[command(flatten)]
    pub run: RunArgs,
    /// Spin at release about z (rad/s; positive counter-clockwise seen from +z, i.e.
    /// backspin for a ball moving in +x).
    #[arg(long, allow_negative_numbers = true)]
    pub spin: Option<f64>,
    /// Most skips followed.
    #[arg(long, default_value_t = 100)]
    pub max_skips: usize,
    /// Quadratic air drag in flight, with this drag coefficient (e.g. 0.47); air 1.2 kg/m^3.
    #[arg(long, allow_negative_numbers = true)]
    pub air_drag: Option<f64>,
    /// Run a design study file instead of one throw (e.g. `sweeps/design-study-rom.toml`):
    /// prints the ranked table and the best design; `--output` gets `study.json`,
    /// `ranking.csv` and the phase map.
    #[arg(long)]
    pub study: Option<std::path::PathBuf>,
    /// The two axes of the study's phase map, `X,Y` (axis names of the study file).
    #[arg(long, default_value = "v0,beta")]
    pub phase_map: String,
    /// Rows of the ranked table printed.
    #[arg(long, default_value_t = 15)]
    pub top: usize,
}

/// Runs `ricochet throw`.
pub fn run(args: ThrowArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.study {
        return run_study(path, &args);
    }
    let mut scenario = scenario_from_args(&args.run)?;
    scenario.model = if asks_for_cel(&args.run)? {
        ricochet_solver::scenario::ModelKind::Cel
    } else {
        ricochet_solver::scenario::ModelKind::Rom
    };
    if let Some(w) = args.spin {
        scenario.impact.spin = w;
    }
    scenario.validate().context("invalid scenario")?;
    let spec = ThrowSpec {
        max_skips: args.max_skips,
        air_drag: args.air_drag.map(|cd| AirDrag {
            drag_coefficient: cd,
            ..AirDrag::default()
        }),
        ..ThrowSpec::default()
    };
    let report = throw(&scenario, &spec, &RunControl::default())?;
    if let Some(dir) = &args.run.output {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        std::fs::write(dir.join("throw.json"), serde_json::to_string_pretty(&report)?)?;
        std::fs::write(dir.join("skips.csv"), report.to_csv())?;
        std::fs::write(dir.join("trajectory.svg"), trajectory_svg(&report))?;
    }
    if args.run.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", table(&report));
    }
    Ok(())
}

/// Whether the CEL is asked for by name: `--model cel`, or (without `--model`) a scenario
/// file whose top-level `model` is `"cel"`.
fn asks_for_cel(args: &RunArgs) -> anyhow::Result<bool> {
    if let Some(m) = &args.model {
        return Ok(m == "cel");
    }
    let Some(path) = &args.scenario else {
        return Ok(false);
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let model = if path.extension().is_some_and(|e| e == "json") {
        let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        v.get("model").and_then(|m| m.as_str()).map(str::to_string)
    } else {
        let v: toml::Table = toml::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        v.get("model").and_then(|m| m.as_str()).map(str::to_string)
    };
    Ok(model.as_deref() == Some("cel"))
}

/// The human-readable table of a throw.
pub fn table(r: &ThrowReport) -> String {
    let mut out = String::from(
        "  #   x (m)  speed (m/s)  angle (deg)  outcome       exit (m/s)  exit (deg)  t_c (ms)  spacing (m)\n",
    );
    for s in &r.impacts {
        out.push_str(&format!(
            "{:>3} {:>7.3} {:>12.2} {:>12.2}  {:<12} {:>10.2} {:>11.2} {:>9.2} {:>12}\n",
            s.index,
            s.x_contact,
            s.impact_speed,
            s.impact_angle,
            s.outcome.name(),
            s.exit_speed,
            s.exit_angle,
            1e3 * s.collision_time,
            s.spacing.map_or("-".to_string(), |d| format!("{d:.3}")),
        ));
    }
    out.push_str(&format!(
        "skips {}  range {:.3} m  ends {:?}  energy left {:.1} %  to water {:.3} J  dissipated {:.3} J  \
         vibration dropped {:.3} J  air drag {:.3} J{}  balance error {:.1e}  ({:.1} ms)\n",
        r.skip_count,
        r.range,
        r.end,
        100.0 * r.energy_left,
        r.water_energy,
        r.dissipation,
        r.vibration_dropped,
        r.air_drag_work,
        if r.scenario.model == ricochet_solver::scenario::ModelKind::Cel {
            format!(
                "  interface {:.3} J  dissipated in flight {:.3} J  CEL balance residuals {:.3} J  \
                 flights {:.1} s of the wall time",
                r.interface_work, r.flight_dissipation, r.impact_energy_error, r.flight_wall_time
            )
        } else {
            String::new()
        },
        r.balance_error,
        1e3 * r.wall_time
    ));
    out
}

/// `ricochet throw --study FILE`: every case of the study, ranked.
fn run_study(path: &std::path::Path, args: &ThrowArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let study = DesignStudy::from_toml_str(&text).with_context(|| format!("in {}", path.display()))?;
    let (x, y) = args
        .phase_map
        .split_once(',')
        .context("--phase-map: expected two axis names `X,Y`")?;
    let report = study
        .run(&RunControl::default())
        .with_context(|| format!("in {}", path.display()))?;
    let map = report.phase_map_svg(x.trim(), y.trim())?;
    if let Some(dir) = &args.run.output {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        std::fs::write(dir.join("study.json"), serde_json::to_string_pretty(&report)?)?;
        std::fs::write(dir.join("ranking.csv"), report.ranking_csv())?;
        std::fs::write(dir.join(format!("phase-map-{}-{}.svg", x.trim(), y.trim())), map)?;
    }
    if args.run.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "{}: {} throws in {:.1} s, ranked by {}",
        study.name,
        report.rows.len(),
        report.wall_time,
        study.metric
    );
    print!("{}", report.ranking_table(args.top));
    if let Some(&best) = report.ranking().first() {
        let r = &report.rows[best];
        let named: Vec<String> = ricochet_solver::throw::study::AXES
            .iter()
            .zip(&r.case.values)
            .filter_map(|(a, v)| v.map(|v| format!("{a} = {v}")))
            .collect();
        println!(
            "best design: {} ball, {}: {} skips over {:.2} m",
            r.case.geometry,
            named.join(", "),
            r.skip_count,
            r.range
        );
    }
    Ok(())
}
