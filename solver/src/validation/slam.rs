//! A rigid sphere driven vertically into still water at constant speed V: the slamming
//! coefficient `C = F / (rho V^2 pi R^2 / 2)` against the penetration `h/R`, to compare with
//! Shiffman & Spencer (1945) ([`super::reference::shiffman_spencer_slam`]).
//!
//! The model is a half model (z = 0 symmetry) of a box `2 b R` long in x, `(b + 1.25) R` tall
//! (the water `b R` deep) and `b R` deep in z, with `b` = [`SlamSetup::half_box`]; no gravity
//! (the coefficient is for Froude -> infinity); lowered sound speed. The sphere is rigid with
//! a specific gravity of 1e6, so the water cannot slow it; it starts a quarter cell above the
//! surface. The coupling force carries cell-crossing noise of a few percent, so the curve is
//! averaged over bins of `h/R` ([`binned`]).
use crate::cel::{CelModel, CelSimulation, setup};
use crate::coupling::{Coupling, CouplingParams, CutCellCoupling};
use crate::fem::{Body, LagrangianBody, RigidBody, RigidOptions};
use crate::fluid::{Boundaries, BoundaryKind, Fluid, FluidConfig, SoundSpeed};
use crate::mesh::{SphereMesh, SphereMeshSpec};
use crate::run::RunError;
use crate::scenario::{CouplingKind, CouplingSpec};

use super::{invalid, positive};

/// Water density (kg/m^3).
const RHO: f64 = 1000.0;

/// Parameters of one constant-speed entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlamSetup {
    /// Sphere radius R (m).
    pub radius: f64,
    /// Entry speed V (m/s).
    pub speed: f64,
    /// Cells per radius: the cell size is R / this; the sphere's elements are twice that.
    pub cells_per_radius: usize,
    /// Lowered sound speed of the water (m/s).
    pub sound_speed: f64,
    /// Half width of the box over R (`b` above).
    pub half_box: f64,
    /// Penalty factor of the coupling (None: the scenario default).
    pub penalty_factor: Option<f64>,
    /// Damping ratio of the coupling (None: the scenario default).
    pub damping_ratio: Option<f64>,
    /// The coupling method (the penalty options below apply to `penalty`).
    pub coupling: CouplingKind,
    /// The single-spring coupling option instead of the default split stencil.
    pub single_spring: bool,
    /// Stencil offset of the coupling points in cells (None: the default).
    pub sample_offset: Option<f64>,
    /// Water fraction at which a coupling point becomes wet (None: the default).
    pub wet_on: Option<f64>,
    /// The run stops once the lowest point is this deep, over R.
    pub max_depth: f64,
}

impl Default for SlamSetup {
    /// The test's case: R = 20 mm, V = 5 m/s, cells of R/24 (0.83 mm), sound speed 20 V
    /// (Mach 0.05), a half box of 2.5 R, run to h/R = 0.62.
    fn default() -> Self {
        SlamSetup {
            radius: 0.02,
            speed: 5.0,
            cells_per_radius: 24,
            sound_speed: 100.0,
            half_box: 2.5,
            penalty_factor: None,
            damping_ratio: None,
            coupling: CouplingKind::default(),
            single_spring: false,
            sample_offset: None,
            wet_on: None,
            max_depth: 0.62,
        }
    }
}

/// The samples of one entry.
#[derive(Debug, Clone, PartialEq)]
pub struct SlamRun {
    /// `(h/R, C)` at every step once the sphere is in the water.
    pub samples: Vec<(f64, f64)>,
    /// The sphere's vertical velocity at the end (m/s): `-V` if the water did not slow it.
    pub final_velocity: f64,
}

/// The coupled model of `s`, the sphere a quarter cell above the surface moving at `-V`.
pub fn simulation(s: &SlamSetup) -> Result<CelSimulation, RunError> {
    let r = s.radius;
    positive("radius", r)?;
    positive("speed", s.speed)?;
    positive("sound_speed", s.sound_speed)?;
    positive("cells_per_radius", s.cells_per_radius as f64)?;
    if !(s.half_box > 1.0) {
        return Err(invalid("half_box", "must exceed 1 (the box must hold the sphere)"));
    }
    let h = r / s.cells_per_radius as f64;
    let n = |len: f64| (len / h).round() as usize;
    let b = s.half_box;
    let mut cfg = FluidConfig::new([-b * r, -b * r, 0.0], h, [n(2.0 * b * r), n((b + 1.25) * r), n(b * r)]);
    cfg.gravity = [0.0; 3];
    cfg.water.sound_speed = SoundSpeed::Lowered {
        c: s.sound_speed,
        max_flow_speed: s.speed,
    };
    cfg.boundaries = Boundaries {
        x: [BoundaryKind::FreeInflowOutflow; 2],
        y: [BoundaryKind::NoInflowOutflow, BoundaryKind::Open],
        z: [BoundaryKind::Symmetry, BoundaryKind::FreeInflowOutflow],
    };
    let fluid = |e| RunError::Fluid { time: 0.0, source: e };
    let mut water = Fluid::new(cfg).map_err(fluid)?;
    water.fill_box([-1.0, -1.0, -1.0], [1.0, 0.0, 1.0]);
    water.fill_hydrostatic().map_err(fluid)?;
    let mut mesh = SphereMesh::generate(&SphereMeshSpec::half(r, 2.0 * h))
        .map_err(|e| invalid("sphere mesh", &e.to_string()))?
        .mesh;
    let clearance = 0.25 * h;
    mesh.translate([0.0, r + clearance, 0.0]);
    let fem = |e| RunError::Fem { time: 0.0, source: e };
    let rigid = RigidBody::new(
        mesh,
        RigidOptions {
            specific_gravity: 1e6,
            gravity: [0.0; 3],
        },
    )
    .map_err(fem)?;
    let mut body = Body::Rigid(Box::new(rigid));
    body.set_rigid_velocity([0.0, -s.speed, 0.0], [0.0; 3], [0.0, r + clearance, 0.0])
        .map_err(fem)?;
    let mut spec = CouplingSpec::default();
    if let Some(v) = s.penalty_factor {
        spec.penalty_factor = v;
    }
    if let Some(v) = s.damping_ratio {
        spec.damping_ratio = v;
    }
    let mut params = CouplingParams::from_spec(&spec, RHO, s.sound_speed, h);
    if s.single_spring {
        params = params.with_single_spring();
    }
    if let Some(v) = s.sample_offset {
        params.sample_offset = v;
    }
    if let Some(v) = s.wet_on {
        params.wet_on = v;
    }
    let per_edge = setup::points_per_edge(&body, 2, h);
    let coupling = Coupling::new(&body, per_edge, params);
    let cut = (s.coupling == CouplingKind::CutCell).then(|| CutCellCoupling::new(&body, &mut water));
    Ok(CelSimulation::new(
        CelModel {
            body,
            water,
            coupling,
            cut,
        },
        r,
    ))
}

/// Runs one entry to [`SlamSetup::max_depth`]; `observe` sees the simulation and the depth
/// `h/R` after every step (for pictures; `|_, _| {}` for none).
pub fn run(s: &SlamSetup, mut observe: impl FnMut(&CelSimulation, f64)) -> Result<SlamRun, RunError> {
    let mut sim = simulation(s)?;
    let r = s.radius;
    let q = 0.5 * RHO * s.speed * s.speed * std::f64::consts::PI * r * r;
    let mut samples = Vec::new();
    loop {
        sim.step(1.0)?;
        let depth = -sim.body().metrics().surface_min[1] / r;
        if depth > 0.0 {
            samples.push((depth, sim.coupling_force()[1] / q));
        }
        observe(&sim, depth);
        if depth > s.max_depth {
            break;
        }
    }
    Ok(SlamRun {
        samples,
        final_velocity: sim.body().metrics().velocity[1],
    })
}

/// Means of C over bins of `width` in h/R: `(bin centre, mean C)`, empty bins left out.
pub fn binned(samples: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let mut bins: Vec<(f64, f64, usize)> = Vec::new();
    for &(x, c) in samples {
        let b = (x / width).floor() as usize;
        while bins.len() <= b {
            let k = bins.len() as f64;
            bins.push(((k + 0.5) * width, 0.0, 0));
        }
        bins[b].1 += c;
        bins[b].2 += 1;
    }
    bins.into_iter()
        .filter(|b| b.2 > 0)
        .map(|(x, s, n)| (x, s / n as f64))
        .collect()
}

/// The figures the reference gives, read off a binned curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlamFigures {
    /// Peak C.
    pub peak: f64,
    /// h/R of the peak (a bin centre).
    pub peak_depth: f64,
    /// C interpolated at h/R = 0.5.
    pub at_half_radius: f64,
}

/// The peak and C(0.5) of a binned curve.
pub fn figures(curve: &[(f64, f64)]) -> SlamFigures {
    let (peak_depth, peak) = curve
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    SlamFigures {
        peak,
        peak_depth,
        at_half_radius: super::interpolate(curve, 0.5),
    }
}
