//! Diagnosis with the reduced-order model: an effect hidden in synthetic measured data must
//! be found, named and measured; noise alone must name nothing.
//!
//! Each draw picks a cause and its parameters from a seeded random draw, generates 30
//! measured impacts with the extended ROM at lab-like conditions (V0 12-40 m/s, beta
//! 10-45 deg, three balls of 0.5, 1, 2 x the seed modulus) and noise like the seed's cameras
//! (3 % on speeds and times with a 0.1 ms floor, 1 deg on angles, 3 % on the aspect ratio),
//! hands only the data to `diagnose` with the baseline ROM, and checks the verdict.
//! Tolerance on a recovered parameter: within 25 % of the effect size |truth - baseline| or
//! 3 standard errors, whichever is larger (noise limits what 30 impacts can pin down).
use rand::{Rng, SeedableRng};
use ricochet_solver::diagnosis::{
    DiagnoseOptions, LocalForward, NoiseModel, diagnose, realistic_conditions, search_space, synthesize,
};
use ricochet_solver::scenario::{Extension, ModelKind, Scenario};

const IMPACTS: usize = 30;

fn base() -> Scenario {
    Scenario {
        model: ModelKind::Rom,
        ..Default::default()
    }
}

/// A cause with parameters drawn where the effect is physically plausible and large enough
/// to be seen through the noise.
fn draw(name: &str, rng: &mut impl Rng) -> Extension {
    match name {
        "fast_relaxation" => Extension::FastRelaxation {
            g: rng.gen_range(0.25..0.45),
            tau: rng.gen_range(1e-3..4e-3),
        },
        "strain_stiffening" => Extension::StrainStiffening {
            alpha: rng.gen_range(4.0..7.0),
        },
        "interface_friction" => Extension::InterfaceFriction {
            mu: rng.gen_range(0.1..0.3),
        },
        "compressibility" => Extension::Compressibility {
            poisson_ratio: rng.gen_range(0.40..0.43),
        },
        "impact_speed_bias" => {
            let s = rng.gen_range(0.04..0.07);
            Extension::ImpactSpeedBias {
                scale: if rng.gen_bool(0.5) { 1.0 + s } else { 1.0 - s },
            }
        }
        _ => unreachable!(),
    }
}

struct Outcome {
    truth: Option<Extension>,
    named: Option<String>,
    parameters_ok: bool,
    gain: (f64, f64),
}

fn run_draw(truth: Option<&str>, seed: u64) -> Outcome {
    let base = base();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let ext = truth.map(|n| draw(n, &mut rng));
    let conditions = realistic_conditions(IMPACTS, seed, &base);
    let model = LocalForward::default();
    let data = synthesize(
        &model,
        &base,
        &conditions,
        ext.as_slice(),
        NoiseModel::default(),
        seed ^ 0x5eed,
    );
    let options = DiagnoseOptions::for_model(ModelKind::Rom);
    let d = diagnose(&model, &base, &data, &options).expect("diagnosis runs");
    println!(
        "seed {seed}: truth {:?} -> {} | dBIC {:?}",
        ext,
        d.verdict,
        d.candidates
            .iter()
            .map(|c| format!("{} {:.1}", c.name, c.delta_bic))
            .collect::<Vec<_>>()
    );
    let parameters_ok = match (&ext, d.cause.as_deref()) {
        (Some(e), Some(name)) if name == e.name() => {
            let space = search_space(name, &base);
            e.parameters()
                .iter()
                .zip(&space)
                .zip(&d.parameters)
                .all(|(((_, truth), p), fitted)| {
                    // tau of a fast relaxation is judged in log space.
                    let (t, f, b) = if p.log {
                        (truth.ln(), fitted.value.ln(), p.baseline.max(p.lo).ln())
                    } else {
                        (*truth, fitted.value, p.baseline)
                    };
                    let sigma = if p.log {
                        fitted.sigma / fitted.value
                    } else {
                        fitted.sigma
                    };
                    let tol = (0.25 * (t - b).abs()).max(3.0 * sigma);
                    let ok = (f - t).abs() <= tol;
                    if !ok {
                        println!(
                            "  parameter {}: fitted {:.5} vs truth {truth:.5} (tol {tol:.4})",
                            p.name, fitted.value
                        );
                    }
                    ok
                })
        }
        _ => false,
    };
    Outcome {
        truth: ext,
        named: d.cause.clone(),
        parameters_ok,
        gain: (d.gain.before, d.gain.after),
    }
}

/// Every cause hidden in three seeds, and three null draws; the success rate over all draws
/// must be at least 95 % and no null draw may name a cause.
#[test]
fn hidden_effects_are_found_and_noise_names_nothing() {
    let causes = [
        "fast_relaxation",
        "strain_stiffening",
        "interface_friction",
        "compressibility",
        "impact_speed_bias",
    ];
    let mut draws = 0;
    let mut successes = 0;
    for (k, cause) in causes.iter().enumerate() {
        for s in 0..3 {
            let o = run_draw(Some(cause), 1000 + 10 * k as u64 + s);
            draws += 1;
            let named_right = o.named.as_deref() == Some(*cause);
            let gained = o.gain.1 < o.gain.0;
            if named_right && o.parameters_ok && gained {
                successes += 1;
            } else {
                println!(
                    "  miss: truth {:?}, named {:?}, parameters ok {}, gain {:?}",
                    o.truth, o.named, o.parameters_ok, o.gain
                );
            }
        }
    }
    let mut false_causes = 0;
    for s in 0..3 {
        let o = run_draw(None, 5000 + s);
        draws += 1;
        if o.named.is_none() {
            successes += 1;
        } else {
            false_causes += 1;
        }
    }
    let rate = successes as f64 / draws as f64;
    println!(
        "diagnosis success rate: {successes}/{draws} = {:.0} %, false causes in null data: {false_causes}",
        100.0 * rate
    );
    assert_eq!(false_causes, 0, "a cause was named in data with no effect");
    assert!(rate >= 0.95, "success rate {rate:.2} below 0.95");
}
