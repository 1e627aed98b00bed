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

/// Runs `line` (a README command) with the built binary in a scratch directory, on one
/// thread (the tour's commands run side by side).
fn run(line: &str) {
    run_with(line, Some(1));
}

/// [`run`] with `threads` worker threads (`None`: the machine's cores).
fn run_with(line: &str, threads: Option<usize>) {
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
    let mut cmd = Command::new(ricochet_bin());
    cmd.args(&args).current_dir(dir.path());
    if let Some(n) = threads {
        cmd.env("RAYON_NUM_THREADS", n.to_string());
    }
    let out = cmd.output().unwrap();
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

/// The tour's diagnosis, by far its longest command (tens of seconds; the rest take a few
/// seconds together).
fn is_diagnosis(line: &str) -> bool {
    line.starts_with("ricochet diagnose ")
}

/// The tour's commands are independent (each in its own scratch directory), so they run side
/// by side: the diagnosis on every core, the others one at a time on one thread beside it;
/// every one must pass.
#[test]
fn the_readme_tour_runs_as_written() {
    let lines = commands_after("## A short tour");
    assert!(lines.len() >= 8, "the tour has {} commands", lines.len());
    let todo: Vec<&String> = lines.iter().filter(|l| !is_long_lived(l) && !is_cel_run(l)).collect();
    let (long, short): (Vec<&String>, Vec<&String>) = todo.iter().partition(|l| is_diagnosis(l));
    std::thread::scope(|scope| {
        let workers = vec![
            scope.spawn(|| long.iter().for_each(|l| run_with(l, None))),
            scope.spawn(|| short.iter().for_each(|l| run(l))),
        ];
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
