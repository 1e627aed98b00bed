//! The solver's impact models, `rom` and `cel`, behind the [`Model`] trait.
//!
//! A sweep's `scenario` table is a set of overrides of the solver's default scenario
//! ([`ricochet_solver::scenario::Scenario`], the seed case of docs/model/design.md section 3). Each case
//! writes its speed, angle and stiffness into `impact.v0`, `impact.beta` and
//! `sphere.shear_modulus` / `sphere.rigid`, and the whole scenario is then validated by the
//! solver: what is stored, hashed and run is exactly the scenario the solver sees.
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use ricochet_solver::cost::CostLimits;
use ricochet_solver::run::{Progress, RunControl, RunError as SolverRunError, run};
use ricochet_solver::scenario::{ModelKind, SOLVER_VERSION, Scenario, ScenarioError, merge_json};
use serde_json::{Map, Value, json};

use crate::design::ThrowMetrics;
use crate::model::{
    CancelFlag, CaseOutput, CaseRunner, FieldError, Metrics, Model, ModelRegistry, ResolvedCase, RunError,
};

/// The scenario keys a case sets; a sweep's `scenario` may not set them.
const PER_CASE: [(&str, &str, &str); 4] = [
    ("impact", "v0", "v0"),
    ("impact", "beta", "beta"),
    ("sphere", "shear_modulus", "shear_modulus"),
    ("sphere", "rigid", "rigid"),
];

/// Top-level scenario values whose range in the solver's validation
/// ([`Scenario::validate`]) is fixed: (key, lowest, highest).
pub const SCENARIO_RANGES: [(&str, f64, f64); 2] = [("duration", 1e-6, 10.0), ("gravity", 0.0, 100.0)];

/// One of the solver's models.
#[derive(Debug, Clone, Copy)]
pub struct SolverModel {
    kind: ModelKind,
}

impl SolverModel {
    /// The model of that kind.
    pub fn new(kind: ModelKind) -> SolverModel {
        SolverModel { kind }
    }
}

/// Registers `rom` and `cel`.
pub fn register(registry: &mut ModelRegistry) {
    registry.register(Arc::new(SolverModel::new(ModelKind::Rom)));
    registry.register(Arc::new(SolverModel::new(ModelKind::Cel)));
}

/// The solver's error as a field error (field relative to the scenario).
fn field_error(e: &ScenarioError) -> FieldError {
    match e {
        ScenarioError::Invalid { field, value, reason } => {
            FieldError::new(field.clone(), format!("{}: {reason}", crate::sweep::readable(*value)))
        }
        ScenarioError::Parse(msg) => {
            // serde and the override merge name the field in backticks: "unknown field `x.y`".
            let field = msg
                .split_once('`')
                .and_then(|(_, rest)| rest.split_once('`'))
                .map(|(f, _)| f.to_owned())
                .unwrap_or_default();
            FieldError::new(field, msg.clone())
        }
    }
}

fn scenario_of(case: &ResolvedCase) -> Result<Scenario, ScenarioError> {
    Scenario::from_overrides(&Value::Object(case.scenario.clone()))
}

/// Most samples of a stored time series: a longer series is thinned to every k-th sample
/// (the first and last kept), `time_series.thinned` recording k. Admission refuses cases
/// whose estimate exceeds the limit; this bounds what the ROM's events can add.
pub const MAX_STORED_SAMPLES: usize = 50_000;

/// A run stops once it has taken this many times its estimated steps (plus
/// [`STEP_BUDGET_SLACK`]): a case that would grow without bound ends with that reason.
pub const STEP_BUDGET_FACTOR: u64 = 4;
/// Steps added to the budget, for short runs whose estimate is a few hundred steps.
pub const STEP_BUDGET_SLACK: u64 = 10_000;

/// Thins every column of a serialised series to at most `max` samples (the first and the
/// last kept); returns the stride, or `None` when the series was short enough.
pub fn thin_series(series: &mut Value, max: usize) -> Option<usize> {
    let cols = series.as_object_mut()?;
    let n = cols.values().filter_map(Value::as_array).map(Vec::len).max()?;
    if n <= max || max < 2 {
        return None;
    }
    let stride = (n - 1).div_ceil(max - 1);
    for col in cols.values_mut() {
        if let Value::Array(a) = col {
            let len = a.len();
            let kept: Vec<Value> = std::mem::take(a)
                .into_iter()
                .enumerate()
                .filter(|(i, _)| i % stride == 0 || *i + 1 == len)
                .map(|(_, v)| v)
                .collect();
            *a = kept;
        }
    }
    Some(stride)
}

impl CaseRunner for SolverModel {
    fn run(&self, case: &ResolvedCase, cancel: &CancelFlag) -> Result<CaseOutput, RunError> {
        let start = Instant::now();
        let scenario = scenario_of(case).map_err(|e| RunError::permanent(format!("scenario: {e}")))?;
        let estimate = ricochet_solver::cost::estimate(&scenario);
        let budget = estimate
            .steps
            .saturating_mul(STEP_BUDGET_FACTOR)
            .saturating_add(STEP_BUDGET_SLACK);
        let stopped_at = Arc::new(AtomicU64::new(0));
        let progress: Arc<dyn Fn(Progress) + Send + Sync> = {
            let stopped_at = stopped_at.clone();
            let flag = cancel.as_atomic().clone();
            Arc::new(move |p: Progress| {
                if p.steps > budget && stopped_at.load(Ordering::Relaxed) == 0 {
                    stopped_at.store(p.steps, Ordering::Relaxed);
                    flag.store(true, Ordering::Release);
                }
            })
        };
        let control = RunControl {
            cancel: cancel.as_atomic().clone(),
            progress: Some(progress),
        };
        let failed = |e: SolverRunError| match e {
            SolverRunError::Cancelled { time } if stopped_at.load(Ordering::Relaxed) > 0 => {
                RunError::permanent(format!(
                    "stopped at t = {time:.4e} s after {} steps: the limit is {STEP_BUDGET_FACTOR} x the estimated {} steps + {STEP_BUDGET_SLACK}",
                    stopped_at.load(Ordering::Relaxed),
                    estimate.steps
                ))
            }
            SolverRunError::Cancelled { .. } => RunError::Cancelled,
            other => RunError::permanent(other.to_string()),
        };
        let report = run(&scenario, &control).map_err(failed)?;
        let metrics = Metrics::from(&report.summary);
        if let Some(spec) = &case.throw {
            // A throw: its first impact is the run above (the same scenario and model), whose
            // metrics are the case's; the throw's own are stored beside them.
            let report_throw = ricochet_solver::throw::throw(&scenario, spec, &control).map_err(failed)?;
            let throw = ThrowMetrics::of(&report_throw);
            if let Some(name) = throw.first_non_finite() {
                return Err(RunError::permanent(format!("the throw's {name} is not finite")));
            }
            return Ok(CaseOutput {
                metrics,
                time_series: Some(crate::design::throw_series(&report_throw)),
                wall_time: start.elapsed().as_secs_f64(),
                solver_version: report.solver_version,
                throw: Some(throw),
            });
        }
        let mut series = serde_json::to_value(&report.series)
            .map_err(|e| RunError::permanent(format!("the time series does not serialise: {e}")))?;
        let thinned = thin_series(&mut series, MAX_STORED_SAMPLES);
        let time_series = json!({
            "summary": report.summary,
            "stop_reason": report.stop_reason,
            "steps": report.steps,
            "sound_speed": report.sound_speed,
            "thinned": thinned,
            "series": series,
        });
        Ok(CaseOutput {
            metrics,
            time_series: Some(time_series),
            wall_time: start.elapsed().as_secs_f64(),
            solver_version: report.solver_version,
            throw: None,
        })
    }

    fn check_cost(&self, case: &ResolvedCase, limits: &CostLimits) -> Result<(), FieldError> {
        let scenario = scenario_of(case).map_err(|e| field_error(&e).under("scenario"))?;
        crate::admission::check(&scenario, limits).map(|_| ())
    }
}

impl Model for SolverModel {
    fn name(&self) -> &'static str {
        self.kind.name()
    }

    fn version(&self) -> String {
        SOLVER_VERSION.to_owned()
    }

    fn resolve_scenario(&self, overrides: &Map<String, Value>) -> Result<Map<String, Value>, FieldError> {
        for (table, key, case_key) in PER_CASE {
            if overrides.get(table).and_then(|t| t.get(key)).is_some() {
                return Err(FieldError::new(
                    format!("{table}.{key}"),
                    format!("set per case (grid.{case_key} or cases[].{case_key}), not in the scenario"),
                ));
            }
        }
        let mut o = overrides.clone();
        o.insert("model".into(), Value::from(self.kind.name()));
        // Merge and type-check only: the ranges are checked per case in `resolve_case`, since
        // some depend on the case (the sound speed must be at least 10 V0).
        let mut base = serde_json::to_value(Scenario::default()).expect("the default scenario serialises");
        merge_json(&mut base, &Value::Object(o)).map_err(|e| field_error(&e))?;
        let mut scenario: Scenario =
            serde_json::from_value(base).map_err(|e| field_error(&ScenarioError::Parse(e.to_string())))?;
        // As the scenario parsers: a sweep that shortens the run keeps the default snapshots
        // that fit.
        if overrides.get("outputs").and_then(|o| o.get("snapshot_times")).is_none() {
            scenario.drop_snapshots_after_end();
        }
        match serde_json::to_value(&scenario) {
            Ok(Value::Object(m)) => Ok(m),
            _ => Err(FieldError::new("", "the scenario does not serialise to an object")),
        }
    }

    fn scenario_schema(&self) -> Value {
        let defaults = serde_json::to_value(Scenario::default()).expect("the default scenario serialises");
        let mut s = crate::model::schema_of_value(&defaults);
        let props = &mut s["properties"];
        if let Some(p) = props.as_object_mut() {
            p.remove("model");
        }
        // Set per case, not in the scenario.
        for (table, key, _) in PER_CASE {
            if let Some(t) = props[table]["properties"].as_object_mut() {
                t.remove(key);
            }
        }
        // The solver's ranges that do not depend on other values (the others, such as the
        // cell sizes against the radius, and the cost estimate, are checked at submission).
        for (key, lo, hi) in SCENARIO_RANGES {
            props[key]["minimum"] = json!(lo);
            props[key]["maximum"] = json!(hi);
        }
        s
    }

    fn default_shear_modulus(&self, scenario: &Map<String, Value>) -> f64 {
        scenario
            .get("sphere")
            .and_then(|s| s.get("shear_modulus"))
            .and_then(Value::as_f64)
            .unwrap_or_else(|| Scenario::default().sphere.shear_modulus)
    }

    fn resolve_case(&self, mut case: ResolvedCase) -> Result<ResolvedCase, FieldError> {
        let set = |m: &mut Map<String, Value>, table: &str, key: &str, v: Value| {
            if let Some(Value::Object(t)) = m.get_mut(table) {
                t.insert(key.to_owned(), v);
            }
        };
        set(&mut case.scenario, "impact", "v0", Value::from(case.v0));
        set(&mut case.scenario, "impact", "beta", Value::from(case.beta));
        set(&mut case.scenario, "sphere", "rigid", Value::from(case.rigid));
        if let Some(g) = case.shear_modulus {
            set(&mut case.scenario, "sphere", "shear_modulus", Value::from(g));
        }
        scenario_of(&case).map_err(|e| {
            let fe = field_error(&e);
            // Name the case's own key when the solver objects to a per-case value.
            match PER_CASE.iter().find(|(t, k, _)| fe.field == format!("{t}.{k}")) {
                Some((_, _, case_key)) => FieldError::new(*case_key, fe.message),
                None => fe.under("scenario"),
            }
        })?;
        Ok(case)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{Limits, validate};

    fn sweep(v: Value) -> Result<crate::sweep::ValidatedSweep, FieldError> {
        validate(&v, &ModelRegistry::standard(), &Limits::default())
    }

    /// The resolved scenario carries the solver's defaults (docs/model/design.md 3: radius 25.4 mm,
    /// G = 89,170 Pa) and the case's own values.
    #[test]
    fn cases_are_resolved_into_full_scenarios() {
        let s = sweep(
            json!({"name": "t", "scenario": {"model": "rom", "water": {"sound_speed": 600.0}},
            "grid": {"v0": [20.0], "beta": [30.0], "rigid": true}}),
        )
        .unwrap();
        assert_eq!(s.cases.len(), 1);
        let sc = &s.cases[0].case.scenario;
        assert_eq!(sc["impact"]["v0"], json!(20.0));
        assert_eq!(sc["impact"]["beta"], json!(30.0));
        assert_eq!(sc["sphere"]["rigid"], json!(true));
        assert_eq!(sc["sphere"]["radius"], json!(0.0254));
        assert_eq!(sc["water"]["sound_speed"], json!(600.0));
        assert_eq!(sc["model"], json!("rom"));
        let s =
            sweep(json!({"name": "t", "scenario": {"model": "cel"}, "cases": [{"v0": 16.83, "beta": 20.0}]})).unwrap();
        assert_eq!(s.cases[0].case.shear_modulus, Some(89_170.0));
        assert_eq!(s.cases[0].case.scenario["sphere"]["shear_modulus"], json!(89_170.0));
    }

    /// The solver's validation names the field: its own ranges, unknown keys, and a per-case
    /// constraint (the sound speed must be at least 10 V0) reported on the case.
    #[test]
    fn solver_validation_names_fields() {
        let e = sweep(
            json!({"name": "t", "scenario": {"model": "rom", "sphere": {"radius": 5.0}},
            "cases": [{"v0": 10.0, "beta": 20.0}]}),
        )
        .unwrap_err();
        assert_eq!(e.field, "scenario.sphere.radius", "{e}");
        let e = sweep(
            json!({"name": "t", "scenario": {"model": "rom", "sphere": {"colour": "red"}},
            "cases": [{"v0": 10.0, "beta": 20.0}]}),
        )
        .unwrap_err();
        assert_eq!(e.field, "scenario.sphere.colour", "{e}");
        let e = sweep(json!({"name": "t", "scenario": {"model": "rom", "impact": {"v0": 3.0}},
            "cases": [{"v0": 10.0, "beta": 20.0}]}))
        .unwrap_err();
        assert_eq!(e.field, "scenario.impact.v0", "{e}");
        let e = sweep(
            json!({"name": "t", "scenario": {"model": "rom", "water": {"sound_speed": 150.0}},
            "cases": [{"v0": 10.0, "beta": 20.0}, {"v0": 20.0, "beta": 20.0}]}),
        )
        .unwrap_err();
        assert_eq!(e.field, "scenario.water.sound_speed", "{e}");
        assert!(e.message.contains("cases[1]"), "{e}");
        let e = sweep(json!({"name": "t", "scenario": {"model": "rom"}, "cases": [{"v0": 10.0, "beta": 20.0, "shear_modulus": 50.0}]}))
            .unwrap_err();
        assert_eq!(e.field, "cases[0].shear_modulus", "{e}");
    }
}
