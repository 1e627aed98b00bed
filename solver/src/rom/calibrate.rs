//! Calibration of the closure against CEL results: a weighted least-squares fit
//! (Levenberg-Marquardt) of chosen [`RomClosure`] coefficients to the metrics of a set of
//! (scenario, CEL summary) pairs, e.g. the cases of a CEL sweep.
//!
//! Residuals per case, each divided by a typical uncertainty so they are comparable:
//!
//! | observable | residual | scale |
//! | --- | --- | --- |
//! | collision time t_c | (t_rom - t_cel) / t_cel | 5 % |
//! | deformation time t_d (when both have one) | (t_rom - t_cel) / t_cel | 5 % |
//! | exit speed | (v_rom - v_cel) / v_cel | 3 % (the seed's camera uncertainty) |
//! | exit angle | (a_rom - a_cel) | 2 deg |
//! | peak aspect ratio | ln(AR_rom / AR_cel) | 5 % |
//! | peak energy ratio | ln(E_rom / E_cel) | 10 % |
//!
//! The ROM runs each case over its target's time window: to the target's final time, without
//! stopping early ([`observation_window`]). Collision time and exit speed and angle are read at
//! the end of a run, so a sink that one model stops as settled at 10 ms and the other runs to
//! 35 ms would otherwise differ in them by the stop rule alone, not by the physics.
//!
//! The outcome is discrete and enters no derivative; the report counts the agreements before
//! and after. Coefficients are fitted in log space (all are positive), the Jacobian is a
//! central difference (relative step 1e-3) and the cases run in parallel with rayon, each
//! independently, so the fit is identical for any thread count.
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{RomClosure, run_with_closure};
use crate::metrics::Summary;
use crate::run_types::{RunControl, RunError, RunReport};
use crate::scenario::{ModelKind, Scenario};

/// One CEL result: the scenario it ran and its metrics. A [`crate::run::RunReport`] in JSON
/// reads as one too (its other fields are ignored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationCase {
    /// The scenario (extensions allowed).
    pub scenario: Scenario,
    /// The CEL metrics.
    pub summary: Summary,
}

/// Why a calibration could not run.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// No cases were given.
    #[error("no calibration cases")]
    NoCases,
    /// A coefficient name is not one of [`RomClosure::FITTABLE`].
    #[error("unknown closure coefficient `{0}`; fittable: {list}", list = RomClosure::FITTABLE.join(", "))]
    UnknownParameter(String),
    /// The input text is not a list of cases.
    #[error("invalid calibration input: {0}")]
    Parse(String),
    /// A ROM run failed.
    #[error("case {case}: {source}")]
    Run {
        /// Index of the case.
        case: usize,
        /// The error.
        source: RunError,
    },
}

/// Root-mean-square residuals per observable (in the units of the scales in the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ResidualSummary {
    /// Collision time (relative / 5 %).
    pub collision_time: f64,
    /// Deformation time (relative / 5 %).
    pub deformation_time: f64,
    /// Exit speed (relative / 3 %).
    pub exit_speed: f64,
    /// Exit angle (deg / 2).
    pub exit_angle: f64,
    /// Peak aspect ratio (log / 5 %).
    pub max_aspect_ratio: f64,
    /// Peak energy ratio (log / 10 %).
    #[serde(default)]
    pub energy_ratio: f64,
    /// Cases whose ROM outcome equals the CEL outcome.
    pub outcome_agreement: usize,
    /// Half the sum of squared residuals (the least-squares objective).
    pub cost: f64,
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationReport {
    /// The fitted closure (the other coefficients as given).
    pub closure: RomClosure,
    /// The coefficients that were fitted.
    pub parameters: Vec<String>,
    /// Their fitted values, in the same order.
    pub values: Vec<f64>,
    /// Residuals with the initial closure.
    pub before: ResidualSummary,
    /// Residuals with the fitted closure.
    pub after: ResidualSummary,
    /// Number of cases.
    pub cases: usize,
    /// Residual evaluations the optimiser made.
    pub evaluations: usize,
    /// The optimiser's termination reason.
    pub termination: String,
}

/// Scale of the relative time residuals.
const TIME_SCALE: f64 = 0.05;
/// Scale of the relative speed residual.
const SPEED_SCALE: f64 = 0.03;
/// Scale of the angle residual (deg).
const ANGLE_SCALE: f64 = 2.0;
/// Scale of the log aspect-ratio residual.
const ASPECT_SCALE: f64 = 0.05;
/// Scale of the log energy-ratio residual.
const ENERGY_SCALE: f64 = 0.10;
/// Residuals per case.
const PER_CASE: usize = 6;

/// The scenario a ROM runs to be compared with `target`: the target's scenario, run to the
/// target's final time without stopping early (module docs).
pub fn observation_window(scenario: &Scenario, target: &Summary) -> Scenario {
    let mut s = scenario.clone();
    if target.final_time > 0.0 {
        s.duration = target.final_time;
        let end = s.duration;
        s.outputs.snapshot_times.retain(|&t| t <= end);
    }
    s.stop_when_settled = false;
    s
}

/// The six residuals of one case (module docs); a missing deformation time gives 0.
pub fn case_residuals(rom: &Summary, cel: &Summary) -> [f64; PER_CASE] {
    let rel = |a: f64, b: f64| if b.abs() > 0.0 { (a - b) / b } else { a - b };
    let td = match (rom.deformation_time, cel.deformation_time) {
        (Some(a), Some(b)) => rel(a, b) / TIME_SCALE,
        _ => 0.0,
    };
    [
        rel(rom.collision_time, cel.collision_time) / TIME_SCALE,
        td,
        rel(rom.exit_speed, cel.exit_speed) / SPEED_SCALE,
        (rom.exit_angle - cel.exit_angle) / ANGLE_SCALE,
        (rom.max_aspect_ratio / cel.max_aspect_ratio).ln() / ASPECT_SCALE,
        log_ratio(rom.energy_ratio, cel.energy_ratio) / ENERGY_SCALE,
    ]
}

/// ln(a / b), or 0 when either is not positive (a rigid target has no strain energy).
fn log_ratio(a: f64, b: f64) -> f64 {
    if a > 0.0 && b > 0.0 { (a / b).ln() } else { 0.0 }
}

/// Runs the ROM on every case with `closure`, each over its target's window
/// ([`observation_window`]; in parallel, results in case order).
pub fn simulate_cases(cases: &[CalibrationCase], closure: &RomClosure) -> Result<Vec<Summary>, CalibrationError> {
    cases
        .par_iter()
        .enumerate()
        .map(|(i, c)| {
            run_with_closure(
                &observation_window(&c.scenario, &c.summary),
                closure,
                &RunControl::default(),
            )
            .map(|r| r.summary)
            .map_err(|source| CalibrationError::Run { case: i, source })
        })
        .collect()
}

/// Runs the targets of a calibration: each scenario with the model it names (as
/// [`crate::run::run`] does: a CEL sweep's cases), or, with `rom_closure`, with the ROM at that
/// closure (a synthetic target with known coefficients, to check that a fit recovers them).
/// The cases run in parallel; `on_done(index, result)` is called as each one finishes. One
/// result per scenario, in order: a failed case does not lose the others (CEL runs are
/// expensive).
pub fn run_targets<F>(
    scenarios: &[Scenario],
    rom_closure: Option<&RomClosure>,
    control: &RunControl,
    on_done: F,
) -> Vec<Result<CalibrationCase, CalibrationError>>
where
    F: Fn(usize, &Result<RunReport, RunError>) + Sync,
{
    scenarios
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let result = match rom_closure {
                Some(c) => run_with_closure(s, c, control),
                None => match s.model {
                    ModelKind::Rom => super::run(s, control),
                    ModelKind::Cel => crate::cel::run(s, control),
                },
            };
            on_done(i, &result);
            result
                .map(|report| CalibrationCase {
                    scenario: s.clone(),
                    summary: report.summary,
                })
                .map_err(|source| CalibrationError::Run { case: i, source })
        })
        .collect()
}

/// Residual summary of a closure on the cases.
pub fn evaluate(cases: &[CalibrationCase], closure: &RomClosure) -> Result<ResidualSummary, CalibrationError> {
    let roms = simulate_cases(cases, closure)?;
    Ok(summarize(cases, &roms))
}

fn summarize(cases: &[CalibrationCase], roms: &[Summary]) -> ResidualSummary {
    let mut sums = [0.0; PER_CASE];
    let mut agreement = 0;
    for (c, r) in cases.iter().zip(roms) {
        for (s, v) in sums.iter_mut().zip(case_residuals(r, &c.summary)) {
            *s += v * v;
        }
        agreement += usize::from(r.outcome == c.summary.outcome);
    }
    let n = cases.len().max(1) as f64;
    ResidualSummary {
        collision_time: (sums[0] / n).sqrt(),
        deformation_time: (sums[1] / n).sqrt(),
        exit_speed: (sums[2] / n).sqrt(),
        exit_angle: (sums[3] / n).sqrt(),
        max_aspect_ratio: (sums[4] / n).sqrt(),
        energy_ratio: (sums[5] / n).sqrt(),
        outcome_agreement: agreement,
        cost: 0.5 * sums.iter().sum::<f64>(),
    }
}

struct Problem<'a> {
    cases: &'a [CalibrationCase],
    base: RomClosure,
    names: Vec<String>,
    x: DVector<f64>,
    residuals: Option<DVector<f64>>,
    error: Option<CalibrationError>,
}

impl Problem<'_> {
    fn closure_at(&self, x: &DVector<f64>) -> RomClosure {
        let mut c = self.base;
        for (name, v) in self.names.iter().zip(x.iter()) {
            c.set(name, v.exp());
        }
        c
    }

    fn residuals_at(&self, x: &DVector<f64>) -> Result<DVector<f64>, CalibrationError> {
        let closure = self.closure_at(x);
        if closure.validate().is_err() {
            // Out of a coefficient's range: a large residual steers the optimiser back.
            return Ok(DVector::from_element(self.cases.len() * PER_CASE, 1e6));
        }
        let roms = simulate_cases(self.cases, &closure)?;
        Ok(DVector::from_iterator(
            self.cases.len() * PER_CASE,
            self.cases
                .iter()
                .zip(&roms)
                .flat_map(|(c, r)| case_residuals(r, &c.summary)),
        ))
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        match self.residuals_at(x) {
            Ok(r) => self.residuals = Some(r),
            Err(e) => {
                self.residuals = None;
                self.error.get_or_insert(e);
            }
        }
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals.clone()
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let h = 1e-3;
        let m = self.cases.len() * PER_CASE;
        let mut j = DMatrix::zeros(m, self.x.len());
        for k in 0..self.x.len() {
            let mut up = self.x.clone();
            up[k] += h;
            let mut down = self.x.clone();
            down[k] -= h;
            let (ru, rd) = (self.residuals_at(&up).ok()?, self.residuals_at(&down).ok()?);
            j.set_column(k, &((ru - rd) / (2.0 * h)));
        }
        Some(j)
    }
}

/// Fits the coefficients `parameters` (names from [`RomClosure::FITTABLE`]) of `initial` to
/// the CEL `cases` by Levenberg-Marquardt; the other coefficients stay as given.
pub fn fit(
    cases: &[CalibrationCase],
    initial: &RomClosure,
    parameters: &[&str],
) -> Result<CalibrationReport, CalibrationError> {
    if cases.is_empty() {
        return Err(CalibrationError::NoCases);
    }
    let mut x0 = Vec::with_capacity(parameters.len());
    for &p in parameters {
        let v = initial
            .get(p)
            .ok_or_else(|| CalibrationError::UnknownParameter(p.to_string()))?;
        x0.push(v.ln());
    }
    let before = evaluate(cases, initial)?;
    let mut problem = Problem {
        cases,
        base: *initial,
        names: parameters.iter().map(|s| s.to_string()).collect(),
        x: DVector::from_vec(x0),
        residuals: None,
        error: None,
    };
    let x = problem.x.clone();
    problem.set_params(&x);
    let (mut problem, report) = LevenbergMarquardt::new().with_patience(30).minimize(problem);
    if let Some(e) = problem.error.take() {
        return Err(e);
    }
    let closure = problem.closure_at(&problem.x);
    let after = evaluate(cases, &closure)?;
    Ok(CalibrationReport {
        closure,
        parameters: problem.names.clone(),
        values: problem.x.iter().map(|v| v.exp()).collect(),
        before,
        after,
        cases: cases.len(),
        evaluations: report.number_of_evaluations,
        termination: format!("{:?}", report.termination),
    })
}

/// Reads cases from JSON: a list of objects with `scenario` and `summary` (RunReports work).
pub fn cases_from_json(text: &str) -> Result<Vec<CalibrationCase>, CalibrationError> {
    serde_json::from_str(text).map_err(|e| CalibrationError::Parse(e.to_string()))
}
