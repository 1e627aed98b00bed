//! End-to-end: `ricochet probe critical-angle` with the ROM (milliseconds per throw) finds
//! the rigid sphere's critical angle near the seed's equation 1 and rejects a bad bracket.
//!
//! The binary: [`ricochet_e2e::ricochet_bin`] (built if stale, or `$RICOCHET_BIN`).
use std::process::Command;

fn probe(args: &[&str]) -> std::process::Output {
    Command::new(ricochet_e2e::ricochet_bin())
        .args(["probe", "critical-angle"])
        .args(args)
        .output()
        .expect("running ricochet")
}

/// One line per specific gravity ends the table: `s  eq1  lo-hi  ratio  (N runs, T s)`.
#[test]
fn rom_critical_angle_follows_equation_1() {
    let out = probe(&["--model", "rom", "--specific-gravity", "2", "--tolerance", "0.1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("2.00"))
        .unwrap_or_else(|| panic!("no line for s = 2 in\n{stdout}"));
    let fields: Vec<&str> = line.split_whitespace().collect();
    let eq1: f64 = fields[1].parse().unwrap();
    assert!((eq1 - 18.0 / 2f64.sqrt()).abs() < 0.01, "{line}");
    let ratio: f64 = fields[3].parse().unwrap_or_else(|_| panic!("no ratio in {line}"));
    assert!((ratio - 1.0).abs() < 0.10, "{line}");
    // Every throw is listed, one line each, with its outcome.
    let throws = stdout.lines().filter(|l| l.trim_start().starts_with("beta")).count();
    assert!(throws >= 3, "{stdout}");
}

#[test]
fn a_reversed_bracket_is_rejected_naming_it() {
    let out = probe(&["--model", "rom", "--specific-gravity", "2", "--bracket", "1.3,0.7"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bracket"), "{stderr}");
}
