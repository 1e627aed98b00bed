//! Struct-of-arrays storage of the water and the read-only view the kernels share.
//!
//! Each cell holds two transported quantities: the water mass `M` (kg, conserved) and the
//! water volume fraction `alpha` (the share of the cell the water occupies). The water's own
//! density is `rho_w = M / (alpha V)` with `V = h^3`, its pressure `p_w = EOS(rho_w)`, and the
//! cell's pressure (the volume-averaged stress of water plus void) is `p = alpha p_w`.
//! Water never pulls: below `rho0` the EOS gives `p_w = 0` and the water is stretched (it holds
//! sub-cell cavitation) down to `(1 - MAX_STRETCH) rho0`; beyond that the cell opens void
//! (`alpha = M / ((1 - MAX_STRETCH) rho0 V)`). A cell is *full* when
//! `alpha >= 1 - FULL_TOLERANCE`, *void* when `alpha <= VOID_FRACTION`, else *partial*.

use super::boundary::BoundaryKind;
use super::eos::Eos;

/// Cell holds (almost) no water.
pub const VOID: u8 = 0;
/// Cell is partly water, partly void.
pub const PARTIAL: u8 = 1;
/// Cell is full of (possibly compressed) water.
pub const FULL: u8 = 2;

/// `alpha` at or below this is void.
pub const VOID_FRACTION: f64 = 1e-9;
/// Masses below `MASS_FLUSH rho0 h^3` are round-off residues of the fluxes: the update sets
/// them to zero (so no arithmetic runs on denormal numbers) and books what it removed in
/// [`crate::fluid::FluidLedger::mass_flushed`].
pub const MASS_FLUSH: f64 = 1e-18;
/// `alpha` at or above `1 - FULL_TOLERANCE` is full.
pub const FULL_TOLERANCE: f64 = 1e-9;

/// Largest relative stretch `1 - rho_w / rho0` water keeps before the cell opens void.
pub const MAX_STRETCH: f64 = 0.1;

/// Consistent cell state from the transported `(M, alpha)`: returns
/// `(alpha, rho_w, p, state)` with `p = alpha EOS(rho_w)`.
///
/// `alpha` is clamped to `[0, 1]`; water stretched beyond `MAX_STRETCH` (or with a vanishing
/// `alpha`) takes the `alpha` of the limit stretch.
#[inline]
pub fn classify(eos: &Eos, volume: f64, mass: f64, alpha: f64) -> (f64, f64, f64, u8) {
    let rho_min = (1.0 - MAX_STRETCH) * eos.rho0;
    let mut a = alpha.clamp(0.0, 1.0);
    let mut rho = if a > VOID_FRACTION && mass > 0.0 {
        mass / (a * volume)
    } else {
        0.0
    };
    if rho < rho_min {
        // alpha = M / (rho_min V), so rho = rho_min exactly (no division: alpha V may
        // underflow for round-off residues).
        let a_lim = mass / (rho_min * volume);
        if a_lim >= 1.0 {
            a = 1.0;
            rho = mass / volume;
        } else {
            a = a_lim.max(0.0);
            rho = rho_min;
        }
    }
    let p = a * eos.pressure(rho);
    let state = if a >= 1.0 - FULL_TOLERANCE {
        FULL
    } else if a > VOID_FRACTION {
        PARTIAL
    } else {
        VOID
    };
    (a, rho, p, state)
}

/// Values of a cell, real or ghost.
#[derive(Debug, Clone, Copy)]
pub struct CellVal {
    /// Water mass (kg).
    pub m: f64,
    /// Pressure (Pa).
    pub p: f64,
    /// Volume fraction.
    pub f: f64,
    /// Water density (kg/m^3).
    pub rho: f64,
    /// VOID, PARTIAL or FULL.
    pub state: u8,
}

impl CellVal {
    /// The void ghost beyond an open side.
    pub const VOID: CellVal = CellVal {
        m: 0.0,
        p: 0.0,
        f: 0.0,
        rho: 0.0,
        state: VOID,
    };
}

/// All per-cell and per-face buffers, allocated once.
#[derive(Debug, Clone)]
pub struct Buffers {
    /// Water mass per cell (kg): the conserved variable.
    pub mass: Vec<f64>,
    /// Water volume fraction `alpha` per cell: transported.
    pub frac: Vec<f64>,
    /// Pressure per cell (Pa).
    pub pres: Vec<f64>,
    /// Pressure the momentum equation uses: `max(0, p + alpha q)` with the bulk-viscous `q` (Pa).
    pub pmom: Vec<f64>,
    /// Water density per cell (kg/m^3).
    pub rho: Vec<f64>,
    /// VOID / PARTIAL / FULL per cell.
    pub state: Vec<u8>,
    /// Reference pressure of the non-reflecting sides (Pa).
    pub p_ref: Vec<f64>,
    /// Per cell `[s, s rho_w]`: the outflow scaling of the positivity limiter and that times
    /// the water density (kg/m^3), scratch.
    pub limit: Vec<[f64; 2]>,
    /// Net limited inflow `[dv, dm]` per cell (volume as a fraction of `h^3`, mass in kg),
    /// scratch of the update pass.
    pub inflow: Vec<[f64; 2]>,
    /// Ghost donors of the update pass beyond the open sides, `4 n[0]` per chunk of rows,
    /// scratch.
    pub ghost: Vec<[f64; 2]>,
    /// Face velocities (m/s), `vel[axis]`.
    pub vel: [Vec<f64>; 3],
    /// Velocities after the momentum pass, scratch.
    pub vel_tmp: [Vec<f64>; 3],
    /// Accumulated external (coupling) forces per face (N), cleared by each step.
    pub fext: [Vec<f64>; 3],
    /// Water volume through each face in the current step, as a fraction of `h^3` (along
    /// +axis), scratch.
    pub flux: [Vec<f64>; 3],
    /// Face class from the momentum pass, scratch.
    pub class: [Vec<u8>; 3],
    /// Per row of each face array: 1 if the row holds a face integrated by the momentum
    /// equation (from the momentum pass), scratch.
    pub row_wet: [Vec<u8>; 3],
    /// Per row of cells (a line along x, index `j + ny k`): 1 if every cell of the row holds
    /// no water (`M = 0`) at the start of the step, scratch. The passes skip the arithmetic
    /// of faces and cells whose whole neighbourhood is such void (see [`super::momentum`],
    /// [`super::transport`]); the skipped arithmetic would give the same bits.
    pub row_void: Vec<u8>,
}

/// Read-only view of the cell fields with the ghost rules of the boundary kinds.
#[derive(Debug, Clone, Copy)]
pub struct CellView<'a> {
    /// Cell counts.
    pub n: [usize; 3],
    /// Side kinds `[axis][side]`.
    pub bounds: [[BoundaryKind; 2]; 3],
    /// Water mass (kg).
    pub mass: &'a [f64],
    /// Volume fraction.
    pub frac: &'a [f64],
    /// Pressure (Pa).
    pub pres: &'a [f64],
    /// Water density (kg/m^3).
    pub rho: &'a [f64],
    /// Cell state.
    pub state: &'a [u8],
}

impl CellView<'_> {
    /// Linear index of an in-range cell.
    #[inline]
    pub fn idx(&self, c: [usize; 3]) -> usize {
        c[0] + self.n[0] * (c[1] + self.n[1] * c[2])
    }

    /// Cell at signed coordinates; at most one coordinate may be out of range, and then the
    /// ghost rule of that side applies (mirror; wall: mirror counted as full; open: void).
    #[inline(always)]
    pub fn cell(&self, c: [isize; 3]) -> CellVal {
        let mut m = [0usize; 3];
        let mut ghost: Option<BoundaryKind> = None;
        for a in 0..3 {
            let n = self.n[a] as isize;
            let x = c[a];
            if x < 0 {
                ghost = Some(self.bounds[a][0]);
                m[a] = (-x - 1).min(n - 1) as usize;
            } else if x >= n {
                ghost = Some(self.bounds[a][1]);
                m[a] = (2 * n - x - 1).max(0) as usize;
            } else {
                m[a] = x as usize;
            }
        }
        if ghost == Some(BoundaryKind::Open) {
            return CellVal::VOID;
        }
        let i = self.idx(m);
        CellVal {
            m: self.mass[i],
            p: self.pres[i],
            f: self.frac[i],
            rho: self.rho[i],
            state: if ghost.is_some_and(BoundaryKind::is_wall) {
                FULL
            } else {
                self.state[i]
            },
        }
    }

    /// Volume fraction at signed coordinates with the ghost rules (cheaper than `cell`).
    #[inline]
    pub fn frac_at(&self, c: [isize; 3]) -> f64 {
        self.cell(c).f
    }
}

/// Face classes written by the momentum pass.
pub mod class {
    /// Velocity prescribed by the boundary (walls, impedance faces).
    pub const FIXED: u8 = 0;
    /// Integrated by the momentum equation.
    pub const MOMENTUM: u8 = 1;
    /// No water: extrapolated from neighbouring momentum faces, else 0.
    pub const DRY: u8 = 2;
}

/// Mass of the control volume of a face between cells `l | r` (kg): half of each.
#[inline]
pub fn face_mass(l: &CellVal, r: &CellVal) -> f64 {
    0.5 * (l.m + r.m)
}
