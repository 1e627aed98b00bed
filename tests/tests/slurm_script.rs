//! The Slurm batch script `sweeps/slurm/ricochet-workers.sbatch`, run by bash outside Slurm
//! with a stand-in `ricochet` that prints its arguments: the lease and backoff it passes
//! are the queue's defaults (one value for the script, `serve`, `worker` and `sweep`); its
//! `IDLE_EXIT` check refuses a value not above the lease plus the longest backoff, and
//! settings that are not positive numbers; the slots follow `SLURM_CPUS_PER_TASK`; and it
//! asks Slurm for 1 CPU per task by default (a size every node has).
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ricochet_service::lease::QueuePolicy;

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../sweeps/slurm/ricochet-workers.sbatch")
}

/// Runs the script with `env` and a stand-in binary in `dir`.
fn run(dir: &Path, env: &[(&str, &str)]) -> Output {
    let stub = dir.join("ricochet");
    std::fs::write(&stub, "#!/usr/bin/env bash\necho \"ARGS $*\"\n").unwrap();
    std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755)).unwrap();
    let mut cmd = Command::new("bash");
    cmd.arg(script())
        .env_remove("IDLE_EXIT")
        .env_remove("LEASE_SECONDS")
        .env_remove("BACKOFF_SECONDS")
        .env_remove("MAX_ATTEMPTS")
        .env_remove("MAX_CASES")
        .env_remove("SLURM_CPUS_PER_TASK")
        .env("RICOCHET_DATABASE_URL", "postgres://nobody@127.0.0.1:9/none")
        .env("RICOCHET_BIN", &stub);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

/// The value after `flag` in the stand-in's argument line.
fn flag(out: &Output, flag: &str) -> String {
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("ARGS "))
        .unwrap_or_else(|| panic!("no worker run: {text}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let i = words
        .iter()
        .position(|w| *w == flag)
        .unwrap_or_else(|| panic!("{flag} missing: {line}"));
    words[i + 1].to_string()
}

#[test]
fn script_passes_the_queue_defaults_and_checks_idle_exit() {
    let dir = tempfile::tempdir().unwrap();
    let policy = QueuePolicy::default();
    let out = run(dir.path(), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lease: f64 = flag(&out, "--lease-seconds").parse().unwrap();
    assert_eq!(
        lease,
        policy.lease.as_secs_f64(),
        "the script's lease differs from serve's"
    );
    let backoff: f64 = flag(&out, "--backoff-seconds").parse().unwrap();
    assert_eq!(backoff, policy.backoff_base.as_secs_f64());
    assert_eq!(flag(&out, "--slots"), "1");
    // Lease 30 + longest backoff 5 * 2^(3 - 2) = 40 s with the defaults.
    let longest = lease + backoff * 2.0;
    let below = format!("{}", longest - 1.0);
    let out = run(dir.path(), &[("IDLE_EXIT", &below)]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("IDLE_EXIT") && err.contains("must exceed"), "{err}");
    assert!(out.stdout.is_empty() || !String::from_utf8_lossy(&out.stdout).contains("ARGS"));
    let above = format!("{}", longest + 1.0);
    let out = run(dir.path(), &[("IDLE_EXIT", &above)]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(flag(&out, "--idle-exit"), above);
    // More attempts, longer backoffs: 5 * 2^3 = 40 s, so 300 s is still enough and 60 is not.
    let out = run(dir.path(), &[("MAX_ATTEMPTS", "5"), ("IDLE_EXIT", "60")]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    for (name, bad) in [("IDLE_EXIT", "5m"), ("LEASE_SECONDS", "0"), ("MAX_CASES", "-1")] {
        let out = run(dir.path(), &[(name, bad)]);
        assert_eq!(out.status.code(), Some(2), "{name}={bad} accepted");
        assert!(String::from_utf8_lossy(&out.stderr).contains(name));
    }
    let out = run(dir.path(), &[("SLURM_CPUS_PER_TASK", "2")]);
    assert_eq!(flag(&out, "--slots"), "2");
}

#[test]
fn script_asks_for_one_cpu_per_task_by_default() {
    let text = std::fs::read_to_string(script()).unwrap();
    let cpus: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("#SBATCH --cpus-per-task="))
        .collect();
    assert_eq!(cpus, ["1"], "the default must fit every node");
    let bash = Command::new("bash").arg("-n").arg(script()).output().unwrap();
    assert!(bash.status.success(), "{}", String::from_utf8_lossy(&bash.stderr));
}
