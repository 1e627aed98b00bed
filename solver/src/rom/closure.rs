//! Closure coefficients of the reduced-order model: the numbers the ODE model cannot derive
//! from the scenario, each with its physical meaning, its default and where the default comes
//! from. [`super::calibrate`] fits a chosen subset of them to CEL results.
use serde::{Deserialize, Serialize};

use crate::scenario::ScenarioError;

/// The closure of the reduced-order impact model.
///
/// Where the defaults come from:
/// * `pressure_coefficient` = 0.195: rigid spheres then follow the critical angle of the
///   seed's equation 1 (18 deg / sqrt(specific gravity); Birkhoff et al. 1944, Johnson and
///   Reid 1975) within 2.5 % for specific gravity 1 to 8 (`tests/rom_rigid.rs`, by bisection).
///   It is the rigid sphere's coefficient and is not refitted to compliant CEL runs (a fit of
///   it to them gives 0.40, which would move the rigid critical angle far off equation 1);
/// * `flattening_stiffness_scale` = 0.465, `disc_pressure_coefficient` = 1.535 and
///   `disc_transition_exponent` = 0.5: **calibrated against the CEL solver** (`ricochet rom
///   calibrate --sweep sweeps/rom-calibration-cel.toml`: the seed's Table 7 at 6 mm,
///   c = 400 m/s, selective-reduced element; the nine targets are saved in
///   `data/calibration/cel-table7-6mm.json`; least-squares cost 4736 -> 1555, outcomes
///   agreeing 6 -> 9 of 9; `tests/rom_cel_calibration.rs` checks that these are still the
///   optimum). The exponent was scanned from 0.5 to 2 (best cost 1555 / 1908 / 2249 / 3211 /
///   4144 at 0.5 / 0.75 / 1 / 1.5 / 2) and sits at its lower bound: the CEL's sphere takes a
///   planing disc's pressure as soon as it flattens. Before that calibration: 0.12 (fitted to the
///   paper's Table 7 pattern), 1.17 (a flat disc's drag coefficient, Hoerner) and 2 (a
///   judgement);
/// * `modal_mass_scale` = 1: Lamb's n = 2 frequency;
/// * the numerical ones keep the metrics within 1e-3 of their converged values (tests).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RomClosure {
    /// Pressure coefficient C_p (-) of the Birkhoff / Johnson-Reid law: a uniform pressure
    /// p = C_p rho_w |V|^2 / 2 on the wetted part of the surface (below the undisturbed surface
    /// and facing the motion), acting normal to it. The resulting force is lift
    /// p A_waterplane up plus drag p A_section against the motion (see `hydrodynamics`).
    pub pressure_coefficient: f64,
    /// Pressure coefficient of a flat disc (-): a flattened (oblate) sphere with semi-axes
    /// a > c has C = C_p + (C_disc - C_p)(1 - c/a)^n, moving from the sphere's value towards a
    /// planing disc's as it pancakes (the "increased force coefficient" of the deformed sphere,
    /// seed section 1; Belden et al. 2016). Bounded, so the load cannot run away with the
    /// flattening. Equal to `pressure_coefficient` disables it.
    pub disc_pressure_coefficient: f64,
    /// Exponent n of that transition (-): n > 1 means a slightly flattened sphere still
    /// behaves as a sphere and only a developed flat bottom planes like a disc.
    pub disc_transition_exponent: f64,
    /// Stiffness of the flattened side (oblate, eps < 0) of the flattening coordinate as a
    /// fraction of the pseudo-rigid (affine) body's (-): the law's strain energy and restoring
    /// force there are multiplied by it, and the modal mass with it so the small-amplitude
    /// frequency of that side stays Lamb's. Flattening under the water's load is mostly the
    /// local flattening of the loaded bottom, which an affine mode cannot represent (a Hertz
    /// estimate of that indentation, (9 F^2 / (16 R E*^2))^{1/3}, exceeds the affine
    /// F R^2 / (3 G V) several times at impact loads), so it is below 1. The elongated side
    /// (eps > 0) is the free global vibration and keeps the affine stiffness.
    pub flattening_stiffness_scale: f64,
    /// Multiplier of the modal mass of the n = 2 mode (-). 1 gives Lamb's (1882) small-amplitude
    /// frequency omega R / c_s (2.6636 at nu = 0.475) for the sphere's Poisson's ratio: the
    /// affine (pseudo-rigid) mode alone would give sqrt(10) = 3.162.
    pub modal_mass_scale: f64,
    /// Largest frequency of the volumetric (breathing) coordinate as a multiple of the n = 2
    /// frequency (-). When the sphere is nearly incompressible its breathing frequency is far
    /// above the impact's; its inertia is raised (mass scaling, as explicit codes do) so the
    /// stable step stays that of the n = 2 mode. It still responds quasi-statically
    /// (dynamic amplification below 3 % at the n = 2 frequency for the default 6).
    pub breathing_frequency_cap: f64,
    /// Slip speed (m/s) below which Coulomb friction is proportional to the slip (a smooth
    /// regularisation of sign(slip), so the model stays differentiable in mu).
    pub friction_regularization_speed: f64,
    /// Friction coefficient (-) standing in for the `no-slip` (rough) coupling of the CEL run:
    /// the ROM bounds the tangential force by this multiple of the normal force.
    pub no_slip_friction_coefficient: f64,
    /// Largest time step (s) of the fixed-step fourth-order Runge-Kutta integrator.
    pub max_time_step: f64,
    /// Smallest number of steps per period of the stiffer side of the n = 2 mode (-).
    pub steps_per_period: f64,
}

impl Default for RomClosure {
    fn default() -> Self {
        Self {
            pressure_coefficient: 0.195,
            disc_pressure_coefficient: 1.535,
            disc_transition_exponent: 0.5,
            flattening_stiffness_scale: 0.465,
            modal_mass_scale: 1.0,
            breathing_frequency_cap: 6.0,
            friction_regularization_speed: 0.05,
            no_slip_friction_coefficient: 1.0,
            max_time_step: 5e-5,
            steps_per_period: 30.0,
        }
    }
}

impl RomClosure {
    /// Names of the coefficients a calibration may fit (the physical ones), in a fixed order.
    pub const FITTABLE: [&'static str; 5] = [
        "pressure_coefficient",
        "disc_pressure_coefficient",
        "disc_transition_exponent",
        "flattening_stiffness_scale",
        "modal_mass_scale",
    ];

    /// The value of a fittable coefficient by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "pressure_coefficient" => self.pressure_coefficient,
            "disc_pressure_coefficient" => self.disc_pressure_coefficient,
            "disc_transition_exponent" => self.disc_transition_exponent,
            "flattening_stiffness_scale" => self.flattening_stiffness_scale,
            "modal_mass_scale" => self.modal_mass_scale,
            _ => return None,
        })
    }

    /// Sets a fittable coefficient by name; false if the name is unknown.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        match name {
            "pressure_coefficient" => self.pressure_coefficient = value,
            "disc_pressure_coefficient" => self.disc_pressure_coefficient = value,
            "disc_transition_exponent" => self.disc_transition_exponent = value,
            "flattening_stiffness_scale" => self.flattening_stiffness_scale = value,
            "modal_mass_scale" => self.modal_mass_scale = value,
            _ => return false,
        }
        true
    }

    /// Checks every coefficient; the error names the field (`rom.<name>`).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let check = |field: &str, value: f64, lo: f64, hi: f64| {
            if value.is_finite() && value >= lo && value <= hi {
                Ok(())
            } else {
                Err(ScenarioError::Invalid {
                    field: format!("rom.{field}"),
                    value,
                    reason: format!("must be finite and in [{lo}, {hi}]"),
                })
            }
        };
        check("pressure_coefficient", self.pressure_coefficient, 1e-3, 10.0)?;
        check("disc_pressure_coefficient", self.disc_pressure_coefficient, 1e-3, 10.0)?;
        check("disc_transition_exponent", self.disc_transition_exponent, 0.5, 8.0)?;
        check(
            "flattening_stiffness_scale",
            self.flattening_stiffness_scale,
            0.01,
            10.0,
        )?;
        check("modal_mass_scale", self.modal_mass_scale, 0.05, 20.0)?;
        check("breathing_frequency_cap", self.breathing_frequency_cap, 2.0, 100.0)?;
        check(
            "friction_regularization_speed",
            self.friction_regularization_speed,
            1e-6,
            10.0,
        )?;
        check(
            "no_slip_friction_coefficient",
            self.no_slip_friction_coefficient,
            0.0,
            10.0,
        )?;
        check("max_time_step", self.max_time_step, 1e-8, 1e-3)?;
        check("steps_per_period", self.steps_per_period, 10.0, 1e5)?;
        Ok(())
    }
}
