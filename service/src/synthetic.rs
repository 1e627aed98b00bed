//! `model = "synthetic"`: a deterministic closed-form stand-in for the physics, for testing
//! and benchmarking the queue. **It is not a physical model**: its numbers only have the
//! right units and orders of magnitude, so that phase maps, tables and the queue's
//! machinery can be checked against a formula.
//!
//! With R = 25.4 mm, rho_s = 1050 kg/m^3, rho_w = 1000 kg/m^3, the normal speed
//! v_n = V0 sin(beta) and the shear wave speed c_s = sqrt(G / rho_s):
//!
//! - collision time t_c = 2 R / v_n,
//! - deformation time t_d = 2 R / c_s (0 for a rigid sphere),
//! - Pi = rho_w v_n^2 / G (0 when rigid), energy ratio = Pi / (2 (1 + Pi)),
//! - max aspect ratio = 1 + 2 * energy ratio,
//! - outcome: for a deformable sphere `skip` if t_c < 0.8 t_d, `sink` if t_c > 1.25 t_d,
//!   `transitional` between; for a rigid sphere Birkhoff's critical angle
//!   beta_c = 18 deg / sqrt(rho_s / rho_w): `skip` below beta_c - 1 deg, `sink` above
//!   beta_c + 1 deg, `transitional` between,
//! - exit speed 0.8 V0 and exit angle beta / 2 unless it sinks (then both undefined).
//!
//! Scenario keys: `model` and `synthetic_delay` (s, default 0, at most 3600), a sleep
//! before returning, in 10 ms slices that check the cancel flag, so kill and cancel tests
//! can catch a case mid-run.
use std::time::{Duration, Instant};

use serde_json::{Map, Value, json};

use crate::model::{
    CancelFlag, CaseOutput, CaseRunner, FieldError, Metrics, Model, Outcome, ResolvedCase, RunError, json_kind,
};

/// Sphere radius, m.
const RADIUS: f64 = 0.0254;
/// Sphere density, kg/m^3.
const RHO_SPHERE: f64 = 1050.0;
/// Water density, kg/m^3.
const RHO_WATER: f64 = 1000.0;
/// The seed's long-term neo-Hookean shear modulus, Pa (docs/model/design.md section 3).
pub const DEFAULT_SHEAR_MODULUS: f64 = 89_170.0;
/// Longest accepted `synthetic_delay`, s.
const MAX_DELAY: f64 = 3600.0;

/// The synthetic test model.
#[derive(Debug, Clone, Copy, Default)]
pub struct SyntheticModel;

/// The closed-form metrics of the synthetic model.
pub fn synthetic_metrics(v0: f64, beta_deg: f64, shear_modulus: Option<f64>) -> Metrics {
    let beta = beta_deg.to_radians();
    let vn = v0 * beta.sin();
    let t_c = 2.0 * RADIUS / vn;
    let (t_d, pi) = match shear_modulus {
        Some(g) => (2.0 * RADIUS / (g / RHO_SPHERE).sqrt(), RHO_WATER * vn * vn / g),
        None => (0.0, 0.0),
    };
    let energy_ratio = pi / (2.0 * (1.0 + pi));
    let outcome = match shear_modulus {
        Some(_) if t_c < 0.8 * t_d => Outcome::Skip,
        Some(_) if t_c > 1.25 * t_d => Outcome::Sink,
        Some(_) => Outcome::Transitional,
        None => {
            let beta_c = 18.0 / (RHO_SPHERE / RHO_WATER).sqrt();
            if beta_deg < beta_c - 1.0 {
                Outcome::Skip
            } else if beta_deg > beta_c + 1.0 {
                Outcome::Sink
            } else {
                Outcome::Transitional
            }
        }
    };
    let sinks = outcome == Outcome::Sink;
    Metrics {
        outcome,
        energy_ratio: Some(energy_ratio),
        collision_time: Some(t_c),
        collision_time_censored: false,
        deformation_time: Some(t_d),
        exit_speed: (!sinks).then_some(0.8 * v0),
        exit_angle: (!sinks).then_some(beta_deg / 2.0),
        max_aspect_ratio: Some(1.0 + 2.0 * energy_ratio),
    }
}

impl CaseRunner for SyntheticModel {
    fn run(&self, case: &ResolvedCase, cancel: &CancelFlag) -> Result<CaseOutput, RunError> {
        let start = Instant::now();
        let delay = case
            .scenario
            .get("synthetic_delay")
            .and_then(Value::as_f64)
            .unwrap_or(0.0);
        let until = start + Duration::from_secs_f64(delay);
        while Instant::now() < until {
            if cancel.is_cancelled() {
                return Err(RunError::Cancelled);
            }
            let left = until.saturating_duration_since(Instant::now());
            std::thread::sleep(left.min(Duration::from_millis(10)));
        }
        if cancel.is_cancelled() {
            return Err(RunError::Cancelled);
        }
        let shear = if case.rigid { None } else { case.shear_modulus };
        let metrics = synthetic_metrics(case.v0, case.beta, shear);
        // A small curve so the time-series path is exercised: the energy ratio as a
        // half-sine over the collision time, 11 samples.
        let t_c = metrics.collision_time.unwrap_or(0.0);
        let peak = metrics.energy_ratio.unwrap_or(0.0);
        let t: Vec<f64> = (0..11).map(|i| t_c * f64::from(i) / 10.0).collect();
        let e: Vec<f64> = (0..11)
            .map(|i| peak * (std::f64::consts::PI * f64::from(i) / 10.0).sin())
            .collect();
        Ok(CaseOutput {
            metrics,
            time_series: Some(json!({ "t": t, "energy_ratio": e })),
            wall_time: start.elapsed().as_secs_f64(),
            solver_version: self.version(),
            throw: None,
        })
    }
}

impl Model for SyntheticModel {
    fn name(&self) -> &'static str {
        "synthetic"
    }

    fn version(&self) -> String {
        "synthetic-1".to_owned()
    }

    fn resolve_scenario(&self, overrides: &Map<String, Value>) -> Result<Map<String, Value>, FieldError> {
        let mut out = Map::new();
        out.insert("model".into(), Value::from("synthetic"));
        out.insert("synthetic_delay".into(), Value::from(0.0));
        for (key, value) in overrides {
            match key.as_str() {
                "model" => {}
                "synthetic_delay" => {
                    let d = value.as_f64().ok_or_else(|| {
                        FieldError::new(key, format!("expected a number of seconds, got {}", json_kind(value)))
                    })?;
                    if !(0.0..=MAX_DELAY).contains(&d) {
                        return Err(FieldError::new(
                            key,
                            format!("{d} s is out of range: 0 <= synthetic_delay <= {MAX_DELAY} s"),
                        ));
                    }
                    out.insert(key.clone(), Value::from(d));
                }
                other => {
                    return Err(FieldError::new(
                        other,
                        "unknown key for model \"synthetic\" (it takes: model, synthetic_delay)",
                    ));
                }
            }
        }
        Ok(out)
    }

    fn default_shear_modulus(&self, _scenario: &Map<String, Value>) -> f64 {
        DEFAULT_SHEAR_MODULUS
    }

    fn scenario_schema(&self) -> Value {
        json!({
            "type": "object",
            "properties": {"synthetic_delay": {"type": "number", "minimum": 0.0, "maximum": MAX_DELAY}},
            "additionalProperties": false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// t_c = 2 R / (V0 sin beta) and t_d = 2 R sqrt(rho_s / G), evaluated by hand for
    /// V0 = 20 m/s, beta = 30 deg, G = 89,170 Pa: t_c = 5.08 ms, t_d = 5.5117 ms; the ratio
    /// 0.9217 lies in the transitional band [0.8, 1.25]. Tolerance 1e-12 relative (round-off).
    #[test]
    fn closed_form_by_hand() {
        let m = synthetic_metrics(20.0, 30.0, Some(89_170.0));
        let t_c = 2.0 * 0.0254 / 10.0;
        let t_d = 2.0 * 0.0254 * (1050.0_f64 / 89_170.0).sqrt();
        assert!((m.collision_time.unwrap() - t_c).abs() < 1e-12 * t_c);
        assert!((m.deformation_time.unwrap() - t_d).abs() < 1e-12 * t_d);
        assert_eq!(m.outcome, Outcome::Transitional);
        assert_eq!(synthetic_metrics(40.0, 30.0, Some(89_170.0)).outcome, Outcome::Skip);
        assert_eq!(synthetic_metrics(10.0, 30.0, Some(89_170.0)).outcome, Outcome::Sink);
        assert_eq!(synthetic_metrics(10.0, 10.0, None).outcome, Outcome::Skip);
        assert_eq!(synthetic_metrics(10.0, 40.0, None).outcome, Outcome::Sink);
        assert_eq!(synthetic_metrics(10.0, 40.0, None).exit_speed, None);
    }

    #[test]
    fn cancel_interrupts_the_delay() {
        let model = SyntheticModel;
        let mut over = Map::new();
        over.insert("synthetic_delay".into(), Value::from(30.0));
        let case = ResolvedCase {
            scenario: model.resolve_scenario(&over).unwrap(),
            v0: 10.0,
            beta: 20.0,
            shear_modulus: Some(1e5),
            rigid: false,
            throw: None,
        };
        let flag = CancelFlag::new();
        let f2 = flag.clone();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            f2.cancel();
        });
        let start = Instant::now();
        assert_eq!(model.run(&case, &flag), Err(RunError::Cancelled));
        assert!(start.elapsed() < Duration::from_secs(5));
        t.join().unwrap();
    }

    #[test]
    fn unknown_and_out_of_range_keys_are_named() {
        let mut over = Map::new();
        over.insert("synthetic_delay".into(), Value::from(-1.0));
        let e = SyntheticModel.resolve_scenario(&over).unwrap_err();
        assert_eq!(e.field, "synthetic_delay");
        let mut over = Map::new();
        over.insert("mesh".into(), Value::from(1.0));
        assert_eq!(SyntheticModel.resolve_scenario(&over).unwrap_err().field, "mesh");
    }
}
