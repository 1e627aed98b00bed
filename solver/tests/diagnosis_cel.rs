//! Diagnosis with the coupled (CEL) model at coarse resolution: a speed bias hidden in synthetic impacts made with
//! the CEL itself must be named and its scale recovered; noise alone must name nothing.
//!
//! The base scenario is the cheapest CEL impact that still has the physics: 12.5 mm sphere
//! and water meshes, sound speed lowered to 300 m/s (>= 10 V0 for every true speed here),
//! 15 ms simulated with the early stop when the outcome is settled, samples every 0.2 ms:
//! 0.3-1.4 s of wall time per impact on this machine. At that resolution a soft ball's
//! elements invert above about 15 m/s (the seed's 89 kPa ball fails at 22 m/s, 10 deg; the
//! half-modulus ball at 18 m/s), so the balls here are 2 and 3 times the seed modulus
//! (178 and 268 kPa, both run at 26 m/s, 10-40 deg), and the recorded V0 is drawn in
//! [15, 22] m/s, beta in [8, 20] deg: quick skips, whose exit speed and collision time both
//! carry the speed (at 25-40 deg the contact lasts to the end of the 15 ms run, so the
//! collision time says nothing, and the exit speed alone moves by about 2 sigma for a 5 %
//! bias; see the probe test below): every true speed a candidate can propose
//! (recorded / scale, scale in the search range [0.85, 1.15]) stays below 26 m/s.
//!
//! 8 impacts with camera-like noise (3 % on speeds and times with a 0.1 ms floor, 1 deg on
//! angles, 3 % on the aspect ratio), two candidates (`impact_speed_bias`, and
//! `strain_stiffening` as the competitor), 2 folds (half the refits of 4; the held-out
//! comparison still runs on every impact), a reduced fitting effort (a 7-point grid,
//! patience 2; refits patience 1), the CEL's larger finite-difference step
//! ([`CEL_FD_STEP`]: with the ROM's 0.02 the Jacobian of a coarse CEL run is numerical noise
//! and the fit stalls at the grid point next to the baseline, measured: a hidden scale 0.957
//! fitted as 1.001 +- 0.0006), and the forward runs through [`CachedForward`] so that a
//! scenario asked for again is not run again. Measured on the way (2 cores under load): with 6
//! impacts at beta 10-40 deg and a drawn scale of 0.957, the fit found 0.970 +- 0.006 but
//! dBIC only 8.3 (the rule needs 10); with 8 impacts at 10-30 deg and scale 0.948, 0.979 +-
//! 0.007 and dBIC 8.5 (collision times capped by the run's end); hence 8 impacts at the
//! quick-skip angles 8-20 deg and |scale - 1| >= 0.05.
//!
//! Tolerance on the recovered scale: within 25 % of the effect size |scale - 1| or 3 standard
//! errors, whichever is larger, as in `diagnosis_rom.rs`; the standard error itself must be
//! below 0.02 (so the 3-sigma branch cannot excuse a fit that pins down nothing).
//!
//! Both draws share the recorded conditions (drawn with seed 4242) and one cached forward
//! model, and run one after the other: the null draw's synthesis is the baseline at those
//! conditions, and the baseline and every grid point of the two candidates are the same runs
//! in both diagnoses, so the second finds them computed. Each batch still uses every core.
//!
//! Run: `cargo test -p ricochet-solver --release --test diagnosis_cel -- --nocapture`.
use std::sync::{LazyLock, Mutex};

use rand::{Rng, SeedableRng};
use ricochet_solver::diagnosis::{
    CEL_FD_STEP, CachedForward, DiagnoseOptions, Diagnosis, ErrorModel, FitEffort, LocalForward, NoiseModel, diagnose,
    synthesize,
};
use ricochet_solver::material::elastomer::SEED_NEO_HOOKEAN_MU;
use ricochet_solver::scenario::{Extension, ModelKind, Scenario};

const IMPACTS: usize = 8;

/// The seed of the recorded conditions, the same for every draw.
const CONDITIONS_SEED: u64 = 4242;

/// The forward model of every draw, with its cache.
static MODEL: LazyLock<CachedForward<LocalForward>> = LazyLock::new(|| CachedForward::new(LocalForward::default()));

/// Held by a draw while it runs, so that the draws run in turn and the later one reuses the
/// earlier one's runs.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The coarse CEL scenario (see the module docs).
fn base() -> Scenario {
    let mut s = Scenario {
        model: ModelKind::Cel,
        ..Default::default()
    };
    s.sphere.mesh_size = 0.0125;
    s.tank.mesh_size = 0.0125;
    s.water.sound_speed = 300.0;
    s.duration = 0.015;
    s.stop_when_settled = true;
    s.outputs.sample_interval = 2e-4;
    s.outputs.snapshot_times.clear();
    s.outputs.vtk = false;
    s
}

/// Recorded conditions (V0 m/s, beta deg, G Pa): V0 in [15, 22], beta in [8, 20], balls of 2
/// and 3 times the seed modulus in turn.
fn conditions(seed: u64) -> Vec<(f64, f64, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..IMPACTS)
        .map(|i| {
            let v0 = rng.gen_range(15.0..22.0);
            let beta = rng.gen_range(8.0..20.0);
            (v0, beta, SEED_NEO_HOOKEAN_MU * [2.0, 3.0][i % 2])
        })
        .collect()
}

fn options() -> DiagnoseOptions {
    let mut o = DiagnoseOptions::for_model(ModelKind::Cel);
    o.candidates = vec!["impact_speed_bias".into(), "strain_stiffening".into()];
    o.folds = 2;
    o.effort = FitEffort {
        grid_per_parameter: 4,
        starts: 1,
        patience: 2,
        fd_step: CEL_FD_STEP,
    };
    o.refit_effort = FitEffort {
        grid_per_parameter: 0,
        starts: 1,
        patience: 1,
        fd_step: CEL_FD_STEP,
    };
    // The synthetic CEL data records V0 exactly, and the budget has no room for the sigma
    // points (4 coarse CEL runs per impact) or a second selection step.
    // With Gaussian errors too, this is the diagnosis this test has always measured.
    o.condition_errors = false;
    o.max_causes = 1;
    o.errors = ErrorModel::Gaussian;
    o
}

/// Synthesizes the data with `truth` hidden (noise drawn with `seed`) at the shared
/// conditions, diagnoses it with the baseline CEL, prints the figures.
fn run_case(label: &str, truth: Option<Extension>, seed: u64) -> Diagnosis {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let started = std::time::Instant::now();
    let base = base();
    let model = &*MODEL;
    let (requested, computed) = (model.requested(), model.computed());
    let data = synthesize(
        model,
        &base,
        &conditions(CONDITIONS_SEED),
        truth.as_slice(),
        NoiseModel::default(),
        seed ^ 0x5eed,
    );
    assert_eq!(data.impacts.len(), IMPACTS, "a synthetic CEL impact failed");
    let synth_time = started.elapsed().as_secs_f64();
    let d = diagnose(model, &base, &data, &options()).expect("diagnosis runs");
    println!(
        "{label} (seed {seed}): truth {truth:?} -> {}\n  dBIC {:?}\n  held-out RMS {:.2} -> {:.2} sigma; \
         {} forward runs asked, {} computed (synthesis included; the rest were in the cache); \
         synthesis {synth_time:.1} s, total {:.1} s",
        d.verdict,
        d.candidates
            .iter()
            .map(|c| format!(
                "{} {:.1} ({})",
                c.name,
                c.delta_bic,
                c.parameters
                    .iter()
                    .map(|p| format!("{} = {:.4} +- {:.4}", p.name, p.value, p.sigma))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .collect::<Vec<_>>(),
        d.gain.before,
        d.gain.after,
        model.requested() - requested,
        model.computed() - computed,
        started.elapsed().as_secs_f64()
    );
    d
}

/// A speed bias drawn from a seeded random draw (scale in [0.92, 0.95] or [1.05, 1.08]) is
/// named, its scale recovered, and the held-out error falls.
#[test]
fn cel_speed_bias_is_found() {
    let seed = 4242;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let s = rng.gen_range(0.05..0.08);
    let scale = if rng.gen_bool(0.5) { 1.0 + s } else { 1.0 - s };
    let d = run_case("hidden speed bias", Some(Extension::ImpactSpeedBias { scale }), seed);
    assert_eq!(d.cause.as_deref(), Some("impact_speed_bias"), "verdict: {}", d.verdict);
    let p = &d.parameters[0];
    assert_eq!(p.name, "scale");
    assert!(
        p.sigma.is_finite() && p.sigma < 0.02,
        "scale not pinned down: sigma {}",
        p.sigma
    );
    let tol = (0.25 * (scale - 1.0).abs()).max(3.0 * p.sigma);
    assert!(
        (p.value - scale).abs() <= tol,
        "fitted scale {:.4} vs truth {scale:.4} (tolerance {tol:.4})",
        p.value
    );
    assert!(
        d.gain.after < d.gain.before,
        "no held-out gain: {} -> {}",
        d.gain.before,
        d.gain.after
    );
}

/// Noise only: nothing may be named.
#[test]
fn cel_noise_names_nothing() {
    let d = run_case("null", None, 4343);
    assert_eq!(d.cause, None, "a cause named in data with no effect: {}", d.verdict);
}

/// Probe (not a check): the CEL's observables at the first conditions with and without the
/// drawn speed bias, and the data synthesized there.
#[test]
#[ignore = "a probe that prints the model's sensitivity; run with --ignored --nocapture"]
fn probe_speed_bias_sensitivity() {
    use ricochet_solver::diagnosis::{ForwardModel, Observable, scenario_for};
    let base = base();
    let model = LocalForward::default();
    let data = synthesize(
        &model,
        &base,
        &conditions(4242),
        &[Extension::ImpactSpeedBias { scale: 0.9476 }],
        NoiseModel::default(),
        4242 ^ 0x5eed,
    );
    for m in &data.impacts {
        let runs = model.run_batch(&[
            scenario_for(&base, m, &[]),
            scenario_for(&base, m, &[Extension::ImpactSpeedBias { scale: 0.9476 }]),
        ]);
        println!(
            "V0 {:.2} beta {:.1} G {:?} outcome {:?}",
            m.v0, m.beta, m.shear_modulus, m.outcome
        );
        for (k, obs) in Observable::ALL.iter().enumerate() {
            let f = |r: &Result<ricochet_solver::metrics::Summary, _>| r.as_ref().ok().and_then(|s| obs.of(s));
            println!(
                "  {:<18} data {:?} baseline {:?} truth {:?}",
                obs.name(),
                m.values[k].map(|v| (v.value, v.sigma)),
                f(&runs[0]),
                f(&runs[1])
            );
        }
    }
}
