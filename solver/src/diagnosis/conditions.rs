//! Errors in the recorded impact conditions, propagated into the observables' uncertainties.
//!
//! A camera records V0 and beta with errors (the seed's +-3 % on V0, section 6), so the model
//! run at the recorded condition x misses the truth by y(x_true) - y(x) even when the model is
//! right. To first order that adds (dy/dV0)^2 s_V0^2 + (dy/dbeta)^2 s_beta^2 to the variance
//! of every observable y. Near a threshold (the skip limit, where a 2 % change of V0 can
//! double the exit speed) a derivative says little, so the sensitivity is taken from runs one
//! standard uncertainty to either side (sigma points, as in the unscented transform):
//!
//!   var_cond(y) = sum over conditions c of ((y(x + s_c) - y(x))^2 + (y(x - s_c) - y(x))^2) / 2,
//!
//! which equals the first-order term for a smooth y and stays finite and honest across a
//! jump (a side where the model gives no value is left out). The effective standard
//! uncertainty of a recorded value is sigma_eff = sqrt(sigma^2 + var_cond).
//!
//! The recorded outcome: when the sigma points do not all give the centre's outcome, the true
//! condition may lie across the threshold. With phi the share of sigma points whose outcome
//! differs from the centre's, halved (one standard uncertainty covers about two thirds of the
//! probability), the model at the recorded condition disagrees with the recorded outcome with
//! probability
//!
//!   eps_eff = 1 - (1 - eps)(1 - phi) - (eps / 2) phi,
//!
//! eps being the file's `outcome_sigma` (the chance the recording itself is wrong).
//!
//! The sensitivities are those of the model a selection step extends (the baseline at the
//! first step, the model with the causes chosen so far after; 4 runs per impact, 2 when beta
//! is exact): every candidate of a step is scored with the same uncertainties as the model it
//! must beat, so their likelihoods stay comparable (the normalisation sum ln sigma_eff is
//! common to all of them), and a strong first cause does not leave the next step judging
//! threshold impacts by the baseline's thresholds.
//! A systematic bias of V0 (the `impact_speed_bias` candidate) shifts every impact the same
//! way; this scatter is independent between impacts, so the two stay apart: the bias is one
//! parameter that 30 impacts pin down to about s_V0 / sqrt(30).
use super::forward::{ForwardModel, scenario_for};
use super::measured::{MeasuredImpact, Observable};
use crate::metrics::Summary;
use crate::scenario::{Extension, Scenario};

/// The condition-error terms of one impact.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConditionSensitivity {
    /// Line of the impact in the file.
    pub line: usize,
    /// Variance added to each observable by the condition errors (observable's unit
    /// squared), in [`Observable::ALL`] order.
    pub variance: [f64; 5],
    /// Share of the sigma points whose outcome differs from the centre's (0 to 1), among
    /// those the model ran.
    pub outcome_flips: f64,
    /// Sigma points the model could not run (outside the scenario's validity, say); their
    /// side is left out.
    pub failed_points: usize,
}

impl ConditionSensitivity {
    /// Whether the impact sits within one standard uncertainty of an outcome threshold.
    pub fn near_threshold(&self) -> bool {
        self.outcome_flips > 0.0
    }
}

/// Runs the model (`base` with `extensions`) at the sigma points of every impact
/// (`centre[k]` is its run at the recorded condition) and returns the terms; runs spent are
/// added to `runs`.
pub fn condition_sensitivities(
    model: &dyn ForwardModel,
    base: &Scenario,
    extensions: &[Extension],
    impacts: &[&MeasuredImpact],
    centre: &[Option<Summary>],
    runs: &mut usize,
) -> Vec<ConditionSensitivity> {
    // Sigma points: (impact index, scenario).
    let mut owners = Vec::new();
    let mut scenarios = Vec::new();
    for (k, m) in impacts.iter().enumerate() {
        let (sv, sb) = (m.v0_sigma(), m.beta_sigma());
        let mut points = vec![(m.v0 + sv, m.beta), ((m.v0 - sv).max(0.05 * m.v0), m.beta)];
        if sb > 0.0 {
            points.push((m.v0, m.beta + sb));
            points.push((m.v0, m.beta - sb));
        }
        for (v0, beta) in points {
            let moved = MeasuredImpact {
                v0,
                beta,
                ..(*m).clone()
            };
            owners.push(k);
            scenarios.push(scenario_for(base, &moved, extensions));
        }
    }
    *runs += scenarios.len();
    let results = model.run_batch(&scenarios);
    let mut out: Vec<ConditionSensitivity> = impacts
        .iter()
        .map(|m| ConditionSensitivity {
            line: m.line,
            variance: [0.0; 5],
            outcome_flips: 0.0,
            failed_points: 0,
        })
        .collect();
    let mut points = vec![0usize; impacts.len()];
    let mut flips = vec![0usize; impacts.len()];
    for (&k, r) in owners.iter().zip(&results) {
        let Ok(s) = r else {
            out[k].failed_points += 1;
            continue;
        };
        let Some(c) = &centre[k] else {
            continue;
        };
        points[k] += 1;
        if s.outcome != c.outcome {
            flips[k] += 1;
        }
        for (j, obs) in Observable::ALL.iter().enumerate() {
            if let (Some(a), Some(b)) = (obs.of(s), obs.of(c)) {
                // Each condition has two sides, so each side's square counts half.
                out[k].variance[j] += 0.5 * (a - b).powi(2);
            }
        }
    }
    for (k, o) in out.iter_mut().enumerate() {
        o.outcome_flips = if points[k] > 0 {
            flips[k] as f64 / points[k] as f64
        } else {
            0.0
        };
    }
    out
}

/// The impacts with their effective uncertainties: each recorded value's sigma becomes
/// sqrt(sigma^2 + var_cond) and `outcome_sigma` becomes eps_eff (module docs).
pub fn with_condition_errors(impacts: &[&MeasuredImpact], terms: &[ConditionSensitivity]) -> Vec<MeasuredImpact> {
    impacts
        .iter()
        .zip(terms)
        .map(|(m, t)| {
            let mut e = (*m).clone();
            for (v, var) in e.values.iter_mut().zip(t.variance) {
                if let Some(v) = v {
                    v.sigma = (v.sigma * v.sigma + var).sqrt();
                }
            }
            let eps = m.outcome_sigma;
            let phi = 0.5 * t.outcome_flips;
            // 1 - (1 - eps)(1 - phi) - (eps / 2) phi, written so that phi = 0 gives eps exactly.
            e.outcome_sigma = (eps + phi * (1.0 - 1.5 * eps)).clamp(eps, 0.999);
            e
        })
        .collect()
}
