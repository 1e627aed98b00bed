//! A rigid sphere floating in still water, and held at imposed drafts.
//!
//! *Floating* ([`float`]): the sphere is lowered at [`LOWERING_SPEED`] (prescribed) to
//! [`RELEASE_HEIGHT`] R above its Archimedes position, then released at rest, and heaves
//! about its equilibrium (period 0.3 s at s = 0.5 to 0.5 s at s = 0.9, little damping in
//! the small tank). Archimedes: a sphere of specific gravity s settles with the submerged
//! volume fraction s, i.e. its lowest point `u R` below the level with `u^2 (3 - u) / 4 = s`
//! ([`archimedes_draft`]). The centre height above the far-field water level
//! ([`far_level`]) is averaged over the last full oscillation (between the last two maxima,
//! or the last two minima if those close later, of a 5-point running mean), or over the last
//! 0.2 s once the heave has died out.
//!
//! *Held* ([`held`]): the sphere is lowered to an imposed draft and held still; the coupling
//! force is compared with the hydrostatic buoyancy `rho g V_sub` and with `rho g D`, D being
//! the void volume below the far level near the sphere (the exact buoyancy of a still tank).
//!
//! The tank ([`still_tank`]): R = 25.4 mm, a 0.30 m x 0.25 m x 0.10 m half tank 0.15 m deep,
//! sound speed lowered to 15 m/s (the water is compressed to hydrostatic equilibrium at the
//! start, 0.7 % at the bottom, and the heave speeds below 0.3 m/s stay below Mach 0.02).
use crate::cel::{CelModel, CelSimulation, setup};
use crate::coupling::Coupling;
use crate::fem::LagrangianBody;
use crate::fluid::Axis;
use crate::run::RunError;
use crate::scenario::{CouplingKind, Scenario};

use super::{invalid, positive};

/// Sphere radius R of the tank (m).
pub const RADIUS: f64 = 0.0254;
/// Speed (m/s) at which the sphere is lowered into the water.
pub const LOWERING_SPEED: f64 = 0.1;
/// Height of the release above the Archimedes position, over R (-).
pub const RELEASE_HEIGHT: f64 = 0.2;
/// Water density (kg/m^3).
const RHO: f64 = 1000.0;

/// Which coupling the sphere uses: the method, and the penalty stencil's options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    /// The coupling method (the options below apply to the penalty coupling).
    pub kind: CouplingKind,
    /// The default split stencil when true, else the single-spring option
    /// ([`crate::coupling::CouplingParams::with_single_spring`]).
    pub split: bool,
    /// Stencil offset of the coupling points in cells (None: the default).
    pub sample_offset: Option<f64>,
}

impl Default for Stencil {
    fn default() -> Self {
        Stencil {
            kind: CouplingKind::default(),
            split: true,
            sample_offset: None,
        }
    }
}

/// Depth of the lowest point below the level, over R, of a floating sphere of specific
/// gravity `s`: the root in [0, 2] of `u^2 (3 - u) / 4 = s` (bisection).
pub fn archimedes_draft(s: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 2.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if cap_fraction(mid) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Submerged volume fraction `u^2 (3 - u) / 4` of a sphere whose lowest point is `u` R below
/// the level (u clamped to [0, 2]).
pub fn cap_fraction(u: f64) -> f64 {
    let u = u.clamp(0.0, 2.0);
    u * u * (3.0 - u) / 4.0
}

/// A rigid sphere of radius [`RADIUS`] and `density` (kg/m^3) at rest just touching still
/// water in a short tank, meshes of size `h` (m), lowered sound speed, no early stop and no
/// snapshots.
pub fn still_tank(h: f64, density: f64) -> Scenario {
    let mut s = Scenario::default();
    s.sphere.radius = RADIUS;
    s.sphere.rigid = true;
    s.sphere.density = density;
    s.sphere.mesh_size = h;
    s.tank.mesh_size = h;
    s.tank.length = 0.30;
    s.impact.v0 = 0.0;
    s.impact.start_x = 0.15;
    s.impact.clearance = 0.0;
    s.water.sound_speed = 15.0;
    s.stop_when_settled = false;
    s.outputs.snapshot_times.clear();
    s
}

/// The coupled simulation of `s` with the coupling `stencil`.
pub fn simulation(s: &Scenario, stencil: Stencil) -> Result<CelSimulation, RunError> {
    let mut s = s.clone();
    s.coupling.kind = stencil.kind;
    s.validate()?;
    let s = s.effective();
    let mut model: CelModel = setup::build(&s)?;
    if !stencil.split || stencil.sample_offset.is_some() {
        let mut params = *model.coupling.params();
        if !stencil.split {
            params = params.with_single_spring();
        }
        if let Some(v) = stencil.sample_offset {
            params.sample_offset = v;
        }
        let n = model.coupling.points().per_edge();
        model.coupling = Coupling::new(&model.body, n, params);
    }
    Ok(CelSimulation::new(model, s.sphere.radius))
}

/// Parameters of a floating run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatSetup {
    /// Specific gravity s of the sphere (0 < s < 1).
    pub specific_gravity: f64,
    /// R over the cell and element size.
    pub cells_per_radius: f64,
    /// The coupling stencil.
    pub stencil: Stencil,
    /// Simulated time (s).
    pub duration: f64,
    /// Relaxation time (s) of a dashpot on the heave after the release, `None` for none: the
    /// sphere's velocity decays as `exp(-dt / tau)` each step besides the water's forces. It
    /// holds no force at rest, so the equilibrium is unchanged; it damps a heave the
    /// coupling leaves ringing, whose time average is not the equilibrium (the waterplane
    /// narrows with depth: a large heave dwells on the deep side).
    pub heave_damping: Option<f64>,
}

impl Default for FloatSetup {
    /// The test's resolution: cells and elements of R/4 (6.35 mm), 1.2 s, split stencil, s = 0.5.
    fn default() -> Self {
        FloatSetup {
            specific_gravity: 0.5,
            cells_per_radius: 4.0,
            stencil: Stencil::default(),
            duration: 1.2,
            heave_damping: None,
        }
    }
}

/// What a floating run measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floating {
    /// Mean centre height above the far-field level over the averaging window (m).
    pub centre: f64,
    /// The Archimedes centre height `R (1 - u)` (m).
    pub archimedes: f64,
    /// Peak-to-peak swing of the centre height over the window (m).
    pub swing: f64,
    /// The averaging window (s): the last full oscillation, or the last 0.2 s.
    pub window: (f64, f64),
    /// True when the heave had died out (no two late maxima): the window is the last 0.2 s.
    pub damped_out: bool,
    /// Water lost through the coupling at the end, over the sphere's volume (-).
    pub leaked_fraction: f64,
}

impl std::fmt::Display for Floating {
    /// One line: centre, Archimedes, error, late swing, window, leakage.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "centre {:.2} mm, Archimedes {:.2} mm, error {:.1} % of R, late swing {:.2} mm, window {:.3}-{:.3} s{}, leaked {:.2e} V",
            self.centre * 1e3,
            self.archimedes * 1e3,
            100.0 * self.error_over_radius(),
            self.swing * 1e3,
            self.window.0,
            self.window.1,
            if self.damped_out { " (heave damped out)" } else { "" },
            self.leaked_fraction
        )
    }
}

impl Floating {
    /// |centre - Archimedes| over R.
    pub fn error_over_radius(&self) -> f64 {
        (self.centre - self.archimedes).abs() / RADIUS
    }
}

/// One line of a floating run's trace (every 50 steps after the release).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatTrace {
    /// Time (s).
    pub time: f64,
    /// Centre height above the far-field level (m).
    pub centre: f64,
    /// Vertical velocity of the centre (m/s).
    pub velocity: f64,
    /// Vertical coupling force, whole model (N).
    pub force: f64,
    /// The sphere's weight, whole model (N).
    pub weight: f64,
}

/// Lowers, releases and floats a sphere (module docs).
pub fn float(f: &FloatSetup) -> Result<Floating, RunError> {
    float_traced(f, |_| {})
}

/// [`float`], with `trace` seeing a line every 50 steps after the release.
pub fn float_traced(f: &FloatSetup, mut trace: impl FnMut(&FloatTrace)) -> Result<Floating, RunError> {
    let sg = f.specific_gravity;
    if !(sg > 0.0 && sg < 1.0) {
        return Err(invalid(
            "specific_gravity",
            &format!("must lie in (0, 1) to float, got {sg}"),
        ));
    }
    positive("cells_per_radius", f.cells_per_radius)?;
    if let Some(tau) = f.heave_damping {
        positive("heave_damping", tau)?;
    }
    if f.duration.is_nan() || f.duration <= 0.6 {
        return Err(invalid("duration", &format!("must exceed 0.6 s, got {}", f.duration)));
    }
    let mut s = still_tank(RADIUS / f.cells_per_radius, RHO * sg);
    s.duration = f.duration;
    let mut sim = simulation(&s, f.stencil)?;
    let release_y = RADIUS * (1.0 - archimedes_draft(sg)) + RELEASE_HEIGHT * RADIUS;
    let release_t = (RADIUS - release_y) / LOWERING_SPEED;
    let mut history: Vec<(f64, f64)> = Vec::new();
    while sim.time() < s.duration {
        let lowering = sim.time() < release_t;
        if lowering {
            let c = sim.body().metrics().centre_of_mass;
            sim.body_mut()
                .set_rigid_velocity([0.0, -LOWERING_SPEED, 0.0], [0.0; 3], c)
                .map_err(|e| RunError::Fem {
                    time: sim.time(),
                    source: e,
                })?;
        }
        let dt_max = if lowering {
            release_t - sim.time()
        } else {
            s.duration - sim.time()
        };
        let dt = sim.step(dt_max)?;
        if let (false, Some(tau)) = (lowering, f.heave_damping) {
            let m = sim.body().metrics();
            let decay = (-dt / tau).exp();
            sim.body_mut()
                .set_rigid_velocity(m.velocity.map(|v| v * decay), m.angular_velocity, m.centre_of_mass)
                .map_err(|e| RunError::Fem {
                    time: sim.time(),
                    source: e,
                })?;
        }
        if !lowering && sim.steps().is_multiple_of(5) {
            history.push((sim.time(), sim.body().metrics().centre_of_mass[1] - far_level(&sim)));
        }
        if !lowering && sim.steps().is_multiple_of(50) {
            let m = sim.body().metrics();
            trace(&FloatTrace {
                time: sim.time(),
                centre: m.centre_of_mass[1] - far_level(&sim),
                velocity: m.velocity[1],
                force: sim.coupling_force()[1],
                weight: m.mass * s.gravity,
            });
        }
    }
    let smooth: Vec<f64> = (0..history.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 3).min(history.len()));
            history[a..b].iter().map(|p| p.1).sum::<f64>() / (b - a) as f64
        })
        .collect();
    // Indices of the running mean's maxima (`sign = 1`) or minima (`sign = -1`) after the
    // release's transient.
    let extrema = |sign: f64| -> Vec<usize> {
        (1..smooth.len().saturating_sub(1))
            .filter(|&i| {
                sign * (smooth[i] - smooth[i - 1]) > 0.0
                    && sign * (smooth[i] - smooth[i + 1]) >= 0.0
                    && history[i].0 > release_t + 0.3
            })
            .collect()
    };
    let (maxima, minima) = (extrema(1.0), extrema(-1.0));
    // The last full oscillation: between the last two maxima, or minima if those end later.
    let last_pair = |e: &[usize]| (e.len() >= 2).then(|| (e[e.len() - 2], e[e.len() - 1]));
    let period = match (last_pair(&maxima), last_pair(&minima)) {
        (Some(a), Some(b)) => Some(if b.1 > a.1 { b } else { a }),
        (a, b) => a.or(b),
    };
    let (window, damped_out): (&[(f64, f64)], bool) = if let Some((a, b)) = period {
        (&history[a..b], false)
    } else {
        let start = history.iter().position(|p| p.0 > s.duration - 0.2).unwrap_or(0);
        (&history[start..], true)
    };
    let mean = window.iter().map(|p| p.1).sum::<f64>() / window.len() as f64;
    let (lo, hi) = window
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, p| (m.0.min(p.1), m.1.max(p.1)));
    let volume = sim.body().metrics().mass / s.sphere.density;
    Ok(Floating {
        centre: mean,
        archimedes: RADIUS * (1.0 - archimedes_draft(sg)),
        swing: hi - lo,
        window: (window[0].0, window[window.len() - 1].0),
        damped_out,
        leaked_fraction: sim.mirror() * sim.leaked_mass() / RHO / volume,
    })
}

/// The water level far from the sphere (m): the water column height (sum of volume
/// fractions times h) averaged over the columns more than 3 R from the sphere's axis. The
/// sphere displaces water and the level of a finite tank rises by up to 0.9 mm (4 % of R),
/// so drafts are measured from this level, not from y = 0.
pub fn far_level(sim: &CelSimulation) -> f64 {
    let w = sim.water();
    let g = *w.grid();
    let x0 = sim.body().metrics().centre_of_mass[0];
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..g.n[2] {
        for i in 0..g.n[0] {
            let x = g.cell_centre(i, 0, k)[0];
            if (x - x0).abs() < 3.0 * RADIUS {
                continue;
            }
            let col: f64 = (0..g.n[1]).map(|j| w.water_fraction()[g.cell_index(i, j, k)]).sum();
            sum += g.origin[1] + col * g.h;
            n += 1;
        }
    }
    sum / n as f64
}

/// Parameters of a held-sphere run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldSetup {
    /// Imposed depth of the lowest point below y = 0, over R.
    pub draft: f64,
    /// R over the cell and element size.
    pub cells_per_radius: f64,
    /// Time held still after the lowering (s); the last 0.3 s are averaged.
    pub hold: f64,
    /// The coupling stencil.
    pub stencil: Stencil,
}

impl Default for HeldSetup {
    fn default() -> Self {
        HeldSetup {
            draft: 1.0,
            cells_per_radius: 4.0,
            hold: 0.6,
            stencil: Stencil::default(),
        }
    }
}

/// One line of a held run's trace (every 50 steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldTrace {
    /// Time (s).
    pub time: f64,
    /// Centre height (m).
    pub centre: f64,
    /// Far-field level (m).
    pub level: f64,
    /// Vertical coupling force, whole model (N).
    pub force: f64,
    /// Force on the tank bottom minus the water's weight, whole model (N).
    pub bottom_minus_weight: f64,
    /// g times the mass deficit of the columns near the sphere (N).
    pub deficit_weight: f64,
    /// Water lost through the coupling, whole model (kg).
    pub leaked: f64,
    /// Wet coupling points.
    pub wet_points: usize,
}

/// The averages of a held run over its last 0.3 s.
#[derive(Debug, Clone, PartialEq)]
pub struct Held {
    /// Mean vertical coupling force (N), and over the last 0.15 s.
    pub force: f64,
    /// Mean vertical coupling force over the last 0.15 s (N).
    pub force_late: f64,
    /// Mean submerged volume `V cap_fraction(u)` from the far level (m^3).
    pub submerged: f64,
    /// The sphere's volume V (m^3).
    pub volume: f64,
    /// Mean void volume D below the far level within 3 R of the axis (m^3).
    pub void: f64,
    /// Mean water lost through the coupling (m^3).
    pub leaked: f64,
    /// Mean force on the bottom minus the water's weight (N).
    pub bottom_minus_weight: f64,
    /// Mean g times the mass deficit of the near columns (N).
    pub deficit_weight: f64,
    /// `rho g` (N/m^3).
    pub rho_g: f64,
    /// Vertical force of the wet points by band of 0.25 R below the level (from -0.5 R):
    /// `(top of band over R, penalty force, hydrostatic force)` (N).
    pub bands: Vec<(f64, f64, f64)>,
    /// Water inside the ball at the end, over V, by band of 0.25 R of height from the centre
    /// (from -1.25 R): `(bottom of band over R, fraction)`.
    pub inside: Vec<(f64, f64)>,
    /// Water in the cells wholly above the level near the ball at the end, over V.
    pub above_level: f64,
}

impl Held {
    /// `Fy / (rho g V_sub)`.
    pub fn buoyancy_ratio(&self) -> f64 {
        self.force / (self.rho_g * self.submerged)
    }
    /// `rho g D / Fy`.
    pub fn void_ratio(&self) -> f64 {
        self.rho_g * self.void / self.force
    }
}

/// Lowers a sphere of specific gravity 0.9 to `draft` and holds it there (module docs);
/// `trace` sees a line every 50 steps.
pub fn held(h: &HeldSetup, mut trace: impl FnMut(&HeldTrace)) -> Result<Held, RunError> {
    positive("draft", h.draft)?;
    positive("cells_per_radius", h.cells_per_radius)?;
    if h.hold.is_nan() || h.hold <= 0.3 {
        return Err(invalid(
            "hold",
            &format!("must exceed the 0.3 s averaged, got {}", h.hold),
        ));
    }
    let density = 900.0;
    let s = still_tank(RADIUS / h.cells_per_radius, density);
    let mut sim = simulation(&s, h.stencil)?;
    let rho_g = RHO * s.gravity;
    let volume = sim.body().metrics().mass / density;
    let release_t = h.draft * RADIUS / LOWERING_SPEED;
    let end = release_t + h.hold;
    let (mut n, mut fy, mut vsub, mut void, mut leak) = (0usize, 0.0, 0.0, 0.0, 0.0);
    let (mut bal, mut deficit, mut fy_late, mut n_late) = (0.0, 0.0, 0.0, 0usize);
    let mut band = [[0.0f64; 2]; 12];
    while sim.time() < end {
        let c = sim.body().metrics().centre_of_mass;
        let lowering = sim.time() < release_t;
        let v = if lowering { -LOWERING_SPEED } else { 0.0 };
        sim.body_mut()
            .set_rigid_velocity([0.0, v, 0.0], [0.0; 3], c)
            .map_err(|e| RunError::Fem {
                time: sim.time(),
                source: e,
            })?;
        let dt_max = if lowering {
            release_t - sim.time()
        } else {
            end - sim.time()
        };
        sim.step(dt_max)?;
        let balance = |sim: &CelSimulation| {
            let w = sim.water();
            sim.mirror() * (w.wall_force(Axis::Y, false) - w.ledger().water_mass * s.gravity)
        };
        if sim.steps().is_multiple_of(50) {
            trace(&HeldTrace {
                time: sim.time(),
                centre: sim.body().metrics().centre_of_mass[1],
                level: far_level(&sim),
                force: sim.coupling_force()[1],
                bottom_minus_weight: balance(&sim),
                deficit_weight: mass_deficit(&sim) * s.gravity,
                leaked: sim.mirror() * sim.leaked_mass(),
                wet_points: sim.coupling().ledger().wet_points,
            });
        }
        if sim.time() > end - 0.3 && sim.steps().is_multiple_of(5) {
            let level = far_level(&sim);
            let yc = sim.body().metrics().centre_of_mass[1];
            let depth = (level - (yc - RADIUS)) / RADIUS;
            n += 1;
            fy += sim.coupling_force()[1];
            vsub += volume * cap_fraction(depth);
            void += void_volume(&sim, level);
            leak += sim.mirror() * sim.leaked_mass() / RHO;
            bal += balance(&sim);
            deficit += mass_deficit(&sim) * s.gravity;
            if sim.time() > end - 0.15 {
                fy_late += sim.coupling_force()[1];
                n_late += 1;
            }
            // Wet points' normal pressure k d / A against the hydrostatic rho g (level - y).
            let cp = sim.coupling();
            let law = cp.params().law;
            for p in 0..cp.points().len() {
                if !cp.is_wet(p) {
                    continue;
                }
                let g = cp.point_state(p);
                let below = (level - g.position[1]) / RADIUS;
                let b = ((below + 0.5) / 0.25).floor();
                if (0.0..12.0).contains(&b) {
                    let pk = law.stiffness(g.area) * cp.depth(p) / g.area;
                    band[b as usize][0] += pk * g.area * (-g.normal[1]);
                    band[b as usize][1] += rho_g * (level - g.position[1]).max(0.0) * g.area * (-g.normal[1]);
                }
            }
        }
    }
    let nf = n.max(1) as f64;
    let (inside, above) = excess_water(&sim, far_level(&sim));
    Ok(Held {
        force: fy / nf,
        force_late: fy_late / n_late.max(1) as f64,
        submerged: vsub / nf,
        volume,
        void: void / nf,
        leaked: leak / nf,
        bottom_minus_weight: bal / nf,
        deficit_weight: deficit / nf,
        rho_g,
        bands: band
            .iter()
            .enumerate()
            .map(|(b, v)| (0.25 * b as f64 - 0.5, v[0] / nf, v[1] / nf))
            .collect(),
        inside: inside
            .iter()
            .enumerate()
            .map(|(b, v)| (0.25 * b as f64 - 1.25, v / volume))
            .collect(),
        above_level: above / volume,
    })
}

/// Water volume (m^3, whole model) in excess of each cell's part outside the sphere (exact
/// ball of radius R at the body's centre; overlap by 6^3 sub-points), by bands of 0.25 R of
/// height relative to the centre (from -1.25 R), and the water above `level` outside the ball.
fn excess_water(sim: &CelSimulation, level: f64) -> ([f64; 10], f64) {
    let w = sim.water();
    let g = *w.grid();
    let c = sim.body().metrics().centre_of_mass;
    let r = RADIUS;
    let mut bands = [0.0; 10];
    let mut above = 0.0;
    let ns = 6;
    let lo = |a: usize, v: f64| (((v - g.origin[a]) / g.h).floor().max(0.0) as usize).min(g.n[a]);
    for k in 0..lo(2, c[2] + 1.5 * r) {
        for j in lo(1, c[1] - 1.5 * r)..lo(1, c[1] + 1.5 * r) {
            for i in lo(0, c[0] - 1.5 * r)..lo(0, c[0] + 1.5 * r) {
                let cc = g.cell_centre(i, j, k);
                let mut inside = 0usize;
                for a in 0..ns {
                    for b in 0..ns {
                        for d in 0..ns {
                            let off = |t: usize| ((t as f64 + 0.5) / ns as f64 - 0.5) * g.h;
                            let p = [cc[0] + off(a) - c[0], cc[1] + off(b) - c[1], cc[2] + off(d) - c[2]];
                            if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < r * r {
                                inside += 1;
                            }
                        }
                    }
                }
                let phi = inside as f64 / (ns * ns * ns) as f64;
                let alpha = w.water_fraction()[g.cell_index(i, j, k)];
                let v = g.h * g.h * g.h * 2.0;
                let ex = (alpha - (1.0 - phi)).max(0.0) * v;
                let band = (((cc[1] - c[1]) / r + 1.25) / 0.25).floor();
                if (0.0..10.0).contains(&band) {
                    bands[band as usize] += ex;
                }
                if cc[1] - 0.5 * g.h > level && phi < 1.0 {
                    above += alpha * v;
                }
            }
        }
    }
    (bands, above)
}

/// The water mass (kg, whole model) missing from the columns within 3 R of the sphere's axis
/// against the mean far column; g times it is the buoyancy of a still tank.
fn mass_deficit(sim: &CelSimulation) -> f64 {
    let w = sim.water();
    let g = *w.grid();
    let x0 = sim.body().metrics().centre_of_mass[0];
    let (mut far, mut nfar, mut near, mut nnear) = (0.0, 0usize, 0.0, 0usize);
    for k in 0..g.n[2] {
        for i in 0..g.n[0] {
            let c = g.cell_centre(i, 0, k);
            let col: f64 = (0..g.n[1]).map(|j| w.mass()[g.cell_index(i, j, k)]).sum();
            if (c[0] - x0).abs() >= 3.0 * RADIUS {
                far += col;
                nfar += 1;
            } else if (c[0] - x0).hypot(c[2]) < 3.0 * RADIUS {
                near += col;
                nnear += 1;
            }
        }
    }
    2.0 * (far / nfar as f64 * nnear as f64 - near)
}

/// The void volume (m^3, whole model) below `level` (m) in the columns within 3 R of the
/// sphere's axis: the sum of `(level - water column height) h^2`.
fn void_volume(sim: &CelSimulation, level: f64) -> f64 {
    let w = sim.water();
    let g = *w.grid();
    let x0 = sim.body().metrics().centre_of_mass[0];
    let mut sum = 0.0;
    for k in 0..g.n[2] {
        for i in 0..g.n[0] {
            let c = g.cell_centre(i, 0, k);
            if (c[0] - x0).hypot(c[2]) >= 3.0 * RADIUS {
                continue;
            }
            let col: f64 = (0..g.n[1]).map(|j| w.water_fraction()[g.cell_index(i, j, k)]).sum();
            sum += (level - (g.origin[1] + col * g.h)) * g.h * g.h;
        }
    }
    2.0 * sum
}
