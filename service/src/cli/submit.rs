//! `ricochet submit FILE --server URL`: send a sweep file to a server, optionally waiting
//! for it to finish.
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use serde_json::Value;

use super::common;

/// Arguments of `ricochet submit`.
#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The sweep file (TOML; JSON if it ends in .json).
    pub file: PathBuf,
    /// The server's base URL.
    #[arg(long, env = "RICOCHET_SERVER", default_value = "http://127.0.0.1:8080")]
    pub server: String,
    /// Wait for the sweep to finish, with a progress bar.
    #[arg(long)]
    pub wait: bool,
    #[command(flatten)]
    pub auth: common::ClientAuthArgs,
}

/// Tries of a submission whose connection fails (same Idempotency-Key each time).
const SUBMIT_TRIES: u64 = 3;

/// The message of an API error body, or the raw text.
pub fn error_text(status: reqwest::StatusCode, body: &str) -> String {
    serde_json::from_str::<Value>(body)
        .ok()
        .and_then(|v| v["error"]["message"].as_str().map(str::to_owned))
        .map_or_else(|| format!("HTTP {status}: {body}"), |m| format!("HTTP {status}: {m}"))
}

/// Runs `ricochet submit`.
pub fn run(args: SubmitArgs) -> anyhow::Result<()> {
    common::init_tracing("warn");
    let value = common::read_sweep_value(&args.file)?;
    let base = args.server.trim_end_matches('/').to_owned();
    common::runtime()?.block_on(async move {
        let client = args.auth.client()?;
        // One key for every try: a submission the server committed before the connection
        // broke is found again, not made twice.
        let key = hex::encode(rand::random::<[u8; 16]>());
        let mut tries = 0;
        let resp = loop {
            tries += 1;
            match client
                .post(format!("{base}/api/sweeps"))
                .header("idempotency-key", &key)
                .json(&value)
                .send()
                .await
            {
                Ok(r) => break r,
                Err(e) if tries < SUBMIT_TRIES && (e.is_connect() || e.is_timeout() || e.is_request()) => {
                    eprintln!("POST {base}/api/sweeps: {e}; trying again with the same Idempotency-Key");
                    tokio::time::sleep(Duration::from_millis(500 * tries)).await;
                }
                Err(e) => return Err(e).with_context(|| format!("POST {base}/api/sweeps")),
            }
        };
        let status = resp.status();
        let body = resp.text().await?;
        if !status.is_success() {
            anyhow::bail!("{}: {}", args.file.display(), error_text(status, &body));
        }
        let v: Value = serde_json::from_str(&body)?;
        let id = v["id"].as_i64().context("the server's answer has no sweep id")?;
        println!(
            "{} sweep {id} ({}): {} cases, {} reused; {base}/sweeps/{id}",
            if v["replayed"] == true {
                "found already submitted"
            } else {
                "submitted"
            },
            v["name"].as_str().unwrap_or(""),
            v["cases"],
            v["reused"]
        );
        if args.wait {
            let total = v["cases"].as_u64().unwrap_or(0);
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {msg}")?.progress_chars("=> "),
            );
            loop {
                let s: Value = client
                    .get(format!("{base}/api/sweeps/{id}"))
                    .send()
                    .await?
                    .error_for_status()?
                    .json()
                    .await?;
                let c = &s["counts"];
                bar.set_position(
                    c["completed"].as_u64().unwrap_or(0)
                        + c["discarded"].as_u64().unwrap_or(0)
                        + c["cancelled"].as_u64().unwrap_or(0),
                );
                bar.set_message(format!("running {} retryable {}", c["running"], c["retryable"]));
                if s["status"] == "finished" || s["status"] == "cancelled" {
                    bar.finish_and_clear();
                    println!(
                        "sweep {id} {}: completed {} (reused {}), discarded {}, cancelled {}",
                        s["status"].as_str().unwrap_or(""),
                        c["completed"],
                        s["reused"],
                        c["discarded"],
                        c["cancelled"]
                    );
                    break;
                }
                tokio::time::sleep(Duration::from_millis(500)).await;
            }
        }
        Ok(())
    })
}
