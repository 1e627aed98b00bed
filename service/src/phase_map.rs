//! Phase maps: one metric of a sweep's cases on a grid of impact speed V0 (columns) by
//! angle beta (rows) at one stiffness, as JSON, as an SVG picture and as terminal text.
//!
//! The axes are the distinct V0 and beta values of the sweep's cases at that stiffness, in
//! increasing order; a sweep that is not a full grid (the seed's Table 7, where each angle
//! has its own speeds) leaves empty cells. A cell holds the case's id and state, and the
//! metric once the case is completed.
//!
//! Honest values: a collision time whose run ended while the sphere was still in contact is
//! a lower bound; its cell is marked `censored` (JSON, CSV), drawn hatched with ">= T" in the
//! picture and written ">=T" in the text. A case that carries a reference outcome shows
//! whether its computed outcome agrees; the outcome picture frames the disagreeing cells in
//! red and states the count ("9/9 agree with the reference").
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::lease::CaseState;
use crate::model::{FieldError, Outcome, stiffness_label};
use crate::store::{CaseRow, ReferenceAgreement};

/// The metric a phase map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// skip / transitional / sink.
    Outcome,
    /// Peak strain energy over initial kinetic energy.
    EnergyRatio,
    /// Contact time t_c, s.
    CollisionTime,
    /// Elastic-wave deformation time t_d, s.
    DeformationTime,
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 4] = [
        Metric::Outcome,
        Metric::EnergyRatio,
        Metric::CollisionTime,
        Metric::DeformationTime,
    ];

    /// The name used in URLs and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Metric::Outcome => "outcome",
            Metric::EnergyRatio => "energy_ratio",
            Metric::CollisionTime => "collision_time",
            Metric::DeformationTime => "deformation_time",
        }
    }

    /// Parses the name; the error names the `metric` field.
    pub fn parse(s: &str) -> Result<Metric, FieldError> {
        Metric::ALL.into_iter().find(|m| m.as_str() == s).ok_or_else(|| {
            FieldError::new(
                "metric",
                format!(
                    "unknown metric {s:?}; expected one of: outcome, energy_ratio, collision_time, deformation_time"
                ),
            )
        })
    }

    /// A label with the unit as displayed.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Outcome => "outcome",
            Metric::EnergyRatio => "energy ratio (peak strain energy / initial kinetic energy)",
            Metric::CollisionTime => "collision time t_c (ms)",
            Metric::DeformationTime => "deformation time t_d (ms)",
        }
    }

    /// Display scale: times in ms.
    fn scale(self) -> f64 {
        match self {
            Metric::CollisionTime | Metric::DeformationTime => 1e3,
            _ => 1.0,
        }
    }
}

/// Which stiffness to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    /// The sweep's first: its lowest modulus, or `rigid` when it has no other (the only
    /// one, for a sweep with one stiffness).
    First,
    /// The rigid-sphere cases.
    Rigid,
    /// The cases at this long-term shear modulus, Pa.
    ShearModulus(f64),
}

impl Stiffness {
    /// Parses a `shear_modulus` query value: a number in Pa, or `rigid`; absent: the first.
    pub fn parse(s: Option<&str>) -> Result<Stiffness, FieldError> {
        match s {
            None => Ok(Stiffness::First),
            Some("rigid") => Ok(Stiffness::Rigid),
            Some(x) => match x.parse::<f64>() {
                Ok(g) if g.is_finite() && g > 0.0 => Ok(Stiffness::ShearModulus(g)),
                _ => Err(FieldError::new(
                    "shear_modulus",
                    format!("{x:?} is not a positive finite modulus in Pa, nor `rigid`"),
                )),
            },
        }
    }
}

/// One cell of a phase map.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PhaseCell {
    /// The case.
    pub case_id: i64,
    /// Its state.
    pub state: CaseState,
    /// The metric: a string for `outcome`, a number (SI units) otherwise; `null` until
    /// completed or where undefined.
    #[schema(value_type = Object)]
    pub value: Value,
    /// `value` is a lower bound: the collision time of a run that ended while the sphere
    /// was still in contact (t_c >= value).
    pub censored: bool,
    /// The outcome a reference reports for the case.
    pub reference_outcome: Option<Outcome>,
    /// Whether the computed outcome equals `reference_outcome` (`null` without a reference
    /// or before the case has a result).
    pub agrees_with_reference: Option<bool>,
}

/// A phase map.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct PhaseMap {
    /// The sweep.
    pub sweep_id: i64,
    /// Its name.
    pub sweep_name: String,
    /// The metric drawn.
    pub metric: Metric,
    /// The stiffness drawn: a shear modulus in Pa, or `rigid`.
    pub stiffness: String,
    /// Every stiffness of the sweep.
    pub stiffnesses: Vec<String>,
    /// Column values: impact speeds, m/s, increasing.
    pub v0: Vec<f64>,
    /// Row values: angles below horizontal, degrees, increasing.
    pub beta: Vec<f64>,
    /// `cells[i][j]` is the case at `beta[i]`, `v0[j]`, or `null`.
    pub cells: Vec<Vec<Option<PhaseCell>>>,
    /// The computed outcomes of the map's cases against their reference outcomes; `null`
    /// when none of them carries one.
    pub reference_agreement: Option<ReferenceAgreement>,
    /// The distinct sources of those reference outcomes.
    pub reference_sources: Vec<String>,
}

fn sorted_unique(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Builds the map of `metric` from a sweep's cases.
pub fn build(
    sweep_id: i64,
    sweep_name: &str,
    cases: &[CaseRow],
    metric: Metric,
    stiffness: Stiffness,
) -> Result<PhaseMap, FieldError> {
    let label_of = |c: &CaseRow| stiffness_label(c.shear_modulus, c.rigid);
    let mut stiffnesses: Vec<(bool, f64, String)> = Vec::new();
    for c in cases {
        let l = label_of(c);
        if !stiffnesses.iter().any(|s| s.2 == l) {
            stiffnesses.push((c.rigid, c.shear_modulus.unwrap_or(f64::INFINITY), l));
        }
    }
    stiffnesses.sort_by(|a, b| a.1.total_cmp(&b.1));
    let names: Vec<String> = stiffnesses.iter().map(|s| s.2.clone()).collect();
    let chosen = match stiffness {
        Stiffness::First => match names.first() {
            Some(first) => first.clone(),
            None => return Err(FieldError::new("sweep", "the sweep has no cases")),
        },
        Stiffness::Rigid => "rigid".to_owned(),
        Stiffness::ShearModulus(g) => stiffnesses
            .iter()
            .find(|s| !s.0 && (s.1 - g).abs() <= 1e-9 * g.abs())
            .map(|s| s.2.clone())
            .unwrap_or_else(|| format!("{g}")),
    };
    if !names.contains(&chosen) {
        return Err(FieldError::new(
            "shear_modulus",
            format!(
                "the sweep has no cases at stiffness {chosen}; it has: {}",
                names.join(", ")
            ),
        ));
    }
    let picked: Vec<&CaseRow> = cases.iter().filter(|c| label_of(c) == chosen).collect();
    let agreement = ReferenceAgreement::of(picked.iter().copied());
    let mut reference_sources: Vec<String> = Vec::new();
    for src in picked.iter().filter_map(|c| c.reference_source.as_ref()) {
        if !reference_sources.contains(src) {
            reference_sources.push(src.clone());
        }
    }
    let v0 = sorted_unique(picked.iter().map(|c| c.v0).collect());
    let beta = sorted_unique(picked.iter().map(|c| c.beta).collect());
    let mut cells = vec![vec![None; v0.len()]; beta.len()];
    for c in picked {
        let i = beta.iter().position(|&b| b == c.beta).expect("beta is an axis value");
        let j = v0.iter().position(|&v| v == c.v0).expect("v0 is an axis value");
        let value = match (&c.metrics, metric) {
            (None, _) => Value::Null,
            (Some(m), Metric::Outcome) => Value::from(m.outcome.name()),
            (Some(m), other) => m.value(other.as_str()).map_or(Value::Null, Value::from),
        };
        let censored = metric == Metric::CollisionTime
            && c.metrics
                .as_ref()
                .is_some_and(|m| m.collision_time_censored && m.collision_time.is_some());
        cells[i][j] = Some(PhaseCell {
            case_id: c.id,
            state: c.state,
            value,
            censored,
            reference_outcome: c.reference_outcome,
            agrees_with_reference: c.agrees_with_reference,
        });
    }
    Ok(PhaseMap {
        sweep_id,
        sweep_name: sweep_name.to_owned(),
        metric,
        stiffness: chosen,
        stiffnesses: names,
        v0,
        beta,
        cells,
        reference_agreement: (agreement.with_reference > 0).then_some(agreement),
        reference_sources,
    })
}

/// Fill colours of the outcomes.
fn outcome_colour(o: &str) -> &'static str {
    match o {
        "skip" => "#2a9d8f",
        "transitional" => "#e9c46a",
        "sink" => "#264653",
        _ => "#dddddd",
    }
}

/// A perceptually ordered ramp (viridis, five stops) at t in [0, 1].
fn ramp(t: f64) -> String {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The colour scale's range: over the exact values, or over every value when all are
/// censored (a lower bound does not stretch the scale of the known ones).
fn numeric_range(map: &PhaseMap) -> Option<(f64, f64)> {
    let cells: Vec<&PhaseCell> = map.cells.iter().flatten().flatten().collect();
    let exact: Vec<f64> = cells
        .iter()
        .filter(|c| !c.censored)
        .filter_map(|c| c.value.as_f64())
        .collect();
    let vals = if exact.is_empty() {
        cells.iter().filter_map(|c| c.value.as_f64()).collect()
    } else {
        exact
    };
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo <= hi).then_some((lo, hi))
}

/// The text shown in a cell.
fn cell_text(map: &PhaseMap, cell: &PhaseCell) -> String {
    match &cell.value {
        Value::String(s) => s.clone(),
        Value::Number(n) => {
            let v = n.as_f64().unwrap_or(f64::NAN) * map.metric.scale();
            if cell.censored {
                format!(">= {v:.3}")
            } else {
                format!("{v:.3}")
            }
        }
        _ => cell.state.as_str().to_owned(),
    }
}

/// Colour of the frame of a cell whose outcome disagrees with its reference.
const DISAGREE: &str = "#d62828";

/// The second line of a cell with a reference outcome: a tick when the computed outcome
/// agrees, else the reference's outcome.
fn reference_note(cell: &PhaseCell) -> Option<String> {
    let r = cell.reference_outcome?;
    Some(match cell.agrees_with_reference {
        Some(true) => "✓ reference".to_owned(),
        Some(false) => format!("✗ ref: {}", r.name()),
        None => format!("ref: {}", r.name()),
    })
}

/// The map as a standalone SVG picture.
pub fn to_svg(map: &PhaseMap) -> String {
    let with_reference = map.reference_agreement.is_some();
    let (cw, ch) = (if with_reference { 112.0 } else { 78.0 }, 44.0);
    let (left, top) = (70.0, if with_reference { 82.0 } else { 64.0 });
    let ncol = map.v0.len().max(1) as f64;
    let nrow = map.beta.len().max(1) as f64;
    let title = format!("{} — {}", map.sweep_name, map.metric.label());
    let agreement = map.reference_agreement.and_then(|a| a.sentence());
    let any_censored = map.cells.iter().flatten().flatten().any(|c| c.censored);
    let any_disagree = map
        .cells
        .iter()
        .flatten()
        .flatten()
        .any(|c| c.agrees_with_reference == Some(false));
    // Wide enough for the grid, the title and the agreement line (about 8 px per character
    // at 14 px, 7 at 12 px).
    let width = (left + cw * ncol + 20.0)
        .max(20.0 + 8.0 * title.chars().count() as f64)
        .max(20.0 + 7.0 * agreement.as_ref().map_or(0, |a| a.chars().count() + 4) as f64)
        .max(if any_censored || any_disagree { 440.0 } else { 0.0 });
    let legend_y = top + ch * nrow + 46.0;
    let height = legend_y + if any_censored || any_disagree { 62.0 } else { 40.0 };
    let range = numeric_range(map);
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
    );
    // The hatching of censored values: dark diagonal strokes over the cell's colour.
    let _ = write!(
        s,
        r##"<defs><pattern id="censored" width="8" height="8" patternUnits="userSpaceOnUse" patternTransform="rotate(45)"><rect width="3" height="8" fill="#000000" fill-opacity="0.35"/></pattern></defs>"##
    );
    let _ = write!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    let _ = write!(
        s,
        r#"<text x="10" y="20" font-size="14" font-weight="bold">{}</text>"#,
        escape(&title)
    );
    let stiff = if map.stiffness == "rigid" {
        "rigid sphere".to_owned()
    } else {
        format!("shear modulus {} Pa", map.stiffness)
    };
    let _ = write!(s, r#"<text x="10" y="38">{}</text>"#, escape(&stiff));
    if let Some(a) = &agreement {
        let _ = write!(
            s,
            r#"<text id="reference-agreement" x="10" y="56" font-weight="bold">{}</text>"#,
            escape(a)
        );
        if !map.reference_sources.is_empty() {
            let _ = write!(
                s,
                r##"<text x="10" y="56" dx="{}" fill="#555555"><title>{}</title>(source)</text>"##,
                8.0 + 7.0 * a.chars().count() as f64,
                escape(&map.reference_sources.join("; "))
            );
        }
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">V0 (m/s)</text>"#,
        left + cw * ncol / 2.0,
        top - 22.0
    );
    let _ = write!(
        s,
        r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">beta (deg)</text>"#,
        top + ch * nrow / 2.0,
        top + ch * nrow / 2.0
    );
    for (j, v) in map.v0.iter().enumerate() {
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{v}</text>"#,
            left + cw * (j as f64 + 0.5),
            top - 6.0
        );
    }
    // Rows drawn with the largest angle on top.
    let nb = map.beta.len();
    for (i, b) in map.beta.iter().enumerate() {
        let y = top + ch * ((nb - 1 - i) as f64);
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{b}</text>"#,
            left - 6.0,
            y + ch / 2.0 + 4.0
        );
        for (j, cell) in map.cells[i].iter().enumerate() {
            let x = left + cw * j as f64;
            let Some(cell) = cell else {
                let _ = write!(
                    s,
                    r##"<rect x="{x}" y="{y}" width="{cw}" height="{ch}" fill="#f6f6f6" stroke="#ffffff"/>"##
                );
                continue;
            };
            let (fill, ink) = match (&cell.value, range) {
                (Value::String(o), _) => (
                    outcome_colour(o).to_owned(),
                    if o == "transitional" { "#000000" } else { "#ffffff" },
                ),
                (Value::Number(n), Some((lo, hi))) => {
                    let t = if hi > lo {
                        (n.as_f64().unwrap_or(lo) - lo) / (hi - lo)
                    } else {
                        0.5
                    };
                    (ramp(t), if t > 0.6 { "#000000" } else { "#ffffff" })
                }
                _ => ("#dddddd".to_owned(), "#333333"),
            };
            let mut tip = format!("case {}: {}", cell.case_id, cell.state.as_str());
            if cell.censored {
                tip.push_str("; still in contact when the run ended: t_c is a lower bound");
            }
            if let Some(r) = cell.reference_outcome {
                tip.push_str(&format!("; reference outcome {}", r.name()));
            }
            let _ = write!(
                s,
                r##"<rect x="{x}" y="{y}" width="{cw}" height="{ch}" fill="{fill}" stroke="#ffffff" stroke-width="2"><title>{}</title></rect>"##,
                escape(&tip)
            );
            if cell.censored {
                let _ = write!(
                    s,
                    r#"<rect class="censored" x="{x}" y="{y}" width="{cw}" height="{ch}" fill="url(#censored)"/>"#
                );
            }
            if map.metric == Metric::Outcome && cell.agrees_with_reference == Some(false) {
                let _ = write!(
                    s,
                    r#"<rect class="disagrees" x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{DISAGREE}" stroke-width="4"/>"#,
                    x + 3.0,
                    y + 3.0,
                    cw - 6.0,
                    ch - 6.0
                );
            }
            let note = (map.metric == Metric::Outcome).then(|| reference_note(cell)).flatten();
            let text_y = if note.is_some() {
                y + ch / 2.0 - 2.0
            } else {
                y + ch / 2.0 + 4.0
            };
            let _ = write!(
                s,
                r#"<text x="{}" y="{text_y}" text-anchor="middle" fill="{ink}">{}</text>"#,
                x + cw / 2.0,
                escape(&cell_text(map, cell))
            );
            if let Some(note) = note {
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" text-anchor="middle" font-size="10" fill="{ink}">{}</text>"#,
                    x + cw / 2.0,
                    text_y + 13.0,
                    escape(&note)
                );
            }
        }
    }
    if map.metric == Metric::Outcome {
        for (k, o) in ["skip", "transitional", "sink"].iter().enumerate() {
            let x = 10.0 + 120.0 * k as f64;
            let _ = write!(
                s,
                r#"<rect x="{x}" y="{}" width="14" height="14" fill="{}"/>"#,
                legend_y - 11.0,
                outcome_colour(o)
            );
            let _ = write!(s, r#"<text x="{}" y="{legend_y}">{o}</text>"#, x + 20.0);
        }
    } else if let Some((lo, hi)) = range {
        for k in 0..=20 {
            let _ = write!(
                s,
                r#"<rect x="{}" y="{}" width="8" height="14" fill="{}"/>"#,
                10.0 + 8.0 * k as f64,
                legend_y - 11.0,
                ramp(k as f64 / 20.0)
            );
        }
        let sc = map.metric.scale();
        let _ = write!(
            s,
            r#"<text x="190" y="{legend_y}">{:.3} … {:.3}</text>"#,
            lo * sc,
            hi * sc
        );
    }
    let second = legend_y + 22.0;
    if any_censored {
        let _ = write!(
            s,
            r##"<rect x="10" y="{}" width="14" height="14" fill="#888888"/><rect x="10" y="{}" width="14" height="14" fill="url(#censored)"/>"##,
            second - 11.0,
            second - 11.0
        );
        let _ = write!(
            s,
            r#"<text x="30" y="{second}">hatched: still in contact when the run ended, t_c &gt;= the value</text>"#
        );
    } else if map.metric == Metric::Outcome && any_disagree {
        let _ = write!(
            s,
            r#"<rect x="11" y="{}" width="12" height="12" fill="none" stroke="{DISAGREE}" stroke-width="3"/>"#,
            second - 10.0
        );
        let _ = write!(
            s,
            r#"<text x="30" y="{second}">red frame: the computed outcome disagrees with the reference</text>"#
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The map as CSV, one row per case drawn: `beta, v0, case_id, state, value` (SI units:
/// times in s), `censored` (the value is a lower bound), `reference_outcome`,
/// `agrees_with_reference`.
pub fn to_csv(map: &PhaseMap) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record([
        "beta",
        "v0",
        "case_id",
        "state",
        map.metric.as_str(),
        "censored",
        "reference_outcome",
        "agrees_with_reference",
    ]);
    for (i, row) in map.cells.iter().enumerate() {
        for (j, cell) in row.iter().enumerate() {
            let Some(c) = cell else { continue };
            let value = match &c.value {
                Value::String(t) => t.clone(),
                Value::Number(n) => n.to_string(),
                _ => String::new(),
            };
            let _ = w.write_record([
                format!("{}", map.beta[i]),
                format!("{}", map.v0[j]),
                c.case_id.to_string(),
                c.state.as_str().to_owned(),
                value,
                c.censored.to_string(),
                c.reference_outcome.map(|o| o.name().to_owned()).unwrap_or_default(),
                c.agrees_with_reference.map(|a| a.to_string()).unwrap_or_default(),
            ]);
        }
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The map as terminal text: one row per angle (largest on top), one column per speed.
pub fn to_text(map: &PhaseMap) -> String {
    let w = 13;
    let mut s = String::new();
    let stiff = if map.stiffness == "rigid" {
        "rigid sphere".to_owned()
    } else {
        format!("G = {} Pa", map.stiffness)
    };
    let _ = writeln!(s, "{} ({stiff})", map.metric.label());
    let _ = write!(s, "{:>10} |", "beta \\ V0");
    for v in &map.v0 {
        let _ = write!(s, "{:>w$}", format!("{v}"));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{}", "-".repeat(12 + w * map.v0.len()));
    for i in (0..map.beta.len()).rev() {
        let _ = write!(s, "{:>10} |", format!("{}", map.beta[i]));
        for cell in &map.cells[i] {
            let t = cell
                .as_ref()
                .map(|c| {
                    let t = cell_text(map, c).replace(">= ", ">=");
                    if map.metric == Metric::Outcome && c.agrees_with_reference == Some(false) {
                        format!("{t}*")
                    } else {
                        t
                    }
                })
                .unwrap_or_else(|| ".".into());
            let _ = write!(s, "{t:>w$}");
        }
        let _ = writeln!(s);
    }
    if map.cells.iter().flatten().flatten().any(|c| c.censored) {
        let _ = writeln!(s, ">=: still in contact when the run ended; t_c is at least the value");
    }
    if map.metric == Metric::Outcome
        && let Some(a) = map.reference_agreement.and_then(|a| a.sentence())
    {
        let disagree = map
            .cells
            .iter()
            .flatten()
            .flatten()
            .any(|c| c.agrees_with_reference == Some(false));
        let mark = if disagree { " (* marks a disagreeing case)" } else { "" };
        let _ = writeln!(s, "{a}{mark}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Metrics, Outcome};

    fn row(id: i64, v0: f64, beta: f64, g: Option<f64>, outcome: Option<Outcome>) -> CaseRow {
        CaseRow {
            id,
            sweep_id: 1,
            ordinal: id as u32,
            state: if outcome.is_some() {
                CaseState::Completed
            } else {
                CaseState::Queued
            },
            attempt: 1,
            v0,
            beta,
            shear_modulus: g,
            rigid: g.is_none(),
            input_hash: String::new(),
            reused: false,
            cancel_requested: false,
            worker: None,
            error: None,
            available_at: 0,
            started_at: None,
            finished_at: None,
            metrics: outcome.map(|o| Metrics {
                outcome: o,
                energy_ratio: Some(v0 / 100.0),
                collision_time: Some(0.005),
                collision_time_censored: false,
                deformation_time: None,
                exit_speed: None,
                exit_angle: None,
                max_aspect_ratio: None,
            }),
            wall_time: None,
            solver_version: None,
            reference_outcome: None,
            reference_source: None,
            agrees_with_reference: None,
        }
    }

    /// A censored collision time is marked, hatched and written as a lower bound; reference
    /// outcomes give the per-cell agreement and the count, and a disagreeing cell is framed.
    #[test]
    fn censored_times_and_reference_agreement() {
        let g = Some(89_170.0);
        let mut cases = vec![
            row(1, 10.0, 20.0, g, Some(Outcome::Skip)),
            row(2, 20.0, 20.0, g, Some(Outcome::Transitional)),
            row(3, 30.0, 20.0, g, None),
        ];
        if let Some(m) = cases[1].metrics.as_mut() {
            m.collision_time = Some(0.09995);
            m.collision_time_censored = true;
        }
        for (c, r, a) in [
            (0, Outcome::Skip, Some(true)),
            (1, Outcome::Sink, Some(false)),
            (2, Outcome::Sink, None),
        ] {
            cases[c].reference_outcome = Some(r);
            cases[c].reference_source = Some("Table 7".into());
            cases[c].agrees_with_reference = a;
        }
        let t = build(1, "t", &cases, Metric::CollisionTime, Stiffness::First).unwrap();
        let censored: Vec<bool> = t.cells[0].iter().map(|c| c.as_ref().unwrap().censored).collect();
        assert_eq!(censored, vec![false, true, false]);
        let svg = to_svg(&t);
        assert_eq!(svg.matches(r#"class="censored""#).count(), 1, "{svg}");
        assert!(svg.contains("&gt;= 99.950"), "{svg}");
        assert!(to_text(&t).contains(">=99.950"), "{}", to_text(&t));
        let csv = to_csv(&t);
        assert!(
            csv.lines().nth(2).unwrap().contains(",0.09995,true,sink,false"),
            "{csv}"
        );
        // Only the exact values span the colour scale.
        assert_eq!(numeric_range(&t), Some((0.005, 0.005)));

        let o = build(1, "t", &cases, Metric::Outcome, Stiffness::First).unwrap();
        let a = o.reference_agreement.unwrap();
        assert_eq!((a.with_reference, a.compared, a.agree), (3, 2, 1));
        assert_eq!(o.reference_sources, vec!["Table 7".to_owned()]);
        let svg = to_svg(&o);
        assert_eq!(svg.matches(r#"class="disagrees""#).count(), 1, "{svg}");
        assert!(svg.contains("1/2 agree with the reference"), "{svg}");
        assert!(svg.contains("✗ ref: sink"), "{svg}");
        let text = to_text(&o);
        assert!(text.contains("transitional*") && text.contains("1/2 agree"), "{text}");
        assert!(!svg.contains(r#"class="censored""#));
    }

    #[test]
    fn sparse_grid_and_stiffness_choice() {
        let g = Some(89_170.0);
        let cases = vec![
            row(1, 16.83, 20.0, g, Some(Outcome::Transitional)),
            row(2, 20.7, 20.0, g, Some(Outcome::Skip)),
            row(3, 20.7, 30.0, g, None),
            row(4, 12.7, 30.0, None, Some(Outcome::Sink)),
        ];
        // None chosen: the lowest modulus (rigid comes last).
        let first = build(1, "t", &cases, Metric::Outcome, Stiffness::First).unwrap();
        assert_eq!(first.stiffness, "89170");
        let e = build(1, "t", &cases, Metric::Outcome, Stiffness::ShearModulus(1e5)).unwrap_err();
        assert_eq!(e.field, "shear_modulus");
        let m = build(1, "t", &cases, Metric::Outcome, Stiffness::ShearModulus(89_170.0)).unwrap();
        assert_eq!(m.v0, vec![16.83, 20.7]);
        assert_eq!(m.beta, vec![20.0, 30.0]);
        assert_eq!(m.cells[0][0].as_ref().unwrap().value, Value::from("transitional"));
        assert_eq!(m.cells[1][1].as_ref().unwrap().value, Value::Null);
        assert!(m.cells[1][0].is_none());
        assert_eq!(m.stiffnesses, vec!["89170".to_owned(), "rigid".to_owned()]);
        let svg = to_svg(&m);
        assert!(svg.starts_with("<svg") && svg.contains("transitional") && svg.trim_end().ends_with("</svg>"));
        let text = to_text(&m);
        assert!(text.contains("skip") && text.contains("queued"), "{text}");
        let e = build(1, "t", &cases, Metric::Outcome, Stiffness::ShearModulus(1.0)).unwrap_err();
        assert!(e.message.contains("89170, rigid"), "{e}");
        let r = build(1, "t", &cases, Metric::EnergyRatio, Stiffness::Rigid).unwrap();
        assert_eq!(r.cells[0][0].as_ref().unwrap().value, Value::from(0.127));
        assert!(Metric::parse("nope").is_err());
        assert_eq!(Stiffness::parse(Some("rigid")).unwrap(), Stiffness::Rigid);
        assert!(Stiffness::parse(Some("-3")).is_err());
    }
}
