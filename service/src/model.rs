//! The boundary between the queue and the physics: a resolved case goes in, metrics come out.
//!
//! The queue knows nothing about impact physics. It hands a [`ResolvedCase`] (the sweep's
//! scenario with every default filled in, plus the case's impact speed, angle and stiffness)
//! to a [`CaseRunner`], on a blocking thread, and stores the [`CaseOutput`]. A
//! [`ModelRegistry`] maps the scenario's `model` key (`synthetic`, `rom`, `cel`) to a
//! [`Model`], which also validates and resolves scenarios at submission time and names the
//! version that goes into a case's input hash.
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ricochet_solver::cost::CostLimits;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

/// One case, fully resolved: what a model needs to run it, and what its input hash covers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ResolvedCase {
    /// The scenario with every default filled in (a scenario file's keys; `model` among them).
    #[schema(value_type = Object)]
    pub scenario: Map<String, Value>,
    /// Impact speed V0, m/s.
    pub v0: f64,
    /// Impact angle below the horizontal, degrees: V0 = V0 (cos beta, -sin beta, 0).
    pub beta: f64,
    /// Long-term shear modulus of the sphere, Pa; `None` exactly when `rigid`.
    pub shear_modulus: Option<f64>,
    /// The rigid-sphere limit.
    pub rigid: bool,
    /// A throw: the ball followed through every skip with these settings ([`crate::design`]);
    /// absent for one impact (and then not in the input or its hash).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub throw: Option<ricochet_solver::throw::ThrowSpec>,
}

impl ResolvedCase {
    /// The `model` key of the scenario (`synthetic`, `rom`, `cel`).
    pub fn model(&self) -> &str {
        self.scenario.get("model").and_then(Value::as_str).unwrap_or("")
    }

    /// The stiffness as one label: the shear modulus in Pa, or `rigid`.
    pub fn stiffness_label(&self) -> String {
        stiffness_label(self.shear_modulus, self.rigid)
    }
}

/// `"rigid"` or the shear modulus in Pa as the shortest decimal that round-trips.
pub fn stiffness_label(shear_modulus: Option<f64>, rigid: bool) -> String {
    match (rigid, shear_modulus) {
        (true, _) | (false, None) => "rigid".to_owned(),
        (false, Some(g)) => format!("{g}"),
    }
}

/// How an impact ends: the solver's outcome, with its OpenAPI schema.
pub use ricochet_solver::metrics::Outcome;

/// The metrics of one run (docs/model/design.md section 5). `None` where a metric is undefined for the
/// run (for example no exit speed for a sphere that sinks).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Metrics {
    /// skip, transitional or sink.
    pub outcome: Outcome,
    /// Peak strain energy over initial kinetic energy, dimensionless.
    pub energy_ratio: Option<f64>,
    /// Total time in contact with the water t_c, s.
    pub collision_time: Option<f64>,
    /// The run ended while the sphere was still in contact with the water, so
    /// `collision_time` is a lower bound (censored): t_c >= the value.
    #[serde(default)]
    pub collision_time_censored: bool,
    /// Elastic-wave deformation time t_d, s.
    pub deformation_time: Option<f64>,
    /// Speed of the centre when contact is lost, m/s.
    pub exit_speed: Option<f64>,
    /// Angle of the exit velocity above the horizontal, degrees.
    pub exit_angle: Option<f64>,
    /// Largest ratio of the sphere's longest to shortest axis, dimensionless.
    pub max_aspect_ratio: Option<f64>,
}

impl Metrics {
    /// The names of the numeric metrics, in the order of the fields.
    pub const NAMES: [&'static str; 6] = [
        "energy_ratio",
        "collision_time",
        "deformation_time",
        "exit_speed",
        "exit_angle",
        "max_aspect_ratio",
    ];

    /// The numeric metrics by name ([`Metrics::NAMES`]). A new numeric metric is a field,
    /// its name there and its value here; [`Metrics::value`] and
    /// [`Metrics::first_non_finite`] follow.
    pub fn numeric(&self) -> [(&'static str, Option<f64>); 6] {
        let values = [
            self.energy_ratio,
            self.collision_time,
            self.deformation_time,
            self.exit_speed,
            self.exit_angle,
            self.max_aspect_ratio,
        ];
        std::array::from_fn(|i| (Self::NAMES[i], values[i]))
    }

    /// The numeric metric of that name, if it is one and defined.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.numeric()
            .into_iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, v)| v)
    }

    /// The name of the first non-finite metric, if any: a run that produced NaN is
    /// reported as failed rather than stored.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        self.numeric()
            .into_iter()
            .find(|(_, v)| v.is_some_and(|v| !v.is_finite()))
            .map(|(n, _)| n)
    }
}

/// The stored metrics of a solver run (ROM or CEL): the solver's [`Summary`] less what the
/// queue does not keep per case (outcome time, energy books, contact times), which stays in
/// the case's stored series.
///
/// [`Summary`]: ricochet_solver::metrics::Summary
impl From<&ricochet_solver::metrics::Summary> for Metrics {
    fn from(s: &ricochet_solver::metrics::Summary) -> Self {
        Metrics {
            outcome: s.outcome,
            energy_ratio: Some(s.energy_ratio),
            collision_time: Some(s.collision_time),
            collision_time_censored: s.collision_time_censored,
            deformation_time: s.deformation_time,
            exit_speed: Some(s.exit_speed),
            exit_angle: Some(s.exit_angle),
            max_aspect_ratio: Some(s.max_aspect_ratio),
        }
    }
}

/// What a run hands back to the queue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseOutput {
    /// The metrics.
    pub metrics: Metrics,
    /// Optional time series (any JSON; the solver's curves), stored with the result.
    pub time_series: Option<Value>,
    /// Wall-clock time of the run, s.
    pub wall_time: f64,
    /// The model version that produced it (recorded with the result).
    pub solver_version: String,
    /// A throw's own metrics (stored beside the first impact's `metrics`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub throw: Option<crate::design::ThrowMetrics>,
}

/// Why a run did not produce an output.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The model saw the cancel flag and stopped early.
    #[error("cancelled")]
    Cancelled,
    /// The run failed. `permanent` failures (bad input, a model that cannot run the case)
    /// are discarded at once; others are retried with backoff.
    #[error("{message}")]
    Failed {
        /// What went wrong, with the quantity and where.
        message: String,
        /// Whether retrying cannot help.
        permanent: bool,
    },
}

impl RunError {
    /// A failure that retrying cannot fix.
    pub fn permanent(message: impl Into<String>) -> RunError {
        RunError::Failed {
            message: message.into(),
            permanent: true,
        }
    }

    /// A failure worth retrying.
    pub fn transient(message: impl Into<String>) -> RunError {
        RunError::Failed {
            message: message.into(),
            permanent: false,
        }
    }
}

/// Cooperative cancellation: the worker sets it (sweep cancelled, lease lost, shutdown) and
/// the model checks it between steps and returns [`RunError::Cancelled`].
#[derive(Debug, Clone, Default)]
pub struct CancelFlag(Arc<AtomicBool>);

impl CancelFlag {
    /// A flag that is not set.
    pub fn new() -> CancelFlag {
        CancelFlag::default()
    }

    /// Asks the run to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Release);
    }

    /// Whether the run was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Acquire)
    }

    /// The shared flag itself, for a solver that takes an `Arc<AtomicBool>`.
    pub fn as_atomic(&self) -> &Arc<AtomicBool> {
        &self.0
    }
}

/// Runs one resolved case. Called on a blocking thread; may take minutes; must check
/// `cancel` regularly.
pub trait CaseRunner: Send + Sync {
    /// Runs the case to its metrics.
    fn run(&self, case: &ResolvedCase, cancel: &CancelFlag) -> Result<CaseOutput, RunError>;

    /// Checks the case's estimated cost against `limits` before it is queued or run (see
    /// [`crate::admission`]); the error names the field (relative to the case:
    /// `scenario.tank.mesh_size`). A model without a cost estimate accepts every case.
    fn check_cost(&self, _case: &ResolvedCase, _limits: &CostLimits) -> Result<(), FieldError> {
        Ok(())
    }
}

/// A validation failure naming the field (a dotted path such as `scenario.mesh_size` or
/// `cases[3].beta`) and the reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize, ToSchema)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// The offending field, as a path from the top of the submission.
    pub field: String,
    /// Why it was rejected.
    pub message: String,
}

impl FieldError {
    /// A new error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> FieldError {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with `prefix.` put before the field.
    pub fn under(self, prefix: &str) -> FieldError {
        let field = if self.field.is_empty() {
            prefix.to_owned()
        } else if self.field.starts_with('[') {
            format!("{prefix}{}", self.field)
        } else {
            format!("{prefix}.{}", self.field)
        };
        FieldError { field, ..self }
    }
}

/// One impact model as the service sees it.
pub trait Model: CaseRunner {
    /// The `model` key that selects it.
    fn name(&self) -> &'static str;

    /// The version recorded with results and hashed into input hashes: a new version never
    /// reuses an old result.
    fn version(&self) -> String;

    /// Validates the sweep's scenario overrides (field paths relative to `scenario`) and
    /// returns the scenario with every default filled in, `model` included.
    fn resolve_scenario(&self, overrides: &Map<String, Value>) -> Result<Map<String, Value>, FieldError>;

    /// The long-term shear modulus of the resolved scenario, Pa: the stiffness of a case
    /// that names none.
    fn default_shear_modulus(&self, scenario: &Map<String, Value>) -> f64;

    /// The JSON Schema of the `scenario` overrides this model takes (without `model`, which
    /// the document adds): by default the shape of [`Model::resolve_scenario`]'s defaults
    /// ([`schema_of_value`]), every object closed to other keys.
    fn scenario_schema(&self) -> Value {
        let mut s = schema_of_value(&Value::Object(self.resolve_scenario(&Map::new()).unwrap_or_default()));
        if let Some(p) = s.get_mut("properties").and_then(Value::as_object_mut) {
            p.remove("model");
        }
        s
    }

    /// Completes and checks one case: a model may write the case's values into the
    /// scenario so that what is stored and hashed is exactly what runs. Field paths are
    /// relative to the case (`v0`, `scenario.water.sound_speed`).
    fn resolve_case(&self, case: ResolvedCase) -> Result<ResolvedCase, FieldError> {
        Ok(case)
    }
}

/// The models this build can run, by name, and itself a [`CaseRunner`] that dispatches on
/// the case's `model` key.
#[derive(Clone, Default)]
pub struct ModelRegistry {
    models: BTreeMap<&'static str, Arc<dyn Model>>,
}

impl std::fmt::Debug for ModelRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelRegistry")
            .field("models", &self.models.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// The model a scenario gets when it names none: the solver's default (the CEL run).
pub fn default_model() -> &'static str {
    ricochet_solver::scenario::ModelKind::default().name()
}

impl ModelRegistry {
    /// An empty registry.
    pub fn empty() -> ModelRegistry {
        ModelRegistry::default()
    }

    /// Adds (or replaces) a model.
    pub fn register(&mut self, model: Arc<dyn Model>) {
        self.models.insert(model.name(), model);
    }

    /// The model of that name.
    pub fn get(&self, name: &str) -> Option<&Arc<dyn Model>> {
        self.models.get(name)
    }

    /// The names of the registered models.
    pub fn names(&self) -> Vec<&'static str> {
        self.models.keys().copied().collect()
    }

    /// The model a scenario selects, or a field error naming `scenario.model`.
    pub fn select(&self, overrides: &Map<String, Value>) -> Result<&Arc<dyn Model>, FieldError> {
        let name = match overrides.get("model") {
            None => default_model(),
            Some(Value::String(s)) => s.as_str(),
            Some(other) => {
                return Err(FieldError::new(
                    "model",
                    format!("expected a string naming the model, got {}", json_kind(other)),
                ));
            }
        };
        self.get(name).ok_or_else(|| {
            FieldError::new(
                "model",
                format!("unknown model \"{name}\"; this build has: {}", self.names().join(", ")),
            )
        })
    }
}

impl CaseRunner for ModelRegistry {
    fn run(&self, case: &ResolvedCase, cancel: &CancelFlag) -> Result<CaseOutput, RunError> {
        match self.get(case.model()) {
            Some(model) => model.run(case, cancel),
            None => Err(RunError::permanent(format!(
                "scenario.model: model \"{}\" is not available on this worker (it has: {})",
                case.model(),
                self.names().join(", ")
            ))),
        }
    }

    fn check_cost(&self, case: &ResolvedCase, limits: &CostLimits) -> Result<(), FieldError> {
        match self.get(case.model()) {
            Some(model) => model.check_cost(case, limits),
            None => Ok(()),
        }
    }
}

/// The JSON Schema of values shaped like `v`: objects with `v`'s keys (each optional) and no
/// others, arrays of items shaped like the first (any items when empty), integers, numbers,
/// booleans, strings; `null` (an unset option) admits any value.
pub fn schema_of_value(v: &Value) -> Value {
    match v {
        Value::Null => serde_json::json!({}),
        Value::Bool(_) => serde_json::json!({"type": "boolean"}),
        Value::Number(n) if n.is_f64() => serde_json::json!({"type": "number"}),
        Value::Number(_) => serde_json::json!({"type": "integer"}),
        Value::String(_) => serde_json::json!({"type": "string"}),
        Value::Array(a) => match a.first() {
            Some(first) => serde_json::json!({"type": "array", "items": schema_of_value(first)}),
            None => serde_json::json!({"type": "array"}),
        },
        Value::Object(m) => {
            let props: Map<String, Value> = m.iter().map(|(k, v)| (k.clone(), schema_of_value(v))).collect();
            serde_json::json!({"type": "object", "properties": props, "additionalProperties": false})
        }
    }
}

/// A short name of a JSON value's kind for error messages.
pub fn json_kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
