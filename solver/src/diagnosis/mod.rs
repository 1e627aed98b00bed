//! Diagnosis: measured impacts in; what the model gets wrong, the cause, the extended model
//! and its gain out (docs/model/design.md section 7).
//!
//! 1. The baseline runs at every measured condition; residuals are normalised by the
//!    uncertainties and regressed on V0, beta and log10(G / (rho V0^2)) ([`trends`]).
//!    The recorded conditions' own errors (`v0_sigma`, `beta_sigma`) are propagated into the
//!    observables' uncertainties from the baseline's runs one sigma to either side
//!    ([`conditions`]); the residuals follow a Student-t law ([`likelihood`]), so one impact
//!    near a threshold cannot drag a fit, and the report lists the impacts it down-weights.
//! 2. Each candidate extension (a [`crate::scenario::Extension`]) is fitted by robust least
//!    squares ([`fit`]: a grid over its bounded range, the best few grid points each iterated
//!    to an optimum) and scored by the Bayesian information criterion BIC = 2 NLL + k ln n and
//!    by K-fold cross-validation (held-out NLL, each fold refitted from the full-data optimum).
//! 3. A candidate *explains the data* when its BIC is below the baseline's by at least
//!    [`DiagnoseOptions::evidence`] (10: "very strong" on the Kass-Raftery scale) and its
//!    held-out NLL is lower. The best such candidate is named the cause, unless another one
//!    is within [`DiagnoseOptions::tie_margin`] of its BIC: then the report names a tie and no
//!    cause. With no candidate passing, the answer is "nothing beyond the noise".
//! 4. Forward selection: with a cause named, every remaining candidate is fitted jointly with
//!    it (warm-started at its optimum) and must pass the same rule against the one-cause
//!    model; up to [`DiagnoseOptions::max_causes`] causes. A tie at a step stands unless
//!    the later steps add every tied candidate.
//! 5. The gain: held-out RMS of the normalised residuals of the baseline and of the chosen
//!    model.
//!
//! A candidate is an extension name with a (possibly empty) list of bounded parameters in
//! [`search_space`]; a switch without parameters (a different coupling, say) is scored with
//! k = 0 by the same rule.
//!
//! Forward runs: any [`ForwardModel`]; [`CachedForward`] around it runs each distinct scenario
//! once (about a third of a diagnosis's requests are repeats). With the CEL model,
//! [`DiagnoseOptions::for_model`] uses the larger finite-difference step [`CEL_FD_STEP`] (a
//! coarse CEL run is not smooth in its parameters on the ROM's scale); the coarse-CEL test
//! (`solver/tests/diagnosis_cel.rs`) also reduces [`DiagnoseOptions::effort`],
//! [`DiagnoseOptions::refit_effort`] and the folds to fit in about 4 minutes on 2 cores.
mod conditions;
mod fit;
mod forward;
mod likelihood;
mod measured;
mod report;
mod synth;
mod trends;

pub use conditions::{ConditionSensitivity, condition_sensitivities, with_condition_errors};
pub use fit::{
    CEL_FD_STEP, CandidateFit, FD_STEP, FitEffort, ParamSpace, ProfilePoint, fit_candidate, fit_joint, predict,
    search_space,
};
pub use forward::{CachedForward, ForwardModel, LocalForward, scenario_for};
pub use likelihood::{ErrorModel, Evaluation, MISSING_RESIDUAL, OUTLIER_WEIGHT, evaluate, evaluate_with};
pub use measured::{DEFAULT_V0_REL, MeasuredData, MeasuredDataError, MeasuredImpact, Measurement, Observable};
pub use report::write_report;
pub use synth::{NoiseModel, realistic_conditions, synthesize, threshold_conditions};

use std::fmt::Write as _;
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
    /// The law of the normalised residuals (default Student-t, nu = 4).
    pub errors: ErrorModel,
    /// Propagate the recorded conditions' uncertainties (`v0_sigma`, `beta_sigma`) into the
    /// observables' ([`conditions`]); default on.
    pub condition_errors: bool,
    /// Most causes the forward selection names (default 2).
    pub max_causes: usize,
}

impl DiagnoseOptions {
    /// Defaults for a model: every extension it implements (the ROM has no fluid grid, so
    /// `fluid_resolution` and the coupling switches `cut_cell_coupling` and `penalty_coupling`
    /// are CEL-only candidates).
    pub fn for_model(model: ModelKind) -> Self {
        let candidates = Extension::NAMES
            .iter()
            .filter(|n| {
                model == ModelKind::Cel || !matches!(**n, "fluid_resolution" | "cut_cell_coupling" | "penalty_coupling")
            })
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
                starts: 2,
                patience: 6,
                fd_step,
            },
            refit_effort: FitEffort {
                grid_per_parameter: 0,
                starts: 1,
                patience: 3,
                fd_step,
            },
            errors: ErrorModel::default(),
            condition_errors: true,
            max_causes: 2,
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
    /// The points the search evaluated: this candidate's own parameters and the NLL (for
    /// the likelihood profile).
    #[serde(skip)]
    pub profile: Vec<ProfilePoint>,
    /// This candidate's searched ranges.
    #[serde(skip)]
    pub space: Vec<ParamSpace>,
}

/// One step of the forward selection.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SelectionStep {
    /// The causes already in the model this step extends (empty: the baseline).
    pub extends: Vec<String>,
    /// Each remaining candidate fitted jointly with them, best BIC first; `delta_bic` and
    /// `explains` are relative to the model extended.
    pub candidates: Vec<CandidateScore>,
    /// The candidate added (the best one passing the evidence rule).
    pub added: Option<String>,
    /// Candidates passing within the tie margin of the added one (empty unless a tie).
    pub tie: Vec<String>,
}

/// An impact the robust likelihood down-weights.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutlierImpact {
    /// Line in the file.
    pub line: usize,
    /// Recorded V0 (m/s).
    pub v0: f64,
    /// Recorded beta (deg).
    pub beta: f64,
    /// Its worst normalised residual under the chosen model.
    pub residual: f64,
    /// That residual's weight in the fit (1 = full).
    pub weight: f64,
    /// Whether the impact lies within one standard uncertainty of an outcome threshold.
    pub near_threshold: bool,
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
    /// Candidates of the first selection step (each alone against the baseline), best BIC
    /// first.
    pub candidates: Vec<CandidateScore>,
    /// The first named cause, if one candidate explains the data clearly best.
    pub cause: Option<String>,
    /// Every cause named by the forward selection, in the order added.
    pub causes: Vec<String>,
    /// Candidates that explain the data (or what the causes leave) but cannot be told apart
    /// (empty unless a tie).
    pub tie: Vec<String>,
    /// Fitted parameters of the chosen model (every cause's, jointly fitted).
    pub parameters: Vec<FittedParameter>,
    /// The gain on held-out cases.
    pub gain: Gain,
    /// One sentence for people.
    pub verdict: String,
    /// The forward selection's steps.
    pub selection: Vec<SelectionStep>,
    /// Impacts the robust likelihood down-weights under the chosen model.
    pub outliers: Vec<OutlierImpact>,
    /// The condition-error terms per impact (empty when switched off).
    pub conditions: Vec<ConditionSensitivity>,
    /// Forward runs spent.
    pub forward_runs: usize,
    /// Baseline predictions per impact (for reports).
    #[serde(skip)]
    pub baseline_predictions: Vec<Option<crate::metrics::Summary>>,
    /// Predictions of the chosen model per impact.
    #[serde(skip)]
    pub chosen_predictions: Vec<Option<crate::metrics::Summary>>,
}

impl Diagnosis {
    /// The impacts with sigma points the model could not run, as `line L (count)`, in order.
    pub fn failed_sigma_points(&self) -> Vec<String> {
        self.conditions
            .iter()
            .filter(|c| c.failed_points > 0)
            .map(|c| format!("line {} ({})", c.line, c.failed_points))
            .collect()
    }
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

/// Whether `name` is a candidate this module can fit (a switch without parameters counts).
fn is_known(name: &str, base: &Scenario) -> bool {
    let at: Vec<f64> = search_space(name, base).iter().map(|p| p.value(0.0)).collect();
    Extension::from_parameters(name, &at).is_some()
}

/// What a fitted model's cross-validation needs: the folds and the scoring settings.
struct Scoring<'a> {
    model: &'a dyn ForwardModel,
    base: &'a Scenario,
    /// The impacts with the effective uncertainties of the current step.
    all: Vec<MeasuredImpact>,
    fold_of: Vec<usize>,
    options: &'a DiagnoseOptions,
    n_obs: f64,
}

impl Scoring<'_> {
    fn split(&self, f: usize) -> (Vec<&MeasuredImpact>, Vec<&MeasuredImpact>) {
        let n = self.all.len();
        let train = (0..n).filter(|&i| self.fold_of[i] != f).map(|i| &self.all[i]).collect();
        let held = (0..n).filter(|&i| self.fold_of[i] == f).map(|i| &self.all[i]).collect();
        (train, held)
    }

    /// Fits `names` jointly (the leading parameters warm-started at `prefix`), cross-validates
    /// the fit and scores it against `reference` (the model it extends).
    fn score(
        &self,
        names: &[&str],
        prefix: &[f64],
        reference: &ModelScore,
        forward_runs: &mut usize,
    ) -> Option<(CandidateScore, CandidateFit)> {
        let o = self.options;
        // Beyond the first cause the grid covers only the added candidate and starts from
        // the causes' optimum: one start.
        let effort = if prefix.is_empty() {
            o.effort
        } else {
            FitEffort { starts: 1, ..o.effort }
        };
        let all: Vec<&MeasuredImpact> = self.all.iter().collect();
        let full = fit_joint(self.model, self.base, &all, names, prefix, effort, o.errors)?;
        *forward_runs += full.forward_runs;
        let k = full.values.len();
        let mut held_nll = 0.0;
        let mut held_eval = Evaluation::default();
        for f in 0..o.folds {
            let (train, held) = self.split(f);
            let refit = fit_joint(self.model, self.base, &train, names, &full.u, o.refit_effort, o.errors);
            let ext = refit
                .as_ref()
                .map(|r| r.extensions.clone())
                .unwrap_or(full.extensions.clone());
            *forward_runs += refit.as_ref().map(|r| r.forward_runs).unwrap_or(0) + held.len();
            let e = evaluate_with(&held, &predict(self.model, self.base, &held, &ext), o.errors);
            held_nll += e.nll;
            held_eval.residuals.extend(e.residuals);
        }
        held_eval.chi2 = held_eval.residuals.iter().map(|r| r * r).sum();
        let bic = 2.0 * full.evaluation.nll + k as f64 * self.n_obs.ln();
        let score = ModelScore {
            nll: full.evaluation.nll,
            chi2: full.evaluation.chi2,
            outcome_misses: full.evaluation.outcome_misses,
            parameters: k,
            bic,
            heldout_nll: held_nll,
            heldout_rms: rms(&held_eval),
        };
        let delta_bic = reference.bic - bic;
        let explains = delta_bic >= o.evidence && held_nll < reference.heldout_nll;
        let space: Vec<ParamSpace> = names.iter().flat_map(|n| search_space(n, self.base)).collect();
        let parameters = space
            .iter()
            .zip(full.values.iter().zip(&full.sigmas))
            .map(|(p, (&value, &sigma))| FittedParameter {
                name: p.name.to_string(),
                value,
                sigma,
            })
            .collect();
        let last = names.last().copied().unwrap_or_default();
        let own: Vec<ParamSpace> = search_space(last, self.base);
        let skip = space.len() - own.len();
        let profile = full
            .profile
            .iter()
            .map(|p| ProfilePoint {
                values: p.values[skip..].to_vec(),
                nll: p.nll,
            })
            .collect();
        let candidate = CandidateScore {
            name: last.to_string(),
            parameters,
            score,
            delta_bic,
            explains,
            extension: full.extension,
            profile,
            space: own,
        };
        Some((candidate, full))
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
        if !is_known(c, base) {
            return Err(DiagnoseError::UnknownCandidate(c.clone()));
        }
    }
    let recorded: Vec<&MeasuredImpact> = data.impacts.iter().collect();
    let mut forward_runs = 0;

    // 1. Baseline at the recorded conditions.
    let scenarios: Vec<Scenario> = recorded.iter().map(|m| scenario_for(base, m, &[])).collect();
    forward_runs += scenarios.len();
    let mut baseline_predictions = Vec::with_capacity(n);
    for (m, r) in recorded.iter().zip(model.run_batch(&scenarios)) {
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

    // 2. The recorded conditions' errors, propagated into the uncertainties.
    let conditions = if options.condition_errors {
        condition_sensitivities(model, base, &[], &recorded, &baseline_predictions, &mut forward_runs)
    } else {
        Vec::new()
    };
    let effective: Vec<MeasuredImpact> = if options.condition_errors {
        with_condition_errors(&recorded, &conditions)
    } else {
        data.impacts.clone()
    };
    let all: Vec<&MeasuredImpact> = effective.iter().collect();
    let base_eval = evaluate_with(&all, &baseline_predictions, options.errors);
    let n_obs = base_eval.observations.max(1) as f64;

    // Folds: a seeded shuffle, then round robin.
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(options.seed));
    let mut fold_of = vec![0; n];
    for (rank, &i) in order.iter().enumerate() {
        fold_of[i] = rank % options.folds;
    }
    let mut base_held_nll = 0.0;
    let mut base_held = Evaluation::default();
    for f in 0..options.folds {
        let held_idx: Vec<usize> = (0..n).filter(|&i| fold_of[i] == f).collect();
        let held: Vec<&MeasuredImpact> = held_idx.iter().map(|&i| all[i]).collect();
        let preds: Vec<_> = held_idx.iter().map(|&i| baseline_predictions[i].clone()).collect();
        let e = evaluate_with(&held, &preds, options.errors);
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
    let mut scoring = Scoring {
        model,
        base,
        all: effective.clone(),
        fold_of,
        options,
        n_obs,
    };

    // 3. Forward selection: at each step every remaining candidate is fitted jointly with
    //    the causes chosen so far and must beat the current model by the evidence rule.
    let mut chosen_names: Vec<String> = Vec::new();
    let mut current_score = baseline.clone();
    let mut current_fit: Option<CandidateFit> = None;
    let mut selection: Vec<SelectionStep> = Vec::new();
    // Per number of causes, the chosen model's score (rescored under its own condition
    // sensitivities when a further step ran).
    let mut rescored: Vec<CandidateScore> = Vec::new();
    while chosen_names.len() < options.max_causes.max(1) {
        if let (Some(fit), true) = (current_fit.clone(), options.condition_errors) {
            // The condition errors as the model with the causes so far sees them, and that
            // model rescored under them (refitted from its optimum).
            let centre = predict(model, base, &recorded, &fit.extensions);
            forward_runs += n;
            let terms = condition_sensitivities(model, base, &fit.extensions, &recorded, &centre, &mut forward_runs);
            scoring.all = with_condition_errors(&recorded, &terms);
            let names: Vec<&str> = chosen_names.iter().map(String::as_str).collect();
            if let Some((s, f)) = scoring.score(&names, &fit.u, &current_score, &mut forward_runs) {
                current_score = s.score.clone();
                current_fit = Some(f);
                // The model with these causes is reported as scored under its own
                // sensitivities.
                if let Some(last) = rescored.last_mut() {
                    *last = CandidateScore {
                        delta_bic: last.delta_bic,
                        explains: last.explains,
                        ..s
                    };
                }
            }
        }
        let prefix = current_fit.as_ref().map(|f| f.u.clone()).unwrap_or_default();
        let mut step: Vec<(CandidateScore, CandidateFit)> = Vec::new();
        for name in options.candidates.iter().filter(|c| !chosen_names.contains(c)) {
            let mut names: Vec<&str> = chosen_names.iter().map(String::as_str).collect();
            names.push(name);
            if let Some(scored) = scoring.score(&names, &prefix, &current_score, &mut forward_runs) {
                step.push(scored);
            }
        }
        step.sort_by(|a, b| a.0.score.bic.total_cmp(&b.0.score.bic));
        let passing: Vec<&(CandidateScore, CandidateFit)> = step.iter().filter(|c| c.0.explains).collect();
        let (added, tie) = match passing.as_slice() {
            [] => (None, Vec::new()),
            [best, rest @ ..] => {
                let mut tie: Vec<String> = rest
                    .iter()
                    .filter(|c| c.0.score.bic - best.0.score.bic < options.tie_margin)
                    .map(|c| c.0.name.clone())
                    .collect();
                if !tie.is_empty() {
                    tie.insert(0, best.0.name.clone());
                }
                (Some((*best).clone()), tie)
            }
        };
        selection.push(SelectionStep {
            extends: chosen_names.clone(),
            candidates: step.iter().map(|c| c.0.clone()).collect(),
            added: added.as_ref().map(|a| a.0.name.clone()),
            tie,
        });
        let Some((score, fit)) = added else { break };
        rescored.push(score.clone());
        chosen_names.push(score.name.clone());
        current_score = score.score.clone();
        current_fit = Some(fit);
    }
    // A tie at a step is resolved when the later steps added every tied candidate too.
    let mut causes = Vec::new();
    let mut tie = Vec::new();
    for step in &selection {
        let Some(added) = &step.added else { break };
        if !step.tie.is_empty() && !step.tie.iter().all(|t| chosen_names.contains(t)) {
            tie = step.tie.clone();
            break;
        }
        causes.push(added.clone());
    }
    let kept = causes.len();
    let chosen_fit = if kept == 0 {
        None
    } else {
        // The fit of the first `kept` causes is the one of selection step `kept - 1`.
        let mut f = current_fit.clone();
        if kept < chosen_names.len() {
            // Refit the kept prefix (a later step was not resolved): its fit was the current
            // one at that step; recompute to keep the data flow simple.
            let names: Vec<&str> = causes.iter().map(String::as_str).collect();
            f = fit_joint(model, base, &all, &names, &[], options.effort, options.errors);
            forward_runs += f.as_ref().map(|x| x.forward_runs).unwrap_or(0);
        }
        f
    };
    let chosen_score = if kept == 0 {
        None
    } else {
        rescored.get(kept - 1).cloned()
    };
    let candidates = selection.first().map(|s| s.candidates.clone()).unwrap_or_default();
    let chosen_predictions = match &chosen_fit {
        Some(f) => {
            forward_runs += n;
            predict(model, base, &all, &f.extensions)
        }
        None => baseline_predictions.clone(),
    };
    let gain = Gain {
        before: baseline.heldout_rms,
        after: chosen_score
            .as_ref()
            .map(|c| c.score.heldout_rms)
            .unwrap_or(baseline.heldout_rms),
        before_nll: baseline.heldout_nll,
        after_nll: chosen_score
            .as_ref()
            .map(|c| c.score.heldout_nll)
            .unwrap_or(baseline.heldout_nll),
    };
    let parameters = chosen_score.as_ref().map(|c| c.parameters.clone()).unwrap_or_default();
    let params_text = parameters
        .iter()
        .map(|p| format!("{} = {:.4}", p.name, p.value))
        .collect::<Vec<_>>()
        .join(", ");
    let mut verdict = match (causes.as_slice(), tie.is_empty()) {
        ([], false) => format!("tie: {} explain the data equally well", tie.join(" and ")),
        ([], true) => "nothing explains the data better than the baseline beyond the noise".to_string(),
        (named, _) => format!(
            "{}: {} ({params_text}); held-out RMS residual {:.2} -> {:.2} sigma",
            if named.len() == 1 { "cause" } else { "causes" },
            named.join(" + "),
            gain.before,
            gain.after
        ),
    };
    if !causes.is_empty() && !tie.is_empty() {
        let _ = write!(
            verdict,
            "; then a tie: {} explain the rest equally well",
            tie.join(" and ")
        );
    }
    // Outliers under the uncertainties of the last step (those the chosen model was fitted with).
    let last_step: Vec<&MeasuredImpact> = scoring.all.iter().collect();
    let outlier_list = likelihood::outliers(&last_step, &chosen_predictions, options.errors)
        .into_iter()
        .map(|(k, r)| OutlierImpact {
            line: all[k].line,
            v0: all[k].v0,
            beta: all[k].beta,
            residual: r,
            weight: options.errors.weight(r),
            near_threshold: conditions.get(k).is_some_and(ConditionSensitivity::near_threshold),
        })
        .collect();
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
        cause: causes.first().cloned(),
        causes,
        tie,
        parameters,
        gain,
        verdict,
        selection,
        outliers: outlier_list,
        conditions,
        forward_runs,
        baseline_predictions,
        chosen_predictions,
    })
}

#[cfg(test)]
mod tests;
