//! The types every model's run shares: its control (cancel flag, progress callback), its
//! report, why it stopped and its error. They sit below the models ([`crate::cel`],
//! [`crate::rom`]) that use them and the dispatch ([`crate::run`]) that re-exports them, so
//! no model imports the dispatch.
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::metrics::{Summary, TimeSeries};
use crate::scenario::{ModelKind, Scenario, ScenarioError};

/// Progress of a running impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time (s).
    pub time: f64,
    /// Scheduled duration (s).
    pub duration: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Cancellation and progress reporting for a run. Cancellation is cooperative: models check
/// the flag every few steps.
#[derive(Clone, Default)]
pub struct RunControl {
    /// Set to true to stop the run; it ends with [`RunError::Cancelled`].
    pub cancel: Arc<AtomicBool>,
    /// Called now and then with the progress.
    pub progress: Option<Arc<dyn Fn(Progress) + Send + Sync>>,
}

impl std::fmt::Debug for RunControl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl")
            .field("cancel", &self.is_cancelled())
            .finish()
    }
}

impl RunControl {
    /// True once cancellation was requested.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Reports progress, if anyone listens.
    pub fn report(&self, p: Progress) {
        if let Some(cb) = &self.progress {
            cb(p);
        }
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scheduled duration elapsed.
    Duration,
    /// The outcome was settled (clear and rising, or sunk).
    Settled,
    /// The sphere left the fluid domain.
    LeftDomain,
}

/// The result of one impact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// The model that ran.
    pub model: ModelKind,
    /// The scenario as given (extensions listed, not applied).
    pub scenario: Scenario,
    /// The metrics.
    pub summary: Summary,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// Time steps taken.
    pub steps: u64,
    /// Wall-clock time (s).
    pub wall_time: f64,
    /// Sound speed of the water the run used (m/s): recorded because it may be lowered.
    pub sound_speed: f64,
    /// Solver version.
    pub solver_version: String,
    /// The time series.
    pub series: TimeSeries,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Cancelled at simulated time `time` (s).
    #[error("cancelled at t = {time} s")]
    Cancelled {
        /// Simulated time (s).
        time: f64,
    },
    /// The model is not available in this build.
    #[error("model `{0}` is not available in this build")]
    Unavailable(&'static str),
    /// The sphere's solver failed (an inverted element, a non-finite value...).
    #[error("sphere solver failed at t = {time} s: {source}")]
    Fem {
        /// Simulated time (s).
        time: f64,
        /// What failed and where.
        #[source]
        source: crate::fem::FemError,
    },
    /// The water's solver failed (a non-finite value, an unstable step...).
    #[error("water solver failed at t = {time} s: {source}")]
    Fluid {
        /// Simulated time (s).
        time: f64,
        /// What failed and where.
        #[source]
        source: crate::fluid::FluidError,
    },
    /// Writing an output file failed.
    #[error("writing `{path}`: {message}")]
    Output {
        /// The file or directory.
        path: String,
        /// The system's words.
        message: String,
    },
    /// The numerics failed (a non-finite value, an inverted element...), with the model's words.
    #[error("numerical failure at t = {time} s: {message}")]
    Numerical {
        /// Simulated time (s).
        time: f64,
        /// What failed and where.
        message: String,
    },
    /// A run handed to the service's queue did not come back with a result.
    #[error("queued case {case}: {message}")]
    Remote {
        /// The case id (-1 when no case was created).
        case: i64,
        /// The queue's or the worker's words.
        message: String,
    },
}
