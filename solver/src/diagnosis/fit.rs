//! Fitting a candidate extension's parameters to measured impacts.
//!
//! Each parameter is searched inside a physical range through a smooth bounded transform,
//! theta = lo + (hi - lo) s(u) (or its logarithmic analogue), s the logistic function, so the
//! unconstrained Levenberg-Marquardt iteration (crate `levenberg-marquardt`) never leaves the
//! range. The objective is the sum of squared pseudo-residuals of the error model (the
//! chi-square for Gaussian errors, see [`super::likelihood`]); a coarse grid over the range
//! gives the best few starts, each iterated to its optimum (the likelihood can have several
//! basins), and the outcome term of the likelihood enters the score of every point. Several
//! extensions can be fitted jointly ([`fit_joint`], the forward selection's refit).
//! The Jacobian is a forward difference in u with step [`FitEffort::fd_step`] (default
//! [`FD_STEP`]): large enough to step over the time quantisation of the models' metrics. A
//! coarse CEL run is not smooth in its parameters on that scale (the discrete coupling and the
//! sampling jitter its metrics by more than a 0.15 % change of V0 moves them), so a CEL
//! diagnosis uses a larger step ([`CEL_FD_STEP`]).
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};

use super::forward::{ForwardModel, scenario_for};
use super::likelihood::{ErrorModel, Evaluation, evaluate_with};
use super::measured::MeasuredImpact;
use crate::metrics::Summary;
use crate::scenario::{Extension, Scenario};

/// Forward-difference step in the transformed parameter u.
pub const FD_STEP: f64 = 0.02;

/// Forward-difference step in u for the CEL model: 0.25, i.e. 1.9 % of V0 for the speed bias
/// at its baseline (d scale / d u = 0.3 x 0.25 at u = 0).
pub const CEL_FD_STEP: f64 = 0.25;

/// The searched range of one parameter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ParamSpace {
    /// Parameter name (as in [`Extension::parameters`]).
    pub name: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// The value at which the extension is the baseline model.
    pub baseline: f64,
    /// Search in log space.
    pub log: bool,
}

impl ParamSpace {
    /// theta(u).
    pub fn value(&self, u: f64) -> f64 {
        let s = 1.0 / (1.0 + (-u).exp());
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * s).exp()
        } else {
            self.lo + (self.hi - self.lo) * s
        }
    }

    /// d theta / d u.
    pub fn derivative(&self, u: f64) -> f64 {
        let s = 1.0 / (1.0 + (-u).exp());
        let ds = s * (1.0 - s);
        if self.log {
            self.value(u) * (self.hi.ln() - self.lo.ln()) * ds
        } else {
            (self.hi - self.lo) * ds
        }
    }

    /// u at the fraction `s` of the range (0 < s < 1).
    pub fn u_at(s: f64) -> f64 {
        (s / (1.0 - s)).ln()
    }
}

/// The parameter ranges searched for an extension; `base` gives the baseline values that
/// depend on the scenario (Poisson's ratio, fluid cell size).
pub fn search_space(name: &str, base: &Scenario) -> Vec<ParamSpace> {
    let p = |name, lo, hi, baseline, log| ParamSpace {
        name,
        lo,
        hi,
        baseline,
        log,
    };
    match name {
        "fast_relaxation" => vec![p("g", 0.0, 0.6, 0.0, false), p("tau", 2e-4, 0.05, 0.0, true)],
        "strain_stiffening" => vec![p("alpha", 1.0, 8.0, 2.0, false)],
        "interface_friction" => vec![p("mu", 0.0, 1.0, 0.0, false)],
        "compressibility" => vec![p("poisson_ratio", 0.40, 0.4995, base.sphere.poisson_ratio, false)],
        "impact_speed_bias" => vec![p("scale", 0.85, 1.15, 1.0, false)],
        "fluid_resolution" => vec![p("mesh_size", 0.0015, 0.012, base.tank.mesh_size, true)],
        // Switches without parameters (k = 0).
        "cut_cell_coupling" | "penalty_coupling" => Vec::new(),
        _ => Vec::new(),
    }
}

/// One evaluated point of a fit's search: parameter values and the NLL there.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProfilePoint {
    /// Parameter values, in the fit's parameter order.
    pub values: Vec<f64>,
    /// NLL at these values.
    pub nll: f64,
}

/// A fitted candidate (one extension or several fitted jointly).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CandidateFit {
    /// Extension name (names joined by `+` for a joint fit).
    pub name: String,
    /// The fitted extensions, in the order asked for.
    pub extensions: Vec<Extension>,
    /// The fitted extension (the last one of a joint fit: the one added).
    pub extension: Extension,
    /// Parameter values, in [`Extension::parameters`] order, extension after extension.
    pub values: Vec<f64>,
    /// Standard errors from the Gauss-Newton covariance (J^T J)^-1.
    pub sigmas: Vec<f64>,
    /// Transformed parameters at the optimum (a warm start for refits).
    #[serde(skip)]
    pub u: Vec<f64>,
    /// The fit at the optimum.
    pub evaluation: Evaluation,
    /// Every point the search evaluated as a whole (the start grid and each start's end),
    /// for likelihood profiles.
    pub profile: Vec<ProfilePoint>,
    /// Forward runs spent.
    pub forward_runs: usize,
}

/// Runs the model with `extension` at every impact.
pub fn predict(
    model: &dyn ForwardModel,
    base: &Scenario,
    impacts: &[&MeasuredImpact],
    extensions: &[Extension],
) -> Vec<Option<Summary>> {
    let scenarios: Vec<Scenario> = impacts.iter().map(|m| scenario_for(base, m, extensions)).collect();
    model.run_batch(&scenarios).into_iter().map(Result::ok).collect()
}

struct Problem<'a> {
    model: &'a dyn ForwardModel,
    base: &'a Scenario,
    impacts: &'a [&'a MeasuredImpact],
    names: &'a [&'a str],
    space: &'a [ParamSpace],
    errors: ErrorModel,
    fd_step: f64,
    u: DVector<f64>,
    cache: Option<(DVector<f64>, Evaluation)>,
    runs: usize,
}

impl Problem<'_> {
    fn extensions_at(&self, u: &[f64]) -> Vec<Extension> {
        let values: Vec<f64> = self.space.iter().zip(u).map(|(p, &x)| p.value(x)).collect();
        extensions_from(self.names, self.base, &values)
    }

    /// Evaluations at several points in one batch (so a parallel model sees one large batch).
    fn evaluate_many(&mut self, points: &[Vec<f64>]) -> Vec<Evaluation> {
        let mut scenarios = Vec::with_capacity(points.len() * self.impacts.len());
        for u in points {
            let ext = self.extensions_at(u);
            scenarios.extend(self.impacts.iter().map(|m| scenario_for(self.base, m, &ext)));
        }
        self.runs += scenarios.len();
        let results: Vec<Option<Summary>> = self.model.run_batch(&scenarios).into_iter().map(Result::ok).collect();
        results
            .chunks(self.impacts.len().max(1))
            .map(|preds| evaluate_with(self.impacts, preds, self.errors))
            .collect()
    }

    fn evaluation_at_current(&mut self) -> Evaluation {
        if let Some((u, e)) = &self.cache
            && *u == self.u
        {
            return e.clone();
        }
        let u = self.u.as_slice().to_vec();
        let e = self.evaluate_many(&[u]).remove(0);
        self.cache = Some((self.u.clone(), e.clone()));
        e
    }

    fn values(&self, u: &[f64]) -> Vec<f64> {
        self.space.iter().zip(u).map(|(p, &x)| p.value(x)).collect()
    }
}

/// The extensions `names` with their parameters taken in turn from `values`.
fn extensions_from(names: &[&str], base: &Scenario, values: &[f64]) -> Vec<Extension> {
    let mut at = 0;
    names
        .iter()
        .map(|n| {
            let k = search_space(n, base).len();
            let e = Extension::from_parameters(n, &values[at..at + k])
                .expect("search spaces use the extension's own parameters");
            at += k;
            e
        })
        .collect()
}

impl Problem<'_> {
    fn set_params(&mut self, x: &DVector<f64>) {
        self.u.copy_from(x);
    }
}

/// A wrapper that computes lazily through interior mutability, since the crate's trait
/// methods take `&self`.
struct LazyProblem<'a>(std::cell::RefCell<Problem<'a>>);

impl LeastSquaresProblem<f64, Dyn, Dyn> for LazyProblem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.0.borrow_mut().set_params(x);
    }

    fn params(&self) -> DVector<f64> {
        self.0.borrow().u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let mut p = self.0.borrow_mut();
        let e = p.evaluation_at_current();
        let r = DVector::from_vec(e.pseudo);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut p = self.0.borrow_mut();
        let r0 = DVector::from_vec(p.evaluation_at_current().pseudo);
        let n = p.u.len();
        let h = p.fd_step;
        let points: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let mut u = p.u.as_slice().to_vec();
                u[k] += h;
                u
            })
            .collect();
        let evals = p.evaluate_many(&points);
        let mut j = DMatrix::zeros(r0.len(), n);
        for (k, e) in evals.iter().enumerate() {
            for (i, (ri, r0i)) in e.pseudo.iter().zip(r0.iter()).enumerate() {
                j[(i, k)] = (ri - r0i) / h;
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// How hard to try.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitEffort {
    /// Grid points per parameter for the start (0 = use the warm start only). A
    /// one-parameter search gets 2 g - 1 points.
    pub grid_per_parameter: usize,
    /// Levenberg-Marquardt starts: the best this many points of the grid, each iterated to
    /// its optimum (the likelihood can have several basins, and a strong effect at the edge
    /// of a range must not be lost to a shallow basin near the start).
    pub starts: usize,
    /// Levenberg-Marquardt patience (evaluations = patience x (parameters + 1)).
    pub patience: usize,
    /// Forward-difference step of the Jacobian in the transformed parameter u.
    pub fd_step: f64,
}

/// Fits extension `name` to `impacts`, from `warm_start` (transformed parameters) if given
/// and the effort's grid is 0, else from the best points of a grid over the search space.
pub fn fit_candidate(
    model: &dyn ForwardModel,
    base: &Scenario,
    impacts: &[&MeasuredImpact],
    name: &str,
    warm_start: Option<&[f64]>,
    effort: FitEffort,
    errors: ErrorModel,
) -> Option<CandidateFit> {
    match warm_start {
        Some(u) if effort.grid_per_parameter == 0 => fit_joint(model, base, impacts, &[name], u, effort, errors),
        Some(u) => {
            // A grid plus the warm start as one more start point.
            let mut fit = fit_joint(model, base, impacts, &[name], &[], effort, errors)?;
            let warm = fit_joint(
                model,
                base,
                impacts,
                &[name],
                u,
                FitEffort {
                    grid_per_parameter: 0,
                    ..effort
                },
                errors,
            )?;
            if warm.evaluation.nll < fit.evaluation.nll {
                let runs = fit.forward_runs + warm.forward_runs;
                fit = CandidateFit {
                    forward_runs: runs,
                    ..warm
                };
            }
            Some(fit)
        }
        None => fit_joint(model, base, impacts, &[name], &[], effort, errors),
    }
}

/// Fits the extensions `names` jointly. The first `prefix.len()` transformed parameters start
/// at `prefix` (an earlier fit's optimum, held there on the grid); the rest start from the
/// best [`FitEffort::starts`] points of a grid over their ranges. With no parameters left to
/// grid (or a grid of 0) the fit starts at `prefix` alone (then it must cover every
/// parameter). Each start is iterated by Levenberg-Marquardt; the best end point is kept.
pub fn fit_joint(
    model: &dyn ForwardModel,
    base: &Scenario,
    impacts: &[&MeasuredImpact],
    names: &[&str],
    prefix: &[f64],
    effort: FitEffort,
    errors: ErrorModel,
) -> Option<CandidateFit> {
    let space: Vec<ParamSpace> = names.iter().flat_map(|n| search_space(n, base)).collect();
    let known = |n: &str| {
        let at: Vec<f64> = search_space(n, base).iter().map(|p| p.value(0.0)).collect();
        Extension::from_parameters(n, &at).is_some()
    };
    if names.is_empty() || !names.iter().all(|n| known(n)) || impacts.is_empty() {
        return None;
    }
    if prefix.len() > space.len() {
        return None;
    }
    let free = space.len() - prefix.len();
    let mut problem = Problem {
        model,
        base,
        impacts,
        names,
        space: &space,
        errors,
        fd_step: effort.fd_step,
        u: DVector::zeros(space.len()),
        cache: None,
        runs: 0,
    };
    let mut profile = Vec::new();
    let starts: Vec<Vec<f64>> = if free == 0 || effort.grid_per_parameter == 0 {
        if free > 0 {
            return None;
        }
        vec![prefix.to_vec()]
    } else {
        // One-parameter searches get a finer grid: the likelihood along one axis can have a
        // shallow second basin, and the points are cheap.
        let k = if free == 1 {
            2 * effort.grid_per_parameter.max(2) - 1
        } else {
            effort.grid_per_parameter.max(2)
        };
        let fractions: Vec<f64> = (0..k).map(|i| (i as f64 + 0.5) / k as f64).collect();
        let mut points: Vec<Vec<f64>> = vec![prefix.to_vec()];
        for _ in 0..free {
            points = points
                .into_iter()
                .flat_map(|p| {
                    fractions.iter().map(move |&s| {
                        let mut q = p.clone();
                        q.push(ParamSpace::u_at(s));
                        q
                    })
                })
                .collect();
        }
        let evals = problem.evaluate_many(&points);
        for (u, e) in points.iter().zip(&evals) {
            profile.push(ProfilePoint {
                values: problem.values(u),
                nll: e.nll,
            });
        }
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| evals[a].nll.total_cmp(&evals[b].nll));
        order
            .into_iter()
            .take(effort.starts.max(1))
            .map(|i| points[i].clone())
            .collect()
    };
    let mut best: Option<(Vec<f64>, Evaluation)> = None;
    for start in starts {
        problem.u = DVector::from_vec(start.clone());
        problem.cache = None;
        if space.is_empty() {
            // A switch without parameters: nothing to iterate.
            let e = problem.evaluation_at_current();
            best = Some((Vec::new(), e));
            break;
        }
        let lazy = LazyProblem(std::cell::RefCell::new(problem));
        let (lazy, _report) = LevenbergMarquardt::new()
            .with_patience(effort.patience.max(1))
            .minimize(lazy);
        problem = lazy.0.into_inner();
        let mut u = problem.u.as_slice().to_vec();
        let mut evaluation = problem.evaluation_at_current();
        // Guard: keep the start if the iteration went astray (a non-finite step, a worse
        // point).
        let start_eval = problem.evaluate_many(std::slice::from_ref(&start)).remove(0);
        if evaluation.nll.is_nan() || evaluation.nll > start_eval.nll {
            u = start;
            evaluation = start_eval;
        }
        profile.push(ProfilePoint {
            values: problem.values(&u),
            nll: evaluation.nll,
        });
        if best.as_ref().is_none_or(|(_, b)| evaluation.nll < b.nll) {
            best = Some((u, evaluation));
        }
    }
    let (u, evaluation) = best?;
    problem.u = DVector::from_vec(u.clone());
    problem.cache = Some((problem.u.clone(), evaluation.clone()));
    let values = problem.values(&u);
    let sigmas = parameter_sigmas(&LazyProblem(std::cell::RefCell::new(problem)), &space, &u);
    let extensions = extensions_from(names, base, &values);
    Some(CandidateFit {
        name: names.join("+"),
        extension: *extensions.last()?,
        extensions,
        values,
        sigmas: sigmas.0,
        u,
        evaluation,
        profile,
        forward_runs: sigmas.1,
    })
}

/// Standard errors sqrt(diag (J^T J)^-1) mapped through d theta / d u; also returns the
/// forward runs the problem spent in all.
fn parameter_sigmas(problem: &LazyProblem<'_>, space: &[ParamSpace], u: &[f64]) -> (Vec<f64>, usize) {
    if space.is_empty() {
        return (Vec::new(), problem.0.borrow().runs);
    }
    let sig = problem
        .jacobian()
        .and_then(|j| (j.transpose() * &j).try_inverse())
        .map(|cov| {
            space
                .iter()
                .enumerate()
                .map(|(k, p)| cov[(k, k)].max(0.0).sqrt() * p.derivative(u[k]).abs())
                .collect()
        })
        .unwrap_or_else(|| vec![f64::INFINITY; space.len()]);
    (sig, problem.0.borrow().runs)
}
