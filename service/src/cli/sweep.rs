//! `ricochet sweep FILE`: run a sweep on the embedded default queue (an SQLite file) with
//! in-process workers, show a progress bar, then print the results table and the phase
//! map, and write the phase maps as SVG. A second run of the same file reuses every result.
//! Cases that carry a reference outcome show it beside the computed one, and the count of
//! agreements closes the table ("9/9 agree with the reference"); a collision time whose run
//! ended in contact is printed as a lower bound (">=").
//!
//! A design study (a sweep with a `[throw]` table) prints its designs ranked by skip count
//! and names the best, and writes its design maps (the best skip count over v0 x beta and
//! over the design axes that vary) instead of the per-stiffness phase maps.
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::Args;
use ricochet_service::design;
use ricochet_service::model::{ModelRegistry, stiffness_label};
use ricochet_service::phase_map::{self, Metric, Stiffness};
use ricochet_service::store::{CaseRow, ReferenceAgreement, Store};
use ricochet_service::sweep::{self, Limits};
use ricochet_service::worker::WorkerPool;

use super::common::{self, LimitArgs, QueueArgs};

/// Arguments of `ricochet sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep file (TOML; JSON if it ends in .json), e.g. sweeps/seed-table7.toml.
    pub file: PathBuf,
    /// The queue's database.
    #[arg(long, env = "RICOCHET_DATABASE_URL", default_value = common::DEFAULT_DATABASE_URL)]
    pub database_url: String,
    /// Worker slots (default: one per core).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Folder for the SVG phase maps.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Rows of a design study's ranked table printed (a sweep with a `[throw]` table).
    #[arg(long, default_value_t = 15)]
    pub top: usize,
    #[command(flatten)]
    pub queue: QueueArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Runs `ricochet sweep`.
pub fn run(args: SweepArgs) -> anyhow::Result<()> {
    common::init_tracing("warn");
    let models = Arc::new(ModelRegistry::standard());
    let value = common::read_sweep_value(&args.file)?;
    let slots = args.workers.unwrap_or_else(common::cores).max(1);
    let limits = Limits {
        cost: args.limits.limits(slots)?,
        ..Limits::default()
    };
    let validated =
        sweep::validate(&value, &models, &limits).map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?;
    common::runtime()?.block_on(async move {
        let store = common::open_store(&args.database_url, args.queue.policy()?, 16).await?;
        let created = store.create_sweep(&validated, store.now_ms()).await?;
        println!(
            "sweep {} \"{}\": {} cases ({} reused from earlier runs), database {}",
            created.id, validated.spec.name, created.cases, created.reused, args.database_url
        );
        run_sweep(store, models, created.id, &validated.spec.name, &args).await
    })
}

async fn run_sweep<S: Store>(
    store: S,
    models: Arc<ModelRegistry>,
    id: i64,
    name: &str,
    args: &SweepArgs,
) -> anyhow::Result<()> {
    let slots = args.workers.unwrap_or_else(common::cores).max(1);
    let mut config = args.queue.worker_config(slots)?;
    config.limits = args.limits.limits(slots)?;
    let pool = WorkerPool::start(store.clone(), models, config);
    let total = store.sweep(id).await?.counts.total();
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} cases  {msg}")?
            .progress_chars("=> "),
    );
    let started = Instant::now();
    let signal = common::shutdown_signal();
    tokio::pin!(signal);
    let interrupted = loop {
        let s = store.sweep(id).await?;
        bar.set_position(s.counts.finished());
        bar.set_message(format!(
            "running {}  retryable {}  discarded {}",
            s.counts.running, s.counts.retryable, s.counts.discarded
        ));
        if s.counts.finished() == s.counts.total() {
            break false;
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_millis(100)) => {}
            _ = &mut signal => break true,
        }
    };
    bar.finish_and_clear();
    if interrupted {
        let c = store.cancel_sweep(id, store.now_ms()).await?;
        pool.shutdown().await;
        anyhow::bail!(
            "interrupted: sweep {id} cancelled ({} queued cases cancelled, {} running stopped)",
            c.cancelled,
            c.stopping
        );
    }
    pool.shutdown().await;
    let wall = started.elapsed().as_secs_f64();
    let summary = store.sweep(id).await?;
    let cases = store.cases(id).await?;
    // A design study (cases that are throws) is ranked; an impact sweep (any model, also the
    // synthetic one, whose scenario is not the solver's) is tabulated.
    let rows = store.design_rows(id).await?;
    let throws = rows.iter().any(|r| r.throw.is_some());
    let points = if throws {
        design::points(&cases, &rows).map_err(anyhow::Error::msg)?
    } else {
        Vec::new()
    };
    if !throws {
        print_table(&cases);
    }
    if let Some(line) = ReferenceAgreement::of(&cases).sentence() {
        println!("{line}");
    }
    println!();
    std::fs::create_dir_all(&args.out)?;
    let slug: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' })
        .collect();
    let mut written = Vec::new();
    if throws {
        // A design study: the ranked designs and the maps of the best skip count.
        let ranking = design::rank(id, name, &points, "skip_count", design::Order::Desc, args.top)?;
        println!(
            "designs ranked by skip count ({} of {} shown):",
            ranking.rows.len(),
            ranking.ranked
        );
        print!("{}", design::ranking_text(&ranking));
        println!();
        for (x, y) in design::map_pairs(&ranking.varying) {
            let map = design::design_map(id, name, &points, "skip_count", &x, &y)?;
            let path = args.out.join(format!("{slug}-skip_count-{x}-{y}.svg"));
            std::fs::write(&path, design::design_map_svg(&map))?;
            written.push(path);
        }
    }
    let mut stiffnesses: Vec<(f64, String)> = Vec::new();
    for c in &cases {
        let l = stiffness_label(c.shear_modulus, c.rigid);
        if !stiffnesses.iter().any(|s| s.1 == l) {
            stiffnesses.push((c.shear_modulus.unwrap_or(f64::INFINITY), l));
        }
    }
    stiffnesses.sort_by(|a, b| a.0.total_cmp(&b.0));
    // A design study's cases share (V0, beta, stiffness) cells; its maps are the design maps.
    for (_, label) in stiffnesses.iter().filter(|_| !throws) {
        let sel = if label == "rigid" {
            Stiffness::Rigid
        } else {
            Stiffness::ShearModulus(label.parse()?)
        };
        let outcome = phase_map::build(id, name, &cases, Metric::Outcome, sel)?;
        println!("{}", phase_map::to_text(&outcome));
        for m in Metric::ALL {
            let map = phase_map::build(id, name, &cases, m, sel)?;
            let path = args.out.join(format!("{slug}-{label}-{}.svg", m.as_str()));
            std::fs::write(&path, phase_map::to_svg(&map))?;
            written.push(path);
        }
    }
    let c = summary.counts;
    println!(
        "{} cases: {} completed ({} reused), {} discarded; compute {:.2} s, wall {:.2} s with {} worker(s)",
        c.total(),
        c.completed,
        summary.reused,
        c.discarded,
        summary.compute_time,
        wall,
        args.workers.unwrap_or_else(common::cores)
    );
    println!(
        "phase maps written: {}",
        written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if c.discarded > 0 {
        for k in cases.iter().filter(|k| k.error.is_some() && k.metrics.is_none()) {
            eprintln!(
                "case {} (v0 {} m/s, beta {} deg): {}",
                k.id,
                k.v0,
                k.beta,
                k.error.as_deref().unwrap_or("")
            );
        }
        anyhow::bail!("{} case(s) of sweep {id} were discarded", c.discarded);
    }
    Ok(())
}

fn print_table(cases: &[CaseRow]) {
    let f = |x: Option<f64>, scale: f64, w: usize| {
        x.map_or_else(|| format!("{:>w$}", "-"), |x| format!("{:>w$.3}", x * scale))
    };
    let with_reference = cases.iter().any(|c| c.reference_outcome.is_some());
    println!(
        "{:>5} {:>8} {:>6} {:>10} {:<10} {:<12} {}{:>8} {:>9} {:>8} {:>8} {:>8} {:>7} {:>8}",
        "case",
        "V0 m/s",
        "beta",
        "G Pa",
        "state",
        "outcome",
        if with_reference {
            format!("{:<21}", "reference")
        } else {
            String::new()
        },
        "E_ratio",
        "t_c ms",
        "t_d ms",
        "exit m/s",
        "exit deg",
        "aspect",
        "wall s"
    );
    for c in cases {
        let m = c.metrics.as_ref();
        let reference = if with_reference {
            let mark = match c.agrees_with_reference {
                Some(true) => "agrees",
                Some(false) => "DIFFERS",
                None => "",
            };
            format!("{:<12} {mark:<7} ", c.reference_outcome.map_or("-", |o| o.name()))
        } else {
            String::new()
        };
        let censored = m.is_some_and(|m| m.collision_time_censored);
        let t_c = f(m.and_then(|m| m.collision_time), 1e3, 7);
        println!(
            "{:>5} {:>8} {:>6} {:>10} {:<10} {:<12} {}{} {}{} {} {} {} {} {}{}",
            c.id,
            c.v0,
            c.beta,
            stiffness_label(c.shear_modulus, c.rigid),
            c.state.as_str(),
            m.map_or("-", |m| m.outcome.name()),
            reference,
            f(m.and_then(|m| m.energy_ratio), 1.0, 8),
            if censored { ">=" } else { "  " },
            t_c,
            f(m.and_then(|m| m.deformation_time), 1e3, 8),
            f(m.and_then(|m| m.exit_speed), 1.0, 8),
            f(m.and_then(|m| m.exit_angle), 1.0, 8),
            f(m.and_then(|m| m.max_aspect_ratio), 1.0, 7),
            f(c.wall_time, 1.0, 8),
            if c.reused { "  (reused)" } else { "" }
        );
    }
}
