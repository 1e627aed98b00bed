//! Collapse of a water column (dam break), n^2 = 2, against Martin & Moyce (1952)
//! ([`super::reference::martin_moyce_surge_front`], [`super::reference::martin_moyce_column_height`]).
//!
//! Column width a = 57.15 mm, height 2a, in a closed tank 8a long and 2.4a high; a thin 3D
//! grid (one cell across z) with cells of a / [`DamBreakSetup::cells_per_a`]. The floor and
//! the wall behind the column are no-slip walls by default (water is viscous and the
//! experiment had solid walls; the z sides, which stand for the unbounded span of a 2D flow,
//! are slip). Lowered sound speed (the fastest flow is about 2 m/s).
//!
//! Quantities: the surge front `Z = x / a` against `T = t sqrt(2 g / a)`, where the bottom
//! row's water fraction crosses 1/2 ([`front`]); the fronts of layers of fixed physical depth
//! ([`LAYERS`], [`front_of_layer`]); the residual column height at the wall `H = h / (2a)`
//! against `tau = t sqrt(g / a)` ([`column_height`]).
//!
//! The experiment's gate took a finite time to open, which the model's instant release does
//! not have: published VOF validations of this case (Lethe's `dam-break-2d` example,
//! `time_correction = 0.175`; interFoam validations) add the literature value
//! [`GATE_RELEASE_SHIFT`] dT = 0.175 to the simulated T before comparing the front. It is
//! not fitted here; [`Comparison`] reports the front both with and without it.
use crate::fluid::{Boundaries, BoundaryKind, Fluid, FluidConfig, SoundSpeed};
use crate::run::RunError;

use super::reference::{martin_moyce_column_height, martin_moyce_surge_front};
use super::{invalid, positive};

/// Column width a (m).
pub const A: f64 = 0.05715;
/// Gravity (m/s^2).
pub const G: f64 = 9.81;
/// Gate-release time shift added to the simulated T before comparing the surge front (-): a
/// literature value used by published VOF validations of this case, not fitted here.
pub const GATE_RELEASE_SHIFT: f64 = 0.175;
/// Layer thicknesses (m) of the alternative front definitions: a/40, a/20 and a/10
/// (1.43, 2.86 and 5.72 mm), the same physical depths on every grid.
pub const LAYERS: [f64; 3] = [A / 40.0, A / 20.0, A / 10.0];
/// The window of T over which the front is compared.
pub const FRONT_WINDOW: (f64, f64) = (1.0, 3.3);

/// Model choices of a dam-break run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamBreakSetup {
    /// Cells per column width a.
    pub cells_per_a: usize,
    /// Lowered sound speed (m/s).
    pub sound_speed: f64,
    /// Step fraction of the stable step.
    pub cfl: f64,
    /// Linear bulk viscosity b1.
    pub b1: f64,
    /// The floor without slip.
    pub no_slip_floor: bool,
    /// The wall behind the column (x = 0) without slip.
    pub no_slip_back: bool,
    /// Start from the hydrostatic pressure of the column (else from p = 0 at rho0).
    pub hydrostatic: bool,
    /// End of the run in tau = t sqrt(g / a).
    pub tau_end: f64,
}

impl Default for DamBreakSetup {
    /// The test's case: a/20 (160 x 48 x 1 cells), c = 40 m/s, step fraction 0.8, b1 = 0.06,
    /// no-slip floor and back wall, hydrostatic start, run to tau = 4.2.
    fn default() -> Self {
        DamBreakSetup {
            cells_per_a: 20,
            sound_speed: 40.0,
            cfl: 0.8,
            b1: 0.06,
            no_slip_floor: true,
            no_slip_back: true,
            hydrostatic: true,
            tau_end: 4.2,
        }
    }
}

/// The time series of one run (SI units).
#[derive(Debug, Clone, PartialEq)]
pub struct DamBreakRun {
    /// Cell size (m).
    pub h: f64,
    /// Times (s).
    pub t: Vec<f64>,
    /// Half-cell surge front (m).
    pub z: Vec<f64>,
    /// Fronts of the layers [`LAYERS`] thick (m).
    pub z_layer: [Vec<f64>; 3],
    /// Column height at the wall (m).
    pub hh: Vec<f64>,
    /// |water mass change| over the initial mass at the end.
    pub mass_drift: f64,
}

/// Runs one collapse.
pub fn run(s: &DamBreakSetup) -> Result<DamBreakRun, RunError> {
    positive("cells_per_a", s.cells_per_a as f64)?;
    positive("sound_speed", s.sound_speed)?;
    positive("tau_end", s.tau_end)?;
    if !(s.cfl > 0.0 && s.cfl <= 1.0) {
        return Err(invalid("cfl", &format!("must lie in (0, 1], got {}", s.cfl)));
    }
    let n = s.cells_per_a;
    let h = A / n as f64;
    let ny = (2.4 * n as f64).round() as usize;
    let mut cfg = FluidConfig::new([0.0, 0.0, 0.0], h, [8 * n, ny, 1]);
    cfg.boundaries = Boundaries::closed();
    if s.no_slip_floor {
        cfg.boundaries.y[0] = BoundaryKind::NoSlipWall;
    }
    if s.no_slip_back {
        cfg.boundaries.x[0] = BoundaryKind::NoSlipWall;
    }
    cfg.water.sound_speed = SoundSpeed::Lowered {
        c: s.sound_speed,
        max_flow_speed: 3.0,
    };
    cfg.cfl = s.cfl;
    cfg.bulk_viscosity = s.b1;
    let fluid = |time: f64| move |e| RunError::Fluid { time, source: e };
    let mut f = Fluid::new(cfg).map_err(fluid(0.0))?;
    f.fill_box([0.0, 0.0, 0.0], [A, 2.0 * A, h]);
    if s.hydrostatic {
        f.fill_hydrostatic().map_err(fluid(0.0))?;
    }
    let m0 = f.ledger().water_mass;
    let mut out = DamBreakRun {
        h,
        t: Vec::new(),
        z: Vec::new(),
        z_layer: [Vec::new(), Vec::new(), Vec::new()],
        hh: Vec::new(),
        mass_drift: 0.0,
    };
    let record = |f: &Fluid, out: &mut DamBreakRun| {
        out.t.push(f.time());
        out.z.push(front(f));
        for (zl, depth) in out.z_layer.iter_mut().zip(LAYERS) {
            zl.push(front_of_layer(f, depth));
        }
        out.hh.push(column_height(f));
    };
    record(&f, &mut out);
    let t_end = s.tau_end / (G / A).sqrt();
    while f.time() < t_end {
        f.step(f.stable_dt()).map_err(fluid(f.time()))?;
        record(&f, &mut out);
    }
    out.mass_drift = (f.ledger().water_mass - m0).abs() / m0;
    Ok(out)
}

/// Surge front (m): where the bottom row's water fraction crosses 1/2, interpolated
/// between cell centres.
pub fn front(f: &Fluid) -> f64 {
    let g = *f.grid();
    let fr = f.water_fraction();
    let at = |i: usize| fr[g.cell_index(i, 0, 0)];
    let mut x = 0.0;
    for i in 0..g.nx() {
        if at(i) >= 0.5 {
            let c = g.cell_centre(i, 0, 0)[0];
            x = if i + 1 < g.nx() {
                c + (at(i) - 0.5) / (at(i) - at(i + 1)).max(1e-12) * g.h
            } else {
                c
            };
            x = x.min(c + g.h);
        }
    }
    x
}

/// Front of the layer at least `depth` (m) thick: the furthest x where the water depth of
/// a cell column, `sum_j alpha h`, reaches `depth`, interpolated between cell centres.
pub fn front_of_layer(f: &Fluid, depth: f64) -> f64 {
    let g = *f.grid();
    let fr = f.water_fraction();
    let col = |i: usize| (0..g.ny()).map(|j| fr[g.cell_index(i, j, 0)]).sum::<f64>() * g.h;
    let mut x = 0.0;
    for i in 0..g.nx() {
        let d = col(i);
        if d >= depth {
            let next = if i + 1 < g.nx() { col(i + 1) } else { 0.0 };
            x = g.cell_centre(i, 0, 0)[0] + ((d - depth) / (d - next).max(1e-15)).min(1.0) * g.h;
        }
    }
    x
}

/// Height of the water column at the wall x = 0 (m): the water volume of the first cell
/// column per unit area.
pub fn column_height(f: &Fluid) -> f64 {
    let g = *f.grid();
    (0..g.ny())
        .map(|j| f.water_fraction()[g.cell_index(0, j, 0)] * g.h)
        .sum()
}

/// Linear interpolation of the series `y(t)` at `at` (clamped to the end intervals).
fn interp(t: &[f64], y: &[f64], at: f64) -> f64 {
    let i = t.partition_point(|&x| x < at).clamp(1, t.len() - 1);
    let w = (at - t[i - 1]) / (t[i] - t[i - 1]);
    y[i - 1] + w * (y[i] - y[i - 1])
}

/// One reference point of the surge front against the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontRow {
    /// Measured T.
    pub big_t: f64,
    /// Measured Z.
    pub measured: f64,
    /// Simulated half-cell front at the same T (no shift).
    pub simulated: f64,
    /// Simulated half-cell front at T - dT (the gate-release shift).
    pub shifted: f64,
    /// Simulated fronts of the layers [`LAYERS`] thick at the same T.
    pub layers: [f64; 3],
}

/// One reference point of the column height against the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightRow {
    /// Measured tau.
    pub tau: f64,
    /// Measured H.
    pub measured: f64,
    /// Simulated H.
    pub simulated: f64,
}

/// A run against the data. Front figures are over [`FRONT_WINDOW`].
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The front, point by point.
    pub front: Vec<FrontRow>,
    /// The column height, point by point (up to the end of the run).
    pub height: Vec<HeightRow>,
    /// Worst |H_sim - H_exp|.
    pub worst_h: f64,
    /// Worst |Z_sim(T - dT) - Z_exp|: the front after the gate-release shift.
    pub worst_shifted: f64,
    /// Worst Z_sim(T) - Z_exp (unshifted lead).
    pub lead: f64,
    /// Worst Z_exp - Z_sim(T) (unshifted shortfall).
    pub shortfall: f64,
    /// Worst unshifted leads of the fronts of the layers [`LAYERS`] thick.
    pub layer_lead: [f64; 3],
    /// Simulated front speed dZ/dT between T = 2 and 3.3 (unshifted).
    pub slope_sim: f64,
    /// Measured front speed dZ/dT between T = 2 and 3.3.
    pub slope_exp: f64,
    /// The run's mass drift.
    pub mass_drift: f64,
}

/// Compares a run with Martin & Moyce.
pub fn compare(r: &DamBreakRun) -> Comparison {
    let surge = martin_moyce_surge_front();
    let heights = martin_moyce_column_height();
    let in_window = |tt: f64| (FRONT_WINDOW.0..=FRONT_WINDOW.1 + 1e-9).contains(&tt);
    let t_of_big_t = |tt: f64| tt / (2.0 * G / A).sqrt();
    let z_at = |zs: &[f64], tt: f64| interp(&r.t, zs, t_of_big_t(tt)) / A;
    let t_end = r.t.last().copied().unwrap_or(0.0);
    let height: Vec<HeightRow> = heights
        .iter()
        .filter(|p| p.0 / (G / A).sqrt() <= t_end)
        .map(|&(tau, hh)| HeightRow {
            tau,
            measured: hh,
            simulated: interp(&r.t, &r.hh, tau / (G / A).sqrt()) / (2.0 * A),
        })
        .collect();
    let worst_h = height
        .iter()
        .map(|p| (p.simulated - p.measured).abs())
        .fold(0.0, f64::max);
    let front: Vec<FrontRow> = surge
        .iter()
        .map(|&(tt, z)| FrontRow {
            big_t: tt,
            measured: z,
            simulated: z_at(&r.z, tt),
            shifted: z_at(&r.z, tt - GATE_RELEASE_SHIFT),
            layers: std::array::from_fn(|k| z_at(&r.z_layer[k], tt)),
        })
        .collect();
    let window: Vec<&FrontRow> = front.iter().filter(|p| in_window(p.big_t)).collect();
    let worst = |f: &dyn Fn(&FrontRow) -> f64| window.iter().map(|p| f(p)).fold(f64::MIN, f64::max);
    let z_exp = |tt: f64| super::interpolate(&surge, tt);
    Comparison {
        worst_h,
        worst_shifted: worst(&|p| (p.shifted - p.measured).abs()),
        lead: worst(&|p| p.simulated - p.measured),
        shortfall: worst(&|p| p.measured - p.simulated),
        layer_lead: std::array::from_fn(|k| worst(&|p| p.layers[k] - p.measured)),
        slope_sim: (z_at(&r.z, 3.3) - z_at(&r.z, 2.0)) / 1.3,
        slope_exp: (z_exp(3.3) - z_exp(2.0)) / 1.3,
        mass_drift: r.mass_drift,
        front,
        height,
    }
}
