//! `ricochet status [SWEEP]`: the sweeps and their progress, from a server or straight from
//! the database.
use clap::Args;
use ricochet_service::store::{Store, SweepSummary};

use super::common;

/// Arguments of `ricochet status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    /// One sweep's id (default: every sweep).
    pub sweep: Option<i64>,
    /// Ask this server.
    #[arg(long, env = "RICOCHET_SERVER", conflicts_with = "database_url")]
    pub server: Option<String>,
    /// Read this database instead of asking a server (default when no --server is given).
    #[arg(long, env = "RICOCHET_DATABASE_URL")]
    pub database_url: Option<String>,
    #[command(flatten)]
    pub auth: common::ClientAuthArgs,
}

fn print(sweeps: &[SweepSummary]) {
    println!(
        "{:>5}  {:<28} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>7} {:>9}",
        "id", "name", "queued", "running", "completed", "retryable", "discarded", "cancelled", "reused", "progress"
    );
    for s in sweeps {
        let c = s.counts;
        let pct = if c.total() == 0 {
            100.0
        } else {
            100.0 * c.finished() as f64 / c.total() as f64
        };
        println!(
            "{:>5}  {:<28} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>7} {:>8.0}%",
            s.id,
            s.name.chars().take(28).collect::<String>(),
            c.queued,
            c.running,
            c.completed,
            c.retryable,
            c.discarded,
            c.cancelled,
            s.reused,
            pct
        );
    }
    for s in sweeps {
        if let Some(line) = s.reference_agreement.sentence() {
            println!("sweep {}: {line}", s.id);
        }
    }
}

/// Runs `ricochet status`.
pub fn run(args: StatusArgs) -> anyhow::Result<()> {
    common::init_tracing("warn");
    common::runtime()?.block_on(async move {
        let sweeps: Vec<SweepSummary> = if let Some(server) = &args.server {
            let base = server.trim_end_matches('/');
            let url = match args.sweep {
                Some(id) => format!("{base}/api/sweeps/{id}"),
                None => format!("{base}/api/sweeps"),
            };
            let resp = args.auth.client()?.get(&url).send().await?;
            let status = resp.status();
            let body = resp.text().await?;
            anyhow::ensure!(
                status.is_success(),
                "{url}: {}",
                super::submit::error_text(status, &body)
            );
            let v: serde_json::Value = serde_json::from_str(&body)?;
            let list = if v.is_array() {
                v
            } else {
                serde_json::Value::Array(vec![v])
            };
            list.as_array()
                .into_iter()
                .flatten()
                .map(summary_from_json)
                .collect::<anyhow::Result<_>>()?
        } else {
            let url = args
                .database_url
                .clone()
                .unwrap_or_else(|| common::DEFAULT_DATABASE_URL.to_owned());
            let store = common::open_store(&url, Default::default(), 2).await?;
            match args.sweep {
                Some(id) => vec![store.sweep(id).await?],
                None => store.list_sweeps().await?,
            }
        };
        print(&sweeps);
        Ok(())
    })
}

fn summary_from_json(v: &serde_json::Value) -> anyhow::Result<SweepSummary> {
    let n = |k: &str| v["counts"][k].as_u64().unwrap_or(0);
    Ok(SweepSummary {
        id: v["id"].as_i64().ok_or_else(|| anyhow::anyhow!("sweep without id"))?,
        name: v["name"].as_str().unwrap_or("").to_owned(),
        priority: v["priority"].as_i64().unwrap_or(0) as i32,
        max_attempts: v["max_attempts"].as_u64().unwrap_or(0) as u32,
        created_at: v["created_at"].as_i64().unwrap_or(0),
        cancelled_at: v["cancelled_at"].as_i64(),
        counts: ricochet_service::store::StateCounts {
            queued: n("queued"),
            running: n("running"),
            completed: n("completed"),
            retryable: n("retryable"),
            discarded: n("discarded"),
            cancelled: n("cancelled"),
        },
        reused: v["reused"].as_u64().unwrap_or(0),
        started_at: v["started_at"].as_i64(),
        finished_at: v["finished_at"].as_i64(),
        compute_time: v["compute_time"].as_f64().unwrap_or(0.0),
        mean_case_time: v["mean_case_time"].as_f64(),
        reference_agreement: ricochet_service::store::ReferenceAgreement {
            with_reference: v["reference_agreement"]["with_reference"].as_u64().unwrap_or(0),
            compared: v["reference_agreement"]["compared"].as_u64().unwrap_or(0),
            agree: v["reference_agreement"]["agree"].as_u64().unwrap_or(0),
        },
    })
}
