//! Building the coupled model of a scenario: the water tank, the half sphere and the
//! coupling points.
//!
//! * Tank: the box x in [0, length], y in [-water_depth, height - water_depth],
//!   z in [0, width] cut into cubes of `tank.mesh_size` (counts rounded to whole cells), the
//!   scenario's boundaries, water at rest below y = 0 in hydrostatic equilibrium (gravity
//!   along -y), the scenario's water (the sound speed is "physical" when it is the seed's
//!   1483 m/s, otherwise lowered and recorded with V0 as the flow speed it must exceed ten
//!   times).
//! * Sphere: the half ball z >= 0 (cubed sphere of `sphere.mesh_size`) centred at
//!   (impact.start_x, R + impact.clearance, 0), deformable (the scenario's elastomer) or
//!   rigid (its density), gravity along -y, moving at impact.velocity() with spin
//!   impact.spin about z through its centre.
//! * Coupling: n x n points per surface face with n = max(coupling.points_per_edge,
//!   ceil(2 a / h)) (at most 8), a the mean surface face edge and h the cell, so points are
//!   at most half a cell apart however coarse the sphere mesh is.
//! * Initial state ([`build_with_state`]): instead of the undeformed ball moving rigidly, a
//!   deformable ball may start in a given [`BallState`] (its shape, nodal velocities and
//!   viscoelastic memory, e.g. the landing of a free flight), with its centre of mass at a
//!   given point; the water, the tank and the coupling are those of the scenario, built around
//!   the ball where it is.
use crate::coupling::{Coupling, CouplingParams, CutCellCoupling};
use crate::fem::{
    BallState, Body, FemError, LagrangianBody, RigidBody, RigidOptions, Solid, SolidOptions, WATER_DENSITY,
};
use crate::fluid::{self, Fluid, FluidConfig, SoundSpeed, WaterProperties};
use crate::run_types::RunError;
use crate::scenario::{BoundaryKind, CouplingKind, Scenario, ScenarioError};

/// The coupled model of a scenario, at t = 0.
#[derive(Debug)]
pub struct CelModel {
    /// The sphere (half model).
    pub body: Body,
    /// The water (half tank).
    pub water: Fluid,
    /// The penalty coupling (its points; applied when `cut` is `None`).
    pub coupling: Coupling,
    /// The cut-cell coupling, when the scenario chooses it (the water is then already carved
    /// out of the sphere's volume).
    pub cut: Option<CutCellCoupling>,
}

fn boundary(kind: BoundaryKind) -> fluid::BoundaryKind {
    match kind {
        BoundaryKind::Symmetry => fluid::BoundaryKind::Symmetry,
        BoundaryKind::Wall => fluid::BoundaryKind::SlipWall,
        BoundaryKind::NoInflowOutflow => fluid::BoundaryKind::NoInflowOutflow,
        BoundaryKind::FreeInflowOutflow => fluid::BoundaryKind::FreeInflowOutflow,
        BoundaryKind::Open => fluid::BoundaryKind::Open,
    }
}

/// Whether the sound speed (m/s) is the physical one of the seed's Table 5.
pub fn is_physical_sound_speed(c: f64) -> bool {
    c == fluid::PHYSICAL_SOUND_SPEED
}

/// The water tank of a scenario (empty: see [`build_water`]).
pub fn water_config(s: &Scenario) -> FluidConfig {
    let t = &s.tank;
    let h = t.mesh_size;
    let count = |len: f64| ((len / h).round() as usize).max(2);
    let mut cfg = FluidConfig::new(
        [0.0, -t.water_depth, 0.0],
        h,
        [count(t.length), count(t.height), count(t.width)],
    );
    cfg.water = WaterProperties {
        density: s.water.density,
        sound_speed: if is_physical_sound_speed(s.water.sound_speed) {
            SoundSpeed::Physical
        } else {
            SoundSpeed::Lowered {
                c: s.water.sound_speed,
                max_flow_speed: s.impact.v0,
            }
        },
        viscosity: s.water.viscosity,
    };
    cfg.gravity = [0.0, -s.gravity, 0.0];
    let b = &t.boundaries;
    cfg.boundaries = fluid::Boundaries {
        x: [boundary(b.x_min), boundary(b.x_max)],
        y: [boundary(b.y_min), boundary(b.y_max)],
        z: [boundary(b.z_min), boundary(b.z_max)],
    };
    cfg
}

/// The tank of a scenario filled with water at rest below y = 0, hydrostatic.
pub fn build_water(s: &Scenario) -> Result<Fluid, RunError> {
    let fluid_err = |source| RunError::Fluid { time: 0.0, source };
    let cfg = water_config(s);
    let mut water = Fluid::new(cfg).map_err(fluid_err)?;
    let g = *water.grid();
    let up = g.upper();
    water.fill_box(
        [g.origin[0], g.origin[1], g.origin[2]],
        [up[0], 0.0_f64.min(up[1]), up[2]],
    );
    water.fill_hydrostatic().map_err(fluid_err)?;
    Ok(water)
}

/// The sphere of a scenario at its start, moving.
pub fn build_body(s: &Scenario) -> Result<Body, RunError> {
    let fem_err = |source: FemError| RunError::Fem { time: 0.0, source };
    let sp = &s.sphere;
    // The ball's layers and cavity (`[sphere.geometry]`); a solid ball is the plain O-grid.
    let (ball, materials, cavity) = sp.fe_ball().map_err(RunError::Scenario)?;
    let mut mesh = ball.mesh;
    let centre = [s.impact.start_x, sp.radius + s.impact.clearance, 0.0];
    mesh.translate(centre);
    let gravity = [0.0, -s.gravity, 0.0];
    let mut body = if sp.rigid {
        Body::Rigid(Box::new(
            RigidBody::new(
                mesh,
                RigidOptions {
                    specific_gravity: sp.density / WATER_DENSITY,
                    gravity,
                },
            )
            .map_err(fem_err)?,
        ))
    } else {
        let options = SolidOptions {
            gravity,
            ..SolidOptions::default()
        };
        Body::Deformable(Box::new(
            Solid::layered(mesh, materials, ball.element_layer, cavity, options).map_err(fem_err)?,
        ))
    };
    body.set_rigid_velocity(s.impact.velocity(), [0.0, 0.0, s.impact.spin], centre)
        .map_err(fem_err)?;
    Ok(body)
}

/// Coupling points per face edge for a body on cells of size `h` (m) (module docs).
pub fn points_per_edge(body: &dyn LagrangianBody, requested: usize, h: f64) -> usize {
    let m = body.mesh();
    let pos = body.positions();
    let faces = &m.surface_faces;
    if faces.is_empty() {
        return requested.max(1);
    }
    let area: f64 = faces
        .iter()
        .map(|f| crate::mesh::quad_geometry(pos.x, pos.y, pos.z, f).area)
        .sum::<f64>()
        / faces.len() as f64;
    let edge = area.sqrt();
    requested.max((2.0 * edge / h).ceil() as usize).clamp(1, 8)
}

/// The coupled model of a validated scenario (extensions already applied).
pub fn build(s: &Scenario) -> Result<CelModel, RunError> {
    build_with_state(s, None)
}

/// A ball's start in place of the scenario's: its state and where its centre of mass goes
/// (m).
#[derive(Debug, Clone, Copy)]
pub struct InitialBall<'a> {
    /// The deformable ball's state.
    pub state: &'a BallState,
    /// Centre of mass at the start (m); z must be 0 (the half model's plane).
    pub centre: [f64; 3],
}

/// The sphere of a scenario, or with `initial` the scenario's deformable sphere put in that
/// state ([`Solid::set_ball_state`]).
pub fn build_body_with_state(s: &Scenario, initial: Option<InitialBall<'_>>) -> Result<Body, RunError> {
    let mut body = build_body(s)?;
    if let Some(init) = initial {
        match &mut body {
            Body::Deformable(solid) => solid
                .set_ball_state(init.state, init.centre)
                .map_err(|source| RunError::Fem { time: 0.0, source })?,
            Body::Rigid(_) => {
                return Err(RunError::Scenario(ScenarioError::Invalid {
                    field: "sphere.rigid".into(),
                    value: 1.0,
                    reason: "an initial ball state is that of a deformable ball".into(),
                }));
            }
        }
    }
    Ok(body)
}

/// The coupled model of a validated scenario (extensions already applied), the ball
/// starting in `initial` when given (module docs); `None` is [`build`].
pub fn build_with_state(s: &Scenario, initial: Option<InitialBall<'_>>) -> Result<CelModel, RunError> {
    if s.tank.boundaries.z_min != BoundaryKind::Symmetry {
        return Err(RunError::Scenario(ScenarioError::Invalid {
            field: "tank.boundaries.z_min".into(),
            value: f64::NAN,
            reason: "the CEL model is a half model: z = 0 must be a symmetry plane".into(),
        }));
    }
    let mut water = build_water(s)?;
    let body = build_body_with_state(s, initial)?;
    let h = water.grid().h;
    let params = CouplingParams::from_spec(&s.coupling, water.eos().rho0, water.eos().c, h);
    let n = points_per_edge(&body, s.coupling.points_per_edge, h);
    let coupling = Coupling::new(&body, n, params);
    let cut = (s.coupling.kind == CouplingKind::CutCell).then(|| CutCellCoupling::new(&body, &mut water));
    Ok(CelModel {
        body,
        water,
        coupling,
        cut,
    })
}
