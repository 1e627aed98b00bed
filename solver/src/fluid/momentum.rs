//! The momentum pass: new face velocities from pressure, gravity, viscosity, advection and
//! coupling forces.
//!
//! For a face normal to axis `d` between cells `L` (low) and `R` (high), with the face mass
//! `m_f = (M_L + M_R) / 2` (kg) and the cell pressures `p = alpha p_w` (Pa, plus the
//! bulk-viscous term):
//!
//! `u' = u + dt [ (p_L - p_R) h^2 / m_f + g_d + nu lap(u) - (U . grad) u + F / max(m_f, m_floor) ]`
//!
//! * pressure: the force on the face control volume over its mass. A face between a water
//!   cell and a void one has `m_f = M_L / 2`, so the surface accelerates at
//!   `2 p_w / (rho_w h)` under the pressure drop across half a cell, and under gravity; the
//!   water of a mixed cell carries pressure as soon as it is compressed, so it is held up
//!   by the water under it instead of falling through;
//! * viscosity `nu = mu / rho0` (m^2/s) times the 7-point Laplacian of the same component
//!   (zero normal gradient at every side: free slip; at a no-slip wall the ghost is `-u`,
//!   [`no_slip_row`]);
//! * advection: first-order upwind `U_a du/dx_a`, with the other components averaged from the
//!   four nearest faces;
//! * the coupling force `F` (N) gathered by `add_point_force`. On a face holding less than
//!   `m_floor = force_min_fraction rho0 h^3` it accelerates `m_floor` instead; the impulse
//!   `F dt (1 - m_f / m_floor)` that this leaves out, and the whole impulse on faces the pass
//!   does not integrate (walls, impedance faces, dry faces), is counted as dropped.
//!
//! Faces the momentum equation does not integrate (class in [`super::state::class`]):
//! walls (velocity 0), non-reflecting sides next to a full cell (impedance
//! `u_n = (p - p_ref)/(rho c)`) and faces with no water (*dry*: extrapolated from wet
//! neighbours in the transport pass, so that the velocity a body samples just above the
//! surface and the upwind stencils of surface faces see the water's motion, not zero).

use super::boundary::BoundaryKind;
use super::state::{CellView, FULL, class, face_mass};

/// Step-wide constants of the momentum pass.
#[derive(Debug, Clone, Copy)]
pub struct MomentumParams {
    /// Cell size (m).
    pub h: f64,
    /// Time step (s).
    pub dt: f64,
    /// Kinematic viscosity `mu / rho0` (m^2/s).
    pub nu: f64,
    /// Gravity (m/s^2).
    pub gravity: [f64; 3],
    /// Floor mass for coupling forces (kg).
    pub m_floor: f64,
    /// Face mass at or below which a face is dry (kg).
    pub m_tiny: f64,
    /// EOS sound speed (m/s).
    pub c: f64,
}

/// Sums over one chunk of faces of one component.
#[derive(Debug, Clone, Copy, Default)]
pub struct MomentumAcc {
    /// Energy removed by the viscous term (J): `-sum m_f u nu lap(u) dt`.
    pub viscous: f64,
}

impl MomentumAcc {
    /// Add another chunk's sums.
    pub fn add(&mut self, o: &MomentumAcc) {
        self.viscous += o.viscous;
    }
}

/// Apply the gathered coupling forces (N) to the faces `touched` (indices into the face
/// array of one component; duplicates allowed), after the momentum pass: a face integrated
/// by the momentum equation accelerates at `F / max(m_f, m_floor)`; the impulse the cap
/// leaves out, and the whole impulse on walls, impedance and dry faces, is dropped.
/// Returns `(applied, dropped, work)`: impulses (N s) and the work `applied (u + u')/2` (J).
/// Runs serially in the order the forces were added, so the sums are deterministic.
pub fn apply_forces<const D: usize>(
    inp: &MomentumInput,
    touched: &[usize],
    fext: &mut [f64],
    vel_new: &mut [f64],
    cls: &[u8],
) -> (f64, f64, f64) {
    let n = inp.cells.n;
    let fd = face_dims::<D>(n);
    let dt = inp.prm.dt;
    let (mut applied_sum, mut dropped_sum, mut work) = (0.0, 0.0, 0.0);
    for &fi in touched {
        let force = fext[fi];
        if force == 0.0 {
            continue;
        }
        fext[fi] = 0.0;
        if cls[fi] != class::MOMENTUM {
            dropped_sum += force * dt;
            continue;
        }
        let i = fi % fd[0];
        let r = fi / fd[0];
        let mut c = [i as isize, (r % fd[1]) as isize, (r / fd[1]) as isize];
        let right = inp.cells.cell(c);
        c[D] -= 1;
        let left = inp.cells.cell(c);
        let m_f = face_mass(&left, &right);
        let m_eff = m_f.max(inp.prm.m_floor);
        let applied = force * dt * (m_f / m_eff);
        let u_old = inp.vel[D][fi];
        let u_new = vel_new[fi] + dt * force / m_eff;
        vel_new[fi] = u_new;
        applied_sum += applied;
        dropped_sum += force * dt - applied;
        work += applied * 0.5 * (u_old + u_new);
    }
    (applied_sum, dropped_sum, work)
}

/// Inputs of the momentum pass.
#[derive(Debug, Clone, Copy)]
pub struct MomentumInput<'a> {
    /// Cells with ghost rules; `pres` is the momentum pressure (with bulk viscosity).
    pub cells: CellView<'a>,
    /// EOS pressure, for the impedance condition (Pa).
    pub p_eos: &'a [f64],
    /// Reference pressure of the non-reflecting sides (Pa).
    pub p_ref: &'a [f64],
    /// Velocities at the start of the step (m/s).
    pub vel: [&'a [f64]; 3],
    /// Per row of cells, 1 if the row holds no water ([`super::state::Buffers::row_void`]).
    pub row_void: &'a [u8],
    /// Constants.
    pub prm: MomentumParams,
}

#[inline]
fn face_dims<const D: usize>(n: [usize; 3]) -> [usize; 3] {
    let mut d = n;
    d[D] += 1;
    d
}

/// Run the momentum pass on the faces normal to axis `D` in rows `first_row..` of the face
/// array (a row is a line of faces along x), writing `out`, `cls`, clearing `fext`.
///
/// Faces whose stencil lies inside the box take `interior_row` (fixed strides, no ghost
/// rules); the others, near the sides, take `face_update`. Both do the same arithmetic in
/// the same order, so the result does not depend on which path a face takes.
pub fn momentum_chunk<const D: usize>(
    inp: &MomentumInput,
    first_row: usize,
    out: &mut [f64],
    cls: &mut [u8],
    row_wet: &mut [u8],
    acc: &mut MomentumAcc,
) {
    let n = inp.cells.n;
    let fd = face_dims::<D>(n);
    let rows = out.len() / fd[0];
    for r in 0..rows {
        momentum_row::<D>(
            inp,
            first_row + r,
            &mut out[r * fd[0]..(r + 1) * fd[0]],
            &mut cls[r * fd[0]..(r + 1) * fd[0]],
            acc,
        );
        row_wet[r] = cls[r * fd[0]..(r + 1) * fd[0]].contains(&class::MOMENTUM) as u8;
    }
}

/// The momentum pass on face row `row` (`out`, `cls`: that row's slices).
#[inline]
fn momentum_row<const D: usize>(
    inp: &MomentumInput,
    row: usize,
    out: &mut [f64],
    cls: &mut [u8],
    acc: &mut MomentumAcc,
) {
    let fd = face_dims::<D>(inp.cells.n);
    let j = row % fd[1];
    let k = row / fd[1];
    let (i0, i1) = fast_range::<D>(inp.cells.n, j, k);
    if between_void_rows::<D>(inp, j, k) {
        // Both cells of every face of the row (ghosts mirror a void cell or are void) hold no
        // water: m_f = 0 <= m_tiny, so each face is dry and keeps its velocity, and no viscous
        // work is done; walls and symmetry planes stay fixed at 0 (what `face_update` and
        // `interior_row` give, without their arithmetic).
        let fi = fd[0] * (j + fd[1] * k);
        out.copy_from_slice(&inp.vel[D][fi..fi + fd[0]]);
        cls.fill(class::DRY);
        let n = inp.cells.n;
        let c = [0, j, k];
        for (s, at) in [(0, 0), (1, n[D])] {
            if inp.cells.bounds[D][s].is_closed() {
                if D == 0 {
                    out[at] = 0.0;
                    cls[at] = class::FIXED;
                } else if c[D] == at {
                    out.fill(0.0);
                    cls.fill(class::FIXED);
                }
            }
        }
        return;
    }
    if D != 0 && i1 > i0 {
        // y and z faces inside the box along their normal: the two end faces of the row
        // differ from the others only by their missing x-neighbour, which `face_update`
        // takes equal to the face itself; `interior_row` does the same with that window.
        let v = inp.vel[D];
        let fi = fd[0] * (j + fd[1] * k);
        let e = fd[0] - 1;
        let ends = [
            (0, [v[fi], v[fi], v[fi + 1]]),
            (e, [v[fi + e - 1], v[fi + e], v[fi + e]]),
        ];
        for (i, w) in ends {
            interior_row::<D>(inp, [i, j, k], &mut out[i..i + 1], &mut cls[i..i + 1], 1, Some(w), acc);
        }
    } else {
        for i in (0..i0).chain(i1.max(i0)..fd[0]) {
            let (u_new, c) = face_update::<D>(inp, [i, j, k], acc);
            out[i] = u_new;
            cls[i] = c;
        }
    }
    if i1 > i0 {
        interior_row::<D>(inp, [i0, j, k], &mut out[i0..i1], &mut cls[i0..i1], i1 - i0, None, acc);
    }
    if inp
        .cells
        .bounds
        .iter()
        .flatten()
        .any(|&b| b == BoundaryKind::NoSlipWall)
    {
        no_slip_row::<D>(inp, j, k, out, cls, acc);
    }
}

/// Wall friction of the no-slip sides on face row `(j, k)` (normal to `D`): the viscous
/// term of a face next to a [`BoundaryKind::NoSlipWall`] parallel to it sees the ghost `-u`
/// beyond the wall instead of `u` (zero gradient), so its Laplacian gains `-2 u`. Added
/// after the slip update: `u' += -2 nu dt u / h^2` per such wall, i.e. the wall shear
/// `tau_w = 2 mu u / h` on the face's control volume, with its dissipation
/// `2 nu m_f u^2 dt / h^2` in the viscous books.
#[cold]
fn no_slip_row<const D: usize>(
    inp: &MomentumInput,
    j: usize,
    k: usize,
    out: &mut [f64],
    cls: &[u8],
    acc: &mut MomentumAcc,
) {
    let n = inp.cells.n;
    let fd = face_dims::<D>(n);
    let prm = &inp.prm;
    let k_wall = -2.0 * prm.nu / (prm.h * prm.h);
    let fi0 = fd[0] * (j + fd[1] * k);
    let mut wall = |i: usize, walls: f64| {
        if cls[i] != class::MOMENTUM || walls == 0.0 {
            return;
        }
        let u = inp.vel[D][fi0 + i];
        let mut c = [i as isize, j as isize, k as isize];
        let r = inp.cells.cell(c);
        c[D] -= 1;
        let l = inp.cells.cell(c);
        let a = walls * k_wall * u;
        out[i] += prm.dt * a;
        acc.viscous -= face_mass(&l, &r) * u * a * prm.dt;
    };
    let bounds = inp.cells.bounds;
    let ns = |a: usize, s: usize| (bounds[a][s] == BoundaryKind::NoSlipWall) as u8 as f64;
    // Walls along y and z touch whole rows; walls along x the two end faces.
    let mut row_walls = 0.0;
    for (a, c, top) in [(1, j, fd[1]), (2, k, fd[2])] {
        if a != D {
            row_walls += if c == 0 { ns(a, 0) } else { 0.0 } + if c + 1 == top { ns(a, 1) } else { 0.0 };
        }
    }
    for i in 0..fd[0] {
        let mut walls = row_walls;
        if D != 0 {
            walls += if i == 0 { ns(0, 0) } else { 0.0 } + if i + 1 == fd[0] { ns(0, 1) } else { 0.0 };
        }
        wall(i, walls);
    }
}

/// True when the cell rows on both sides of face row `(j, k)` (normal to `D`) hold no water;
/// beyond a side of the box the ghost is void or mirrors the row inside, so only the rows
/// inside count.
#[inline]
fn between_void_rows<const D: usize>(inp: &MomentumInput, j: usize, k: usize) -> bool {
    let n = inp.cells.n;
    let rv = inp.row_void;
    let r = j + n[1] * k;
    match D {
        0 => rv[r] != 0,
        1 => (j == 0 || rv[r - 1] != 0) && (j == n[1] || rv[r] != 0),
        _ => (k == 0 || rv[r - n[1]] != 0) && (k == n[2] || rv[r] != 0),
    }
}

/// Range `[i0, i1)` of faces in face row `(j, k)` that lie inside the box along `D` (both
/// their cells are real) and whose x-neighbours exist. Neighbours along y and z beyond the
/// box are taken equal to the face itself (zero normal gradient), as in the general path.
#[inline]
pub fn fast_range<const D: usize>(n: [usize; 3], j: usize, k: usize) -> (usize, usize) {
    let interior_d = match D {
        0 => true,
        1 => j >= 1 && j < n[1],
        _ => k >= 1 && k < n[2],
    };
    if !interior_d {
        return (0, 0);
    }
    if D == 0 {
        (1, n[0])
    } else if n[0] >= 3 {
        (1, n[0] - 1)
    } else {
        (0, 0)
    }
}

/// True when the same-component neighbours of the faces of row `(j, k)` along y and z all
/// exist.
#[inline]
pub fn row_has_all_neighbours<const D: usize>(n: [usize; 3], j: usize, k: usize) -> bool {
    let fd = face_dims::<D>(n);
    j >= 1 && j + 1 < fd[1] && k >= 1 && k + 1 < fd[2]
}

/// Momentum update of `len` consecutive interior faces starting at face `c`. `x_window`:
/// for a single face (`len = 1`) at an end of its row, its x-neighbours and itself
/// (`[u_-, u, u_+]`, a missing neighbour equal to the face), instead of the array's.
#[inline]
fn interior_row<'a, const D: usize>(
    inp: &MomentumInput<'a>,
    c: [usize; 3],
    out: &mut [f64],
    cls: &mut [u8],
    len: usize,
    x_window: Option<[f64; 3]>,
    acc: &mut MomentumAcc,
) {
    let cells = &inp.cells;
    let prm = &inp.prm;
    let n = cells.n;
    let fd = face_dims::<D>(n);
    let fs = [1, fd[0], fd[0] * fd[1]];
    let cs = [1, n[0], n[0] * n[1]];
    let fi = c[0] + fs[1] * c[1] + fs[2] * c[2];
    let ci = c[0] + cs[1] * c[1] + cs[2] * c[2];
    let v = inp.vel[D];
    // Neighbours along x share one window (offsets -1, 0, +1 are constants, so the loop
    // addresses them from one base register); along y and z, zero offset (the face
    // itself) beyond the box.
    let ux: &[f64] = match &x_window {
        Some(w) => w,
        None => &v[fi - 1..fi + len + 1],
    };
    let om = [if c[1] > 0 { fs[1] } else { 0 }, if c[2] > 0 { fs[2] } else { 0 }];
    let op = [
        if c[1] + 1 < fd[1] { fs[1] } else { 0 },
        if c[2] + 1 < fd[2] { fs[2] } else { 0 },
    ];
    let um1 = &v[fi - om[0]..fi - om[0] + len];
    let um2 = &v[fi - om[1]..fi - om[1] + len];
    let up1 = &v[fi + op[0]..fi + op[0] + len];
    let up2 = &v[fi + op[1]..fi + op[1] + len];
    // Cells L and R: for x-faces one window (R = L + 1).
    let mlw = &cells.mass[ci - cs[D]..ci - cs[D] + len + 1];
    let plw = &cells.pres[ci - cs[D]..ci - cs[D] + len + 1];
    let mr = &cells.mass[ci..ci + len];
    let pr = &cells.pres[ci..ci + len];
    // The other two components at the four nearest faces: cell L's low and high face (t0,
    // t1), cell R's low and high face (t2, t3). Where two of them are x-neighbours (x-faces,
    // or the x-component) they share a window.
    let b1 = (D + 1) % 3;
    let b2 = (D + 2) % 3;
    let trans = |b: usize| {
        let mut fdb = n;
        fdb[b] += 1;
        let fsb = [1, fdb[0], fdb[0] * fdb[1]];
        let ib = c[0] + fsb[1] * c[1] + fsb[2] * c[2];
        let vb = inp.vel[b];
        let il = ib - fsb[D];
        if D == 0 {
            // (t0, t2) and (t1, t3) are x-neighbours.
            let w0 = &vb[il..il + len + 1];
            let w1 = &vb[il + fsb[b]..il + fsb[b] + len + 1];
            [w0, w1, w0, w1]
        } else if b == 0 {
            // (t0, t1) and (t2, t3) are x-neighbours.
            let w0 = &vb[il..il + len + 1];
            let w1 = &vb[ib..ib + len + 1];
            [w0, w1, w0, w1]
        } else {
            [
                &vb[il..il + len],
                &vb[il + fsb[b]..il + fsb[b] + len],
                &vb[ib..ib + len],
                &vb[ib + fsb[b]..ib + fsb[b] + len],
            ]
        }
    };
    let t1 = trans(b1);
    let t2 = trans(b2);
    let dt = prm.dt;
    let inv_h = 1.0 / prm.h;
    let h2 = prm.h * prm.h;
    let g = prm.gravity[D];
    let visc_k = prm.nu * inv_h * inv_h;
    // Every array re-sliced to exactly `len` values, the windows as shifted slices of one
    // another (index q, not q + 1 or q + 2, whose overflow the compiler would check), so the
    // loop runs without bounds checks and the shifted slices share one base register.
    let (u_m, u_c, u_p) = (&ux[..len], &ux[1..len + 1], &ux[2..len + 2]);
    let (ml, pl) = (&mlw[..len], &plw[..len]);
    let (mr, pr) = if D == 0 {
        (&mlw[1..len + 1], &plw[1..len + 1])
    } else {
        (&mr[..len], &pr[..len])
    };
    let (um1, um2, up1, up2) = (&um1[..len], &um2[..len], &up1[..len], &up2[..len]);
    // The four transverse values (t0, t1, t2, t3) of each face, as four slices.
    let cut = |t: [&'a [f64]; 4], b: usize| -> [&'a [f64]; 4] {
        if D == 0 {
            [&t[0][..len], &t[1][..len], &t[0][1..len + 1], &t[1][1..len + 1]]
        } else if b == 0 {
            [&t[0][..len], &t[0][1..len + 1], &t[1][..len], &t[1][1..len + 1]]
        } else {
            [&t[0][..len], &t[1][..len], &t[2][..len], &t[3][..len]]
        }
    };
    let t1 = cut(t1, b1);
    let t2 = cut(t2, b2);
    let out = &mut out[..len];
    let cls = &mut cls[..len];
    let m_tiny = prm.m_tiny;
    let mut visc_sum = 0.0;
    for q in 0..len {
        let u = u_c[q];
        let m_f = 0.5 * (ml[q] + mr[q]);
        let dry = m_f <= m_tiny;
        let ub1 = 0.25 * (t1[0][q] + t1[1][q] + t1[2][q] + t1[3][q]);
        let ub2 = 0.25 * (t2[0][q] + t2[1][q] + t2[2][q] + t2[3][q]);
        let (big0, big1, big2) = match D {
            0 => (u, ub1, ub2),
            1 => (ub2, u, ub1),
            _ => (ub1, ub2, u),
        };
        let (m0, p0, m1, p1, m2, p2) = (u_m[q], u_p[q], um1[q], up1[q], um2[q], up2[q]);
        let mut lap = p0 + m0 - 2.0 * u;
        lap += p1 + m1 - 2.0 * u;
        lap += p2 + m2 - 2.0 * u;
        let g0 = if big0 > 0.0 { u - m0 } else { p0 - u };
        let g1 = if big1 > 0.0 { u - m1 } else { p1 - u };
        let g2 = if big2 > 0.0 { u - m2 } else { p2 - u };
        let mut adv = big0 * g0;
        adv += big1 * g1;
        adv += big2 * g2;
        let a_visc = visc_k * lap;
        // max(m_f, m_tiny) without the NaN handling of f64::max (same value: a NaN m_f gives
        // m_tiny either way).
        let m_div = if m_f > m_tiny { m_f } else { m_tiny };
        let a_press = (pl[q] - pr[q]) * h2 / m_div;
        let a_tot = a_press + g + a_visc - adv * inv_h;
        let u_new = u + dt * a_tot;
        let e_visc = m_f * u * a_visc * dt;
        visc_sum -= if dry { 0.0 } else { e_visc };
        out[q] = if dry { u } else { u_new };
        cls[q] = if dry { class::DRY } else { class::MOMENTUM };
    }
    acc.viscous += visc_sum;
}

/// New velocity and class of one face.
#[inline]
fn face_update<const D: usize>(inp: &MomentumInput, c: [usize; 3], acc: &mut MomentumAcc) -> (f64, u8) {
    let cells = &inp.cells;
    let prm = &inp.prm;
    let n = cells.n;
    let fd = face_dims::<D>(n);
    let fs = [1, fd[0], fd[0] * fd[1]];
    let fi = c[0] + fs[1] * c[1] + fs[2] * c[2];
    let u = inp.vel[D][fi];
    let dt = prm.dt;

    // Boundary faces with a prescribed velocity.
    let side = if c[D] == 0 {
        Some(0)
    } else if c[D] == n[D] {
        Some(1)
    } else {
        None
    };
    if let Some(s) = side {
        let kind = cells.bounds[D][s];
        if kind.is_closed() {
            return (0.0, class::FIXED);
        }
        if kind.is_non_reflecting() {
            let mut inner = c;
            if s == 1 {
                inner[D] -= 1;
            }
            let ii = cells.idx(inner);
            if cells.state[ii] == FULL {
                let un = (inp.p_eos[ii] - inp.p_ref[ii]) / (cells.rho[ii] * prm.c);
                let un = if kind == BoundaryKind::NoInflowOutflow {
                    un.max(0.0)
                } else {
                    un
                };
                let sign = if s == 0 { -1.0 } else { 1.0 };
                return (sign * un, class::FIXED);
            }
        }
    }

    let mut ci = [c[0] as isize, c[1] as isize, c[2] as isize];
    let r = cells.cell(ci);
    ci[D] -= 1;
    let l = cells.cell(ci);
    let m_f = face_mass(&l, &r);
    if m_f <= prm.m_tiny {
        return (u, class::DRY);
    }

    // Same-component neighbours (zero gradient beyond the array).
    let mut minus = [u; 3];
    let mut plus = [u; 3];
    for a in 0..3 {
        if c[a] > 0 {
            minus[a] = inp.vel[D][fi - fs[a]];
        }
        if c[a] + 1 < fd[a] {
            plus[a] = inp.vel[D][fi + fs[a]];
        }
    }
    // Transported velocity: this component, and the others averaged from the 4 nearest faces.
    let mut big_u = [0.0; 3];
    big_u[D] = u;
    let mut cl = c;
    let mut cr = c;
    cl[D] = c[D].saturating_sub(1).min(n[D] - 1);
    cr[D] = c[D].min(n[D] - 1);
    for b in 0..3 {
        if b == D {
            continue;
        }
        let mut fdb = n;
        fdb[b] += 1;
        let fsb = [1, fdb[0], fdb[0] * fdb[1]];
        let il = cl[0] + fsb[1] * cl[1] + fsb[2] * cl[2];
        let ir = cr[0] + fsb[1] * cr[1] + fsb[2] * cr[2];
        let vb = inp.vel[b];
        big_u[b] = 0.25 * (vb[il] + vb[il + fsb[b]] + vb[ir] + vb[ir + fsb[b]]);
    }
    let inv_h = 1.0 / prm.h;
    let grad = |a: usize| {
        if big_u[a] > 0.0 { u - minus[a] } else { plus[a] - u }
    };
    let mut lap = plus[0] + minus[0] - 2.0 * u;
    lap += plus[1] + minus[1] - 2.0 * u;
    lap += plus[2] + minus[2] - 2.0 * u;
    let mut adv = big_u[0] * grad(0);
    adv += big_u[1] * grad(1);
    adv += big_u[2] * grad(2);
    let a_visc = prm.nu * inv_h * inv_h * lap;
    let a_press = (l.p - r.p) * (prm.h * prm.h) / m_f.max(prm.m_tiny);
    let a_tot = a_press + prm.gravity[D] + a_visc - adv * inv_h;
    let mut u_new = u + dt * a_tot;
    // At a no-inflow side the outward velocity stays >= 0.
    match side {
        Some(0) if cells.bounds[D][0] == BoundaryKind::NoInflowOutflow => u_new = u_new.min(0.0),
        Some(1) if cells.bounds[D][1] == BoundaryKind::NoInflowOutflow => u_new = u_new.max(0.0),
        _ => {}
    }
    let e_visc = m_f * u * a_visc * dt;
    acc.viscous -= e_visc;
    (u_new, class::MOMENTUM)
}
