//! A design study: throws of every combination of ball-design and throw axes, ranked by a
//! metric (`skip_count` or `range`), with phase maps over any two axes.
//!
//! ```toml
//! name = "design-study-rom"
//! metric = "skip_count"            # or "range"; ties broken by the other
//! include_solid = true             # also the solid ball at every throw/shell point
//! [scenario]                       # overrides of the default scenario (model: always ROM)
//! [throw]                          # crate::throw::ThrowSpec fields
//! max_skips = 100
//! [axes]                           # each a list; absent axes keep the scenario's value
//! v0 = [15.0, 25.0]                # m/s
//! beta = [5.0, 10.0]               # deg below the horizontal
//! spin = [0.0, 100.0]              # rad/s about z (positive: backspin)
//! shear_modulus = [89170.0]        # Pa, the shell (or whole ball's) long-term modulus
//! wall_thickness = [0.003, 0.006]  # m: hollow balls, or
//! core_radius = [0.01, 0.015]      # m: cored balls, with
//! core_shear_modulus = [1.0e6]     # Pa (an elastomer core), or absent: a rigid core
//! core_density = [1050.0, 7800.0]  # kg/m^3
//! ```
//!
//! `wall_thickness` and `core_radius` cannot both be given (a ball is hollow or cored).
//! Every case is one [`super::throw`]; cases run in parallel on the rayon pool, results in
//! case order.
use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ThrowEnd, ThrowSpec, throw};
use crate::run::{RunControl, RunError};
use crate::scenario::{BallGeometry, CoreMaterial, ModelKind, Scenario, ScenarioError};

/// The axes of a study; each absent or a non-empty list.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudyAxes {
    /// Release speed V0 (m/s).
    pub v0: Vec<f64>,
    /// Release angle below the horizontal (deg).
    pub beta: Vec<f64>,
    /// Spin about z (rad/s).
    pub spin: Vec<f64>,
    /// Long-term shear modulus of the shell (or the solid ball) (Pa).
    pub shear_modulus: Vec<f64>,
    /// Wall thickness of a hollow ball (m).
    pub wall_thickness: Vec<f64>,
    /// Core radius of a cored ball (m).
    pub core_radius: Vec<f64>,
    /// Long-term shear modulus of an elastomer core (Pa); absent: a rigid core.
    pub core_shear_modulus: Vec<f64>,
    /// Core density (kg/m^3).
    pub core_density: Vec<f64>,
}

/// The names of the axes, in the order of [`StudyCase::values`].
pub const AXES: [&str; 8] = [
    "v0",
    "beta",
    "spin",
    "shear_modulus",
    "wall_thickness",
    "core_radius",
    "core_shear_modulus",
    "core_density",
];

/// A study definition (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignStudy {
    /// A name for people.
    pub name: String,
    /// The ranking metric: `skip_count` or `range`.
    #[serde(default = "default_metric")]
    pub metric: String,
    /// Also throw the solid ball at every throw and shell-modulus point.
    #[serde(default)]
    pub include_solid: bool,
    /// Overrides of the default scenario (a scenario file's keys).
    #[serde(default)]
    pub scenario: serde_json::Map<String, serde_json::Value>,
    /// How each throw is followed.
    #[serde(default)]
    pub throw: ThrowSpec,
    /// The axes.
    #[serde(default)]
    pub axes: StudyAxes,
}

fn default_metric() -> String {
    "skip_count".into()
}

/// One case of a study: the axis values (NaN where the axis does not apply) and the scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyCase {
    /// Values in the order of [`AXES`]; NaN (null in JSON) where not applicable.
    pub values: Vec<Option<f64>>,
    /// `solid`, `hollow` or `cored`.
    pub geometry: String,
    /// The scenario thrown.
    pub scenario: Scenario,
}

/// The result of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRow {
    /// The case.
    pub case: StudyCase,
    /// Number of skips.
    pub skip_count: usize,
    /// Range (m).
    pub range: f64,
    /// Energy left at the end over the release energy (-).
    pub energy_left: f64,
    /// Why the throw ended.
    pub end: ThrowEnd,
}

/// A study's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyReport {
    /// The definition.
    pub study: DesignStudy,
    /// Every case, in case order.
    pub rows: Vec<StudyRow>,
    /// Wall-clock time (s).
    pub wall_time: f64,
}

fn invalid(field: &str, value: f64, reason: &str) -> RunError {
    RunError::Scenario(ScenarioError::Invalid {
        field: field.into(),
        value,
        reason: reason.into(),
    })
}

impl DesignStudy {
    /// Parses TOML; unknown fields name themselves.
    pub fn from_toml_str(text: &str) -> Result<Self, RunError> {
        toml::from_str(text).map_err(|e| RunError::Scenario(ScenarioError::Parse(e.to_string())))
    }

    /// The cases, every combination of the axes (v0-major in [`AXES`] order), each scenario
    /// validated (the error names the axis field and the value).
    pub fn cases(&self) -> Result<Vec<StudyCase>, RunError> {
        if self.metric != "skip_count" && self.metric != "range" {
            return Err(invalid("metric", f64::NAN, "must be `skip_count` or `range`"));
        }
        self.throw.validate()?;
        let a = &self.axes;
        if !a.wall_thickness.is_empty() && !a.core_radius.is_empty() {
            return Err(invalid(
                "axes.core_radius",
                a.core_radius[0],
                "a ball is hollow (axes.wall_thickness) or cored, not both",
            ));
        }
        if a.core_radius.is_empty() && (!a.core_shear_modulus.is_empty() || !a.core_density.is_empty()) {
            return Err(invalid(
                "axes.core_radius",
                f64::NAN,
                "core_shear_modulus and core_density need core radii",
            ));
        }
        if !a.core_radius.is_empty() && a.core_density.is_empty() {
            return Err(invalid(
                "axes.core_density",
                f64::NAN,
                "a cored ball needs core densities",
            ));
        }
        let mut base =
            Scenario::from_overrides(&serde_json::Value::Object(self.scenario.clone())).map_err(RunError::Scenario)?;
        base.model = ModelKind::Rom;
        let list = |v: &Vec<f64>| {
            if v.is_empty() {
                vec![None]
            } else {
                v.iter().map(|&x| Some(x)).collect()
            }
        };
        // Geometry variants: (wall, core radius, core G, core density).
        let mut geometries: Vec<[Option<f64>; 4]> = Vec::new();
        if self.include_solid || (a.wall_thickness.is_empty() && a.core_radius.is_empty()) {
            geometries.push([None; 4]);
        }
        for &w in &a.wall_thickness {
            geometries.push([Some(w), None, None, None]);
        }
        for &rc in &a.core_radius {
            for gc in list(&a.core_shear_modulus) {
                for &dc in &a.core_density {
                    geometries.push([None, Some(rc), gc, Some(dc)]);
                }
            }
        }
        let mut cases = Vec::new();
        for v0 in list(&a.v0) {
            for beta in list(&a.beta) {
                for spin in list(&a.spin) {
                    for g in list(&a.shear_modulus) {
                        for geo in &geometries {
                            let mut s = base.clone();
                            if let Some(v) = v0 {
                                s.impact.v0 = v;
                            }
                            if let Some(v) = beta {
                                s.impact.beta = v;
                            }
                            if let Some(v) = spin {
                                s.impact.spin = v;
                            }
                            if let Some(v) = g {
                                s.sphere.shear_modulus = v;
                            }
                            s.sphere.geometry = match *geo {
                                [Some(w), ..] => BallGeometry::Hollow {
                                    wall_thickness: w,
                                    cavity_pressure: crate::fem::cavity::STANDARD_ATMOSPHERE,
                                },
                                [None, Some(rc), gc, Some(dc)] => BallGeometry::Cored {
                                    core_radius: rc,
                                    core: match gc {
                                        Some(gc) => CoreMaterial::Elastomer {
                                            shear_modulus: gc,
                                            density: dc,
                                        },
                                        None => CoreMaterial::Rigid { density: dc },
                                    },
                                },
                                _ => BallGeometry::Solid,
                            };
                            s.validate().map_err(|e| {
                                let at = format!("v0 {v0:?} beta {beta:?} spin {spin:?} G {g:?} geometry {geo:?}");
                                match e {
                                    ScenarioError::Invalid { field, value, reason } => {
                                        RunError::Scenario(ScenarioError::Invalid {
                                            field: format!("axes ({field})"),
                                            value,
                                            reason: format!("{reason} (at {at})"),
                                        })
                                    }
                                    other => RunError::Scenario(other),
                                }
                            })?;
                            let values = vec![v0, beta, spin, g, geo[0], geo[1], geo[2], geo[3]];
                            cases.push(StudyCase {
                                values,
                                geometry: s.sphere.geometry.name().into(),
                                scenario: s,
                            });
                        }
                    }
                }
            }
        }
        if cases.len() > 100_000 {
            return Err(invalid("axes", cases.len() as f64, "more than 100000 cases"));
        }
        Ok(cases)
    }

    /// Throws every case (in parallel) and collects the rows in case order.
    pub fn run(&self, control: &RunControl) -> Result<StudyReport, RunError> {
        let started = std::time::Instant::now();
        let cases = self.cases()?;
        let rows: Result<Vec<StudyRow>, RunError> = cases
            .into_par_iter()
            .map(|case| {
                let t = throw(&case.scenario, &self.throw, control)?;
                Ok(StudyRow {
                    skip_count: t.skip_count,
                    range: t.range,
                    energy_left: t.energy_left,
                    end: t.end,
                    case,
                })
            })
            .collect();
        Ok(StudyReport {
            study: self.clone(),
            rows: rows?,
            wall_time: started.elapsed().as_secs_f64(),
        })
    }
}

impl StudyRow {
    /// The value of `metric` (`skip_count` or `range`).
    pub fn metric(&self, metric: &str) -> f64 {
        if metric == "range" {
            self.range
        } else {
            self.skip_count as f64
        }
    }
}

impl StudyReport {
    /// Row indices best first: by the study's metric, then the other one, then case order.
    pub fn ranking(&self) -> Vec<usize> {
        let m = self.study.metric.as_str();
        let other = if m == "range" { "skip_count" } else { "range" };
        let mut idx: Vec<usize> = (0..self.rows.len()).collect();
        idx.sort_by(|&a, &b| {
            let (ra, rb) = (&self.rows[a], &self.rows[b]);
            rb.metric(m)
                .total_cmp(&ra.metric(m))
                .then(rb.metric(other).total_cmp(&ra.metric(other)))
                .then(a.cmp(&b))
        });
        idx
    }

    /// The axes that vary in this study (more than one value).
    pub fn varying_axes(&self) -> Vec<usize> {
        (0..AXES.len())
            .filter(|&k| {
                let mut seen: Vec<u64> = self
                    .rows
                    .iter()
                    .map(|r| r.case.values[k].map_or(u64::MAX, f64::to_bits))
                    .collect();
                seen.sort_unstable();
                seen.dedup();
                seen.len() > 1
            })
            .collect()
    }

    /// The ranked table as text: the top `n` rows with the varying axes and the metrics.
    pub fn ranking_table(&self, n: usize) -> String {
        let axes = self.varying_axes();
        let mut out = format!("rank  {:<8}", "geometry");
        for &k in &axes {
            out.push_str(&format!(" {:>18}", AXES[k]));
        }
        out.push_str("  skips  range (m)  energy left  end\n");
        for (rank, &i) in self.ranking().iter().take(n).enumerate() {
            let r = &self.rows[i];
            out.push_str(&format!("{:>4}  {:<8}", rank + 1, r.case.geometry));
            for &k in &axes {
                out.push_str(&format!(
                    " {:>18}",
                    r.case.values[k].map_or("-".to_string(), |v| format!("{v}"))
                ));
            }
            out.push_str(&format!(
                "  {:>5}  {:>9.2}  {:>10.1} %  {:?}\n",
                r.skip_count,
                r.range,
                100.0 * r.energy_left,
                r.end
            ));
        }
        out
    }

    /// The ranked rows as CSV (all rows, best first).
    pub fn ranking_csv(&self) -> String {
        let mut out = String::from("rank,geometry,");
        out.push_str(&AXES.join(","));
        out.push_str(",skip_count,range_m,energy_left,end\n");
        for (rank, &i) in self.ranking().iter().enumerate() {
            let r = &self.rows[i];
            out.push_str(&format!("{},{},", rank + 1, r.case.geometry));
            for v in &r.case.values {
                out.push_str(&v.map_or(String::new(), |v| v.to_string()));
                out.push(',');
            }
            out.push_str(&format!("{},{},{},{:?}\n", r.skip_count, r.range, r.energy_left, r.end));
        }
        out
    }

    /// A phase map of the study's metric over axes `x` and `y` (names of [`AXES`]): each cell
    /// the best value over the other axes, as an SVG heat map with the values written in.
    pub fn phase_map_svg(&self, x: &str, y: &str) -> Result<String, RunError> {
        let find = |name: &str, field: &str| {
            AXES.iter()
                .position(|a| *a == name)
                .ok_or_else(|| invalid(field, f64::NAN, "not an axis name (see the study docs)"))
        };
        let (kx, ky) = (find(x, "phase_map.x")?, find(y, "phase_map.y")?);
        let m = self.study.metric.as_str();
        let points: Vec<(f64, f64, f64)> = self
            .rows
            .iter()
            .map(|r| {
                (
                    r.case.values[kx].unwrap_or(0.0),
                    r.case.values[ky].unwrap_or(0.0),
                    r.metric(m),
                )
            })
            .collect();
        let title = format!(
            "{}: best {m} over the other axes ({x} across, {y} down)",
            self.study.name
        );
        Ok(heat_map_svg(&title, &points))
    }
}

/// The values of the study's axes ([`AXES`] order) that a scenario has: speed, angle, spin,
/// the shell's modulus (`None` for a rigid ball), the wall of a hollow ball, and the core's
/// radius, modulus (`None` for a rigid core) and density of a cored one (`None` where the
/// geometry has no such value).
pub fn axis_values(s: &Scenario) -> [Option<f64>; 8] {
    let sp = &s.sphere;
    let shell = (!sp.rigid).then_some(sp.shear_modulus);
    let mut v = [
        Some(s.impact.v0),
        Some(s.impact.beta),
        Some(s.impact.spin),
        shell,
        None,
        None,
        None,
        None,
    ];
    match sp.geometry {
        BallGeometry::Solid => {}
        BallGeometry::Hollow { wall_thickness, .. } => v[4] = Some(wall_thickness),
        BallGeometry::Cored { core_radius, core } => {
            v[5] = Some(core_radius);
            v[6] = match core {
                CoreMaterial::Elastomer { shear_modulus, .. } => Some(shear_modulus),
                CoreMaterial::Rigid { .. } => None,
            };
            v[7] = Some(core.density());
        }
    }
    v
}

/// A heat map of `(x, y, value)` points as SVG: one cell per distinct (x, y) pair holding
/// the largest value of its points, written in; shaded by value over the largest.
pub fn heat_map_svg(title: &str, points: &[(f64, f64, f64)]) -> String {
    let uniq = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let xs = uniq(points.iter().map(|p| p.0).collect());
    let ys = uniq(points.iter().map(|p| p.1).collect());
    let mut cells: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    for &(vx, vy, value) in points {
        let i = xs.iter().position(|&v| v == vx).unwrap_or(0);
        let j = ys.iter().position(|&v| v == vy).unwrap_or(0);
        let e = cells.entry((i, j)).or_insert(f64::NEG_INFINITY);
        *e = e.max(value);
    }
    let best = cells.values().copied().fold(0.0_f64, f64::max).max(1e-9);
    let (cw, ch, pad) = (70.0, 36.0, 90.0);
    let (w, h) = (pad + cw * xs.len() as f64 + 20.0, pad + ch * ys.len() as f64 + 40.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    );
    s.push_str(&format!(
        "<text x=\"10\" y=\"18\" font-size=\"13\">{}</text>\n",
        title.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
    ));
    for (i, &vx) in xs.iter().enumerate() {
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{vx}</text>\n",
            pad + cw * (i as f64 + 0.5),
            pad - 8.0
        ));
    }
    for (j, &vy) in ys.iter().enumerate() {
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{vy}</text>\n",
            pad - 8.0,
            pad + ch * (j as f64 + 0.6)
        ));
        for i in 0..xs.len() {
            let v = cells.get(&(i, j)).copied();
            let (fill, text) = match v {
                Some(v) => {
                    let f = (v / best).clamp(0.0, 1.0);
                    let shade = (255.0 * (1.0 - 0.8 * f)) as u8;
                    let text = if v.fract() == 0.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.3}")
                    };
                    (format!("rgb({shade},{shade},255)"), text)
                }
                None => ("#eeeeee".to_string(), "-".to_string()),
            };
            let (px, py) = (pad + cw * i as f64, pad + ch * j as f64);
            s.push_str(&format!(
                "<rect x=\"{px:.1}\" y=\"{py:.1}\" width=\"{cw}\" height=\"{ch}\" fill=\"{fill}\" stroke=\"white\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{text}</text>\n",
                px + cw / 2.0,
                py + ch * 0.6
            ));
        }
    }
    s.push_str("</svg>\n");
    s
}
