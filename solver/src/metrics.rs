//! What a run reports: the time series every model records and the metrics computed from
//! it, with one definition shared by the CEL run and the reduced-order model.
//!
//! Definitions (SI units; angles in degrees):
//! * **contact**: the sphere touches water at a sample when the model says so (CEL: any
//!   coupling point penetrates water; ROM: a wetted area exists).
//! * **collision time t_c** (s): total time in contact, summed over every contact interval.
//!   A run that ends while the sphere is still in contact (a long skim reaching the run's
//!   end, a sphere entrained under the surface) knows only a lower bound: its t_c is
//!   *censored* (`Summary::collision_time_censored`), t_c >= the value.
//! * **deformation time t_d** (s): from the first contact to the first peak of the sphere's
//!   deformation, measured by its aspect ratio (longest over shortest principal extent): the
//!   first local maximum that reaches at least half of the largest excess (AR_max - 1). By
//!   then the shear wave launched at impact has crossed the sphere and its far side bulges
//!   into the cavity wall (seed section 7). An integral of the shape, so it converges with the
//!   mesh. `None` for a rigid sphere or when the aspect ratio never exceeds 1.001.
//! * **energy ratio**: strain energy over initial kinetic energy; the curve is in the series,
//!   the metric is its peak.
//! * **outcome**, read like the seed's Figure 6 (section 7), from one snapshot: the sample at
//!   the observation time t_obs = t_first_contact + [`OUTCOME_OBSERVATION_DELAY`] (10 ms, the
//!   scenario's `outputs.outcome_observation_delay`), classified by [`observed_outcome`] with
//!   the path angle theta = atan2(v_y, v_x) of the centre and the radius R:
//!   - `sink` when the sphere moves down more steeply than [`PATH_ANGLE_TOLERANCE`]
//!     (v_y / |v| < -sin 5 deg), or it is entrained: its top more than one radius below the
//!     undisturbed surface (y_top < -R);
//!   - `skip` when it rises more steeply than that (v_y / |v| > sin 5 deg), or it is out of
//!     contact (or its lowest point is above the undisturbed surface) and moving up
//!     (v_y > 0);
//!   - `transitional` otherwise: near the surface, travelling within 5 deg of horizontal, the
//!     paper's "the sphere travels horizontal just below the water surface".
//!
//!   The sample is the first one at or after t_obs. A run that ends before t_obs (it settled,
//!   left the tank or reached its duration) is read at its last sample; a run without
//!   contact too. R is read from the first sample (half its vertical extent; the sphere is
//!   round at the start of every run).
//!
//!   Why these thresholds (physical reasoning, not a fit to Table 7):
//!   - 5 deg is the tolerance of "horizontal": on a 5 deg path the sphere moves one radius
//!     vertically per 11.4 radii of travel (1 / tan 5 deg), about the length over which the
//!     paper's Figure 6 shows a sphere skimming, so a shallower path is horizontal at the
//!     scale of the picture and a steeper one takes the sphere under (or out) within a few
//!     diameters. It applies both ways: a sphere rising at more than 5 deg is leaving the
//!     water even if it still touches it, as one descending that steeply is going under.
//!   - The depth margin R: the paper's transitional sphere is "just below the water
//!     surface", so a top merely under the surface does not make a sink; a radius under is
//!     the depth at which runs stop as settled sinks ([`settled_outcome_for`]).
//!   - Out of contact and v_y > 0 is a skip at any angle: in ballistic flight away from the
//!     water it can come back only after its apex, v_y / g later.
//! * **final outcome** (`Summary::final_outcome`), the same classes at the end of the run
//!   ([`final_outcome`]): `skip` when out of contact, moving up and with its lowest point
//!   above the undisturbed surface; `sink` when its top is below the undisturbed surface
//!   (entrained); `transitional` otherwise. A run stops early once both are settled: see
//!   [`settled_outcome_for`].
//! * **exit speed and angle**: the centre's velocity when contact last ended (or at the
//!   end, if still in contact); the angle is above the horizontal (positive = rising).
//! * **max aspect ratio**: the peak of the aspect ratio.
//! * **energy to the water** (J): work done by the coupling on the water, at the end.
//! * **energy balance error**: the model's ledger error relative to the initial kinetic
//!   energy, maximum over the run.
use serde::{Deserialize, Serialize};

/// Delay (s) from the first contact to the observation time t_obs at which the outcome is
/// read: 10 ms, the instant of the seed's Figure 6 (the default of the scenario's
/// `outputs.outcome_observation_delay`).
pub const OUTCOME_OBSERVATION_DELAY: f64 = 0.010;

/// Tolerance (deg) of "travelling horizontally" at the observation time: a path steeper than
/// this below the horizontal is a sink, above it a skip (module docs: on a 5 deg path the
/// sphere moves one radius vertically per 11.4 radii of travel).
pub const PATH_ANGLE_TOLERANCE: f64 = 5.0;

/// Gravity (m/s^2) assumed by [`settled_outcome`], which is not told the scenario's.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// How an impact ends (docs/model/design.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// The sphere loses contact and rises clear of the surface, moving up.
    Skip,
    /// Still at the surface, moving mostly horizontally.
    Transitional,
    /// Entrained below the surface.
    Sink,
}

impl Outcome {
    /// The lower-case name used in files, JSON, SQL and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Skip => "skip",
            Self::Transitional => "transitional",
            Self::Sink => "sink",
        }
    }

    /// An ordinal score: sink 0, transitional 1, skip 2 (for phase maps and likelihoods).
    pub fn ordinal(self) -> u8 {
        match self {
            Self::Sink => 0,
            Self::Transitional => 1,
            Self::Skip => 2,
        }
    }

    /// Parses `skip`, `transitional` or `sink`.
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim() {
            "skip" => Some(Self::Skip),
            "transitional" => Some(Self::Transitional),
            "sink" => Some(Self::Sink),
            _ => None,
        }
    }
}

/// One sample of the state of a run (full sphere, even when a half model is simulated).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Centre of mass (m).
    pub position: [f64; 2],
    /// Centre-of-mass velocity (m/s).
    pub velocity: [f64; 2],
    /// Angular velocity about z (rad/s).
    pub spin: f64,
    /// Lowest and highest y of the sphere's surface (m).
    pub bottom: f64,
    /// Highest y of the sphere's surface (m).
    pub top: f64,
    /// Kinetic energy of the sphere (J).
    pub kinetic: f64,
    /// Stored strain energy (J).
    pub strain: f64,
    /// Energy dissipated by viscoelasticity so far (J).
    pub viscous_dissipation: f64,
    /// Hourglass energy (J).
    pub hourglass: f64,
    /// Work done on the water by the coupling so far (J).
    pub water_energy: f64,
    /// Coupling force on the sphere (N).
    pub coupling_force: [f64; 2],
    /// In contact with water.
    pub contact: bool,
    /// Aspect ratio of the deformed sphere (1 = round).
    pub aspect_ratio: f64,
    /// Energy balance error so far (J).
    pub energy_error: f64,
}

/// The time series of a run, as struct-of-arrays columns.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TimeSeries {
    /// Time (s).
    pub time: Vec<f64>,
    /// Centre x (m).
    pub x: Vec<f64>,
    /// Centre y (m).
    pub y: Vec<f64>,
    /// Centre velocity x (m/s).
    pub vx: Vec<f64>,
    /// Centre velocity y (m/s).
    pub vy: Vec<f64>,
    /// Spin about z (rad/s).
    pub spin: Vec<f64>,
    /// Lowest surface y (m).
    pub bottom: Vec<f64>,
    /// Highest surface y (m).
    pub top: Vec<f64>,
    /// Kinetic energy (J).
    pub kinetic: Vec<f64>,
    /// Strain energy (J).
    pub strain: Vec<f64>,
    /// Viscous dissipation (J).
    pub viscous_dissipation: Vec<f64>,
    /// Hourglass energy (J).
    pub hourglass: Vec<f64>,
    /// Energy given to the water (J).
    pub water_energy: Vec<f64>,
    /// Coupling force x on the sphere (N).
    pub force_x: Vec<f64>,
    /// Coupling force y on the sphere (N).
    pub force_y: Vec<f64>,
    /// Contact state (0 or 1).
    pub contact: Vec<u8>,
    /// Aspect ratio (-).
    pub aspect_ratio: Vec<f64>,
    /// Energy balance error (J).
    pub energy_error: Vec<f64>,
}

impl TimeSeries {
    /// An empty series with room for `capacity` samples (reserve once, push without
    /// reallocating in the time loop).
    pub fn with_capacity(capacity: usize) -> Self {
        let v = || Vec::with_capacity(capacity);
        Self {
            time: v(),
            x: v(),
            y: v(),
            vx: v(),
            vy: v(),
            spin: v(),
            bottom: v(),
            top: v(),
            kinetic: v(),
            strain: v(),
            viscous_dissipation: v(),
            hourglass: v(),
            water_energy: v(),
            force_x: v(),
            force_y: v(),
            contact: Vec::with_capacity(capacity),
            aspect_ratio: v(),
            energy_error: v(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Appends a sample.
    pub fn push(&mut self, s: &Sample) {
        self.time.push(s.time);
        self.x.push(s.position[0]);
        self.y.push(s.position[1]);
        self.vx.push(s.velocity[0]);
        self.vy.push(s.velocity[1]);
        self.spin.push(s.spin);
        self.bottom.push(s.bottom);
        self.top.push(s.top);
        self.kinetic.push(s.kinetic);
        self.strain.push(s.strain);
        self.viscous_dissipation.push(s.viscous_dissipation);
        self.hourglass.push(s.hourglass);
        self.water_energy.push(s.water_energy);
        self.force_x.push(s.coupling_force[0]);
        self.force_y.push(s.coupling_force[1]);
        self.contact.push(u8::from(s.contact));
        self.aspect_ratio.push(s.aspect_ratio);
        self.energy_error.push(s.energy_error);
    }

    /// Column names of [`Self::to_csv`], with units.
    pub const CSV_HEADER: &'static str = "time_s,x_m,y_m,vx_m_s,vy_m_s,spin_rad_s,bottom_m,top_m,kinetic_J,strain_J,\
viscous_dissipation_J,hourglass_J,water_energy_J,force_x_N,force_y_N,contact,aspect_ratio,energy_error_J";

    /// The series as CSV (header then one row per sample).
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(self.len() * 200 + 256);
        out.push_str(Self::CSV_HEADER);
        out.push('\n');
        for i in 0..self.len() {
            let _ = writeln!(
                out,
                "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{:e}",
                self.time[i],
                self.x[i],
                self.y[i],
                self.vx[i],
                self.vy[i],
                self.spin[i],
                self.bottom[i],
                self.top[i],
                self.kinetic[i],
                self.strain[i],
                self.viscous_dissipation[i],
                self.hourglass[i],
                self.water_energy[i],
                self.force_x[i],
                self.force_y[i],
                self.contact[i],
                self.aspect_ratio[i],
                self.energy_error[i]
            );
        }
        out
    }
}

/// The metrics of one run (docs/model/design.md section 5; definitions in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Skip outcome at the observation time t_obs (module docs; the seed's Figure 6).
    pub outcome: Outcome,
    /// Time (s) of the sample the outcome was read from: the first sample at or after
    /// t_obs, or the last sample of a run that ended before. `None` in summaries stored
    /// before the field existed (their `outcome` was the end-of-run outcome).
    #[serde(default)]
    pub outcome_time: Option<f64>,
    /// Skip outcome at the end of the run ([`final_outcome`]). `None` in summaries stored
    /// before the field existed.
    #[serde(default)]
    pub final_outcome: Option<Outcome>,
    /// Peak strain energy over initial kinetic energy (-).
    pub energy_ratio: f64,
    /// Total time in contact t_c (s).
    pub collision_time: f64,
    /// The run ended in contact, so `collision_time` is a lower bound (module docs).
    #[serde(default)]
    pub collision_time_censored: bool,
    /// Deformation time t_d (s), if the sphere deforms.
    pub deformation_time: Option<f64>,
    /// Exit speed (m/s).
    pub exit_speed: f64,
    /// Exit angle above the horizontal (deg).
    pub exit_angle: f64,
    /// Peak aspect ratio (-).
    pub max_aspect_ratio: f64,
    /// Energy given to the water (J).
    pub energy_to_water: f64,
    /// Kinetic energy at the end over the initial kinetic energy (-).
    pub kinetic_energy_retained: f64,
    /// Largest energy balance error over the initial kinetic energy (-).
    pub energy_balance_error: f64,
    /// Time of the first contact (s), if any.
    pub first_contact_time: Option<f64>,
    /// Simulated time at the end (s).
    pub final_time: f64,
}

/// An outcome that can no longer change, for a run that does not know its observation time:
/// [`settled_outcome_for`] with t_obs unknown (so at most [`OUTCOME_OBSERVATION_DELAY`]
/// ahead of any sample after the first contact) and [`STANDARD_GRAVITY`]. Used to stop runs
/// early.
pub fn settled_outcome(s: &Sample, radius: f64) -> Option<Outcome> {
    settled_outcome_for(s, radius, None, STANDARD_GRAVITY)
}

/// An outcome that can no longer change, neither at the observation time
/// `observation_time` (s; `None`: unknown, at most [`OUTCOME_OBSERVATION_DELAY`] ahead) nor
/// at the end of the run; `gravity` in m/s^2. With tau = max(t_obs - t, 0) the time left to
/// t_obs:
/// * `skip` once the sphere is out of contact, its lowest point half a radius above the
///   surface and it rises with v_y > g tau: in ballistic flight it still rises at t_obs, so
///   it reads as a skip there, and it is clear of the water at the end;
/// * `sink` once its top is a radius below the surface and y_top + max(v_y, 0) tau < -R: a
///   submerged sphere heavier than water decelerates when it rises, so its top is still a
///   radius under at t_obs (entrained, a sink there).
///
/// After t_obs (tau = 0) these are the end-of-run tests with margins (R/2 clear, R under).
pub fn settled_outcome_for(s: &Sample, radius: f64, observation_time: Option<f64>, gravity: f64) -> Option<Outcome> {
    let remaining = observation_time.map_or(OUTCOME_OBSERVATION_DELAY, |t| (t - s.time).max(0.0));
    let vy = s.velocity[1];
    if !s.contact && vy > 0.0 && vy > gravity * remaining && s.bottom > 0.5 * radius {
        Some(Outcome::Skip)
    } else if s.top < -radius && s.top + vy.max(0.0) * remaining < -radius {
        Some(Outcome::Sink)
    } else {
        None
    }
}

/// The outcome read at the observation time (module docs) from the sample there; `radius`
/// is the sphere's undeformed radius (m).
pub fn observed_outcome(s: &Sample, radius: f64) -> Outcome {
    let [vx, vy] = s.velocity;
    let tolerance = PATH_ANGLE_TOLERANCE.to_radians().sin() * vx.hypot(vy);
    if vy < -tolerance || s.top < -radius {
        Outcome::Sink
    } else if vy > tolerance || ((!s.contact || s.bottom > 0.0) && vy > 0.0) {
        Outcome::Skip
    } else {
        Outcome::Transitional
    }
}

/// The outcome at the end of the run, from the final sample (module docs).
pub fn final_outcome(s: &Sample) -> Outcome {
    if !s.contact && s.velocity[1] > 0.0 && s.bottom > 0.0 {
        Outcome::Skip
    } else if s.top < 0.0 {
        Outcome::Sink
    } else {
        Outcome::Transitional
    }
}

impl TimeSeries {
    /// The sample at index `i`.
    pub fn sample(&self, i: usize) -> Sample {
        Sample {
            time: self.time[i],
            position: [self.x[i], self.y[i]],
            velocity: [self.vx[i], self.vy[i]],
            spin: self.spin[i],
            bottom: self.bottom[i],
            top: self.top[i],
            kinetic: self.kinetic[i],
            strain: self.strain[i],
            viscous_dissipation: self.viscous_dissipation[i],
            hourglass: self.hourglass[i],
            water_energy: self.water_energy[i],
            coupling_force: [self.force_x[i], self.force_y[i]],
            contact: self.contact[i] != 0,
            aspect_ratio: self.aspect_ratio[i],
            energy_error: self.energy_error[i],
        }
    }
}

impl Summary {
    /// Computes the metrics from a series with the default observation delay
    /// ([`OUTCOME_OBSERVATION_DELAY`]); `initial_kinetic` is the full sphere's initial
    /// kinetic energy (J). Returns `None` for an empty series.
    pub fn evaluate(series: &TimeSeries, initial_kinetic: f64) -> Option<Self> {
        Self::evaluate_observed(series, initial_kinetic, OUTCOME_OBSERVATION_DELAY)
    }

    /// [`Self::evaluate`] with the outcome read `observation_delay` (s) after the first
    /// contact (the scenario's `outputs.outcome_observation_delay`).
    pub fn evaluate_observed(series: &TimeSeries, initial_kinetic: f64, observation_delay: f64) -> Option<Self> {
        let n = series.len();
        if n == 0 {
            return None;
        }
        let last = series.sample(n - 1);
        let mut collision_time = 0.0;
        let mut first_contact = None;
        let mut exit_index = n - 1;
        for i in 0..n {
            if series.contact[i] != 0 {
                first_contact.get_or_insert(series.time[i]);
                // Each in-contact sample stands for the interval to the next sample.
                let dt = if i + 1 < n {
                    series.time[i + 1] - series.time[i]
                } else {
                    0.0
                };
                collision_time += dt;
                exit_index = (i + 1).min(n - 1);
            }
        }
        if last.contact {
            exit_index = n - 1;
        }
        let (vx, vy) = (series.vx[exit_index], series.vy[exit_index]);
        let max_ar = series.aspect_ratio.iter().copied().fold(1.0_f64, f64::max);
        let deformation_time = first_contact.and_then(|t0| {
            if max_ar < 1.001 {
                return None;
            }
            let threshold = 1.0 + 0.5 * (max_ar - 1.0);
            let start = series.time.iter().position(|&t| t >= t0)?;
            (start + 1..n.saturating_sub(1))
                .find(|&i| {
                    let a = series.aspect_ratio[i];
                    a >= threshold && a >= series.aspect_ratio[i - 1] && a > series.aspect_ratio[i + 1]
                })
                .map(|i| series.time[i] - t0)
        });
        // The first sample at or after t_obs (a hair of tolerance for a sample placed at it);
        // the last one if the run ended before.
        let observed = first_contact
            .and_then(|t0| {
                let t_obs = t0 + observation_delay;
                series
                    .time
                    .iter()
                    .position(|&t| t >= t_obs - 1e-12 * t_obs.abs().max(1.0))
            })
            .unwrap_or(n - 1);
        let radius = 0.5 * (series.top[0] - series.bottom[0]);
        let e0 = initial_kinetic.max(f64::MIN_POSITIVE);
        Some(Self {
            outcome: observed_outcome(&series.sample(observed), radius),
            outcome_time: Some(series.time[observed]),
            final_outcome: Some(final_outcome(&last)),
            energy_ratio: series.strain.iter().copied().fold(0.0, f64::max) / e0,
            collision_time,
            collision_time_censored: last.contact,
            deformation_time,
            exit_speed: vx.hypot(vy),
            exit_angle: vy.atan2(vx).to_degrees(),
            max_aspect_ratio: max_ar,
            energy_to_water: last.water_energy,
            kinetic_energy_retained: last.kinetic / e0,
            energy_balance_error: series.energy_error.iter().fold(0.0_f64, |m, e| m.max(e.abs())) / e0,
            first_contact_time: first_contact,
            final_time: last.time,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(samples: &[(f64, bool, f64, f64, f64)]) -> TimeSeries {
        // (time, contact, aspect, vy, bottom)
        let mut s = TimeSeries::default();
        for &(t, c, ar, vy, bottom) in samples {
            s.push(&Sample {
                time: t,
                velocity: [10.0, vy],
                contact: c,
                aspect_ratio: ar,
                bottom,
                top: bottom + 0.05,
                strain: ar - 1.0,
                ..Default::default()
            });
        }
        s
    }

    #[test]
    fn collision_and_deformation_times() {
        let samples = [
            (0.0, false, 1.0, -1.0, 0.001),
            (1.0, true, 1.0, -1.0, 0.0),
            (2.0, true, 1.2, 0.0, -0.01),
            (3.0, true, 1.4, 0.5, -0.01),
            (4.0, true, 1.3, 1.0, -0.005),
            (5.0, false, 1.1, 2.0, 0.001),
            (6.0, false, 1.0, 2.0, 0.01),
        ];
        let s = series(&samples);
        let m = Summary::evaluate(&s, 1.0).unwrap();
        assert_eq!(m.collision_time, 4.0);
        assert!(!m.collision_time_censored);
        // The same run cut while still in contact: t_c is only a lower bound.
        let c = Summary::evaluate(&series(&samples[..4]), 1.0).unwrap();
        assert_eq!(c.collision_time, 2.0);
        assert!(c.collision_time_censored);
        assert_eq!(m.deformation_time, Some(2.0));
        // Read 10 ms after the first contact at t = 1 s: the next sample, in contact and
        // level (v_y = 0); the run ends clear and rising.
        assert_eq!(m.outcome, Outcome::Transitional);
        assert_eq!(m.outcome_time, Some(2.0));
        assert_eq!(m.final_outcome, Some(Outcome::Skip));
        let later = Summary::evaluate_observed(&s, 1.0, 3.5).unwrap();
        assert_eq!((later.outcome, later.outcome_time), (Outcome::Skip, Some(5.0)));
        // After the end of the run: the last sample.
        let after = Summary::evaluate_observed(&s, 1.0, 10.0).unwrap();
        assert_eq!((after.outcome, after.outcome_time), (Outcome::Skip, Some(6.0)));
        assert!((m.energy_ratio - 0.4).abs() < 1e-12);
        assert!((m.exit_angle - 2.0_f64.atan2(10.0).to_degrees()).abs() < 1e-12);
        assert_eq!(m.first_contact_time, Some(1.0));
    }

    /// The classes at the observation time, with R = 0.025 m and |v| about 10 m/s.
    #[test]
    fn observed_outcomes() {
        let r = 0.025;
        let at = |vy: f64, contact: bool, bottom: f64| Sample {
            velocity: [10.0, vy],
            contact,
            bottom,
            top: bottom + 2.0 * r,
            ..Default::default()
        };
        let tan5 = PATH_ANGLE_TOLERANCE.to_radians().tan();
        // Level at the surface, within 5 deg either way, in contact: transitional.
        for vy in [0.0, 0.9 * tan5 * 10.0, -0.9 * tan5 * 10.0] {
            assert_eq!(observed_outcome(&at(vy, true, -0.03), r), Outcome::Transitional, "{vy}");
        }
        // Just under the surface and level (the paper's transitional): still transitional.
        assert_eq!(observed_outcome(&at(0.0, true, -0.06), r), Outcome::Transitional);
        // Steeper than 5 deg down, or a radius under: sink.
        assert_eq!(observed_outcome(&at(-1.1 * tan5 * 10.0, true, -0.03), r), Outcome::Sink);
        assert_eq!(observed_outcome(&at(0.0, true, -0.076), r), Outcome::Sink);
        assert_eq!(observed_outcome(&at(0.1, true, -0.076), r), Outcome::Sink);
        // Rising steeper than 5 deg, even in contact; or clear and rising at any angle.
        assert_eq!(observed_outcome(&at(1.1 * tan5 * 10.0, true, -0.03), r), Outcome::Skip);
        assert_eq!(observed_outcome(&at(0.01, false, -0.01), r), Outcome::Skip);
        assert_eq!(observed_outcome(&at(0.01, true, 0.001), r), Outcome::Skip);
        // Clear but falling gently: transitional.
        assert_eq!(observed_outcome(&at(-0.01, false, 0.01), r), Outcome::Transitional);
    }

    /// Early stops: never when the outcome at t_obs could still change.
    #[test]
    fn settled_before_the_observation_time() {
        let r = 0.025;
        let clear = Sample {
            time: 0.002,
            velocity: [10.0, 0.05],
            bottom: 0.6 * r,
            top: 2.6 * r,
            ..Default::default()
        };
        // Rising at 0.05 m/s with 8 ms to go: at the apex after 5 ms, falling at t_obs.
        assert_eq!(settled_outcome_for(&clear, r, Some(0.010), 9.81), None);
        // Same state after t_obs: settled.
        assert_eq!(settled_outcome_for(&clear, r, Some(0.001), 9.81), Some(Outcome::Skip));
        let fast = Sample {
            velocity: [10.0, 0.5],
            ..clear
        };
        assert_eq!(settled_outcome_for(&fast, r, Some(0.010), 9.81), Some(Outcome::Skip));
        assert_eq!(settled_outcome(&fast, r), Some(Outcome::Skip));
        // Deep but rising fast enough to come back within a radius of the surface by t_obs.
        let deep = Sample {
            time: 0.002,
            velocity: [5.0, 3.0],
            top: -1.2 * r,
            bottom: -3.2 * r,
            contact: true,
            ..Default::default()
        };
        assert_eq!(settled_outcome_for(&deep, r, Some(0.010), 9.81), None);
        assert_eq!(settled_outcome_for(&deep, r, Some(0.002), 9.81), Some(Outcome::Sink));
        let sinking = Sample {
            velocity: [5.0, -1.0],
            ..deep
        };
        assert_eq!(settled_outcome_for(&sinking, r, Some(0.010), 9.81), Some(Outcome::Sink));
    }

    #[test]
    fn outcomes() {
        let s = Sample {
            contact: true,
            top: 0.02,
            bottom: -0.03,
            velocity: [5.0, 0.1],
            ..Default::default()
        };
        assert_eq!(final_outcome(&s), Outcome::Transitional);
        let s = Sample {
            contact: true,
            top: -0.01,
            bottom: -0.06,
            ..Default::default()
        };
        assert_eq!(final_outcome(&s), Outcome::Sink);
        assert_eq!(settled_outcome(&s, 0.0254), None);
        let s = Sample {
            top: -0.03,
            bottom: -0.08,
            ..Default::default()
        };
        assert_eq!(settled_outcome(&s, 0.0254), Some(Outcome::Sink));
        for o in [Outcome::Skip, Outcome::Transitional, Outcome::Sink] {
            assert_eq!(Outcome::parse(o.name()), Some(o));
        }
    }
}
