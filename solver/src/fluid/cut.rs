//! Cut cells: water that keeps out of a body's volume.
//!
//! A body (the sphere) occupies part of some cells. [`SolidFractions`] holds, over a box of
//! cells around it, the *open fraction* `theta` of each cell (the share of `h^3` the body
//! leaves to water and void) and the *aperture* `a_f` of each face (the open share of
//! `h^2`), both exact for the faceted body (computed by clipping its surface,
//! [`crate::coupling::cut_cell`]). In a cut cell the transported `alpha` is the water's share
//! of the open volume, so a cut cell full of water is *full* and the EOS acts on the open
//! volume: `rho_w = M / (alpha theta h^3)`.
//!
//! One step of the water with the body moving from fractions `old` (`theta_o`, `a_o`) to
//! `new` (`theta_n`) changes the plain step ([`super::Fluid::step`]) in four places, all on
//! the box only (elsewhere `theta = a = 1` and the plain arithmetic is exact):
//!
//! 1. *Pressure on obstructed faces.* A face between cells `L | R` carries the pressure force
//!    `a_f h^2 (p_L - p_R)` on the water flowing through its open part, of mass `a_f m_o`
//!    with `m_o = (M_L / theta_L + M_R / theta_R) / 2` the plain face mass at the cells'
//!    densities per open volume: its velocity changes by `h^2 (p_L - p_R) / m_o` per unit
//!    time, as in open water at those densities, so a hydrostatic column next to the body
//!    stays at rest (a face mass `(M_L + M_R) / 2` would not balance gravity where
//!    `a_f != (theta_L + theta_R) / 2`), and the pressure work through the face is the one
//!    the cell update books from `a_f u` (item 4). Of the plain step's force the water keeps
//!    `a_f`: the share `(1 - a_f) h^2 (p_L - p_R)` is the body's
//!    ([`obstruction_force`]). By the closure `sum_f (1 - a_f) h^2 n_f = -S_c` (`S_c` the
//!    area vector of the body's surface in cell `c`, outward from the body) the shares taken
//!    off all faces add up to `sum_c p_c S_c`: the body gets `-p_c S_c` from each cell, the
//!    pressure on its surface, and the water exactly the opposite (cells without water hold
//!    no pressure, so the faces no momentum equation integrates contribute nothing).
//! 2. *Volume fluxes* through a face are `a_f` times the plain ones (donor-acceptor on the
//!    open part), `a_f = (a_o + a_n) / 2` the mean over the step (the body's volume sweeps
//!    the face linearly in time, so the water a moving body pushes through a face and the
//!    volume it leaves behind agree to second order); a face with `a_f = 0` passes nothing.
//! 3. *Positivity*: a cut cell sends at most the water it holds, `alpha theta_o` of `h^3`.
//! 4. *Cell update.* The open volume's own strain: from the faces, `(dt/h) D` with
//!    `D = sum_faces a_f u_out` (m/s), shared by water and void in proportion (equal
//!    volumetric strain, as in the plain cells); from the body, the volume it takes,
//!    `I = theta_o - theta_n` (exact, from the geometry). A body entering a cell (`I > 0`)
//!    fills the cell's void first and compresses the water only by what the void cannot
//!    take; a receding body (`I < 0`) lets water and void expand together (water stretched
//!    below `rho0` carries no pressure, [`super::state::classify`], and beyond
//!    [`super::state::MAX_STRETCH`] opens void). Then
//!    `w = alpha theta_o + alpha (dt/h) D - I_water + sum Phi_in - sum Phi_out` is the
//!    water's volume (a fraction of `h^3`) and `alpha' = w / theta_n`, clamped to 1 on the
//!    open volume `theta_n h^3`. A body and water translating together leave every cell's
//!    water unstrained: `(dt/h) D - I` and the net flux cancel.
//!    (Receding bodies stretch the water rather than open void at once: with void opening,
//!    the water flowing in behind a translating body would be counted twice.)
//!
//! *Small cells.* A cell whose open fraction is below [`MERGE_OPEN_FRACTION`] (or below
//! [`UNMERGE_OPEN_FRACTION`] if it was merged the step before: hysteresis) and whose water
//! fills at least [`MERGE_WATER_SHARE`] of its open volume is merged with its
//! neighbour along the body's outward normal there (the axis of the largest component of its
//! surface's area vector; where it has no surface, the target it had, else its most open
//! neighbour). Merged cells share one state: the group's mass and water volume over the
//! group's open volume. A group full of water is mixed hydrostatically: its members carry
//! the pressure `p_i = p0 + rho_g g . (x_g - x_i)` about the open volume's centroid `x_g`
//! and the EOS's density at that pressure, `p0` such that the members hold the group's
//! mass exactly; so a column at rest stays at rest through a group (one density for all
//! members would leave each face next to the group off balance by `(rho_i / rho_g - 1) g`,
//! `rho g h / (rho0 c^2)` of gravity). Other groups share one density, the mass in
//! proportion to the open volumes (conservative mixing). So no cell's pressure answers to a sliver of volume, and the
//! global stable step stays that of the plain water. A cell or group whose open fraction is
//! still below [`SLIVER_OPEN_FRACTION`] (a sliver with no neighbour to merge with, or with
//! too little water to merge) keeps its trace of water but holds no pressure.
//!
//! The bulk-viscous pressure of a cut cell uses the strain rate of its open volume (of its
//! group), `(sum D / h + sum (theta_n - theta_o) / dt) / sum theta_n`, the body's motion
//! included.

use super::eos::Eos;
use super::state::{FULL, VOID, classify};

/// Open fraction below which a cell merges with a neighbour (-).
pub const MERGE_OPEN_FRACTION: f64 = 0.5;
/// Open fraction above which a merged cell stands alone again (-).
pub const UNMERGE_OPEN_FRACTION: f64 = 0.6;
/// Face mass at or below which the momentum pass leaves a face dry, relative to `rho0 h^3`
/// (the water's `DRY_FACE_FRACTION`).
pub const DRY_MASS_FRACTION: f64 = 1e-12;
/// Aperture at or below which a face counts as closed by the body (-): the column sums
/// leave round-off of order 1e-15 on faces the body covers.
pub const CLOSED_APERTURE: f64 = 1e-12;
/// Newton rounds of the hydrostatic mixing of a full group (each one halves the digits'
/// error at least; the profile's pressure differences are `rho g h`, far below `rho0 c^2`).
const HYDROSTATIC_NEWTON_ROUNDS: usize = 3;
/// Share of its open volume a small cell's water must fill for the cell to merge (-).
pub const MERGE_WATER_SHARE: f64 = 0.5;
/// Open fraction of a cell or group below which it holds no pressure (-): a sliver whose
/// open volume the body has all but closed, left alone (no neighbour to merge with, or too
/// little water to merge), would answer to round-off in its water volume with any pressure.
pub const SLIVER_OPEN_FRACTION: f64 = 1e-3;

/// Open fractions of the cells and faces of a box of cells (module docs). Outside the box
/// everything is open (`theta = a = 1`).
#[derive(Debug, Clone, Default)]
pub struct SolidFractions {
    /// First cell of the box.
    pub lo: [usize; 3],
    /// Cells of the box per axis (0: an empty box).
    pub dims: [usize; 3],
    /// Open fraction `theta` per box cell, index `i + dims[0] (j + dims[1] k)` (box-local).
    pub open: Vec<f64>,
    /// Aperture `a_f` per face normal to each axis, box-local face layout `dims + e_axis`;
    /// face `(i, j, k)` is the low face of box cell `(i, j, k)`.
    pub aperture: [Vec<f64>; 3],
    /// Area vector `integral of n dA` (m^2) of the body's surface inside each box cell,
    /// `n` outward from the body.
    pub surface: Vec<[f64; 3]>,
    /// Height (m) of the open volume's centroid above the cell's centre, per box cell (0
    /// where the cell is open or closed): where the water of a cut cell sits, for its
    /// potential energy ([`potential_correction`]).
    pub open_centroid: Vec<f64>,
    /// The body's mean motion, which the faces it closes take ([`close_faces`]).
    pub motion: SolidMotion,
}

/// A body's mean rigid motion: `v(x) = v_c + omega x (x - x_c)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolidMotion {
    /// Centre of mass `x_c` (m).
    pub centre: [f64; 3],
    /// Velocity of the centre `v_c` (m/s).
    pub velocity: [f64; 3],
    /// Angular velocity `omega` (rad/s).
    pub angular_velocity: [f64; 3],
}

impl SolidMotion {
    /// The rigid motion's velocity (m/s) at `x` (m).
    #[inline]
    pub fn velocity_at(&self, x: [f64; 3]) -> [f64; 3] {
        let r = [x[0] - self.centre[0], x[1] - self.centre[1], x[2] - self.centre[2]];
        let w = self.angular_velocity;
        [
            self.velocity[0] + w[1] * r[2] - w[2] * r[1],
            self.velocity[1] + w[2] * r[0] - w[0] * r[2],
            self.velocity[2] + w[0] * r[1] - w[1] * r[0],
        ]
    }
}

impl SolidFractions {
    /// Empty the box and size it to `dims` cells from `lo`, all open. Allocates only when the
    /// box is larger than any before.
    pub fn reset(&mut self, lo: [usize; 3], dims: [usize; 3]) {
        self.lo = lo;
        self.dims = dims;
        let nc = dims[0] * dims[1] * dims[2];
        self.open.clear();
        self.open.resize(nc, 1.0);
        self.surface.clear();
        self.surface.resize(nc, [0.0; 3]);
        self.open_centroid.clear();
        self.open_centroid.resize(nc, 0.0);
        for a in 0..3 {
            let d = self.face_dims(a);
            self.aperture[a].clear();
            self.aperture[a].resize(d[0] * d[1] * d[2], 1.0);
        }
    }

    /// Box-local face dimensions of the faces normal to `axis`.
    #[inline]
    pub fn face_dims(&self, axis: usize) -> [usize; 3] {
        let mut d = self.dims;
        if d[0] * d[1] * d[2] > 0 {
            d[axis] += 1;
        }
        d
    }

    /// Box-local index of the cell with global coordinates `c`, if it lies in the box.
    #[inline]
    pub fn local_cell(&self, c: [usize; 3]) -> Option<usize> {
        let mut l = [0usize; 3];
        for a in 0..3 {
            l[a] = c[a].checked_sub(self.lo[a])?;
            if l[a] >= self.dims[a] {
                return None;
            }
        }
        Some(l[0] + self.dims[0] * (l[1] + self.dims[1] * l[2]))
    }

    /// Box-local index of the `axis`-face with global face coordinates `f`, if in the box.
    #[inline]
    pub fn local_face(&self, axis: usize, f: [usize; 3]) -> Option<usize> {
        let d = self.face_dims(axis);
        let mut l = [0usize; 3];
        for a in 0..3 {
            l[a] = f[a].checked_sub(self.lo[a])?;
            if l[a] >= d[a] {
                return None;
            }
        }
        Some(l[0] + d[0] * (l[1] + d[1] * l[2]))
    }

    /// Open fraction of the cell at global coordinates `c` (1 outside the box).
    #[inline]
    pub fn open_at(&self, c: [usize; 3]) -> f64 {
        self.local_cell(c).map_or(1.0, |i| self.open[i])
    }

    /// Aperture of the `axis`-face at global face coordinates `f` (1 outside the box).
    #[inline]
    pub fn aperture_at(&self, axis: usize, f: [usize; 3]) -> f64 {
        self.local_face(axis, f).map_or(1.0, |i| self.aperture[axis][i])
    }

    /// Surface area vector (m^2) inside the cell at global coordinates `c` (0 outside).
    #[inline]
    pub fn surface_at(&self, c: [usize; 3]) -> [f64; 3] {
        self.local_cell(c).map_or([0.0; 3], |i| self.surface[i])
    }

    /// Body volume in the box (m^3) for cells of size `h` (m): `sum (1 - theta) h^3`.
    pub fn solid_volume(&self, h: f64) -> f64 {
        self.open.iter().map(|t| 1.0 - t).sum::<f64>() * h * h * h
    }

    /// The share of the pressure force the water carries across the `axis`-face `f`: its
    /// aperture (module docs, item 1).
    #[inline]
    pub fn pressure_factor(&self, axis: usize, f: [usize; 3]) -> f64 {
        if self.dims[0] * self.dims[1] * self.dims[2] == 0 {
            return 1.0;
        }
        self.aperture_at(axis, f)
    }
}

/// The union of the boxes of two fractions within a grid of `n` cells, as `(lo, hi)` cell
/// bounds (hi exclusive).
pub fn union_box(a: &SolidFractions, b: &SolidFractions, n: [usize; 3]) -> ([usize; 3], [usize; 3]) {
    let (lo, hi) = union_box_unclamped(a, b);
    (
        std::array::from_fn(|k| lo[k].min(n[k])),
        std::array::from_fn(|k| hi[k].min(n[k])),
    )
}

fn union_box_unclamped(a: &SolidFractions, b: &SolidFractions) -> ([usize; 3], [usize; 3]) {
    let empty = |s: &SolidFractions| s.dims[0] * s.dims[1] * s.dims[2] == 0;
    match (empty(a), empty(b)) {
        (true, true) => ([0; 3], [0; 3]),
        (true, false) => (b.lo, std::array::from_fn(|k| b.lo[k] + b.dims[k])),
        (false, true) => (a.lo, std::array::from_fn(|k| a.lo[k] + a.dims[k])),
        (false, false) => (
            std::array::from_fn(|k| a.lo[k].min(b.lo[k])),
            std::array::from_fn(|k| (a.lo[k] + a.dims[k]).max(b.lo[k] + b.dims[k])),
        ),
    }
}

/// One cut cell's update before merging (module docs, item 4).
#[derive(Debug, Clone, Copy, Default)]
pub struct CutCellUpdate {
    /// Global linear cell index.
    pub cell: usize,
    /// Global cell coordinates.
    pub coords: [usize; 3],
    /// Water mass after the step (kg).
    pub mass: f64,
    /// Water volume after the step, a fraction of `h^3`.
    pub water: f64,
    /// Open fraction before and after the step.
    pub open_old: f64,
    /// Open fraction after the step.
    pub open_new: f64,
    /// Open faces' outflow rate `D = sum a_f u_out` (m/s).
    pub outflow_rate: f64,
    /// Surface area vector of the body in the cell after the step (m^2).
    pub surface: [f64; 3],
    /// Representative of the merge group (index into the update list).
    pub group: usize,
}

/// Scratch and memory of the cut-cell update, kept by the water between steps.
#[derive(Debug, Clone, Default)]
pub struct CutScratch {
    /// Box cells' `alpha` at the start of the cell update (box-local over the union box).
    pub alpha_old: Vec<f64>,
    /// Union box of the current step.
    pub lo: [usize; 3],
    /// Union box of the current step (exclusive upper bounds).
    pub hi: [usize; 3],
    /// The cut cells of the current step.
    pub cells: Vec<CutCellUpdate>,
    /// Merges of the last step, `(cell, target)` global linear indices sorted by cell.
    pub merged: Vec<(usize, usize)>,
    /// Merges of the current step, being built.
    pub merged_next: Vec<(usize, usize)>,
    /// Per group: mass, water, open volume, strain-rate numerator, open-volume-weighted
    /// gravity potential `sum theta (-g . x)` (m^2/s^2), member count.
    pub groups: Vec<[f64; 6]>,
    /// Per group, its hydrostatic profile ([`hydrostatic_mixing`]).
    pub profiles: Vec<GroupProfile>,
}

impl CutScratch {
    /// Box-local index in the union box.
    #[inline]
    pub fn local(&self, c: [usize; 3]) -> Option<usize> {
        let mut l = [0usize; 3];
        let d: [usize; 3] = std::array::from_fn(|k| self.hi[k] - self.lo[k]);
        for a in 0..3 {
            l[a] = c[a].checked_sub(self.lo[a])?;
            if l[a] >= d[a] {
                return None;
            }
        }
        Some(l[0] + d[0] * (l[1] + d[1] * l[2]))
    }

    /// The target a merged cell had last step.
    pub fn previous_target(&self, cell: usize) -> Option<usize> {
        self.merged
            .binary_search_by_key(&cell, |m| m.0)
            .ok()
            .map(|i| self.merged[i].1)
    }
}

/// Most rows of cells a group may span for the hydrostatic mixing (a group beyond it, which
/// the merges along the normal do not build, mixes at one density).
pub const MAX_GROUP_ROWS: usize = 8;

/// The hydrostatic profile of a merge group full of water: the pressure of each row of
/// cells (index along y, gravity along -y) its members lie in.
#[derive(Debug, Clone, Copy)]
pub struct GroupProfile {
    /// Highest row of the group's members.
    pub top: usize,
    /// Lowest row of the group's members.
    pub bottom: usize,
    /// Pressure of the water in the top row (Pa); NaN where the group mixes at one density.
    pub p_top: f64,
    /// The group's water fraction of its open volume (-).
    pub alpha: f64,
    /// Water mass the profile holds (kg) and its derivative in `p_top` (kg/Pa).
    pub held: f64,
    /// Derivative of `held` in `p_top` (kg/Pa).
    pub held_slope: f64,
    /// Pressure of each row from the top down (Pa).
    pub p: [f64; MAX_GROUP_ROWS],
    /// Derivative of each row's pressure in `p_top` (-).
    pub slope: [f64; MAX_GROUP_ROWS],
}

impl Default for GroupProfile {
    fn default() -> Self {
        Self {
            top: 0,
            bottom: usize::MAX,
            p_top: f64::NAN,
            alpha: 0.0,
            held: 0.0,
            held_slope: 0.0,
            p: [0.0; MAX_GROUP_ROWS],
            slope: [0.0; MAX_GROUP_ROWS],
        }
    }
}

/// Hydrostatic mixing of the merge groups full of water (module docs, small cells).
///
/// Down the rows of a group the pressure follows the momentum pass's discrete balance at
/// rest, the one [`super::Fluid::fill_hydrostatic`] starts from:
/// `p_b - g h rho(p_b) / 2 = p_a + g h rho(p_a) / 2` for row `b` under row `a`, with `rho(p)`
/// the EOS's density ([`Eos::density`]). The top row's pressure is found by Newton such that
/// the members hold the group's mass, `sum_i rho(p_row(i)) alpha theta_i h^3 = M_g`
/// (`held`, its slope carried down the rows exactly); the last round-off is taken up by
/// scaling the densities by `M_g / held`. Groups that do not qualify (one member, not full,
/// slivers, gravity off the y axis, more than [`MAX_GROUP_ROWS`] rows) keep `p_top` NaN.
fn hydrostatic_mixing(scratch: &mut CutScratch, eos: &Eos, volume: f64, h: f64, gravity: [f64; 3]) {
    let count = scratch.cells.len();
    scratch.profiles.clear();
    scratch.profiles.resize(count, GroupProfile::default());
    if gravity[0] != 0.0 || gravity[2] != 0.0 || gravity[1] > 0.0 {
        return;
    }
    for c in &scratch.cells {
        let pr = &mut scratch.profiles[c.group];
        pr.top = pr.top.max(c.coords[1]);
        pr.bottom = pr.bottom.min(c.coords[1]);
    }
    let c1 = -gravity[1] * h / 2.0;
    let k = eos.bulk_modulus();
    // d rho / d p of the EOS (kg/m^3/Pa), 0 in tension.
    let slope_of = |p: f64| {
        if p > 0.0 {
            let s = 1.0 - p / k;
            eos.rho0 / (k * s * s)
        } else {
            0.0
        }
    };
    for (g, pr) in scratch.profiles.iter_mut().enumerate() {
        let [m_g, w_g, open_g, _, phi_g, members] = scratch.groups[g];
        if members < 2.0
            || open_g < SLIVER_OPEN_FRACTION
            || m_g <= 2.0 * DRY_MASS_FRACTION * eos.rho0 * volume
            || pr.top - pr.bottom >= MAX_GROUP_ROWS
        {
            continue;
        }
        let (a, rho_g, p_g, st) = classify(eos, open_g * volume, m_g, w_g / open_g);
        if st != FULL || a <= 0.0 {
            continue;
        }
        // First guess: the one-density group's pressure carried to the top row's centre.
        let phi_top = -gravity[1] * (pr.top as f64 + 0.5) * h;
        pr.p_top = p_g / a - rho_g * (phi_top - phi_g / open_g);
        pr.alpha = a;
    }
    for round in 0..=HYDROSTATIC_NEWTON_ROUNDS {
        for pr in scratch.profiles.iter_mut().filter(|pr| !pr.p_top.is_nan()) {
            pr.p[0] = pr.p_top;
            pr.slope[0] = 1.0;
            for r in 1..=(pr.top - pr.bottom) {
                let (pa, da) = (pr.p[r - 1], pr.slope[r - 1]);
                let rhs = pa + c1 * eos.density(pa);
                let mut pb = pa + 2.0 * c1 * eos.density(pa);
                for _ in 0..4 {
                    pb -= (pb - c1 * eos.density(pb) - rhs) / (1.0 - c1 * slope_of(pb));
                }
                pr.p[r] = pb;
                pr.slope[r] = da * (1.0 + c1 * slope_of(pa)) / (1.0 - c1 * slope_of(pb));
            }
            pr.held = 0.0;
            pr.held_slope = 0.0;
        }
        for c in &scratch.cells {
            let pr = &mut scratch.profiles[c.group];
            if pr.p_top.is_nan() {
                continue;
            }
            let r = pr.top - c.coords[1];
            let v = pr.alpha * c.open_new * volume;
            pr.held += eos.density(pr.p[r]) * v;
            pr.held_slope += slope_of(pr.p[r]) * pr.slope[r] * v;
        }
        if round == HYDROSTATIC_NEWTON_ROUNDS {
            break;
        }
        for (pr, gs) in scratch.profiles.iter_mut().zip(&scratch.groups) {
            if !pr.p_top.is_nan() && pr.held_slope > 0.0 {
                pr.p_top -= (pr.held - gs[0]) / pr.held_slope;
            }
        }
    }
}

/// Find with path halving over the groups of `cells`.
fn find(cells: &mut [CutCellUpdate], mut i: usize) -> usize {
    while cells[i].group != i {
        let g = cells[cells[i].group].group;
        cells[i].group = g;
        i = g;
    }
    i
}

/// Merge the small cells of `scratch.cells` and give every cut cell its final state:
/// `(alpha, rho_w, p, p_mom, state)` written through `write` with the cell's new mass.
/// `q_coeff = b1 c h` (m^2/s) and `dt` (s) for the bulk-viscous pressure, `n` the grid's cell
/// counts, `volume = h^3`, `gravity` (m/s^2) for the hydrostatic pressure inside a group.
#[allow(clippy::too_many_arguments)]
pub fn finish_cells(
    scratch: &mut CutScratch,
    eos: &Eos,
    volume: f64,
    h: f64,
    dt: f64,
    q_coeff: f64,
    n: [usize; 3],
    gravity: [f64; 3],
    mut write: impl FnMut(usize, f64, (f64, f64, f64, f64, u8)),
) {
    let count = scratch.cells.len();
    // Targets of the small cells (indices into `cells`, found by binary search: the list is
    // in cell order).
    scratch.merged_next.clear();
    for i in 0..count {
        scratch.cells[i].group = i;
    }
    for i in 0..count {
        let c = scratch.cells[i];
        let before = scratch.previous_target(c.cell);
        let limit = if before.is_some() {
            UNMERGE_OPEN_FRACTION
        } else {
            MERGE_OPEN_FRACTION
        };
        // Only a cell holding water needs it: a void or nearly void sliver has no pressure
        // to answer with (a body entering it fills its void first), and merging it would
        // spread the neighbour's water into it.
        if c.open_new >= limit || c.water < MERGE_WATER_SHARE * c.open_new {
            continue;
        }
        let neighbour = |a: usize, up: bool| -> Option<[usize; 3]> {
            let mut t = c.coords;
            if up {
                (t[a] + 1 < n[a]).then(|| {
                    t[a] += 1;
                    t
                })
            } else {
                (t[a] > 0).then(|| {
                    t[a] -= 1;
                    t
                })
            }
        };
        let index = |t: [usize; 3]| t[0] + n[0] * (t[1] + n[1] * t[2]);
        let s = c.surface;
        let mut target = None;
        if s.iter().any(|v| *v != 0.0) {
            // Axes by decreasing |S_a|.
            let mut axes = [0usize, 1, 2];
            axes.sort_by(|&a, &b| s[b].abs().total_cmp(&s[a].abs()));
            for a in axes {
                if s[a] == 0.0 {
                    continue;
                }
                if let Some(t) = neighbour(a, s[a] > 0.0) {
                    target = Some(index(t));
                    break;
                }
            }
        }
        let target = target.or(before).or_else(|| {
            // The most open neighbour among the cut cells (others are fully open: take the
            // first such).
            let mut best: Option<(f64, usize)> = None;
            for a in 0..3 {
                for up in [false, true] {
                    if let Some(t) = neighbour(a, up) {
                        let ti = index(t);
                        let open = match scratch.cells.binary_search_by_key(&ti, |u| u.cell) {
                            Ok(k) => scratch.cells[k].open_new,
                            Err(_) => 1.0,
                        };
                        if best.is_none_or(|(o, _)| open > o) {
                            best = Some((open, ti));
                        }
                    }
                }
            }
            best.map(|b| b.1)
        });
        if let Some(target) = target {
            scratch.merged_next.push((c.cell, target));
        }
    }
    // Every cell of the box is in the list (`Fluid::step_cut`), so a target outside it lies
    // beyond the box's margin: such a merge is skipped.
    for &(cell, target) in &scratch.merged_next {
        let (Ok(a), Ok(b)) = (
            scratch.cells.binary_search_by_key(&cell, |u| u.cell),
            scratch.cells.binary_search_by_key(&target, |u| u.cell),
        ) else {
            continue;
        };
        let ra = find(&mut scratch.cells, a);
        let rb = find(&mut scratch.cells, b);
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            scratch.cells[hi].group = lo;
        }
    }
    scratch.merged_next.sort_unstable();
    std::mem::swap(&mut scratch.merged, &mut scratch.merged_next);
    // Group sums.
    scratch.groups.clear();
    scratch.groups.resize(count, [0.0; 6]);
    let potential = |c: [usize; 3]| -> f64 { -(0..3).map(|a| gravity[a] * (c[a] as f64 + 0.5) * h).sum::<f64>() };
    for i in 0..count {
        // Full compression: every cell points at its group's representative.
        let g = find(&mut scratch.cells, i);
        scratch.cells[i].group = g;
        let c = scratch.cells[i];
        let s = &mut scratch.groups[g];
        s[0] += c.mass;
        s[1] += c.water;
        s[2] += c.open_new;
        s[3] += c.outflow_rate / h + (c.open_new - c.open_old) / dt;
        s[4] += c.open_new * potential(c.coords);
        s[5] += 1.0;
    }
    hydrostatic_mixing(scratch, eos, volume, h, gravity);
    for i in 0..count {
        let g = scratch.cells[i].group;
        let c = scratch.cells[i];
        let [m_g, w_g, open_g, rate_g, phi_g, members] = scratch.groups[g];
        let profile = &scratch.profiles[g];
        let hydrostatic = !profile.p_top.is_nan();
        let (mass, state) = if hydrostatic {
            // Each member at the EOS's density of its row's pressure: the faces between the
            // group and open water see the densities a column at rest has, and the group's
            // water is conserved to round-off.
            let rho = eos.density(profile.p[profile.top - c.coords[1]]) * (m_g / profile.held);
            let a = profile.alpha;
            (rho * a * c.open_new * volume, (a, rho, a * eos.pressure(rho), FULL))
        } else if open_g > 0.0 {
            let v_open = open_g * volume;
            let st = classify(eos, v_open, m_g, w_g / open_g);
            // Conservative mixing: the group's water in proportion to the open volumes.
            let m = if g == i && c.open_new == open_g {
                m_g
            } else {
                st.1 * st.0 * c.open_new * volume
            };
            (m, st)
        } else {
            // No open volume at all (cannot happen with a target): keep the mass.
            (c.mass, classify(eos, volume, c.mass, c.water))
        };
        // A cell with (almost) no water holds no pressure: then every face the momentum pass
        // leaves dry (`M_L + M_R <= 2 m_tiny`) has no pressure difference either, and the
        // water's and the body's impulses stay opposite (item 1).
        let sliver = open_g < SLIVER_OPEN_FRACTION;
        let (a, rho, p, st) = if sliver {
            // A sliver (module docs): its trace of water keeps its mass and volume fraction
            // and pushes on nothing.
            let (a, rho, _, st) = state;
            (a, rho, 0.0, st)
        } else if mass > 2.0 * DRY_MASS_FRACTION * eos.rho0 * volume {
            let (a, rho, p, st) = state;
            // A full group's members sit at their own depths: the group's pressure is that of
            // its open volume's centroid, and each member adds the hydrostatic difference
            // `rho_w (phi_g - phi_i)`, so the faces inside the group balance gravity as in open
            // water and the body's surface pieces there feel their own depth.
            if members > 1.0 && st == FULL && !hydrostatic {
                (a, rho, (p + rho * (phi_g / open_g - potential(c.coords))).max(0.0), st)
            } else {
                (a, rho, p, st)
            }
        } else {
            let (a, rho, _, _) = classify(eos, volume, 0.0, 0.0);
            (a, rho, 0.0, VOID)
        };
        let strain_rate = if open_g > 0.0 { rate_g / open_g } else { 0.0 };
        let q = -q_coeff * rho * strain_rate;
        let p_mom = if st == VOID || sliver {
            0.0
        } else {
            (p + a * q).max(0.0)
        };
        let st = if st == FULL || st == VOID || a > 0.0 { st } else { VOID };
        write(c.cell, mass, (a, rho, p, p_mom, st));
    }
}

/// Global linear index of the `axis`-face `f` for cell counts `n`.
#[inline]
fn face_index(n: [usize; 3], axis: usize, f: [usize; 3]) -> usize {
    let mut d = n;
    d[axis] += 1;
    f[0] + d[0] * (f[1] + d[1] * f[2])
}

#[inline]
fn cell_index(n: [usize; 3], c: [usize; 3]) -> usize {
    c[0] + n[0] * (c[1] + n[1] * c[2])
}

/// The force (N, along +axis) the water exerts on the body through the interior `axis`-face
/// `f` (global face coordinates), `(1 - thetā) h^2 (p_L - p_R)` (module docs, item 1), with
/// the momentum pressures `p_mom` and masses of the cells; `None` where the face is not
/// integrated by the momentum equation (boundary or dry, `m_f <= m_tiny`) or fully open.
/// Also returns the face mass the momentum pass divides by (kg).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn obstruction_force(
    fr: &SolidFractions,
    n: [usize; 3],
    h: f64,
    m_tiny: f64,
    mass: &[f64],
    p_mom: &[f64],
    axis: usize,
    f: [usize; 3],
) -> Option<(f64, f64)> {
    if f[axis] == 0 || f[axis] >= n[axis] {
        return None;
    }
    let r = f;
    let mut l = f;
    l[axis] -= 1;
    let factor = fr.pressure_factor(axis, f);
    if factor == 1.0 {
        return None;
    }
    let (li, ri) = (cell_index(n, l), cell_index(n, r));
    let m_f = 0.5 * (mass[li] + mass[ri]);
    if m_f <= m_tiny {
        return None;
    }
    Some(((1.0 - factor) * h * h * (p_mom[li] - p_mom[ri]), m_f))
}

/// Box faces normal to `axis` as global face coordinates, in box order.
pub fn box_faces(fr: &SolidFractions, axis: usize) -> impl Iterator<Item = [usize; 3]> + '_ {
    let d = fr.face_dims(axis);
    let lo = fr.lo;
    (0..d[2]).flat_map(move |k| (0..d[1]).flat_map(move |j| (0..d[0]).map(move |i| [lo[0] + i, lo[1] + j, lo[2] + k])))
}

/// The mass a cut face's water moves with per unit of its aperture (kg),
/// `m_o = (M_L / theta_L + M_R / theta_R) / 2`: the face mass of the plain water at the
/// cells' densities per open volume (`alpha rho_w h^3`; a cell with no open volume adds
/// nothing).
#[inline]
fn open_face_mass(fr: &SolidFractions, n: [usize; 3], mass: &[f64], l: [usize; 3], r: [usize; 3]) -> f64 {
    let per_open = |c: [usize; 3]| {
        let t = fr.open_at(c);
        if t > 0.0 { mass[cell_index(n, c)] / t } else { 0.0 }
    };
    0.5 * (per_open(l) + per_open(r))
}

/// Item 1 of the module docs on the velocities after the momentum pass. Each integrated face
/// of `old`'s box whose cells are cut carries the pressure force `a_f h^2 (p_L - p_R)` on the
/// water flowing through its open part, `a_f m_o` ([`open_face_mass`]): its velocity changes
/// by `dt h^2 (p_L - p_R) / m_o`, where the plain pass gave `dt h^2 (p_L - p_R) / m_f`. So
/// water at rest under gravity stays at rest next to the body whatever the fractions (the
/// plain step's hydrostatic balance at the open densities), the pressure work through the
/// face is the one the cell update's strain `a_f u` books, and the water's impulse is the
/// force's, `a_f h^2 (p_L - p_R) dt`: the plain one less the obstructed share, minus the
/// body's. Returns that impulse change (N s along each axis).
#[allow(clippy::too_many_arguments)]
pub fn correct_momentum(
    old: &SolidFractions,
    n: [usize; 3],
    h: f64,
    dt: f64,
    m_tiny: f64,
    mass: &[f64],
    p_mom: &[f64],
    vel_tmp: [&mut [f64]; 3],
) -> [f64; 3] {
    let mut impulse = [0.0; 3];
    for (a, v) in vel_tmp.into_iter().enumerate() {
        for f in box_faces(old, a) {
            if f[a] == 0 || f[a] >= n[a] || (0..3).any(|b| b != a && f[b] >= n[b]) {
                continue;
            }
            let r = f;
            let mut l = f;
            l[a] -= 1;
            if old.open_at(l) == 1.0 && old.open_at(r) == 1.0 {
                continue;
            }
            let (li, ri) = (cell_index(n, l), cell_index(n, r));
            let m_f = 0.5 * (mass[li] + mass[ri]);
            if m_f <= m_tiny {
                continue;
            }
            // Never below `m_f` (a cell whose open volume closed may still hold a trace of
            // mass): the correction only ever takes off some of the plain acceleration.
            let m_o = open_face_mass(old, n, mass, l, r).max(m_f);
            let dp = p_mom[li] - p_mom[ri];
            v[face_index(n, a, f)] += dt * h * h * dp * (1.0 / m_o - 1.0 / m_f);
            if let Some((force, _)) = obstruction_force(old, n, h, m_tiny, mass, p_mom, a, f) {
                impulse[a] -= dt * force;
            }
        }
    }
    impulse
}

/// Faces the body closes (`a_f` at most [`CLOSED_APERTURE`] in `new`) take the mean of their
/// open neighbours of the same component, or, deep in the body with none, the body's velocity
/// ([`SolidMotion::velocity_at`] at the face's centre; `origin` (m) and `h` (m) of the grid).
/// No water flows through a closed face, so the momentum pass gives it nothing meaningful:
/// left alone it accelerates the traces of water inside the body (free fall where no
/// pressure holds them, about 1 m/s within 0.1 s), which the open faces next to it then see
/// through the advection and viscous stencils, and the stable step through the largest
/// speed. The neighbours' mean is a zero gradient into the body in those stencils (a slip
/// wall: the body's own velocity there would drag the water along the surface like a
/// no-slip wall through the upwind advection), and a face the body uncovers starts with the
/// water's motion beside it. Serial, reading only open faces, so the result does not depend
/// on the order.
pub fn close_faces(new: &SolidFractions, n: [usize; 3], origin: [f64; 3], h: f64, vel: [&mut [f64]; 3]) {
    for (a, v) in vel.into_iter().enumerate() {
        for (lf, f) in box_faces(new, a).enumerate() {
            if new.aperture[a][lf] > CLOSED_APERTURE
                || f[a] == 0
                || f[a] >= n[a]
                || (0..3).any(|b| b != a && f[b] >= n[b])
            {
                continue;
            }
            // The mean of the open neighbours of the same component (zero gradient into the
            // body: its stencils see the water's own motion, free slip), else the body's.
            let (mut sum, mut count) = (0.0, 0.0);
            for b in 0..3 {
                let top = if b == a { n[b] } else { n[b] - 1 };
                for up in [false, true] {
                    let mut g = f;
                    if up {
                        if g[b] >= top {
                            continue;
                        }
                        g[b] += 1;
                    } else {
                        if g[b] == 0 {
                            continue;
                        }
                        g[b] -= 1;
                    }
                    if new.aperture_at(a, g) > CLOSED_APERTURE {
                        sum += v[face_index(n, a, g)];
                        count += 1.0;
                    }
                }
            }
            v[face_index(n, a, f)] = if count > 0.0 {
                sum / count
            } else {
                let x: [f64; 3] =
                    std::array::from_fn(|b| origin[b] + (f[b] as f64 + if b == a { 0.0 } else { 0.5 }) * h);
                new.motion.velocity_at(x)[a]
            };
        }
    }
}

/// The kinetic energy (J) the cut faces of `fr`'s box carry beyond what the plain books
/// count: per interior face next to a cut cell, `(a_f m_o - m_f) u^2 / 2`. The water a cut
/// face moves is `a_f m_o` (the inertia of item 1, never below `m_f` per unit aperture), so
/// its kinetic energy is `a_f m_o u^2 / 2`, the one whose rate is the pressure power through
/// the open part, `a_f h^2 (p_L - p_R) u`; a closed face carries none.
pub fn kinetic_correction(fr: &SolidFractions, n: [usize; 3], mass: &[f64], vel: [&[f64]; 3]) -> f64 {
    let mut sum = 0.0;
    for (a, v) in vel.into_iter().enumerate() {
        for (lf, f) in box_faces(fr, a).enumerate() {
            if f[a] == 0 || f[a] >= n[a] || (0..3).any(|b| b != a && f[b] >= n[b]) {
                continue;
            }
            let r = f;
            let mut l = f;
            l[a] -= 1;
            if fr.open_at(l) == 1.0 && fr.open_at(r) == 1.0 {
                continue;
            }
            let m_f = 0.5 * (mass[cell_index(n, l)] + mass[cell_index(n, r)]);
            let m_o = open_face_mass(fr, n, mass, l, r).max(m_f);
            let u = v[face_index(n, a, f)];
            sum += 0.5 * (fr.aperture[a][lf] * m_o - m_f) * u * u;
        }
    }
    sum
}

/// The potential energy (J) of the cut cells' water beyond the plain books, which put a
/// cell's water at its centre: `sum M_c (-g_y) dy_c` with `dy_c` the open volume's centroid
/// above the centre ([`SolidFractions::open_centroid`]; gravity along y, as the water's
/// hydrostatic start has it). The water a body displaces then changes the books by the
/// buoyancy's work, the force the body feels from the pressure on its surface at the
/// pieces' own depths.
pub fn potential_correction(fr: &SolidFractions, n: [usize; 3], mass: &[f64], gravity_y: f64) -> f64 {
    let mut sum = 0.0;
    for c in box_cells(fr.lo, std::array::from_fn(|k| (fr.lo[k] + fr.dims[k]).min(n[k]))) {
        if let Some(l) = fr.local_cell(c) {
            let dy = fr.open_centroid[l];
            if dy != 0.0 {
                sum -= mass[cell_index(n, c)] * gravity_y * dy;
            }
        }
    }
    sum
}

/// The mean aperture over the step of the `axis`-face `f` (module docs, item 2).
#[inline]
pub fn mean_aperture(old: &SolidFractions, new: &SolidFractions, axis: usize, f: [usize; 3]) -> f64 {
    0.5 * (old.aperture_at(axis, f) + new.aperture_at(axis, f))
}

/// Item 2: the volume fluxes of the faces of the union box `lo..hi` times their mean
/// apertures (a closed face passes nothing, whatever its velocity).
pub fn scale_fluxes(
    old: &SolidFractions,
    new: &SolidFractions,
    lo: [usize; 3],
    hi: [usize; 3],
    n: [usize; 3],
    flux: [&mut [f64]; 3],
) {
    for (a, fl) in flux.into_iter().enumerate() {
        let mut top = hi;
        top[a] = (top[a] + 1).min(n[a] + 1);
        for f in box_cells(lo, top) {
            let ap = mean_aperture(old, new, a, f);
            if ap != 1.0 {
                fl[face_index(n, a, f)] *= ap;
            }
        }
    }
}

/// The cells of the union box that the cut update handles: every cell of the box whose sides
/// on the box's boundary are closed or interior (cells on an open side of the tank keep the
/// plain update).
pub fn box_cells(lo: [usize; 3], hi: [usize; 3]) -> impl Iterator<Item = [usize; 3]> {
    (lo[2]..hi[2]).flat_map(move |k| (lo[1]..hi[1]).flat_map(move |j| (lo[0]..hi[0]).map(move |i| [i, j, k])))
}

/// Item 3: the positivity limiter of a cut cell on the water it holds, `alpha theta_o`.
#[allow(clippy::too_many_arguments)]
pub fn limit_cell(
    old: &SolidFractions,
    n: [usize; 3],
    c: [usize; 3],
    frac: &[f64],
    rho: &[f64],
    flux: [&[f64]; 3],
    limit: &mut [[f64; 2]],
) {
    let theta = old.open_at(c);
    let ci = cell_index(n, c);
    let pos = |v: f64| if v > 0.0 { v } else { 0.0 };
    let mut out_sum = 0.0;
    for a in 0..3 {
        let mut hi = c;
        hi[a] += 1;
        out_sum += pos(flux[a][face_index(n, a, hi)]) + pos(-flux[a][face_index(n, a, c)]);
    }
    let f = frac[ci] * theta;
    let sc = if out_sum > f {
        (f / out_sum) * (1.0 - 8.0 * f64::EPSILON)
    } else {
        1.0
    };
    limit[ci] = [sc, sc * rho[ci]];
}

/// Item 4 before merging: the cut cell `c`'s update from the limited fluxes and the final
/// velocities (`alpha_old` its `alpha` at the start of the update, `mass` its new mass).
#[allow(clippy::too_many_arguments)]
pub fn cell_update(
    old: &SolidFractions,
    new: &SolidFractions,
    n: [usize; 3],
    c: [usize; 3],
    dt_over_h: f64,
    alpha_old: f64,
    mass: f64,
    flux: [&[f64]; 3],
    vel: [&[f64]; 3],
    limit: &[[f64; 2]],
) -> CutCellUpdate {
    let ci = cell_index(n, c);
    let s_me = limit[ci][0];
    let mut dv = 0.0;
    let mut rate = 0.0;
    for a in 0..3 {
        let mut hi = c;
        hi[a] += 1;
        let (flo, fhi) = (face_index(n, a, c), face_index(n, a, hi));
        rate += mean_aperture(old, new, a, hi) * vel[a][fhi] - mean_aperture(old, new, a, c) * vel[a][flo];
        let (f_lo, f_hi) = (flux[a][flo], flux[a][fhi]);
        let v_lo = if f_lo > 0.0 {
            // The low side of the box's first cell is closed here (see `box_cells`) when
            // c[a] == 0, and a closed face carries no flux.
            if c[a] == 0 {
                0.0
            } else {
                f_lo * limit[ci - cell_stride(n, a)][0]
            }
        } else {
            f_lo * s_me
        };
        let v_hi = if f_hi < 0.0 {
            if c[a] + 1 == n[a] {
                0.0
            } else {
                f_hi * limit[ci + cell_stride(n, a)][0]
            }
        } else {
            f_hi * s_me
        };
        dv += v_lo - v_hi;
    }
    let theta_o = old.open_at(c);
    let theta_n = new.open_at(c);
    // Water and void after the faces' strain, then the body's intrusion (void first).
    let open_strained = theta_o + dt_over_h * rate;
    let water_strained = alpha_old * open_strained;
    let intrusion = theta_o - theta_n;
    let water_taken = if intrusion > 0.0 {
        let void = (open_strained - water_strained).max(0.0);
        (intrusion - void).max(0.0)
    } else {
        alpha_old * intrusion
    };
    CutCellUpdate {
        cell: ci,
        coords: c,
        mass,
        water: water_strained - water_taken + dv,
        open_old: theta_o,
        open_new: theta_n,
        outflow_rate: rate,
        surface: new.surface_at(c),
        group: 0,
    }
}

#[inline]
fn cell_stride(n: [usize; 3], a: usize) -> usize {
    match a {
        0 => 1,
        1 => n[0],
        _ => n[0] * n[1],
    }
}
