//! A throw: one ball followed from its first impact through every skip and flight until it
//! sinks, rolls or stops skipping.
//!
//! Two models: the reduced-order one below ([`throw_with_closure`]; [`throw`] for a scenario
//! of `model = "rom"`), and the coupled one ([`cel`]; [`throw`] for `model = "cel"`), whose
//! impacts are CEL runs and whose deformable ball flies between them with its vibration and
//! viscoelastic memory. Both give the same [`ThrowReport`].
//!
//! # Model (ROM)
//! * **Impacts**: each impact is one run of the scenario's impact model (the ROM; the
//!   scenario's `model` is set to `rom`) with `impact.v0`, `impact.beta` and `impact.spin`
//!   those of the landing, in undisturbed water: the waves and the cavity of earlier impacts
//!   are gone by the time the ball comes down again (an assumption: a skip's flight lasts
//!   tens to hundreds of ms, a wake decays over seconds but moves away with the ball's
//!   speed). The first impact is exactly `ricochet run` of the scenario.
//! * **Exit**: an impact whose outcome is `skip` hands over the last state of its run (the
//!   ROM stops a skip once the ball is clear and cannot reach the water again with its
//!   deformation energy): centre (x, y), velocity (v_x, v_y), spin omega.
//! * **Flight**: the centre moves under gravity and, optionally, quadratic air drag
//!   m dv/dt = -m g e_y - 1/2 rho_air C_d pi R^2 |v| v (spin kept: no air torque, no Magnus
//!   lift), until its lowest point is back at the scenario's `impact.clearance` above the
//!   surface (the same start as the first impact). Without drag this is the exact parabola;
//!   with drag, RK4 at 0.1 ms and the crossing interpolated (the drag's work is integrated
//!   along).
//! * **Vibration**: a reduced-order impact starts undeformed, so the deformation energy
//!   (strain plus modal kinetic energy) the ball still rings with at the end of an impact is
//!   dropped at the next landing; the books list it ([`ThrowReport::vibration_dropped`]).
//! * **End** ([`ThrowEnd`]): the impact does not skip (`sink` or `transitional`: the ball
//!   stays at the surface), the landing angle is below [`ThrowSpec::min_landing_angle`]
//!   (the ball runs along the surface: rolling, or "water walking", that a model of
//!   separate impacts does not describe), the landing speed is below
//!   [`ThrowSpec::min_speed`], or [`ThrowSpec::max_skips`] is reached.
//!
//! # Energy books
//! With E = 1/2 m |v|^2 + 1/2 I omega^2 + m g y_c (+ deformation energy), over the throw
//! E_0 = E_end + sum (water energy + viscous dissipation + vibration dropped) + air drag work
//! up to the impacts' own integration error; [`ThrowReport::balance_error`] is the residual
//! over E_0.
use serde::{Deserialize, Serialize};

use crate::metrics::Outcome;
use crate::rom::RomClosure;
use crate::run::{RunControl, RunError, RunReport};
use crate::scenario::{ModelKind, Scenario};

pub mod cel;
pub mod study;
mod svg;

pub use study::{DesignStudy, StudyReport};
pub use svg::trajectory_svg;

/// Quadratic air drag in flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirDrag {
    /// Drag coefficient C_d of the ball (-); 0.47 for a smooth sphere at subcritical Re.
    pub drag_coefficient: f64,
    /// Air density (kg/m^3); 1.2 at 20 C.
    pub air_density: f64,
}

impl Default for AirDrag {
    fn default() -> Self {
        Self {
            drag_coefficient: 0.47,
            air_density: 1.2,
        }
    }
}

/// How a throw is followed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThrowSpec {
    /// Most skips followed (the throw ends there).
    pub max_skips: usize,
    /// Air drag in flight; `None` is a vacuum flight.
    pub air_drag: Option<AirDrag>,
    /// Landing angle (degrees below the horizontal) under which the ball is taken to run
    /// along the surface and the throw ends.
    pub min_landing_angle: f64,
    /// Landing speed (m/s) under which the throw ends.
    pub min_speed: f64,
}

impl Default for ThrowSpec {
    fn default() -> Self {
        Self {
            max_skips: 100,
            air_drag: None,
            min_landing_angle: 0.5,
            min_speed: 0.5,
        }
    }
}

impl ThrowSpec {
    /// Checks the values; the error names the field.
    pub fn validate(&self) -> Result<(), RunError> {
        let bad = |field: &str, value: f64, reason: &str| {
            Err(RunError::Scenario(crate::scenario::ScenarioError::Invalid {
                field: field.into(),
                value,
                reason: reason.into(),
            }))
        };
        if self.max_skips == 0 || self.max_skips > 10_000 {
            return bad("throw.max_skips", self.max_skips as f64, "must lie in [1, 10000]");
        }
        if !(0.0..45.0).contains(&self.min_landing_angle) {
            return bad(
                "throw.min_landing_angle",
                self.min_landing_angle,
                "must lie in [0, 45) degrees",
            );
        }
        if !(self.min_speed.is_finite() && self.min_speed >= 0.0) {
            return bad("throw.min_speed", self.min_speed, "must be finite and non-negative");
        }
        if let Some(d) = self.air_drag {
            if !(d.drag_coefficient.is_finite() && (0.0..=5.0).contains(&d.drag_coefficient)) {
                return bad(
                    "throw.air_drag.drag_coefficient",
                    d.drag_coefficient,
                    "must lie in [0, 5]",
                );
            }
            if !(d.air_density.is_finite() && (0.0..=10.0).contains(&d.air_density)) {
                return bad(
                    "throw.air_drag.air_density",
                    d.air_density,
                    "must lie in [0, 10] kg/m^3",
                );
            }
        }
        Ok(())
    }
}

/// Why a throw ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThrowEnd {
    /// The last impact sank the ball.
    Sink,
    /// The last impact left the ball at the surface, moving along it.
    Transitional,
    /// The ball came down too flat to make another separate impact (it runs along the water).
    Rolls,
    /// The landing speed fell below the threshold.
    Stopped,
    /// The skip limit was reached.
    MaxSkips,
}

/// One impact of a throw (SI units, angles in degrees, x measured downrange from the first
/// impact's start).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skip {
    /// 1 for the first impact.
    pub index: usize,
    /// Throw time at the impact's start (s).
    pub time: f64,
    /// Downrange x of the centre at the impact's start (m).
    pub x: f64,
    /// Downrange x of the first water contact (m).
    pub x_contact: f64,
    /// Landing speed (m/s) and angle below the horizontal (deg).
    pub impact_speed: f64,
    /// Landing angle (deg).
    pub impact_angle: f64,
    /// Spin at landing (rad/s).
    pub impact_spin: f64,
    /// Outcome of the impact.
    pub outcome: Outcome,
    /// Exit speed (m/s) and angle above the horizontal (deg), from the impact's metrics.
    pub exit_speed: f64,
    /// Exit angle (deg).
    pub exit_angle: f64,
    /// Collision time t_c (s).
    pub collision_time: f64,
    /// Peak strain energy over the landing kinetic energy (-).
    pub energy_ratio: f64,
    /// Energy given to the water in this impact (J).
    pub water_energy: f64,
    /// Viscous dissipation in this impact (J).
    pub dissipation: f64,
    /// Deformation energy still in the ball at the end of the impact, dropped at the next
    /// landing (J).
    pub vibration_dropped: f64,
    /// Distance from this impact's first contact to the next one's (m); `None` for the last.
    pub spacing: Option<f64>,
    /// Deformation energy the ball brings into this impact (J): strain + hourglass energy plus
    /// the kinetic energy of its motion relative to the mean rigid motion,
    /// E_k - 1/2 M |v_c|^2 - 1/2 omega . L. Zero for the ROM (each impact starts undeformed)
    /// and for the first impact.
    #[serde(default)]
    pub landing_deformation: f64,
    /// Energy the penalty interface absorbed in this impact (J); 0 for the ROM and cut cells.
    #[serde(default)]
    pub interface_work: f64,
    /// Viscous dissipation in the flight after this impact (J); 0 for the ROM (a rigid flight)
    /// and for the last impact.
    #[serde(default)]
    pub flight_dissipation: f64,
}

/// A throw's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThrowReport {
    /// The scenario of the first impact.
    pub scenario: Scenario,
    /// How the throw was followed.
    pub spec: ThrowSpec,
    /// Every impact, the last one included (which may not skip).
    pub impacts: Vec<Skip>,
    /// Number of skips: impacts whose outcome is `skip`.
    pub skip_count: usize,
    /// Downrange distance from the first contact to the last (m).
    pub range: f64,
    /// Why it ended.
    pub end: ThrowEnd,
    /// Throw time at the end (s).
    pub duration: f64,
    /// Mechanical energy at release, E_0 (J), potential from the centre's height over y = 0.
    pub initial_energy: f64,
    /// Mechanical energy at the end (J): kinetic, spin, potential and deformation.
    pub final_energy: f64,
    /// Energy left at the end over E_0 (-).
    pub energy_left: f64,
    /// Sum of the water energy (J).
    pub water_energy: f64,
    /// Sum of the viscous dissipation (J).
    pub dissipation: f64,
    /// Sum of the vibration energy dropped at landings (J).
    pub vibration_dropped: f64,
    /// Work done against air drag (J).
    pub air_drag_work: f64,
    /// Sum of the energy the penalty interface absorbed in the impacts (J); 0 for the ROM.
    #[serde(default)]
    pub interface_work: f64,
    /// Sum of the viscous dissipation in the flights (J); 0 for the ROM.
    #[serde(default)]
    pub flight_dissipation: f64,
    /// |E_0 - E_end - losses| / E_0 (-): the impacts' own integration error included.
    pub balance_error: f64,
    /// Sum of the impacts' own energy residuals, each impact's energy error (J): the ROM's
    /// RK4 residual, or the CEL's coupled balance (sphere + water + interface).
    pub impact_energy_error: f64,
    /// The centre's path (s, m, m): time, downrange x, height y.
    pub trajectory: Vec<[f64; 3]>,
    /// Wall-clock time (s).
    pub wall_time: f64,
    /// Wall-clock time of the flights (s): the CEL throw's FE free flights; 0 for the ROM
    /// (its flights are a parabola or an RK4 of the centre, counted in `wall_time`).
    #[serde(default)]
    pub flight_wall_time: f64,
}

impl ThrowReport {
    /// Per-impact table as CSV (SI units, angles in degrees).
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "index,time_s,x_m,x_contact_m,impact_speed_m_s,impact_angle_deg,impact_spin_rad_s,outcome,\
             exit_speed_m_s,exit_angle_deg,collision_time_s,energy_ratio,water_energy_J,dissipation_J,\
             vibration_dropped_J,spacing_m,landing_deformation_J,interface_work_J,flight_dissipation_J\n",
        );
        for s in &self.impacts {
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                s.index,
                s.time,
                s.x,
                s.x_contact,
                s.impact_speed,
                s.impact_angle,
                s.impact_spin,
                s.outcome.name(),
                s.exit_speed,
                s.exit_angle,
                s.collision_time,
                s.energy_ratio,
                s.water_energy,
                s.dissipation,
                s.vibration_dropped,
                s.spacing.map_or(String::new(), |v| v.to_string()),
                s.landing_deformation,
                s.interface_work,
                s.flight_dissipation,
            ));
        }
        out
    }
}

/// The ball's rigid state between impacts (global frame, m, m/s, rad/s).
#[derive(Debug, Clone, Copy)]
struct Flight {
    t: f64,
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
}

/// Follows a throw with the scenario's model: the CEL ([`cel::throw_cel`]) for
/// `model = "cel"`, otherwise the ROM with its default closure.
pub fn throw(scenario: &Scenario, spec: &ThrowSpec, control: &RunControl) -> Result<ThrowReport, RunError> {
    match scenario.model {
        ModelKind::Cel => cel::throw_cel(scenario, spec, control),
        ModelKind::Rom => throw_with_closure(scenario, &RomClosure::default(), spec, control),
    }
}

/// Follows a throw with the ROM and its default closure, whatever the scenario's model.
pub fn throw_rom(scenario: &Scenario, spec: &ThrowSpec, control: &RunControl) -> Result<ThrowReport, RunError> {
    throw_with_closure(scenario, &RomClosure::default(), spec, control)
}

/// Follows a throw with a given ROM closure (module docs).
pub fn throw_with_closure(
    scenario: &Scenario,
    closure: &RomClosure,
    spec: &ThrowSpec,
    control: &RunControl,
) -> Result<ThrowReport, RunError> {
    let started = std::time::Instant::now();
    spec.validate()?;
    let mut base = scenario.clone();
    base.model = ModelKind::Rom;
    base.validate()?;
    let eff = base.effective();
    let sp = &eff.sphere;
    let (mass, radius, g) = (sp.mass(), sp.radius, eff.gravity);
    let spin_inertia = if sp.geometry.is_solid() {
        0.4 * mass * radius * radius
    } else {
        sp.moment_of_inertia()
    };
    let start_y = radius + eff.impact.clearance;
    let start_x = base.impact.start_x;
    let rigid_energy =
        |vx: f64, vy: f64, w: f64, y: f64| 0.5 * mass * (vx * vx + vy * vy) + 0.5 * spin_inertia * w * w + mass * g * y;
    let v = base.impact.velocity();
    let initial_energy = rigid_energy(v[0], v[1], base.impact.spin, start_y);
    let mut impacts: Vec<Skip> = Vec::new();
    let mut trajectory: Vec<[f64; 3]> = Vec::new();
    let (mut t0, mut x0) = (0.0, 0.0);
    let (mut speed, mut angle, mut spin) = (base.impact.v0, base.impact.beta, base.impact.spin);
    let (mut water, mut dissipation, mut dropped, mut drag_work) = (0.0, 0.0, 0.0, 0.0);
    let mut impact_errors = 0.0;
    let mut final_energy;
    let end = loop {
        let mut s = base.clone();
        s.impact.v0 = speed;
        s.impact.beta = angle;
        s.impact.spin = spin;
        let report: RunReport = crate::rom::run_with_closure(&s, closure, control)?;
        let series = &report.series;
        let last = series.len() - 1;
        let sum = &report.summary;
        for i in 0..series.len() {
            trajectory.push([t0 + series.time[i], x0 + series.x[i] - start_x, series.y[i]]);
        }
        let (vx, vy, w) = (series.vx[last], series.vy[last], series.spin[last]);
        let deformation = series.kinetic[last] + series.strain[last] - rigid_energy(vx, vy, w, 0.0);
        let contact_x = sum
            .first_contact_time
            .and_then(|tc| series.time.iter().position(|&t| t >= tc))
            .map_or(series.x[0], |i| series.x[i]);
        water += series.water_energy[last];
        dissipation += series.viscous_dissipation[last];
        impact_errors += series.energy_error[last];
        impacts.push(Skip {
            index: impacts.len() + 1,
            time: t0,
            x: x0,
            x_contact: x0 + contact_x - start_x,
            impact_speed: speed,
            impact_angle: angle,
            impact_spin: spin,
            outcome: sum.outcome,
            exit_speed: sum.exit_speed,
            exit_angle: sum.exit_angle,
            collision_time: sum.collision_time,
            energy_ratio: sum.energy_ratio,
            water_energy: series.water_energy[last],
            dissipation: series.viscous_dissipation[last],
            vibration_dropped: 0.0,
            spacing: None,
            landing_deformation: 0.0,
            interface_work: 0.0,
            flight_dissipation: 0.0,
        });
        let state = Flight {
            t: t0 + series.time[last],
            x: x0 + series.x[last] - start_x,
            y: series.y[last],
            vx,
            vy,
        };
        final_energy = rigid_energy(vx, vy, w, state.y) + deformation;
        let stop = match sum.outcome {
            Outcome::Sink => Some(ThrowEnd::Sink),
            Outcome::Transitional => Some(ThrowEnd::Transitional),
            Outcome::Skip if impacts.len() >= spec.max_skips => Some(ThrowEnd::MaxSkips),
            Outcome::Skip => None,
        };
        if let Some(end) = stop {
            t0 = state.t;
            break end;
        }
        // Flight to the next landing.
        let (landing, work) = fly(state, start_y, g, mass, radius, spec.air_drag, &mut trajectory);
        drag_work += work;
        dropped += deformation;
        if let Some(s) = impacts.last_mut() {
            s.vibration_dropped = deformation;
        }
        final_energy = rigid_energy(landing.vx, landing.vy, w, landing.y);
        t0 = landing.t;
        x0 = landing.x;
        speed = landing.vx.hypot(landing.vy);
        angle = (-landing.vy).atan2(landing.vx).to_degrees();
        spin = w;
        if speed < spec.min_speed {
            break ThrowEnd::Stopped;
        }
        if angle < spec.min_landing_angle {
            break ThrowEnd::Rolls;
        }
    };
    for k in 1..impacts.len() {
        let d = impacts[k].x_contact - impacts[k - 1].x_contact;
        impacts[k - 1].spacing = Some(d);
    }
    let skip_count = impacts.iter().filter(|s| s.outcome == Outcome::Skip).count();
    let range = impacts.last().map_or(0.0, |s| s.x_contact) - impacts.first().map_or(0.0, |s| s.x_contact);
    let books = final_energy + water + dissipation + dropped + drag_work;
    let balance_error = (initial_energy - books).abs() / initial_energy.max(f64::MIN_POSITIVE);
    Ok(ThrowReport {
        scenario: scenario.clone(),
        spec: *spec,
        skip_count,
        range,
        end,
        duration: t0,
        initial_energy,
        final_energy,
        energy_left: final_energy / initial_energy,
        water_energy: water,
        dissipation,
        vibration_dropped: dropped,
        air_drag_work: drag_work,
        interface_work: 0.0,
        flight_dissipation: 0.0,
        balance_error,
        impact_energy_error: impact_errors,
        impacts,
        trajectory,
        wall_time: started.elapsed().as_secs_f64(),
        flight_wall_time: 0.0,
    })
}

/// Free flight from `s` until the centre comes down to `y_land` (m): the exact parabola
/// without drag, RK4 with drag. Returns the landing state and the work done against drag (J);
/// appends the path to `path`.
fn fly(
    s: Flight,
    y_land: f64,
    g: f64,
    mass: f64,
    radius: f64,
    drag: Option<AirDrag>,
    path: &mut Vec<[f64; 3]>,
) -> (Flight, f64) {
    let k = drag.map_or(0.0, |d| {
        0.5 * d.air_density * d.drag_coefficient * std::f64::consts::PI * radius * radius / mass
    });
    if k == 0.0 {
        // y_land = y + vy t - g t^2 / 2, the later root.
        let disc = (s.vy * s.vy + 2.0 * g * (s.y - y_land)).max(0.0);
        let t = (s.vy + disc.sqrt()) / g;
        let samples = 40;
        for i in 1..=samples {
            let tau = t * i as f64 / samples as f64;
            path.push([s.t + tau, s.x + s.vx * tau, s.y + s.vy * tau - 0.5 * g * tau * tau]);
        }
        let landed = Flight {
            t: s.t + t,
            x: s.x + s.vx * t,
            y: y_land,
            vx: s.vx,
            vy: -disc.sqrt(),
        };
        return (landed, 0.0);
    }
    let h = 1e-4;
    let rhs = |st: [f64; 4]| {
        let sp = st[2].hypot(st[3]);
        [st[2], st[3], -k * sp * st[2], -g - k * sp * st[3]]
    };
    let mut st = [s.x, s.y, s.vx, s.vy];
    let mut t = s.t;
    let mut work = 0.0;
    let mut steps = 0usize;
    loop {
        let k1 = rhs(st);
        let mid = |a: [f64; 4], b: [f64; 4], f: f64| std::array::from_fn::<f64, 4, _>(|i| a[i] + f * b[i]);
        let k2 = rhs(mid(st, k1, 0.5 * h));
        let k3 = rhs(mid(st, k2, 0.5 * h));
        let k4 = rhs(mid(st, k3, h));
        let next: [f64; 4] = std::array::from_fn(|i| st[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        // Drag power k m |v|^3 by Simpson's rule over the step.
        let p = |a: [f64; 4]| k * mass * a[2].hypot(a[3]).powi(3);
        let midpoint = mid(st, k2, 0.5 * h);
        let dw = h / 6.0 * (p(st) + 4.0 * p(midpoint) + p(next));
        if next[1] <= y_land && next[3] < 0.0 {
            let f = (st[1] - y_land) / (st[1] - next[1]);
            let lerp: [f64; 4] = std::array::from_fn(|i| st[i] + f * (next[i] - st[i]));
            work += f * dw;
            path.push([t + f * h, lerp[0], lerp[1]]);
            let landed = Flight {
                t: t + f * h,
                x: lerp[0],
                y: y_land,
                vx: lerp[2],
                vy: lerp[3],
            };
            return (landed, work);
        }
        work += dw;
        st = next;
        t += h;
        steps += 1;
        if steps.is_multiple_of(20) {
            path.push([t, st[0], st[1]]);
        }
    }
}
