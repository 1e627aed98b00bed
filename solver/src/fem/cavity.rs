//! The gas in a hollow ball's cavity, compressed isothermally.
//!
//! The cavity holds an ideal gas at absolute pressure p0 when its volume is the reference
//! volume V0 (the stress-free mesh). At constant temperature (an impact lasts milliseconds,
//! but the wall is thin and the gas's heat capacity tiny beside the elastomer's: the
//! isothermal limit the ball design literature uses) p V = p0 V0, so
//!
//! p(V) = p0 V0 / V.
//!
//! The water's pressure is a gauge pressure (zero at the free surface, ambient air outside),
//! so the cavity wall feels the gauge pressure p - p_amb, p_amb the ambient pressure. The
//! gas is part of the body: its potential
//!
//! E_gas(V) = integral_V^V0 (p - p_amb) dV' = p0 V0 ln(V0 / V) - p_amb (V0 - V)   (J)
//!
//! is booked with the strain energy, and its nodal forces f_a = (p - p_amb) dV/dx_a
//! ([`crate::mesh::ball::add_cavity_pressure_forces`]) with the internal forces, so energy
//! closes as for an elastic material. A half model's V is the simulated half's; p only
//! depends on V / V0. A stated p0 above p_amb inflates the stress-free ball from the first
//! step (the mesh is the unloaded shape).
use super::error::FemError;

/// Standard atmospheric pressure (Pa), the default ambient and cavity pressure.
pub const STANDARD_ATMOSPHERE: f64 = 101_325.0;

/// The cavity gas and its current state.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CavityGas {
    /// Absolute gas pressure p0 at the reference volume (Pa).
    pub initial_pressure: f64,
    /// Ambient (outside) absolute pressure p_amb (Pa).
    pub ambient_pressure: f64,
    /// Reference cavity volume V0 (m^3) of the simulated part; set by the solid.
    pub initial_volume: f64,
    /// Current volume V (m^3).
    pub volume: f64,
}

impl CavityGas {
    /// Gas at `initial_pressure` (Pa) with ambient `ambient_pressure` (Pa); the volumes are
    /// set when a solid takes it.
    pub fn new(initial_pressure: f64, ambient_pressure: f64) -> Self {
        Self {
            initial_pressure,
            ambient_pressure,
            initial_volume: 0.0,
            volume: 0.0,
        }
    }

    /// Air at ambient pressure (1 atm) inside and out.
    pub fn ambient() -> Self {
        Self::new(STANDARD_ATMOSPHERE, STANDARD_ATMOSPHERE)
    }

    /// Checks the pressures; the error names the field.
    pub fn validate(&self) -> Result<(), FemError> {
        for (field, v) in [
            ("cavity.initial_pressure", self.initial_pressure),
            ("cavity.ambient_pressure", self.ambient_pressure),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(FemError::InvalidParameter {
                    field,
                    value: v,
                    reason: "must be a positive absolute pressure (Pa)",
                });
            }
        }
        Ok(())
    }

    /// The gas with reference and current volume `v0` (m^3).
    pub fn at_volume(self, v0: f64) -> Self {
        Self {
            initial_volume: v0,
            volume: v0,
            ..self
        }
    }

    /// Sets the current volume (m^3).
    pub fn update(&mut self, volume: f64) {
        self.volume = volume;
    }

    /// Absolute pressure p0 V0 / V (Pa).
    pub fn pressure(&self) -> f64 {
        self.initial_pressure * self.initial_volume / self.volume
    }

    /// p - p_amb (Pa).
    pub fn gauge_pressure(&self) -> f64 {
        self.pressure() - self.ambient_pressure
    }

    /// The gas potential E_gas (J), zero at the reference volume.
    pub fn energy(&self) -> f64 {
        let (p0, v0, v) = (self.initial_pressure, self.initial_volume, self.volume);
        p0 * v0 * (v0 / v).ln() - self.ambient_pressure * (v0 - v)
    }

    /// Isothermal stiffness of the gas alone against a volume change (Pa): -V dp/dV = p.
    pub fn bulk_modulus(&self) -> f64 {
        self.pressure()
    }
}
