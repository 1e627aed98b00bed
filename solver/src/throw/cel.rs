//! A throw with the coupled model: every impact a CEL run, the deformable ball carried
//! through the flights between them with its vibration and its viscoelastic memory.
//!
//! # Model
//! * **Impacts**: each impact is a CEL run of the scenario (its sphere, water, tank, grid
//!   and coupling; `stop_when_settled` on) **in undisturbed water**: the waves and the cavity
//!   of the earlier impacts are taken to be gone when the ball comes down again (the same
//!   assumption as the ROM throw). The first impact is exactly `ricochet run` of the scenario
//!   (the same code path, step for step). A later impact starts from the ball's state at its
//!   landing ([`BallState`]: shape, nodal velocities, Prony variables), its centre of mass put
//!   at x = `impact.start_x` (the tank's start) and at the height it landed at, so its lowest
//!   point is at `impact.clearance` above the still surface (to one flight step, |v_y| dt);
//!   `impact.v0`, `impact.beta` and `impact.spin` are set to the landing's centre velocity and
//!   mean spin (they enter the energy ratio's landing kinetic energy and the lowered sound
//!   speed's flow-speed check, not the ball's motion, which is the state's).
//! * **Exit**: an impact whose outcome is `skip` ends when the CEL run settles it (the ball
//!   rising, out of contact, its lowest point half a radius above the surface and able to
//!   clear the observation time: [`crate::metrics::settled_outcome_for`]); the water is then
//!   dropped and the same FE ball flies on (the leapfrog goes on unbroken).
//! * **Flight**: the FE model alone, M a = f_int(x) + M g + f_drag, with no fluid grid
//!   ([`fly_solid`]), with the ROM throw's optional quadratic drag on the centre,
//!   f_drag = -1/2 rho_air C_d pi R^2 |v_c| v_c, spread over the nodes in proportion to their
//!   mass (a uniform acceleration: it moves the centre and leaves the vibration alone), until
//!   the lowest surface point comes down to `impact.clearance` (the first step that ends at or
//!   below it while the centre descends). The step is held: dt = 0.8 dt_stable when set, cut
//!   to 0.8 dt_stable as soon as the stable step falls below it, and raised every 1000 steps
//!   to 0.8 of that window's smallest stable step if that is larger ([`FLIGHT_STEP_FRACTION`],
//!   [`FLIGHT_STEP_WINDOW`]). The leapfrog keeps a vibration's energy only at a constant
//!   step; a step re-set to the stable one at every step (which moves with the ringing) loses
//!   energy steadily.
//! * **End**: as the ROM throw ([`super::ThrowEnd`]); landing speed and angle are those of
//!   the centre of mass.
//!
//! # Energy books
//! With E = E_k + E_strain + E_hourglass + E_gravity of the FE ball (whole ball, nodal
//! kinetic energy of the synchronized velocities, gravity -sum m_a g . x_a), at release E_0
//! (the scenario's undeformed ball moving rigidly) and at the end E_end,
//!
//! E_0 = E_end + sum (W_water + W_interface + D_impact) + sum (D_flight + W_drag) + residual,
//!
//! with W_water the work done on the water and W_interface what the penalty interface absorbed
//! (the coupling's books), D the viscous dissipation (the solid's stress work minus its stored
//! energy) and W_drag the drag's work. The residual is the sum of the impacts' own coupled
//! balance errors ([`super::ThrowReport::impact_energy_error`], a few per cent at coarse
//! resolution) and the flights' leapfrog error (orders smaller); it is
//! [`super::ThrowReport::balance_error`] over E_0. Nothing is dropped: the vibration is
//! carried ([`super::Skip::landing_deformation`]), `vibration_dropped` is 0.
use crate::cel::{self, InitialBall};
use crate::fem::{BallState, Body, BodyMetrics, Solid};
use crate::metrics::Outcome;
use crate::run::{RunControl, RunError};
use crate::scenario::{ModelKind, Scenario, ScenarioError};

use super::{AirDrag, Skip, ThrowEnd, ThrowReport, ThrowSpec};

/// The flight's step over the solid's stable step when it is set (-); the step is then held
/// (module docs, **Flight**).
pub const FLIGHT_STEP_FRACTION: f64 = 0.8;
/// Steps of the window over which the flight's step may grow again (-).
pub const FLIGHT_STEP_WINDOW: u64 = 1000;
/// Interval of the centre's path recorded in flight (s).
pub const FLIGHT_PATH_INTERVAL: f64 = 5e-4;
/// Longest flight followed (s): a flight that has not come down by then is an error.
pub const MAX_FLIGHT_TIME: f64 = 30.0;

/// What a free flight of the FE ball did (whole ball).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeFlight {
    /// Flight time (s).
    pub duration: f64,
    /// Steps taken.
    pub steps: u64,
    /// Times the step was reset (the stable step fell below it).
    pub step_changes: u64,
    /// Work done against air drag (J), sum over steps of -f_drag . (x^(n+1) - x^n).
    pub drag_work: f64,
}

/// Flies the FE ball `solid` under gravity (and drag of `k` = 1/2 rho_air C_d pi R^2 / M,
/// 1/m; 0 without) at the held step of the module docs until its lowest surface point is at or below `y_land`
/// (m) while its centre descends (module docs). Appends the centre's path every
/// [`FLIGHT_PATH_INTERVAL`] to `path` as (t_offset + t, x + x_offset, y); the path is
/// reserved before the loop, which then allocates nothing.
pub fn fly_solid(
    solid: &mut Solid,
    y_land: f64,
    k: f64,
    t_offset: f64,
    x_offset: f64,
    path: &mut Vec<[f64; 3]>,
) -> Result<FeFlight, RunError> {
    let mirror = solid.mesh().mirror_factor();
    let mass: f64 = solid.nodal_masses().iter().sum();
    let g = -solid.options().gravity[1];
    let m0 = solid.metrics();
    let (c, v) = (m0.centre_of_mass, solid.centre_velocity());
    // Vacuum flight time of the centre to its landing height (the later root), to reserve.
    let drop = c[1] - m0.surface_min[1];
    let disc = (v[1] * v[1] + 2.0 * g * (c[1] - drop - y_land).max(0.0)).max(0.0);
    let predicted = if g > 0.0 { (v[1] + disc.sqrt()) / g } else { 1.0 };
    path.reserve((1.5 * predicted / FLIGHT_PATH_INTERVAL) as usize + 16);
    // The nodal masses, copied once: the loop sets forces while it reads them.
    let masses: Vec<f64> = if k > 0.0 {
        solid.nodal_masses().to_vec()
    } else {
        Vec::new()
    };
    let mut t = 0.0;
    let mut steps = 0u64;
    let mut drag_work = 0.0;
    let mut next_sample = FLIGHT_PATH_INTERVAL;
    let mut dt = FLIGHT_STEP_FRACTION * solid.stable_dt();
    let mut changes = 0u64;
    let mut window_min = f64::INFINITY;
    loop {
        // Drag on the centre from its velocity of the last step, v_c^(n-1/2).
        let vc = solid.centre_velocity();
        let a_drag = if k > 0.0 {
            let speed = vc[0].hypot(vc[1]);
            [-k * speed * vc[0], -k * speed * vc[1]]
        } else {
            [0.0, 0.0]
        };
        if k > 0.0 {
            let f = solid.external_forces_mut();
            for (a, &m) in masses.iter().enumerate() {
                f.x[a] = m * a_drag[0];
                f.y[a] = m * a_drag[1];
            }
        }
        let stable = solid.stable_dt();
        window_min = window_min.min(stable);
        if dt > stable {
            dt = FLIGHT_STEP_FRACTION * stable;
            changes += 1;
        } else if steps > 0 && steps.is_multiple_of(FLIGHT_STEP_WINDOW) {
            let next = FLIGHT_STEP_FRACTION * window_min;
            if next > dt {
                dt = next;
                changes += 1;
            }
            window_min = f64::INFINITY;
        }
        solid.step(dt).map_err(|source| RunError::Fem {
            time: t_offset + t,
            source,
        })?;
        t += dt;
        steps += 1;
        let vn = solid.centre_velocity();
        // The drag's work over the step: -M a_drag . v_c^(n+1/2) dt (whole ball).
        drag_work -= mirror * mass * (a_drag[0] * vn[0] + a_drag[1] * vn[1]) * dt;
        let landed = vn[1] < 0.0 && solid.surface_min_y() <= y_land;
        if t >= next_sample || landed {
            while next_sample <= t {
                next_sample += FLIGHT_PATH_INTERVAL;
            }
            let c = centre_of_mass(solid);
            path.push([t_offset + t, c[0] + x_offset, c[1]]);
        }
        if landed {
            return Ok(FeFlight {
                duration: t,
                steps,
                step_changes: changes,
                drag_work,
            });
        }
        if t > MAX_FLIGHT_TIME {
            return Err(RunError::Numerical {
                time: t_offset + t,
                message: format!("the ball has not come down after a flight of {MAX_FLIGHT_TIME} s"),
            });
        }
    }
}

/// Centre of mass (x, y) of a solid (m), of the current positions, without allocating.
fn centre_of_mass(solid: &Solid) -> [f64; 2] {
    let (p, m) = (solid.positions(), solid.nodal_masses());
    let (mut total, mut x, mut y) = (0.0, 0.0, 0.0);
    for a in 0..m.len() {
        total += m[a];
        x += m[a] * p.x[a];
        y += m[a] * p.y[a];
    }
    [x / total, y / total]
}

/// The kinematics of a ball state: centre velocity (m/s), mean spin about z (rad/s) and its
/// deformation energy (J, whole ball): strain + hourglass + E_k - 1/2 M |v_c|^2 - 1/2 omega . L
/// (strain and hourglass of the solid now, which the state was taken from).
pub fn landing_of(solid: &Solid, state: &BallState) -> ([f64; 3], f64, f64) {
    let mesh = solid.mesh();
    let masses = solid.nodal_masses();
    let m = BodyMetrics::measure(
        masses,
        state.offsets(),
        state.velocities(),
        &mesh.surface_nodes,
        mesh.symmetry,
    );
    let e = solid.energy_snapshot();
    let mirror = mesh.mirror_factor();
    let v = m.velocity;
    let l = m.angular_momentum;
    let w = m.angular_velocity;
    let rigid =
        0.5 * m.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + 0.5 * (w[0] * l[0] + w[1] * l[1] + w[2] * l[2]);
    let deformation = mirror * (e.kinetic + e.strain + e.hourglass) - rigid;
    (v, w[2], deformation)
}

/// The deformable FE ball of a CEL impact's end.
fn into_solid(body: Body) -> Result<Box<Solid>, RunError> {
    match body {
        Body::Deformable(s) => Ok(s),
        Body::Rigid(_) => Err(rigid_refused()),
    }
}

fn rigid_refused() -> RunError {
    RunError::Scenario(ScenarioError::Invalid {
        field: "sphere.rigid".into(),
        value: 1.0,
        reason: "a CEL throw carries the deformable ball through its flights: the sphere must not be rigid".into(),
    })
}

/// Follows a throw with the CEL model (module docs).
pub fn throw_cel(scenario: &Scenario, spec: &ThrowSpec, control: &RunControl) -> Result<ThrowReport, RunError> {
    let started = std::time::Instant::now();
    spec.validate()?;
    let mut base = scenario.clone();
    base.model = ModelKind::Cel;
    base.stop_when_settled = true;
    base.validate()?;
    let eff = base.effective();
    if eff.sphere.rigid {
        return Err(rigid_refused());
    }
    let radius = eff.sphere.radius;
    let start_x = base.impact.start_x;
    let clearance = eff.impact.clearance;
    let mut impacts: Vec<Skip> = Vec::new();
    let mut trajectory: Vec<[f64; 3]> = Vec::new();
    let (mut t0, mut x0) = (0.0, 0.0);
    let (mut speed, mut angle, mut spin) = (base.impact.v0, base.impact.beta, base.impact.spin);
    let mut state: Option<BallState> = None;
    let mut landing_deformation = 0.0;
    let (mut water, mut interface, mut dissipation, mut flight_dissipation, mut drag_work) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut impact_errors = 0.0;
    let mut flight_wall_time = 0.0;
    let mut initial_energy = None;
    let mut final_energy;
    let end = loop {
        let mut s = base.clone();
        s.impact.v0 = speed;
        s.impact.beta = angle;
        s.impact.spin = spin;
        let initial = state.as_ref().map(|st| InitialBall {
            state: st,
            centre: [start_x, st.centre()[1], 0.0],
        });
        let imp = cel::run_from_state(&s, control, initial)?;
        let report = &imp.report.report;
        let series = &report.series;
        let sum = &report.summary;
        let last = series.len() - 1;
        let mut solid = into_solid(imp.body)?;
        let mirror = solid.mesh().mirror_factor();
        let start = imp.start_energy.ok_or_else(rigid_refused)?;
        if initial_energy.is_none() {
            initial_energy = Some(mirror * start.mechanical());
        }
        for i in 0..series.len() {
            trajectory.push([t0 + series.time[i], x0 + series.x[i] - start_x, series.y[i]]);
        }
        let contact_x = sum
            .first_contact_time
            .and_then(|tc| series.time.iter().position(|&t| t >= tc))
            .map_or(series.x[0], |i| series.x[i]);
        let exit = solid.energy_snapshot();
        let impact_dissipation = mirror * exit.dissipation;
        water += series.water_energy[last];
        interface += imp.interface_work;
        dissipation += impact_dissipation;
        impact_errors += series.energy_error[last];
        final_energy = mirror * exit.mechanical();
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
            dissipation: impact_dissipation,
            vibration_dropped: 0.0,
            spacing: None,
            landing_deformation,
            interface_work: imp.interface_work,
            flight_dissipation: 0.0,
        });
        let stop = match sum.outcome {
            Outcome::Sink => Some(ThrowEnd::Sink),
            Outcome::Transitional => Some(ThrowEnd::Transitional),
            Outcome::Skip if impacts.len() >= spec.max_skips => Some(ThrowEnd::MaxSkips),
            Outcome::Skip => None,
        };
        let t_exit = t0 + series.time[last];
        if let Some(end) = stop {
            t0 = t_exit;
            break end;
        }
        // Free flight of the FE ball to the next landing.
        let k = spec.air_drag.map_or(0.0, |d: AirDrag| {
            let mass = mirror * solid.mass();
            0.5 * d.air_density * d.drag_coefficient * std::f64::consts::PI * radius * radius / mass
        });
        let flight_started = std::time::Instant::now();
        let flight = fly_solid(&mut solid, clearance, k, t_exit, x0 - start_x, &mut trajectory)?;
        flight_wall_time += flight_started.elapsed().as_secs_f64();
        let landed = solid.energy_snapshot();
        let d_flight = mirror * (landed.dissipation - exit.dissipation);
        flight_dissipation += d_flight;
        drag_work += flight.drag_work;
        if let Some(s) = impacts.last_mut() {
            s.flight_dissipation = d_flight;
        }
        final_energy = mirror * landed.mechanical();
        let st = solid.ball_state();
        let (v, w, deformation) = landing_of(&solid, &st);
        landing_deformation = deformation;
        t0 = t_exit + flight.duration;
        x0 += st.centre()[0] - start_x;
        speed = v[0].hypot(v[1]);
        angle = (-v[1]).atan2(v[0]).to_degrees();
        spin = w;
        state = Some(st);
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
    let initial_energy = initial_energy.unwrap_or(0.0);
    let skip_count = impacts.iter().filter(|s| s.outcome == Outcome::Skip).count();
    let range = impacts.last().map_or(0.0, |s| s.x_contact) - impacts.first().map_or(0.0, |s| s.x_contact);
    let books = final_energy + water + interface + dissipation + flight_dissipation + drag_work;
    let balance_error = (initial_energy - books).abs() / initial_energy.abs().max(f64::MIN_POSITIVE);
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
        vibration_dropped: 0.0,
        air_drag_work: drag_work,
        interface_work: interface,
        flight_dissipation,
        balance_error,
        impact_energy_error: impact_errors,
        impacts,
        trajectory,
        wall_time: started.elapsed().as_secs_f64(),
        flight_wall_time,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cel::setup::build_body;

    /// The seed ball on the CI mesh (12.5 mm), at the scenario's start, moving at `v` (m/s)
    /// with a squeeze on top: v_y += eps (y - y_c), eps = 60 1/s (about 1.5 m/s at the poles,
    /// no momentum), so it flies ringing.
    fn ringing_ball(v: [f64; 2], eps: f64) -> Box<Solid> {
        let mut s = Scenario::default();
        s.sphere.mesh_size = 0.0125;
        s.impact.v0 = v[0].hypot(v[1]);
        s.impact.beta = (-v[1]).atan2(v[0]).to_degrees();
        let body = build_body(&s.effective()).unwrap();
        let Body::Deformable(mut solid) = body else {
            unreachable!("a deformable ball")
        };
        let yc = solid.metrics().centre_of_mass[1];
        let y: Vec<f64> = solid.positions().y.to_vec();
        let vel = solid.velocities_mut();
        for (a, y) in y.iter().enumerate() {
            vel.y[a] += eps * (y - yc);
        }
        solid
    }

    /// Deformation energy of a solid now (whole ball, J): its energies less the rigid motion's.
    fn deformation(solid: &Solid) -> f64 {
        landing_of(solid, &solid.ball_state()).2
    }

    /// Free flight of the FE ball, thrown up at (5, 3) m/s and ringing: the centre of mass
    /// follows the parabola to round-off (1e-9 m: the leapfrog is exact for a constant
    /// acceleration and the internal forces sum to zero), the horizontal momentum is
    /// constant and the vertical one changes by M g t (1e-12 relative), and the energy
    /// (kinetic + strain + hourglass + gravity) falls by the viscous dissipation, within
    /// 2 % of the vibration energy (measured 0.6 %; 8e-5 of the kinetic energy): the
    /// leapfrog keeps a vibration of frequency omega to O((omega dt)^2 / 8), about 0.5 % for
    /// the fundamental at the stable step, an error that oscillates and does not grow. The
    /// ball lands with most of its vibration (the Prony times are 0.66 s and longer).
    #[test]
    fn free_flight_follows_the_parabola_and_keeps_its_books() {
        let mut solid = ringing_ball([5.0, 3.0], 60.0);
        let m0 = solid.metrics();
        let (c0, v0) = (m0.centre_of_mass, m0.velocity);
        let e0 = solid.energy_snapshot();
        let mirror = solid.mesh().mirror_factor();
        let vib0 = deformation(&solid);
        let g = 9.81;
        let mut path = Vec::new();
        let flight = fly_solid(&mut solid, 0.001, 0.0, 0.0, 0.0, &mut path).unwrap();
        let t = flight.duration;
        assert!((t - 2.0 * 3.0 / g).abs() < 0.01, "flight time {t}");
        for p in &path {
            let tau = p[0];
            let x = c0[0] + v0[0] * tau;
            let y = c0[1] + v0[1] * tau - 0.5 * g * tau * tau;
            assert!(
                (p[1] - x).abs() < 1e-9 && (p[2] - y).abs() < 1e-9,
                "t {tau}: {p:?} vs ({x}, {y})"
            );
        }
        let m1 = solid.metrics();
        let mass = m1.mass;
        // v^(n-1/2) of the last step: the centre's velocity half a step back.
        assert!((m1.momentum[0] - mass * v0[0]).abs() < 1e-12 * mass * v0[0].abs());
        let e1 = solid.energy_snapshot();
        let st = solid.ball_state();
        let (v_land, _, vib1) = landing_of(&solid, &st);
        assert!((v_land[1] - (v0[1] - g * t)).abs() < 1e-9, "{v_land:?}");
        let dissipated = mirror * (e1.dissipation - e0.dissipation);
        let residual = mirror * (e0.mechanical() - e1.mechanical()) - dissipated;
        println!(
            "flight {:.4} s, {} steps: vibration {vib0:.4e} -> {vib1:.4e} J, dissipated {dissipated:.3e} J, \
             energy residual {residual:.2e} J ({:.1e} of the vibration)",
            t,
            flight.steps,
            residual.abs() / vib0
        );
        assert!(residual.abs() < 2e-2 * vib0, "residual {residual}");
        assert!(vib1 > 0.5 * vib0 && (vib1 - (vib0 - dissipated)).abs() < 2e-2 * vib0);
        assert!(dissipated > 0.0);
    }

    /// The state is carried, not reset: a solid built anew and put in the landed ball's state
    /// has the same energies (1e-9 relative) and the same vibration, and steps on as the
    /// original would (positions equal to 1e-12 m after 200 steps).
    #[test]
    fn a_ball_put_in_a_state_goes_on_ringing() {
        let mut solid = ringing_ball([5.0, 1.0], 60.0);
        let mut path = Vec::new();
        fly_solid(&mut solid, 0.001, 0.0, 0.0, 0.0, &mut path).unwrap();
        let st = solid.ball_state();
        let mut fresh = ringing_ball([0.0, 0.0], 0.0);
        assert!(deformation(&fresh).abs() < 1e-12, "{}", deformation(&fresh));
        fresh.set_ball_state(&st, st.centre()).unwrap();
        let (a, b) = (solid.energy_snapshot(), fresh.energy_snapshot());
        for (x, y) in [
            (a.kinetic, b.kinetic),
            (a.strain, b.strain),
            (a.hourglass, b.hourglass),
            (a.gravity, b.gravity),
        ] {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-30), "{a:?} vs {b:?}");
        }
        assert!(
            b.dissipation.abs() < 1e-12 * b.strain,
            "dissipation counts from the state"
        );
        let (va, vb) = (deformation(&solid), deformation(&fresh));
        assert!(va > 0.0 && (va - vb).abs() < 1e-9 * va, "{va} vs {vb}");
        let (ha, hb) = (solid.ball_state(), fresh.ball_state());
        let scale = ha.viscous_state().iter().fold(0.0_f64, |m, h| m.max(h.abs()));
        let diff = ha
            .viscous_state()
            .iter()
            .zip(hb.viscous_state())
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            scale > 0.0 && diff <= 1e-9 * scale,
            "Prony variables differ by {diff} of {scale}"
        );
        for _ in 0..200 {
            let dt = solid.stable_dt().min(fresh.stable_dt());
            solid.step(dt).unwrap();
            fresh.step(dt).unwrap();
        }
        let (p, q) = (solid.positions(), fresh.positions());
        let worst = (0..p.x.len())
            .map(|i| {
                (p.x[i] - q.x[i])
                    .abs()
                    .max((p.y[i] - q.y[i]).abs())
                    .max((p.z[i] - q.z[i]).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "positions differ by {worst} m");
    }

    /// Moved elsewhere, the state keeps its shape and motion: offsets and velocities equal,
    /// energies equal but the gravity potential (shifted by M g dy).
    #[test]
    fn a_state_placed_elsewhere_is_the_same_ball() {
        let mut solid = ringing_ball([5.0, 1.0], 60.0);
        let mut path = Vec::new();
        fly_solid(&mut solid, 0.001, 0.0, 0.0, 0.0, &mut path).unwrap();
        let st = solid.ball_state();
        let mut fresh = ringing_ball([0.0, 0.0], 0.0);
        let c = st.centre();
        fresh.set_ball_state(&st, [c[0] - 0.4, c[1] + 0.01, 0.0]).unwrap();
        let (a, b) = (solid.energy_snapshot(), fresh.energy_snapshot());
        assert!((a.strain - b.strain).abs() < 1e-9 * a.strain);
        assert!((a.kinetic - b.kinetic).abs() < 1e-12 * a.kinetic);
        let dg = fresh.mass() * 9.81 * 0.01;
        assert!((b.gravity - a.gravity - dg).abs() < 1e-9 * dg);
        let f = fresh.ball_state();
        assert!((f.centre()[0] - (c[0] - 0.4)).abs() < 1e-12);
        let worst = (0..st.offsets().x.len())
            .map(|i| (st.offsets().y[i] - f.offsets().y[i]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
    }

    /// With air drag the flight is shorter and lower, and the books close with the drag's
    /// work (2 % of the vibration energy as without drag; measured 1.0 %, 1e-5 of the kinetic
    /// energy).
    #[test]
    fn free_flight_with_drag_books_the_drag_work() {
        let mut solid = ringing_ball([20.0, 3.0], 60.0);
        let mirror = solid.mesh().mirror_factor();
        let e0 = solid.energy_snapshot();
        let vib0 = deformation(&solid);
        let k = 0.5 * 1.2 * 0.47 * std::f64::consts::PI * 0.0254f64.powi(2) / (mirror * solid.mass());
        let mut path = Vec::new();
        let flight = fly_solid(&mut solid, 0.001, k, 0.0, 0.0, &mut path).unwrap();
        let e1 = solid.energy_snapshot();
        let residual = mirror * (e0.mechanical() - e1.mechanical())
            - mirror * (e1.dissipation - e0.dissipation)
            - flight.drag_work;
        println!(
            "drag: flight {:.4} s, drag work {:.4e} J, residual {residual:.2e} J",
            flight.duration, flight.drag_work
        );
        assert!(flight.drag_work > 0.0 && flight.duration < 2.0 * 3.0 / 9.81);
        assert!(residual.abs() < 2e-2 * vib0, "residual {residual}");
    }
}
