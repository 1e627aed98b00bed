//! The coupled Eulerian-Lagrangian impact: the half sphere, the half tank and the penalty
//! coupling stepped together (docs/model/design.md sections 3-5).
//!
//! # One step
//!
//! 1. [`Coupling::apply`] reads the sphere (positions x^n, velocities v^(n-1/2)) and the water
//!    (velocities u^n, masses) and adds equal and opposite forces to both;
//! 2. the global step dt = min(water, sphere, penalty) stable steps, each with its own
//!    safety factor (0.8 of the water's acoustic-advective-viscous limit, 0.9 of the
//!    sphere's element bound, 0.9 of the smallest penalty spring's);
//! 3. the sphere and the water each advance by dt with those forces.
//!
//! # What is reported (full sphere)
//!
//! The model is a half (z >= 0); every energy and force in the [`Sample`]s is doubled to the
//! whole sphere's, so the metrics match the reduced-order model's full-sphere quantities.
//! Energies are the sphere's ledger (kinetic, strain, viscous dissipation, hourglass),
//! `water_energy` is the work done on the water by the coupling, and `energy_error` is the
//! coupled balance
//!
//! (E_sphere(t) - E_sphere(0)) + W_water + W_interface,
//!
//! with E_sphere the sphere's total (kinetic + strain + dissipated + hourglass + gravity
//! potential), W_water the work the water's books received, W_interface what the penalty
//! interface absorbed ([`crate::coupling::CouplingLedger::interface_work`]). The three books
//! are kept by three integrators, so the balance is a real check, exact up to the time
//! discretisation (and one step of offset between the books).
//!
//! Contact (for the collision time): the water pushes on the sphere with more than
//! [`CONTACT_FORCE_FRACTION`] of its weight.
//!
//! # Stopping
//!
//! At `duration`; earlier when `stop_when_settled` and [`settled_outcome_for`] says so, with the
//! observation time first contact + `outputs.outcome_observation_delay`
//! (checked at every sample), or when the sphere leaves the water box
//! ([`StopReason::LeftDomain`]). Cancellation is checked every [`CANCEL_CHECK_STEPS`] steps.
pub mod output;
pub mod setup;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::coupling::{Coupling, CutCellCoupling};
use crate::fem::{Body, EnergySnapshot, LagrangianBody};
use crate::fluid::Fluid;
use crate::metrics::{Sample, Summary, TimeSeries, settled_outcome_for};
use crate::run_types::{Progress, RunControl, RunError, RunReport, StopReason};
use crate::scenario::{ModelKind, SOLVER_VERSION, Scenario};

pub use setup::{CelModel, InitialBall, build, build_with_state};

/// Contact means a coupling force above this fraction of the sphere's weight (-).
pub const CONTACT_FORCE_FRACTION: f64 = 0.05;
/// Steps between checks of the cancel flag.
pub const CANCEL_CHECK_STEPS: u64 = 16;

/// Diagnostics of the coupling and the water at one sample (of the simulated half).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CelDiagnostic {
    /// Time (s).
    pub time: f64,
    /// Water in the box (kg).
    pub water_mass: f64,
    /// Water that left through the open sides so far (kg).
    pub water_out: f64,
    /// Water that came in through the sides so far (kg).
    pub water_in: f64,
    /// Water in cells lying wholly inside the sphere (kg): leakage through the coupling.
    pub leaked_mass: f64,
    /// Penalty energy stored (J).
    pub penalty_energy: f64,
    /// Energy absorbed by the interface so far (J).
    pub interface_work: f64,
    /// Work done on the water by the coupling so far (J).
    pub water_work: f64,
    /// Mechanical energy of the water (kinetic + compression + potential) minus its initial
    /// value (J).
    pub water_energy_change: f64,
    /// Coupling impulse the water model dropped so far (N s, magnitude).
    pub dropped_impulse: f64,
    /// Coupling impulse that found no wet face so far (N s, magnitude).
    pub unapplied_impulse: f64,
    /// Wet coupling points.
    pub wet_points: usize,
    /// Largest penetration (m).
    pub max_depth: f64,
    /// Sphere energy balance error of its own ledger (-).
    pub sphere_balance_error: f64,
}

impl CelDiagnostic {
    /// Column names of the diagnostics CSV, with units.
    pub const CSV_HEADER: &'static str = "time_s,water_mass_kg,water_out_kg,water_in_kg,leaked_mass_kg,penalty_energy_J,\
interface_work_J,water_work_J,water_energy_change_J,dropped_impulse_Ns,unapplied_impulse_Ns,wet_points,max_depth_m,sphere_balance_error";

    fn csv_row(&self) -> String {
        format!(
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{:e}",
            self.time,
            self.water_mass,
            self.water_out,
            self.water_in,
            self.leaked_mass,
            self.penalty_energy,
            self.interface_work,
            self.water_work,
            self.water_energy_change,
            self.dropped_impulse,
            self.unapplied_impulse,
            self.wet_points,
            self.max_depth,
            self.sphere_balance_error
        )
    }
}

/// The CEL run's result: the common report plus the coupling's diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CelReport {
    /// What every model reports.
    pub report: RunReport,
    /// Per-sample diagnostics (half model).
    pub diagnostics: Vec<CelDiagnostic>,
    /// Largest leaked water mass over the water the sphere displaces, rho0 V (-).
    pub max_leakage_ratio: f64,
    /// Relative water-mass error: |M(t) - M(0) + out - in| / M(0), largest over the run (-).
    pub mass_error: f64,
    /// Files written (empty without an output directory).
    pub files: Vec<PathBuf>,
}

/// The coupled simulation.
#[derive(Debug)]
pub struct CelSimulation {
    body: Body,
    water: Fluid,
    coupling: Coupling,
    cut: Option<CutCellCoupling>,
    time: f64,
    steps: u64,
    dt_prev: f64,
    radius: f64,
    mirror: f64,
    weight: f64,
    water_energy0: f64,
    water_mass0: f64,
    start_energy: Option<EnergySnapshot>,
}

impl CelSimulation {
    /// A simulation of a built model; `radius` (m) of the undeformed sphere.
    pub fn new(model: CelModel, radius: f64) -> Self {
        let CelModel {
            body,
            water,
            coupling,
            cut,
        } = model;
        let mirror = body.mesh().mirror_factor();
        let weight = body.metrics().mass * water.config().gravity[1].abs();
        let wl = water.ledger();
        let start_energy = match &body {
            Body::Deformable(solid) => Some(solid.energy_snapshot()),
            Body::Rigid(_) => None,
        };
        Self {
            start_energy,
            body,
            water,
            coupling,
            cut,
            time: 0.0,
            steps: 0,
            dt_prev: 0.0,
            radius,
            mirror,
            weight,
            water_energy0: wl.total_energy(),
            water_mass0: wl.water_mass,
        }
    }

    /// The simulation of a scenario (validated, extensions applied).
    pub fn from_scenario(s: &Scenario) -> Result<Self, RunError> {
        s.validate()?;
        let s = s.effective();
        Ok(Self::new(setup::build(&s)?, s.sphere.radius))
    }

    /// The sphere.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The sphere, to prescribe its motion.
    pub fn body_mut(&mut self) -> &mut Body {
        &mut self.body
    }

    /// The sphere, taking the simulation apart (e.g. to fly it on after the impact).
    pub fn into_body(self) -> Body {
        self.body
    }

    /// The water.
    pub fn water(&self) -> &Fluid {
        &self.water
    }

    /// The penalty coupling.
    pub fn coupling(&self) -> &Coupling {
        &self.coupling
    }

    /// The cut-cell coupling, when the scenario chose it.
    pub fn cut_cell(&self) -> Option<&CutCellCoupling> {
        self.cut.as_ref()
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Radius of the undeformed sphere (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Whole bodies per simulated part (2 for the half model).
    pub fn mirror(&self) -> f64 {
        self.mirror
    }

    /// Water mass at the start (kg, simulated part).
    pub fn initial_water_mass(&self) -> f64 {
        self.water_mass0
    }

    /// One coupled step with the global stable step, at most `dt_max` (s). Returns dt (s).
    pub fn step(&mut self, dt_max: f64) -> Result<f64, RunError> {
        if let Some(cut) = &mut self.cut {
            cut.apply(&mut self.body, &self.water, self.dt_prev);
            let dt = self.water.stable_dt().min(self.body.stable_dt()).min(dt_max);
            let time = self.time;
            self.body.step(dt).map_err(|source| RunError::Fem { time, source })?;
            cut.step_water(&self.body, &mut self.water, dt)
                .map_err(|source| RunError::Fluid { time, source })?;
            self.time += dt;
            self.steps += 1;
            self.dt_prev = dt;
            return Ok(dt);
        }
        self.coupling.apply(&mut self.body, &mut self.water, self.dt_prev);
        let dt = self
            .water
            .stable_dt()
            .min(self.body.stable_dt())
            .min(self.coupling.stable_dt())
            .min(dt_max);
        let time = self.time;
        self.body.step(dt).map_err(|source| RunError::Fem { time, source })?;
        self.water.step(dt).map_err(|source| RunError::Fluid { time, source })?;
        self.time += dt;
        self.steps += 1;
        self.dt_prev = dt;
        Ok(dt)
    }

    /// Coupling force on the whole sphere (N).
    pub fn coupling_force(&self) -> [f64; 3] {
        let f = match &self.cut {
            Some(cut) => cut.ledger().force_on_solid,
            None => self.coupling.ledger().force_on_solid,
        };
        f.map(|f| f * self.mirror)
    }

    /// Work done on the water by the sphere so far (J, simulated half): the penalty
    /// coupling's booked work, or with cut cells the water's energy change plus its viscous
    /// dissipation (module docs of [`crate::coupling::cut_cell`]).
    fn water_work(&self) -> f64 {
        let wl = self.water.ledger();
        match &self.cut {
            Some(_) => wl.total_energy() - self.water_energy0 + wl.viscous_dissipation,
            None => wl.external_work,
        }
    }

    /// Whether the water pushes on the sphere now (before the force threshold).
    fn pressing(&self) -> bool {
        match &self.cut {
            Some(cut) => cut.ledger().pressing_faces > 0,
            None => self.coupling.ledger().pressing_points > 0,
        }
    }

    /// The state now as a sample of the whole sphere (module docs).
    pub fn sample(&self) -> Sample {
        let m = self.body.metrics();
        let led = self.body.ledger();

        let f = self.coupling_force();
        let force = f[0].hypot(f[1]);
        let k = self.mirror;
        let interface = if self.cut.is_some() {
            0.0
        } else {
            self.coupling.ledger().interface_work
        };
        let water_work = self.water_work();
        let energy_error = k * ((led.total - led.initial_total) + water_work + interface);
        Sample {
            time: self.time,
            position: [m.centre_of_mass[0], m.centre_of_mass[1]],
            velocity: [m.velocity[0], m.velocity[1]],
            spin: m.angular_velocity[2],
            bottom: m.surface_min[1],
            top: m.surface_max[1],
            kinetic: k * led.kinetic,
            strain: k * led.strain,
            viscous_dissipation: k * led.viscous_dissipation,
            hourglass: k * led.hourglass,
            water_energy: k * water_work,
            coupling_force: [f[0], f[1]],
            contact: self.pressing() && force > CONTACT_FORCE_FRACTION * self.weight,
            aspect_ratio: m.aspect_ratio,
            energy_error,
        }
    }

    /// The coupling's and the water's books now (simulated half).
    pub fn diagnostic(&self) -> CelDiagnostic {
        let wl = self.water.ledger();
        let cl = self.coupling.ledger();
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        CelDiagnostic {
            time: self.time,
            water_mass: wl.water_mass,
            water_out: wl.boundary_mass_out,
            water_in: wl.boundary_mass_in,
            leaked_mass: self.leaked_mass(),
            penalty_energy: cl.penalty_energy,
            interface_work: cl.interface_work,
            water_work: self.water_work(),
            water_energy_change: wl.total_energy() - self.water_energy0,
            dropped_impulse: norm(wl.dropped_impulse),
            unapplied_impulse: norm(cl.unapplied_impulse),
            wet_points: cl.wet_points,
            max_depth: cl.max_depth,
            sphere_balance_error: self.body.ledger().balance_error,
        }
    }

    /// Water mass (kg) in cells lying wholly inside the sphere: a cell counts when its
    /// centre is at least half a cell diagonal (sqrt(3)/2 h) behind every surface face plane
    /// of the sphere and of its mirror image (exact for a convex body, conservative
    /// otherwise).
    pub fn leaked_mass(&self) -> f64 {
        let g = *self.water.grid();
        let pos = self.body.positions();
        let mesh = self.body.mesh();
        let mirrored = self.mirror > 1.0;
        let mut planes = Vec::with_capacity(mesh.surface_faces.len() * 2);
        for f in &mesh.surface_faces {
            let q = crate::mesh::quad_geometry(pos.x, pos.y, pos.z, f);
            planes.push((q.centroid, q.normal));
            if mirrored {
                planes.push((
                    [q.centroid[0], q.centroid[1], -q.centroid[2]],
                    [q.normal[0], q.normal[1], -q.normal[2]],
                ));
            }
        }
        let m = self.body.metrics();
        let margin = 0.5 * 3f64.sqrt() * g.h;
        let mut range = [(0usize, 0usize); 3];
        for a in 0..3 {
            let lo = ((m.surface_min[a] - g.origin[a]) / g.h).floor().max(0.0) as usize;
            let hi = (((m.surface_max[a] - g.origin[a]) / g.h).ceil().max(0.0) as usize).min(g.n[a]);
            range[a] = (lo.min(g.n[a]), hi);
        }
        let mass = self.water.mass();
        let mut total = 0.0;
        for k in range[2].0..range[2].1 {
            for j in range[1].0..range[1].1 {
                for i in range[0].0..range[0].1 {
                    let ci = g.cell_index(i, j, k);
                    if mass[ci] == 0.0 {
                        continue;
                    }
                    let c = g.cell_centre(i, j, k);
                    let inside = planes.iter().all(|(p0, n)| {
                        (c[0] - p0[0]) * n[0] + (c[1] - p0[1]) * n[1] + (c[2] - p0[2]) * n[2] <= -margin
                    });
                    if inside {
                        total += mass[ci];
                    }
                }
            }
        }
        total
    }

    /// Whether the sphere's surface has left the water box.
    pub fn left_domain(&self) -> bool {
        let g = self.water.grid();
        let up = g.upper();
        let m = self.body.metrics();
        m.surface_max[0] > up[0]
            || m.surface_min[0] < g.origin[0]
            || m.surface_min[1] < g.origin[1]
            || m.surface_max[1] > up[1]
    }
}

/// Runs a scenario with the CEL model (no output files).
pub fn run(scenario: &Scenario, control: &RunControl) -> Result<RunReport, RunError> {
    run_detailed(scenario, control, None).map(|r| r.report)
}

/// Runs a scenario with the CEL model, writing outputs (summary, series, diagnostics,
/// slice pictures and VTK files at the snapshot times) into `output` when given.
pub fn run_detailed(scenario: &Scenario, control: &RunControl, output: Option<&Path>) -> Result<CelReport, RunError> {
    run_with_outputs(scenario, control, output.map(output::OutputOptions::new).as_ref())
}

/// Runs a scenario with the CEL model, writing the outputs of `output` when given: those of
/// [`run_detailed`] and, with a movie interval, the animation `impact.gif`
/// ([`output`] module docs).
pub fn run_with_outputs(
    scenario: &Scenario,
    control: &RunControl,
    output: Option<&output::OutputOptions>,
) -> Result<CelReport, RunError> {
    run_inner(scenario, control, output, None).map(|(report, _)| report)
}

/// One impact of a ball that may start in a given state: the result of [`run_from_state`].
#[derive(Debug)]
pub struct CelImpact {
    /// The run's report, as [`run_detailed`] (no files).
    pub report: CelReport,
    /// The sphere at the end of the run (its last step taken; external forces cleared).
    pub body: Body,
    /// The deformable sphere's energies at the start (simulated part, J); `None` for a rigid
    /// sphere.
    pub start_energy: Option<EnergySnapshot>,
    /// Energy the penalty interface absorbed over the run (whole sphere, J); 0 with cut cells.
    pub interface_work: f64,
}

/// Runs a scenario with the CEL model, the deformable ball starting in `initial` when given
/// ([`setup::build_with_state`]): the same run as [`run_detailed`] otherwise (with `None` it
/// is that run, step for step), handing back the sphere at its end.
pub fn run_from_state(
    scenario: &Scenario,
    control: &RunControl,
    initial: Option<InitialBall<'_>>,
) -> Result<CelImpact, RunError> {
    let (report, sim) = run_inner(scenario, control, None, initial)?;
    let interface_work = if sim.cut.is_some() {
        0.0
    } else {
        sim.mirror * sim.coupling.ledger().interface_work
    };
    let start_energy = sim.start_energy;
    Ok(CelImpact {
        report,
        body: sim.into_body(),
        start_energy,
        interface_work,
    })
}

fn run_inner(
    scenario: &Scenario,
    control: &RunControl,
    output: Option<&output::OutputOptions>,
    initial: Option<InitialBall<'_>>,
) -> Result<(CelReport, CelSimulation), RunError> {
    let started = Instant::now();
    scenario.validate()?;
    let eff = scenario.effective();
    let mut sim = CelSimulation::new(setup::build_with_state(&eff, initial)?, eff.sphere.radius);
    let mut writer = output
        .map(|o| output::SnapshotWriter::with_options(o, &eff))
        .transpose()?;
    let duration = eff.duration;
    let interval = eff.outputs.sample_interval;
    let capacity = (duration / interval).ceil() as usize + 2;
    let mut series = TimeSeries::with_capacity(capacity);
    let mut diagnostics = Vec::with_capacity(capacity);
    let mut snapshots: Vec<f64> = eff.outputs.snapshot_times.clone();
    snapshots.sort_by(f64::total_cmp);
    let mut next_snapshot = 0usize;
    let record = |sim: &CelSimulation, series: &mut TimeSeries, diagnostics: &mut Vec<CelDiagnostic>| -> Sample {
        let s = sim.sample();
        series.push(&s);
        diagnostics.push(sim.diagnostic());
        s
    };
    let first = record(&sim, &mut series, &mut diagnostics);
    check_finite(&first)?;
    let mut next_sample = interval;
    let mut stop = StopReason::Duration;
    let mut first_contact: Option<f64> = None;
    if let Some(w) = writer.as_mut() {
        while next_snapshot < snapshots.len() && snapshots[next_snapshot] <= 0.0 {
            w.snapshot(&sim)?;
            next_snapshot += 1;
        }
        w.movie_frame(&sim)?;
    }
    while sim.time() < duration * (1.0 - 1e-12) {
        if sim.steps().is_multiple_of(CANCEL_CHECK_STEPS) && control.is_cancelled() {
            return Err(RunError::Cancelled { time: sim.time() });
        }
        sim.step(duration - sim.time())?;
        if let Some(w) = writer.as_mut() {
            while next_snapshot < snapshots.len() && sim.time() >= snapshots[next_snapshot] {
                w.snapshot(&sim)?;
                next_snapshot += 1;
            }
            w.movie_frame(&sim)?;
        }
        let at_end = sim.time() >= duration * (1.0 - 1e-12);
        if sim.time() >= next_sample || at_end {
            while next_sample <= sim.time() {
                next_sample += interval;
            }
            let s = record(&sim, &mut series, &mut diagnostics);
            check_finite(&s)?;
            control.report(Progress {
                time: sim.time(),
                duration,
                steps: sim.steps(),
            });
            if s.contact && first_contact.is_none() {
                first_contact = Some(s.time);
            }
            let delay = eff.outputs.outcome_observation_delay;
            let t_obs = first_contact.map_or(s.time + delay, |t| t + delay);
            if eff.stop_when_settled && settled_outcome_for(&s, eff.sphere.radius, Some(t_obs), eff.gravity).is_some() {
                stop = StopReason::Settled;
                break;
            }
            if sim.left_domain() {
                stop = StopReason::LeftDomain;
                break;
            }
        }
    }
    let summary = Summary::evaluate_observed(
        &series,
        eff.initial_kinetic_energy(),
        eff.outputs.outcome_observation_delay,
    )
    .ok_or(RunError::Numerical {
        time: sim.time(),
        message: "no samples".into(),
    })?;
    let displaced = eff.water.density * eff.sphere.volume() / sim.mirror();
    let max_leak = diagnostics.iter().map(|d| d.leaked_mass).fold(0.0, f64::max);
    let m0 = sim.initial_water_mass();
    let mass_error = diagnostics
        .iter()
        .map(|d| (d.water_mass - m0 + d.water_out - d.water_in).abs() / m0)
        .fold(0.0, f64::max);
    let report = RunReport {
        model: ModelKind::Cel,
        scenario: scenario.clone(),
        summary,
        stop_reason: stop,
        steps: sim.steps(),
        wall_time: started.elapsed().as_secs_f64(),
        sound_speed: sim.water().eos().c,
        solver_version: SOLVER_VERSION.to_string(),
        series,
    };
    let mut cel = CelReport {
        report,
        diagnostics,
        max_leakage_ratio: max_leak / displaced,
        mass_error,
        files: Vec::new(),
    };
    if let Some(mut w) = writer {
        w.finish(&mut cel)?;
        cel.files = w.files;
    }
    Ok((cel, sim))
}

fn check_finite(s: &Sample) -> Result<(), RunError> {
    let values = [
        s.position[0],
        s.position[1],
        s.velocity[0],
        s.velocity[1],
        s.kinetic,
        s.strain,
        s.coupling_force[0],
        s.coupling_force[1],
        s.energy_error,
    ];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(RunError::Numerical {
            time: s.time,
            message: format!("non-finite sample (position, velocity, energy or force): {s:?}"),
        });
    }
    Ok(())
}

/// Diagnostics as CSV (header then one row per sample).
pub fn diagnostics_csv(d: &[CelDiagnostic]) -> String {
    let mut out = String::with_capacity(d.len() * 200 + 256);
    out.push_str(CelDiagnostic::CSV_HEADER);
    out.push('\n');
    for row in d {
        out.push_str(&row.csv_row());
        out.push('\n');
    }
    out
}
