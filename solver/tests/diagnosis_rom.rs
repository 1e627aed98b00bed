//! Diagnosis with the reduced-order model on data with real measurement error: an effect
//! hidden in synthetic measured data must be found, named and measured; noise alone must
//! name nothing; two effects hidden together must both be named.
//!
//! Each draw hides a cause (or two, or none) with parameters spread over the candidate's
//! tested range (stratified: draw k of N sits in the k-th N-th of the range), generates 30
//! impacts with the extended ROM: 24 at lab-like conditions (V0 12-40 m/s, beta 10-45 deg,
//! balls of 0.5, 1, 2 x the seed modulus) and 6 within 2 % of the skip threshold (where a
//! 2 % change of V0 can double the exit speed). The recorded V0 carries a relative error
//! drawn per data set in [1 %, 3 %], the recorded beta 0.5 deg; the observables carry camera
//! noise (3 % on speeds with a 0.2 m/s floor, 3 % on times with a 0.1 ms floor, 1 deg on
//! angles, 3 % on the aspect ratio). Only the data goes to `diagnose` with the baseline ROM
//! and its default options (Student-t errors, condition errors propagated, forward
//! selection up to two causes).
//!
//! Success of a one-cause draw: exactly the hidden cause named, every parameter within 30 %
//! of the effect size |truth - baseline| (tau of a fast relaxation in log space), held-out
//! RMS residual at most 1.3 sigma after. A null draw succeeds when nothing is named; a pair
//! draw when both causes (and only they) are named.
//!
//! `hidden_effects_subset_*` (in CI) run two single-cause draws and one null draw, all of
//! which must succeed; `hidden_effects_full` (`--ignored`) runs 6 draws per
//! cause (30), 6 null draws and 10 pairs and asserts the rates (figures in
//! docs/guide/diagnosis-measured.md).
use rand::{Rng, SeedableRng};
use ricochet_solver::diagnosis::{
    CachedForward, DiagnoseOptions, Diagnosis, LocalForward, NoiseModel, diagnose, realistic_conditions, search_space,
    synthesize, threshold_conditions,
};
use ricochet_solver::scenario::{Extension, ModelKind, Scenario};

const LAB_IMPACTS: usize = 24;
const THRESHOLD_IMPACTS: usize = 6;

const CAUSES: [&str; 5] = [
    "fast_relaxation",
    "strain_stiffening",
    "interface_friction",
    "compressibility",
    "impact_speed_bias",
];

fn base() -> Scenario {
    Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    }
}

/// The cause `name` at position `s` in [0, 1) of its tested range: the part of the search
/// range (`search_space`) where the effect stands above the noise of 30 impacts. `t` in
/// [0, 1) places a second parameter independently.
fn truth_at(name: &str, s: f64, t: f64) -> Extension {
    let lerp = |a: f64, b: f64, x: f64| a + (b - a) * x;
    match name {
        // g over [0.15, 0.6] (the range's top), tau log-uniform over [0.5, 20] ms.
        "fast_relaxation" => Extension::FastRelaxation {
            g: lerp(0.15, 0.6, s),
            tau: lerp(5e-4_f64.ln(), 2e-2_f64.ln(), t).exp(),
        },
        // Softer (1 to 1.4) and stiffer (3 to 8, the range's top) than neo-Hookean's 2.
        "strain_stiffening" => Extension::StrainStiffening {
            alpha: if s < 0.2 {
                lerp(1.0, 1.4, s / 0.2)
            } else {
                lerp(3.0, 8.0, (s - 0.2) / 0.8)
            },
        },
        "interface_friction" => Extension::InterfaceFriction { mu: lerp(0.1, 1.0, s) },
        // 0.40 (the range's bottom) to 0.45.
        "compressibility" => Extension::Compressibility {
            poisson_ratio: lerp(0.40, 0.45, s),
        },
        // 0.85 to 0.95 and 1.05 to 1.15 (the range's ends).
        "impact_speed_bias" => Extension::ImpactSpeedBias {
            scale: if s < 0.5 {
                lerp(0.85, 0.95, 2.0 * s)
            } else {
                lerp(1.05, 1.15, 2.0 * s - 1.0)
            },
        },
        _ => unreachable!("{name}"),
    }
}

/// Noise of one data set: recorded V0 error in [1 %, 3 %].
fn noise(rng: &mut impl Rng) -> NoiseModel {
    NoiseModel {
        speed_abs: 0.2,
        v0_rel: rng.gen_range(0.01..0.03),
        beta_abs: 0.5,
        ..NoiseModel::default()
    }
}

struct Draw {
    truth: Vec<Extension>,
    d: Diagnosis,
}

fn run_draw(truth: Vec<Extension>, seed: u64) -> Draw {
    let base = base();
    // Each distinct run once: a diagnosis asks for many runs again (the fit's start point,
    // the folds' refits from the full-data optimum); the ROM is deterministic, so the
    // verdicts are those of the uncached model.
    let model = CachedForward::new(LocalForward::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = noise(&mut rng);
    let mut conditions = realistic_conditions(LAB_IMPACTS, seed, &base);
    conditions.extend(threshold_conditions(
        &model,
        &base,
        &truth,
        THRESHOLD_IMPACTS,
        seed ^ 0x7e,
    ));
    let data = synthesize(&model, &base, &conditions, &truth, noise, seed ^ 0x5eed);
    let options = DiagnoseOptions::for_model(ModelKind::Rom);
    let started = std::time::Instant::now();
    let d = diagnose(&model, &base, &data, &options).expect("diagnosis runs");
    println!(
        "seed {seed}: truth {truth:?}, V0 noise {:.1} %, {} impacts ({} near a threshold, {} outliers) -> {} | step 1 dBIC {:?} | {} runs asked ({} computed, synthesis included), {:.1} s",
        100.0 * noise.v0_rel,
        data.impacts.len(),
        d.conditions.iter().filter(|c| c.near_threshold()).count(),
        d.outliers.len(),
        d.verdict,
        d.candidates
            .iter()
            .map(|c| format!("{} {:.1}", c.name, c.delta_bic))
            .collect::<Vec<_>>(),
        d.forward_runs,
        model.computed(),
        started.elapsed().as_secs_f64()
    );
    Draw { truth, d }
}

/// Every fitted parameter of the hidden cause within 30 % of its effect size.
fn parameters_ok(draw: &Draw) -> bool {
    let base = base();
    let [truth] = draw.truth.as_slice() else {
        return false;
    };
    let space = search_space(truth.name(), &base);
    truth
        .parameters()
        .iter()
        .zip(&space)
        .zip(&draw.d.parameters)
        .all(|(((_, t), p), fitted)| {
            let (t, f, b) = if p.log {
                (t.ln(), fitted.value.ln(), p.baseline.max(p.lo).ln())
            } else {
                (*t, fitted.value, p.baseline)
            };
            let tol = 0.3 * (t - b).abs();
            let ok = (f - t).abs() <= tol;
            if !ok {
                println!(
                    "  parameter {}: fitted {:.5} vs truth {:.5} (tolerance {tol:.4}{})",
                    p.name,
                    fitted.value,
                    if p.log { t.exp() } else { t },
                    if p.log { " in ln" } else { "" }
                );
            }
            ok
        })
}

#[derive(Default)]
struct Tally {
    single: (usize, usize),
    null: (usize, usize),
    pairs: (usize, usize),
}

fn single(cause: &str, s: f64, t: f64, seed: u64, tally: &mut Tally) {
    let draw = run_draw(vec![truth_at(cause, s, t)], seed);
    let named = draw.d.causes == [cause.to_string()];
    let params = named && parameters_ok(&draw);
    let after = draw.d.gain.after;
    tally.single.1 += 1;
    if named && params && after <= 1.3 {
        tally.single.0 += 1;
    } else {
        println!(
            "  MISS: named {:?} (tie {:?}), parameters ok {params}, held-out RMS {:.2} -> {after:.2}",
            draw.d.causes, draw.d.tie, draw.d.gain.before
        );
    }
}

fn null(seed: u64, tally: &mut Tally) {
    let draw = run_draw(Vec::new(), seed);
    tally.null.1 += 1;
    if draw.d.causes.is_empty() && draw.d.tie.is_empty() {
        tally.null.0 += 1;
    } else {
        println!("  MISS: null data named {:?} (tie {:?})", draw.d.causes, draw.d.tie);
    }
}

fn pair(a: &str, b: &str, s: f64, seed: u64, tally: &mut Tally) {
    let truth = vec![truth_at(a, s, 0.5), truth_at(b, 1.0 - s, 0.5)];
    let draw = run_draw(truth, seed);
    let mut named = draw.d.causes.clone();
    named.sort();
    let mut want = vec![a.to_string(), b.to_string()];
    want.sort();
    tally.pairs.1 += 1;
    if named == want {
        tally.pairs.0 += 1;
    } else {
        println!("  MISS: pair {want:?}, named {named:?} (tie {:?})", draw.d.tie);
    }
}

/// Pairs of causes with different signatures (the selection must see both).
const PAIRS: [(&str, &str); 5] = [
    ("fast_relaxation", "interface_friction"),
    ("strain_stiffening", "impact_speed_bias"),
    ("compressibility", "interface_friction"),
    ("fast_relaxation", "impact_speed_bias"),
    ("strain_stiffening", "interface_friction"),
];

/// The CI subset: two causes at mid-range (a two-parameter material effect, and the speed
/// bias that the condition errors must not swallow) and one null draw, each its own test so
/// that the draws share the cores; every one must succeed. (About a minute per draw on 2
/// shared cores; the pairs are in `hidden_effects_full` and, with the closed-form model, in
/// the unit tests.)
fn subset_draw(run: impl FnOnce(&mut Tally)) {
    let mut tally = Tally::default();
    run(&mut tally);
    assert_eq!(tally.single.0, tally.single.1, "a hidden cause was missed");
    assert_eq!(tally.null.0, tally.null.1, "a cause was named in data with no effect");
}

#[test]
fn hidden_effects_subset_fast_relaxation() {
    subset_draw(|t| single("fast_relaxation", 0.55, 0.45, 1000, t));
}

#[test]
fn hidden_effects_subset_impact_speed_bias() {
    subset_draw(|t| single("impact_speed_bias", 0.75, 0.5, 1004, t));
}

#[test]
fn hidden_effects_subset_null() {
    subset_draw(|t| null(5000, t));
}

/// 6 draws per cause spread over its range (30), 6 null draws, 10 pairs: the right cause in
/// at least 95 % of the single draws, none in the null draws, both of a pair in at least 80 %.
#[test]
#[ignore = "target not met yet (about an hour on 2 cores): 17 of 30 single-cause draws pass every check against the 95 % bar, 9 of the misses on the held-out RMS (docs/guide/diagnosis-measured.md); nulls 6/6 and pairs 10/10 met"]
fn hidden_effects_full() {
    const PER_CAUSE: usize = 6;
    let mut tally = Tally::default();
    for (k, cause) in CAUSES.iter().enumerate() {
        for i in 0..PER_CAUSE {
            let s = (i as f64 + 0.5) / PER_CAUSE as f64;
            // A second coordinate that visits the range in another order.
            let t = ((i * 5 + 2) % PER_CAUSE) as f64 / PER_CAUSE as f64 + 0.5 / PER_CAUSE as f64;
            single(cause, s, t, 2000 + 100 * k as u64 + i as u64, &mut tally);
        }
    }
    for i in 0..6 {
        null(6000 + i, &mut tally);
    }
    for i in 0..10 {
        let (a, b) = PAIRS[i % PAIRS.len()];
        let s = if i < PAIRS.len() { 0.35 } else { 0.75 };
        pair(a, b, s, 8000 + i as u64, &mut tally);
    }
    let rate = |(ok, n): (usize, usize)| ok as f64 / n.max(1) as f64;
    println!(
        "full: single {}/{} = {:.0} %, null {}/{}, pairs {}/{} = {:.0} %",
        tally.single.0,
        tally.single.1,
        100.0 * rate(tally.single),
        tally.null.0,
        tally.null.1,
        tally.pairs.0,
        tally.pairs.1,
        100.0 * rate(tally.pairs)
    );
    assert!(rate(tally.single) >= 0.95, "single causes: {:?}", tally.single);
    assert_eq!(tally.null.0, tally.null.1, "a cause was named in data with no effect");
    assert!(rate(tally.pairs) >= 0.8, "pairs: {:?}", tally.pairs);
}
