//! The ball's construction, `[sphere.geometry]`: solid (the default), hollow, or cored.
//!
//! ```toml
//! [sphere.geometry]
//! kind = "hollow"
//! wall_thickness = 0.004      # m
//! cavity_pressure = 101325.0  # Pa absolute, at the unloaded shape (default: 1 atm)
//!
//! [sphere.geometry]
//! kind = "cored"
//! core_radius = 0.015         # m
//! core = { kind = "elastomer", shear_modulus = 1.0e6, density = 1200.0 }
//! # or core = { kind = "rigid", density = 7800.0 }
//! ```
//!
//! The outer layer is the `[sphere]` material (`shear_modulus`, `law`, `prony`,
//! `poisson_ratio`, `density`); an elastomer core has the same law, Prony series and
//! Poisson's ratio with its own long-term shear modulus and density. A solid ball serialises
//! without the `geometry` table, so scenario files and input hashes written before it existed
//! are unchanged.
use serde::{Deserialize, Serialize};

use super::ScenarioError;
use super::error::check_range;
use crate::fem::CavityGas;
use crate::fem::cavity::STANDARD_ATMOSPHERE;

/// The material of a cored ball's core.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum CoreMaterial {
    /// Another elastomer: the shell's law, Prony series and Poisson's ratio with this
    /// long-term shear modulus (Pa) and density (kg/m^3).
    Elastomer {
        /// Long-term small-strain shear modulus (Pa).
        shear_modulus: f64,
        /// Density (kg/m^3).
        density: f64,
    },
    /// A rigid, dense inclusion (kg/m^3). The reduced-order model runs it; the FE ball
    /// takes elastomer cores only.
    Rigid {
        /// Density (kg/m^3).
        density: f64,
    },
}

impl CoreMaterial {
    /// Density (kg/m^3).
    pub fn density(&self) -> f64 {
        match *self {
            Self::Elastomer { density, .. } | Self::Rigid { density } => density,
        }
    }
}

/// How the ball is built.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BallGeometry {
    /// One material throughout (the seed's ball).
    #[default]
    Solid,
    /// A shell of the sphere's material around a gas-filled cavity.
    Hollow {
        /// Wall thickness t (m), R / 50 <= t <= 0.9 R.
        wall_thickness: f64,
        /// Absolute cavity pressure at the unloaded shape (Pa); 1 atm (ambient) by default.
        #[serde(default = "standard_atmosphere")]
        cavity_pressure: f64,
    },
    /// A core of its own material inside a shell of the sphere's material.
    Cored {
        /// Core radius R_c (m), 0.05 R <= R_c <= 0.95 R.
        core_radius: f64,
        /// The core's material.
        core: CoreMaterial,
    },
}

fn standard_atmosphere() -> f64 {
    STANDARD_ATMOSPHERE
}

impl BallGeometry {
    /// True for the solid ball (then `[sphere.geometry]` is not serialised).
    pub fn is_solid(&self) -> bool {
        matches!(self, Self::Solid)
    }

    /// The name used in tables: `solid`, `hollow` or `cored`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Solid => "solid",
            Self::Hollow { .. } => "hollow",
            Self::Cored { .. } => "cored",
        }
    }

    /// Checks every value against the ball's radius (m); the error names the field.
    pub fn validate(&self, radius: f64) -> Result<(), ScenarioError> {
        match *self {
            Self::Solid => Ok(()),
            Self::Hollow {
                wall_thickness,
                cavity_pressure,
            } => {
                check_range(
                    "sphere.geometry.wall_thickness",
                    wall_thickness,
                    radius / 50.0,
                    0.9 * radius,
                )?;
                check_range("sphere.geometry.cavity_pressure", cavity_pressure, 1.0e3, 1.0e7)
            }
            Self::Cored { core_radius, core } => {
                check_range("sphere.geometry.core_radius", core_radius, 0.05 * radius, 0.95 * radius)?;
                if let CoreMaterial::Elastomer { shear_modulus, .. } = core {
                    check_range("sphere.geometry.core.shear_modulus", shear_modulus, 100.0, 1.0e10)?;
                }
                check_range("sphere.geometry.core.density", core.density(), 10.0, 3.0e4)
            }
        }
    }

    /// The cavity gas of a hollow ball (ambient outside: 1 atm).
    pub fn cavity_gas(&self) -> Option<CavityGas> {
        match *self {
            Self::Hollow { cavity_pressure, .. } => Some(CavityGas::new(cavity_pressure, STANDARD_ATMOSPHERE)),
            _ => None,
        }
    }
}
