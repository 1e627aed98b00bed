//! Phase maps: one metric of a sweep's cases on a grid of impact speed V0 (columns) by
//! angle beta (rows) at one stiffness, as JSON, as an SVG picture and as terminal text.
//!
//! The axes are the distinct V0 and beta values of the sweep's cases at that stiffness, in
//! increasing order; a sweep that is not a full grid (the seed's Table 7, where each angle
//! has its own speeds) leaves empty cells. A cell holds the case's id and state, and the
//! metric once the case is completed.
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use utoipa::ToSchema;

use crate::lease::CaseState;
use crate::model::{FieldError, stiffness_label};
use crate::store::CaseRow;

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
    let v0 = sorted_unique(picked.iter().map(|c| c.v0).collect());
    let beta = sorted_unique(picked.iter().map(|c| c.beta).collect());
    let mut cells = vec![vec![None; v0.len()]; beta.len()];
    for c in picked {
        let i = beta.iter().position(|&b| b == c.beta).expect("beta is an axis value");
        let j = v0.iter().position(|&v| v == c.v0).expect("v0 is an axis value");
        let value = match (&c.metrics, metric) {
            (None, _) => Value::Null,
            (Some(m), Metric::Outcome) => Value::from(m.outcome.as_str()),
            (Some(m), other) => m.value(other.as_str()).map_or(Value::Null, Value::from),
        };
        cells[i][j] = Some(PhaseCell {
            case_id: c.id,
            state: c.state,
            value,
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

fn numeric_range(map: &PhaseMap) -> Option<(f64, f64)> {
    let vals: Vec<f64> = map
        .cells
        .iter()
        .flatten()
        .flatten()
        .filter_map(|c| c.value.as_f64())
        .collect();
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
            format!("{v:.3}")
        }
        _ => cell.state.as_str().to_owned(),
    }
}

/// The map as a standalone SVG picture.
pub fn to_svg(map: &PhaseMap) -> String {
    let (cw, ch) = (78.0, 44.0);
    let (left, top) = (70.0, 64.0);
    let ncol = map.v0.len().max(1) as f64;
    let nrow = map.beta.len().max(1) as f64;
    let title = format!("{} — {}", map.sweep_name, map.metric.label());
    // Wide enough for the grid and for the title (about 8 px per character at 14 px).
    let width = (left + cw * ncol + 20.0).max(20.0 + 8.0 * title.chars().count() as f64);
    let legend_y = top + ch * nrow + 46.0;
    let height = legend_y + 40.0;
    let range = numeric_range(map);
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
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
            let _ = write!(
                s,
                r##"<rect x="{x}" y="{y}" width="{cw}" height="{ch}" fill="{fill}" stroke="#ffffff" stroke-width="2"><title>case {}: {}</title></rect>"##,
                cell.case_id,
                cell.state.as_str()
            );
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle" fill="{ink}">{}</text>"#,
                x + cw / 2.0,
                y + ch / 2.0 + 4.0,
                escape(&cell_text(map, cell))
            );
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
    s.push_str("</svg>\n");
    s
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
            let t = cell.as_ref().map(|c| cell_text(map, c)).unwrap_or_else(|| ".".into());
            let _ = write!(s, "{t:>w$}");
        }
        let _ = writeln!(s);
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
                deformation_time: None,
                exit_speed: None,
                exit_angle: None,
                max_aspect_ratio: None,
            }),
            wall_time: None,
            solver_version: None,
        }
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
