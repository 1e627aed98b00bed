//! Forward runs: the model evaluated at measured conditions. A diagnosis asks for batches of
//! scenarios, so an implementation may run them on local threads ([`LocalForward`]) or as
//! cases on the service's workers. [`CachedForward`] wraps any of them and runs each distinct
//! scenario once: a diagnosis asks for the same run many times (the fit's start point again
//! after the iteration, the folds' refits warm-started at the full-data optimum, whose
//! residuals and Jacobian the full fit already computed for the same impacts).
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::measured::MeasuredImpact;
use crate::metrics::Summary;
use crate::run::{RunControl, RunError, run};
use crate::scenario::{Extension, Scenario};

/// Runs batches of scenarios.
pub trait ForwardModel: Sync {
    /// A label for reports (e.g. `rom (local, 2 threads)`).
    fn label(&self) -> String;
    /// Runs every scenario; results in the same order.
    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, RunError>>;
}

/// Runs scenarios in this process with rayon; deterministic (results by index).
#[derive(Debug, Clone, Default)]
pub struct LocalForward {
    /// Cancellation for every run of the batch.
    pub control: RunControl,
}

impl ForwardModel for LocalForward {
    fn label(&self) -> String {
        format!("local ({} threads)", rayon::current_num_threads())
    }

    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, RunError>> {
        scenarios
            .par_iter()
            .map(|s| run(s, &self.control).map(|r| r.summary))
            .collect()
    }
}

/// A [`ForwardModel`] that remembers every successful run by the [`Scenario::input_hash`]
/// (the SHA-256 of the canonical scenario JSON with the solver version) of the scenario as
/// run, [`Scenario::effective`] (its extensions applied), so an identical run asked for
/// again, in the same batch or a later one, is not run again, whichever extensions reach it
/// (a penalty-coupled base with the `cut_cell_coupling` switch and a cut-cell base are one
/// run). Sound because every model runs the effective scenario and is deterministic
/// (bit-identical results for equal inputs). Failed runs are not remembered: they run again
/// if asked again.
#[derive(Debug, Default)]
pub struct CachedForward<M> {
    inner: M,
    cache: Mutex<HashMap<String, Summary>>,
    requested: AtomicUsize,
    computed: AtomicUsize,
}

impl<M: ForwardModel> CachedForward<M> {
    /// Wraps `inner`.
    pub fn new(inner: M) -> Self {
        Self {
            inner,
            cache: Mutex::new(HashMap::new()),
            requested: AtomicUsize::new(0),
            computed: AtomicUsize::new(0),
        }
    }

    /// The wrapped model.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// Runs asked for so far.
    pub fn requested(&self) -> usize {
        self.requested.load(Ordering::Relaxed)
    }

    /// Runs handed to the inner model so far (the rest came from the cache).
    pub fn computed(&self) -> usize {
        self.computed.load(Ordering::Relaxed)
    }
}

impl<M: ForwardModel> ForwardModel for CachedForward<M> {
    fn label(&self) -> String {
        format!("{}, cached", self.inner.label())
    }

    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<Result<Summary, RunError>> {
        self.requested.fetch_add(scenarios.len(), Ordering::Relaxed);
        let keys: Vec<String> = scenarios.iter().map(|s| s.effective().input_hash()).collect();
        // The distinct scenarios not in the cache, each once.
        let mut missing: Vec<usize> = Vec::new();
        {
            let cache = self.cache.lock().expect("cache lock");
            let mut seen = std::collections::HashSet::new();
            for (i, k) in keys.iter().enumerate() {
                if !cache.contains_key(k) && seen.insert(k.as_str()) {
                    missing.push(i);
                }
            }
        }
        let batch: Vec<Scenario> = missing.iter().map(|&i| scenarios[i].clone()).collect();
        self.computed.fetch_add(batch.len(), Ordering::Relaxed);
        let mut fresh: HashMap<&str, Option<Result<Summary, RunError>>> = HashMap::new();
        for (&i, r) in missing.iter().zip(self.inner.run_batch(&batch)) {
            fresh.insert(keys[i].as_str(), Some(r));
        }
        let mut cache = self.cache.lock().expect("cache lock");
        for (k, r) in &fresh {
            if let Some(Ok(s)) = r {
                cache.insert(k.to_string(), s.clone());
            }
        }
        let mut failed: HashMap<&str, String> = HashMap::new();
        keys.iter()
            .map(|k| {
                if let Some(s) = cache.get(k) {
                    return Ok(s.clone());
                }
                // A failure in this batch: the model's own error for the first copy of the
                // scenario, its words for further copies.
                match fresh.get_mut(k.as_str()).and_then(Option::take) {
                    Some(Err(e)) => {
                        failed.insert(k.as_str(), e.to_string());
                        Err(e)
                    }
                    _ => Err(RunError::Numerical {
                        time: f64::NAN,
                        message: failed.get(k.as_str()).cloned().unwrap_or_default(),
                    }),
                }
            })
            .collect()
    }
}

/// The scenario of one measured impact: `base` with the impact's recorded conditions and
/// the candidate's extensions. Time series sampling is coarsened: a diagnosis needs the
/// metrics only.
pub fn scenario_for(base: &Scenario, impact: &MeasuredImpact, extensions: &[Extension]) -> Scenario {
    let mut s = base.clone();
    s.impact.v0 = impact.v0;
    s.impact.beta = impact.beta;
    if let Some(g) = impact.shear_modulus {
        s.sphere.shear_modulus = g;
    }
    s.extensions.extend_from_slice(extensions);
    s.outputs.snapshot_times.clear();
    s.outputs.vtk = false;
    s
}
