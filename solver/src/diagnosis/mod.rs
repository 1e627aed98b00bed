//! Diagnosis: measured impacts in; what the model gets wrong, the cause, the extended model
//! and its gain out (docs/model/design.md section 7).
//!
//! 1. The baseline runs at every measured condition; residuals are normalised by the
//!    uncertainties and regressed on V0, beta and log10(G / (rho V0^2)) ([`trends`]).
//! 2. Each candidate extension (a [`crate::scenario::Extension`]) is fitted by least squares
//!    ([`fit`]) and scored by the Bayesian information criterion BIC = 2 NLL + k ln n and by
//!    K-fold cross-validation (held-out NLL, each fold refitted from the full-data optimum).
//! 3. A candidate *explains the data* when its BIC is below the baseline's by at least
//!    [`DiagnoseOptions::evidence`] (10: "very strong" on the Kass-Raftery scale) and its
//!    held-out NLL is lower. The best such candidate is named the cause, unless another one
//!    is within [`DiagnoseOptions::tie_margin`] of its BIC: then the report names a tie and no
//!    cause. With no candidate passing, the answer is "nothing beyond the noise".
//! 4. The gain: held-out RMS of the normalised residuals of the baseline and of the chosen
//!    model.
//!
//! Forward runs: any [`ForwardModel`]; [`CachedForward`] around it runs each distinct scenario
//! once (about a third of a diagnosis's requests are repeats). With the CEL model,
//! [`DiagnoseOptions::for_model`] uses the larger finite-difference step [`CEL_FD_STEP`] (a
//! coarse CEL run is not smooth in its parameters on the ROM's scale); the coarse-CEL test
//! (`solver/tests/diagnosis_cel.rs`) also reduces [`DiagnoseOptions::effort`] and
//! [`DiagnoseOptions::refit_effort`] to fit in about 5 minutes on 2 cores.
mod fit;
mod forward;
mod likelihood;
mod measured;
mod report;
mod synth;
mod trends;

pub use fit::{CEL_FD_STEP, CandidateFit, FD_STEP, FitEffort, ParamSpace, fit_candidate, predict, search_space};
pub use forward::{CachedForward, ForwardModel, LocalForward, scenario_for};
pub use likelihood::{Evaluation, MISSING_RESIDUAL, evaluate};
pub use measured::{MeasuredData, MeasuredDataError, MeasuredImpact, Measurement, Observable};
pub use report::write_report;
pub use synth::{NoiseModel, realistic_conditions, synthesize};
pub use trends::{Trend, residual_trends};

use rand::SeedableRng;
use rand::seq::SliceRandom;

use crate::scenario::{Extension, ModelKind, Scenario};

/// Settings of a diagnosis.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagnoseOptions {
    /// Candidate extension names.
    pub candidates: Vec<String>,
    /// Cross-validation folds.
    pub folds: usize,
    /// Seed of the fold assignment.
    pub seed: u64,
    /// BIC improvement over the baseline a cause needs.
    pub evidence: f64,
    /// BIC difference under which two candidates cannot be told apart.
    pub tie_margin: f64,
    /// Fitting effort of the full-data fit.
    pub effort: FitEffort,
    /// Fitting effort of each fold's refit (warm-started at the full-data optimum, so its grid
    /// is normally 0).
    pub refit_effort: FitEffort,
}

impl DiagnoseOptions {
    /// Defaults for a model: every extension it implements (the ROM has no fluid grid, so
    /// `fluid_resolution` is a CEL-only candidate).
    pub fn for_model(model: ModelKind) -> Self {
        let candidates = Extension::NAMES
            .iter()
            .filter(|n| model == ModelKind::Cel || **n != "fluid_resolution")
            .map(|n| n.to_string())
            .collect();
        let fd_step = if model == ModelKind::Cel { CEL_FD_STEP } else { FD_STEP };
        Self {
            candidates,
            folds: 4,
            seed: 7,
            evidence: 10.0,
            tie_margin: 6.0,
            effort: FitEffort {
                grid_per_parameter: 5,
                patience: 6,
                fd_step,
            },
            refit_effort: FitEffort {
                grid_per_parameter: 0,
                patience: 3,
                fd_step,
            },
        }
    }
}

/// Scores of one model (the baseline or a fitted candidate).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelScore {
    /// Negative log-likelihood on all data.
    pub nll: f64,
    /// Chi-square of the continuous observables.
    pub chi2: f64,
    /// Recorded outcomes predicted wrongly.
    pub outcome_misses: usize,
    /// Number of fitted parameters.
    pub parameters: usize,
    /// BIC = 2 NLL + k ln n.
    pub bic: f64,
    /// Held-out NLL summed over the folds.
    pub heldout_nll: f64,
    /// Held-out RMS normalised residual.
    pub heldout_rms: f64,
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FittedParameter {
    /// Name.
    pub name: String,
    /// Value.
    pub value: f64,
    /// Standard error.
    pub sigma: f64,
}

/// One candidate's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CandidateScore {
    /// Extension name.
    pub name: String,
    /// Fitted parameters.
    pub parameters: Vec<FittedParameter>,
    /// Scores.
    pub score: ModelScore,
    /// BIC of the baseline minus this candidate's (positive = better than baseline).
    pub delta_bic: f64,
    /// Whether it passes the evidence rule.
    pub explains: bool,
    /// The fitted extension.
    pub extension: Extension,
}

/// Held-out error before and after.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Gain {
    /// Held-out RMS normalised residual of the baseline.
    pub before: f64,
    /// Held-out RMS normalised residual of the chosen model (the baseline when none).
    pub after: f64,
    /// Held-out NLL of the baseline.
    pub before_nll: f64,
    /// Held-out NLL of the chosen model.
    pub after_nll: f64,
}

/// Baseline residuals of one observable.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ResidualSummary {
    /// Observable name.
    pub observable: String,
    /// Number of recorded values.
    pub count: usize,
    /// Mean normalised residual (bias, in sigmas).
    pub mean: f64,
    /// RMS normalised residual.
    pub rms: f64,
}

/// The result of a diagnosis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Diagnosis {
    /// The forward model.
    pub model: String,
    /// Number of impacts.
    pub impacts: usize,
    /// Baseline scores.
    pub baseline: ModelScore,
    /// Baseline residuals by observable.
    pub residuals: Vec<ResidualSummary>,
    /// Baseline residual trends.
    pub trends: Vec<Trend>,
    /// Candidates, best BIC first.
    pub candidates: Vec<CandidateScore>,
    /// The named cause, if one candidate explains the data clearly best.
    pub cause: Option<String>,
    /// Candidates that explain the data but cannot be told apart (empty unless a tie).
    pub tie: Vec<String>,
    /// Fitted parameters of the cause.
    pub parameters: Vec<FittedParameter>,
    /// The gain on held-out cases.
    pub gain: Gain,
    /// One sentence for people.
    pub verdict: String,
    /// Forward runs spent.
    pub forward_runs: usize,
    /// Baseline predictions per impact (for reports).
    #[serde(skip)]
    pub baseline_predictions: Vec<Option<crate::metrics::Summary>>,
    /// Predictions of the chosen model per impact.
    #[serde(skip)]
    pub chosen_predictions: Vec<Option<crate::metrics::Summary>>,
}

/// Why a diagnosis could not run.
#[derive(Debug, thiserror::Error)]
pub enum DiagnoseError {
    /// Too few impacts for cross-validation.
    #[error("a diagnosis needs at least {needed} impacts for {folds}-fold cross-validation, got {got}")]
    TooFewImpacts {
        /// Required.
        needed: usize,
        /// Folds.
        folds: usize,
        /// Given.
        got: usize,
    },
    /// An unknown candidate.
    #[error("unknown candidate extension `{0}`")]
    UnknownCandidate(String),
    /// The baseline failed on an impact.
    #[error("the baseline model failed at line {line}: {message}")]
    Baseline {
        /// Line of the impact.
        line: usize,
        /// The model's words.
        message: String,
    },
}

fn rms(e: &Evaluation) -> f64 {
    if e.residuals.is_empty() {
        0.0
    } else {
        (e.chi2 / e.residuals.len() as f64).sqrt()
    }
}

/// Runs a diagnosis of `data` with `model` around the scenario `base`.
pub fn diagnose(
    model: &dyn ForwardModel,
    base: &Scenario,
    data: &MeasuredData,
    options: &DiagnoseOptions,
) -> Result<Diagnosis, DiagnoseError> {
    let n = data.impacts.len();
    let needed = 2 * options.folds.max(2);
    if n < needed {
        return Err(DiagnoseError::TooFewImpacts {
            needed,
            folds: options.folds,
            got: n,
        });
    }
    for c in &options.candidates {
        if search_space(c, base).is_empty() {
            return Err(DiagnoseError::UnknownCandidate(c.clone()));
        }
    }
    let all: Vec<&MeasuredImpact> = data.impacts.iter().collect();
    let mut forward_runs = 0;

    // 1. Baseline.
    let scenarios: Vec<Scenario> = all.iter().map(|m| scenario_for(base, m, &[])).collect();
    forward_runs += scenarios.len();
    let mut baseline_predictions = Vec::with_capacity(n);
    for (m, r) in all.iter().zip(model.run_batch(&scenarios)) {
        match r {
            Ok(s) => baseline_predictions.push(Some(s)),
            Err(e) => {
                return Err(DiagnoseError::Baseline {
                    line: m.line,
                    message: e.to_string(),
                });
            }
        }
    }
    let base_eval = evaluate(&all, &baseline_predictions);
    let n_obs = base_eval.observations.max(1) as f64;

    // Folds: a seeded shuffle, then round robin.
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(options.seed));
    let mut fold_of = vec![0; n];
    for (rank, &i) in order.iter().enumerate() {
        fold_of[i] = rank % options.folds;
    }
    let split = |f: usize| -> (Vec<&MeasuredImpact>, Vec<&MeasuredImpact>) {
        let train = (0..n).filter(|&i| fold_of[i] != f).map(|i| all[i]).collect();
        let held = (0..n).filter(|&i| fold_of[i] == f).map(|i| all[i]).collect();
        (train, held)
    };
    let mut base_held_nll = 0.0;
    let mut base_held = Evaluation::default();
    for f in 0..options.folds {
        let held_idx: Vec<usize> = (0..n).filter(|&i| fold_of[i] == f).collect();
        let held: Vec<&MeasuredImpact> = held_idx.iter().map(|&i| all[i]).collect();
        let preds: Vec<_> = held_idx.iter().map(|&i| baseline_predictions[i].clone()).collect();
        let e = evaluate(&held, &preds);
        base_held_nll += e.nll;
        base_held.residuals.extend(e.residuals);
    }
    base_held.chi2 = base_held.residuals.iter().map(|r| r * r).sum();
    let baseline = ModelScore {
        nll: base_eval.nll,
        chi2: base_eval.chi2,
        outcome_misses: base_eval.outcome_misses,
        parameters: 0,
        bic: 2.0 * base_eval.nll,
        heldout_nll: base_held_nll,
        heldout_rms: rms(&base_held),
    };

    // 2. Candidates.
    let mut candidates = Vec::new();
    for name in &options.candidates {
        let Some(full) = fit_candidate(model, base, &all, name, None, options.effort) else {
            continue;
        };
        forward_runs += full.forward_runs;
        let k = full.values.len();
        let mut held_nll = 0.0;
        let mut held_eval = Evaluation::default();
        for f in 0..options.folds {
            let (train, held) = split(f);
            let refit = fit_candidate(model, base, &train, name, Some(&full.u), options.refit_effort);
            let ext = refit.as_ref().map(|r| r.extension).unwrap_or(full.extension);
            forward_runs += refit.as_ref().map(|r| r.forward_runs).unwrap_or(0) + held.len();
            let e = evaluate(&held, &predict(model, base, &held, &[ext]));
            held_nll += e.nll;
            held_eval.residuals.extend(e.residuals);
        }
        held_eval.chi2 = held_eval.residuals.iter().map(|r| r * r).sum();
        let bic = 2.0 * full.evaluation.nll + k as f64 * n_obs.ln();
        let score = ModelScore {
            nll: full.evaluation.nll,
            chi2: full.evaluation.chi2,
            outcome_misses: full.evaluation.outcome_misses,
            parameters: k,
            bic,
            heldout_nll: held_nll,
            heldout_rms: rms(&held_eval),
        };
        let delta_bic = baseline.bic - bic;
        let explains = delta_bic >= options.evidence && held_nll < baseline.heldout_nll;
        let space = search_space(name, base);
        let parameters = space
            .iter()
            .zip(full.values.iter().zip(&full.sigmas))
            .map(|(p, (&value, &sigma))| FittedParameter {
                name: p.name.to_string(),
                value,
                sigma,
            })
            .collect();
        candidates.push(CandidateScore {
            name: name.clone(),
            parameters,
            score,
            delta_bic,
            explains,
            extension: full.extension,
        });
    }
    candidates.sort_by(|a, b| a.score.bic.total_cmp(&b.score.bic));

    // 3. Decision.
    let passing: Vec<&CandidateScore> = candidates.iter().filter(|c| c.explains).collect();
    let (cause, tie, chosen) = match passing.as_slice() {
        [] => (None, Vec::new(), None),
        [best, rest @ ..] => {
            let close: Vec<String> = rest
                .iter()
                .filter(|c| c.score.bic - best.score.bic < options.tie_margin)
                .map(|c| c.name.clone())
                .collect();
            if close.is_empty() {
                (Some(best.name.clone()), Vec::new(), Some(*best))
            } else {
                let mut tie = vec![best.name.clone()];
                tie.extend(close);
                (None, tie, Some(*best))
            }
        }
    };
    let chosen_predictions = match chosen {
        Some(c) => {
            forward_runs += n;
            predict(model, base, &all, &[c.extension])
        }
        None => baseline_predictions.clone(),
    };
    let gain = Gain {
        before: baseline.heldout_rms,
        after: chosen.map(|c| c.score.heldout_rms).unwrap_or(baseline.heldout_rms),
        before_nll: baseline.heldout_nll,
        after_nll: chosen.map(|c| c.score.heldout_nll).unwrap_or(baseline.heldout_nll),
    };
    let verdict = match (&cause, tie.is_empty(), chosen) {
        (Some(c), _, Some(ch)) => format!(
            "cause: {c} ({}); held-out RMS residual {:.2} -> {:.2} sigma",
            ch.parameters
                .iter()
                .map(|p| format!("{} = {:.4}", p.name, p.value))
                .collect::<Vec<_>>()
                .join(", "),
            gain.before,
            gain.after
        ),
        (None, false, _) => format!("tie: {} explain the data equally well", tie.join(" and ")),
        _ => "nothing explains the data better than the baseline beyond the noise".to_string(),
    };
    let parameters = if cause.is_some() {
        chosen.map(|c| c.parameters.clone()).unwrap_or_default()
    } else {
        Vec::new()
    };
    let residuals = Observable::ALL
        .iter()
        .map(|&obs| {
            let mut r = Vec::new();
            for (m, p) in all.iter().zip(&baseline_predictions) {
                if m.get(obs).is_some() {
                    let mut one = Vec::new();
                    let only = MeasuredImpact {
                        values: std::array::from_fn(|k| if Observable::ALL[k] == obs { m.values[k] } else { None }),
                        ..(*m).clone()
                    };
                    likelihood::impact_residuals(&only, p.as_ref(), &mut one);
                    r.extend(one);
                }
            }
            let count = r.len();
            let mean = if count > 0 {
                r.iter().sum::<f64>() / count as f64
            } else {
                0.0
            };
            let rms = if count > 0 {
                (r.iter().map(|x| x * x).sum::<f64>() / count as f64).sqrt()
            } else {
                0.0
            };
            ResidualSummary {
                observable: obs.name().to_string(),
                count,
                mean,
                rms,
            }
        })
        .collect();
    let trends = residual_trends(base, &all, &baseline_predictions);
    Ok(Diagnosis {
        model: format!("{} {}", base.model.name(), model.label()),
        impacts: n,
        baseline,
        residuals,
        trends,
        candidates,
        cause,
        tie,
        parameters,
        gain,
        verdict,
        forward_runs,
        baseline_predictions,
        chosen_predictions,
    })
}

#[cfg(test)]
mod tests;
