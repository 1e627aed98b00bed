//! Synthetic measured data: the model (possibly extended) at given conditions, plus
//! measurement noise like the seed's high-speed cameras. Used by the tests that hide an
//! effect in data and by the example data sets in `data/measured/`.
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use super::forward::{ForwardModel, scenario_for};
use super::measured::{MeasuredData, MeasuredImpact, Measurement, Observable};
use crate::metrics::Outcome;
use crate::scenario::{Extension, Scenario};

/// Standard uncertainties of the observables.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NoiseModel {
    /// Relative uncertainty of speeds (-): the seed's +-3 %.
    pub speed_rel: f64,
    /// Absolute floor of speed uncertainties (m/s), added in quadrature: a slow exit is
    /// tracked over few pixels per frame.
    pub speed_abs: f64,
    /// Relative uncertainty of times (-).
    pub time_rel: f64,
    /// Absolute floor of time uncertainties (s): a frame at a few thousand frames per second.
    pub time_abs: f64,
    /// Uncertainty of angles (deg).
    pub angle_abs: f64,
    /// Relative uncertainty of the aspect ratio (-).
    pub aspect_rel: f64,
    /// Relative standard error of the recorded V0 (-): the recorded speed is the true one
    /// times (1 + v0_rel N(0, 1)) and the file states `v0_sigma` = v0_rel x recorded V0.
    /// 0 records the true V0 and leaves `v0_sigma` blank.
    pub v0_rel: f64,
    /// Standard error of the recorded beta (deg), recorded as `beta_sigma`; 0 records the
    /// true angle and leaves `beta_sigma` blank.
    pub beta_abs: f64,
}

impl Default for NoiseModel {
    fn default() -> Self {
        Self {
            speed_rel: 0.03,
            speed_abs: 0.0,
            time_rel: 0.03,
            time_abs: 1e-4,
            angle_abs: 1.0,
            aspect_rel: 0.03,
            v0_rel: 0.0,
            beta_abs: 0.0,
        }
    }
}

impl NoiseModel {
    /// The standard uncertainty of `obs` at value `v`.
    pub fn sigma(&self, obs: Observable, v: f64) -> f64 {
        match obs {
            Observable::CollisionTime | Observable::DeformationTime => (self.time_rel * v).hypot(self.time_abs),
            Observable::ExitSpeed => (self.speed_rel * v.abs()).hypot(self.speed_abs).max(1e-3),
            Observable::ExitAngle => self.angle_abs,
            Observable::MaxAspectRatio => (self.aspect_rel * v.abs()).max(1e-3),
        }
    }
}

/// `n` impact conditions like a lab campaign: V0 uniform in [12, 40] m/s, beta uniform in
/// [10, 45] deg, three balls of 0.5, 1 and 2 times the base shear modulus.
pub fn realistic_conditions(n: usize, seed: u64, base: &Scenario) -> Vec<(f64, f64, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let v0 = rng.gen_range(12.0..40.0);
            let beta = rng.gen_range(10.0..45.0);
            let g = base.sphere.shear_modulus * [0.5, 1.0, 2.0][i % 3];
            (v0, beta, g)
        })
        .collect()
}

/// Runs the model with `truth` at every condition (v0 m/s, beta deg, G Pa) and records
/// noisy observables. Exit speed and angle of sunk spheres are left blank (the cameras lose
/// them under water), as is the deformation time of a sphere that does not deform.
pub fn synthesize(
    model: &dyn ForwardModel,
    base: &Scenario,
    conditions: &[(f64, f64, f64)],
    truth: &[Extension],
    noise: NoiseModel,
    seed: u64,
) -> MeasuredData {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let template = |k: usize, &(v0, beta, g): &(f64, f64, f64)| MeasuredImpact {
        line: k + 2,
        v0,
        beta,
        v0_sigma: None,
        beta_sigma: None,
        shear_modulus: Some(g),
        outcome: None,
        outcome_sigma: 0.05,
        values: [None; 5],
    };
    let impacts: Vec<MeasuredImpact> = conditions.iter().enumerate().map(|(k, c)| template(k, c)).collect();
    let scenarios: Vec<Scenario> = impacts.iter().map(|m| scenario_for(base, m, truth)).collect();
    let results = model.run_batch(&scenarios);
    let mut out = Vec::new();
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    for (mut m, r) in impacts.into_iter().zip(results) {
        let Ok(s) = r else { continue };
        // The recorded conditions: the true ones (which the model ran at) plus camera error.
        if noise.v0_rel > 0.0 {
            m.v0 *= 1.0 + noise.v0_rel * unit.sample(&mut rng);
            m.v0_sigma = Some(noise.v0_rel * m.v0);
        }
        if noise.beta_abs > 0.0 {
            m.beta += noise.beta_abs * unit.sample(&mut rng);
            m.beta_sigma = Some(noise.beta_abs);
        }
        m.outcome = Some(s.outcome);
        for (k, obs) in Observable::ALL.iter().enumerate() {
            let hidden = s.outcome == Outcome::Sink && matches!(obs, Observable::ExitSpeed | Observable::ExitAngle);
            if hidden {
                continue;
            }
            if let Some(v) = obs.of(&s) {
                let sigma = noise.sigma(*obs, v);
                let noisy = v + sigma * unit.sample(&mut rng);
                m.values[k] = Some(Measurement { value: noisy, sigma });
            }
        }
        out.push(m);
    }
    MeasuredData { impacts: out }
}

/// `n` impact conditions (v0 m/s, beta deg, G Pa) within 2 % of the skip threshold of the
/// model with `truth`: beta uniform in [10, 45] deg, balls of 0.5, 1 and 2 times the base
/// shear modulus in turn, V0 the threshold speed (where the outcome turns to `skip`, found by
/// bisection in [8, 45] m/s to 0.1 %) times (1 + U(-0.02, 0.02)). Draws without a threshold
/// in the range are dropped, so fewer than `n` may come back. There, a 2 % change of V0 can
/// double the exit speed: the impacts that test a likelihood's robustness.
pub fn threshold_conditions(
    model: &dyn ForwardModel,
    base: &Scenario,
    truth: &[Extension],
    n: usize,
    seed: u64,
) -> Vec<(f64, f64, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            (
                rng.gen_range(10.0..45.0),
                base.sphere.shear_modulus * [0.5, 1.0, 2.0][i % 3],
            )
        })
        .collect();
    let skips = |speeds: &[f64]| -> Vec<Option<bool>> {
        let scenarios: Vec<Scenario> = draws
            .iter()
            .zip(speeds)
            .map(|(&(beta, g), &v0)| {
                let m = MeasuredImpact {
                    line: 0,
                    v0,
                    beta,
                    v0_sigma: None,
                    beta_sigma: None,
                    shear_modulus: Some(g),
                    outcome: None,
                    outcome_sigma: 0.05,
                    values: [None; 5],
                };
                scenario_for(base, &m, truth)
            })
            .collect();
        model
            .run_batch(&scenarios)
            .into_iter()
            .map(|r| r.ok().map(|s| s.outcome == Outcome::Skip))
            .collect()
    };
    let mut lo = vec![8.0; n];
    let mut hi = vec![45.0; n];
    let at_lo = skips(&lo);
    let at_hi = skips(&hi);
    let bracketed: Vec<bool> = at_lo
        .iter()
        .zip(&at_hi)
        .map(|(a, b)| matches!((a, b), (Some(false), Some(true))))
        .collect();
    while lo.iter().zip(&hi).any(|(a, b)| b / a > 1.001) {
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| (a * b).sqrt()).collect();
        for (k, s) in skips(&mid).into_iter().enumerate() {
            match s {
                Some(true) => hi[k] = mid[k],
                _ => lo[k] = mid[k],
            }
        }
    }
    draws
        .iter()
        .enumerate()
        .filter(|(k, _)| bracketed[*k])
        .map(|(k, &(beta, g))| (hi[k] * (1.0 + rng.gen_range(-0.02..0.02)), beta, g))
        .collect()
}
