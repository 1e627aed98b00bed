//! The README's commands run as written: every `ricochet ...` line of its "A short tour" block
//! and the main job of "The two commands" must exit 0 (and print something). Relative paths
//! into the repository (`sweeps/`, `data/`) are resolved against the checkout; each command
//! runs in a scratch directory, so its `ricochet.db` and `out/` land there.
//!
//! Not run here: `serve`, `submit` and `worker` (long-lived processes, covered by
//! `service_api.rs`, `service_processes.rs` and `service_postgres.rs` with the same flags) and
//! the CEL run (a minute at 6 mm: `readme_cel_example`, ignored).
use std::path::{Path, PathBuf};
use std::process::Command;

use ricochet_e2e::ricochet_bin;

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The lines of the README's fenced block after `heading` that start with `ricochet `.
fn commands_after(heading: &str) -> Vec<String> {
    let text = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let start = text
        .find(heading)
        .unwrap_or_else(|| panic!("README has no `{heading}`"));
    let rest = &text[start..];
    let open = rest.find("```sh\n").expect("a sh block") + 6;
    let close = open + rest[open..].find("```").expect("the block ends");
    rest[open..close]
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("ricochet "))
        .map(|l| l.split(" #").next().unwrap().trim().to_owned())
        .collect()
}

/// Runs `line` (a README command) with the built binary in a scratch directory.
fn run(line: &str) {
    let dir = tempfile::tempdir().unwrap();
    let root = repo();
    let args: Vec<String> = line
        .split_whitespace()
        .skip(1)
        .map(|a| {
            if a.starts_with("sweeps/") || a.starts_with("data/") {
                root.join(a).display().to_string()
            } else {
                a.to_owned()
            }
        })
        .collect();
    let out = Command::new(ricochet_bin())
        .args(&args)
        .current_dir(dir.path())
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "`{line}` failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out.stdout.is_empty(), "`{line}` printed nothing");
}

fn is_long_lived(line: &str) -> bool {
    ["ricochet serve", "ricochet submit", "ricochet worker"]
        .iter()
        .any(|p| line.starts_with(p))
}

fn is_cel_run(line: &str) -> bool {
    line.starts_with("ricochet run") && !line.contains("--model rom")
}

/// The tour's commands are independent (each in its own scratch directory), so they run two
/// at a time, one per core; every one must pass.
#[test]
fn the_readme_tour_runs_as_written() {
    let lines = commands_after("## A short tour");
    assert!(lines.len() >= 8, "the tour has {} commands", lines.len());
    let todo: Vec<&String> = lines.iter().filter(|l| !is_long_lived(l) && !is_cel_run(l)).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                scope.spawn(|| {
                    while let Some(line) = todo.get(next.fetch_add(1, std::sync::atomic::Ordering::Relaxed)) {
                        run(line);
                    }
                })
            })
            .collect();
        for w in workers {
            if let Err(panic) = w.join() {
                std::panic::resume_unwind(panic);
            }
        }
    });
}

#[test]
fn the_readme_main_job_runs() {
    let text = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let main = "cargo run --release -p ricochet-service --bin ricochet -- sweep sweeps/seed-table7.toml";
    assert!(text.contains(main), "the README's main job changed");
    run("ricochet sweep sweeps/seed-table7.toml");
}

/// The tour's CEL run: `cargo test --release -p ricochet-e2e --test readme_examples -- --ignored`.
#[test]
#[ignore]
fn readme_cel_example() {
    for line in commands_after("## A short tour").iter().filter(|l| is_cel_run(l)) {
        run(line);
    }
}

#[test]
fn paths_in_the_tour_exist() {
    for line in commands_after("## A short tour") {
        for a in line
            .split_whitespace()
            .filter(|a| a.starts_with("sweeps/") || a.starts_with("data/"))
        {
            assert!(Path::new(&repo().join(a)).exists(), "`{line}`: {a} does not exist");
        }
    }
}
