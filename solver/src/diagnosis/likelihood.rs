//! How well predictions explain measurements.
//!
//! Continuous observables: normalised residual r = (predicted - measured) / sigma (sigma the
//! effective uncertainty, see [`super::conditions`]). Its error law is an [`ErrorModel`]:
//! Gaussian, contributing r^2 / 2 to the negative log-likelihood (NLL), or Student-t with nu
//! degrees of freedom (the default, nu = 4), contributing
//!
//!   rho(r) / 2 = ((nu + 1) / 2) ln(1 + r^2 / nu)
//!
//! (constants dropped), whose tails are heavy enough that one impact many sigma off (a
//! threshold case, a bad frame) cannot drag a fit: the weight of a residual in the fit
//! (relative to a residual near 0), w = 1 / (1 + r^2 / nu), falls to a quarter at
//! |r| = sqrt(3 nu) = 3.5 for nu = 4. For least squares
//! the fit uses the pseudo-residuals r~ = sign(r) sqrt(rho(r)), so sum r~^2 / 2 is the NLL.
//! Outcome: the recorded
//! outcome is wrong with probability eps (the `outcome_sigma` column), and then either of
//! the two other outcomes equally likely: -ln(1 - eps) when the prediction agrees,
//! -ln(eps / 2) when it does not. A predicted observable that the model cannot produce
//! (no deformation time for a rigid sphere, a failed run) counts as a residual of
//! [`MISSING_RESIDUAL`] sigma.
use super::measured::{MeasuredImpact, Observable};
use crate::metrics::Summary;

/// Normalised residual charged for a measured value the model did not produce.
pub const MISSING_RESIDUAL: f64 = 10.0;

/// The law of the normalised residuals.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum ErrorModel {
    /// Standard normal.
    Gaussian,
    /// Student-t with `nu` degrees of freedom (scale 1).
    StudentT {
        /// Degrees of freedom (> 0; large = Gaussian).
        nu: f64,
    },
}

impl Default for ErrorModel {
    fn default() -> Self {
        Self::StudentT { nu: 4.0 }
    }
}

impl ErrorModel {
    /// rho(r): twice the NLL of a normalised residual (constants dropped).
    pub fn rho(self, r: f64) -> f64 {
        match self {
            Self::Gaussian => r * r,
            Self::StudentT { nu } => (nu + 1.0) * (r * r / nu).ln_1p(),
        }
    }

    /// The pseudo-residual sign(r) sqrt(rho(r)) that least squares minimises.
    pub fn pseudo(self, r: f64) -> f64 {
        r.signum() * self.rho(r).sqrt()
    }

    /// Weight of a residual in the fit relative to one at r = 0: 1 / (1 + r^2 / nu), 1 for the
    /// Gaussian.
    pub fn weight(self, r: f64) -> f64 {
        match self {
            Self::Gaussian => 1.0,
            Self::StudentT { nu } => 1.0 / (1.0 + r * r / nu),
        }
    }
}

/// Weight under which an impact counts as an outlier in reports: its worst residual weighs
/// less than a quarter of a well-fitting one's.
pub const OUTLIER_WEIGHT: f64 = 0.25;

/// The fit of a set of predictions to a set of impacts.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Evaluation {
    /// Normalised residuals of every recorded continuous observable, in impact then
    /// [`Observable::ALL`] order (a fixed layout for least squares).
    pub residuals: Vec<f64>,
    /// Pseudo-residuals of the error model (what least squares minimises), same layout.
    pub pseudo: Vec<f64>,
    /// sum r^2.
    pub chi2: f64,
    /// Outcome part of the NLL.
    pub outcome_nll: f64,
    /// Number of recorded outcomes the prediction got wrong.
    pub outcome_misses: usize,
    /// Total NLL = sum rho(r) / 2 + outcome_nll.
    pub nll: f64,
    /// Number of observations (continuous values plus outcomes).
    pub observations: usize,
}

/// The normalised residuals of one impact's recorded continuous observables.
pub fn impact_residuals(impact: &MeasuredImpact, predicted: Option<&Summary>, out: &mut Vec<f64>) {
    for obs in Observable::ALL {
        if let Some(m) = impact.get(obs) {
            let r = predicted
                .and_then(|p| obs.of(p))
                .map(|v| (v - m.value) / m.sigma)
                .unwrap_or(MISSING_RESIDUAL);
            out.push(r);
        }
    }
}

/// Evaluates `predictions[k]` against `impacts[k]` with Gaussian errors.
pub fn evaluate(impacts: &[&MeasuredImpact], predictions: &[Option<Summary>]) -> Evaluation {
    evaluate_with(impacts, predictions, ErrorModel::Gaussian)
}

/// Evaluates `predictions[k]` against `impacts[k]` with the error law `errors`.
pub fn evaluate_with(impacts: &[&MeasuredImpact], predictions: &[Option<Summary>], errors: ErrorModel) -> Evaluation {
    let mut e = Evaluation::default();
    for (impact, pred) in impacts.iter().zip(predictions) {
        impact_residuals(impact, pred.as_ref(), &mut e.residuals);
        if let Some(recorded) = impact.outcome {
            e.observations += 1;
            let eps = impact.outcome_sigma;
            let agrees = pred.as_ref().map(|p| p.outcome == recorded).unwrap_or(false);
            if agrees {
                e.outcome_nll -= (1.0 - eps).ln();
            } else {
                e.outcome_nll -= (0.5 * eps).ln();
                e.outcome_misses += 1;
            }
        }
    }
    e.observations += e.residuals.len();
    e.chi2 = e.residuals.iter().map(|r| r * r).sum();
    e.pseudo = e.residuals.iter().map(|&r| errors.pseudo(r)).collect();
    e.nll = 0.5 * e.pseudo.iter().map(|r| r * r).sum::<f64>() + e.outcome_nll;
    e
}

/// Impacts the fit treats as outliers: those whose worst residual's weight under `errors` is
/// below [`OUTLIER_WEIGHT`], with that residual. Returns (index, residual).
pub fn outliers(impacts: &[&MeasuredImpact], predictions: &[Option<Summary>], errors: ErrorModel) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for (k, (impact, pred)) in impacts.iter().zip(predictions).enumerate() {
        let mut r = Vec::new();
        impact_residuals(impact, pred.as_ref(), &mut r);
        if let Some(worst) = r.iter().copied().max_by(|a, b| a.abs().total_cmp(&b.abs()))
            && errors.weight(worst) < OUTLIER_WEIGHT
        {
            out.push((k, worst));
        }
    }
    out
}
