//! `ricochet diagnose --measured FILE [--model rom|cel] [--json] [--report DIR]`: what the
//! model gets wrong against measured impacts, the cause (or two, by forward selection), the
//! impacts the robust likelihood treats as outliers, and the gain.
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use ricochet_service::lease::QueuePolicy;
use ricochet_service::model::ModelRegistry;
use ricochet_service::queue_forward::QueueForward;
use ricochet_service::worker::{WorkerConfig, WorkerPool};
use ricochet_solver::diagnosis::{
    CachedForward, DiagnoseOptions, ErrorModel, LocalForward, MeasuredData, diagnose, write_report,
};
use ricochet_solver::scenario::{ModelKind, Scenario};

use super::common;

/// Lease of a forward run on the queue (renewed by heartbeats while it runs).
const QUEUE_LEASE: std::time::Duration = std::time::Duration::from_secs(30);

/// Arguments of `ricochet diagnose`.
#[derive(Debug, Args)]
pub struct DiagnoseArgs {
    /// Measured impacts (CSV; format in data/measured/README.md).
    #[arg(long)]
    pub measured: PathBuf,
    /// The impact model: `rom` (milliseconds per impact) or `cel` (minutes).
    #[arg(long, default_value = "rom", value_parser = ["rom", "cel"])]
    pub model: String,
    /// A base scenario (TOML) for everything the data does not set.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Candidate extensions (comma-separated; default: every one the model implements).
    #[arg(long, value_delimiter = ',')]
    pub candidates: Vec<String>,
    /// Cross-validation folds.
    #[arg(long, default_value_t = 4)]
    pub folds: usize,
    /// Most causes the forward selection names (1 = the best single cause only).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..=4))]
    pub max_causes: u64,
    /// Residual law: `student-t` (nu = 4, robust to the odd impact) or `gaussian`.
    #[arg(long, default_value = "student-t", value_parser = ["student-t", "gaussian"])]
    pub errors: String,
    /// Take the recorded V0 and beta as exact (no propagation of `v0_sigma`/`beta_sigma`).
    #[arg(long)]
    pub exact_conditions: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write a Markdown summary and SVG residual plots here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Run every forward run as a case on this queue (`sqlite://FILE` or
    /// `postgres://USER@HOST/DB`) instead of in this
    /// process: workers on other hosts pulling from it share the work, and stored results of
    /// identical runs are reused.
    #[arg(long)]
    pub queue: Option<String>,
    /// In-process worker slots on the queue (default: one per core; 0 = rely on
    /// `ricochet worker` processes elsewhere). Only with `--queue`.
    #[arg(long)]
    pub workers: Option<usize>,
}

/// The base scenario of a diagnosis (or of synthetic data): the TOML file if given, else the
/// default scenario, with the model `model` (`rom` or `cel`).
pub fn base_scenario(path: Option<&std::path::Path>, model: &str) -> anyhow::Result<Scenario> {
    let mut base = match path {
        Some(p) => {
            Scenario::from_toml_str(&std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?)
                .with_context(|| format!("scenario {}", p.display()))?
        }
        None => Scenario::default(),
    };
    base.model = if model == "cel" { ModelKind::Cel } else { ModelKind::Rom };
    Ok(base)
}

/// Runs `ricochet diagnose`.
pub fn run(args: DiagnoseArgs) -> anyhow::Result<()> {
    let data = MeasuredData::from_path(&args.measured)?;
    let base = base_scenario(args.scenario.as_deref(), &args.model)?;
    let mut options = DiagnoseOptions::for_model(base.model);
    options.folds = args.folds;
    if !args.candidates.is_empty() {
        options.candidates = args.candidates.clone();
    }
    options.max_causes = args.max_causes as usize;
    if args.errors == "gaussian" {
        options.errors = ErrorModel::Gaussian;
    }
    options.condition_errors = !args.exact_conditions;
    if !args.json {
        eprintln!(
            "diagnosing {} impacts from {} with the {} model; candidates: {}",
            data.impacts.len(),
            args.measured.display(),
            base.model.name(),
            options.candidates.join(", ")
        );
    }
    let started = std::time::Instant::now();
    // Forward runs handed to a model (the rest were identical to an earlier one and reused).
    let (d, computed) = match &args.queue {
        None => {
            let forward = CachedForward::new(LocalForward::default());
            let d = diagnose(&forward, &base, &data, &options)?;
            (d, forward.computed())
        }
        Some(url) => {
            let runtime = common::runtime()?;
            let store = runtime.block_on(common::open_store(url, QueuePolicy::default(), 4))?;
            let models = Arc::new(ModelRegistry::standard());
            let slots = args.workers.unwrap_or_else(common::cores);
            let pool = (slots > 0).then(|| {
                let _guard = runtime.enter();
                WorkerPool::start(store.clone(), models.clone(), WorkerConfig::new(slots, QUEUE_LEASE))
            });
            let name = format!("diagnose {}", args.measured.display());
            let mut forward = QueueForward::new(store, runtime.handle().clone(), models, &name);
            if let Some(pool) = &pool {
                forward = forward.waking(pool.waker());
            }
            let forward = CachedForward::new(forward);
            let d = diagnose(&forward, &base, &data, &options);
            let computed = forward.computed();
            if let Some(pool) = pool {
                runtime.block_on(pool.shutdown());
            }
            (d?, computed)
        }
    };
    if let Some(dir) = &args.report {
        write_report(&d, &data, dir).with_context(|| format!("writing the report to {}", dir.display()))?;
    }
    if args.json {
        let mut v = serde_json::to_value(&d)?;
        v["wall_time"] = serde_json::json!(started.elapsed().as_secs_f64());
        v["forward_runs_computed"] = serde_json::json!(computed);
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!("{}", d.verdict);
    println!(
        "{:<20} {:>10} {:>10} {:>12} {:>10}  parameters",
        "model", "NLL", "dBIC", "held-out", "explains"
    );
    println!(
        "{:<20} {:>10.1} {:>10} {:>12.1} {:>10}",
        "baseline", d.baseline.nll, "-", d.baseline.heldout_nll, "-"
    );
    for c in &d.candidates {
        let params: Vec<String> = c
            .parameters
            .iter()
            .map(|p| format!("{}={:.4}", p.name, p.value))
            .collect();
        println!(
            "{:<20} {:>10.1} {:>10.1} {:>12.1} {:>10}  {}",
            c.name,
            c.score.nll,
            c.delta_bic,
            c.score.heldout_nll,
            if c.explains { "yes" } else { "no" },
            params.join(" ")
        );
    }
    for (k, step) in d.selection.iter().enumerate().skip(1) {
        println!(
            "step {}: with {} -> added {}",
            k + 1,
            step.extends.join(" + "),
            step.added.as_deref().unwrap_or("none")
        );
        for c in &step.candidates {
            println!(
                "  + {:<18} {:>10.1} {:>10.1} {:>12.1} {:>10}",
                c.name,
                c.score.nll,
                c.delta_bic,
                c.score.heldout_nll,
                if c.explains { "yes" } else { "no" }
            );
        }
    }
    let failed = d.failed_sigma_points();
    if !failed.is_empty() {
        println!(
            "sigma points the model could not run (left out of the condition errors): {}",
            failed.join(", ")
        );
    }
    if d.outliers.is_empty() {
        println!("outliers: none");
    } else {
        for o in &d.outliers {
            println!(
                "outlier: line {} (V0 {:.2} m/s, beta {:.1} deg): residual {:.1} sigma, weight {:.3}{}",
                o.line,
                o.v0,
                o.beta,
                o.residual,
                o.weight,
                if o.near_threshold { ", near a threshold" } else { "" }
            );
        }
    }
    println!(
        "held-out RMS residual: baseline {:.2}, chosen {:.2} sigma ({} forward runs, {computed} computed, {:.1} s)",
        d.gain.before,
        d.gain.after,
        d.forward_runs,
        started.elapsed().as_secs_f64()
    );
    if let Some(dir) = &args.report {
        println!("report: {}", dir.join("summary.md").display());
    }
    Ok(())
}
