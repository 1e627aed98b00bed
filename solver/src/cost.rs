//! What a run will cost before it runs: water cells, sphere elements, time steps, peak memory
//! and the size of the stored time series, from a scenario alone, for both models. Nothing
//! here allocates in proportion to the scenario, so a scenario that would need 200 GB is
//! estimated in microseconds and can be refused before it is built.
//!
//! # CEL
//! * cells `N_c = n_x n_y n_z` exactly as [`crate::cel::setup::water_config`] counts them
//!   (`n = max(2, round(L / h))`);
//! * elements `N_e` exactly as [`crate::mesh::SphereMeshSpec::element_count`] of the half
//!   sphere (no rigid exception: a rigid sphere is meshed too);
//! * the step is the smaller of the water's and the sphere's bounds,
//!   `dt_w = cfl / ((sqrt(3) c / z + V0) / h + 6 nu / h^2)` (the water's own limit with the
//!   impact speed as the flow speed, `z = sqrt(1 + b1^2) - b1`) and
//!   `dt_s = 0.9 l / c_d` with `c_d = sqrt((K + 4/3 G0) / rho_s)` the dilatational wave speed
//!   of the instantaneous law and `l = h_s / 2` the shortest edge of the cubed sphere; steps
//!   `N_t = ceil(duration / dt)` (the scheduled duration: a run that settles stops earlier);
//! * memory `M = B_c N_c + B_e N_e + B_s N_s + M_0` with [`WATER_BYTES_PER_CELL`],
//!   [`SPHERE_BYTES_PER_ELEMENT`], [`SERIES_BYTES_PER_SAMPLE`] and [`BASE_BYTES`].
//!
//! # ROM
//! No cells, no elements; the step is the ROM's own ([`crate::rom::time_step`]); samples are
//! `duration / sample_interval` plus the flattening peaks recorded as events (two per period
//! of the n = 2 mode), memory `B_s N_s + M_0`.
//!
//! # Stored series
//! `N_s = ceil(duration / sample_interval) + 2` samples (plus the ROM's events), stored as JSON
//! at about [`STORED_BYTES_PER_SAMPLE`] each.
use serde::{Deserialize, Serialize};

use crate::material::Elastomer;
use crate::mesh::SphereMeshSpec;
use crate::scenario::{ModelKind, Scenario};

/// Bytes per water cell: six `f64` cell fields (mass, fraction, pressure, momentum pressure,
/// density, reference pressure), the state byte, two `[f64; 2]` scratch arrays, and per axis
/// one face with four `f64` (velocity, scratch velocity, force, flux) and a class byte:
/// `6*8 + 1 + 2*16 + 3*(4*8 + 1) = 180`.
pub const WATER_BYTES_PER_CELL: u64 = 180;
/// Bytes per sphere element, all its state included (nodes, quadrature points, Prony
/// variables, coupling points), an upper figure (docs/guide/service-security.md).
pub const SPHERE_BYTES_PER_ELEMENT: u64 = 4096;
/// Bytes per time-series sample while a run records and serialises it: the columns (17 f64
/// and a byte), the CEL's diagnostics (14 f64), the JSON value tree and its text.
pub const SERIES_BYTES_PER_SAMPLE: u64 = 1400;
/// Bytes per sample of the series stored as JSON (18 numbers printed in full).
pub const STORED_BYTES_PER_SAMPLE: u64 = 420;
/// Fixed memory of a run besides the above (code, the scenario, small buffers), bytes.
pub const BASE_BYTES: u64 = 32 << 20;
/// Safety factor on the summed memory (allocator slack, vector growth).
pub const MEMORY_SAFETY: f64 = 1.25;

/// What one run of a scenario will cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostEstimate {
    /// The model that runs it.
    pub model: ModelKind,
    /// Water cells (CEL; 0 for the ROM).
    pub cells: u64,
    /// Sphere elements of the half model (CEL; 0 for the ROM).
    pub elements: u64,
    /// The time step (s).
    pub time_step: f64,
    /// Steps over the scheduled duration.
    pub steps: u64,
    /// Peak memory of the run, bytes.
    pub peak_memory: u64,
    /// Samples of the recorded time series.
    pub series_samples: u64,
    /// Size of the stored time series (JSON), bytes.
    pub series_bytes: u64,
    /// The sampling interval (s) the samples follow from.
    pub sample_interval: f64,
}

/// Limits on one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostLimits {
    /// Peak memory per case, bytes.
    pub max_memory: u64,
    /// Time steps per case.
    pub max_steps: u64,
    /// Samples of a case's time series.
    pub max_series_samples: u64,
}

impl Default for CostLimits {
    /// 4 GiB per case, 2 million steps (the seed's CEL impact takes 31,000 at 6 mm water;
    /// ten times finer sampling or a 1.5 mm tank stay well inside), 50,000 samples (20 MB of
    /// stored JSON).
    fn default() -> Self {
        CostLimits {
            max_memory: 4 << 30,
            max_steps: 2_000_000,
            max_series_samples: 50_000,
        }
    }
}

impl CostLimits {
    /// The default limits with a memory budget for `slots` concurrent cases on a host with
    /// `host_memory` bytes: half of the host shared among the slots, at least 256 MiB.
    pub fn for_host(host_memory: u64, slots: usize) -> CostLimits {
        CostLimits {
            max_memory: (host_memory / 2 / slots.max(1) as u64).max(256 << 20),
            ..CostLimits::default()
        }
    }
}

/// A limit a run would exceed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{quantity}: the case needs about {estimate}; the limit is {limit} ({hint})")]
pub struct OverLimit {
    /// The scenario field that drives the quantity (`tank.mesh_size`, `duration`...).
    pub field: &'static str,
    /// The quantity (`peak memory`, `time steps`, `time-series samples`).
    pub quantity: &'static str,
    /// The estimate, readable (`230 GB`, `3.1e6 steps`).
    pub estimate: String,
    /// The limit, readable.
    pub limit: String,
    /// What to change.
    pub hint: String,
}

/// Bytes as a short decimal figure (`1.3 GB`, `950 MB`).
pub fn human_bytes(b: u64) -> String {
    let b = b as f64;
    let (v, unit) = if b >= 1e12 {
        (b / 1e12, "TB")
    } else if b >= 1e9 {
        (b / 1e9, "GB")
    } else if b >= 1e6 {
        (b / 1e6, "MB")
    } else if b >= 1e3 {
        (b / 1e3, "kB")
    } else {
        (b, "B")
    };
    if v >= 100.0 {
        format!("{v:.0} {unit}")
    } else {
        format!("{v:.2} {unit}").replace(".00 ", " ")
    }
}

/// A count as a short figure (`31,000`, `3.1e6`).
pub fn human_count(n: u64) -> String {
    if n >= 1_000_000 {
        format!("{:.2e}", n as f64)
    } else {
        n.to_string()
    }
}

fn ceil_u64(x: f64) -> u64 {
    if x.is_finite() && x > 0.0 {
        x.ceil().min(u64::MAX as f64) as u64
    } else {
        0
    }
}

/// Estimates a *validated* scenario's run (extensions are applied here).
pub fn estimate(scenario: &Scenario) -> CostEstimate {
    let s = scenario.effective();
    let base_samples = ceil_u64(s.duration / s.outputs.sample_interval).saturating_add(2);
    match s.model {
        ModelKind::Cel => {
            let cfg = crate::cel::setup::water_config(&s);
            let cells = cfg.cells.iter().fold(1u64, |a, &n| a.saturating_mul(n as u64));
            let h = cfg.cell_size;
            let c = cfg.water.sound_speed.value();
            let nu = s.water.viscosity / s.water.density;
            let b1 = cfg.bulk_viscosity;
            let z = (1.0 + b1 * b1).sqrt() - b1;
            let dt_water = cfg.cfl / ((3f64.sqrt() * c / z + s.impact.v0) / h + 6.0 * nu / (h * h));
            let mesh = SphereMeshSpec::half(s.sphere.radius, s.sphere.mesh_size);
            let elements = mesh.element_count() as u64;
            let dt_sphere = if s.sphere.rigid {
                f64::INFINITY
            } else {
                let g0 = s.sphere.shear_modulus / (1.0 - s.sphere.prony.sum_g());
                let k =
                    Elastomer::default_bulk_modulus(s.sphere.shear_modulus, &s.sphere.prony, s.sphere.poisson_ratio);
                let cd = ((k + 4.0 / 3.0 * g0) / s.sphere.density).sqrt();
                0.9 * 0.5 * s.sphere.mesh_size / cd
            };
            let time_step = dt_water.min(dt_sphere);
            let steps = ceil_u64(s.duration / time_step);
            let memory = (cells as f64) * WATER_BYTES_PER_CELL as f64
                + (elements as f64) * SPHERE_BYTES_PER_ELEMENT as f64
                + (base_samples as f64) * SERIES_BYTES_PER_SAMPLE as f64
                + BASE_BYTES as f64;
            finish(
                s.model,
                cells,
                elements,
                time_step,
                steps,
                memory,
                base_samples,
                s.outputs.sample_interval,
            )
        }
        ModelKind::Rom => {
            let closure = crate::rom::RomClosure::default();
            let d = crate::rom::dynamics::ImpactDynamics::new(&s, &closure);
            let time_step = crate::rom::time_step(&d, &closure, s.outputs.sample_interval);
            let steps = ceil_u64(s.duration / time_step);
            let events = if s.sphere.rigid {
                16
            } else {
                ceil_u64(4.0 * s.duration / d.inertia.period()).saturating_add(64)
            };
            let samples = base_samples.saturating_add(events);
            let memory = (samples as f64) * SERIES_BYTES_PER_SAMPLE as f64 + BASE_BYTES as f64;
            finish(
                s.model,
                0,
                0,
                time_step,
                steps,
                memory,
                samples,
                s.outputs.sample_interval,
            )
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    model: ModelKind,
    cells: u64,
    elements: u64,
    time_step: f64,
    steps: u64,
    memory: f64,
    samples: u64,
    sample_interval: f64,
) -> CostEstimate {
    CostEstimate {
        model,
        cells,
        elements,
        time_step,
        steps,
        peak_memory: ceil_u64(memory * MEMORY_SAFETY),
        series_samples: samples,
        series_bytes: samples.saturating_mul(STORED_BYTES_PER_SAMPLE),
        sample_interval,
    }
}

impl CostEstimate {
    /// Checks the estimate against `limits`; the error names the scenario field to change.
    pub fn check(&self, limits: &CostLimits) -> Result<(), OverLimit> {
        if self.peak_memory > limits.max_memory {
            let water = self.cells.saturating_mul(WATER_BYTES_PER_CELL);
            let sphere = self.elements.saturating_mul(SPHERE_BYTES_PER_ELEMENT);
            let (field, hint) = if water >= sphere && water >= self.series_samples * SERIES_BYTES_PER_SAMPLE {
                (
                    "tank.mesh_size",
                    format!(
                        "{} water cells; a coarser tank.mesh_size or a smaller tank",
                        human_count(self.cells)
                    ),
                )
            } else if sphere >= self.series_samples * SERIES_BYTES_PER_SAMPLE {
                (
                    "sphere.mesh_size",
                    format!(
                        "{} sphere elements; a coarser sphere.mesh_size",
                        human_count(self.elements)
                    ),
                )
            } else {
                (
                    "outputs.sample_interval",
                    format!(
                        "{} samples; a longer outputs.sample_interval",
                        human_count(self.series_samples)
                    ),
                )
            };
            return Err(OverLimit {
                field,
                quantity: "peak memory",
                estimate: human_bytes(self.peak_memory),
                limit: human_bytes(limits.max_memory),
                hint,
            });
        }
        let samples = (self.series_samples > limits.max_series_samples).then(|| OverLimit {
            field: "outputs.sample_interval",
            quantity: "time-series samples",
            estimate: format!("{} samples", human_count(self.series_samples)),
            limit: format!("{} samples", human_count(limits.max_series_samples)),
            hint: "a longer outputs.sample_interval or a shorter duration".into(),
        });
        let steps = (self.steps > limits.max_steps).then(|| OverLimit {
            field: "duration",
            quantity: "time steps",
            estimate: format!("{} steps of {:.3e} s", human_count(self.steps), self.time_step),
            limit: format!("{} steps", human_count(limits.max_steps)),
            hint: "a shorter duration, a coarser mesh or a lowered water.sound_speed".into(),
        });
        // A sampling finer than the default names the sample interval; otherwise the steps
        // (the duration) come first.
        let first = if self.sample_interval < crate::scenario::OutputSpec::default().sample_interval {
            samples.or(steps)
        } else {
            steps.or(samples)
        };
        match first {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::LagrangianBody;
    use crate::run::{RunControl, run};

    fn cel() -> Scenario {
        Scenario::default()
    }

    fn rom() -> Scenario {
        Scenario {
            model: ModelKind::Rom,
            ..Scenario::default()
        }
    }

    /// The seed case fits the default limits, with the counts the solver builds.
    #[test]
    fn the_seed_case_fits_and_counts_match_the_solver() {
        let s = cel();
        let e = estimate(&s);
        e.check(&CostLimits::default()).unwrap();
        let built = crate::cel::setup::build(&s.effective()).unwrap();
        let n = built.water.grid().n;
        assert_eq!(e.cells, (n[0] * n[1] * n[2]) as u64);
        assert_eq!(e.elements, built.body.mesh().element_count() as u64);
        assert!(e.peak_memory < 200 << 20, "{}", human_bytes(e.peak_memory));
        estimate(&rom()).check(&CostLimits::default()).unwrap();
    }

    /// The step estimate agrees with the steps a short CEL run takes (within 25 %), and bounds
    /// the ROM's (exact to the end; a run that leaves the box early takes fewer).
    #[test]
    fn steps_agree_with_short_runs() {
        let mut s = cel();
        s.duration = 2e-4;
        s.outputs.sample_interval = 1e-4;
        s.outputs.vtk = false;
        s.drop_snapshots_after_end();
        let e = estimate(&s);
        let r = run(&s, &RunControl::default()).unwrap();
        let ratio = e.steps as f64 / r.steps as f64;
        assert!(
            (0.75..=1.25).contains(&ratio),
            "estimated {} steps, ran {}",
            e.steps,
            r.steps
        );
        let mut s = rom();
        s.stop_when_settled = false;
        let e = estimate(&s);
        let r = run(&s, &RunControl::default()).unwrap();
        // The ROM's fixed step gives the steps to the end; a run that ends early (the sphere
        // leaves the water box) takes fewer: the estimate bounds it.
        assert!(r.steps <= e.steps + 1, "estimated {} steps, ran {}", e.steps, r.steps);
        assert!(r.series.time.len() as u64 <= e.series_samples);
    }

    /// The service's bombs: each is refused naming the field that drives it.
    #[test]
    fn bombs_are_over_the_limits_naming_the_field() {
        let l = CostLimits::default();
        let mut s = cel();
        s.tank.mesh_size = 0.00025;
        let err = estimate(&s).check(&l).unwrap_err();
        assert_eq!(err.field, "tank.mesh_size", "{err}");
        assert!(err.estimate.ends_with("GB"), "{err}");
        s.tank.mesh_size = 1e-4;
        assert_eq!(estimate(&s).check(&l).unwrap_err().field, "tank.mesh_size");
        let mut s = cel();
        s.duration = 10.0;
        s.outputs.snapshot_times.clear();
        assert_eq!(estimate(&s).check(&l).unwrap_err().field, "duration");
        let mut s = rom();
        s.duration = 10.0;
        s.outputs.sample_interval = 1e-7;
        let err = estimate(&s).check(&l).unwrap_err();
        assert_eq!(err.field, "outputs.sample_interval", "{err}");
        let mut s = cel();
        s.sphere.mesh_size = s.sphere.radius / 40.0;
        s.tank.mesh_size = 0.02;
        let e = estimate(&s);
        let tight = CostLimits {
            max_memory: e.peak_memory / 2,
            ..l
        };
        assert_eq!(e.check(&tight).unwrap_err().field, "sphere.mesh_size");
    }

    #[test]
    fn figures_print_readably() {
        assert_eq!(human_bytes(230_000_000_000), "230 GB");
        assert_eq!(human_bytes(1_500_000), "1.50 MB");
        assert_eq!(human_count(3_100_000), "3.10e6");
        assert_eq!(human_count(31_000), "31000");
        let l = CostLimits::for_host(24 << 30, 2);
        assert_eq!(l.max_memory, 6 << 30);
    }
}
