//! Sweep definitions: the schema shared by `sweeps/*.toml` files and `POST /api/sweeps`,
//! its validation with field-level messages, and the expansion into resolved cases with
//! their input hashes.
//!
//! ```toml
//! name = "seed-table7"          # required, 1..=200 characters
//! priority = 0                  # optional, -1000..=1000; higher runs first
//! max_attempts = 3              # optional, 1..=20
//! [scenario]                    # overrides of the default scenario; `model` among them
//! model = "rom"                 # "cel" (default), "rom" or "synthetic" (test model)
//! [grid]                        # optional full grid v0 x beta x stiffness
//! v0 = [10.0, 20.0]             # m/s, 0.1 <= v0 <= 100
//! beta = [20.0, 30.0]           # degrees below horizontal, 0.1 <= beta <= 90
//! shear_modulus = [89170.0]     # Pa (long-term), 100 <= G <= 1e10; and/or
//! rigid = true                  # the rigid-sphere limit as one more stiffness
//! reference_source = "..."      # optional: where the cases' reference outcomes come from
//! [[cases]]                     # optional explicit cases
//! v0 = 16.83
//! beta = 20.0
//! shear_modulus = 89170.0       # or rigid = true; neither: the scenario's modulus
//! reference_outcome = "transitional"  # optional: skip, transitional or sink, as a reference reports
//! reference_source = "..."      # optional: this case's source (default: the sweep's)
//! ```
//!
//! A case's reference outcome is compared with the computed one in the case list, the phase
//! maps and `ricochet sweep` ("9/9 agree with the reference"). Every reference outcome needs a
//! source, the case's own or the sweep's. The reference is not part of the input hash.
//!
//! A case's input hash is the SHA-256 of the canonical JSON (keys sorted, shortest
//! round-trip numbers) of `{"case": <resolved case>, "model_version": <version>}`: two cases
//! with the same hash are the same computation, and a completed one is reused.
use std::collections::HashSet;

use ricochet_solver::cost::CostLimits;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use sha2::{Digest, Sha256};
use utoipa::ToSchema;

use crate::model::{FieldError, ModelRegistry, Outcome, ResolvedCase, json_kind, stiffness_label};

/// Impact speed bounds, m/s: MIN_V0 <= v0 <= MAX_V0 (below 0.1 m/s a sphere lands rather
/// than strikes).
pub const MIN_V0: f64 = 0.1;
/// Largest accepted impact speed, m/s.
pub const MAX_V0: f64 = 100.0;
/// Smallest accepted impact angle below the horizontal, degrees.
pub const MIN_BETA: f64 = 0.1;
/// Largest accepted impact angle, degrees.
pub const MAX_BETA: f64 = 90.0;
/// Smallest accepted long-term shear modulus, Pa: the solver's own range
/// ([`ricochet_solver::scenario::Scenario::validate`], `sphere.shear_modulus`), so what a
/// sweep accepts every model runs.
pub const MIN_SHEAR_MODULUS: f64 = 100.0;
/// Largest accepted long-term shear modulus, Pa (the solver's range).
pub const MAX_SHEAR_MODULUS: f64 = 1e10;
/// Longest accepted sweep name, characters.
pub const MAX_NAME: usize = 200;
/// Longest accepted list in a grid.
pub const MAX_LIST: usize = 1000;
/// Longest accepted reference source, characters.
pub const MAX_SOURCE: usize = 500;

/// Limits applied to a submission.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Most cases one sweep may expand to.
    pub max_cases: usize,
    /// Default `max_attempts` of a sweep that names none.
    pub default_max_attempts: u32,
    /// Limits on each case's estimated cost ([`crate::admission`]).
    pub cost: CostLimits,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_cases: 10_000,
            default_max_attempts: 3,
            cost: CostLimits::default(),
        }
    }
}

/// A sweep definition as submitted. The schema states the bounds [`parse_spec`] enforces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// A name for people, 1..=200 printable characters, not all white space (no control or
    /// bidirectional formatting characters); stored without leading and trailing space.
    #[schema(min_length = 1, max_length = 200)]
    pub name: String,
    /// Overrides of the default scenario (a scenario file's keys; `model` among them).
    #[schema(value_type = Object)]
    #[serde(default)]
    pub scenario: Map<String, Value>,
    /// A full grid over v0 x beta x stiffness.
    #[serde(default)]
    #[schema(nullable = false)]
    pub grid: Option<Grid>,
    /// Explicit cases, after the grid's.
    #[serde(default)]
    pub cases: Vec<CaseSpec>,
    /// Higher runs first; -1000..=1000, default 0.
    #[serde(default)]
    #[schema(minimum = -1000, maximum = 1000)]
    pub priority: i32,
    /// Attempts before a failing case is discarded, 1..=20 (default 3).
    #[serde(default)]
    #[schema(nullable = false, minimum = 1, maximum = 20)]
    pub max_attempts: Option<u32>,
    /// Where the cases' reference outcomes come from (e.g. "Table 7 of ..."): the source of
    /// every case that gives a `reference_outcome` and no source of its own; 1..=500
    /// printable characters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, min_length = 1, max_length = 500)]
    pub reference_source: Option<String>,
    /// Makes every case a throw: the ball followed through every skip with these settings
    /// (reduced-order model only; [`crate::design`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub throw: Option<crate::design::ThrowSettings>,
}

/// A full grid: every v0 with every beta with every stiffness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Impact speeds, m/s, each 0.1..=100, distinct.
    #[schema(min_items = 1, max_items = 1000)]
    pub v0: Vec<f64>,
    /// Impact angles below horizontal, degrees, each 0.1..=90, distinct.
    #[schema(min_items = 1, max_items = 1000)]
    pub beta: Vec<f64>,
    /// Long-term shear moduli, Pa, each 100..=1e10, distinct.
    #[serde(default)]
    #[schema(min_items = 1, max_items = 1000)]
    pub shear_modulus: Vec<f64>,
    /// Also the rigid-sphere limit.
    #[serde(default)]
    pub rigid: bool,
    /// Spins at release about z, rad/s (positive: backspin), each |w| <= 1e4, distinct.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(min_items = 1, max_items = 1000)]
    pub spin: Vec<f64>,
    /// Wall thicknesses of hollow balls, m (the ball's limits: R/50 to 0.9 R), distinct.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(min_items = 1, max_items = 1000)]
    pub wall_thickness: Vec<f64>,
    /// Core radii of cored balls, m (0.05 R to 0.95 R), distinct; needs `core_density`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(min_items = 1, max_items = 1000)]
    pub core_radius: Vec<f64>,
    /// Long-term shear moduli of elastomer cores, Pa, each 100..=1e10; absent: rigid cores.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(min_items = 1, max_items = 1000)]
    pub core_shear_modulus: Vec<f64>,
    /// Core densities, kg/m^3, each 10..=3e4.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(min_items = 1, max_items = 1000)]
    pub core_density: Vec<f64>,
    /// Also the solid ball, beside the hollow and cored ones.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub solid: bool,
}

/// One explicit case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Impact speed, m/s.
    #[schema(minimum = 0.1, maximum = 100.0)]
    pub v0: f64,
    /// Impact angle below horizontal, degrees.
    #[schema(minimum = 0.1, maximum = 90.0)]
    pub beta: f64,
    /// Long-term shear modulus, Pa (default: the scenario's); not with `rigid`.
    #[serde(default)]
    #[schema(nullable = false, minimum = 100.0, maximum = 1e10)]
    pub shear_modulus: Option<f64>,
    /// The rigid-sphere limit.
    #[serde(default)]
    pub rigid: bool,
    /// The outcome a reference reports for this impact, compared with the computed one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub reference_outcome: Option<Outcome>,
    /// Where `reference_outcome` comes from (default: the sweep's `reference_source`);
    /// 1..=500 printable characters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, min_length = 1, max_length = 500)]
    pub reference_source: Option<String>,
}

/// The outcome a reference reports for a case, and where it comes from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct Reference {
    /// skip, transitional or sink.
    pub outcome: Outcome,
    /// The source (a paper's table, an experiment).
    pub source: String,
}

/// A case ready for the queue.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedCase {
    /// The resolved inputs.
    pub case: ResolvedCase,
    /// Canonical JSON of `case`.
    pub input: String,
    /// SHA-256 (hex) over the case and the model version.
    pub input_hash: String,
    /// The outcome a reference reports for it (not hashed).
    pub reference: Option<Reference>,
}

/// A validated sweep: the definition and its cases in order (grid first, v0-major, then
/// beta, then stiffness; then the explicit cases).
#[derive(Debug, Clone, PartialEq)]
pub struct ValidatedSweep {
    /// The definition as given.
    pub spec: SweepSpec,
    /// Attempts before discarding a case.
    pub max_attempts: u32,
    /// The cases.
    pub cases: Vec<PlannedCase>,
    /// The client's `Idempotency-Key`: a second submission with the same key finds this
    /// sweep instead of creating another.
    pub idempotency_key: Option<String>,
}

/// Parses and validates a sweep from JSON text.
pub fn from_json(text: &str, models: &ModelRegistry, limits: &Limits) -> Result<ValidatedSweep, FieldError> {
    validate(&crate::json_input::parse_json(text)?, models, limits)
}

/// Parses and validates a sweep from TOML text (a file in `sweeps/`).
pub fn from_toml(text: &str, models: &ModelRegistry, limits: &Limits) -> Result<ValidatedSweep, FieldError> {
    validate(&crate::json_input::parse_toml(text)?, models, limits)
}

/// Validates a parsed sweep value and expands it into cases.
pub fn validate(value: &Value, models: &ModelRegistry, limits: &Limits) -> Result<ValidatedSweep, FieldError> {
    let spec = parse_spec(value)?;
    let model = models.select(&spec.scenario).map_err(|e| e.under("scenario"))?;
    let throw = spec.throw.as_ref().map(crate::design::ThrowSettings::spec);
    if throw.is_some() && model.name() != "rom" {
        return Err(FieldError::new(
            "throw",
            format!(
                "a throw runs on the reduced-order model: set scenario.model = \"rom\" (this sweep's model is \"{}\")",
                model.name()
            ),
        ));
    }
    let scenario = model
        .resolve_scenario(&spec.scenario)
        .map_err(|e| e.under("scenario"))?;
    let default_g = model.default_shear_modulus(&scenario);
    let version = model.version();
    let variants = match &spec.grid {
        Some(grid) if crate::design::has_axes(grid) => {
            if model.name() != "rom" && model.name() != "cel" {
                return Err(FieldError::new(
                    "grid",
                    format!(
                        "the design axes (spin, wall_thickness, core_radius) need model = \"rom\" or \"cel\", not \"{}\"",
                        model.name()
                    ),
                ));
            }
            crate::design::variants(grid, &spec.scenario, &scenario)?
        }
        _ => vec![crate::design::Variant {
            spin: None,
            geometry: None,
        }],
    };

    // (field, v0, beta, shear modulus, rigid, reference, design variant) per case, in order.
    type RawCase = (String, f64, f64, Option<f64>, bool, Option<Reference>, Option<usize>);
    let mut raw: Vec<RawCase> = Vec::new();
    if let Some(grid) = &spec.grid {
        let mut stiffness: Vec<(Option<f64>, bool)> = grid.shear_modulus.iter().map(|&g| (Some(g), false)).collect();
        if grid.rigid {
            stiffness.push((None, true));
        }
        if stiffness.is_empty() {
            stiffness.push((Some(default_g), false));
        }
        let total = grid.v0.len() * grid.beta.len() * stiffness.len() * variants.len() + spec.cases.len();
        check_count(total, limits)?;
        for &v0 in &grid.v0 {
            for &beta in &grid.beta {
                for &(g, rigid) in &stiffness {
                    for k in 0..variants.len() {
                        raw.push(("grid".into(), v0, beta, g, rigid, None, Some(k)));
                    }
                }
            }
        }
    }
    check_count(raw.len() + spec.cases.len(), limits)?;
    for (i, c) in spec.cases.iter().enumerate() {
        let g = if c.rigid {
            None
        } else {
            Some(c.shear_modulus.unwrap_or(default_g))
        };
        let reference = c.reference_outcome.map(|outcome| Reference {
            outcome,
            source: c
                .reference_source
                .clone()
                .or_else(|| spec.reference_source.clone())
                .unwrap_or_default(),
        });
        raw.push((format!("cases[{i}]"), c.v0, c.beta, g, c.rigid, reference, None));
    }

    let mut seen: HashSet<String> = HashSet::new();
    let mut cases = Vec::with_capacity(raw.len());
    for (field, v0, beta, shear_modulus, rigid, reference, variant) in raw {
        let variant = variant.map(|k| &variants[k]);
        let mut case_scenario = scenario.clone();
        if let Some(v) = variant {
            v.apply(&mut case_scenario);
        }
        let case = model
            .resolve_case(ResolvedCase {
                scenario: case_scenario,
                v0,
                beta,
                shear_modulus,
                rigid,
                throw,
            })
            .and_then(|case| model.check_cost(&case, &limits.cost).map(|()| case))
            .map_err(|e| {
                let mut at = format!(
                    "v0 = {v0} m/s, beta = {beta} deg, stiffness {}",
                    stiffness_label(shear_modulus, rigid)
                );
                let design = variant.map(crate::design::Variant::label).unwrap_or_default();
                if !design.is_empty() {
                    at.push_str(&format!(", {design}"));
                }
                if let Some(grid_field) = variant.and_then(|v| v.grid_field(&e.field)) {
                    FieldError::new(grid_field, format!("{} (at {at})", e.message))
                } else if e.field == "scenario" || e.field.starts_with("scenario.") {
                    // A scenario value that does not suit this case: name the scenario's field.
                    FieldError::new(e.field, format!("{} (for {field}: {at})", e.message))
                } else if field == "grid" {
                    let e = e.under("grid");
                    FieldError::new(e.field, format!("{} (at {at})", e.message))
                } else {
                    e.under(&field)
                }
            })?;
        let (input, input_hash) = input_hash(&case, &version);
        if !seen.insert(input_hash.clone()) {
            return Err(FieldError::new(
                field,
                format!(
                    "duplicate case (v0 = {v0} m/s, beta = {beta} deg, stiffness {}): every case of a sweep must differ",
                    case.stiffness_label()
                ),
            ));
        }
        cases.push(PlannedCase {
            case,
            input,
            input_hash,
            reference,
        });
    }
    let max_attempts = spec.max_attempts.unwrap_or(limits.default_max_attempts);
    Ok(ValidatedSweep {
        spec,
        max_attempts,
        cases,
        idempotency_key: None,
    })
}

fn check_count(total: usize, limits: &Limits) -> Result<(), FieldError> {
    if total == 0 {
        return Err(FieldError::new(
            "",
            "the sweep has no cases: give a [grid] or [[cases]]",
        ));
    }
    if total > limits.max_cases {
        return Err(FieldError::new(
            "grid",
            format!(
                "the sweep expands to {total} cases; the limit is {} per sweep",
                limits.max_cases
            ),
        ));
    }
    Ok(())
}

/// Canonical JSON of the case (keys sorted) and its input hash over the model version.
pub fn input_hash(case: &ResolvedCase, model_version: &str) -> (String, String) {
    let case_value = serde_json::to_value(case).expect("a resolved case serialises");
    let input = canonical_json(&case_value);
    let hashed = canonical_json(&serde_json::json!({ "case": case_value, "model_version": model_version }));
    (input, hex::encode(Sha256::digest(hashed.as_bytes())))
}

/// JSON with object keys sorted at every level and no whitespace; numbers as serde_json
/// prints them (shortest round-trip form), so equal values give equal text.
pub fn canonical_json(v: &Value) -> String {
    let mut out = String::new();
    write_canonical(v, &mut out);
    out
}

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push(':');
                write_canonical(&m[k.as_str()], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        // Numbers keep their type (a typed scenario serialises integers as integers);
        // the case's v0, beta and modulus are always f64.
        other => out.push_str(&other.to_string()),
    }
}

// ---- parsing with paths ------------------------------------------------------------------

pub(crate) fn object<'a>(v: &'a Value, field: &str) -> Result<&'a Map<String, Value>, FieldError> {
    v.as_object()
        .ok_or_else(|| FieldError::new(field, format!("expected a table/object, got {}", json_kind(v))))
}

pub(crate) fn reject_unknown(m: &Map<String, Value>, prefix: &str, known: &[&str]) -> Result<(), FieldError> {
    for k in m.keys() {
        if !known.contains(&k.as_str()) {
            let field = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            return Err(FieldError::new(
                field,
                format!("unknown key; expected one of: {}", known.join(", ")),
            ));
        }
    }
    Ok(())
}

pub(crate) fn number(v: &Value, field: &str) -> Result<f64, FieldError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(FieldError::new(field, "not a finite number")),
        None => Err(FieldError::new(
            field,
            format!("expected a number, got {}", json_kind(v)),
        )),
    }
}

/// A number as people read it: plain between 1e-3 and 1e6, else in exponent form
/// (`1e308`, not 309 digits).
pub fn readable(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

pub(crate) fn in_range(x: f64, field: &str, lo: f64, hi: f64, what: &str) -> Result<f64, FieldError> {
    if x >= lo && x <= hi {
        Ok(x)
    } else {
        Err(FieldError::new(
            field,
            format!("{} is out of range: {what}", readable(x)),
        ))
    }
}

/// The characters a name may not hold: the controls (Unicode category Cc) and the
/// bidirectional formatting and invisible characters that reorder or hide the text around
/// them. Inclusive ranges.
pub const NAME_EXCLUDED: [(char, char); 7] = [
    ('\u{0}', '\u{1F}'),
    ('\u{7F}', '\u{9F}'),
    ('\u{61C}', '\u{61C}'),
    ('\u{200B}', '\u{200F}'),
    ('\u{202A}', '\u{202E}'),
    ('\u{2060}', '\u{206F}'),
    ('\u{FEFF}', '\u{FEFF}'),
];

/// The white space (`char::is_whitespace`) outside [`NAME_EXCLUDED`]: a name needs one
/// character that is neither. Inclusive ranges.
pub const NAME_SPACE: [(char, char); 8] = [
    (' ', ' '),
    ('\u{A0}', '\u{A0}'),
    ('\u{1680}', '\u{1680}'),
    ('\u{2000}', '\u{200A}'),
    ('\u{2028}', '\u{2029}'),
    ('\u{202F}', '\u{202F}'),
    ('\u{205F}', '\u{205F}'),
    ('\u{3000}', '\u{3000}'),
];

/// Whether a character may appear in a name: printable, not a control, and not one of the
/// bidirectional formatting characters that reorder how text around them is shown.
pub fn printable_name_char(c: char) -> bool {
    !NAME_EXCLUDED.iter().any(|&(a, b)| (a..=b).contains(&c))
}

/// Whether `name` is a valid sweep name: 1 to [`MAX_NAME`] characters, all printable
/// ([`printable_name_char`]), not all white space.
pub fn valid_name(name: &str) -> bool {
    (1..=MAX_NAME).contains(&name.chars().count())
        && name.chars().all(printable_name_char)
        && name.chars().any(|c| !c.is_whitespace())
}

/// The rule of [`valid_name`] as a regular expression (ECMA-262, as OpenAPI takes it); the
/// length is the schema's `minLength` / `maxLength`.
pub fn name_pattern() -> String {
    let class = |ranges: &[(char, char)]| -> String {
        ranges
            .iter()
            .map(|&(a, b)| {
                if a == b {
                    format!("\\u{:04X}", a as u32)
                } else {
                    format!("\\u{:04X}-\\u{:04X}", a as u32, b as u32)
                }
            })
            .collect()
    };
    let excluded = class(&NAME_EXCLUDED);
    let space = class(&NAME_SPACE);
    format!("^[^{excluded}]*[^{excluded}{space}][^{excluded}]*$")
}

fn v0_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    in_range(
        number(v, field)?,
        field,
        MIN_V0,
        MAX_V0,
        "the impact speed must satisfy 0.1 <= v0 <= 100 m/s",
    )
}

fn beta_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    in_range(
        number(v, field)?,
        field,
        MIN_BETA,
        MAX_BETA,
        "the angle below horizontal must satisfy 0.1 <= beta <= 90 degrees",
    )
}

pub(crate) fn shear_value(v: &Value, field: &str) -> Result<f64, FieldError> {
    in_range(
        number(v, field)?,
        field,
        MIN_SHEAR_MODULUS,
        MAX_SHEAR_MODULUS,
        "the long-term shear modulus must satisfy 100 <= G <= 1e10 Pa (use rigid = true for the rigid limit)",
    )
}

pub(crate) fn list(
    v: &Value,
    field: &str,
    each: fn(&Value, &str) -> Result<f64, FieldError>,
) -> Result<Vec<f64>, FieldError> {
    let a = v
        .as_array()
        .ok_or_else(|| FieldError::new(field, format!("expected a list of numbers, got {}", json_kind(v))))?;
    if a.is_empty() {
        return Err(FieldError::new(field, "empty list"));
    }
    if a.len() > MAX_LIST {
        return Err(FieldError::new(
            field,
            format!("{} entries; at most {MAX_LIST}", a.len()),
        ));
    }
    let mut out: Vec<f64> = Vec::with_capacity(a.len());
    for (i, x) in a.iter().enumerate() {
        let f = format!("{field}[{i}]");
        let x = each(x, &f)?;
        if out.contains(&x) {
            return Err(FieldError::new(f, format!("{x} appears twice in the list")));
        }
        out.push(x);
    }
    Ok(out)
}

fn boolean(v: &Value, field: &str) -> Result<bool, FieldError> {
    v.as_bool()
        .ok_or_else(|| FieldError::new(field, format!("expected true or false, got {}", json_kind(v))))
}

/// An integer in `lo..=hi`. A number without a fractional part (`7.0`) is an integer, as
/// JSON Schema counts it.
pub(crate) fn integer(v: &Value, field: &str, lo: i64, hi: i64) -> Result<i64, FieldError> {
    let whole = |x: f64| (x.fract() == 0.0 && x.abs() < 9.0e15).then_some(x as i64);
    let i = v
        .as_i64()
        .or_else(|| v.as_f64().and_then(whole))
        .ok_or_else(|| FieldError::new(field, format!("expected an integer, got {}", json_kind(v))))?;
    if (lo..=hi).contains(&i) {
        Ok(i)
    } else {
        Err(FieldError::new(field, format!("{i} is out of range {lo}..={hi}")))
    }
}

/// Reads the definition, checking types, units' ranges and unknown keys with paths.
pub fn parse_spec(value: &Value) -> Result<SweepSpec, FieldError> {
    let top = object(value, "")?;
    reject_unknown(
        top,
        "",
        &[
            "name",
            "scenario",
            "grid",
            "cases",
            "priority",
            "max_attempts",
            "reference_source",
            "throw",
        ],
    )?;
    let sweep_source = top
        .get("reference_source")
        .map(|v| source_value(v, "reference_source"))
        .transpose()?;
    let name = match top.get("name") {
        None => return Err(FieldError::new("name", "required")),
        Some(Value::String(s)) if valid_name(s) => s.trim().to_owned(),
        Some(Value::String(_)) => {
            return Err(FieldError::new(
                "name",
                "must be 1 to 200 printable characters, not all white space (no control or bidirectional formatting characters)",
            ));
        }
        Some(v) => {
            return Err(FieldError::new(
                "name",
                format!("expected a string, got {}", json_kind(v)),
            ));
        }
    };
    let scenario = match top.get("scenario") {
        None => Map::new(),
        Some(v) => {
            let m = object(v, "scenario")?;
            reject_non_finite(v, "scenario")?;
            m.clone()
        }
    };
    let grid = match top.get("grid") {
        None => None,
        Some(v) => {
            let g = object(v, "grid")?;
            reject_unknown(
                g,
                "grid",
                &[
                    "v0",
                    "beta",
                    "shear_modulus",
                    "rigid",
                    "spin",
                    "wall_thickness",
                    "core_radius",
                    "core_shear_modulus",
                    "core_density",
                    "solid",
                ],
            )?;
            let v0 = list(
                g.get("v0").ok_or_else(|| FieldError::new("grid.v0", "required"))?,
                "grid.v0",
                v0_value,
            )?;
            let beta = list(
                g.get("beta").ok_or_else(|| FieldError::new("grid.beta", "required"))?,
                "grid.beta",
                beta_value,
            )?;
            let shear_modulus = match g.get("shear_modulus") {
                None => Vec::new(),
                Some(v) => list(v, "grid.shear_modulus", shear_value)?,
            };
            let rigid = match g.get("rigid") {
                None => false,
                Some(v) => boolean(v, "grid.rigid")?,
            };
            let mut grid = Grid {
                v0,
                beta,
                shear_modulus,
                rigid,
                spin: Vec::new(),
                wall_thickness: Vec::new(),
                core_radius: Vec::new(),
                core_shear_modulus: Vec::new(),
                core_density: Vec::new(),
                solid: false,
            };
            crate::design::parse_axes(g, &mut grid)?;
            Some(grid)
        }
    };
    let cases = match top.get("cases") {
        None => Vec::new(),
        Some(Value::Array(a)) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, c) in a.iter().enumerate() {
                let p = format!("cases[{i}]");
                let m = object(c, &p)?;
                reject_unknown(
                    m,
                    &p,
                    &[
                        "v0",
                        "beta",
                        "shear_modulus",
                        "rigid",
                        "reference_outcome",
                        "reference_source",
                    ],
                )?;
                let v0 = v0_value(
                    m.get("v0")
                        .ok_or_else(|| FieldError::new(format!("{p}.v0"), "required"))?,
                    &format!("{p}.v0"),
                )?;
                let beta = beta_value(
                    m.get("beta")
                        .ok_or_else(|| FieldError::new(format!("{p}.beta"), "required"))?,
                    &format!("{p}.beta"),
                )?;
                let shear_modulus = match m.get("shear_modulus") {
                    None => None,
                    Some(v) => Some(shear_value(v, &format!("{p}.shear_modulus"))?),
                };
                let rigid = match m.get("rigid") {
                    None => false,
                    Some(v) => boolean(v, &format!("{p}.rigid"))?,
                };
                if rigid && shear_modulus.is_some() {
                    return Err(FieldError::new(
                        format!("{p}.rigid"),
                        "give either shear_modulus or rigid = true, not both",
                    ));
                }
                let reference_outcome = m
                    .get("reference_outcome")
                    .map(|v| outcome_value(v, &format!("{p}.reference_outcome")))
                    .transpose()?;
                let reference_source = m
                    .get("reference_source")
                    .map(|v| source_value(v, &format!("{p}.reference_source")))
                    .transpose()?;
                if reference_outcome.is_none() && reference_source.is_some() {
                    return Err(FieldError::new(
                        format!("{p}.reference_source"),
                        "a source without an outcome: give reference_outcome (skip, transitional or sink) too",
                    ));
                }
                if reference_outcome.is_some() && reference_source.is_none() && sweep_source.is_none() {
                    return Err(FieldError::new(
                        format!("{p}.reference_outcome"),
                        "a reference outcome needs its source: give reference_source in this case or at the top of the sweep",
                    ));
                }
                out.push(CaseSpec {
                    v0,
                    beta,
                    shear_modulus,
                    rigid,
                    reference_outcome,
                    reference_source,
                });
            }
            out
        }
        Some(v) => {
            return Err(FieldError::new(
                "cases",
                format!("expected a list of cases, got {}", json_kind(v)),
            ));
        }
    };
    let priority = match top.get("priority") {
        None => 0,
        Some(v) => integer(v, "priority", -1000, 1000)? as i32,
    };
    let max_attempts = match top.get("max_attempts") {
        None => None,
        Some(v) => Some(integer(v, "max_attempts", 1, 20)? as u32),
    };
    if sweep_source.is_some() && !cases.iter().any(|c| c.reference_outcome.is_some()) {
        return Err(FieldError::new(
            "reference_source",
            "no case gives a reference_outcome for this source to apply to",
        ));
    }
    let throw = top.get("throw").map(crate::design::parse_throw).transpose()?;
    Ok(SweepSpec {
        name,
        scenario,
        grid,
        cases,
        priority,
        max_attempts,
        reference_source: sweep_source,
        throw,
    })
}

fn outcome_value(v: &Value, field: &str) -> Result<Outcome, FieldError> {
    let expected = "expected one of: skip, transitional, sink";
    match v {
        Value::String(s) => {
            Outcome::parse(s).ok_or_else(|| FieldError::new(field, format!("{s:?} is not an outcome; {expected}")))
        }
        other => Err(FieldError::new(field, format!("{expected}; got {}", json_kind(other)))),
    }
}

fn source_value(v: &Value, field: &str) -> Result<String, FieldError> {
    let Value::String(s) = v else {
        return Err(FieldError::new(
            field,
            format!("expected a string naming the source, got {}", json_kind(v)),
        ));
    };
    let s = s.trim();
    if s.is_empty() || s.chars().count() > MAX_SOURCE || !s.chars().all(printable_name_char) {
        return Err(FieldError::new(
            field,
            format!(
                "must be 1 to {MAX_SOURCE} printable characters (no control or bidirectional formatting characters)"
            ),
        ));
    }
    Ok(s.to_owned())
}

fn reject_non_finite(v: &Value, field: &str) -> Result<(), FieldError> {
    match v {
        Value::Number(n) if n.as_f64().is_some_and(|f| !f.is_finite()) => {
            Err(FieldError::new(field, "not a finite number"))
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| reject_non_finite(x, &format!("{field}[{i}]"))),
        Value::Object(m) => m
            .iter()
            .try_for_each(|(k, x)| reject_non_finite(x, &format!("{field}.{k}"))),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn models() -> ModelRegistry {
        ModelRegistry::standard()
    }

    #[test]
    fn grid_expands_in_order_and_hashes_are_stable() {
        let text = r#"{"name": "g", "scenario": {"model": "synthetic"},
            "grid": {"v0": [10, 20.0], "beta": [20, 30], "shear_modulus": [1e5], "rigid": true}}"#;
        let s = from_json(text, &models(), &Limits::default()).unwrap();
        assert_eq!(s.cases.len(), 8);
        assert_eq!(
            (s.cases[0].case.v0, s.cases[0].case.beta, s.cases[0].case.rigid),
            (10.0, 20.0, false)
        );
        assert!(s.cases[1].case.rigid);
        // 10 and 10.0 are the same input: same hash.
        let again = from_json(&text.replace("[10, 20.0]", "[10.0, 20]"), &models(), &Limits::default()).unwrap();
        assert_eq!(s.cases[0].input_hash, again.cases[0].input_hash);
        assert_ne!(s.cases[0].input_hash, s.cases[2].input_hash);
    }

    /// The input hashes of stored sweeps do not move: the seed's Table 7 cases hash as the
    /// code before the design axes and throws did (the hashes recorded from that code, then
    /// carried to the solver version that names the cut-cell rules, which moves every hash on
    /// purpose), and a sweep without the new keys has none of them in its inputs.
    #[test]
    fn hashes_of_sweeps_without_design_keys_are_unchanged() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps");
        let t7 = from_toml(
            &std::fs::read_to_string(format!("{dir}/seed-table7.toml")).unwrap(),
            &models(),
            &Limits::default(),
        )
        .unwrap();
        assert_eq!(
            t7.cases[0].input_hash,
            "8f72b0c5880ac2b22bf63c6bba62d05d1b420ef49a0094e0a04eb5d1faf894e5"
        );
        assert_eq!(
            t7.cases[8].input_hash,
            "4447481a1c1ae599b4013b9c9cb6aa3bd59100e05c9854521139bc91cd851db9"
        );
        for c in &t7.cases {
            assert!(
                !c.input.contains("\"throw\"") && !c.input.contains("\"geometry\""),
                "{}",
                c.input
            );
        }
        let spec = serde_json::to_value(&t7.spec).unwrap();
        assert!(spec.get("throw").is_none() && spec["grid"].is_null(), "{spec}");
    }

    /// A throw sweep: the throw settings and the design axes enter the input (and so the
    /// hash); bad values name their field.
    #[test]
    fn throws_and_design_axes_enter_the_inputs() {
        let m = models();
        let l = Limits::default();
        let text = r#"{"name": "d", "scenario": {"model": "rom"}, "throw": {"max_skips": 7},
            "grid": {"v0": [20], "beta": [5], "spin": [0, 50], "wall_thickness": [0.004], "solid": true}}"#;
        let s = from_json(text, &m, &l).unwrap();
        assert_eq!(s.cases.len(), 4);
        let c = &s.cases[1].case;
        assert_eq!(c.throw.unwrap().max_skips, 7);
        assert_eq!(c.scenario["impact"]["spin"], serde_json::json!(0.0));
        assert_eq!(
            c.scenario["sphere"]["geometry"]["wall_thickness"],
            serde_json::json!(0.004)
        );
        assert!(s.cases[0].case.scenario["sphere"].get("geometry").is_none());
        assert_eq!(s.cases[2].case.scenario["impact"]["spin"], serde_json::json!(50.0));
        let other = from_json(&text.replace("\"max_skips\": 7", "\"max_skips\": 8"), &m, &l).unwrap();
        assert_ne!(s.cases[0].input_hash, other.cases[0].input_hash);
        let single = from_json(&text.replace("\"throw\": {\"max_skips\": 7},", ""), &m, &l).unwrap();
        assert_ne!(s.cases[0].input_hash, single.cases[0].input_hash);
        let bad = [
            (
                r#""throw": {"max_skips": 7}"#,
                r#""throw": {"min_speed": -1}"#,
                "throw.min_speed",
            ),
            (r#""model": "rom""#, r#""model": "cel""#, "throw"),
            (
                r#""wall_thickness": [0.004]"#,
                r#""wall_thickness": [0.0001]"#,
                "grid.wall_thickness",
            ),
            (r#""solid": true"#, r#""solid": 1"#, "grid.solid"),
            (
                r#""solid": true"#,
                r#""core_shear_modulus": [1e6]"#,
                "grid.core_shear_modulus",
            ),
            (r#""solid": true"#, r#""core_radius": [0.01]"#, "grid.core_density"),
            (
                r#""solid": true"#,
                r#""core_radius": [0.01], "core_density": [5]"#,
                "grid.core_density[0]",
            ),
        ];
        for (from, to, field) in bad {
            let e = from_json(&text.replace(from, to), &m, &l).unwrap_err();
            assert_eq!(e.field, field, "{to}: {e}");
        }
    }

    /// A sweep that shortens the run keeps the default snapshots that fit; listed snapshot
    /// times after the end are rejected with the field named.
    #[test]
    fn short_runs_keep_the_default_snapshots_that_fit() {
        let text = r#"{"name": "short", "scenario": {"model": "cel", "duration": 0.008},
            "cases": [{"v0": 10, "beta": 20}]}"#;
        let s = from_json(text, &models(), &Limits::default()).unwrap();
        let times = &s.cases[0].case.scenario["outputs"]["snapshot_times"];
        assert_eq!(times, &serde_json::json!([0.0025, 0.005, 0.0075]));
        let listed = text.replace(
            r#""duration": 0.008"#,
            r#""duration": 0.008, "outputs": {"snapshot_times": [0.02]}"#,
        );
        let e = from_json(&listed, &models(), &Limits::default()).unwrap_err();
        assert!(e.field.contains("snapshot_times"), "{e}");
    }

    #[test]
    fn fields_are_named() {
        let m = models();
        let l = Limits::default();
        let cases = [
            (r#"{"grid": {"v0": [1], "beta": [1]}}"#, "name"),
            (
                r#"{"name": "x", "grid": {"v0": [1], "beta": [95]}, "scenario": {"model": "synthetic"}}"#,
                "grid.beta[0]",
            ),
            (r#"{"name": "x", "grid": {"v0": [-1], "beta": [5]}}"#, "grid.v0[0]"),
            (
                r#"{"name": "x", "cases": [{"v0": 1, "beta": 5}, {"v0": 1, "beta": "a"}]}"#,
                "cases[1].beta",
            ),
            (
                r#"{"name": "x", "scenario": {"model": "nope"}, "cases": [{"v0": 1, "beta": 5}]}"#,
                "scenario.model",
            ),
            (
                r#"{"name": "x", "scenario": {"model": "synthetic", "synthetic_delay": -2}, "cases": [{"v0": 1, "beta": 5}]}"#,
                "scenario.synthetic_delay",
            ),
            (r#"{"name": "x", "gird": {}}"#, "gird"),
            (
                r#"{"name": "x", "scenario": {"model": "synthetic"}, "cases": [{"v0": 1, "beta": 5}, {"v0": 1, "beta": 5}]}"#,
                "cases[1]",
            ),
            (r#"{"name": "x", "priority": 1.5, "cases": []}"#, "priority"),
        ];
        for (text, field) in cases {
            let e = from_json(text, &m, &l).unwrap_err();
            assert_eq!(e.field, field, "{text}: {e}");
        }
        let big = r#"{"name": "x", "scenario": {"model": "synthetic"}, "grid": {"v0": [1,2,3,4,5,6,7,8,9,10], "beta": [1,2,3,4,5,6,7,8,9,10], "shear_modulus": [101,102,103,104,105,106,107,108,109,110,111]}}"#;
        let e = from_json(
            big,
            &m,
            &Limits {
                max_cases: 1000,
                ..Limits::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.field, "grid");
        assert!(e.message.contains("1100"), "{e}");
    }

    /// Reference outcomes: read with their source (the case's own, else the sweep's), kept
    /// out of the input hash, and bad values rejected naming the field.
    #[test]
    fn reference_outcomes_are_read_and_checked() {
        let m = models();
        let l = Limits::default();
        let text = r#"{"name": "r", "scenario": {"model": "synthetic"}, "reference_source": "Table 7",
            "cases": [{"v0": 10, "beta": 20, "reference_outcome": "sink"},
                      {"v0": 20, "beta": 20, "reference_outcome": "skip", "reference_source": "Figure 6"},
                      {"v0": 30, "beta": 20}]}"#;
        let s = from_json(text, &m, &l).unwrap();
        let refs: Vec<Option<Reference>> = s.cases.iter().map(|c| c.reference.clone()).collect();
        assert_eq!(
            refs,
            vec![
                Some(Reference {
                    outcome: Outcome::Sink,
                    source: "Table 7".into()
                }),
                Some(Reference {
                    outcome: Outcome::Skip,
                    source: "Figure 6".into()
                }),
                None
            ]
        );
        let bare = from_json(
            r#"{"name": "r", "scenario": {"model": "synthetic"}, "cases": [{"v0": 10, "beta": 20}]}"#,
            &m,
            &l,
        )
        .unwrap();
        assert_eq!(s.cases[0].input_hash, bare.cases[0].input_hash);
        let bad = [
            (
                r#"{"name": "x", "reference_source": "T", "cases": [{"v0": 10, "beta": 20, "reference_outcome": "skips"}]}"#,
                "cases[0].reference_outcome",
                "\"skips\" is not an outcome; expected one of: skip, transitional, sink",
            ),
            (
                r#"{"name": "x", "reference_source": "T", "cases": [{"v0": 10, "beta": 20, "reference_outcome": 2}]}"#,
                "cases[0].reference_outcome",
                "got a number",
            ),
            (
                r#"{"name": "x", "cases": [{"v0": 10, "beta": 20, "reference_outcome": "skip"}]}"#,
                "cases[0].reference_outcome",
                "needs its source",
            ),
            (
                r#"{"name": "x", "cases": [{"v0": 10, "beta": 20, "reference_source": "T"}]}"#,
                "cases[0].reference_source",
                "without an outcome",
            ),
            (
                r#"{"name": "x", "reference_source": " ", "cases": [{"v0": 10, "beta": 20, "reference_outcome": "skip"}]}"#,
                "reference_source",
                "printable characters",
            ),
            (
                r#"{"name": "x", "reference_source": "T", "grid": {"v0": [10], "beta": [20]}}"#,
                "reference_source",
                "no case gives a reference_outcome",
            ),
        ];
        for (text, field, why) in bad {
            let e = from_json(text, &m, &l).unwrap_err();
            assert_eq!(e.field, field, "{text}: {e}");
            assert!(e.message.contains(why), "{text}: {e}");
        }
    }
}

#[cfg(test)]
mod names {
    use super::*;

    /// The two character lists are what the rule says: `NAME_SPACE` is every white-space
    /// character outside `NAME_EXCLUDED`, and `NAME_EXCLUDED` holds every control.
    #[test]
    fn the_lists_match_the_standard_library() {
        let in_list = |c: char, l: &[(char, char)]| l.iter().any(|&(a, b)| (a..=b).contains(&c));
        for c in (0..=0x10FFFF).filter_map(char::from_u32) {
            if c.is_control() {
                assert!(!printable_name_char(c), "{c:?}");
            }
            if printable_name_char(c) {
                assert_eq!(c.is_whitespace(), in_list(c, &NAME_SPACE), "{c:?}");
            }
        }
        assert_eq!(integer(&serde_json::json!(7.0), "p", 1, 20), Ok(7));
        assert!(integer(&serde_json::json!(7.5), "p", 1, 20).is_err());
        assert!(valid_name(" a "));
        assert!(!valid_name(" \u{3000} "));
        assert!(!valid_name("a\tb"));
        assert!(!valid_name(&"x".repeat(201)));
        assert!(name_pattern().starts_with("^[^\\u0000-\\u001F"), "{}", name_pattern());
    }
}

#[cfg(test)]
mod sweep_files {
    use super::*;

    /// Every file in `sweeps/` validates; the seed's Table 7 is its nine cases at the seed's
    /// long-term modulus (docs/model/design.md section 3), each angle with its own three speeds.
    #[test]
    fn shipped_sweep_files_validate() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../sweeps");
        let models = ModelRegistry::standard();
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                from_toml(&text, &models, &Limits::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                n += 1;
            }
        }
        assert!(n >= 2);
        let t7 = from_toml(
            &std::fs::read_to_string(format!("{dir}/seed-table7.toml")).unwrap(),
            &models,
            &Limits::default(),
        )
        .unwrap();
        let got: Vec<(f64, f64)> = t7.cases.iter().map(|c| (c.case.beta, c.case.v0)).collect();
        let table = ricochet_solver::validation::table7::TABLE7;
        let want: Vec<(f64, f64)> = table.iter().map(|c| (c.beta, c.v0)).collect();
        assert_eq!(got, want);
        let references: Vec<Option<Outcome>> = t7
            .cases
            .iter()
            .map(|c| c.reference.as_ref().map(|r| r.outcome))
            .collect();
        let paper: Vec<Option<Outcome>> = table.iter().map(|c| Some(c.outcome)).collect();
        assert_eq!(references, paper, "the sweep file's reference outcomes are the paper's");
        assert!(
            t7.cases
                .iter()
                .all(|c| c.case.shear_modulus == Some(89_170.0) && c.case.model() == "rom")
        );
        // The reference outcomes are the paper's, as data/measured/seed-table7.csv records them.
        let measured =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/measured/seed-table7.csv")).unwrap();
        let paper: Vec<(f64, f64, Outcome)> = measured
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("v0"))
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (
                    f[1].parse().unwrap(),
                    f[0].parse().unwrap(),
                    Outcome::parse(f[4]).unwrap(),
                )
            })
            .collect();
        assert_eq!(paper.len(), 9);
        for c in &t7.cases {
            let r = c
                .reference
                .as_ref()
                .expect("every Table 7 case carries the paper's outcome");
            let want = paper
                .iter()
                .find(|p| p.0 == c.case.beta && p.1 == c.case.v0)
                .expect("a Table 7 case");
            assert_eq!(r.outcome, want.2, "beta {} v0 {}", c.case.beta, c.case.v0);
            assert!(r.source.contains("Table 7"), "{}", r.source);
        }
    }
}
