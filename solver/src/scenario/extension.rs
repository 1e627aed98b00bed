//! Model extensions: named physical effects the baseline model lacks (docs/model/design.md section 7),
//! each with a few parameters. An extension is a transformation of the scenario, so every
//! model (CEL and ROM), every run, scenario file and sweep uses them through one mechanism:
//! [`super::Scenario::effective`].
//!
//! On the command line: `NAME:param=value,param=value`, e.g. `fast_relaxation:g=0.3,tau=0.002`.
use serde::{Deserialize, Serialize};

use super::error::check_range;
use super::{CouplingKind, Friction, LawSpec, Scenario, ScenarioError};
use crate::material::PronyTerm;

/// One extension with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "snake_case", deny_unknown_fields)]
pub enum Extension {
    /// A Prony term faster than the relaxation test could resolve (its 10.1 ms ramp limits
    /// it to about 99 Hz, seed section 4.2): relative modulus `g` (of the instantaneous
    /// modulus, -) and time `tau` (s). The long-term modulus is kept; the existing g_i are
    /// scaled by (1 - g) so they keep their share of the instantaneous modulus.
    FastRelaxation {
        /// g (-), in (0, 0.9).
        g: f64,
        /// tau (s), in [1e-5, 1].
        tau: f64,
    },
    /// Ogden behaviour with the same small-strain modulus (seed section 4.1): exponent
    /// `alpha` (neo-Hookean is alpha = 2).
    StrainStiffening {
        /// alpha (-), in [0.5, 12].
        alpha: f64,
    },
    /// Coulomb friction with coefficient `mu` at the sphere-water interface (seed 8.1).
    InterfaceFriction {
        /// mu (-), in [0, 2].
        mu: f64,
    },
    /// A different Poisson's ratio of the elastomer (seed 4.3: 0.475 was Abaqus' default).
    Compressibility {
        /// nu (-), in [0.3, 0.4999].
        poisson_ratio: f64,
    },
    /// The recorded V0 is `scale` times the true one (camera calibration, seed section 6:
    /// +-3 %): the physics runs at V0 / scale.
    ImpactSpeedBias {
        /// scale (-), in [0.8, 1.2].
        scale: f64,
    },
    /// A different fluid cell size (m); the CEL run only (the ROM has no fluid grid).
    FluidResolution {
        /// Cell size (m).
        mesh_size: f64,
    },
    /// The cut-cell coupling in place of the penalty coupling (frictionless); the CEL run
    /// only.
    CutCellCoupling,
    /// The penalty coupling in place of the cut-cell coupling (the candidate of a diagnosis
    /// whose baseline uses cut cells); the CEL run only.
    PenaltyCoupling,
}

/// A malformed `NAME:param=value,...` string.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid extension `{text}`: {reason}")]
pub struct ExtensionParseError {
    /// The text given.
    pub text: String,
    /// Why it was rejected.
    pub reason: String,
}

impl Extension {
    /// All extension names, in a fixed order.
    pub const NAMES: [&'static str; 8] = [
        "fast_relaxation",
        "strain_stiffening",
        "interface_friction",
        "compressibility",
        "impact_speed_bias",
        "fluid_resolution",
        "cut_cell_coupling",
        "penalty_coupling",
    ];

    /// The extension's name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::FastRelaxation { .. } => "fast_relaxation",
            Self::StrainStiffening { .. } => "strain_stiffening",
            Self::InterfaceFriction { .. } => "interface_friction",
            Self::Compressibility { .. } => "compressibility",
            Self::ImpactSpeedBias { .. } => "impact_speed_bias",
            Self::FluidResolution { .. } => "fluid_resolution",
            Self::CutCellCoupling => "cut_cell_coupling",
            Self::PenaltyCoupling => "penalty_coupling",
        }
    }

    /// Parameter names and values, in a fixed order.
    pub fn parameters(&self) -> Vec<(&'static str, f64)> {
        match *self {
            Self::FastRelaxation { g, tau } => vec![("g", g), ("tau", tau)],
            Self::StrainStiffening { alpha } => vec![("alpha", alpha)],
            Self::InterfaceFriction { mu } => vec![("mu", mu)],
            Self::Compressibility { poisson_ratio } => vec![("poisson_ratio", poisson_ratio)],
            Self::ImpactSpeedBias { scale } => vec![("scale", scale)],
            Self::FluidResolution { mesh_size } => vec![("mesh_size", mesh_size)],
            Self::CutCellCoupling | Self::PenaltyCoupling => Vec::new(),
        }
    }

    /// Builds an extension from its name and parameter values in the order of
    /// [`Self::parameters`].
    pub fn from_parameters(name: &str, values: &[f64]) -> Option<Self> {
        let v = |i: usize| values.get(i).copied();
        Some(match name {
            "fast_relaxation" => Self::FastRelaxation { g: v(0)?, tau: v(1)? },
            "strain_stiffening" => Self::StrainStiffening { alpha: v(0)? },
            "interface_friction" => Self::InterfaceFriction { mu: v(0)? },
            "compressibility" => Self::Compressibility { poisson_ratio: v(0)? },
            "impact_speed_bias" => Self::ImpactSpeedBias { scale: v(0)? },
            "fluid_resolution" => Self::FluidResolution { mesh_size: v(0)? },
            "cut_cell_coupling" => Self::CutCellCoupling,
            "penalty_coupling" => Self::PenaltyCoupling,
            _ => return None,
        })
    }

    /// Parses `NAME:param=value,...` (every parameter required).
    pub fn parse(text: &str) -> Result<Self, ExtensionParseError> {
        let fail = |reason: String| ExtensionParseError {
            text: text.to_string(),
            reason,
        };
        let (name, params) = text.split_once(':').unwrap_or((text, ""));
        let name = name.trim();
        if !Self::NAMES.contains(&name) {
            return Err(fail(format!(
                "unknown extension `{name}`; known: {}",
                Self::NAMES.join(", ")
            )));
        }
        let template = Self::from_parameters(name, &[1.0; 2]).expect("known name");
        let expected: Vec<&str> = template.parameters().iter().map(|(k, _)| *k).collect();
        let mut values = vec![f64::NAN; expected.len()];
        for pair in params.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = pair
                .split_once('=')
                .ok_or_else(|| fail(format!("`{pair}` is not param=value")))?;
            let k = k.trim();
            let idx = expected.iter().position(|e| *e == k).ok_or_else(|| {
                fail(format!(
                    "`{name}` has no parameter `{k}`; it takes {}",
                    expected.join(", ")
                ))
            })?;
            values[idx] = v
                .trim()
                .parse::<f64>()
                .map_err(|_| fail(format!("`{k}` = `{v}` is not a number")))?;
        }
        if let Some(missing) = expected.iter().zip(&values).find(|(_, v)| v.is_nan()) {
            return Err(fail(format!("missing parameter `{}`", missing.0)));
        }
        let ext = Self::from_parameters(name, &values).expect("all parameters present");
        ext.validate().map_err(|e| fail(e.to_string()))?;
        Ok(ext)
    }

    /// Checks parameter ranges (the field is `name.param`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let n = self.name();
        match *self {
            Self::FastRelaxation { g, tau } => {
                check_range(&format!("{n}.g"), g, 0.0, 0.9)?;
                check_range(&format!("{n}.tau"), tau, 1e-5, 1.0)
            }
            Self::StrainStiffening { alpha } => check_range(&format!("{n}.alpha"), alpha, 0.5, 12.0),
            Self::InterfaceFriction { mu } => check_range(&format!("{n}.mu"), mu, 0.0, 2.0),
            Self::Compressibility { poisson_ratio } => {
                check_range(&format!("{n}.poisson_ratio"), poisson_ratio, 0.3, 0.4999)
            }
            Self::ImpactSpeedBias { scale } => check_range(&format!("{n}.scale"), scale, 0.8, 1.2),
            Self::FluidResolution { mesh_size } => check_range(&format!("{n}.mesh_size"), mesh_size, 5e-4, 0.05),
            Self::CutCellCoupling | Self::PenaltyCoupling => Ok(()),
        }
    }

    /// Applies the extension to a scenario.
    pub fn apply(&self, s: &mut Scenario) {
        match *self {
            Self::FastRelaxation { g, tau } => {
                // Keep G_inf: the law's modulus is long-term, so only the split of the
                // instantaneous modulus among the branches changes.
                for t in &mut s.sphere.prony.terms {
                    t.g *= 1.0 - g;
                }
                s.sphere.prony.terms.insert(0, PronyTerm { g, tau });
            }
            Self::StrainStiffening { alpha } => s.sphere.law = LawSpec::Ogden { alpha },
            Self::InterfaceFriction { mu } => s.coupling.friction = Friction::Coulomb { mu },
            Self::Compressibility { poisson_ratio } => s.sphere.poisson_ratio = poisson_ratio,
            Self::ImpactSpeedBias { scale } => s.impact.v0 /= scale,
            Self::FluidResolution { mesh_size } => s.tank.mesh_size = mesh_size,
            Self::CutCellCoupling => s.coupling.kind = CouplingKind::CutCell,
            Self::PenaltyCoupling => s.coupling.kind = CouplingKind::Penalty,
        }
    }
}
