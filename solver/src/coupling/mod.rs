//! Coupling of the Lagrangian sphere and the Eulerian water: penalty forces at points on the
//! sphere's surface (docs/model/design.md section 4, "Coupling"; LS-DYNA CLIS, Aquelet, Souli &
//! Olovsson 2005; OpenRadioss /INTER/TYPE18).
//!
//! Per step, at each coupling point p ([`points`]) with outward normal n, area A, solid
//! velocity v_s (bilinear from its face's nodes):
//!
//! 1. *wet?* The water volume fraction at p, trilinear from the cell centres, must reach
//!    [`CouplingParams::wet_on`] (0.35: the 0.5 iso-surface of the interpolated fraction is
//!    the water surface, so a point becomes wet within 0.15-0.4 of a cell of touching it) and
//!    stays wet until it falls below [`CouplingParams::wet_off`] (0.1: the water has left
//!    the surface by about 0.4 cells). A point that dries loses its penetration.
//! 2. *water velocity* v_f at q = p + delta h n from the mass-weighted stencil of wet faces
//!    ([`stencil`]).
//! 3. *penetration* d <- max(0, d + (v_s - v_f) . n dt) and the normal force
//!    f = max(0, k d + c (v_s - v_f) . n) ([`penalty`]); a tangential force by the chosen
//!    law ([`friction`]).
//! 4. The water gets F = f n + F_t, spread over the stencil's faces; the sphere gets -F,
//!    spread over the face's nodes with the bilinear weights. Equal and opposite: the
//!    water's impulse and the sphere's are opposite to round-off (a force component with no
//!    wet face in its stencil is applied to neither and counted as unapplied).
//!
//! *Split stencil* ([`CouplingParams::split_stencil`], the default). With one spring per
//! point the penetration follows one weighted mean of the stencil's face velocities, so a flow
//! that moves the faces in front of the surface inwards and those behind it outwards is
//! invisible to it. Under a held sphere this is what happens: the exterior face below a bottom
//! point carries water up at 6-10 cm/s while the face above it, inside the sphere, moves down
//! (pushed by the coupling force itself); the mean is ~0, the spring holds ~10 % of the
//! hydrostatic pressure there, and the water infiltrates the lower hemisphere (9.5 % of V
//! after a 1 s hold at the s = 0.9 draft, R/4), so the buoyancy decays with time. The split
//! gives each point two springs: one on the faces whose centre lies in front of q along n
//! (the water outside), one on those behind (the cut cell's water and anything that got in),
//! each with its own penetration d_h, rate r_h = (v_s - v_h) . n from its own faces' mean
//! velocity v_h, and force f_h = max(0, lambda_h k d_h + lambda_h c r_h) spread over its own
//! faces (shares s_i / S_h). lambda_front = sum_a n_a^2 S_front,a / sum_a n_a^2 (the front
//! half's share of the stencil, weighted by the normal's components), lambda_back = 1 -
//! lambda_front; a half with no face on an axis reads and pushes that axis's whole stencil.
//! When all faces move together d_front = d_back and the force is k d, as with one spring.
//! Each spring's power is f_h r_h, so the interface work stays exact per half. The single
//! spring remains an option ([`CouplingParams::with_single_spring`], scenario
//! `coupling.split_stencil = false`, offset -0.1).
//!
//! *Stencil offset* ([`CouplingParams::sample_offset`], delta = -0.25 cell by default). The
//! offset sets where along the normal the water's velocity is matched to the solid's; the
//! stencil's faces are mass-weighted, so the matching point sits outward of q by up to the
//! cut cell's missing water. Measured with `ricochet probe slam --cells-per-radius N
//! --sample-offset D [--single-spring]` and `ricochet probe float --sample-offset D`:
//!
//! | coupling | slamming peak C at R/6, R/12, R/24 (1.06 +- 0.2) | float error s = 0.5 / 0.9 at R/4 (5 %) |
//! | --- | --- | --- |
//! | single spring, delta = -0.1 | 1.98, 1.43, 1.21 | 2.7 / 15-17 % of R |
//! | single spring, delta = -0.5 | 1.29, 1.08, 1.05 | 17.6 / 596 % (it sinks: infiltration) |
//! | split, delta = 0 | -, -, 1.43 | 4.0 / 2.5 % |
//! | split, delta = -0.25 (default) | -, 1.48, 1.23 | 0.9 / 2.5 % |
//! | split, delta = -0.3 / -0.35 | -, 1.40 / 1.31, 1.19 / 1.14 | 1.5 / 21.6 %, 6.2 / 31.1 % |
//! | split, delta = -0.5 | -, 1.12, 1.05 | 5.0 / 143 % |
//!
//! A more inward offset matches the velocity nearer the surface and removes the coarse-grid
//! excess of the entry force, but below -0.25 the outside face's weight can fall to zero when
//! the surface crosses a cell centre (at -0.5 the face just outside gets weight 0 there), and
//! the water creeps in unseen under a floating sphere. -0.25 is the most inward offset that
//! floats both spheres within the reference's 5 %; its slamming peak is inside the tolerance
//! at R/24 (the CI resolution), not at R/12: the entry force at coarse grids stays high
//! (docs/model/coupling.md).
//!
//! Stable step: each wet point's damped spring between its solid mass and the water mass
//! it pushes; [`Coupling::stable_dt`] is 0.9 of the smallest.
//!
//! Energy: the interface absorbs W_int = integral of F . (v_s - v_f) dt (J), by the
//! trapezoidal rule in step with the solid's and the water's own work books; it is the
//! penalty energy stored now (1/2 k d^2 plus the no-slip spring's) plus what the damping,
//! friction, force cut-off and drying released. The coupled balance the run reports is
//! (sphere energy - its initial value) + (work on the water) + W_int = 0.
//!
//! Determinism: every point is evaluated independently (in parallel), then the forces are
//! scattered to faces and nodes serially in point order.
pub mod cut_cell;
pub(crate) mod friction;
pub(crate) mod penalty;
pub(crate) mod points;
pub(crate) mod stencil;

pub use cut_cell::{CutCellCoupling, CutCellLedger};
pub use friction::TangentialLaw;
pub use penalty::PenaltyLaw;
pub use points::{CouplingPoints, PointState};
pub use stencil::{AxisStencil, WaterWindow};

use rayon::prelude::*;

use crate::fem::LagrangianBody;
use crate::fluid::{Axis, Fluid};
use crate::scenario::CouplingSpec;

/// Parameters of the coupling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingParams {
    /// Normal penalty law.
    pub law: PenaltyLaw,
    /// Tangential law.
    pub tangential: TangentialLaw,
    /// Offset delta of the stencil point along the outward normal, in cells (-).
    pub sample_offset: f64,
    /// Water fraction at the point that makes it wet (-).
    pub wet_on: f64,
    /// Water fraction below which a wet point dries (-).
    pub wet_off: f64,
    /// Fraction of the smallest point stable step used (-).
    pub dt_safety: f64,
    /// Split each point's stencil into the faces in front of the surface and those behind
    /// it, one penalty spring each (module docs, "Split stencil"; the default); off: one
    /// spring on the whole stencil.
    pub split_stencil: bool,
}

impl CouplingParams {
    /// Stencil offset of the default (split) scheme: a quarter of a cell inside the surface
    /// (module docs, "Stencil offset"); the scenario's default.
    pub const DEFAULT_SAMPLE_OFFSET: f64 = CouplingSpec::DEFAULT_SAMPLE_OFFSET;
    /// Stencil offset of the single-spring scheme (a tenth of a cell inside the surface).
    pub const SINGLE_SPRING_SAMPLE_OFFSET: f64 = -0.1;

    /// These parameters with one spring per point on the whole stencil, sampled a tenth of a
    /// cell inside the surface (the coupling before the split became the default).
    pub fn with_single_spring(mut self) -> Self {
        self.split_stencil = false;
        self.sample_offset = Self::SINGLE_SPRING_SAMPLE_OFFSET;
        self
    }

    /// The parameters of a scenario's coupling for water of density `rho0` (kg/m^3) and
    /// sound speed `c` (m/s) on cells of size `h` (m).
    pub fn from_spec(spec: &CouplingSpec, rho0: f64, c: f64, h: f64) -> Self {
        Self {
            law: PenaltyLaw {
                factor: spec.penalty_factor,
                bulk_modulus: rho0 * c * c,
                cell_size: h,
                damping_ratio: spec.damping_ratio,
            },
            tangential: TangentialLaw::from_spec(spec.friction),
            sample_offset: spec.sample_offset,
            wet_on: spec.wet_on,
            wet_off: spec.wet_off,
            dt_safety: 0.9,
            split_stencil: spec.split_stencil,
        }
    }
}

/// What a point remembers between steps.
#[derive(Debug, Clone, Copy, Default)]
struct PointMemory {
    wet: bool,
    /// Penetration of the front and the back half of the stencil (m).
    depth: [f64; 2],
    /// Front half's weight lambda in the stiffness (-).
    lambda: f64,
    slip: [f64; 3],
    /// Normal force of each half (N).
    half_force: [f64; 2],
    force: [f64; 3],
}

impl PointMemory {
    /// The penetration of the whole point, lambda d_front + (1 - lambda) d_back (m): k times it
    /// is the spring force.
    fn mean_depth(&self) -> f64 {
        self.lambda * self.depth[0] + (1.0 - self.lambda) * self.depth[1]
    }
}

/// What a point computes in one step.
#[derive(Debug, Clone, Copy, Default)]
struct PointWork {
    force: [f64; 3],
    stencils: [AxisStencil; 3],
    /// Half (0 front, 1 back) of each stencil face.
    half_of: [[u8; 8]; 3],
    /// Force on each stencil face along its axis (N).
    face_force: [[f64; 8]; 3],
    unapplied: [f64; 3],
    interface_work: f64,
    penalty_energy: f64,
    stable_dt: f64,
    pressing: bool,
}

/// The coupling's books (of the simulated part: a half model's are half the whole's).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CouplingLedger {
    /// Energy absorbed by the interface so far, integral of F . (v_s - v_f) dt (J).
    pub interface_work: f64,
    /// Penalty spring energy stored now (J).
    pub penalty_energy: f64,
    /// Coupling force on the solid, this step (N).
    pub force_on_solid: [f64; 3],
    /// Force components that found no wet face, this step (N): applied to neither side.
    pub unapplied_force: [f64; 3],
    /// Impulse of the unapplied components so far (N s).
    pub unapplied_impulse: [f64; 3],
    /// Wet points now.
    pub wet_points: usize,
    /// Points pressing on the water now (f > 0).
    pub pressing_points: usize,
    /// Largest penetration now (m).
    pub max_depth: f64,
}

/// The coupling between one body's surface and the water.
#[derive(Debug, Clone)]
pub struct Coupling {
    params: CouplingParams,
    points: CouplingPoints,
    window: WaterWindow,
    geometry: Vec<PointState>,
    memory: Vec<PointMemory>,
    work: Vec<PointWork>,
    ledger: CouplingLedger,
    stable_dt: f64,
    last_dt: f64,
}

impl Coupling {
    /// Coupling points with `per_edge` x `per_edge` points per surface face of `body`.
    pub fn new(body: &dyn LagrangianBody, per_edge: usize, params: CouplingParams) -> Self {
        let points = CouplingPoints::new(body.mesh(), per_edge, body.nodal_masses());
        let n = points.len();
        Self {
            params,
            points,
            window: WaterWindow::default(),
            geometry: vec![
                PointState {
                    position: [0.0; 3],
                    velocity: [0.0; 3],
                    normal: [0.0; 3],
                    area: 0.0,
                };
                n
            ],
            memory: vec![PointMemory::default(); n],
            work: vec![PointWork::default(); n],
            ledger: CouplingLedger::default(),
            stable_dt: f64::INFINITY,
            last_dt: 0.0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &CouplingParams {
        &self.params
    }

    /// The points.
    pub fn points(&self) -> &CouplingPoints {
        &self.points
    }

    /// The books.
    pub fn ledger(&self) -> &CouplingLedger {
        &self.ledger
    }

    /// Largest step (s) the penalty springs of the wet points accept (infinite when none).
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// Penetration of point `p` (m).
    pub fn depth(&self, p: usize) -> f64 {
        self.memory[p].mean_depth()
    }

    /// Whether point `p` is wet.
    pub fn is_wet(&self, p: usize) -> bool {
        self.memory[p].wet
    }

    /// Geometry of point `p` at the last [`Coupling::apply`].
    pub fn point_state(&self, p: usize) -> &PointState {
        &self.geometry[p]
    }

    /// Computes the coupling forces at the current state and adds them to the body's
    /// external forces and to the water, for the next step. `dt_prev` (s) is the step just
    /// taken by both (0 before the first).
    pub fn apply<B: LagrangianBody + ?Sized>(&mut self, body: &mut B, fluid: &mut Fluid, dt_prev: f64) {
        let h = fluid.grid().h;
        let prm = self.params;
        // 1. Point geometry.
        {
            let pos = body.positions();
            let vel = body.velocities();
            let points = &self.points;
            self.geometry
                .par_iter_mut()
                .enumerate()
                .with_min_len(256)
                .for_each(|(p, g)| *g = points.state(p, pos, vel));
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for g in &self.geometry {
            for c in 0..3 {
                lo[c] = lo[c].min(g.position[c]);
                hi[c] = hi[c].max(g.position[c]);
            }
        }
        let reach = (prm.sample_offset + 1.0) * h;
        self.window
            .refresh(fluid, lo.map(|v| v - reach), hi.map(|v| v + reach), 1);
        // 2. Per point: wetness, stencil, penetration, force (independent, parallel).
        {
            let fl: &Fluid = fluid;
            let window = &self.window;
            let points = &self.points;
            let geometry = &self.geometry;
            self.memory
                .par_iter_mut()
                .zip(self.work.par_iter_mut())
                .enumerate()
                .with_min_len(64)
                .for_each(|(p, (mem, work))| {
                    *work = evaluate_point(&prm, fl, window, &geometry[p], points.solid_mass(p), h, dt_prev, mem);
                });
        }
        // 3. Scatter, serially in point order.
        let mut ledger = CouplingLedger {
            interface_work: self.ledger.interface_work,
            unapplied_impulse: self.ledger.unapplied_impulse,
            ..CouplingLedger::default()
        };
        let mut dt_min = f64::INFINITY;
        let mut solid = body.external_forces_mut();
        for (p, w) in self.work.iter().enumerate() {
            ledger.interface_work += w.interface_work;
            ledger.penalty_energy += w.penalty_energy;
            dt_min = dt_min.min(w.stable_dt);
            let mem = &self.memory[p];
            if mem.wet {
                ledger.wet_points += 1;
                ledger.max_depth = ledger.max_depth.max(mem.mean_depth());
            }
            if w.pressing {
                ledger.pressing_points += 1;
            }
            for a in 0..3 {
                ledger.unapplied_force[a] += w.unapplied[a];
            }
            if w.force == [0.0; 3] {
                continue;
            }
            for axis in Axis::ALL {
                let a = axis.index();
                if w.force[a] == 0.0 {
                    continue;
                }
                let s = &w.stencils[a];
                for q in 0..s.count as usize {
                    fluid.add_face_force(axis, s.faces[q] as usize, w.face_force[a][q]);
                }
            }
            let nodes = self.points.nodes(p);
            let wts = self.points.weights(p);
            for k in 0..4 {
                let f = w.force.map(|c| -c * wts[k]);
                solid.add(nodes[k], f);
                for a in 0..3 {
                    ledger.force_on_solid[a] += f[a];
                }
            }
        }
        // The unapplied impulse of the previous step's forces.
        for a in 0..3 {
            ledger.unapplied_impulse[a] += self.ledger.unapplied_force[a] * dt_prev;
        }
        self.ledger = ledger;
        self.stable_dt = prm.dt_safety * dt_min;
        self.last_dt = dt_prev;
    }
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// One point's step (see the module docs).
#[allow(clippy::too_many_arguments)]
fn evaluate_point(
    prm: &CouplingParams,
    fluid: &Fluid,
    window: &WaterWindow,
    g: &PointState,
    solid_mass: f64,
    h: f64,
    dt_prev: f64,
    mem: &mut PointMemory,
) -> PointWork {
    let mut out = PointWork {
        stable_dt: f64::INFINITY,
        ..PointWork::default()
    };
    let f_here = WaterWindow::water_fraction(fluid, g.position);
    let was_wet = mem.wet;
    let wet = if was_wet {
        f_here >= prm.wet_off
    } else {
        f_here >= prm.wet_on
    };
    let had_force = mem.force != [0.0; 3];
    if !wet && !had_force {
        *mem = PointMemory::default();
        return out;
    }
    let q: [f64; 3] = std::array::from_fn(|c| g.position[c] + prm.sample_offset * h * g.normal[c]);
    let grid = fluid.grid();
    let mut v_f = g.velocity;
    // Per half (0 in front of q along n, 1 behind): water velocity, share sum per axis.
    let mut v_half = [g.velocity; 2];
    let mut share_half = [[0.0f64; 3]; 2];
    let mut water_mass = f64::INFINITY;
    let (mut lam_num, mut lam_den) = (0.0, 0.0);
    for axis in Axis::ALL {
        let a = axis.index();
        let s = window.stencil(fluid, axis, q);
        if s.count > 0 {
            v_f[a] = s.velocity;
            water_mass = water_mass.min(s.mass);
            let vel = fluid.velocity(axis);
            let mut us = [0.0; 2];
            for i in 0..s.count as usize {
                let f = s.faces[i] as usize;
                let half = if prm.split_stencil {
                    let c = grid.face_coords(axis, f);
                    let x = grid.face_centre(axis, c[0], c[1], c[2]);
                    usize::from((0..3).map(|b| (x[b] - q[b]) * g.normal[b]).sum::<f64>() < 0.0)
                } else {
                    0
                };
                out.half_of[a][i] = half as u8;
                share_half[half][a] += s.shares[i];
                us[half] += s.shares[i] * vel[f];
            }
            for half in 0..2 {
                // A half with no face on this axis reads (and pushes) the whole stencil.
                v_half[half][a] = if prm.split_stencil && share_half[half][a] > 0.0 {
                    us[half] / share_half[half][a]
                } else {
                    s.velocity
                };
            }
            let n2 = g.normal[a] * g.normal[a];
            lam_num += n2 * share_half[0][a];
            lam_den += n2;
        }
        out.stencils[a] = s;
    }
    // Weight of the front half in the point's stiffness (the back half has 1 - lambda).
    // (Exactly 1 with one spring, so that the single-spring arithmetic is unchanged.)
    let lambda = if !prm.split_stencil {
        1.0
    } else if lam_den > 0.0 {
        lam_num / lam_den
    } else {
        0.5
    };
    let lam = [lambda, 1.0 - lambda];
    let v_rel: [f64; 3] = std::array::from_fn(|c| g.velocity[c] - v_f[c]);
    let rates: [f64; 2] = std::array::from_fn(|hf| {
        (0..3)
            .map(|c| (g.velocity[c] - v_half[hf][c]) * g.normal[c])
            .sum::<f64>()
    });
    let mut force = [0.0; 3];
    let mut f_half = [0.0; 2];
    if wet && water_mass.is_finite() {
        mem.wet = true;
        let law = &prm.law;
        let k = law.stiffness(g.area);
        let m_w = water_mass * g.area / (h * h);
        let m_eff = penalty::reduced_mass(solid_mass, m_w);
        let c = law.damping(k, m_eff);
        let mut spring = 0.0;
        for hf in 0..2 {
            mem.depth[hf] = if was_wet {
                (mem.depth[hf] + rates[hf] * dt_prev).max(0.0)
            } else {
                0.0
            };
            f_half[hf] = PenaltyLaw::normal_force(lam[hf] * k, lam[hf] * c, mem.depth[hf], rates[hf]);
            spring += 0.5 * lam[hf] * k * mem.depth[hf] * mem.depth[hf];
        }
        mem.lambda = lambda;
        let f = f_half[0] + f_half[1];
        force = g.normal.map(|n| f * n);
        out.pressing = f > 0.0;
        let mut tangential = [0.0; 3];
        match prm.tangential {
            TangentialLaw::Frictionless => {}
            TangentialLaw::Coulomb { mu } => {
                let v_t = friction::tangential(v_rel, g.normal);
                tangential = friction::coulomb(mu, f, v_t, m_eff, dt_prev.max(f64::MIN_POSITIVE));
            }
            TangentialLaw::NoSlip => {
                if mem.depth[0] > 0.0 || mem.depth[1] > 0.0 {
                    let v_t = friction::tangential(v_rel, g.normal);
                    let s: [f64; 3] = std::array::from_fn(|c| mem.slip[c] + v_t[c] * dt_prev);
                    mem.slip = friction::tangential(s, g.normal);
                    for a in 0..3 {
                        tangential[a] = k * mem.slip[a] + c * v_t[a];
                    }
                    spring += 0.5 * k * dot(mem.slip, mem.slip);
                } else {
                    mem.slip = [0.0; 3];
                }
            }
        }
        for a in 0..3 {
            force[a] += tangential[a];
        }
        // Face forces: each half's normal force on its own faces, the tangential force on all.
        for a in 0..3 {
            let st = &out.stencils[a];
            if st.count == 0 {
                // A component with no wet face cannot be applied to the water: apply it to neither.
                out.unapplied[a] = force[a];
                force[a] = 0.0;
                continue;
            }
            for i in 0..st.count as usize {
                if !prm.split_stencil {
                    out.face_force[a][i] = force[a] * st.shares[i];
                    continue;
                }
                let hf = out.half_of[a][i] as usize;
                let normal = if share_half[hf][a] > 0.0 {
                    f_half[hf] * st.shares[i] / share_half[hf][a]
                        + if share_half[1 - hf][a] > 0.0 {
                            0.0
                        } else {
                            f_half[1 - hf] * st.shares[i]
                        }
                } else {
                    0.0
                };
                out.face_force[a][i] = normal * g.normal[a] + tangential[a] * st.shares[i];
            }
        }
        out.penalty_energy = spring;
        let m_stab = penalty::reduced_mass(solid_mass, m_w);
        out.stable_dt = law.stable_dt(k, m_stab);
    } else {
        // Dry: forget the penetration; only the work of the last force remains to book.
        mem.wet = false;
        mem.depth = [0.0; 2];
        mem.slip = [0.0; 3];
    }
    // Trapezoidal interface work over the step just taken: each half's normal force on its
    // own relative velocity, the tangential rest on the whole stencil's.
    let f_old_n = mem.half_force[0] + mem.half_force[1];
    let t_old: [f64; 3] = std::array::from_fn(|c| mem.force[c] - f_old_n * g.normal[c]);
    let f_new_n = f_half[0] + f_half[1];
    let t_new: [f64; 3] = std::array::from_fn(|c| force[c] - f_new_n * g.normal[c]);
    out.interface_work = if prm.split_stencil {
        0.5 * ((mem.half_force[0] + f_half[0]) * rates[0]
            + (mem.half_force[1] + f_half[1]) * rates[1]
            + dot([t_old[0] + t_new[0], t_old[1] + t_new[1], t_old[2] + t_new[2]], v_rel))
            * dt_prev
    } else {
        0.5 * dot(
            [
                mem.force[0] + force[0],
                mem.force[1] + force[1],
                mem.force[2] + force[2],
            ],
            v_rel,
        ) * dt_prev
    };
    mem.half_force = f_half;
    mem.force = force;
    out.force = force;
    out
}
