//! The n = 2 spheroidal mode of a hollow elastic sphere (free inner and outer surfaces), the
//! thick-shell stiffness the reduced-order model gives a hollow ball.
//!
//! Displacement u = grad phi + curl curl (r psi e_r), phi = f(r) P_n, psi = g(r) P_n, f and g
//! combinations of the spherical Bessel functions j_n, y_n of k_p r and k_s r
//! (k = omega / c). With u_r = U P_n, u_theta = V dP_n/dtheta:
//! phi part: U = f', V = f / r; psi part: U = n(n+1) g / r, V = (r g)' / r;
//! sigma_rr / mu = (lambda/mu) div u + 2 U' (div u = -k_p^2 f for the phi part, 0 for psi);
//! sigma_rtheta / mu = U / r + V' - V / r. Zero traction at r = a and r = b for the four
//! amplitudes gives a 4 x 4 determinant whose lowest root in omega is the frequency (Lamb
//! 1882; Shah, Teng and Lee 1969). As a -> 0 it is Lamb's solid-sphere root
//! (omega b / c_s = 2.6399 at nu = 0.25); the thin-shell limit is the bending-membrane n = 2
//! mode, so one equation covers both regimes.
use crate::material::Elastomer;

/// j_n(x) and y_n(x) for n = 0..=3 by upward recurrence.
pub(crate) fn sph_bessel(n: usize, x: f64) -> (f64, f64) {
    let (s, c) = x.sin_cos();
    let (mut j0, mut j1) = (s / x, s / (x * x) - c / x);
    let (mut y0, mut y1) = (-c / x, -c / (x * x) - s / x);
    if n == 0 {
        return (j0, y0);
    }
    for k in 1..n {
        let j2 = (2 * k + 1) as f64 / x * j1 - j0;
        let y2 = (2 * k + 1) as f64 / x * y1 - y0;
        (j0, j1, y0, y1) = (j1, j2, y1, y2);
    }
    (j1, y1)
}

/// (z, z', z'') of z(r) = Z_n(k r), Z = j (`second` false) or y, by the recurrence
/// Z_n' = Z_(n-1) - (n+1)/x Z_n and Bessel's equation.
pub(crate) fn radial(n: usize, k: f64, r: f64, second: bool) -> [f64; 3] {
    let x = k * r;
    let pick = |m: usize| {
        let (j, y) = sph_bessel(m, x);
        if second { y } else { j }
    };
    let z = pick(n);
    let dz = k * (pick(n - 1) - (n as f64 + 1.0) / x * z);
    let nn = (n * (n + 1)) as f64;
    let d2z = -2.0 / r * dz - (k * k - nn / (r * r)) * z;
    [z, dz, d2z]
}

/// The traction rows (sigma_rr / mu, sigma_rtheta / mu) of the four solutions at radius r.
pub(crate) fn traction_columns(n: usize, omega: f64, r: f64, cp: f64, cs: f64, lambda_over_mu: f64) -> [[f64; 2]; 4] {
    let (kp, ks) = (omega / cp, omega / cs);
    let nn = (n * (n + 1)) as f64;
    let mut out = [[0.0; 2]; 4];
    for (col, second) in [false, true].into_iter().enumerate() {
        let [f, df, d2f] = radial(n, kp, r, second);
        let (u, du) = (df, d2f);
        let (v, dv) = (f / r, df / r - f / (r * r));
        out[col] = [lambda_over_mu * (-kp * kp * f) + 2.0 * du, u / r + dv - v / r];
        let [g, dg, d2g] = radial(n, ks, r, second);
        let (u, du) = (nn * g / r, nn * (dg / r - g / (r * r)));
        let (v, dv) = (dg + g / r, d2g + dg / r - g / (r * r));
        out[2 + col] = [2.0 * du, u / r + dv - v / r];
    }
    out
}

pub(crate) fn det4(m: [[f64; 4]; 4]) -> f64 {
    let mut a = m;
    let mut det = 1.0;
    for c in 0..4 {
        let p = (c..4).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            det = -det;
        }
        det *= a[c][c];
        for r in c + 1..4 {
            let f = a[r][c] / a[c][c];
            for k in c..4 {
                a[r][k] -= f * a[c][k];
            }
        }
    }
    det
}

/// The lowest n = 2 frequency (rad/s) of a free hollow sphere of radii a < b (m).
pub fn n2_frequency(a: f64, b: f64, material: &Elastomer) -> f64 {
    let g = material.model.instantaneous_shear_modulus();
    let k = material.model.bulk_modulus();
    let lambda = k - 2.0 / 3.0 * g;
    let rho = material.density;
    let (cp, cs) = (((lambda + 2.0 * g) / rho).sqrt(), (g / rho).sqrt());
    let d = |omega: f64| {
        let ta = traction_columns(2, omega, a, cp, cs, lambda / g);
        let tb = traction_columns(2, omega, b, cp, cs, lambda / g);
        let m = [
            [ta[0][0], ta[1][0], ta[2][0], ta[3][0]],
            [ta[0][1], ta[1][1], ta[2][1], ta[3][1]],
            [tb[0][0], tb[1][0], tb[2][0], tb[3][0]],
            [tb[0][1], tb[1][1], tb[2][1], tb[3][1]],
        ];
        det4(m)
    };
    // Scan up from 0.3 cs / b (below the n = 2 fundamental of any wall down to t / R = 0.1,
    // and above the spurious sign changes that round-off in the y_n columns makes at tiny
    // omega) for the first sign change, then bisect.
    let step = 0.002 * cs / b;
    let mut lo = 0.3 * cs / b;
    let mut dlo = d(lo);
    loop {
        let hi = lo + step;
        let dhi = d(hi);
        if dlo.signum() != dhi.signum() {
            let (mut l, mut h, mut fl) = (lo, hi, dlo);
            for _ in 0..100 {
                let m = 0.5 * (l + h);
                let fm = d(m);
                if fm.signum() == fl.signum() {
                    l = m;
                    fl = fm;
                } else {
                    h = m;
                }
            }
            return 0.5 * (l + h);
        }
        (lo, dlo) = (hi, dhi);
        if lo > 20.0 * cs / b {
            // Not reached for a physical shell (the root lies near 1-3 c_s / b).
            return f64::NAN;
        }
    }
}

/// The factor on the ROM's flattening stiffness (3 G V of the solid ball) for the sphere's
/// geometry, 1 for a solid ball:
///
/// * hollow (radii R_i = R - t, R): S = (omega_h / omega_s)^2 m_h / m_s, so the ROM's n = 2
///   mode, whose modal mass scales with the ball's mass, rings at the exact thick-shell
///   frequency omega_h of [`n2_frequency`] (omega_s the solid ball's, Lamb's root);
/// * cored (volume fraction phi = (R_c / R)^3, core shear modulus G_c, or rigid): the
///   Hashin-Shtrikman estimate with the shell as the coating,
///   G_eff = G + phi / (1 / (G_c - G) + 6 (K + 2 G)(1 - phi) / (5 G (3 K + 4 G))),
///   S = G_eff / G (for a rigid core the first term of the denominator vanishes).
///
/// A first closure, not yet calibrated against CEL runs of hollow or cored balls.
pub fn geometry_stiffness_scale(sphere: &crate::scenario::SphereSpec) -> f64 {
    use crate::scenario::{BallGeometry, CoreMaterial};
    let shell = sphere.elastomer();
    match sphere.geometry {
        BallGeometry::Solid => 1.0,
        BallGeometry::Hollow { wall_thickness, .. } => {
            let r = sphere.radius;
            let wh = n2_frequency(r - wall_thickness, r, &shell);
            let ws = n2_frequency(1e-4 * r, r, &shell);
            let solid = crate::scenario::SphereSpec {
                geometry: BallGeometry::Solid,
                ..sphere.clone()
            };
            (wh / ws).powi(2) * sphere.mass() / solid.mass()
        }
        BallGeometry::Cored { core_radius, core } => {
            let phi = (core_radius / sphere.radius).powi(3);
            let g = shell.model.instantaneous_shear_modulus();
            let k = shell.model.bulk_modulus();
            let coating = 6.0 * (k + 2.0 * g) * (1.0 - phi) / (5.0 * g * (3.0 * k + 4.0 * g));
            let inclusion = match core {
                CoreMaterial::Elastomer { shear_modulus, .. } => {
                    let gc = shear_modulus * shell.model.prony.instantaneous_factor();
                    if gc == g { f64::INFINITY } else { 1.0 / (gc - g) }
                }
                CoreMaterial::Rigid { .. } => 0.0,
            };
            let g_eff = if inclusion.is_infinite() {
                g
            } else {
                g + phi / (inclusion + coating)
            };
            g_eff / g
        }
    }
}
