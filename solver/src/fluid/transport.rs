//! Transport: final face velocities, water-volume fluxes, the positivity limiter and the
//! conservative update of water mass and volume fraction.
//!
//! Every face carries one water-volume flux `Phi` (a fraction of `h^3`, along +axis) from
//! [`super::vof`]; the matching mass flux is `rho_D h^3 Phi` with the donor's water density.
//! Each flux is subtracted from its donor and added to its acceptor, so the water mass
//! changes only through the open sides (conserved to round-off in a closed box).
//!
//! Volume fraction (equal volumetric strain of water and void in a cell, the "compression
//! term" of mixed cells, as a Lagrange-plus-remap step):
//! `alpha' = alpha (1 + dt div u) + sum Phi_in - sum Phi_out`, with
//! `dt div u = dt sum_faces u_out / h`. Under compression the water of a mixed cell is
//! squeezed with its void and takes up pressure; in tension [`super::state::classify`] opens
//! void instead.
//!
//! Positivity: fluxes are computed from the start-of-step state on all faces at once
//! (unsplit), so a cell could send more than it holds. Each cell's outflows are scaled by
//! `s = min(1, alpha / sum Phi_out)` (the same factor bounds its mass, since all its outflows
//! carry the same density), which keeps `M >= 0` and keeps every flux a single number shared
//! by donor and acceptor.
//!
//! The update also computes the linear bulk-viscous pressure `q = -b1 rho_w c h div u` of
//! each cell (Pa) for the next momentum pass.

use super::boundary::BoundaryKind;
use super::config::Transport;
use super::eos::Eos;
use super::state::{CellView, FULL, VOID, VOID_FRACTION, class, classify};

/// Step-wide constants of the transport pass.
#[derive(Debug, Clone, Copy)]
pub struct TransportParams {
    /// Cell size (m).
    pub h: f64,
    /// Time step (s).
    pub dt: f64,
    /// Volume-fraction scheme.
    pub scheme: Transport,
}

/// Inputs of the flux pass.
#[derive(Debug, Clone, Copy)]
pub struct FluxInput<'a> {
    /// Cells at the start of the step.
    pub cells: CellView<'a>,
    /// Velocities from the momentum pass (m/s).
    pub vel_tmp: [&'a [f64]; 3],
    /// Face classes from the momentum pass.
    pub class: [&'a [u8]; 3],
    /// Rows holding a momentum-class face, from the momentum pass.
    pub row_wet: [&'a [u8]; 3],
    /// Constants.
    pub prm: TransportParams,
}

/// Per-chunk results of the flux pass.
#[derive(Debug, Clone, Copy, Default)]
pub struct FluxAcc {
    /// Largest |u| of the final velocities (m/s).
    pub max_speed: f64,
    /// A face index (the first found, in a fixed order) whose velocity is not finite.
    pub nonfinite: Option<usize>,
}

#[inline]
fn face_dims<const D: usize>(n: [usize; 3]) -> [usize; 3] {
    let mut d = n;
    d[D] += 1;
    d
}

/// Final velocities and raw volume fluxes of the faces normal to `D` in rows `first_row..`.
pub fn flux_chunk<const D: usize>(
    inp: &FluxInput,
    first_row: usize,
    vel_out: &mut [f64],
    flux_out: &mut [f64],
    acc: &mut FluxAcc,
) {
    let n = inp.cells.n;
    let fd = face_dims::<D>(n);
    let fs = [1, fd[0], fd[0] * fd[1]];
    let cs = [1, n[0], n[0] * n[1]];
    let rows = vel_out.len() / fd[0];
    let first_face = first_row * fd[0];
    let vt = inp.vel_tmp[D];
    let cl = inp.class[D];
    let lo_kind = inp.cells.bounds[D][0];
    let hi_kind = inp.cells.bounds[D][1];
    let cr_per_u = inp.prm.dt / inp.prm.h;
    for r in 0..rows {
        let row = first_row + r;
        let j = row % fd[1];
        let k = row / fd[1];
        let (i0, i1) = super::momentum::fast_range::<D>(n, j, k);
        let all_nb = super::momentum::row_has_all_neighbours::<D>(n, j, k);
        // A dry face can only borrow a velocity from this row or the four rows around it.
        let rw = inp.row_wet[D];
        let near_wet = rw[row] != 0
            || (j > 0 && rw[row - 1] != 0)
            || (j + 1 < fd[1] && rw[row + 1] != 0)
            || (k > 0 && rw[row - fd[1]] != 0)
            || (k + 1 < fd[2] && rw[row + fd[1]] != 0);
        let on_side = match D {
            1 => (j == 0 || j == n[1]).then_some((j != 0) as usize),
            2 => (k == 0 || k == n[2]).then_some((k != 0) as usize),
            _ => None,
        };
        if let Some(side) = on_side {
            let span = r * fd[0]..(r + 1) * fd[0];
            let (v, f) = (&mut vel_out[span.clone()], &mut flux_out[span]);
            side_row::<D>(inp, row, side, near_wet, v, f, acc);
            continue;
        }
        for i in (0..i0).chain(i1.max(i0)..fd[0]) {
            let local = r * fd[0] + i;
            let fi = first_face + local;
            let c = [i, j, k];
            let mut u = if cl[fi] == class::DRY {
                if near_wet {
                    dry_velocity(vt, cl, fi, c, fd, fs)
                } else {
                    0.0
                }
            } else {
                vt[fi]
            };
            // The no-inflow clamp also holds for extrapolated boundary faces.
            if c[D] == 0 && lo_kind == BoundaryKind::NoInflowOutflow {
                u = u.min(0.0);
            } else if c[D] == n[D] && hi_kind == BoundaryKind::NoInflowOutflow {
                u = u.max(0.0);
            }
            if !u.is_finite() && acc.nonfinite.is_none() {
                acc.nonfinite = Some(fi);
            }
            acc.max_speed = acc.max_speed.max(u.abs());
            vel_out[local] = u;
            flux_out[local] = face_flux::<D>(inp, c, u);
        }
        if i1 > i0 && !near_wet {
            // No momentum face in this row or the four around it: every interior face is dry
            // with nothing to borrow, so u = 0 and no flux (what the loop below gives).
            let local = r * fd[0] + i0;
            vel_out[local..local + (i1 - i0)].fill(0.0);
            flux_out[local..local + (i1 - i0)].fill(0.0);
        } else if i1 > i0 {
            let len = i1 - i0;
            let local = r * fd[0] + i0;
            let fi = first_face + local;
            let ci = i0 + cs[1] * j + cs[2] * k;
            let vt_row = &vt[fi..fi + len];
            let cl_row = &cl[fi..fi + len];
            let st_l = &inp.cells.state[ci - cs[D]..ci - cs[D] + len];
            let st_r = &inp.cells.state[ci..ci + len];
            let fr_l = &inp.cells.frac[ci - cs[D]..ci - cs[D] + len];
            let fr_r = &inp.cells.frac[ci..ci + len];
            let v_out = &mut vel_out[local..local + len];
            let f_out = &mut flux_out[local..local + len];
            let mut max_speed = acc.max_speed;
            // Sum of u - u: 0 while every u is finite, NaN from the first one that is not.
            let mut nan_sum = 0.0;
            for q in 0..len {
                // (Rows with no wet face near took the shortcut above.)
                let u = if cl_row[q] != class::DRY {
                    vt_row[q]
                } else if all_nb {
                    dry_velocity_interior(vt, cl, fi + q, fs)
                } else {
                    dry_velocity(vt, cl, fi + q, [i0 + q, j, k], fd, fs)
                };
                // 0 for finite u, NaN for infinite or NaN u (not foldable without fast-math).
                #[allow(clippy::eq_op)]
                let zero_if_finite = u - u;
                nan_sum += zero_if_finite;
                // Plain compare-and-select: the same values as f64::max / min / signum here
                // (a NaN |u| keeps max_speed, a NaN Courant number becomes 1, u != 0 in the
                // signed branches) without their NaN handling.
                let au = u.abs();
                max_speed = if au > max_speed { au } else { max_speed };
                v_out[q] = u;
                let (st, fr) = if u > 0.0 {
                    (st_l[q], fr_l[q])
                } else {
                    (st_r[q], fr_r[q])
                };
                let cr = au * cr_per_u;
                let cr = if cr < 1.0 { cr } else { 1.0 };
                f_out[q] = if u == 0.0 {
                    0.0
                } else if st == FULL {
                    if u > 0.0 { cr } else { -cr }
                } else if st == VOID {
                    let v = fr * cr;
                    if u > 0.0 { v } else { -v }
                } else {
                    face_flux::<D>(inp, [i0 + q, j, k], u)
                };
            }
            acc.max_speed = max_speed;
            // NaN != 0: some velocity is not finite. Its face carries the velocity as its
            // flux (what `face_flux` gives), and the first such face is reported.
            if nan_sum != 0.0 {
                for (fq, &u) in f_out.iter_mut().zip(v_out.iter()) {
                    if !u.is_finite() {
                        *fq = u;
                    }
                }
                if acc.nonfinite.is_none() {
                    acc.nonfinite = (0..len).find(|&q| !v_out[q].is_finite()).map(|q| fi + q);
                }
            }
        }
    }
}

/// [`flux_chunk`] for face row `row` (normal to `D` = 1 or 2) on side `side` (0 low, 1 high)
/// of the box: the general loop's velocities and [`face_flux`]'s fluxes, with the side's
/// kind and the inner cells (the donors of outflow) fixed for the row; only faces whose
/// donor is partly filled take [`face_flux`].
fn side_row<const D: usize>(
    inp: &FluxInput,
    row: usize,
    side: usize,
    near_wet: bool,
    vel_out: &mut [f64],
    flux_out: &mut [f64],
    acc: &mut FluxAcc,
) {
    let cells = &inp.cells;
    let n = cells.n;
    let fd = face_dims::<D>(n);
    let fs = [1, fd[0], fd[0] * fd[1]];
    let (j, k) = (row % fd[1], row / fd[1]);
    let kind = cells.bounds[D][side];
    let (vt, cl) = (inp.vel_tmp[D], inp.class[D]);
    let fi0 = row * fd[0];
    let mut inner = [0, j, k];
    inner[D] -= side;
    let ci0 = cells.idx(inner);
    let (frac, state) = (&cells.frac[ci0..ci0 + n[0]], &cells.state[ci0..ci0 + n[0]]);
    let cr_per_u = inp.prm.dt / inp.prm.h;
    let (closed, free) = (kind.is_closed(), kind == BoundaryKind::FreeInflowOutflow);
    let no_inflow = kind == BoundaryKind::NoInflowOutflow;
    let mut max_speed = acc.max_speed;
    // Sum of u - u: 0 while every u is finite, NaN from the first one that is not.
    let mut nan_sum = 0.0;
    for i in 0..fd[0] {
        let fi = fi0 + i;
        let mut u = if cl[fi] != class::DRY {
            vt[fi]
        } else if near_wet {
            dry_velocity(vt, cl, fi, [i, j, k], fd, fs)
        } else {
            0.0
        };
        // The no-inflow clamp also holds for extrapolated boundary faces.
        if no_inflow {
            u = if side == 0 { u.min(0.0) } else { u.max(0.0) };
        }
        #[allow(clippy::eq_op)]
        let zero_if_finite = u - u;
        nan_sum += zero_if_finite;
        // Compare-and-select as in `flux_chunk` (the same values as f64::max / min / signum).
        let au = u.abs();
        max_speed = if au > max_speed { au } else { max_speed };
        vel_out[i] = u;
        flux_out[i] = if u == 0.0 || closed {
            0.0
        } else {
            let cr = au * cr_per_u;
            let cr = if cr < 1.0 { cr } else { 1.0 };
            let sign = if u > 0.0 { 1.0 } else { -1.0 };
            if (side == 0) == (u > 0.0) {
                // Inflow: the donor is the ghost beyond the side.
                if free { sign * frac[i] * cr } else { 0.0 }
            } else if state[i] == FULL {
                sign * cr
            } else if frac[i] <= 0.0 {
                0.0
            } else if state[i] == VOID {
                sign * (frac[i] * cr)
            } else {
                face_flux::<D>(inp, [i, j, k], u)
            }
        };
    }
    acc.max_speed = max_speed;
    // NaN != 0: some velocity is not finite. Its face carries the velocity as its flux
    // (what `face_flux` gives), and the first such face is reported.
    if nan_sum != 0.0 {
        for (fq, &u) in flux_out.iter_mut().zip(vel_out.iter()) {
            if !u.is_finite() {
                *fq = u;
            }
        }
        if acc.nonfinite.is_none() {
            acc.nonfinite = vel_out.iter().position(|u| !u.is_finite()).map(|i| fi0 + i);
        }
    }
}

/// [`dry_velocity`] for a face whose six neighbours all exist.
#[inline]
fn dry_velocity_interior(vt: &[f64], cl: &[u8], fi: usize, fs: [usize; 3]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0u32;
    for a in 0..3 {
        if cl[fi - fs[a]] == class::MOMENTUM {
            sum += vt[fi - fs[a]];
            count += 1;
        }
        if cl[fi + fs[a]] == class::MOMENTUM {
            sum += vt[fi + fs[a]];
            count += 1;
        }
    }
    if count > 0 { sum / count as f64 } else { 0.0 }
}

/// Mean of the wet (momentum-class) neighbours of a dry face, else 0.
#[inline]
fn dry_velocity(vt: &[f64], cl: &[u8], fi: usize, c: [usize; 3], fd: [usize; 3], fs: [usize; 3]) -> f64 {
    let mut sum = 0.0;
    let mut count = 0u32;
    for a in 0..3 {
        if c[a] > 0 && cl[fi - fs[a]] == class::MOMENTUM {
            sum += vt[fi - fs[a]];
            count += 1;
        }
        if c[a] + 1 < fd[a] && cl[fi + fs[a]] == class::MOMENTUM {
            sum += vt[fi + fs[a]];
            count += 1;
        }
    }
    if count > 0 { sum / count as f64 } else { 0.0 }
}

/// Raw water-volume flux (fraction of `h^3`, along +D) through one face with final
/// velocity `u`. Inflow from a ghost (free inflow) is returned with the sign of `u` too.
#[inline]
fn face_flux<const D: usize>(inp: &FluxInput, c: [usize; 3], u: f64) -> f64 {
    if u == 0.0 || !u.is_finite() {
        return if u.is_finite() { 0.0 } else { u };
    }
    let cells = &inp.cells;
    let n = cells.n;
    let prm = &inp.prm;
    let cr = (u.abs() * (prm.dt / prm.h)).min(1.0);
    let sign = u.signum();
    let on_lo = c[D] == 0;
    let on_hi = c[D] == n[D];
    if on_lo || on_hi {
        let kind = cells.bounds[D][if on_lo { 0 } else { 1 }];
        if kind.is_closed() {
            return 0.0;
        }
        // Inflow: the donor is the ghost beyond the side.
        if (on_lo && u > 0.0) || (on_hi && u < 0.0) {
            return match kind {
                BoundaryKind::FreeInflowOutflow => {
                    let mut inner = c;
                    if on_hi {
                        inner[D] -= 1;
                    }
                    sign * cells.frac[cells.idx(inner)] * cr
                }
                _ => 0.0,
            };
        }
    }
    // Donor, its upstream neighbour and the acceptor along D.
    let step: isize = if u > 0.0 { 1 } else { -1 };
    let mut donor = [c[0] as isize, c[1] as isize, c[2] as isize];
    if u > 0.0 {
        donor[D] -= 1;
    }
    let di = cells.idx([donor[0] as usize, donor[1] as usize, donor[2] as usize]);
    let f_d = cells.frac[di];
    let state = cells.state[di];
    if state == FULL {
        return sign * cr;
    }
    if f_d <= 0.0 {
        return 0.0;
    }
    let vol = if state == VOID {
        f_d * cr
    } else {
        let mut up = donor;
        up[D] -= step;
        let mut acc = donor;
        acc[D] += step;
        let f_u = cells.frac_at(up);
        let f_a = cells.frac_at(acc);
        // Interface normal from central differences of alpha at the donor.
        let mut nrm = [0.0f64; 3];
        for (a, na) in nrm.iter_mut().enumerate() {
            let mut p = donor;
            p[a] += 1;
            let mut m = donor;
            m[a] -= 1;
            *na = (cells.frac_at(p) - cells.frac_at(m)).abs();
        }
        match prm.scheme {
            Transport::DonorAcceptor => {
                let others = (0..3).filter(|&a| a != D).map(|a| nrm[a]).fold(0.0, f64::max);
                let use_acceptor = nrm[D] >= others || f_a <= VOID_FRACTION || f_u <= VOID_FRACTION;
                super::vof::donor_acceptor(f_d, f_a, use_acceptor, cr)
            }
            Transport::DonorAcceptorMuscl => {
                let others = (0..3).filter(|&a| a != D).map(|a| nrm[a]).fold(0.0, f64::max);
                if nrm[D] >= others || f_a <= VOID_FRACTION || f_u <= VOID_FRACTION {
                    super::vof::donor_acceptor(f_d, f_a, true, cr)
                } else {
                    super::vof::muscl(f_u, f_d, f_a, cr)
                }
            }
            Transport::Thinc { beta } => {
                let sum = nrm[0] + nrm[1] + nrm[2];
                if (f_a - f_d) * (f_d - f_u) > 0.0 && sum > 0.0 {
                    let gamma = if f_a > f_u { 1.0 } else { -1.0 };
                    let w = nrm[D] / sum;
                    w * super::vof::thinc(f_d, gamma, beta, cr) + (1.0 - w) * super::vof::muscl(f_u, f_d, f_a, cr)
                } else {
                    super::vof::muscl(f_u, f_d, f_a, cr)
                }
            }
        }
    };
    sign * vol
}

/// Mutable chunks of the cell fields written by the update pass.
#[derive(Debug)]
pub struct CellChunk<'a> {
    /// Water mass (kg).
    pub mass: &'a mut [f64],
    /// Volume fraction.
    pub frac: &'a mut [f64],
    /// Water density (kg/m^3).
    pub rho: &'a mut [f64],
    /// Pressure (Pa).
    pub pres: &'a mut [f64],
    /// Pressure for the momentum equation, with bulk viscosity (Pa).
    pub pmom: &'a mut [f64],
    /// Cell state.
    pub state: &'a mut [u8],
    /// Net limited inflow `[dv, dm]` per cell, scratch (written by the update's first loop).
    pub inflow: &'a mut [[f64; 2]],
    /// Ghost donors `[1, inflow density]` beyond the open sides of one row (low y, high y,
    /// low z, high z; `n[0]` each), scratch.
    pub ghost: &'a mut [[f64; 2]],
}

/// Inputs of the cell passes (limiter and update).
#[derive(Debug, Clone, Copy)]
pub struct CellPassInput<'a> {
    /// Cell counts.
    pub n: [usize; 3],
    /// Cell size (m).
    pub h: f64,
    /// `dt / h` (s/m).
    pub dt_over_h: f64,
    /// Bulk-viscosity factor `b1 c h` (m^2/s).
    pub q_coeff: f64,
    /// Masses below this are flushed to zero (kg).
    pub mass_flush: f64,
    /// Side kinds.
    pub bounds: [[BoundaryKind; 2]; 3],
    /// Raw volume fluxes.
    pub flux: [&'a [f64]; 3],
    /// Final face velocities (m/s).
    pub vel: [&'a [f64]; 3],
    /// Per row of cells, 1 if the row held no water at the start of the step.
    pub row_void: &'a [u8],
}

impl CellPassInput<'_> {
    /// Per row `(j, k)`: index of the low `a`-face of cell `(0, j, k)` and the stride to its
    /// high face, for a = x, y, z.
    #[inline]
    fn row_faces(&self, j: usize, k: usize) -> [(usize, usize); 3] {
        let n = self.n;
        [
            ((n[0] + 1) * (j + n[1] * k), 1),
            (n[0] * (j + (n[1] + 1) * k), n[0]),
            (n[0] * (j + n[1] * k), n[0] * n[1]),
        ]
    }
}

/// Outflow scaling `s = min(1, alpha / sum out)` for cells in rows `first_row..`, stored with
/// `s rho_w` (kg/m^3), the density factor of the cell's limited outflows, as the pair
/// `limit = [s, s rho_w]` (one load gives the update both factors of a donor).
pub fn scale_chunk(inp: &CellPassInput, frac: &[f64], rho: &[f64], first_row: usize, limit: &mut [[f64; 2]]) {
    let n = inp.n;
    let rows = limit.len() / n[0];
    for r in 0..rows {
        let row = first_row + r;
        let out = &mut limit[r * n[0]..(r + 1) * n[0]];
        let rho = &rho[row * n[0]..(row + 1) * n[0]];
        if inp.row_void[row] != 0 {
            // A cell without water sends nothing (its volume fluxes are all 0): s = 1.
            for (l, &rw) in out.iter_mut().zip(rho) {
                *l = [1.0, rw];
            }
            continue;
        }
        let rf = inp.row_faces(row % n[1], row / n[1]);
        // Per axis the low faces of the row's cells; the high faces are `rf[a].1` further
        // (x: the next face, so one window). Exact lengths: no bounds checks in the loop.
        let nx = n[0];
        let (fx0, fx1) = (
            &inp.flux[0][rf[0].0..rf[0].0 + nx],
            &inp.flux[0][rf[0].0 + 1..rf[0].0 + nx + 1],
        );
        let side = |a: usize, off: usize| &inp.flux[a][rf[a].0 + off..rf[a].0 + off + nx];
        let (fy0, fy1, fz0, fz1) = (side(1, 0), side(1, rf[1].1), side(2, 0), side(2, rf[2].1));
        let frac = &frac[row * nx..(row + 1) * nx];
        let pos = |v: f64| if v > 0.0 { v } else { 0.0 };
        for i in 0..nx {
            // Outflow: positive flux through the high face, negative through the low one.
            let mut out_sum = 0.0;
            out_sum += pos(fx1[i]) + pos(-fx0[i]);
            out_sum += pos(fy1[i]) + pos(-fy0[i]);
            out_sum += pos(fz1[i]) + pos(-fz0[i]);
            let f = frac[i];
            // (1 - 8 eps) keeps alpha - sum(s Phi) >= 0 despite rounding in the sum.
            let sc = if out_sum > f {
                (f / out_sum) * (1.0 - 8.0 * f64::EPSILON)
            } else {
                1.0
            };
            out[i] = [sc, sc * rho[i]];
        }
    }
}

/// Per-chunk results of the update pass.
#[derive(Debug, Clone, Copy, Default)]
pub struct UpdateAcc {
    /// Mass that left through the sides (kg).
    pub mass_out: f64,
    /// Mass that came in through the sides (kg).
    pub mass_in: f64,
    /// Round-off residues set to zero (kg).
    pub flushed: f64,
    /// A cell index (the first found, in a fixed order) whose mass is not finite.
    pub nonfinite: Option<usize>,
}

/// New water mass and volume fraction of cells in rows `first_row..`, then their EOS state
/// and bulk-viscous pressure.
pub fn update_chunk(
    inp: &CellPassInput,
    eos: &Eos,
    limit: &[[f64; 2]],
    first_row: usize,
    out: CellChunk,
    acc: &mut UpdateAcc,
) {
    let mut out = out;
    let volume = inp.h * inp.h * inp.h;
    let n = inp.n;
    let rows = out.mass.len() / n[0];
    for r in 0..rows {
        let row = first_row + r;
        let c1 = row % n[1];
        let c2 = row / n[1];
        let rf = inp.row_faces(c1, c2);
        let rv = inp.row_void;
        // Beyond a side nothing flows in: walls and symmetry planes pass nothing, open and
        // no-inflow sides no mass, free inflow the fraction of the (void) inner cell.
        let void_around = n[0] >= 3
            && rv[row] != 0
            && (c1 == 0 || rv[row - 1] != 0)
            && (c1 + 1 == n[1] || rv[row + 1] != 0)
            && (c2 == 0 || rv[row - n[1]] != 0)
            && (c2 + 1 == n[2] || rv[row + n[1]] != 0);
        // The sides of the box the row touches along y and z (low y, high y, low z, high z)
        // that water can cross; closed sides pass nothing, so there the row is as interior.
        let open = |at: bool, a: usize, s: usize| {
            let kind = inp.bounds[a][s];
            (at && !kind.is_closed()).then_some(kind)
        };
        let sides = [
            open(c1 == 0, 1, 0),
            open(c1 + 1 == n[1], 1, 1),
            open(c2 == 0, 2, 0),
            open(c2 + 1 == n[2], 2, 1),
        ];
        let inner = r * n[0] + 1..r * n[0] + n[0] - 1;
        if void_around {
            // The cells 1..nx-1 and all their neighbours hold no water: every mass flux of
            // these cells is 0, so M stays 0 and the flush leaves the void state (what the
            // arithmetic below gives, without it; the side books gain only zeros).
            let (f, rw, p, st) = classify(eos, volume, 0.0, 0.0);
            out.mass[inner.clone()].fill(0.0);
            out.frac[inner.clone()].fill(f);
            out.rho[inner.clone()].fill(rw);
            out.pres[inner.clone()].fill(p);
            out.pmom[inner.clone()].fill(0.0);
            out.state[inner].fill(st);
            update_cell(inp, eos, limit, row, r, 0, &mut out, acc);
            update_cell(inp, eos, limit, row, r, n[0] - 1, &mut out, acc);
        } else if n[0] >= 3 {
            // A row with side books takes its cells in order (end, inner cells, end), as
            // one cell after another would: those books and the flushed mass are sums whose
            // last bits depend on the order of the additions.
            let in_order = sides.iter().any(Option::is_some);
            if in_order {
                update_cell(inp, eos, limit, row, r, 0, &mut out, acc);
            }
            let cells = CellChunk {
                mass: &mut out.mass[inner.clone()],
                frac: &mut out.frac[inner.clone()],
                rho: &mut out.rho[inner.clone()],
                pres: &mut out.pres[inner.clone()],
                pmom: &mut out.pmom[inner.clone()],
                state: &mut out.state[inner.clone()],
                inflow: &mut out.inflow[inner],
                ghost: &mut out.ghost[..],
            };
            update_inner_cells(inp, eos, limit, row, rf, sides, cells, in_order, acc);
            if !in_order {
                update_cell(inp, eos, limit, row, r, 0, &mut out, acc);
            }
            update_cell(inp, eos, limit, row, r, n[0] - 1, &mut out, acc);
        } else {
            for i in 0..n[0] {
                update_cell(inp, eos, limit, row, r, i, &mut out, acc);
            }
        }
    }
}

/// [`update_chunk`] for cell `i` of row `row` (the chunk's row `r`), with the ghost rules of
/// every side it touches and the side books (the general path).
#[allow(clippy::too_many_arguments)]
fn update_cell(
    inp: &CellPassInput,
    eos: &Eos,
    limit: &[[f64; 2]],
    row: usize,
    r: usize,
    i: usize,
    out: &mut CellChunk,
    acc: &mut UpdateAcc,
) {
    let CellChunk {
        mass,
        frac,
        rho,
        pres,
        pmom,
        state,
        ..
    } = out;
    let volume = inp.h * inp.h * inp.h;
    let n = inp.n;
    let cs = [1, n[0], n[0] * n[1]];
    let (c1, c2) = (row % n[1], row / n[1]);
    let rf = inp.row_faces(c1, c2);
    let c = [i, c1, c2];
    let ci = row * n[0] + i;
    let local = r * n[0] + i;
    let [s_me, sr_me] = limit[ci];
    let rho_me = rho[local];
    let mut dm = [0.0; 3];
    let mut dv = [0.0; 3];
    let mut dvel = [0.0; 3];
    for a in 0..3 {
        let lo = rf[a].0 + i;
        let hi = lo + rf[a].1;
        dvel[a] = inp.vel[a][hi] - inp.vel[a][lo];
        let f_lo = inp.flux[a][lo];
        let f_hi = inp.flux[a][hi];
        let at_lo = c[a] == 0;
        let at_hi = c[a] + 1 == n[a];
        // Low face: inflow if positive (donor below or the ghost), else outflow.
        let (v_lo, m_lo) = if f_lo > 0.0 {
            if at_lo {
                (f_lo, f_lo * inflow_density(inp, a, 0, rho_me))
            } else {
                let [s, sr] = limit[ci - cs[a]];
                (f_lo * s, f_lo * sr)
            }
        } else {
            (f_lo * s_me, f_lo * sr_me)
        };
        let (v_hi, m_hi) = if f_hi < 0.0 {
            if at_hi {
                (f_hi, f_hi * inflow_density(inp, a, 1, rho_me))
            } else {
                let [s, sr] = limit[ci + cs[a]];
                (f_hi * s, f_hi * sr)
            }
        } else {
            (f_hi * s_me, f_hi * sr_me)
        };
        dv[a] = v_lo - v_hi;
        dm[a] = (m_lo - m_hi) * volume;
        if at_lo {
            book_low(acc, m_lo, volume);
        }
        if at_hi {
            book_high(acc, m_hi, volume);
        }
    }
    let div = dvel[0] + dvel[1] + dvel[2];
    let dv = dv[0] + dv[1] + dv[2];
    let dm = dm[0] + dm[1] + dm[2];
    let mut m = mass[local] + dm;
    if !m.is_finite() && acc.nonfinite.is_none() {
        acc.nonfinite = Some(ci);
    }
    let mut alpha = frac[local] * (1.0 + inp.dt_over_h * div) + dv;
    if m < inp.mass_flush {
        acc.flushed += m;
        m = 0.0;
        alpha = 0.0;
    }
    mass[local] = m;
    let (f, rw, p, st) = classify(eos, volume, m, alpha);
    frac[local] = f;
    rho[local] = rw;
    pres[local] = p;
    // q = -b1 rho c h div u, with div u = div / h.
    let q = -inp.q_coeff * rw * div / inp.h;
    pmom[local] = if st == VOID { 0.0 } else { (p + f * q).max(0.0) };
    state[local] = st;
}

/// Side books of the limited mass flux `m` (a fraction of `h^3` times kg/m^3, along +axis)
/// through a low side: in if positive, out if not; `volume = h^3`.
#[inline]
fn book_low(acc: &mut UpdateAcc, m: f64, volume: f64) {
    if m > 0.0 {
        acc.mass_in += m * volume;
    } else {
        acc.mass_out -= m * volume;
    }
}

/// Side books as [`book_low`], through a high side: out if positive, in if not.
#[inline]
fn book_high(acc: &mut UpdateAcc, m: f64, volume: f64) {
    if m > 0.0 {
        acc.mass_out += m * volume;
    } else {
        acc.mass_in -= m * volume;
    }
}

/// [`update_chunk`] for the cells `1..nx-1` of a row (`n[0] >= 3`): no ghost rules along x.
/// A neighbour beyond a closed side is the cell itself (nothing crosses such a face, so it
/// is never used); beyond an open side (`sides`: low y, high y, low z, high z) the donor of
/// inflow is the ghost, with scale 1 and the inflow density ([`inflow_density`]), and the
/// flux through that side goes into the side books. With `in_order`, the flushed mass and
/// the first non-finite cell go straight into `acc` (the row's cells are taken in order);
/// otherwise the row's sums are added after.
///
/// Two loops: [`net_inflow`] (fluxes and limits, into the scratch `out.inflow`) and
/// [`cell_states`] (velocities, old and new cell fields). One loop over all 30 arrays keeps
/// more addresses than there are registers and reloads them from the stack (about 37 of
/// its 202 instructions per cell); split, each loop's addresses stay in registers. The
/// arithmetic, and so the result, is that of [`update_cell`].
#[inline]
#[allow(clippy::too_many_arguments)]
fn update_inner_cells<'a>(
    inp: &CellPassInput<'a>,
    eos: &Eos,
    limit: &[[f64; 2]],
    row: usize,
    rf: [(usize, usize); 3],
    sides: [Option<BoundaryKind>; 4],
    out: CellChunk,
    in_order: bool,
    acc: &mut UpdateAcc,
) {
    let n = inp.n;
    let len = out.mass.len();
    let volume = inp.h * inp.h * inp.h;
    let cs = [1, n[0], n[0] * n[1]];
    let c = row * n[0] + 1;
    let (c1, c2) = (row % n[1], row / n[1]);
    // Neighbour offsets along y and z; zero beyond a side.
    let om = [if c1 > 0 { cs[1] } else { 0 }, if c2 > 0 { cs[2] } else { 0 }];
    let op = [
        if c1 + 1 < n[1] { cs[1] } else { 0 },
        if c2 + 1 < n[2] { cs[2] } else { 0 },
    ];
    // The low face of each cell along each axis; the high face is `rf[a].1` further (x: the
    // next one, so the x arrays are one window each).
    let lo = [rf[0].0 + 1, rf[1].0 + 1, rf[2].0 + 1];
    let (hy, hz) = (lo[1] + rf[1].1, lo[2] + rf[2].1);
    let faces = |f: [&'a [f64]; 3]| -> [&'a [f64]; 5] {
        [
            &f[0][lo[0]..lo[0] + len + 1],
            &f[1][lo[1]..lo[1] + len],
            &f[1][hy..hy + len],
            &f[2][lo[2]..lo[2] + len],
            &f[2][hz..hz + len],
        ]
    };
    let mut lims = [
        &limit[c - 1..c + len + 1],
        &limit[c - om[0]..c - om[0] + len],
        &limit[c + op[0]..c + op[0] + len],
        &limit[c - om[1]..c - om[1] + len],
        &limit[c + op[1]..c + op[1] + len],
    ];
    let CellChunk { inflow, ghost, .. } = out;
    if sides.iter().any(Option::is_some) {
        // Ghost donors beyond the open sides: `[1, inflow density]` (the cells' densities
        // are still those of the start of the step).
        for ((gk, side), lk) in ghost.chunks_mut(n[0]).zip(sides).zip(&mut lims[1..]) {
            if let Some(kind) = side {
                let free = kind == BoundaryKind::FreeInflowOutflow;
                for (g, &rq) in gk[..len].iter_mut().zip(&out.rho[..]) {
                    *g = [1.0, if free { rq } else { 0.0 }];
                }
                *lk = &gk[..len];
            }
        }
        side_books(faces(inp.flux), lims, sides, volume, acc);
    }
    net_inflow(faces(inp.flux), lims, volume, inflow);
    let (mut first_bad, mut flushed) = if in_order {
        (acc.nonfinite, acc.flushed)
    } else {
        (None, 0.0)
    };
    let cells = CellChunk {
        inflow,
        ghost: &mut [],
        ..out
    };
    cell_states(inp, eos, faces(inp.vel), cells, c, &mut first_bad, &mut flushed);
    if in_order {
        acc.nonfinite = first_bad;
        acc.flushed = flushed;
    } else {
        if acc.nonfinite.is_none() {
            acc.nonfinite = first_bad;
        }
        acc.flushed += flushed;
    }
}

/// Side books of a row's inner cells ([`update_inner_cells`]): per cell, in the order
/// low y, high y, low z, high z, the limited mass through each open side (`f`, `l` as in
/// [`net_inflow`], with the ghosts in `l`), as [`update_cell`] books it.
#[inline]
fn side_books(f: [&[f64]; 5], l: [&[[f64; 2]]; 5], sides: [Option<BoundaryKind>; 4], volume: f64, acc: &mut UpdateAcc) {
    let b = l[1].len();
    for q in 0..b {
        let me = l[0][q + 1];
        for k in 0..4 {
            if sides[k].is_none() {
                continue;
            }
            let (fq, ghost) = (f[1 + k][q], l[1 + k][q]);
            if k % 2 == 0 {
                let m_lo = if fq > 0.0 { fq * ghost[1] } else { fq * me[1] };
                book_low(acc, m_lo, volume);
            } else {
                let m_hi = if fq < 0.0 { fq * ghost[1] } else { fq * me[1] };
                book_high(acc, m_hi, volume);
            }
        }
    }
}

/// Net limited inflow `[dv, dm]` into each of `b = dvm.len()` consecutive cells of a row: `dv = sum_a (Phi_lo,a - Phi_hi,a)` (volume, fraction of `h^3`) and
/// `dm = sum_a (Phi_lo,a rho_lo,a - Phi_hi,a rho_hi,a) h^3` (kg), each raw flux scaled by its
/// donor's `limit = [s, s rho_w]` (the cell's own for outflow, the neighbour's for inflow).
///
/// `f`: raw fluxes through the x faces (`b + 1`, cell q between faces q and q + 1), the low
/// and high y faces, the low and high z faces (`b` each). `l`: limits of the x window
/// (`b + 2`, cell q at q + 1) and of the low and high y and z neighbours (`b` each).
#[inline]
fn net_inflow(f: [&[f64]; 5], l: [&[[f64; 2]]; 5], volume: f64, dvm: &mut [[f64; 2]]) {
    let b = dvm.len();
    // The x windows as shifted slices of exactly `b` values (index q, not q + 1, whose
    // overflow the compiler would check).
    let (fx0, fx1, fy0, fy1, fz0, fz1) = (
        &f[0][..b],
        &f[0][1..b + 1],
        &f[1][..b],
        &f[2][..b],
        &f[3][..b],
        &f[4][..b],
    );
    let (lx0, lme, lx1) = (&l[0][..b], &l[0][1..b + 1], &l[0][2..b + 2]);
    let (ly0, ly1, lz0, lz1) = (&l[1][..b], &l[2][..b], &l[3][..b], &l[4][..b]);
    // Limited volume and mass fluxes through the low and high face of one axis: the
    // donor's scale and scaled density multiply the raw flux.
    #[inline(always)]
    fn axis_terms(f_lo: f64, f_hi: f64, l_lo: [f64; 2], l_hi: [f64; 2], l_me: [f64; 2]) -> (f64, f64) {
        let d_lo = if f_lo > 0.0 { l_lo } else { l_me };
        let d_hi = if f_hi < 0.0 { l_hi } else { l_me };
        (f_lo * d_lo[0] - f_hi * d_hi[0], f_lo * d_lo[1] - f_hi * d_hi[1])
    }
    for q in 0..b {
        let me = lme[q];
        let (dvx, dmx) = axis_terms(fx0[q], fx1[q], lx0[q], lx1[q], me);
        let (dvy, dmy) = axis_terms(fy0[q], fy1[q], ly0[q], ly1[q], me);
        let (dvz, dmz) = axis_terms(fz0[q], fz1[q], lz0[q], lz1[q], me);
        let mut dv = dvx;
        dv += dvy;
        dv += dvz;
        let mut dm = dmx * volume;
        dm += dmy * volume;
        dm += dmz * volume;
        dvm[q] = [dv, dm];
    }
}

/// New mass, volume fraction, EOS state and momentum pressure of consecutive cells of a row
/// from their net inflow `out.inflow` ([`net_inflow`]; its mass entries are overwritten by the new masses, before the flush) and the final face velocities `v` (same
/// layout as the fluxes there): `M' = M + dm`, `alpha' = alpha (1 + dt div u) + dv`,
/// round-off masses flushed, then [`classify`] and `pmom = max(0, p + alpha q)`, with
/// `q = -b1 rho_w c h div u` (Pa). `c_first`: the index of the first cell, for the error
/// report.
#[inline]
#[allow(clippy::too_many_arguments)]
fn cell_states(
    inp: &CellPassInput,
    eos: &Eos,
    v: [&[f64]; 5],
    out: CellChunk,
    c_first: usize,
    first_bad: &mut Option<usize>,
    flushed: &mut f64,
) {
    let b = out.mass.len();
    let dvm = &mut out.inflow[..b];
    let (vx0, vx1, vy0, vy1, vz0, vz1) = (
        &v[0][..b],
        &v[0][1..b + 1],
        &v[1][..b],
        &v[2][..b],
        &v[3][..b],
        &v[4][..b],
    );
    let (mass, frac, rho, pres, pmom, state) = (
        &mut out.mass[..b],
        &mut out.frac[..b],
        &mut out.rho[..b],
        &mut out.pres[..b],
        &mut out.pmom[..b],
        &mut out.state[..b],
    );
    let volume = inp.h * inp.h * inp.h;
    let (dt_over_h, q_coeff, h, mass_flush) = (inp.dt_over_h, inp.q_coeff, inp.h, inp.mass_flush);
    let mut fl = *flushed;
    // Sum of m - m: 0 while every new mass is finite, NaN from the first one that is not
    // (one test per row instead of one per cell); the masses before the flush are kept in
    // `dvm` to find that cell.
    let mut nan_sum = 0.0;
    for q in 0..b {
        let mut div = vx1[q] - vx0[q];
        div += vy1[q] - vy0[q];
        div += vz1[q] - vz0[q];
        let [dv, dm] = dvm[q];
        let mut m = mass[q] + dm;
        dvm[q][1] = m;
        #[allow(clippy::eq_op)]
        let zero_if_finite = m - m;
        nan_sum += zero_if_finite;
        let mut alpha = frac[q] * (1.0 + dt_over_h * div) + dv;
        if m < mass_flush {
            fl += m;
            m = 0.0;
            alpha = 0.0;
        }
        mass[q] = m;
        let (f, rw, p, st) = classify(eos, volume, m, alpha);
        frac[q] = f;
        rho[q] = rw;
        pres[q] = p;
        let qv = -q_coeff * rw * div / h;
        let pm = p + f * qv;
        pmom[q] = if st != VOID && pm > 0.0 { pm } else { 0.0 };
        state[q] = st;
    }
    *flushed = fl;
    if nan_sum != 0.0 && first_bad.is_none() {
        *first_bad = dvm.iter().position(|d| !d[1].is_finite()).map(|q| c_first + q);
    }
}

/// Density of water entering through side `side` of axis `a` into a cell of water density
/// `rho_inner` (kg/m^3): the inner cell's (zero-gradient ghost) for free inflow; nothing
/// enters otherwise.
#[inline]
fn inflow_density(inp: &CellPassInput, a: usize, side: usize, rho_inner: f64) -> f64 {
    match inp.bounds[a][side] {
        BoundaryKind::FreeInflowOutflow => rho_inner,
        _ => 0.0,
    }
}
