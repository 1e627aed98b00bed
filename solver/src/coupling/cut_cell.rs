//! The cut-cell coupling: the water keeps out of the sphere's volume, and the sphere feels
//! the pressure the water cannot put on the space it occupies (Abaqus' enhanced immersed
//! boundary does the same in its CEL; DESIGN.md section 4, "Coupling").
//!
//! Each step:
//!
//! 1. *Geometry* ([`clip_surface`]). The sphere's outer surface, each quad split into four
//!    triangles about its centroid, is clipped against every grid cell its bounding box
//!    meets (Sutherland-Hodgman against the six planes of the cell, in 3-D). Each piece
//!    has an area vector `S = integral n dA` (exact: the pieces are planar) and a centroid
//!    `x_c`. Per cell, by the divergence theorem along y, the solid volume is
//!    `V_s = sum_pieces S_y (y_c - y_j) + h sum_(pieces above the cell in its column) S_y`
//!    (`y_j` the cell's bottom), and the solid share of an `a`-face at `x_a = X` is
//!    `sum_(pieces beyond X in its line of cells) S_a / h^2` (a ray from a point of the face
//!    towards +a leaves the body once more than it enters exactly when the point is inside).
//!    So `theta = 1 - V_s / h^3`, `a_f = 1 - solid share`, and per cell
//!    `sum_f (1 - a_f) h^2 n_f + S_cell = 0` to round-off (the books close). Everything is
//!    continuous in the node positions. The half model's symmetry disc (z = 0) has
//!    `S_x = S_y = 0` and lies below every z-face: it needs no pieces.
//! 2. *Force.* The water of each cell pushes on the surface pieces in it with its pressure
//!    at the piece's depth, `-(p_c + rho_c g . (x_piece - x_c)) S` per piece (cut off at 0);
//!    the water's next step takes `sum -p_c S` from its own momentum through the obstructed
//!    faces ([`crate::fluid::cut`], item 1), so the impulses are equal and opposite but for
//!    the hydrostatic rise across the cells, `sum rho_c g . (x_piece - x_c) S`: the weight of
//!    water the cell-centred pressure misplaces by up to half a cell, without which a
//!    floating body sits about `h / 4` off its waterline. Each piece's force goes to the
//!    four nodes of its quad with the barycentric weights of the piece's centroid in its
//!    triangle (the quad centroid's weight shared equally).
//! 3. *Water*: [`crate::fluid::Fluid::step_cut`] from the fractions at `x^n` to those at
//!    `x^(n+1)`, after the sphere's step.
//!
//! Energy: the sphere's ledger books the work of these forces; the water's books its own
//! energies, so the coupled balance is `(sphere energy - initial) + (water energy change +
//! viscous dissipation) = 0` up to the bulk-viscous damping and what the open sides radiate.

use crate::fem::LagrangianBody;
use crate::fluid::{Fluid, Grid, SolidFractions, SolidMotion};

/// Cells of margin around the surface's bounding box in the fractions' box.
const BOX_MARGIN: usize = 2;

/// A piece of the surface inside one cell.
#[derive(Debug, Clone, Copy, Default)]
struct Piece {
    /// Box-local cell.
    cell: u32,
    /// The four nodes of its surface quad.
    nodes: [u32; 4],
    /// Area vector `integral n dA` (m^2), outward from the body.
    normal_area: [f64; 3],
    /// Weights of the quad's four nodes.
    weights: [f64; 4],
    /// Centroid less the cell's centre (m).
    offset: [f64; 3],
}

/// One geometry: the fractions and the pieces (sorted by cell, `start` per cell).
#[derive(Debug, Clone, Default)]
struct Geometry {
    fractions: SolidFractions,
    pieces: Vec<Piece>,
    sorted: Vec<Piece>,
    start: Vec<u32>,
    /// Per box cell: sum S_y (y_c - y_bottom) (m^3), scratch.
    moment: Vec<f64>,
    /// Per box cell: sum of `integral (y - y_bottom)^2 / 2 n_y dA` over its pieces (m^4),
    /// scratch.
    second: Vec<f64>,
    /// Next free slot per cell while sorting, scratch.
    fill: Vec<u32>,
}

/// The books of the cut-cell coupling (the simulated part).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CutCellLedger {
    /// Force on the sphere this step (N).
    pub force_on_solid: [f64; 3],
    /// Impulse on the sphere so far (N s).
    pub impulse_on_solid: [f64; 3],
    /// Cells whose water pushes on the sphere now.
    pub pressing_faces: usize,
    /// Solid volume the water sees (m^3): `sum (1 - theta) h^3`.
    pub solid_volume: f64,
}

/// The cut-cell coupling of one body with the water.
#[derive(Debug, Clone)]
pub struct CutCellCoupling {
    now: Geometry,
    next: Geometry,
    ledger: CutCellLedger,
    last_force: [f64; 3],
}

impl CutCellCoupling {
    /// The coupling of `body` with `fluid`, its geometry taken now; the water in the body's
    /// volume is removed ([`Fluid::carve`]).
    pub fn new(body: &dyn LagrangianBody, fluid: &mut Fluid) -> Self {
        let mut now = Geometry::default();
        clip_surface(body, fluid.grid(), &mut now);
        fluid.carve(&now.fractions);
        let h = fluid.grid().h;
        let ledger = CutCellLedger {
            solid_volume: now.fractions.solid_volume(h),
            ..CutCellLedger::default()
        };
        Self {
            now,
            next: Geometry::default(),
            ledger,
            last_force: [0.0; 3],
        }
    }

    /// The books.
    pub fn ledger(&self) -> &CutCellLedger {
        &self.ledger
    }

    /// The fractions at the body's current positions.
    pub fn fractions(&self) -> &SolidFractions {
        &self.now.fractions
    }

    /// Adds the water's force on the body (from the water's state now) to its external forces,
    /// for the next step: `-p S` on each surface piece of each cell `c`, with the pressure at
    /// the piece's own depth, `p = max(0, p_c + rho_c g . (x_piece - x_c))` (`p_c` the
    /// momentum pressure the water's next step uses at the cell's centre `x_c`, `rho_c` the
    /// cell's water density per open volume; module docs). `dt_prev` (s): the step just taken
    /// (books the impulse).
    pub fn apply<B: LagrangianBody + ?Sized>(&mut self, body: &mut B, fluid: &Fluid, dt_prev: f64) {
        for a in 0..3 {
            self.ledger.impulse_on_solid[a] += self.last_force[a] * dt_prev;
        }
        let g = &self.now;
        let fr = &g.fractions;
        let grid = fluid.grid();
        let n = grid.n;
        let p_mom = fluid.momentum_pressure();
        let mass = fluid.mass();
        let volume = grid.cell_volume();
        let gravity = fluid.config().gravity;
        let mut total = [0.0; 3];
        let mut pressing = 0;
        let mut ext = body.external_forces_mut();
        let d = fr.dims;
        for c in 0..fr.open.len() {
            let (lo, hi) = (g.start[c] as usize, g.start[c + 1] as usize);
            if lo == hi {
                continue;
            }
            let l = [c % d[0], (c / d[0]) % d[1], c / (d[0] * d[1])];
            let gc = [fr.lo[0] + l[0], fr.lo[1] + l[1], fr.lo[2] + l[2]];
            if (0..3).any(|k| gc[k] >= n[k]) {
                continue;
            }
            let ci = grid.cell_index(gc[0], gc[1], gc[2]);
            let p = p_mom[ci];
            if p == 0.0 {
                continue;
            }
            pressing += 1;
            // The water's density per open volume, for the hydrostatic rise across the cell.
            let theta = fr.open[c];
            let rho = if theta > 0.0 { mass[ci] / (theta * volume) } else { 0.0 };
            for piece in &g.sorted[lo..hi] {
                let o = piece.offset;
                let p_piece = (p + rho * (gravity[0] * o[0] + gravity[1] * o[1] + gravity[2] * o[2])).max(0.0);
                let f = piece.normal_area.map(|s| -p_piece * s);
                for k in 0..4 {
                    let v = f.map(|x| x * piece.weights[k]);
                    ext.add(piece.nodes[k] as usize, v);
                    for a in 0..3 {
                        total[a] += v[a];
                    }
                }
            }
        }
        self.last_force = total;
        self.ledger.force_on_solid = total;
        self.ledger.pressing_faces = pressing;
    }

    /// Takes the geometry at the body's new positions (after its step) and steps the water
    /// by `dt` (s) from the old fractions to the new ones.
    pub fn step_water<B: LagrangianBody + ?Sized>(
        &mut self,
        body: &B,
        fluid: &mut Fluid,
        dt: f64,
    ) -> Result<(), crate::fluid::FluidError> {
        clip_surface(body, fluid.grid(), &mut self.next);
        fluid.step_cut(dt, &self.now.fractions, &self.next.fractions)?;
        std::mem::swap(&mut self.now, &mut self.next);
        self.ledger.solid_volume = self.now.fractions.solid_volume(fluid.grid().h);
        Ok(())
    }
}

/// Largest vertex count of a triangle clipped by the six planes of a box.
const MAX_POLY: usize = 9;

/// A small polygon in 3-D.
#[derive(Clone, Copy)]
struct Poly {
    n: usize,
    v: [[f64; 3]; MAX_POLY],
}

impl Poly {
    /// The part with coordinate `axis` on the kept side of `value` (`keep_above`: `>=`).
    fn clip(&self, axis: usize, value: f64, keep_above: bool) -> Poly {
        let mut out = Poly {
            n: 0,
            v: [[0.0; 3]; MAX_POLY],
        };
        if self.n == 0 {
            return out;
        }
        let inside = |p: &[f64; 3]| if keep_above { p[axis] >= value } else { p[axis] <= value };
        for i in 0..self.n {
            let a = self.v[i];
            let b = self.v[(i + 1) % self.n];
            let (ia, ib) = (inside(&a), inside(&b));
            if ia && out.n < MAX_POLY {
                out.v[out.n] = a;
                out.n += 1;
            }
            if ia != ib && out.n < MAX_POLY {
                let t = (value - a[axis]) / (b[axis] - a[axis]);
                let mut p: [f64; 3] = std::array::from_fn(|k| a[k] + t * (b[k] - a[k]));
                p[axis] = value;
                out.v[out.n] = p;
                out.n += 1;
            }
        }
        out
    }

    /// Area vector (m^2) and centroid (m) of the planar polygon.
    fn area_and_centroid(&self) -> ([f64; 3], [f64; 3], f64) {
        let mut s = [0.0; 3];
        let mut c = [0.0; 3];
        let mut total = 0.0;
        let p0 = self.v[0];
        for i in 1..self.n.saturating_sub(1) {
            let e1 = sub(self.v[i], p0);
            let e2 = sub(self.v[i + 1], p0);
            let cr = cross(e1, e2);
            let ar = 0.5 * norm(cr);
            for k in 0..3 {
                s[k] += 0.5 * cr[k];
                c[k] += ar * (p0[k] + self.v[i][k] + self.v[i + 1][k]) / 3.0;
            }
            total += ar;
        }
        if total > 0.0 {
            c = c.map(|x| x / total);
        }
        (s, c, total)
    }

    /// `integral (y - y0)^2 dA` (m^4) over the (planar) polygon, exact: per triangle of the
    /// fan, `A (f1^2 + f2^2 + f3^2 + f1 f2 + f2 f3 + f3 f1) / 6` with `f = y - y0` at its
    /// corners.
    fn y_second_moment(&self, y0: f64) -> f64 {
        let p0 = self.v[0];
        let mut total = 0.0;
        for i in 1..self.n.saturating_sub(1) {
            let ar = 0.5 * norm(cross(sub(self.v[i], p0), sub(self.v[i + 1], p0)));
            let (f1, f2, f3) = (p0[1] - y0, self.v[i][1] - y0, self.v[i + 1][1] - y0);
            total += ar * (f1 * f1 + f2 * f2 + f3 * f3 + f1 * f2 + f2 * f3 + f3 * f1) / 6.0;
        }
        total
    }
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Barycentric coordinates of `p` in the triangle `(a, b, c)` (projected on its plane).
fn barycentric(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let n = cross(sub(b, a), sub(c, a));
    let nn = dot(n, n);
    if nn <= 0.0 {
        return [1.0 / 3.0; 3];
    }
    let la = dot(cross(sub(b, p), sub(c, p)), n) / nn;
    let lb = dot(cross(sub(c, p), sub(a, p)), n) / nn;
    [la, lb, 1.0 - la - lb]
}

/// The fractions and surface pieces of `body`'s outer surface on `grid` (module docs, item
/// 1), into `out` (buffers reused).
fn clip_surface<B: LagrangianBody + ?Sized>(body: &B, grid: &Grid, out: &mut Geometry) {
    let mesh = body.mesh();
    let pos = body.positions();
    let h = grid.h;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &a in &mesh.surface_nodes {
        let p = pos.get(a);
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let cell_of = |x: f64, k: usize| ((x - grid.origin[k]) / h).floor();
    let mut blo = [0usize; 3];
    let mut dims = [0usize; 3];
    // The box may reach beyond the grid's high sides (a sphere above the tank's top): the
    // column sums need every piece above a cell, so those cells are kept (the water never
    // reads them). Below the low sides nothing is needed: the sums run towards +axis.
    for k in 0..3 {
        let a = (cell_of(lo[k], k) - BOX_MARGIN as f64).max(0.0) as usize;
        let b = (cell_of(hi[k], k) + 1.0 + BOX_MARGIN as f64).max(0.0) as usize;
        blo[k] = a.min(grid.n[k]);
        dims[k] = b.saturating_sub(blo[k]);
    }
    if !lo[0].is_finite() {
        dims = [0; 3];
    }
    out.fractions.reset(blo, dims);
    let m = body.metrics();
    out.fractions.motion = SolidMotion {
        centre: m.centre_of_mass,
        velocity: m.velocity,
        angular_velocity: m.angular_velocity,
    };
    let nc = dims[0] * dims[1] * dims[2];
    out.moment.clear();
    out.moment.resize(nc, 0.0);
    out.second.clear();
    out.second.resize(nc, 0.0);
    out.pieces.clear();
    if nc == 0 {
        out.start.clear();
        out.start.resize(1, 0);
        out.sorted.clear();
        return;
    }
    let local = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
    for quad in &mesh.surface_faces {
        let v: [[f64; 3]; 4] = std::array::from_fn(|k| pos.get(quad[k]));
        let m: [f64; 3] = std::array::from_fn(|k| 0.25 * (v[0][k] + v[1][k] + v[2][k] + v[3][k]));
        for t in 0..4 {
            let (a, b) = (v[t], v[(t + 1) % 4]);
            let mut range = [(0usize, 0usize); 3];
            for k in 0..3 {
                let mn = a[k].min(b[k]).min(m[k]);
                let mx = a[k].max(b[k]).max(m[k]);
                let i0 = (cell_of(mn, k) as isize - blo[k] as isize).max(0) as usize;
                let i1 = ((cell_of(mx, k) as isize - blo[k] as isize).max(0) as usize).min(dims[k] - 1);
                range[k] = (i0, i1);
            }
            let tri = Poly {
                n: 3,
                v: {
                    let mut vv = [[0.0; 3]; MAX_POLY];
                    vv[0] = a;
                    vv[1] = b;
                    vv[2] = m;
                    vv
                },
            };
            for kz in range[2].0..=range[2].1 {
                let z0 = grid.origin[2] + (blo[2] + kz) as f64 * h;
                let pz = tri.clip(2, z0, true).clip(2, z0 + h, false);
                if pz.n < 3 {
                    continue;
                }
                for jy in range[1].0..=range[1].1 {
                    let y0 = grid.origin[1] + (blo[1] + jy) as f64 * h;
                    let py = pz.clip(1, y0, true).clip(1, y0 + h, false);
                    if py.n < 3 {
                        continue;
                    }
                    for ix in range[0].0..=range[0].1 {
                        let x0 = grid.origin[0] + (blo[0] + ix) as f64 * h;
                        let px = py.clip(0, x0, true).clip(0, x0 + h, false);
                        if px.n < 3 {
                            continue;
                        }
                        let (s, c, area) = px.area_and_centroid();
                        if area <= 0.0 {
                            continue;
                        }
                        let li = local([ix, jy, kz]);
                        let sf = &mut out.fractions.surface[li];
                        for k in 0..3 {
                            sf[k] += s[k];
                        }
                        out.moment[li] += s[1] * (c[1] - y0);
                        out.second[li] += 0.5 * s[1] / area * px.y_second_moment(y0);
                        let l = barycentric(c, a, b, m);
                        let mut w = [0.25 * l[2]; 4];
                        w[t] += l[0];
                        w[(t + 1) % 4] += l[1];
                        let centre = [x0 + 0.5 * h, y0 + 0.5 * h, z0 + 0.5 * h];
                        out.pieces.push(Piece {
                            cell: li as u32,
                            nodes: quad.map(|a| a as u32),
                            normal_area: s,
                            weights: w,
                            offset: std::array::from_fn(|k| c[k] - centre[k]),
                        });
                    }
                }
            }
        }
    }
    // Volumes and y-apertures down each column, x- and z-apertures along their lines.
    let fr = &mut out.fractions;
    let h2 = h * h;
    let h3 = h2 * h;
    for k in 0..dims[2] {
        for i in 0..dims[0] {
            let mut above = 0.0;
            let dy = fr.face_dims(1);
            for j in (0..dims[1]).rev() {
                let li = local([i, j, k]);
                let sy = fr.surface[li][1];
                let vs = out.moment[li] + h * above;
                fr.open[li] = (1.0 - vs / h3).clamp(0.0, 1.0);
                // The solid's moment about the cell's bottom, `integral (y - y0) dV`, by the
                // divergence theorem as the volume: the pieces' `(y - y0)^2 / 2 n_y` plus
                // the solid part of the top face at `h^2 / 2`; the open volume holds the
                // rest of the cell's `h^4 / 2`.
                let ms = out.second[li] + 0.5 * h2 * above;
                let open_volume = fr.open[li] * h3;
                fr.open_centroid[li] = if open_volume > 1e-12 * h3 {
                    ((0.5 * h2 * h2 - ms) / open_volume - 0.5 * h).clamp(-0.5 * h, 0.5 * h)
                } else {
                    0.0
                };
                above += sy;
                fr.aperture[1][i + dy[0] * (j + dy[1] * k)] = (1.0 - above / h2).clamp(0.0, 1.0);
            }
        }
    }
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            let mut beyond = 0.0;
            let dx = fr.face_dims(0);
            for i in (0..dims[0]).rev() {
                beyond += fr.surface[local([i, j, k])][0];
                fr.aperture[0][i + dx[0] * (j + dx[1] * k)] = (1.0 - beyond / h2).clamp(0.0, 1.0);
            }
        }
    }
    for j in 0..dims[1] {
        for i in 0..dims[0] {
            let mut beyond = 0.0;
            let dz = fr.face_dims(2);
            for k in (0..dims[2]).rev() {
                beyond += fr.surface[local([i, j, k])][2];
                fr.aperture[2][i + dz[0] * (j + dz[1] * k)] = (1.0 - beyond / h2).clamp(0.0, 1.0);
            }
        }
    }
    // Pieces by cell (counting sort, stable: within a cell in quad order).
    out.start.clear();
    out.start.resize(nc + 1, 0);
    for p in &out.pieces {
        out.start[p.cell as usize + 1] += 1;
    }
    for c in 0..nc {
        out.start[c + 1] += out.start[c];
    }
    out.sorted.clear();
    out.sorted.resize(out.pieces.len(), Piece::default());
    out.fill.clear();
    out.fill.extend_from_slice(&out.start[..nc]);
    for p in &out.pieces {
        let slot = &mut out.fill[p.cell as usize];
        out.sorted[*slot as usize] = *p;
        *slot += 1;
    }
}
