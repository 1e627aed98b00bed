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
            let mut finite = true;
            for q in 0..len {
                let u = if cl_row[q] == class::DRY {
                    if !near_wet {
                        0.0
                    } else if all_nb {
                        dry_velocity_interior(vt, cl, fi + q, fs)
                    } else {
                        dry_velocity(vt, cl, fi + q, [i0 + q, j, k], fd, fs)
                    }
                } else {
                    vt_row[q]
                };
                finite &= u.is_finite();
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
                f_out[q] = if u == 0.0 || !u.is_finite() {
                    if u.is_finite() { 0.0 } else { u }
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
            if !finite && acc.nonfinite.is_none() {
                acc.nonfinite = (0..len).find(|&q| !v_out[q].is_finite()).map(|q| fi + q);
            }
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
        for i in 0..n[0] {
            let mut out_sum = 0.0;
            for a in 0..3 {
                let lo = rf[a].0 + i;
                let hi = lo + rf[a].1;
                let (o_hi, o_lo) = (inp.flux[a][hi], -inp.flux[a][lo]);
                out_sum += if o_hi > 0.0 { o_hi } else { 0.0 } + if o_lo > 0.0 { o_lo } else { 0.0 };
            }
            let f = frac[row * n[0] + i];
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
    let CellChunk {
        mass,
        frac,
        rho,
        pres,
        pmom,
        state,
    } = out;
    let volume = inp.h * inp.h * inp.h;
    let n = inp.n;
    let rows = mass.len() / n[0];
    let cs = [1, n[0], n[0] * n[1]];
    for r in 0..rows {
        let row = first_row + r;
        let c1 = row % n[1];
        let c2 = row / n[1];
        let rf = inp.row_faces(c1, c2);
        // Rows touching a closed side can take the fast path too: nothing crosses those
        // faces, so the missing neighbour is never used (the cell itself stands in).
        let closed = |a: usize, s: usize| inp.bounds[a][s].is_closed();
        let interior_row = (c1 >= 1 || closed(1, 0))
            && (c1 + 1 < n[1] || closed(1, 1))
            && (c2 >= 1 || closed(2, 0))
            && (c2 + 1 < n[2] || closed(2, 1))
            && n[0] >= 3;
        let rv = inp.row_void;
        // Beyond a side nothing flows in: walls and symmetry planes pass nothing, open and
        // no-inflow sides no mass, free inflow the fraction of the (void) inner cell.
        let void_around = n[0] >= 3
            && rv[row] != 0
            && (c1 == 0 || rv[row - 1] != 0)
            && (c1 + 1 == n[1] || rv[row + 1] != 0)
            && (c2 == 0 || rv[row - n[1]] != 0)
            && (c2 + 1 == n[2] || rv[row + n[1]] != 0);
        if void_around {
            // The cells 1..nx-1 and all their neighbours hold no water: every mass flux of
            // these cells is 0, so M stays 0 and the flush leaves the void state (what the
            // arithmetic below gives, without it; the side books gain only zeros).
            let (f, rw, p, st) = classify(eos, volume, 0.0, 0.0);
            let span = r * n[0] + 1..r * n[0] + n[0] - 1;
            mass[span.clone()].fill(0.0);
            frac[span.clone()].fill(f);
            rho[span.clone()].fill(rw);
            pres[span.clone()].fill(p);
            pmom[span.clone()].fill(0.0);
            state[span].fill(st);
        } else if interior_row {
            update_interior_row(
                inp,
                eos,
                limit,
                row,
                rf,
                CellChunk {
                    mass: &mut mass[r * n[0] + 1..r * n[0] + n[0] - 1],
                    frac: &mut frac[r * n[0] + 1..r * n[0] + n[0] - 1],
                    rho: &mut rho[r * n[0] + 1..r * n[0] + n[0] - 1],
                    pres: &mut pres[r * n[0] + 1..r * n[0] + n[0] - 1],
                    pmom: &mut pmom[r * n[0] + 1..r * n[0] + n[0] - 1],
                    state: &mut state[r * n[0] + 1..r * n[0] + n[0] - 1],
                },
                acc,
            );
        }
        // Interior and void rows: only the two end cells are left (n[0] >= 3 there).
        let stride = if interior_row || void_around { n[0] - 1 } else { 1 };
        for i in (0..n[0]).step_by(stride) {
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
                    if m_lo > 0.0 {
                        acc.mass_in += m_lo * volume;
                    } else {
                        acc.mass_out -= m_lo * volume;
                    }
                }
                if at_hi {
                    if m_hi > 0.0 {
                        acc.mass_out += m_hi * volume;
                    } else {
                        acc.mass_in -= m_hi * volume;
                    }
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
    }
}

/// Cells per block of [`update_interior_row`]: its two loops meet in a stack buffer of this
/// many `[dv, dm]` pairs.
const UPDATE_BLOCK: usize = 64;

/// [`update_chunk`] for the cells `1..nx-1` of a row none of whose cells touches a side:
/// every face has a real donor, so no ghost rules and no boundary books.
///
/// Blocks of [`UPDATE_BLOCK`] cells go through two loops: [`net_inflow`] (fluxes and limits)
/// and [`cell_states`] (velocities, old and new cell fields). One loop over all 30 arrays
/// keeps more addresses than there are registers and reloads them from the stack (about 37
/// of its 202 instructions per cell); split, each loop's addresses stay in registers. The
/// arithmetic, and so the result, is the same.
#[inline]
fn update_interior_row<'a>(
    inp: &CellPassInput<'a>,
    eos: &Eos,
    limit: &[[f64; 2]],
    row: usize,
    rf: [(usize, usize); 3],
    out: CellChunk,
    acc: &mut UpdateAcc,
) {
    let CellChunk {
        mass,
        frac,
        rho,
        pres,
        pmom,
        state,
    } = out;
    let n = inp.n;
    let len = mass.len();
    let volume = inp.h * inp.h * inp.h;
    let cs = [1, n[0], n[0] * n[1]];
    let c0 = row * n[0] + 1;
    let (c1, c2) = (row % n[1], row / n[1]);
    // Neighbour offsets along y and z; zero beyond a (closed) side.
    let om = [if c1 > 0 { cs[1] } else { 0 }, if c2 > 0 { cs[2] } else { 0 }];
    let op = [
        if c1 + 1 < n[1] { cs[1] } else { 0 },
        if c2 + 1 < n[2] { cs[2] } else { 0 },
    ];
    let (fl, vl) = (inp.flux, inp.vel);
    let mut first_bad = None;
    let mut flushed = 0.0;
    let mut s = 0;
    while s < len {
        let b = (len - s).min(UPDATE_BLOCK);
        // First cell of the block, and the low face of that cell along each axis; the high
        // face is `rf[a].1` further (x: the next one, so the x arrays are one window each).
        let c = c0 + s;
        let lo = [rf[0].0 + 1 + s, rf[1].0 + 1 + s, rf[2].0 + 1 + s];
        let (hy, hz) = (lo[1] + rf[1].1, lo[2] + rf[2].1);
        let faces = |f: [&'a [f64]; 3]| -> [&'a [f64]; 5] {
            [
                &f[0][lo[0]..lo[0] + b + 1],
                &f[1][lo[1]..lo[1] + b],
                &f[1][hy..hy + b],
                &f[2][lo[2]..lo[2] + b],
                &f[2][hz..hz + b],
            ]
        };
        let mut dvm = [[0.0; 2]; UPDATE_BLOCK];
        let dvm = &mut dvm[..b];
        let lims = [
            &limit[c - 1..c + b + 1],
            &limit[c - om[0]..c - om[0] + b],
            &limit[c + op[0]..c + op[0] + b],
            &limit[c - om[1]..c - om[1] + b],
            &limit[c + op[1]..c + op[1] + b],
        ];
        net_inflow(faces(fl), lims, volume, dvm);
        let cells = CellChunk {
            mass: &mut mass[s..s + b],
            frac: &mut frac[s..s + b],
            rho: &mut rho[s..s + b],
            pres: &mut pres[s..s + b],
            pmom: &mut pmom[s..s + b],
            state: &mut state[s..s + b],
        };
        cell_states(inp, eos, dvm, faces(vl), cells, c, &mut first_bad, &mut flushed);
        s += b;
    }
    if acc.nonfinite.is_none() {
        acc.nonfinite = first_bad;
    }
    acc.flushed += flushed;
}

/// Net limited inflow `[dv, dm]` into each cell of a block of `b = dvm.len()` consecutive
/// interior cells: `dv = sum_a (Phi_lo,a - Phi_hi,a)` (volume, fraction of `h^3`) and
/// `dm = sum_a (Phi_lo,a rho_lo,a - Phi_hi,a rho_hi,a) h^3` (kg), each raw flux scaled by its
/// donor's `limit = [s, s rho_w]` (the cell's own for outflow, the neighbour's for inflow).
///
/// `f`: raw fluxes through the x faces (`b + 1`, cell q between faces q and q + 1), the low
/// and high y faces, the low and high z faces (`b` each). `l`: limits of the x window
/// (`b + 2`, cell q at q + 1) and of the low and high y and z neighbours (`b` each).
#[inline]
fn net_inflow(f: [&[f64]; 5], l: [&[[f64; 2]]; 5], volume: f64, dvm: &mut [[f64; 2]]) {
    let b = dvm.len();
    let (fx, fy0, fy1, fz0, fz1) = (&f[0][..b + 1], &f[1][..b], &f[2][..b], &f[3][..b], &f[4][..b]);
    let (lx, ly0, ly1, lz0, lz1) = (&l[0][..b + 2], &l[1][..b], &l[2][..b], &l[3][..b], &l[4][..b]);
    // Limited volume and mass fluxes through the low and high face of one axis: the
    // donor's scale and scaled density multiply the raw flux.
    #[inline(always)]
    fn axis_terms(f_lo: f64, f_hi: f64, l_lo: [f64; 2], l_hi: [f64; 2], l_me: [f64; 2]) -> (f64, f64) {
        let d_lo = if f_lo > 0.0 { l_lo } else { l_me };
        let d_hi = if f_hi < 0.0 { l_hi } else { l_me };
        (f_lo * d_lo[0] - f_hi * d_hi[0], f_lo * d_lo[1] - f_hi * d_hi[1])
    }
    for q in 0..b {
        let me = lx[q + 1];
        let (dvx, dmx) = axis_terms(fx[q], fx[q + 1], lx[q], lx[q + 2], me);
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

/// New mass, volume fraction, EOS state and momentum pressure of a block of interior cells
/// from their net inflow `dvm` ([`net_inflow`]) and the final face velocities `v` (same
/// layout as the fluxes there): `M' = M + dm`, `alpha' = alpha (1 + dt div u) + dv`,
/// round-off masses flushed, then [`classify`] and `pmom = max(0, p + alpha q)`, with
/// `q = -b1 rho_w c h div u` (Pa). `c_first`: the index of the block's first cell, for the
/// error report.
#[inline]
#[allow(clippy::too_many_arguments)]
fn cell_states(
    inp: &CellPassInput,
    eos: &Eos,
    dvm: &[[f64; 2]],
    v: [&[f64]; 5],
    out: CellChunk,
    c_first: usize,
    first_bad: &mut Option<usize>,
    flushed: &mut f64,
) {
    let b = dvm.len();
    let (vx, vy0, vy1, vz0, vz1) = (&v[0][..b + 1], &v[1][..b], &v[2][..b], &v[3][..b], &v[4][..b]);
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
    for q in 0..b {
        let mut div = vx[q + 1] - vx[q];
        div += vy1[q] - vy0[q];
        div += vz1[q] - vz0[q];
        let [dv, dm] = dvm[q];
        let mut m = mass[q] + dm;
        if !m.is_finite() && first_bad.is_none() {
            *first_bad = Some(c_first + q);
        }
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
