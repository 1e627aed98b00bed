//! Unit tests of the material laws against closed forms and finite differences.
use approx::assert_relative_eq;
use nalgebra::Matrix3;

use super::uniaxial::{neo_hookean_nominal_stress, ogden_nominal_stress, uniaxial_tension};
use super::*;

fn general_f() -> Matrix3<f64> {
    Matrix3::new(1.21, 0.13, -0.07, 0.05, 0.93, 0.11, -0.09, 0.04, 1.07)
}

fn laws() -> Vec<HyperelasticLaw> {
    vec![
        HyperelasticLaw::NeoHookean(NeoHookean::from_shear_modulus(89_170.0, 0.475)),
        HyperelasticLaw::Ogden(Ogden::one_term(55_307.0, 2.8156, 1.7e6)),
        HyperelasticLaw::Ogden(Ogden {
            terms: vec![
                OgdenTerm { mu: 4.0e4, alpha: 3.0 },
                OgdenTerm {
                    mu: -2.0e3,
                    alpha: -2.0,
                },
            ],
            bulk_modulus: 2.0e6,
        }),
    ]
}

/// P = dW/dF by central differences, 1e-6 relative to |P| (the reference README's tolerance
/// for stress = derivative of the energy).
#[test]
fn stress_is_the_derivative_of_the_energy() {
    let f = general_f();
    for law in laws() {
        let p = law.first_piola(&f);
        let h = 1e-6;
        let mut p_fd = Matrix3::zeros();
        for i in 0..3 {
            for j in 0..3 {
                let mut fp = f;
                let mut fm = f;
                fp[(i, j)] += h;
                fm[(i, j)] -= h;
                p_fd[(i, j)] = (law.energy(&fp) - law.energy(&fm)) / (2.0 * h);
            }
        }
        let err = (p - p_fd).norm() / p.norm();
        assert!(err < 1e-6, "{law:?}: |P - dW/dF| / |P| = {err:e}");
    }
}

/// The 3D laws, nearly incompressible (K = 1e8 G), pulled in uniaxial tension with free
/// lateral faces reproduce equations 4 and 5 within 1e-6 relative up to 600 % strain.
#[test]
fn uniaxial_tension_reproduces_equations_4_and_5() {
    let mu = 89_170.0;
    let nh = NeoHookean {
        c10: mu / 2.0,
        bulk_modulus: 1e8 * mu,
    };
    let (mu_o, alpha) = (55_307.0, 2.8156);
    let og = Ogden::one_term(mu_o, alpha, 1e8 * mu_o);
    for k in 1..=60 {
        let stretch = 1.0 + 0.1 * k as f64;
        let s_nh = uniaxial_tension(&nh, stretch).nominal_stress;
        assert_relative_eq!(s_nh, neo_hookean_nominal_stress(mu, stretch), max_relative = 1e-6);
        let s_og = uniaxial_tension(&og, stretch).nominal_stress;
        assert_relative_eq!(s_og, ogden_nominal_stress(mu_o, alpha, stretch), max_relative = 1e-6);
    }
}

/// Ogden with alpha = 2 is the neo-Hookean law of the same shear modulus.
#[test]
fn ogden_alpha_two_is_neo_hookean() {
    let f = general_f();
    let nh = NeoHookean {
        c10: 5e4,
        bulk_modulus: 1e6,
    };
    let og = Ogden::with_shear_modulus(1e5, 2.0, 1e6);
    assert_relative_eq!(nh.energy(&f), og.energy(&f), max_relative = 1e-12);
    assert!((nh.kirchhoff(&f) - og.kirchhoff(&f)).norm() < 1e-9 * nh.kirchhoff(&f).norm());
    assert_relative_eq!(og.shear_modulus(), 1e5, max_relative = 1e-15);
}

/// Small-strain moduli: simple shear gives tau_xy = G gamma, a dilatation gives p = -K dV/V.
#[test]
fn small_strain_moduli() {
    for law in laws() {
        let gamma = 1e-7;
        let f = Matrix3::new(1.0, gamma, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert_relative_eq!(law.cauchy(&f)[(0, 1)] / gamma, law.shear_modulus(), max_relative = 1e-5);
        let e = 1e-7;
        let f = Matrix3::identity() * (1.0 + e);
        let p = -law.cauchy(&f).trace() / 3.0;
        assert_relative_eq!(-p / (3.0 * e), law.bulk_modulus(), max_relative = 1e-5);
    }
}

/// Objectivity: tau(R F) = R tau(F) R^T.
#[test]
fn laws_are_objective() {
    let f = general_f();
    let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
    for law in laws() {
        let lhs = law.kirchhoff(&(r * f));
        let rhs = r * law.kirchhoff(&f) * r.transpose();
        assert!((lhs - rhs).norm() < 1e-9 * rhs.norm(), "{law:?}");
    }
}

/// Abaqus' default: D1 = 0 gets nu = 0.475.
#[test]
fn abaqus_default_poisson_ratio() {
    let nh = NeoHookean::from_abaqus(44_585.0, 0.0, ABAQUS_EXPLICIT_DEFAULT_POISSON);
    assert_relative_eq!(nh.poisson_ratio(), 0.475, max_relative = 1e-12);
    let nh = NeoHookean::from_abaqus(44_585.0, 2.0 / 3.0e6, ABAQUS_EXPLICIT_DEFAULT_POISSON);
    assert_relative_eq!(nh.bulk_modulus, 3.0e6, max_relative = 1e-12);
}

/// A step shear strain held: the stress follows G(t) = G0 (1 - sum g_i (1 - exp(-t/tau_i)))
/// within 1e-3 relative (the reference README), with the step applied over one time step.
#[test]
fn single_point_relaxation_follows_g_of_t() {
    let elastomer = Elastomer::dragon_skin_10();
    let m = &elastomer.model;
    let g0 = m.instantaneous_shear_modulus();
    let gamma = 1e-4;
    let f = Matrix3::new(1.0, gamma, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let mut state = m.initial_state().values;
    let dt = 1e-3;
    let coeffs = m.prony.step_coefficients(dt);
    let mut t = 0.0;
    let mut checked = 0;
    for n in 0..200_000 {
        let tau = m.kirchhoff_update(&f, &coeffs, &mut state);
        if n > 0 && n % 5000 == 0 {
            // The load ramps over the first step: compare at the mid-point time of the ramp.
            let expected = g0 * gamma * m.prony.normalized_relaxation(t - 0.5 * dt);
            assert_relative_eq!(tau[(0, 1)], expected, max_relative = 1e-3);
            checked += 1;
        }
        t += dt;
    }
    assert_eq!(checked, 39);
    // Long-term modulus is the law's (long-term basis).
    assert_relative_eq!(
        m.long_term_shear_modulus(),
        elastomer::SEED_NEO_HOOKEAN_MU,
        max_relative = 1e-12
    );
}

/// The seed sphere's wave speeds and moduli quoted in data/reference/README.md:
/// c_s = 9.22 m/s long-term, 12.2 m/s instantaneous (1.761 mu).
#[test]
fn seed_sphere_wave_speeds() {
    let e = Elastomer::dragon_skin_10();
    assert_relative_eq!(e.shear_wave_speed_long_term(), 9.22, max_relative = 2e-3);
    assert_relative_eq!(e.shear_wave_speed_instantaneous(), 12.2, max_relative = 3e-3);
    assert_relative_eq!(
        e.model.instantaneous_shear_modulus() / 89_170.0,
        1.761,
        max_relative = 1e-3
    );
    assert_relative_eq!(
        poisson_from_moduli(e.model.bulk_modulus(), e.model.instantaneous_shear_modulus()),
        0.475,
        max_relative = 1e-12
    );
}

/// The Maxwell branches are stored in the reference frame: a rigid rotation after loading
/// rotates the stress and changes nothing else.
#[test]
fn viscoelastic_stress_is_objective_under_rotation() {
    let e = Elastomer::dragon_skin_10();
    let m = &e.model;
    let coeffs = m.prony.step_coefficients(1e-4);
    let f = general_f();
    let mut s1 = m.initial_state().values;
    let mut s2 = s1.clone();
    let r = nalgebra::Rotation3::from_euler_angles(0.2, 0.5, -0.4).into_inner();
    let mut tau1 = Matrix3::zeros();
    let mut tau2 = Matrix3::zeros();
    for _ in 0..50 {
        tau1 = m.kirchhoff_update(&f, &coeffs, &mut s1);
        tau2 = m.kirchhoff_update(&(r * f), &coeffs, &mut s2);
    }
    assert!((tau2 - r * tau1 * r.transpose()).norm() < 1e-9 * tau1.norm());
}

/// Invalid parameters are named.
#[test]
fn invalid_parameters_name_the_field() {
    let mut p = PronySeries::dragon_skin_10();
    p.terms[1].tau = -1.0;
    let err = p.validate().unwrap_err().to_string();
    assert!(err.contains("prony.terms[1].tau"), "{err}");
    let p = PronySeries {
        terms: vec![PronyTerm { g: 0.6, tau: 1.0 }, PronyTerm { g: 0.5, tau: 2.0 }],
        ..Default::default()
    };
    assert!(p.validate().unwrap_err().to_string().contains("sum of g_i"));
    let og = Ogden::one_term(1e5, 0.0, 1e6);
    assert!(og.validate().unwrap_err().to_string().contains("terms[0].alpha"));
}
