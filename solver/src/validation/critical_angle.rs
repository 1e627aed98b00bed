//! The critical angle of ricochet of a rigid sphere: the seed's equation 1 (Birkhoff et al.
//! 1944; Johnson and Reid 1975), `theta_c = 18 deg / sqrt(s)` for specific gravity `s`, at
//! speeds where gravity is negligible during the impact.
//!
//! The angle is found by bisection on the impact angle `beta` ([`critical_angle`]): a run
//! *skips* when its end-of-run outcome ([`crate::metrics::final_outcome`]) is a skip, i.e.
//! the sphere has left the water and rises (equation 1 says whether a sphere ricochets at
//! all; near the critical angle it skims far longer than the 10 ms after which the Table 7
//! outcome is read). The set-up ([`RigidSkim`]) is the seed's sphere made rigid, with the
//! tank lengthened so that a skimming sphere ends in the water or in the air, not at the far
//! wall; runs stop once the outcome is settled.
use crate::metrics::Outcome;
use crate::run::{RunError, RunReport, StopReason};
use crate::scenario::{CouplingKind, ModelKind, Scenario};

use super::{invalid, positive};

/// Equation 1 of the seed: the critical angle (deg) of a rigid sphere of specific gravity
/// `specific_gravity` (-).
pub fn equation_1(specific_gravity: f64) -> f64 {
    18.0 / specific_gravity.sqrt()
}

/// A rigid sphere thrown at a shallow angle: the seed's sphere (R = 25.4 mm) made rigid, at
/// speed `v0`, in a tank `tank_length` long, for at most `duration`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidSkim {
    /// The model that runs the impacts.
    pub model: ModelKind,
    /// The CEL's coupling (ignored by the ROM).
    pub coupling: CouplingKind,
    /// Impact speed (m/s).
    pub v0: f64,
    /// Tank length along x (m); the sphere starts at the scenario's `impact.start_x`.
    pub tank_length: f64,
    /// Longest simulated time (s); runs stop once their outcome is settled.
    pub duration: f64,
    /// Sound speed of the water (m/s); `None`: the scenario's (physical) value.
    pub sound_speed: Option<f64>,
    /// Cell size of the water and element size of the sphere (m).
    pub mesh_size: f64,
}

impl RigidSkim {
    /// The ROM's set-up: 40 m/s (Froude number `V^2 / (g R)` = 6400), a 20 m tank and 1 s, so
    /// that slow, long skims end in a settled outcome.
    pub fn rom() -> Self {
        RigidSkim {
            model: ModelKind::Rom,
            coupling: CouplingKind::default(),
            v0: 40.0,
            tank_length: 20.0,
            duration: 1.0,
            sound_speed: None,
            mesh_size: 0.006,
        }
    }

    /// The CEL's set-up at the seed's resolution (6 mm): 15 m/s (Froude number 900), sound
    /// speed 400 m/s (Mach 0.04), a 1.6 m tank and 0.12 s. A sphere at 15 m/s crosses the
    /// tank in about 0.1 s, so each run costs about three times a Table 7 case.
    pub fn cel(coupling: CouplingKind) -> Self {
        RigidSkim {
            model: ModelKind::Cel,
            coupling,
            v0: 15.0,
            tank_length: 1.6,
            duration: 0.12,
            sound_speed: Some(400.0),
            mesh_size: 0.006,
        }
    }

    /// The scenario of one throw: specific gravity `specific_gravity`, angle `beta` (deg).
    pub fn scenario(&self, specific_gravity: f64, beta: f64) -> Result<Scenario, RunError> {
        positive("specific_gravity", specific_gravity)?;
        positive("v0", self.v0)?;
        positive("tank_length", self.tank_length)?;
        positive("duration", self.duration)?;
        positive("mesh_size", self.mesh_size)?;
        let mut s = Scenario {
            model: self.model,
            ..Default::default()
        };
        s.sphere.rigid = true;
        s.sphere.density = 1000.0 * specific_gravity;
        s.sphere.mesh_size = self.mesh_size;
        s.tank.mesh_size = self.mesh_size;
        s.tank.length = self.tank_length;
        s.coupling.kind = self.coupling;
        if let Some(c) = self.sound_speed {
            positive("sound_speed", c)?;
            s.water.sound_speed = c;
        }
        s.impact.v0 = self.v0;
        s.impact.beta = beta;
        s.duration = self.duration;
        s.stop_when_settled = true;
        s.drop_snapshots_after_end();
        s.validate().map_err(|e| invalid("scenario", &e.to_string()))?;
        Ok(s)
    }
}

/// One run of a bisection: its angle and how it ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Throw {
    /// Impact angle (deg).
    pub beta: f64,
    /// End-of-run outcome.
    pub outcome: Outcome,
    /// Why the run ended.
    pub stop: StopReason,
    /// Simulated time at the end (s).
    pub final_time: f64,
}

impl Throw {
    /// The throw a run report describes.
    pub fn from_report(beta: f64, r: &RunReport) -> Self {
        Throw {
            beta,
            outcome: r.summary.final_outcome.unwrap_or(r.summary.outcome),
            stop: r.stop_reason,
            final_time: r.summary.final_time,
        }
    }

    /// Whether the sphere ricocheted: out of the water and rising at the end.
    pub fn skips(&self) -> bool {
        self.outcome == Outcome::Skip
    }
}

/// Where the critical angle lies.
#[derive(Debug, Clone, PartialEq)]
pub enum CriticalAngle {
    /// Between the largest angle that skipped and the smallest that did not (deg).
    Found {
        /// Largest angle that skipped (deg).
        skips: f64,
        /// Smallest angle that did not (deg).
        fails: f64,
    },
    /// Even the bracket's low end did not skip: the angle is below it (deg).
    Below(f64),
    /// Even the bracket's high end skipped: the angle is above it (deg).
    Above(f64),
}

impl CriticalAngle {
    /// The estimate: the middle of the final bracket (`None` outside the bracket).
    pub fn angle(&self) -> Option<f64> {
        match *self {
            CriticalAngle::Found { skips, fails } => Some(0.5 * (skips + fails)),
            _ => None,
        }
    }
}

/// Bisection of the critical angle between `low` and `high` (deg) to `tolerance` (deg):
/// `throw(beta)` runs one impact. Both ends are run first, so a bracket that does not hold
/// the angle is reported as such ([`CriticalAngle::Below`], [`CriticalAngle::Above`]) rather
/// than assumed. Returns the estimate and every run, in order.
pub fn critical_angle(
    low: f64,
    high: f64,
    tolerance: f64,
    mut throw: impl FnMut(f64) -> Result<Throw, RunError>,
) -> Result<(CriticalAngle, Vec<Throw>), RunError> {
    positive("tolerance", tolerance)?;
    if !(low.is_finite() && high.is_finite() && 0.0 < low && low < high && high < 90.0) {
        return Err(invalid("bracket", "must satisfy 0 < low < high < 90 deg"));
    }
    let mut runs = Vec::new();
    let lo = throw(low)?;
    runs.push(lo);
    if !lo.skips() {
        return Ok((CriticalAngle::Below(low), runs));
    }
    let hi = throw(high)?;
    runs.push(hi);
    if hi.skips() {
        return Ok((CriticalAngle::Above(high), runs));
    }
    let (mut skips, mut fails) = (low, high);
    while fails - skips > tolerance {
        let mid = 0.5 * (skips + fails);
        let t = throw(mid)?;
        runs.push(t);
        if t.skips() {
            skips = mid;
        } else {
            fails = mid;
        }
    }
    Ok((CriticalAngle::Found { skips, fails }, runs))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fake(threshold: f64) -> impl FnMut(f64) -> Result<Throw, RunError> {
        move |beta| {
            Ok(Throw {
                beta,
                outcome: if beta < threshold { Outcome::Skip } else { Outcome::Sink },
                stop: StopReason::Settled,
                final_time: 0.0,
            })
        }
    }

    #[test]
    fn bisection_brackets_the_threshold() {
        let (a, runs) = critical_angle(5.0, 30.0, 0.1, fake(13.3)).unwrap();
        let CriticalAngle::Found { skips, fails } = a else {
            panic!("{a:?}")
        };
        assert!(skips < 13.3 && 13.3 <= fails && fails - skips <= 0.1, "{skips} {fails}");
        assert_eq!(runs.len(), 2 + 8, "two ends and ceil(log2(25 / 0.1)) = 8 halvings");
    }

    #[test]
    fn a_bracket_without_the_threshold_says_so() {
        assert_eq!(
            critical_angle(5.0, 30.0, 0.1, fake(4.0)).unwrap().0,
            CriticalAngle::Below(5.0)
        );
        assert_eq!(
            critical_angle(5.0, 30.0, 0.1, fake(40.0)).unwrap().0,
            CriticalAngle::Above(30.0)
        );
        assert!(critical_angle(30.0, 5.0, 0.1, fake(10.0)).is_err());
    }

    #[test]
    fn equation_1_values() {
        assert!((equation_1(1.0) - 18.0).abs() < 1e-12);
        assert!((equation_1(4.0) - 9.0).abs() < 1e-12);
    }
}
