//! Design studies on the queue: throws as cases, the design axes of a sweep's grid, the
//! throw metrics stored with each result, and the ranked design table and maps read back.
//!
//! ```toml
//! name = "design-study"
//! [scenario]
//! model = "rom"                   # a throw runs on the reduced-order model
//! [throw]                         # makes every case a throw (absent: one impact per case)
//! max_skips = 100                 # 1..=10000 (default 100)
//! min_landing_angle = 0.5         # deg, 0 <= x < 45: flatter landings end the throw (runs along)
//! min_speed = 0.5                 # m/s, >= 0: slower landings end the throw
//! air_drag = { drag_coefficient = 0.47, air_density = 1.2 }   # optional; absent: a vacuum
//! [grid]
//! v0 = [20.0, 30.0]               # as for any sweep: v0 x beta x stiffness, then
//! beta = [5.0, 10.0]
//! shear_modulus = [89170.0, 178340.0]   # the shell's (or the solid ball's) modulus
//! spin = [0.0, 100.0]             # rad/s about z at release (positive: backspin), |w| <= 1e4
//! wall_thickness = [0.004]        # m: hollow balls, and/or
//! core_radius = [0.0127]          # m: cored balls, each with every
//! core_density = [1050.0, 7800.0] # kg/m^3 (10..=3e4), and
//! core_shear_modulus = [1.0e6]    # Pa (an elastomer core); absent: rigid cores (ROM only)
//! solid = true                    # also the solid ball beside the hollow and cored ones
//! ```
//!
//! The grid's cases are v0 x beta x stiffness x spin x geometry, in that order (the geometry
//! list: the solid ball if `solid`, then the walls, then the cores radius-major, modulus, then
//! density). A sweep without the new keys expands, stores and hashes exactly as before: a
//! case's input gains a `throw` key only when the sweep has a `[throw]` table, and its
//! scenario `impact.spin` and `sphere.geometry` only from the new axes.
//!
//! A throw case stores the metrics of its first impact as any case does (they are `ricochet
//! run` of the same scenario) and its [`ThrowMetrics`] in their own table; its time series is
//! the throw's per-impact table and a thinned trajectory. [`rank`] orders the completed cases
//! of a sweep by a metric (a throw metric or an impact metric), [`design_map`] shows the best
//! value of a metric over any two axes.
use std::collections::BTreeMap;

use ricochet_solver::fem::cavity::STANDARD_ATMOSPHERE;
use ricochet_solver::scenario::{BallGeometry, CoreMaterial, Scenario};
use ricochet_solver::throw::study::{AXES, axis_values, heat_map_svg};
use ricochet_solver::throw::{AirDrag, ThrowReport, ThrowSpec};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use utoipa::ToSchema;

use crate::model::{FieldError, Metrics, Outcome, ResolvedCase, json_kind};
use crate::store::{CaseRow, DesignRow};
use crate::sweep::{self, Grid};

// ---- the sweep's `[throw]` table -------------------------------------------------------

/// The `[throw]` table of a sweep: every case is a throw followed with these settings.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ThrowSettings {
    /// Most skips followed, 1..=10000 (default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, minimum = 1, maximum = 10000)]
    pub max_skips: Option<u32>,
    /// A landing flatter than this (degrees below the horizontal) ends the throw: the ball
    /// runs along the surface. 0 <= x < 45, default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, minimum = 0.0, exclusive_maximum = 45.0)]
    pub min_landing_angle: Option<f64>,
    /// A landing slower than this (m/s) ends the throw; >= 0, default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, minimum = 0.0)]
    pub min_speed: Option<f64>,
    /// Quadratic air drag in flight; absent: a vacuum flight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub air_drag: Option<AirDragSettings>,
}

/// Air drag in flight, 1/2 rho_air C_d pi R^2 |v| v.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AirDragSettings {
    /// Drag coefficient C_d, 0..=5 (default 0.47, a smooth sphere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, minimum = 0.0, maximum = 5.0)]
    pub drag_coefficient: Option<f64>,
    /// Air density, kg/m^3, 0..=10 (default 1.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, minimum = 0.0, maximum = 10.0)]
    pub air_density: Option<f64>,
}

impl ThrowSettings {
    /// The solver's settings, defaults filled in.
    pub fn spec(&self) -> ThrowSpec {
        let d = ThrowSpec::default();
        ThrowSpec {
            max_skips: self.max_skips.map_or(d.max_skips, |n| n as usize),
            air_drag: self.air_drag.as_ref().map(|a| {
                let ad = AirDrag::default();
                AirDrag {
                    drag_coefficient: a.drag_coefficient.unwrap_or(ad.drag_coefficient),
                    air_density: a.air_density.unwrap_or(ad.air_density),
                }
            }),
            min_landing_angle: self.min_landing_angle.unwrap_or(d.min_landing_angle),
            min_speed: self.min_speed.unwrap_or(d.min_speed),
        }
    }
}

/// Reads the `[throw]` table; every error names its field (`throw.max_skips`).
pub fn parse_throw(v: &Value) -> Result<ThrowSettings, FieldError> {
    let m = sweep::object(v, "throw")?;
    sweep::reject_unknown(m, "throw", &["max_skips", "min_landing_angle", "min_speed", "air_drag"])?;
    let num = |key: &str| {
        m.get(key)
            .map(|v| sweep::number(v, &format!("throw.{key}")))
            .transpose()
    };
    let settings = ThrowSettings {
        max_skips: m
            .get("max_skips")
            .map(|v| sweep::integer(v, "throw.max_skips", 1, 10_000).map(|n| n as u32))
            .transpose()?,
        min_landing_angle: num("min_landing_angle")?,
        min_speed: num("min_speed")?,
        air_drag: match m.get("air_drag") {
            None => None,
            Some(v) => {
                let a = sweep::object(v, "throw.air_drag")?;
                sweep::reject_unknown(a, "throw.air_drag", &["drag_coefficient", "air_density"])?;
                let num = |key: &str| {
                    a.get(key)
                        .map(|v| sweep::number(v, &format!("throw.air_drag.{key}")))
                        .transpose()
                };
                Some(AirDragSettings {
                    drag_coefficient: num("drag_coefficient")?,
                    air_density: num("air_density")?,
                })
            }
        },
    };
    settings.spec().validate().map_err(|e| match e {
        ricochet_solver::run::RunError::Scenario(ricochet_solver::scenario::ScenarioError::Invalid {
            field,
            value,
            reason,
        }) => FieldError::new(field, format!("{}: {reason}", sweep::readable(value))),
        other => FieldError::new("throw", other.to_string()),
    })?;
    Ok(settings)
}

// ---- the design axes of a grid -----------------------------------------------------------

/// Reads the grid's design axes into `grid` (`spin`, `wall_thickness`, `core_radius`,
/// `core_shear_modulus`, `core_density`, `solid`); errors name the field (`grid.spin[1]`).
pub fn parse_axes(g: &Map<String, Value>, grid: &mut Grid) -> Result<(), FieldError> {
    let get = |key: &str, each: fn(&Value, &str) -> Result<f64, FieldError>| match g.get(key) {
        None => Ok(Vec::new()),
        Some(v) => sweep::list(v, &format!("grid.{key}"), each),
    };
    grid.spin = get("spin", spin_value)?;
    grid.wall_thickness = get("wall_thickness", length_value)?;
    grid.core_radius = get("core_radius", length_value)?;
    grid.core_shear_modulus = get("core_shear_modulus", sweep::shear_value)?;
    grid.core_density = get("core_density", density_value)?;
    grid.solid = match g.get("solid") {
        None => false,
        Some(Value::Bool(b)) => *b,
        Some(v) => {
            return Err(FieldError::new(
                "grid.solid",
                format!("expected true or false, got {}", json_kind(v)),
            ));
        }
    };
    if grid.core_radius.is_empty() {
        for (key, list) in [
            ("core_density", &grid.core_density),
            ("core_shear_modulus", &grid.core_shear_modulus),
        ] {
            if !list.is_empty() {
                return Err(FieldError::new(
                    format!("grid.{key}"),
                    "a core's material needs core radii: give grid.core_radius too",
                ));
            }
        }
    } else if grid.core_density.is_empty() {
        return Err(FieldError::new(
            "grid.core_density",
            "required with grid.core_radius: the core's density, kg/m^3",
        ));
    }
    if grid.solid && grid.wall_thickness.is_empty() && grid.core_radius.is_empty() {
        return Err(FieldError::new(
            "grid.solid",
            "adds the solid ball beside hollow (grid.wall_thickness) or cored (grid.core_radius) balls; give one of them",
        ));
    }
    Ok(())
}

fn spin_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    let what = "the spin must satisfy |w| <= 1e4 rad/s";
    sweep::in_range(sweep::number(v, field)?, field, -1e4, 1e4, what)
}

fn length_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    let what = "a length in m, 0 < x <= 1 (and within the ball's own limits)";
    sweep::in_range(sweep::number(v, field)?, field, f64::MIN_POSITIVE, 1.0, what)
}

fn density_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    let what = "the core's density must satisfy 10 <= rho <= 3e4 kg/m^3";
    sweep::in_range(sweep::number(v, field)?, field, 10.0, 3.0e4, what)
}

/// Whether the grid has any design axis (then its cases are expanded by [`variants`]).
pub fn has_axes(grid: &Grid) -> bool {
    !grid.spin.is_empty() || !grid.wall_thickness.is_empty() || !grid.core_radius.is_empty()
}

/// One combination of the design axes: what it writes into a case's scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// `impact.spin`, rad/s.
    pub spin: Option<f64>,
    /// `sphere.geometry`.
    pub geometry: Option<BallGeometry>,
}

impl Variant {
    /// Writes the variant into a resolved scenario.
    pub fn apply(&self, scenario: &mut Map<String, Value>) {
        if let (Some(w), Some(Value::Object(t))) = (self.spin, scenario.get_mut("impact")) {
            t.insert("spin".into(), Value::from(w));
        }
        if let (Some(g), Some(Value::Object(t))) = (self.geometry, scenario.get_mut("sphere")) {
            if g.is_solid() {
                // A solid ball serialises without the table (its hash as before it existed).
                t.remove("geometry");
            } else {
                t.insert(
                    "geometry".into(),
                    serde_json::to_value(g).expect("a geometry serialises"),
                );
            }
        }
    }

    /// A label for error messages: `spin 100 rad/s, hollow ball (wall 0.004 m)`.
    pub fn label(&self) -> String {
        let mut parts = Vec::new();
        if let Some(w) = self.spin {
            parts.push(format!("spin {w} rad/s"));
        }
        match self.geometry {
            None => {}
            Some(BallGeometry::Solid) => parts.push("solid ball".into()),
            Some(BallGeometry::Hollow { wall_thickness, .. }) => {
                parts.push(format!("hollow ball (wall {wall_thickness} m)"));
            }
            Some(BallGeometry::Cored { core_radius, core }) => parts.push(match core {
                CoreMaterial::Elastomer { shear_modulus, density } => {
                    format!("cored ball (core radius {core_radius} m, G {shear_modulus} Pa, density {density} kg/m^3)")
                }
                CoreMaterial::Rigid { density } => {
                    format!("cored ball (rigid core, radius {core_radius} m, density {density} kg/m^3)")
                }
            }),
        }
        parts.join(", ")
    }

    /// The grid field a solver field of the scenario comes from, for this variant.
    pub fn grid_field(&self, scenario_field: &str) -> Option<&'static str> {
        let f = scenario_field.strip_prefix("scenario.").unwrap_or(scenario_field);
        match f {
            "impact.spin" if self.spin.is_some() => Some("grid.spin"),
            "sphere.geometry.wall_thickness" if self.geometry.is_some() => Some("grid.wall_thickness"),
            "sphere.geometry.core_radius" if self.geometry.is_some() => Some("grid.core_radius"),
            "sphere.geometry.core.shear_modulus" if self.geometry.is_some() => Some("grid.core_shear_modulus"),
            "sphere.geometry.core.density" if self.geometry.is_some() => Some("grid.core_density"),
            _ => None,
        }
    }
}

/// The grid's design variants in order (spin-major, then the geometry list of the module
/// docs); one empty variant when the grid has no design axis. `overrides` are the sweep's
/// scenario overrides (a value given there and by an axis is refused), `resolved` the
/// resolved scenario (a hollow ball keeps its `cavity_pressure`).
pub fn variants(
    grid: &Grid,
    overrides: &Map<String, Value>,
    resolved: &Map<String, Value>,
) -> Result<Vec<Variant>, FieldError> {
    if !grid.spin.is_empty() && overrides.get("impact").and_then(|t| t.get("spin")).is_some() {
        return Err(FieldError::new(
            "grid.spin",
            "the scenario sets impact.spin too: give the spin in one place",
        ));
    }
    let geometry_axes = !grid.wall_thickness.is_empty() || !grid.core_radius.is_empty();
    let mut geometries: Vec<Option<BallGeometry>> = Vec::new();
    if geometry_axes {
        let given = overrides.get("sphere").and_then(|t| t.get("geometry"));
        if given.is_some_and(|g| g.get("kind").and_then(Value::as_str) != Some("hollow")) {
            return Err(FieldError::new(
                "scenario.sphere.geometry",
                "the grid's wall_thickness and core_radius set the ball's construction; here only a hollow ball's cavity_pressure may be given",
            ));
        }
        let cavity_pressure = resolved
            .get("sphere")
            .and_then(|t| t.get("geometry"))
            .and_then(|g| g.get("cavity_pressure"))
            .and_then(Value::as_f64)
            .unwrap_or(STANDARD_ATMOSPHERE);
        if grid.solid {
            geometries.push(Some(BallGeometry::Solid));
        }
        for &w in &grid.wall_thickness {
            geometries.push(Some(BallGeometry::Hollow {
                wall_thickness: w,
                cavity_pressure,
            }));
        }
        let core_moduli: Vec<Option<f64>> = if grid.core_shear_modulus.is_empty() {
            vec![None]
        } else {
            grid.core_shear_modulus.iter().map(|&g| Some(g)).collect()
        };
        for &rc in &grid.core_radius {
            for &gc in &core_moduli {
                for &dc in &grid.core_density {
                    geometries.push(Some(BallGeometry::Cored {
                        core_radius: rc,
                        core: match gc {
                            Some(shear_modulus) => CoreMaterial::Elastomer {
                                shear_modulus,
                                density: dc,
                            },
                            None => CoreMaterial::Rigid { density: dc },
                        },
                    }));
                }
            }
        }
    } else {
        geometries.push(None);
    }
    let spins: Vec<Option<f64>> = if grid.spin.is_empty() {
        vec![None]
    } else {
        grid.spin.iter().map(|&w| Some(w)).collect()
    };
    Ok(spins
        .iter()
        .flat_map(|&spin| geometries.iter().map(move |&geometry| Variant { spin, geometry }))
        .collect())
}

// ---- throw metrics ---------------------------------------------------------------------

/// A throw's own metrics, stored with its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ThrowMetrics {
    /// Impacts that skipped.
    pub skip_count: u32,
    /// Downrange distance from the first water contact to the last, m.
    pub range: f64,
    /// Mechanical energy at the end over that at release, dimensionless.
    pub energy_left: f64,
    /// Time from release to the end, s.
    pub duration: f64,
    /// Why the throw ended: sink, transitional, rolls (came down too flat: runs along the
    /// surface), stopped (too slow) or max-skips.
    pub end: String,
}

/// The throw metrics by name, in the order the ranking lists them.
pub const THROW_METRICS: [&str; 4] = ["skip_count", "range", "energy_left", "duration"];

/// The first impact's numeric metrics by name ([`Metrics::value`]).
pub const IMPACT_METRICS: [&str; 6] = Metrics::NAMES;

impl ThrowMetrics {
    /// The metrics of a throw's report.
    pub fn of(report: &ThrowReport) -> ThrowMetrics {
        ThrowMetrics {
            skip_count: u32::try_from(report.skip_count).unwrap_or(u32::MAX),
            range: report.range,
            energy_left: report.energy_left,
            duration: report.duration,
            end: serde_json::to_value(report.end)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_default(),
        }
    }

    /// The numeric metric of that name ([`THROW_METRICS`]).
    pub fn value(&self, name: &str) -> Option<f64> {
        match name {
            "skip_count" => Some(f64::from(self.skip_count)),
            "range" => Some(self.range),
            "energy_left" => Some(self.energy_left),
            "duration" => Some(self.duration),
            _ => None,
        }
    }

    /// The name of the first non-finite metric, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        THROW_METRICS
            .into_iter()
            .find(|n| self.value(n).is_some_and(|v| !v.is_finite()))
    }
}

/// Most trajectory samples kept in a throw's stored series.
pub const MAX_TRAJECTORY_SAMPLES: usize = 2000;

/// A throw's stored series: the report without its scenario (the case's input) and with the
/// trajectory thinned to at most [`MAX_TRAJECTORY_SAMPLES`] points (first and last kept).
pub fn throw_series(report: &ThrowReport) -> Value {
    let mut v = serde_json::to_value(report).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.remove("scenario");
        if let Some(path) = m.remove("trajectory") {
            let mut columns = serde_json::json!({ "trajectory": path });
            crate::solver_model::thin_series(&mut columns, MAX_TRAJECTORY_SAMPLES);
            m.insert("trajectory".into(), columns["trajectory"].take());
        }
    }
    serde_json::json!({ "throw": v })
}

// ---- ranking and maps --------------------------------------------------------------------

/// One completed case as a design: its axis values and metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// The case.
    pub case_id: i64,
    /// Its position in the sweep.
    pub ordinal: u32,
    /// `solid`, `hollow` or `cored`.
    pub geometry: &'static str,
    /// Values of [`AXES`], `None` where the axis does not apply.
    pub values: [Option<f64>; 8],
    /// The (first) impact's metrics.
    pub metrics: Option<Metrics>,
    /// The throw's, for a throw.
    pub throw: Option<ThrowMetrics>,
}

impl DesignPoint {
    /// The value of a metric ([`THROW_METRICS`] or [`IMPACT_METRICS`]).
    pub fn value(&self, metric: &str) -> Option<f64> {
        self.throw
            .as_ref()
            .and_then(|t| t.value(metric))
            .or_else(|| self.metrics.as_ref().and_then(|m| m.value(metric)))
    }
}

/// The completed cases of a sweep as designs: `rows` from [`crate::store::Store::design_rows`]
/// joined with the case rows (for the impact metrics).
pub fn points(cases: &[CaseRow], rows: &[DesignRow]) -> Result<Vec<DesignPoint>, String> {
    let by_id: BTreeMap<i64, &CaseRow> = cases.iter().map(|c| (c.id, c)).collect();
    rows.iter()
        .map(|r| {
            let case: ResolvedCase =
                serde_json::from_str(&r.input).map_err(|e| format!("case {}: stored input: {e}", r.case_id))?;
            let synthetic = case.scenario.get("model").and_then(Value::as_str) == Some("synthetic");
            let (geometry, values) = if synthetic {
                // The synthetic model's scenario is not the solver's: a solid ball at the
                // case's own speed, angle and stiffness, with no spin.
                let mut v = [None; 8];
                (v[0], v[1], v[2], v[3]) = (Some(case.v0), Some(case.beta), Some(0.0), case.shear_modulus);
                ("solid", v)
            } else {
                let scenario = Scenario::from_overrides(&Value::Object(case.scenario))
                    .map_err(|e| format!("case {}: stored scenario: {e}", r.case_id))?;
                (scenario.sphere.geometry.name(), axis_values(&scenario))
            };
            let row = by_id.get(&r.case_id);
            Ok(DesignPoint {
                case_id: r.case_id,
                ordinal: row.map_or(0, |c| c.ordinal),
                geometry,
                values,
                metrics: row.and_then(|c| c.metrics.clone()),
                throw: r.throw.clone(),
            })
        })
        .collect()
}

/// Which way a ranking runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// Largest first (the default).
    Desc,
    /// Smallest first.
    Asc,
}

impl Order {
    /// Parses `desc` or `asc`; the error names `order`.
    pub fn parse(s: Option<&str>) -> Result<Order, FieldError> {
        match s {
            None | Some("desc") => Ok(Order::Desc),
            Some("asc") => Ok(Order::Asc),
            Some(other) => Err(FieldError::new(
                "order",
                format!("{other:?}: expected desc (largest first) or asc"),
            )),
        }
    }
}

/// Checks a metric name; the error names `metric` and lists the names.
pub fn check_metric(metric: &str) -> Result<(), FieldError> {
    if THROW_METRICS.contains(&metric) || IMPACT_METRICS.contains(&metric) {
        Ok(())
    } else {
        Err(FieldError::new(
            "metric",
            format!(
                "unknown metric {metric:?}; expected one of: {}, {}",
                THROW_METRICS.join(", "),
                IMPACT_METRICS.join(", ")
            ),
        ))
    }
}

/// Checks an axis name; the error names `field`.
pub fn axis_index(name: &str, field: &str) -> Result<usize, FieldError> {
    AXES.iter().position(|a| *a == name).ok_or_else(|| {
        FieldError::new(
            field,
            format!("unknown axis {name:?}; expected one of: {}", AXES.join(", ")),
        )
    })
}

/// One row of a ranked design table.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RankedRow {
    /// 1 for the best.
    pub rank: u32,
    /// The case (`/api/cases/{id}`).
    pub case_id: i64,
    /// `solid`, `hollow` or `cored`.
    pub geometry: String,
    /// The design: the value of every axis that applies (v0 m/s, beta deg, spin rad/s,
    /// shear_modulus Pa, wall_thickness m, core_radius m, core_shear_modulus Pa,
    /// core_density kg/m^3).
    pub design: BTreeMap<String, f64>,
    /// The ranking metric's value.
    pub value: f64,
    /// The first impact's outcome.
    pub outcome: Option<Outcome>,
    /// The throw's metrics (for a throw).
    pub throw: Option<ThrowMetrics>,
}

/// A sweep's completed cases ranked by a metric.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Ranking {
    /// The sweep.
    pub sweep_id: i64,
    /// Its name.
    pub sweep_name: String,
    /// The metric ranked by.
    pub metric: String,
    /// desc (largest first) or asc.
    pub order: Order,
    /// The axes whose values differ between the ranked cases.
    pub varying: Vec<String>,
    /// Completed cases with a value of the metric (all ranked; `rows` may hold fewer).
    pub ranked: u64,
    /// The best rows, best first (ties: for skip_count the longer range first, for range the
    /// more skips, then the sweep's order).
    pub rows: Vec<RankedRow>,
    /// The best design, as a sentence.
    pub best: Option<String>,
}

fn design_of(p: &DesignPoint) -> BTreeMap<String, f64> {
    AXES.iter()
        .zip(p.values.iter())
        .filter_map(|(a, v)| v.map(|v| ((*a).to_owned(), v)))
        .collect()
}

/// The axes whose values differ between `points` (an axis that applies to some and not to
/// others differs).
pub fn varying_axes(points: &[&DesignPoint]) -> Vec<usize> {
    (0..AXES.len())
        .filter(|&k| {
            let mut seen: Vec<u64> = points
                .iter()
                .map(|p| p.values[k].map_or(u64::MAX, f64::to_bits))
                .collect();
            seen.sort_unstable();
            seen.dedup();
            seen.len() > 1
        })
        .collect()
}

/// Ranks the points by `metric` (checked with [`check_metric`]); at most `limit` rows. The
/// error (field `metric`) says when no completed case has the metric.
pub fn rank(
    sweep_id: i64,
    sweep_name: &str,
    points: &[DesignPoint],
    metric: &str,
    order: Order,
    limit: usize,
) -> Result<Ranking, FieldError> {
    check_metric(metric)?;
    let mut with: Vec<(&DesignPoint, f64)> = points.iter().filter_map(|p| p.value(metric).map(|v| (p, v))).collect();
    if with.is_empty() && !points.is_empty() {
        let why = if THROW_METRICS.contains(&metric) {
            "it is a throw's metric and the sweep has no throws (give it a [throw] table)"
        } else {
            "no completed case defines it"
        };
        return Err(FieldError::new("metric", format!("{metric}: {why}")));
    }
    let tie = match metric {
        "skip_count" => Some("range"),
        "range" => Some("skip_count"),
        _ => None,
    };
    with.sort_by(|(a, va), (b, vb)| {
        let primary = match order {
            Order::Desc => vb.total_cmp(va),
            Order::Asc => va.total_cmp(vb),
        };
        let second = tie.map_or(std::cmp::Ordering::Equal, |t| {
            let (x, y) = (
                a.value(t).unwrap_or(f64::NEG_INFINITY),
                b.value(t).unwrap_or(f64::NEG_INFINITY),
            );
            y.total_cmp(&x)
        });
        primary.then(second).then(a.ordinal.cmp(&b.ordinal))
    });
    let all: Vec<&DesignPoint> = with.iter().map(|(p, _)| *p).collect();
    let varying: Vec<String> = varying_axes(&all).into_iter().map(|k| AXES[k].to_owned()).collect();
    let rows: Vec<RankedRow> = with
        .iter()
        .take(limit)
        .enumerate()
        .map(|(i, (p, v))| RankedRow {
            rank: u32::try_from(i + 1).unwrap_or(u32::MAX),
            case_id: p.case_id,
            geometry: p.geometry.to_owned(),
            design: design_of(p),
            value: *v,
            outcome: p.metrics.as_ref().map(|m| m.outcome),
            throw: p.throw.clone(),
        })
        .collect();
    let best = rows.first().map(|r| best_sentence(r, metric, &varying));
    Ok(Ranking {
        sweep_id,
        sweep_name: sweep_name.to_owned(),
        metric: metric.to_owned(),
        order,
        varying,
        ranked: with.len() as u64,
        rows,
        best,
    })
}

/// A unit for an axis, as printed.
fn axis_unit(axis: &str) -> &'static str {
    match axis {
        "v0" => "m/s",
        "beta" => "deg",
        "spin" => "rad/s",
        "shear_modulus" | "core_shear_modulus" => "Pa",
        "wall_thickness" | "core_radius" => "m",
        "core_density" => "kg/m^3",
        _ => "",
    }
}

fn best_sentence(r: &RankedRow, metric: &str, varying: &[String]) -> String {
    let design: Vec<String> = r
        .design
        .iter()
        .filter(|(k, _)| varying.is_empty() || varying.contains(k) || k.as_str() == "v0" || k.as_str() == "beta")
        .map(|(k, v)| format!("{k} {v} {}", axis_unit(k)))
        .collect();
    let mut s = format!(
        "best design by {metric}: case {}, a {} ball, {}",
        r.case_id,
        r.geometry,
        design.join(", ")
    );
    if let Some(t) = &r.throw {
        s.push_str(&format!(
            ": {} skips over {:.1} m (ends {})",
            t.skip_count, t.range, t.end
        ));
    } else {
        s.push_str(&format!(": {metric} = {}", r.value));
    }
    s
}

/// The ranking as a text table (the varying axes, the throw's metrics, the value).
pub fn ranking_text(r: &Ranking) -> String {
    let mut out = format!("rank  case  {:<8}", "ball");
    for a in &r.varying {
        out.push_str(&format!(" {:>14}", a));
    }
    // The value's own column, unless it is one the throw's columns show.
    let own = !matches!(r.metric.as_str(), "skip_count" | "range" | "energy_left");
    out.push_str("  skips  range (m)  energy left  end");
    if own {
        out.push_str(&format!("           {:>12}", r.metric));
    }
    out.push('\n');
    for row in &r.rows {
        out.push_str(&format!("{:>4}  {:>4}  {:<8}", row.rank, row.case_id, row.geometry));
        for a in &r.varying {
            out.push_str(&format!(
                " {:>14}",
                row.design.get(a).map_or("-".to_owned(), |v| format!("{v}"))
            ));
        }
        match &row.throw {
            Some(t) => out.push_str(&format!(
                "  {:>5}  {:>9.2}  {:>9.1} %  {:<12}  ",
                t.skip_count,
                t.range,
                100.0 * t.energy_left,
                t.end
            )),
            None => out.push_str(&format!("  {:>5}  {:>9}  {:>11}  {:<12}  ", "-", "-", "-", "-")),
        }
        if own {
            out.push_str(&format!("{:>12}", format!("{:.6e}", row.value)));
        }
        let trimmed = out.trim_end_matches(' ').len();
        out.truncate(trimmed);
        out.push('\n');
    }
    if let Some(b) = &r.best {
        out.push_str(b);
        out.push('\n');
    }
    out
}

/// The best value of a metric over two axes, each cell the best over every other axis.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct DesignMap {
    /// The sweep.
    pub sweep_id: i64,
    /// Its name.
    pub sweep_name: String,
    /// The metric.
    pub metric: String,
    /// The axis across.
    pub x: String,
    /// The axis down.
    pub y: String,
    /// The distinct values of `x`, increasing (0 where the axis does not apply: the solid
    /// ball's wall, a ball without a core).
    pub xs: Vec<f64>,
    /// The distinct values of `y`, increasing.
    pub ys: Vec<f64>,
    /// `cells[j][i]`: the largest value at (xs[i], ys[j]) over the other axes; null where no
    /// completed case lies.
    pub cells: Vec<Vec<Option<f64>>>,
    /// The case of each cell's value.
    pub cases: Vec<Vec<Option<i64>>>,
}

/// The design map of `metric` over axes `x` and `y` (names of [`AXES`]; errors name `x`,
/// `y` or `metric`).
pub fn design_map(
    sweep_id: i64,
    sweep_name: &str,
    points: &[DesignPoint],
    metric: &str,
    x: &str,
    y: &str,
) -> Result<DesignMap, FieldError> {
    check_metric(metric)?;
    let (kx, ky) = (axis_index(x, "x")?, axis_index(y, "y")?);
    if kx == ky {
        return Err(FieldError::new("y", format!("the same axis as x ({x}): give two axes")));
    }
    let with: Vec<(f64, f64, f64, i64)> = points
        .iter()
        .filter_map(|p| {
            p.value(metric)
                .map(|v| (p.values[kx].unwrap_or(0.0), p.values[ky].unwrap_or(0.0), v, p.case_id))
        })
        .collect();
    if with.is_empty() && !points.is_empty() {
        return Err(FieldError::new(
            "metric",
            format!("{metric}: no completed case of this sweep defines it"),
        ));
    }
    let uniq = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let xs = uniq(with.iter().map(|p| p.0).collect());
    let ys = uniq(with.iter().map(|p| p.1).collect());
    let mut cells = vec![vec![None; xs.len()]; ys.len()];
    let mut cases = vec![vec![None; xs.len()]; ys.len()];
    for &(vx, vy, v, id) in &with {
        let i = xs.iter().position(|&a| a == vx).expect("an axis value");
        let j = ys.iter().position(|&a| a == vy).expect("an axis value");
        if cells[j][i].is_none_or(|c: f64| v > c) {
            cells[j][i] = Some(v);
            cases[j][i] = Some(id);
        }
    }
    Ok(DesignMap {
        sweep_id,
        sweep_name: sweep_name.to_owned(),
        metric: metric.to_owned(),
        x: x.to_owned(),
        y: y.to_owned(),
        xs,
        ys,
        cells,
        cases,
    })
}

/// The design map as an SVG heat map with the values written in.
pub fn design_map_svg(m: &DesignMap) -> String {
    let mut points = Vec::new();
    for (j, row) in m.cells.iter().enumerate() {
        for (i, v) in row.iter().enumerate() {
            if let Some(v) = v {
                points.push((m.xs[i], m.ys[j], *v));
            }
        }
    }
    let title = format!(
        "{}: best {} over the other axes ({} across, {} down)",
        m.sweep_name, m.metric, m.x, m.y
    );
    heat_map_svg(&title, &points)
}

/// The pairs of axes worth a map for a ranking: v0 x beta, then the varying design axes in
/// pairs (the first two that vary besides v0 and beta; with one, it against v0).
pub fn map_pairs(varying: &[String]) -> Vec<(String, String)> {
    let mut pairs = vec![("v0".to_owned(), "beta".to_owned())];
    let design: Vec<&String> = varying.iter().filter(|a| *a != "v0" && *a != "beta").collect();
    match design.as_slice() {
        [] => {}
        [one] => pairs.push(((*one).clone(), "v0".to_owned())),
        [a, b, ..] => pairs.push(((*a).clone(), (*b).clone())),
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(id: i64, values: [Option<f64>; 8], skips: u32, range: f64) -> DesignPoint {
        DesignPoint {
            case_id: id,
            ordinal: u32::try_from(id).unwrap(),
            geometry: if values[4].is_some() { "hollow" } else { "solid" },
            values,
            metrics: None,
            throw: Some(ThrowMetrics {
                skip_count: skips,
                range,
                energy_left: 0.1,
                duration: 1.0,
                end: "sink".into(),
            }),
        }
    }

    /// Ranked by skips, ties by range, then order; the varying axes; bad names refused
    /// naming the field; the map keeps each cell's best.
    #[test]
    fn ranking_and_maps() {
        let p = [
            point(
                1,
                [Some(10.0), Some(5.0), Some(0.0), Some(1e5), None, None, None, None],
                3,
                10.0,
            ),
            point(
                2,
                [
                    Some(20.0),
                    Some(5.0),
                    Some(0.0),
                    Some(1e5),
                    Some(0.004),
                    None,
                    None,
                    None,
                ],
                7,
                30.0,
            ),
            point(
                3,
                [Some(20.0), Some(5.0), Some(0.0), Some(1e5), None, None, None, None],
                7,
                40.0,
            ),
            point(
                4,
                [
                    Some(10.0),
                    Some(10.0),
                    Some(0.0),
                    Some(1e5),
                    Some(0.004),
                    None,
                    None,
                    None,
                ],
                1,
                2.0,
            ),
        ];
        let r = rank(9, "s", &p, "skip_count", Order::Desc, 3).unwrap();
        let ids: Vec<i64> = r.rows.iter().map(|r| r.case_id).collect();
        assert_eq!(ids, [3, 2, 1]);
        assert_eq!(r.ranked, 4);
        assert_eq!(r.varying, ["v0", "beta", "wall_thickness"]);
        assert!(
            r.best.as_deref().unwrap().contains("case 3, a solid ball"),
            "{:?}",
            r.best
        );
        let asc = rank(9, "s", &p, "range", Order::Asc, 10).unwrap();
        assert_eq!(asc.rows[0].case_id, 4);
        assert_eq!(rank(9, "s", &p, "skips", Order::Desc, 3).unwrap_err().field, "metric");
        let e = rank(9, "s", &p, "exit_speed", Order::Desc, 3).unwrap_err();
        assert!(e.message.contains("no completed case"), "{e}");
        let m = design_map(9, "s", &p, "skip_count", "v0", "beta").unwrap();
        assert_eq!((m.xs.clone(), m.ys.clone()), (vec![10.0, 20.0], vec![5.0, 10.0]));
        assert_eq!(m.cells, vec![vec![Some(3.0), Some(7.0)], vec![Some(1.0), None]]);
        assert_eq!(m.cases[0][1], Some(2), "the first of equal values is kept");
        assert_eq!(
            design_map(9, "s", &p, "skip_count", "v0", "wall").unwrap_err().field,
            "y"
        );
        assert!(design_map_svg(&m).contains(">7</text>"));
        assert!(ranking_text(&r).contains("best design by skip_count: case 3"));
    }

    /// The variants: spin-major, then solid, walls, cores; the grid field of a solver field.
    #[test]
    fn variants_in_order() {
        let grid = Grid {
            v0: vec![10.0],
            beta: vec![5.0],
            shear_modulus: vec![],
            rigid: false,
            spin: vec![0.0, 50.0],
            wall_thickness: vec![0.004],
            core_radius: vec![0.01],
            core_shear_modulus: vec![],
            core_density: vec![1000.0, 7800.0],
            solid: true,
        };
        let v = variants(&grid, &Map::new(), &Map::new()).unwrap();
        assert_eq!(v.len(), 2 * 4);
        assert_eq!(v[0].geometry, Some(BallGeometry::Solid));
        assert_eq!(v[3].spin, Some(0.0));
        assert_eq!(v[4].spin, Some(50.0));
        assert!(
            v[3].label().contains("rigid core, radius 0.01 m, density 7800"),
            "{}",
            v[3].label()
        );
        assert_eq!(
            v[1].grid_field("scenario.sphere.geometry.wall_thickness"),
            Some("grid.wall_thickness")
        );
        let mut over = Map::new();
        over.insert("impact".into(), serde_json::json!({"spin": 3.0}));
        assert_eq!(variants(&grid, &over, &Map::new()).unwrap_err().field, "grid.spin");
    }
}
