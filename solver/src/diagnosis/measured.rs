//! The measured-data format: one CSV row per filmed impact (documented in
//! `data/measured/README.md`).
//!
//! Columns (SI units, angles in degrees): `v0` (m/s), `beta` (deg below horizontal),
//! optional `v0_sigma` (m/s, the standard uncertainty of the recorded speed; blank = 3 % of
//! V0, the seed's camera figure), optional `beta_sigma` (deg; blank = 0, the angle taken as
//! exact), optional `shear_modulus` (Pa, long-term; blank = the scenario's), then observables
//! `outcome` (skip | transitional | sink), `collision_time` (s), `deformation_time` (s),
//! `exit_speed` (m/s), `exit_angle` (deg), `max_aspect_ratio` (-), each with a `_sigma`
//! column (the standard uncertainty; for `outcome_sigma`, the probability that the recorded
//! outcome is wrong, default 0.05). Any observable may be blank; a value needs its sigma.
//! Lines starting with `#` are comments.
use std::fmt::Write as _;

use crate::metrics::{Outcome, Summary};

/// A continuous observable of an impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Observable {
    /// Collision time t_c (s).
    CollisionTime,
    /// Deformation time t_d (s).
    DeformationTime,
    /// Exit speed (m/s).
    ExitSpeed,
    /// Exit angle (deg).
    ExitAngle,
    /// Maximum aspect ratio (-).
    MaxAspectRatio,
}

impl Observable {
    /// Every continuous observable, in column order.
    pub const ALL: [Observable; 5] = [
        Self::CollisionTime,
        Self::DeformationTime,
        Self::ExitSpeed,
        Self::ExitAngle,
        Self::MaxAspectRatio,
    ];

    /// The column name.
    pub fn name(self) -> &'static str {
        match self {
            Self::CollisionTime => "collision_time",
            Self::DeformationTime => "deformation_time",
            Self::ExitSpeed => "exit_speed",
            Self::ExitAngle => "exit_angle",
            Self::MaxAspectRatio => "max_aspect_ratio",
        }
    }

    /// The unit, for reports.
    pub fn unit(self) -> &'static str {
        match self {
            Self::CollisionTime | Self::DeformationTime => "s",
            Self::ExitSpeed => "m/s",
            Self::ExitAngle => "deg",
            Self::MaxAspectRatio => "-",
        }
    }

    /// The observable's value in a model summary.
    pub fn of(self, s: &Summary) -> Option<f64> {
        match self {
            Self::CollisionTime => Some(s.collision_time),
            Self::DeformationTime => s.deformation_time,
            Self::ExitSpeed => Some(s.exit_speed),
            Self::ExitAngle => Some(s.exit_angle),
            Self::MaxAspectRatio => Some(s.max_aspect_ratio),
        }
    }
}

/// A value with its standard uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Measurement {
    /// Value (SI, angles in degrees).
    pub value: f64,
    /// Standard uncertainty (same unit, > 0).
    pub sigma: f64,
}

/// One measured impact.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeasuredImpact {
    /// Line in the file (1-based), for messages.
    pub line: usize,
    /// Recorded impact speed (m/s).
    pub v0: f64,
    /// Impact angle (deg below the horizontal).
    pub beta: f64,
    /// Standard uncertainty of the recorded V0 (m/s), if the file gives it (else
    /// [`DEFAULT_V0_REL`] x V0, see [`MeasuredImpact::v0_sigma`]).
    #[serde(default)]
    pub v0_sigma: Option<f64>,
    /// Standard uncertainty of the recorded beta (deg), if the file gives it (else 0).
    #[serde(default)]
    pub beta_sigma: Option<f64>,
    /// Long-term shear modulus of the sphere (Pa), if given.
    pub shear_modulus: Option<f64>,
    /// Recorded outcome.
    pub outcome: Option<Outcome>,
    /// Probability that the recorded outcome is wrong.
    pub outcome_sigma: f64,
    /// The continuous observables, in [`Observable::ALL`] order.
    pub values: [Option<Measurement>; 5],
}

/// Relative standard uncertainty of a recorded V0 when the file gives none: the seed's
/// +-3 % (section 6), read as one standard uncertainty.
pub const DEFAULT_V0_REL: f64 = 0.03;

impl MeasuredImpact {
    /// Standard uncertainty of the recorded V0 (m/s): the `v0_sigma` column, else 3 % of V0.
    pub fn v0_sigma(&self) -> f64 {
        self.v0_sigma.unwrap_or(DEFAULT_V0_REL * self.v0)
    }

    /// Standard uncertainty of the recorded beta (deg): the `beta_sigma` column, else 0.
    pub fn beta_sigma(&self) -> f64 {
        self.beta_sigma.unwrap_or(0.0)
    }

    /// The measurement of `obs`, if recorded.
    pub fn get(&self, obs: Observable) -> Option<Measurement> {
        self.values[Observable::ALL.iter().position(|o| *o == obs).expect("listed")]
    }
}

/// A bad measured-data file: the line, the column and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: line {line}, column `{column}`: {reason}")]
pub struct MeasuredDataError {
    /// File name or a label.
    pub source_name: String,
    /// 1-based line.
    pub line: usize,
    /// Column name (or `-` for the row as a whole).
    pub column: String,
    /// What is wrong.
    pub reason: String,
}

/// A set of measured impacts.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct MeasuredData {
    /// The impacts, in file order.
    pub impacts: Vec<MeasuredImpact>,
}

const DEFAULT_OUTCOME_SIGMA: f64 = 0.05;

impl MeasuredData {
    /// Reads a file.
    pub fn from_path(path: &std::path::Path) -> Result<Self, MeasuredDataError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| MeasuredDataError {
            source_name: name.clone(),
            line: 0,
            column: "-".into(),
            reason: format!("cannot read: {e}"),
        })?;
        Self::from_csv_str(&text, &name)
    }

    /// Parses CSV text; `source_name` labels errors.
    pub fn from_csv_str(text: &str, source_name: &str) -> Result<Self, MeasuredDataError> {
        let err = |line: usize, column: &str, reason: String| MeasuredDataError {
            source_name: source_name.to_string(),
            line,
            column: column.to_string(),
            reason,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (header_idx, header) = lines.next().ok_or_else(|| err(1, "-", "no header line".into()))?;
        let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
        let mut known: Vec<String> = vec![
            "v0".into(),
            "beta".into(),
            "v0_sigma".into(),
            "beta_sigma".into(),
            "shear_modulus".into(),
            "outcome".into(),
            "outcome_sigma".into(),
        ];
        for o in Observable::ALL {
            known.push(o.name().into());
            known.push(format!("{}_sigma", o.name()));
        }
        for c in &columns {
            if !known.contains(c) {
                return Err(err(
                    header_idx + 1,
                    c,
                    format!("unknown column; expected some of {}", known.join(", ")),
                ));
            }
        }
        for required in ["v0", "beta"] {
            if !columns.iter().any(|c| c == required) {
                return Err(err(header_idx + 1, required, "required column is missing".into()));
            }
        }
        for o in Observable::ALL {
            let has_v = columns.iter().any(|c| c == o.name());
            let has_s = columns.iter().any(|c| *c == format!("{}_sigma", o.name()));
            if has_v != has_s {
                return Err(err(
                    header_idx + 1,
                    o.name(),
                    "a value column needs its `_sigma` column and vice versa".into(),
                ));
            }
        }
        let col = |name: &str| columns.iter().position(|c| c == name);
        let mut impacts = Vec::new();
        for (idx, line) in lines {
            let lineno = idx + 1;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != columns.len() {
                return Err(err(
                    lineno,
                    "-",
                    format!("{} fields, the header has {}", cells.len(), columns.len()),
                ));
            }
            let number = |name: &str| -> Result<Option<f64>, MeasuredDataError> {
                let Some(i) = col(name) else { return Ok(None) };
                let cell = cells[i];
                if cell.is_empty() {
                    return Ok(None);
                }
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(lineno, name, format!("`{cell}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(lineno, name, format!("`{cell}` is not finite")));
                }
                Ok(Some(v))
            };
            let v0 = number("v0")?.ok_or_else(|| err(lineno, "v0", "required value is blank".into()))?;
            if !(0.0..=200.0).contains(&v0) || v0 == 0.0 {
                return Err(err(lineno, "v0", format!("{v0} m/s is outside (0, 200]")));
            }
            let beta = number("beta")?.ok_or_else(|| err(lineno, "beta", "required value is blank".into()))?;
            if !(-90.0..=90.0).contains(&beta) {
                return Err(err(lineno, "beta", format!("{beta} deg is outside [-90, 90]")));
            }
            let v0_sigma = number("v0_sigma")?;
            if let Some(s) = v0_sigma
                && !(s > 0.0 && s < v0)
            {
                return Err(err(
                    lineno,
                    "v0_sigma",
                    format!("{s} m/s must be positive and below V0 ({v0} m/s)"),
                ));
            }
            let beta_sigma = number("beta_sigma")?;
            if let Some(s) = beta_sigma
                && !(0.0..=30.0).contains(&s)
            {
                return Err(err(lineno, "beta_sigma", format!("{s} deg is outside [0, 30]")));
            }
            let shear_modulus = number("shear_modulus")?;
            if let Some(g) = shear_modulus
                && g <= 0.0
            {
                return Err(err(lineno, "shear_modulus", format!("{g} Pa must be positive")));
            }
            let outcome = match col("outcome").map(|i| cells[i]) {
                None | Some("") => None,
                Some(text) => Some(Outcome::parse(text).ok_or_else(|| {
                    err(
                        lineno,
                        "outcome",
                        format!("`{text}` is not one of skip, transitional, sink"),
                    )
                })?),
            };
            let outcome_sigma = number("outcome_sigma")?.unwrap_or(DEFAULT_OUTCOME_SIGMA);
            if !(outcome_sigma > 0.0 && outcome_sigma < 1.0) {
                return Err(err(
                    lineno,
                    "outcome_sigma",
                    format!("{outcome_sigma} must be a probability in (0, 1)"),
                ));
            }
            let mut values = [None; 5];
            for (k, o) in Observable::ALL.iter().enumerate() {
                let sigma_name = format!("{}_sigma", o.name());
                match (number(o.name())?, number(&sigma_name)?) {
                    (Some(value), Some(sigma)) => {
                        if sigma <= 0.0 {
                            return Err(err(lineno, &sigma_name, format!("{sigma} must be positive")));
                        }
                        values[k] = Some(Measurement { value, sigma });
                    }
                    (Some(_), None) => return Err(err(lineno, &sigma_name, "a value needs its uncertainty".into())),
                    (None, _) => {}
                }
            }
            impacts.push(MeasuredImpact {
                line: lineno,
                v0,
                beta,
                v0_sigma,
                beta_sigma,
                shear_modulus,
                outcome,
                outcome_sigma,
                values,
            });
        }
        if impacts.is_empty() {
            return Err(err(header_idx + 1, "-", "no data rows".into()));
        }
        Ok(Self { impacts })
    }

    /// The data as CSV in the documented format (every column present; `v0_sigma` and
    /// `beta_sigma` only when some impact gives them).
    pub fn to_csv(&self) -> String {
        let conditions = self
            .impacts
            .iter()
            .any(|m| m.v0_sigma.is_some() || m.beta_sigma.is_some());
        let mut out = String::from("v0,beta,");
        if conditions {
            out.push_str("v0_sigma,beta_sigma,");
        }
        out.push_str("shear_modulus,outcome,outcome_sigma");
        for o in Observable::ALL {
            let _ = write!(out, ",{0},{0}_sigma", o.name());
        }
        out.push('\n');
        for m in &self.impacts {
            let _ = write!(out, "{},{},", m.v0, m.beta);
            if conditions {
                let cell = |v: Option<f64>| v.map(|x| format!("{x:.4e}")).unwrap_or_default();
                let _ = write!(out, "{},{},", cell(m.v0_sigma), cell(m.beta_sigma));
            }
            if let Some(g) = m.shear_modulus {
                let _ = write!(out, "{g}");
            }
            let _ = write!(
                out,
                ",{},{}",
                m.outcome.map(Outcome::name).unwrap_or(""),
                m.outcome_sigma
            );
            for v in &m.values {
                match v {
                    Some(v) => {
                        let _ = write!(out, ",{:.6e},{:.3e}", v.value, v.sigma);
                    }
                    None => out.push_str(",,"),
                }
            }
            out.push('\n');
        }
        out
    }
}
