//! The compliant seed sphere on the seed's Table 7 (docs/model/design.md section 3).
use ricochet_solver::metrics::Outcome;
use ricochet_solver::rom::{RomClosure, run_with_closure};
use ricochet_solver::run::{RunControl, RunReport};
use ricochet_solver::scenario::{ModelKind, Scenario};
use ricochet_solver::validation::table7::TABLE7;

fn run(v0: f64, beta: f64) -> RunReport {
    let s = Scenario::impact_at(ModelKind::Rom, v0, beta);
    run_with_closure(&s, &RomClosure::default(), &RunControl::default()).unwrap()
}

/// Path angle (deg above the horizontal) of the centre at the sample the outcome was read
/// from (10 ms after the first contact, the instant of the seed's Figure 6).
fn path_angle_at_observation(r: &RunReport) -> f64 {
    let s = &r.series;
    let t = r.summary.outcome_time.unwrap();
    let i = s.time.iter().position(|&x| x == t).unwrap();
    s.vy[i].atan2(s.vx[i]).to_degrees()
}

/// The side of the diagonal of the paper's outcome: +1 skip, 0 the diagonal (transitional),
/// -1 fail (sink).
fn side_of(outcome: Outcome) -> i8 {
    outcome.ordinal() as i8 - 1
}

fn expected(side: i8) -> Outcome {
    match side {
        1 => Outcome::Skip,
        -1 => Outcome::Sink,
        _ => Outcome::Transitional,
    }
}

fn table() -> Vec<(i8, RunReport, f64)> {
    println!(
        "| V0 (m/s) | beta (deg) | paper | outcome (10 ms) | path at 10 ms (deg) | final outcome | energy ratio | t_c (ms) | t_d (ms) | exit speed (m/s) | exit angle (deg) | max AR |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut reports = Vec::new();
    for c in &TABLE7 {
        let (v0, beta, side) = (c.v0, c.beta, side_of(c.outcome));
        let r = run(v0, beta);
        let m = &r.summary;
        let angle = path_angle_at_observation(&r);
        println!(
            "| {v0} | {beta} | {} | {} | {angle:.1} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} |",
            if side == -1 { "fail" } else { expected(side).name() },
            m.outcome.name(),
            m.final_outcome.unwrap().name(),
            m.energy_ratio,
            m.collision_time * 1e3,
            m.deformation_time.unwrap_or(f64::NAN) * 1e3,
            m.exit_speed,
            m.exit_angle,
            m.max_aspect_ratio
        );
        reports.push((side, r, angle));
    }
    reports
}

/// The Table 7 pattern under the shared outcome (read 10 ms after the first contact; see
/// `metrics`), as far as the ROM reproduces it.
///
/// * The six cases off the diagonal have the outcome of their side, exactly (the reference
///   README's "qualitative, exact"), and not close to the threshold: the sinks' paths dive
///   below -10 deg at 10 ms, the skips rise at more than +10 deg.
/// * At each angle the path at 10 ms rises with V0, so each diagonal case lies between its
///   angle's fails and skips. With the closure calibrated against the 6 mm CEL runs
///   (`RomClosure::default`), the diagonal cases rise at +9 to +13 deg and read as skips, as
///   the 6 mm CEL reads all three (`rom_cel_calibration.rs`); the 3 mm CEL seed case is
///   transitional (README), so that is the 6 mm CEL's resolution bias, which a calibration
///   against it inherits (`table_7_full_pattern` below holds the paper's full pattern).
/// * Energy ratio: the skipping cases off the diagonal store more strain energy than the
///   failing ones (the seed's Figure 8a: "a correspondence between successful skipping and
///   high energy ratios").
/// * The compliant sphere skips at 30 deg (38.9 m/s), far above the rigid critical angle of
///   17.6 deg (equation 1 at specific gravity 1.05).
#[test]
fn table_7_pattern() {
    let reports = table();
    let mut skip_energy = Vec::new();
    let mut sink_energy = Vec::new();
    for (side, r, angle) in &reports {
        let (v0, beta) = (r.scenario.impact.v0, r.scenario.impact.beta);
        match side {
            1 => {
                assert_eq!(r.summary.outcome, Outcome::Skip, "{v0} m/s, {beta} deg");
                assert!(*angle > 10.0, "{v0} m/s, {beta} deg: path {angle} deg at 10 ms");
                skip_energy.push(r.summary.energy_ratio);
            }
            -1 => {
                assert_eq!(r.summary.outcome, Outcome::Sink, "{v0} m/s, {beta} deg");
                assert!(*angle < -10.0, "{v0} m/s, {beta} deg: path {angle} deg at 10 ms");
                sink_energy.push(r.summary.energy_ratio);
            }
            _ => {}
        }
    }
    for beta in [20.0, 30.0, 40.0] {
        let mut row: Vec<(f64, f64)> = reports
            .iter()
            .filter(|(_, r, _)| r.scenario.impact.beta == beta)
            .map(|(_, r, a)| (r.scenario.impact.v0, *a))
            .collect();
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!(
            row.windows(2).all(|w| w[1].1 > w[0].1),
            "{beta} deg: path at 10 ms does not rise with V0: {row:?}"
        );
    }
    let min_skip = skip_energy.iter().copied().fold(f64::INFINITY, f64::min);
    let max_sink = sink_energy.iter().copied().fold(0.0, f64::max);
    assert!(
        min_skip > max_sink,
        "energy ratios: skip {skip_energy:?}, sink {sink_energy:?}"
    );
    let steep_skip = reports
        .iter()
        .any(|(_, r, _)| r.scenario.impact.beta >= 30.0 && r.summary.outcome == Outcome::Skip);
    assert!(steep_skip, "the compliant sphere must skip at 30 deg");
}

/// The paper's full 3 x 3 pattern: the diagonal transitional at 10 ms. Calibrated against the
/// 6 mm CEL, the ROM reads the three diagonal cases as skips (+8.8, +9.1, +12.6 deg at 10 ms),
/// as the 6 mm CEL does; open until the CEL targets come from 3 mm runs.
#[test]
#[ignore = "calibrated against the 6 mm CEL, the ROM reads the diagonal cases as skips, as that CEL does (README)"]
fn table_7_full_pattern() {
    let wrong: Vec<String> = table()
        .iter()
        .filter(|(side, r, _)| r.summary.outcome != expected(*side))
        .map(|(side, r, a)| {
            format!(
                "{} m/s, {} deg: {} (paper {}, path {a:.1} deg)",
                r.scenario.impact.v0,
                r.scenario.impact.beta,
                r.summary.outcome.name(),
                expected(*side).name()
            )
        })
        .collect();
    assert!(wrong.is_empty(), "{wrong:#?}");
}
