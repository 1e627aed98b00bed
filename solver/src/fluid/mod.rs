//! # The Eulerian water
//!
//! A weakly compressible, viscous free-surface flow of water and void on a fixed uniform
//! staggered (MAC) grid, stepped explicitly (docs/model/design.md section 4, "Water").
//!
//! ## Formulation
//!
//! *Two transported fields per cell*: the water mass `M` (kg, conserved exactly) and the
//! water volume fraction `alpha` (the share of the cell the water occupies). The water's own
//! density is `rho_w = M / (alpha h^3)`, its pressure the seed's linear EOS
//! `p_w = rho0 c^2 (1 - rho0 / rho_w)` ([`eos`]), cut off at 0 in tension, and the cell's
//! pressure, the volume average of water and void stress, is `p = alpha p_w`. Void holds no
//! mass and no stress. In a mixed cell water and void share the cell's volumetric strain
//! (the "compression term"): squeezed, the water of a surface cell takes up pressure at
//! once, so it rests on the water under it instead of falling through the void; stretched,
//! it carries no tension (sub-cell cavitation) and beyond a 10 % stretch the cell opens void
//! ([`state::classify`]). This is the mixed-cell rule of the production CEL codes
//! (equal volumetric strain with a tension cut-off).
//!
//! Why not keep the water of a mixed cell at `p = 0` (pressure equilibrium with the void)?
//! Tried first: then the water of a partial cell stacked on another partial cell (any
//! tilted or smeared surface) has no pressure support and falls freely, hits the water that
//! has just filled up below it, and the water-hammer made a sloshing tank blow up.
//!
//! *One step* `step(dt)` (symplectic Euler: velocities first, then mass with the new
//! velocities, stable for acoustic waves up to `c dt / h = 1/sqrt 3`):
//! 1. momentum ([`momentum`]): `u' = u + dt (-grad p / rho + g + nu lap u - (U.grad) u)` on
//!    every face with water, face mass `(M_L + M_R)/2`; the cell pressure includes the
//!    linear bulk viscosity `q = -b1 rho_w c h div u` (b1 = 0.06 by default, as
//!    Abaqus/Explicit), which damps the grid-scale acoustic noise a weakly compressible
//!    free-surface flow otherwise fills with tension cut-off cavitation;
//! 2. coupling forces on the faces they touch ([`momentum::apply_forces`]);
//! 3. final velocities and water-volume fluxes ([`transport`], [`vof`]): faces with no
//!    water take the mean of their wet neighbours; each face's volume flux comes from an
//!    interface-sharpening reconstruction in the donor (default: Hirt-Nichols donor-acceptor
//!    across the interface, limited MUSCL along it) and carries the donor's water density;
//! 4. a positivity limiter scales each cell's outflows so that no mass goes negative;
//! 5. `M += inflow - outflow`, `alpha = alpha (1 + dt div u) + inflow - outflow`, the EOS
//!    and the bulk-viscous pressure for the next step.
//!
//! *Stability.* `dt <= 1 / ((sqrt(3) c / z + |u|max + |v|max + |w|max) / h + 6 nu / h^2)`,
//! `z = sqrt(1 + b1^2) - b1`: acoustic, advective and viscous limits added as rates
//! ([`Fluid::stable_dt_limit`]). The step is taken from outside ([`Fluid::step`]) so that a
//! coupled run can use one step for the sphere and the water.
//!
//! *Boundaries* ([`boundary`]): each side of the box is a symmetry plane, a slip or no-slip
//! wall, open, or one of the seed's non-reflecting kinds.
//!
//! *Coupling* ([`coupling`]): [`Fluid::sample`] reads the water at a point and
//! [`Fluid::add_point_force`] pushes on it with the same interpolation weights; the
//! [`FluidLedger`] books the work done, the impulse given and the impulse dropped.
//!
//! *Determinism.* Every pass writes each face or cell from values of the previous pass only;
//! sums are taken per fixed chunk of rows and added in chunk order. Results are bit-identical
//! for any number of rayon threads.
//!
//! *Speed* (figures in docs/benchmarks/README.md). Each pass has a fast
//! path for the rows of faces or cells whose stencil lies inside the box (fixed strides, no
//! ghost rules, no bounds checks) and the general per-face code near the sides. Rows of cells
//! with no water at all ([`state::Buffers::row_void`], found at the start of each step) skip
//! the arithmetic wherever the result is known: faces between two such rows are dry and keep
//! their velocity, faces with no wet face near them get `u = 0` and no flux, cells whose row
//! and four neighbouring rows are such void stay void. Each shortcut writes the bits the full
//! arithmetic would, so the results are the same as without them (the bench prints a
//! checksum of the fields to check it). The three components of the momentum pass, and
//! those of the flux pass, run at once. The momentum loop takes its x-neighbours from one
//! window per array (constant offsets from one base register), and the hot loops select with
//! plain comparisons where `f64::max`/`min`/`signum` would give the same values. The cell
//! update runs as two loops per row (net limited inflow into a scratch, then the cell
//! states) so that each loop's addresses fit the registers, rows on open sides included
//! (ghost donors; the side books in the old order); the hot loops test finiteness once per
//! row (a running sum of `u - u`) and index exact-length shifted slices. Measured with
//! callgrind: 664 -> 520 -> 508 -> 416 instructions per cell-step at the seed tank with 6 mm
//! cells. Tried and rejected: splitting the
//! momentum loop into blocks so that it vectorises (LLVM's cost model still declines for
//! SSE2, the default x86-64 target; it vectorises for AVX2), the same x-windows in the cell
//! update while it was one loop (more instructions, not fewer), the two-loop split in the
//! momentum pass (more instructions: that loop is bound by its arithmetic), and rounding-level
//! rewrites of
//! the bulk-viscous pressure (they change the last bits, and the dam-break column height,
//! which is sensitive to those, moved by 0.02; see `tests/fluid_dam_break.rs`).
//!
//! *Lowered sound speed.* [`SoundSpeed::Lowered`] requires `c >= 10` times the fastest flow
//! speed expected; the choice is in every [`FluidLedger`] (`sound_speed`,
//! `sound_speed_lowered`), and `max_mach` reports what the run reached.

pub mod boundary;
pub mod config;
pub mod coupling;
pub mod cut;
pub mod eos;
pub mod error;
pub mod grid;
mod init;
pub mod ledger;
pub(crate) mod momentum;
mod output;
pub(crate) mod state;
pub(crate) mod transport;
pub(crate) mod vof;

pub use boundary::{Boundaries, BoundaryKind};
pub use config::{FluidConfig, PHYSICAL_SOUND_SPEED, SoundSpeed, Transport, WaterProperties};
pub use coupling::FluidSample;
pub use cut::{SolidFractions, SolidMotion};
pub use eos::Eos;
pub use error::FluidError;
pub use grid::{Axis, Grid};
pub use ledger::FluidLedger;

use rayon::prelude::*;

use ledger::Totals;
use momentum::{MomentumAcc, MomentumInput, MomentumParams};
use state::{Buffers, CellView, classify};
use transport::{CellChunk, CellPassInput, FluxAcc, FluxInput, TransportParams, UpdateAcc};

/// Rows (lines of cells or faces along x) per parallel work chunk. Fixed, so that chunked
/// sums do not depend on the number of threads.
const ROWS_PER_CHUNK: usize = 4;

/// Faces per component reserved for coupling forces, so that a coupled run's
/// `add_point_force` calls do not allocate.
const FORCE_FACES_RESERVED: usize = 1 << 14;

/// Face mass at or below which a face counts as dry, relative to `rho0 h^3`.
const DRY_FACE_FRACTION: f64 = cut::DRY_MASS_FRACTION;

/// The water: grid, fields and books.
#[derive(Debug, Clone)]
pub struct Fluid {
    config: FluidConfig,
    grid: Grid,
    eos: Eos,
    buf: Buffers,
    time: f64,
    steps: u64,
    p_ref_set: bool,
    max_speed: [f64; 3],
    totals: Totals,
    /// Per-chunk sums of the momentum pass, one array per component (the three run at once).
    mom_acc: [Vec<MomentumAcc>; 3],
    /// Faces (per component) that `add_point_force` touched since the last step.
    force_faces: [Vec<usize>; 3],
    /// Per-chunk results of the flux pass, one array per component.
    flux_acc: [Vec<FluxAcc>; 3],
    upd_acc: Vec<UpdateAcc>,
    /// Scratch and merge memory of the cut-cell update ([`cut`]).
    cut: cut::CutScratch,
    /// Impulse the water received through obstructed faces so far (N s): minus the body's.
    cut_impulse: [f64; 3],
    /// Kinetic energy of the cut faces after the last step beyond the plain books (J,
    /// [`cut::kinetic_correction`]); 0 after a plain step.
    cut_kinetic: f64,
    /// Potential energy of the cut cells' water beyond the plain books (J,
    /// [`cut::potential_correction`]), for the fractions of the last step or carve.
    cut_potential: f64,
}

impl Fluid {
    /// An empty (all void, at rest) box as configured; rejects bad configuration naming the
    /// field.
    pub fn new(config: FluidConfig) -> Result<Self, FluidError> {
        config.validate()?;
        let grid = config.grid();
        let eos = Eos {
            rho0: config.water.density,
            c: config.water.sound_speed.value(),
        };
        let nc = grid.cell_count();
        let faces = |a: Axis| grid.face_count(a);
        let f64s = |a: Axis| vec![0.0; faces(a)];
        let buf = Buffers {
            mass: vec![0.0; nc],
            frac: vec![0.0; nc],
            pres: vec![0.0; nc],
            pmom: vec![0.0; nc],
            rho: vec![eos.rho0; nc],
            state: vec![state::VOID; nc],
            p_ref: vec![0.0; nc],
            limit: vec![[1.0, 0.0]; nc],
            inflow: vec![[0.0, 0.0]; nc],
            ghost: vec![[0.0, 0.0]; 4 * grid.n[0] * (grid.n[1] * grid.n[2]).div_ceil(ROWS_PER_CHUNK)],
            vel: Axis::ALL.map(f64s),
            vel_tmp: Axis::ALL.map(f64s),
            fext: Axis::ALL.map(f64s),
            flux: Axis::ALL.map(f64s),
            class: Axis::ALL.map(|a| vec![0u8; faces(a)]),
            row_wet: Axis::ALL.map(|a| {
                let d = grid.face_dims(a);
                vec![0u8; d[1] * d[2]]
            }),
            row_void: vec![0u8; grid.n[1] * grid.n[2]],
        };
        let chunks = |rows: usize| rows.div_ceil(ROWS_PER_CHUNK);
        let max_face_chunks = Axis::ALL
            .iter()
            .map(|&a| {
                let d = grid.face_dims(a);
                chunks(d[1] * d[2])
            })
            .max()
            .unwrap_or(1);
        let cell_chunks = chunks(grid.n[1] * grid.n[2]);
        let mut fluid = Self {
            config,
            grid,
            eos,
            buf,
            time: 0.0,
            steps: 0,
            p_ref_set: false,
            max_speed: [0.0; 3],
            totals: Totals::default(),
            mom_acc: std::array::from_fn(|_| vec![MomentumAcc::default(); max_face_chunks]),
            force_faces: [
                Vec::with_capacity(FORCE_FACES_RESERVED),
                Vec::with_capacity(FORCE_FACES_RESERVED),
                Vec::with_capacity(FORCE_FACES_RESERVED),
            ],
            flux_acc: std::array::from_fn(|_| vec![FluxAcc::default(); max_face_chunks]),
            upd_acc: vec![UpdateAcc::default(); cell_chunks],
            cut: cut::CutScratch::default(),
            cut_impulse: [0.0; 3],
            cut_kinetic: 0.0,
            cut_potential: 0.0,
        };
        fluid.refresh_cells();
        Ok(fluid)
    }

    /// The configuration.
    pub fn config(&self) -> &FluidConfig {
        &self.config
    }

    /// Grid geometry (origin, h, cell counts) and index helpers.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The EOS (reference density, sound speed).
    pub fn eos(&self) -> &Eos {
        &self.eos
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Water mass per cell (kg), cell layout of [`Grid`].
    pub fn mass(&self) -> &[f64] {
        &self.buf.mass
    }

    /// Water volume fraction per cell.
    pub fn water_fraction(&self) -> &[f64] {
        &self.buf.frac
    }

    /// Pressure per cell (Pa).
    pub fn pressure(&self) -> &[f64] {
        &self.buf.pres
    }

    /// Water density per cell (kg/m^3): `M/V` in full cells, `rho0` elsewhere.
    pub fn water_density(&self) -> &[f64] {
        &self.buf.rho
    }

    /// Velocity component normal to `axis` on its faces (m/s), face layout of [`Grid`].
    pub fn velocity(&self, axis: Axis) -> &[f64] {
        &self.buf.vel[axis.index()]
    }

    /// Largest face speed of the current velocities, per component (m/s).
    pub fn max_speed(&self) -> [f64; 3] {
        self.max_speed
    }

    /// The explicit stability limit of the step (s):
    /// `1 / ((sqrt(3) c / z + |u|max + |v|max + |w|max) / h + 6 nu / h^2)` with
    /// `z = sqrt(1 + b1^2) - b1` the reduction of the acoustic limit by the bulk viscosity
    /// `b1` (the fraction of critical damping it adds to the highest mode).
    pub fn stable_dt_limit(&self) -> f64 {
        let h = self.grid.h;
        let nu = self.config.water.viscosity / self.eos.rho0;
        let adv: f64 = self.max_speed.iter().sum();
        let b1 = self.config.bulk_viscosity;
        let z = (1.0 + b1 * b1).sqrt() - b1;
        1.0 / ((3f64.sqrt() * self.eos.c / z + adv) / h + 6.0 * nu / (h * h))
    }

    /// The step to take: `cfl` times [`Fluid::stable_dt_limit`] (s).
    pub fn stable_dt(&self) -> f64 {
        self.config.cfl * self.stable_dt_limit()
    }

    fn cell_view(&self) -> CellView<'_> {
        CellView {
            n: self.grid.n,
            bounds: self.config.boundaries.table(),
            mass: &self.buf.mass,
            frac: &self.buf.frac,
            pres: &self.buf.pres,
            rho: &self.buf.rho,
            state: &self.buf.state,
        }
    }

    /// Make `alpha`, `rho_w`, `p` and the state of every cell consistent with `(M, alpha)`.
    fn refresh_cells(&mut self) {
        let vol = self.grid.cell_volume();
        for ci in 0..self.grid.cell_count() {
            let (f, r, p, s) = classify(&self.eos, vol, self.buf.mass[ci], self.buf.frac[ci]);
            self.buf.frac[ci] = f;
            self.buf.rho[ci] = r;
            self.buf.pres[ci] = p;
            self.buf.pmom[ci] = p;
            self.buf.state[ci] = s;
        }
    }

    fn refresh_max_speed(&mut self) {
        for a in 0..3 {
            self.max_speed[a] = self.buf.vel[a].iter().fold(0.0, |m, v| m.max(v.abs()));
        }
    }

    /// Advance the water by `dt` (s), applying and clearing the gathered coupling forces.
    ///
    /// Fails with [`FluidError::Unstable`] if `dt` exceeds [`Fluid::stable_dt_limit`] and with
    /// [`FluidError::NonFinite`] naming the face or cell if a value stops being finite; after an
    /// error the state is not meaningful. Allocates nothing.
    pub fn step(&mut self, dt: f64) -> Result<(), FluidError> {
        self.step_inner(dt, None)
    }

    /// Advance the water by `dt` (s) while a body moves from the fractions `old` to `new`
    /// (cut cells, [`cut`]): the water keeps out of the body's volume and pushes on it
    /// through [`Fluid::obstruction_force`]. Errors as [`Fluid::step`].
    pub fn step_cut(&mut self, dt: f64, old: &SolidFractions, new: &SolidFractions) -> Result<(), FluidError> {
        self.step_inner(dt, Some((old, new)))
    }

    /// The pressure the momentum pass uses per cell (Pa): the EOS pressure plus the
    /// bulk-viscous term, cut off at 0.
    pub fn momentum_pressure(&self) -> &[f64] {
        &self.buf.pmom
    }

    /// Impulse (N s) the water received through obstructed faces so far: minus the body's.
    pub fn obstruction_impulse(&self) -> [f64; 3] {
        self.cut_impulse
    }

    /// The force (N, along +axis) the water exerts on a body with fractions `fr` through the
    /// `axis`-face `f` (global face coordinates) in the next step, `None` where it exerts none
    /// ([`cut::obstruction_force`]): what the next [`Fluid::step_cut`] with `old = fr` takes
    /// from the water's momentum.
    pub fn obstruction_force(&self, fr: &SolidFractions, axis: Axis, f: [usize; 3]) -> Option<f64> {
        let h = self.grid.h;
        let m_tiny = DRY_FACE_FRACTION * self.eos.rho0 * h * h * h;
        cut::obstruction_force(
            fr,
            self.grid.n,
            h,
            m_tiny,
            &self.buf.mass,
            &self.buf.pmom,
            axis.index(),
            f,
        )
        .map(|(force, _)| force)
    }

    /// Remove the water from a body's volume, for a body placed in the water at the start:
    /// each cell keeps the share of its water that fits its open volume, at the same density
    /// (so a hydrostatic column stays hydrostatic), and its `alpha` becomes the water's share
    /// of the open volume.
    pub fn carve(&mut self, fr: &SolidFractions) {
        let v = self.grid.cell_volume();
        let n = self.grid.n;
        for c in cut::box_cells(fr.lo, std::array::from_fn(|k| (fr.lo[k] + fr.dims[k]).min(n[k]))) {
            let ci = self.grid.cell_index(c[0], c[1], c[2]);
            let theta = fr.open_at(c);
            if theta >= 1.0 {
                continue;
            }
            let alpha = self.buf.frac[ci];
            let water = alpha.min(theta);
            let mass = if alpha > 0.0 {
                self.buf.mass[ci] * water / alpha
            } else {
                0.0
            };
            self.buf.mass[ci] = mass;
            let (f, r, p, st) = if theta > 0.0 {
                classify(&self.eos, theta * v, mass, water / theta)
            } else {
                classify(&self.eos, v, 0.0, 0.0)
            };
            self.buf.frac[ci] = f;
            self.buf.rho[ci] = r;
            self.buf.pres[ci] = p;
            self.buf.pmom[ci] = p;
            self.buf.state[ci] = st;
        }
        let vel = [&self.buf.vel[0][..], &self.buf.vel[1][..], &self.buf.vel[2][..]];
        self.cut_kinetic = cut::kinetic_correction(fr, n, &self.buf.mass, vel);
        self.cut_potential = cut::potential_correction(fr, n, &self.buf.mass, self.config.gravity[1]);
    }

    fn step_inner(&mut self, dt: f64, cut_fr: Option<(&SolidFractions, &SolidFractions)>) -> Result<(), FluidError> {
        let limit = self.stable_dt_limit();
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(FluidError::InvalidConfig {
                field: "dt",
                reason: format!("must be a positive time (s), got {dt}"),
            });
        }
        if dt > limit || limit.is_nan() {
            return Err(FluidError::Unstable { dt, limit });
        }
        if !self.p_ref_set {
            self.capture_reference_pressure();
        }
        let h = self.grid.h;
        let n = self.grid.n;
        let rho0 = self.eos.rho0;
        let bounds = self.config.boundaries.table();
        // Small grids run on the calling thread: handing their few rows to the pool costs
        // more than it saves. The chunking, and so the result, is the same either way.
        let parallel = self.grid.cell_count() >= self.config.parallel_min_cells;
        let Buffers {
            mass,
            frac,
            pres,
            pmom,
            rho,
            state,
            p_ref,
            limit,
            inflow,
            ghost,
            vel,
            vel_tmp,
            fext,
            flux,
            class,
            row_wet,
            row_void,
        } = &mut self.buf;

        // 0. Rows of cells with no water at all.
        {
            let row = n[0];
            let body = |(m, v): (&[f64], &mut [u8])| {
                for (mr, vr) in m.chunks(row).zip(v.iter_mut()) {
                    *vr = mr.iter().all(|&x| x == 0.0) as u8;
                }
            };
            if parallel {
                mass.par_chunks(row * ROWS_PER_CHUNK)
                    .zip(row_void.par_chunks_mut(ROWS_PER_CHUNK))
                    .for_each(body);
            } else {
                mass.chunks(row * ROWS_PER_CHUNK)
                    .zip(row_void.chunks_mut(ROWS_PER_CHUNK))
                    .for_each(body);
            }
        }
        let row_void: &[u8] = row_void;

        // 1. Momentum.
        let mprm = MomentumParams {
            h,
            dt,
            nu: self.config.water.viscosity / rho0,
            gravity: self.config.gravity,
            m_floor: self.config.force_min_fraction * rho0 * h * h * h,
            m_tiny: DRY_FACE_FRACTION * rho0 * h * h * h,
            c: self.eos.c,
        };
        {
            let cells = CellView {
                n,
                bounds,
                mass,
                frac,
                pres: pmom,
                rho,
                state,
            };
            let inp = MomentumInput {
                cells,
                p_eos: pres,
                p_ref,
                vel: [&vel[0], &vel[1], &vel[2]],
                row_void,
                prm: mprm,
            };
            let [vt0, vt1, vt2] = vel_tmp;
            let [fe0, fe1, fe2] = fext;
            let [cl0, cl1, cl2] = class;
            let [rw0, rw1, rw2] = row_wet;
            let [ma0, ma1, ma2] = &mut self.mom_acc;
            let tot = &mut self.totals;
            // The three components read the same start-of-step fields and write their own
            // arrays: they run at once (one wait for the pool instead of three); their sums are
            // added in component order, so the result is the same as one after another.
            let mut m0 = || run_momentum::<0>(&inp, vt0, cl0, rw0, ma0, parallel);
            let mut m1 = || run_momentum::<1>(&inp, vt1, cl1, rw1, ma1, parallel);
            let mut m2 = || run_momentum::<2>(&inp, vt2, cl2, rw2, ma2, parallel);
            let (visc0, (visc1, visc2)) = if parallel {
                rayon::join(m0, || rayon::join(m1, m2))
            } else {
                (m0(), (m1(), m2()))
            };
            tot.viscous += visc0;
            tot.viscous += visc1;
            tot.viscous += visc2;
            if let Some((old, new)) = cut_fr {
                let imp = cut::correct_momentum(old, n, h, dt, mprm.m_tiny, mass, pmom, [vt0, vt1, vt2]);
                for a in 0..3 {
                    self.cut_impulse[a] += imp[a];
                }
                cut::close_faces(new, n, self.grid.origin, h, [vt0, vt1, vt2]);
            }
            // Coupling forces, only on the faces they touch.
            let ff = &mut self.force_faces;
            let res = [
                momentum::apply_forces::<0>(&inp, &ff[0], fe0, vt0, cl0),
                momentum::apply_forces::<1>(&inp, &ff[1], fe1, vt1, cl1),
                momentum::apply_forces::<2>(&inp, &ff[2], fe2, vt2, cl2),
            ];
            for (a, (applied, dropped, work)) in res.into_iter().enumerate() {
                tot.external_impulse[a] += applied;
                tot.dropped_impulse[a] += dropped;
                tot.external_work += work;
                ff[a].clear();
            }
        }

        // 2. Final velocities and raw fluxes.
        {
            let cells = CellView {
                n,
                bounds,
                mass,
                frac,
                pres,
                rho,
                state,
            };
            let inp = FluxInput {
                cells,
                vel_tmp: [&vel_tmp[0], &vel_tmp[1], &vel_tmp[2]],
                class: [&class[0], &class[1], &class[2]],
                row_wet: [&row_wet[0], &row_wet[1], &row_wet[2]],
                prm: TransportParams {
                    h,
                    dt,
                    scheme: self.config.transport,
                },
            };
            let [v0, v1, v2] = vel;
            let [fl0, fl1, fl2] = flux;
            let [fa0, fa1, fa2] = &mut self.flux_acc;
            let time = self.time;
            // Independent per component, as the momentum pass; errors in component order.
            let mut f0 = || run_flux::<0>(&inp, v0, fl0, fa0, time, parallel);
            let mut f1 = || run_flux::<1>(&inp, v1, fl1, fa1, time, parallel);
            let mut f2 = || run_flux::<2>(&inp, v2, fl2, fa2, time, parallel);
            let (r0, (r1, r2)) = if parallel {
                rayon::join(f0, || rayon::join(f1, f2))
            } else {
                (f0(), (f1(), f2()))
            };
            self.max_speed[0] = r0?;
            self.max_speed[1] = r1?;
            self.max_speed[2] = r2?;
            if let Some((old, new)) = cut_fr {
                let (lo, hi) = cut::union_box(old, new, n);
                cut::scale_fluxes(old, new, lo, hi, n, [fl0, fl1, fl2]);
            }
        }

        // 3. Positivity limiter, 4. conservative update and EOS.
        let cinp = CellPassInput {
            n,
            h,
            dt_over_h: dt / h,
            q_coeff: self.config.bulk_viscosity * self.eos.c * h,
            mass_flush: state::MASS_FLUSH * rho0 * h * h * h,
            bounds,
            flux: [&flux[0], &flux[1], &flux[2]],
            vel: [&vel[0], &vel[1], &vel[2]],
            row_void,
        };
        let row = n[0];
        let len = row * ROWS_PER_CHUNK;
        {
            let frac_ro: &[f64] = frac;
            let rho_ro: &[f64] = rho;
            let body = |(c, l): (usize, &mut [[f64; 2]])| {
                transport::scale_chunk(&cinp, frac_ro, rho_ro, c * ROWS_PER_CHUNK, l)
            };
            if parallel {
                limit.par_chunks_mut(len).enumerate().for_each(body);
            } else {
                limit.chunks_mut(len).enumerate().for_each(body);
            }
        }
        if let Some((old, new)) = cut_fr {
            let (lo, hi) = cut::union_box(old, new, n);
            let cs = &mut self.cut;
            cs.lo = lo;
            cs.hi = hi;
            cs.alpha_old.clear();
            for c in cut::box_cells(lo, hi) {
                let ci = c[0] + n[0] * (c[1] + n[1] * c[2]);
                cut::limit_cell(old, n, c, frac, rho, [&flux[0], &flux[1], &flux[2]], limit);
                cs.alpha_old.push(frac[ci]);
            }
        }
        let eos = self.eos;
        let limit_ro: &[[f64; 2]] = limit;
        let upd = &mut self.upd_acc;
        type UpdItem<'b> = (
            usize,
            (
                (
                    (
                        (((&'b mut [f64], &'b mut [f64]), &'b mut [f64]), &'b mut [f64]),
                        &'b mut [f64],
                    ),
                    &'b mut [u8],
                ),
                ((&'b mut [[f64; 2]], &'b mut [[f64; 2]]), &'b mut UpdateAcc),
            ),
        );
        let body = |(c, ((((((m, f), r), p), pm), s), ((inflow, ghost), acc))): UpdItem| {
            *acc = UpdateAcc::default();
            let out = CellChunk {
                mass: m,
                frac: f,
                rho: r,
                pres: p,
                pmom: pm,
                state: s,
                inflow,
                ghost,
            };
            transport::update_chunk(&cinp, &eos, limit_ro, c * ROWS_PER_CHUNK, out, acc);
        };
        if parallel {
            mass.par_chunks_mut(len)
                .zip(frac.par_chunks_mut(len))
                .zip(rho.par_chunks_mut(len))
                .zip(pres.par_chunks_mut(len))
                .zip(pmom.par_chunks_mut(len))
                .zip(state.par_chunks_mut(len))
                .zip(
                    inflow
                        .par_chunks_mut(len)
                        .zip(ghost.par_chunks_mut(4 * row))
                        .zip(upd.par_iter_mut()),
                )
                .enumerate()
                .for_each(body);
        } else {
            mass.chunks_mut(len)
                .zip(frac.chunks_mut(len))
                .zip(rho.chunks_mut(len))
                .zip(pres.chunks_mut(len))
                .zip(pmom.chunks_mut(len))
                .zip(state.chunks_mut(len))
                .zip(
                    inflow
                        .chunks_mut(len)
                        .zip(ghost.chunks_mut(4 * row))
                        .zip(upd.iter_mut()),
                )
                .enumerate()
                .for_each(body);
        }
        if let Some((old, new)) = cut_fr {
            let cs = &mut self.cut;
            cs.cells.clear();
            let fl = [&flux[0][..], &flux[1][..], &flux[2][..]];
            let ve = [&vel[0][..], &vel[1][..], &vel[2][..]];
            for (q, c) in cut::box_cells(cs.lo, cs.hi).enumerate() {
                let ci = c[0] + n[0] * (c[1] + n[1] * c[2]);
                let at_open_side = (0..3).any(|a| {
                    (c[a] == 0 && !bounds[a][0].is_closed()) || (c[a] + 1 == n[a] && !bounds[a][1].is_closed())
                });
                if at_open_side {
                    continue;
                }
                let u = cut::cell_update(old, new, n, c, dt / h, cs.alpha_old[q], mass[ci], fl, ve, limit_ro);
                cs.cells.push(u);
            }
            let vol = h * h * h;
            let q_coeff = self.config.bulk_viscosity * self.eos.c * h;
            cut::finish_cells(
                cs,
                &eos,
                vol,
                h,
                dt,
                q_coeff,
                n,
                self.config.gravity,
                |ci, m, (a, r, p, pm, st)| {
                    mass[ci] = m;
                    frac[ci] = a;
                    rho[ci] = r;
                    pres[ci] = p;
                    pmom[ci] = pm;
                    state[ci] = st;
                },
            );
        }
        let nchunks = (n[1] * n[2]).div_ceil(ROWS_PER_CHUNK);
        for acc in &self.upd_acc[..nchunks] {
            self.totals.mass_out += acc.mass_out;
            self.totals.mass_in += acc.mass_in;
            self.totals.flushed += acc.flushed;
        }
        if let Some(ci) = self.upd_acc[..nchunks].iter().find_map(|a| a.nonfinite) {
            return Err(FluidError::NonFinite {
                field: "water_mass",
                cell: self.grid.cell_coords(ci),
                time: self.time,
            });
        }
        (self.cut_kinetic, self.cut_potential) = match cut_fr {
            Some((_, new)) => {
                let vel = [&self.buf.vel[0][..], &self.buf.vel[1][..], &self.buf.vel[2][..]];
                (
                    cut::kinetic_correction(new, n, &self.buf.mass, vel),
                    cut::potential_correction(new, n, &self.buf.mass, self.config.gravity[1]),
                )
            }
            None => (0.0, 0.0),
        };
        self.time += dt;
        self.steps += 1;
        Ok(())
    }

    /// The books now: mass, momentum and energies of the water, and the running totals.
    pub fn ledger(&self) -> FluidLedger {
        let cells = self.cell_view();
        let vel = [&self.buf.vel[0][..], &self.buf.vel[1][..], &self.buf.vel[2][..]];
        let (water_mass, momentum, ke, ce, pe) =
            ledger::state_sums(&self.grid, &self.eos, self.config.gravity, &cells, vel);
        let max_speed = self.max_speed.iter().fold(0.0f64, |a, &b| a.max(b));
        FluidLedger {
            time: self.time,
            steps: self.steps,
            sound_speed: self.eos.c,
            sound_speed_lowered: self.config.water.sound_speed.is_lowered(),
            water_mass,
            momentum,
            kinetic_energy: ke + self.cut_kinetic,
            compression_energy: ce,
            potential_energy: pe + self.cut_potential,
            external_work: self.totals.external_work,
            external_impulse: self.totals.external_impulse,
            dropped_impulse: self.totals.dropped_impulse,
            viscous_dissipation: self.totals.viscous,
            boundary_mass_out: self.totals.mass_out,
            boundary_mass_in: self.totals.mass_in,
            mass_flushed: self.totals.flushed,
            max_speed,
            max_mach: max_speed / self.eos.c,
        }
    }

    /// Normal force (N, along the outward normal) of the water on side `high` of `axis`, at
    /// rest: per face, the inner cell's pressure times `h^2` plus the weight component of the
    /// water the face carries, `p h^2 + m_face (g . n_out)`. For the bottom of a tank at rest
    /// this is the weight of the water above it.
    pub fn wall_force(&self, axis: Axis, high: bool) -> f64 {
        let cells = self.cell_view();
        let g = &self.grid;
        let a = axis.index();
        let n = g.n;
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let g_out = if high {
            self.config.gravity[a]
        } else {
            -self.config.gravity[a]
        };
        let mut total = 0.0;
        for q in 0..n[c] {
            for p in 0..n[b] {
                let mut ci = [0isize; 3];
                ci[b] = p as isize;
                ci[c] = q as isize;
                ci[a] = if high { n[a] as isize - 1 } else { 0 };
                let me = cells.cell(ci);
                let share = 0.5;
                total += me.p * g.h * g.h + me.m * share * g_out;
            }
        }
        total
    }
}

fn run_momentum<const D: usize>(
    inp: &MomentumInput,
    out: &mut [f64],
    cls: &mut [u8],
    row_wet: &mut [u8],
    acc: &mut [MomentumAcc],
    parallel: bool,
) -> f64 {
    let mut fd = inp.cells.n;
    fd[D] += 1;
    let len = fd[0] * ROWS_PER_CHUNK;
    let nchunks = (fd[1] * fd[2]).div_ceil(ROWS_PER_CHUNK);
    type Item<'b> = (
        usize,
        (((&'b mut [f64], &'b mut [u8]), &'b mut [u8]), &'b mut MomentumAcc),
    );
    let body = |(c, (((o, cl), rw), a)): Item| {
        *a = MomentumAcc::default();
        momentum::momentum_chunk::<D>(inp, c * ROWS_PER_CHUNK, o, cl, rw, a);
    };
    if parallel {
        out.par_chunks_mut(len)
            .zip(cls.par_chunks_mut(len))
            .zip(row_wet.par_chunks_mut(ROWS_PER_CHUNK))
            .zip(acc.par_iter_mut())
            .enumerate()
            .for_each(body);
    } else {
        out.chunks_mut(len)
            .zip(cls.chunks_mut(len))
            .zip(row_wet.chunks_mut(ROWS_PER_CHUNK))
            .zip(acc.iter_mut())
            .enumerate()
            .for_each(body);
    }
    let mut sum = MomentumAcc::default();
    for a in &acc[..nchunks] {
        sum.add(a);
    }
    sum.viscous
}

fn run_flux<const D: usize>(
    inp: &FluxInput,
    vel: &mut [f64],
    flux: &mut [f64],
    acc: &mut [FluxAcc],
    time: f64,
    parallel: bool,
) -> Result<f64, FluidError> {
    let mut fd = inp.cells.n;
    fd[D] += 1;
    let len = fd[0] * ROWS_PER_CHUNK;
    let nchunks = (fd[1] * fd[2]).div_ceil(ROWS_PER_CHUNK);
    type Item<'b> = (usize, ((&'b mut [f64], &'b mut [f64]), &'b mut FluxAcc));
    let body = |(c, ((v, f), a)): Item| {
        *a = FluxAcc::default();
        transport::flux_chunk::<D>(inp, c * ROWS_PER_CHUNK, v, f, a);
    };
    if parallel {
        vel.par_chunks_mut(len)
            .zip(flux.par_chunks_mut(len))
            .zip(acc.par_iter_mut())
            .enumerate()
            .for_each(body);
    } else {
        vel.chunks_mut(len)
            .zip(flux.chunks_mut(len))
            .zip(acc.iter_mut())
            .enumerate()
            .for_each(body);
    }
    let mut max_speed = 0.0f64;
    for a in &acc[..nchunks] {
        if let Some(fi) = a.nonfinite {
            let i = fi % fd[0];
            let r = fi / fd[0];
            return Err(FluidError::NonFinite {
                field: ["velocity_x", "velocity_y", "velocity_z"][D],
                cell: [i, r % fd[1], r / fd[1]],
                time,
            });
        }
        max_speed = max_speed.max(a.max_speed);
    }
    Ok(max_speed)
}
