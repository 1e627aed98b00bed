//! The reduced-order impact model (ROM): an ODE model of one impact, milliseconds per run,
//! with the same scenario, material and metrics types as the CEL run, so the service, sweeps
//! and the diagnosis run either with `model = "rom"` or `"cel"`.
//!
//! # Model
//! * **Water** ([`hydrodynamics`]): a Birkhoff / Johnson-Reid pressure p = C_p rho_w |V|^2 / 2
//!   on the wetted part of the surface (below the undisturbed surface y = 0, facing the
//!   motion), normal to it: lift on the waterplane area, drag on the immersed cross-section,
//!   computed in closed form on the deformed spheroid, so pancaking raises lift; Archimedes
//!   buoyancy on the submerged volume; optional Coulomb friction on the normal force, which
//!   slows and spins the sphere.
//! * **Sphere** ([`deformation`], [`viscous`]): planar rigid motion with spin plus two
//!   deformation coordinates of a pseudo-rigid body: the n = 2 flattening strain, with the
//!   restoring force of the hyperelastic law at any amplitude (softened on the flattened side
//!   by a closure coefficient, for the local flattening of the loaded bottom) and the modal
//!   mass set by Lamb's frequency for the sphere's Poisson's ratio, and the volumetric strain
//!   with the law's bulk modulus. The Prony terms are internal variables of the flattening: hyperelastic Maxwell
//!   branches, so a fast relaxation term dissipates energy.
//! * **Numerics** ([`integrator`], [`dynamics`]): fixed-step RK4 with at least 30 steps per
//!   period of the stiffer side of the n = 2 mode (5e-5 s for the seed sphere) on a grid that
//!   divides the sample interval; contact changes, peaks of the flattening, sinking and leaving
//!   the tank are located to 1e-12 s and sampled exactly, so the metrics
//!   (collision time, deformation time, exit velocity, peak aspect ratio) are smooth in the
//!   parameters, as a least-squares fit needs.
//! * **Closure** ([`closure`]): the documented coefficients, fitted to CEL results by
//!   [`calibrate`].
//!
//! # Metrics
//! The run records a [`TimeSeries`] and computes [`Summary::evaluate`], the definitions shared
//! with the CEL run: contact = a wetted area exists, aspect ratio = the spheroid's, strain
//! energy = the modes' stored energy (long-term spring, branches, volume), water energy = the
//! work of all water loads (pressure, buoyancy, friction); the outcome is read at the
//! scenario's `outputs.outcome_observation_delay` after the first contact
//! ([`Summary::evaluate_observed`]). It stops when [`settled_outcome_for`] settles the outcome
//! both at that observation time and at the end (for a skip, once the sphere also cannot reach
//! the surface again with its present deformation energy: the ROM's free vibration is nearly
//! undamped, and stopping at the first instant the ringing lifts the bottom half a radius
//! would make the collision time jump with the phase of the ringing), when the sphere leaves
//! the tank (as the CEL run must), or at the scenario's duration.
//!
//! Not modelled: added mass and the water's own wave and cavity dynamics (their effect is in
//! C_p), tilt of the flattening axis, modes above n = 2, the hydrostatic squeeze of the shape,
//! friction's load on the modes.
pub mod calibrate;
pub mod closure;
pub(crate) mod deformation;
pub(crate) mod dynamics;
pub(crate) mod hydrodynamics;
pub(crate) mod integrator;
pub mod shell;
pub(crate) mod viscous;

use std::time::Instant;

pub use closure::RomClosure;

use dynamics::{DISSIPATION, EPS_RATE, ImpactDynamics, SPIN, STATE_LEN, STATE_NAMES, State, VX, VY, WATER, X, Y};
use hydrodynamics::contact_margin;
use integrator::{Stepper, locate_zero};

use crate::metrics::{Outcome, Sample, Summary, TimeSeries, settled_outcome_for};
use crate::run_types::{Progress, RunControl, RunError, RunReport, StopReason};
use crate::scenario::{ModelKind, SOLVER_VERSION, Scenario};

/// Largest number of events handled inside one step (a guard; real steps have at most two).
const MAX_EVENTS_PER_STEP: usize = 8;
/// Time tolerance of event location (s).
const EVENT_TOLERANCE: f64 = 1e-12;
/// Steps between cancellation checks.
const CANCEL_CHECK_INTERVAL: u64 = 256;
/// Steps between progress reports.
const PROGRESS_INTERVAL: u64 = 4096;
/// Steps between checks of a settled skip (each costs a bisection on the modal energy).
const SETTLE_CHECK_INTERVAL: u64 = 8;
/// Number of event functions.
const EVENTS: usize = 4;
/// Event: a wetted area appears or vanishes.
const CONTACT: usize = 0;
/// Event: a peak of the flattening (d eps/dt = 0).
const PEAK: usize = 1;
/// Event: the top is a radius under the surface (settled sink).
const SUNK: usize = 2;
/// Event: the sphere leaves the tank.
const OUTSIDE: usize = 3;

/// Runs one impact with the default closure (the `ModelKind::Rom` arm of [`crate::run::run`]).
pub fn run(scenario: &Scenario, control: &RunControl) -> Result<RunReport, RunError> {
    run_with_closure(scenario, &RomClosure::default(), control)
}

/// Runs one impact with a given closure. The scenario's extensions are applied
/// ([`Scenario::effective`]); `fluid_resolution` has no effect (the ROM has no fluid grid).
pub fn run_with_closure(
    scenario: &Scenario,
    closure: &RomClosure,
    control: &RunControl,
) -> Result<RunReport, RunError> {
    let started = Instant::now();
    scenario.validate()?;
    closure.validate()?;
    let effective = scenario.effective();
    effective.validate()?;
    let outcome = simulate(&effective, closure, control)?;
    let summary = Summary::evaluate_observed(
        &outcome.series,
        effective.initial_kinetic_energy(),
        effective.outputs.outcome_observation_delay,
    )
    .ok_or(RunError::Numerical {
        time: 0.0,
        message: "the ROM recorded no samples".into(),
    })?;
    Ok(RunReport {
        model: ModelKind::Rom,
        scenario: scenario.clone(),
        summary,
        stop_reason: outcome.stop_reason,
        steps: outcome.steps,
        wall_time: started.elapsed().as_secs_f64(),
        sound_speed: effective.water.sound_speed,
        solver_version: SOLVER_VERSION.to_string(),
        series: outcome.series,
    })
}

/// The raw result of [`simulate`].
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The recorded series.
    pub series: TimeSeries,
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Grid steps taken.
    pub steps: u64,
    /// The grid step (s).
    pub time_step: f64,
}

/// The time step of a run: the sample interval divided into k equal steps, k the smallest
/// integer with steps no longer than `closure.max_time_step`, T / `steps_per_period` with T
/// the period of the stiffer side of the flattening mode, and 0.4 / omega_breathing (RK4
/// phase error below 1e-5 per period).
pub fn time_step(dynamics: &ImpactDynamics, closure: &RomClosure, sample_interval: f64) -> f64 {
    let mut limit = closure.max_time_step;
    if !dynamics.rigid {
        limit = limit
            .min(dynamics.inertia.shortest_period() / closure.steps_per_period)
            .min(0.4 / dynamics.inertia.omega_breathing);
    }
    let k = (sample_interval / limit - 1e-9).ceil().max(1.0);
    sample_interval / k
}

struct Recorder<'a> {
    dynamics: &'a ImpactDynamics,
    series: TimeSeries,
    y0: f64,
    e0: f64,
    /// Time of the first recorded sample in contact (s).
    first_contact: Option<f64>,
}

impl Recorder<'_> {
    fn sample(&self, t: f64, y: &State, e: &[f64]) -> Sample {
        let d = self.dynamics;
        let o = d.observe(y, e);
        let potential = d.mass * d.gravity * (y[Y] - self.y0);
        Sample {
            time: t,
            position: [y[X], y[Y]],
            velocity: [y[VX], y[VY]],
            spin: y[SPIN],
            bottom: o.bottom,
            top: o.top,
            kinetic: o.kinetic,
            strain: o.strain,
            viscous_dissipation: y[DISSIPATION],
            hourglass: 0.0,
            water_energy: y[WATER],
            coupling_force: o.loads.force,
            contact: o.loads.geometry.contact(),
            aspect_ratio: o.aspect_ratio,
            energy_error: o.kinetic + o.strain + potential + y[WATER] + y[DISSIPATION] - self.e0,
        }
    }

    fn record(&mut self, t: f64, y: &State, e: &[f64]) -> Sample {
        let s = self.sample(t, y, e);
        self.series.push(&s);
        if s.contact {
            self.first_contact.get_or_insert(t);
        }
        s
    }
}

fn check_finite(y: &State, e: &[f64], t: f64) -> Result<(), RunError> {
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(RunError::Numerical {
            time: t,
            message: format!("ROM state `{}` is not finite", STATE_NAMES[i]),
        });
    }
    if let Some(i) = e.iter().position(|v| !v.is_finite()) {
        return Err(RunError::Numerical {
            time: t,
            message: format!("ROM branch strain {i} is not finite"),
        });
    }
    Ok(())
}

/// Integrates one impact of an *effective* scenario (extensions already applied; see
/// [`run_with_closure`]) and records its series.
pub fn simulate(s: &Scenario, closure: &RomClosure, control: &RunControl) -> Result<Simulation, RunError> {
    let dynamics = ImpactDynamics::new(s, closure);
    let d = &dynamics;
    let h = time_step(d, closure, s.outputs.sample_interval);
    let per_sample = (s.outputs.sample_interval / h).round() as u64;
    let mut stepper = Stepper::new(d, &s.sphere.elastomer().model.prony, h);
    let total_steps = (s.duration / h - 1e-9).ceil() as u64;
    let period = d.inertia.period();
    let capacity = (s.duration / s.outputs.sample_interval).ceil() as usize
        + 2
        + if d.rigid {
            16
        } else {
            (4.0 * s.duration / period) as usize + 64
        };

    let v = s.impact.velocity();
    let mut y: State = [0.0; STATE_LEN];
    y[X] = s.impact.start_x;
    y[Y] = s.sphere.radius + s.impact.clearance;
    y[VX] = v[0];
    y[VY] = v[1];
    y[SPIN] = s.impact.spin;
    let nb = d.branches.len();
    let mut e = vec![0.0; nb];
    let mut y1: State = [0.0; STATE_LEN];
    let mut e1 = vec![0.0; nb];
    let mut ys: State = [0.0; STATE_LEN];
    let mut es = vec![0.0; nb];

    let mut rec = Recorder {
        dynamics: d,
        series: TimeSeries::with_capacity(capacity),
        y0: y[Y],
        e0: s.initial_kinetic_energy() + 0.5 * d.spin_inertia * y[SPIN] * y[SPIN],
        first_contact: None,
    };
    rec.record(0.0, &y, &e);

    let radius = s.sphere.radius;
    let tank = &s.tank;
    let delay = s.outputs.outcome_observation_delay;
    // Settled at the observation time and at the end (metrics::settled_outcome_for).
    let settled = |rec: &Recorder, probe: &Sample| {
        let t_obs = rec.first_contact.map(|t0| t0 + delay);
        if t_obs.is_none() && !probe.contact {
            return None;
        }
        settled_outcome_for(probe, radius, t_obs.or(Some(probe.time + delay)), s.gravity)
    };
    // Event functions; each event is a change of the sign test `g > 0` inside a step.
    // Sinking (top a radius under) and leaving the tank end the run exactly where they occur,
    // so the collision time and the exit velocity of such runs are not quantised by the grid.
    let events = |y: &State| -> [f64; EVENTS] {
        let k = d.kinematics(y);
        [
            contact_margin(&k),
            y[EPS_RATE],
            -(y[Y] + k.c) - radius,
            (tank.length - y[X] - k.a)
                .min(y[X] - k.a)
                .min(y[Y] - k.c + tank.water_depth),
        ]
    };
    let active = [true, !d.rigid, s.stop_when_settled, true];
    let mut stop_reason = StopReason::Duration;
    let mut steps = 0;
    let mut ended = false;
    let mut g_start = events(&y);
    for n in 0..total_steps {
        let t0 = n as f64 * h;
        let hn = if n + 1 == total_steps { s.duration - t0 } else { h };
        stepper.step(d, &y, &e, hn, &mut y1, &mut e1);
        check_finite(&y1, &e1, t0 + hn)?;

        // Events inside the step, earliest first.
        let g_end = events(&y1);
        let mut g_cur = g_start;
        let mut s_cur = 0.0;
        for _ in 0..MAX_EVENTS_PER_STEP {
            let mut first: Option<(f64, usize)> = None;
            for k in 0..EVENTS {
                let crossed = (g_cur[k] > 0.0) != (g_end[k] > 0.0) && !(k == PEAK && g_cur[k] == 0.0);
                if !active[k] || !crossed {
                    continue;
                }
                let root = locate_zero(s_cur, hn, g_cur[k], g_end[k], EVENT_TOLERANCE, |sub| {
                    stepper.step(d, &y, &e, sub, &mut ys, &mut es);
                    events(&ys)[k]
                });
                if first.is_none_or(|(s0, _)| root < s0) {
                    first = Some((root, k));
                }
            }
            let Some((s_event, kind)) = first else { break };
            if s_event <= s_cur {
                break;
            }
            stepper.step(d, &y, &e, s_event, &mut ys, &mut es);
            let sunk = kind == SUNK && settled(&rec, &rec.sample(t0 + s_event, &ys, &es)) == Some(Outcome::Sink);
            if sunk || kind == OUTSIDE {
                y = ys;
                e.copy_from_slice(&es);
                rec.record(t0 + s_event, &y, &e);
                stop_reason = if kind == SUNK {
                    StopReason::Settled
                } else {
                    StopReason::LeftDomain
                };
                ended = true;
                break;
            }
            if s_event >= hn {
                break;
            }
            rec.record(t0 + s_event, &ys, &es);
            s_cur = s_event;
            g_cur = events(&ys);
        }
        steps = n + 1;
        if ended {
            break;
        }

        y = y1;
        e.copy_from_slice(&e1);
        g_start = g_end;
        let t = t0 + hn;
        let last = n + 1 == total_steps;
        if (n + 1) % per_sample == 0 || last {
            rec.record(t, &y, &e);
        }
        // A settled skip (the sinking and domain ends are events above). The free vibration
        // is nearly undamped: stop only once the ringing can no longer bring the bottom back to
        // the surface, so the collision time does not jump with the phase of the ringing at
        // the first settled instant.
        // A sink that was not yet settled when its event fired (still rising fast enough to
        // reach the surface by the observation time) is caught here.
        let k = d.kinematics(&y);
        let probe = Sample {
            time: t,
            velocity: [y[VX], y[VY]],
            bottom: y[Y] - k.c,
            top: y[Y] + k.c,
            contact: g_end[CONTACT] > 0.0,
            ..Default::default()
        };
        let now_settled = if s.stop_when_settled && steps % SETTLE_CHECK_INTERVAL == 0 {
            settled(&rec, &probe)
        } else {
            None
        };
        if now_settled == Some(Outcome::Sink)
            || (now_settled == Some(Outcome::Skip) && y[Y] - d.reachable_vertical_semi_axis(&y, &e) > 0.5 * radius)
        {
            if !((n + 1) % per_sample == 0 || last) {
                rec.record(t, &y, &e);
            }
            stop_reason = StopReason::Settled;
            break;
        }
        if steps % CANCEL_CHECK_INTERVAL == 0 && control.is_cancelled() {
            return Err(RunError::Cancelled { time: t });
        }
        if steps % PROGRESS_INTERVAL == 0 {
            control.report(Progress {
                time: t,
                duration: s.duration,
                steps,
            });
        }
    }
    control.report(Progress {
        time: rec.series.time.last().copied().unwrap_or(0.0),
        duration: s.duration,
        steps,
    });
    Ok(Simulation {
        series: rec.series,
        stop_reason,
        steps,
        time_step: h,
    })
}
