//! The `ricochet` binary answers `--help` with every subcommand, and refuses bad database
//! URLs and worker flags by name. The binary: [`ricochet_e2e::ricochet_bin`], as in every
//! end-to-end test.
use std::process::Command;

use ricochet_e2e::ricochet_bin;

#[test]
fn help_lists_the_subcommands() {
    let out = Command::new(ricochet_bin()).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for sub in ["sweep", "serve", "worker", "submit", "status"] {
        assert!(text.contains(sub), "`ricochet --help` lacks {sub}:\n{text}");
    }
}

/// `ricochet worker` and `ricochet serve` refuse a database URL that names no backend,
/// naming the flag and the forms they take, and `worker` refuses bad batch flags, naming
/// each flag; none of them starts.
#[test]
fn bad_database_urls_and_worker_flags_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let db = format!("sqlite://{}", dir.path().join("q.db").display());
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["worker", "--database-url", "mysql://u@h/db", "--idle-exit", "0.1"],
            &["--database-url", "mysql://u@h/db", "postgres://"],
        ),
        (
            vec!["serve", "--bind", "127.0.0.1:0", "--database-url", "ricochet.db"],
            &["--database-url", "sqlite://FILE"],
        ),
        (
            vec!["worker", "--database-url", &db, "--idle-exit=-1"],
            &["--idle-exit", "-1"],
        ),
        (
            vec!["worker", "--database-url", &db, "--max-cases", "0"],
            &["--max-cases", "at least 1"],
        ),
    ];
    for (args, wanted) in cases {
        let out = Command::new(ricochet_bin())
            .args(&args)
            .env("RUST_LOG", "off")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail; stderr:\n{err}");
        for w in wanted {
            assert!(err.contains(w), "{args:?}: stderr lacks {w:?}:\n{err}");
        }
    }
}
