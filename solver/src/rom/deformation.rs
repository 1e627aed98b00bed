//! The sphere's deformation as its lowest modes: a pseudo-rigid (affine) body with an
//! axisymmetric stretch about the vertical (Cohen and Muncaster 1988), split as the materials
//! split their energy:
//!
//! * the **flattening** (n = 2 spheroidal, "pancake") strain eps: modified stretches
//!   diag(e^{-eps/2}, e^{eps}, e^{-eps/2}) (eps < 0 is oblate). Its restoring force comes from
//!   the hyperelastic law at any amplitude, through [`crate::material::Hyperelastic`]: the
//!   isochoric energy W_iso(F(eps)) times the volume, tabulated once per run;
//! * the **volumetric** strain theta = ln J with U(J) = K/2 (J - 1)^2 per unit volume.
//!
//! Semi-axes: a = R e^{theta/3 - eps/2} (horizontal), c = R e^{theta/3 + eps} (vertical);
//! aspect ratio e^{3 |eps| / 2}.
//!
//! Inertia: the affine field v = L r has kinetic energy (m R^2 / 10)(3/2 eps_dot^2 +
//! theta_dot^2 / 3) about the round shape. The affine mode alone vibrates at
//! omega R / c_s = sqrt(10); the true n = 2 mode (Lamb 1882) at Omega(nu) = 2.6636 for
//! nu = 0.475, so the flattening mass is 3 m R^2 / Omega(nu)^2 (the mode shape's participation)
//! and the Poisson's ratio enters through Lamb's frequency equation. The static response to a
//! load stays the pseudo-rigid one of the exact law.
use std::cell::RefCell;
use std::f64::consts::PI;
use std::rc::Rc;

use nalgebra::Matrix3;

use crate::material::{Hyperelastic, HyperelasticLaw};

/// Spherical Bessel functions j_n(x) for n = 2, 3 (series below x = 0.2, where the closed
/// forms cancel).
fn spherical_bessel(n: u32, x: f64) -> f64 {
    if x < 0.2 {
        let x2 = x * x;
        return match n {
            2 => x2 / 15.0 * (1.0 - x2 / 14.0 + x2 * x2 / 504.0),
            _ => x2 * x / 105.0 * (1.0 - x2 / 18.0 + x2 * x2 / 792.0),
        };
    }
    let (s, c) = x.sin_cos();
    match n {
        2 => (3.0 / (x * x) - 1.0) * s / x - 3.0 * c / (x * x),
        _ => (15.0 / (x * x * x) - 6.0 / x) * s / x - (15.0 / (x * x) - 1.0) * c / x,
    }
}

/// Lamb's frequency determinant of the spheroidal modes of order n = 2 of a free elastic
/// sphere at eta = omega R / c_s, with xi = eta c_s / c_p (traction-free surface):
/// T11 = (n^2 - n - eta^2/2) j_n(xi) + 2 xi j_{n+1}(xi), T12 = n (n+1) [(n-1) j_n(eta) - eta
/// j_{n+1}(eta)], T21 = (n-1) j_n(xi) - xi j_{n+1}(xi), T22 = (n^2 - 1 - eta^2/2) j_n(eta)
/// + eta j_{n+1}(eta); D = T11 T22 - T12 T21.
fn lamb_determinant(eta: f64, poisson_ratio: f64) -> f64 {
    let n = 2.0_f64;
    let ratio = (2.0 * (1.0 - poisson_ratio) / (1.0 - 2.0 * poisson_ratio)).sqrt();
    let xi = eta / ratio;
    let t11 = (n * n - n - 0.5 * eta * eta) * spherical_bessel(2, xi) + 2.0 * xi * spherical_bessel(3, xi);
    let t12 = n * (n + 1.0) * ((n - 1.0) * spherical_bessel(2, eta) - eta * spherical_bessel(3, eta));
    let t21 = (n - 1.0) * spherical_bessel(2, xi) - xi * spherical_bessel(3, xi);
    let t22 = (n * n - 1.0 - 0.5 * eta * eta) * spherical_bessel(2, eta) + eta * spherical_bessel(3, eta);
    t11 * t22 - t12 * t21
}

/// Lamb's (1882) lowest n = 2 spheroidal frequency of a free elastic sphere, as
/// Omega = omega R / c_s (-), for Poisson's ratio nu in [0, 0.5): the first root of
/// [`lamb_determinant`] above 1.5, bracketed on a 0.01 grid and bisected to 1e-13.
/// Reference values: 2.6399 (nu = 0.25), 2.6636 (0.475), 2.6656 (nu -> 0.5).
pub fn lamb_n2_frequency(poisson_ratio: f64) -> f64 {
    thread_local! {
        static LAST: std::cell::Cell<(f64, f64)> = const { std::cell::Cell::new((f64::NAN, f64::NAN)) };
    }
    let (nu_last, omega_last) = LAST.with(|c| c.get());
    if nu_last == poisson_ratio {
        return omega_last;
    }
    let omega = lamb_n2_root(poisson_ratio);
    LAST.with(|c| c.set((poisson_ratio, omega)));
    omega
}

/// The root behind [`lamb_n2_frequency`] (uncached).
fn lamb_n2_root(poisson_ratio: f64) -> f64 {
    let nu = poisson_ratio.clamp(0.0, 0.499_999);
    let mut lo = 1.5;
    let mut f_lo = lamb_determinant(lo, nu);
    let mut hi = lo;
    while hi < 6.0 {
        hi = lo + 0.01;
        let f_hi = lamb_determinant(hi, nu);
        if f_lo * f_hi <= 0.0 {
            break;
        }
        lo = hi;
        f_lo = f_hi;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let f_mid = lamb_determinant(mid, nu);
        if f_lo * f_mid <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
            f_lo = f_mid;
        }
        if hi - lo < 1e-13 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Semi-axes (a, c) (m) of the deformed sphere of radius `radius` (m) at flattening strain
/// `eps` and volumetric strain `theta` (module docs).
#[inline]
pub fn semi_axes(radius: f64, eps: f64, theta: f64) -> (f64, f64) {
    let s = radius * (theta / 3.0).exp();
    let stretch = eps.exp();
    (s / stretch.sqrt(), s * stretch)
}

/// Aspect ratio (longest over shortest semi-axis) at flattening strain `eps`: e^{3 |eps| / 2}.
#[inline]
pub fn aspect_ratio(eps: f64) -> f64 {
    (1.5 * eps.abs()).exp()
}

/// The isochoric modal energy U(eps) = V W_iso(F(eps)) and restoring force
/// Q(eps) = -dU/deps of one hyperelastic law.
///
/// Tabulated on a uniform grid for the law normalised to unit shear modulus (the shape of
/// the law: neo-Hookean, or Ogden's alpha) and scaled by G V: Q is the C2 cubic spline through
/// the law's force at the nodes (end slopes from central differences of the law, error
/// O(h^4)), and U is its exact integral with U(0) = 0, so Q = -dU/deps holds exactly and the
/// model conserves energy. Outside the grid Q continues linearly. Normalised tables are
/// cached per thread, so a sweep over speeds, angles or moduli builds each once.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalElasticity {
    unit: Rc<UnitTable>,
    scale: f64,
    compression_scale: f64,
    /// Small-strain modal stiffness d^2U/deps^2 at eps = 0 on the flattened side, eps < 0
    /// (J): 3 G V times the compression scale.
    pub stiffness: f64,
    /// The same on the elongated side, eps > 0 (J): 3 G V.
    pub stiffness_elongated: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct UnitTable {
    eps_min: f64,
    step: f64,
    energy: Vec<f64>,
    force: Vec<f64>,
    slope: Vec<f64>,
    /// Per interval, the cubic q(t) = c0 + c1 t + c2 t^2 + c3 t^3 of the Hermite spline.
    cubic: Vec<[f64; 4]>,
}

/// Largest number of normalised tables kept per thread.
const CACHE_LEN: usize = 16;

thread_local! {
    static TABLES: RefCell<Vec<(HyperelasticLaw, Rc<UnitTable>)>> = const { RefCell::new(Vec::new()) };
}

impl UnitTable {
    fn build(law: &HyperelasticLaw) -> Self {
        let n = ModalElasticity::INTERVALS;
        let step = (ModalElasticity::EPS_MAX - ModalElasticity::EPS_MIN) / n as f64;
        let at = |k: usize| ModalElasticity::EPS_MIN + step * k as f64;
        let force: Vec<f64> = (0..=n)
            .map(|k| ModalElasticity::force_exact(law, 1.0, 1.0, at(k)))
            .collect();
        let delta = 1e-5;
        let end_slope = |eps: f64| {
            (ModalElasticity::force_exact(law, 1.0, 1.0, eps + delta)
                - ModalElasticity::force_exact(law, 1.0, 1.0, eps - delta))
                / (2.0 * delta)
        };
        // Clamped C2 spline: m_{k-1} + 4 m_k + m_{k+1} = 3 (Q_{k+1} - Q_{k-1}) / h (Thomas).
        let mut slope = vec![0.0; n + 1];
        slope[0] = end_slope(at(0));
        slope[n] = end_slope(at(n));
        let mut c = vec![0.0; n + 1];
        let mut d = vec![0.0; n + 1];
        for k in 1..n {
            let mut rhs = 3.0 * (force[k + 1] - force[k - 1]) / step;
            if k == 1 {
                rhs -= slope[0];
            }
            if k == n - 1 {
                rhs -= slope[n];
            }
            let denom = 4.0 - if k > 1 { c[k - 1] } else { 0.0 };
            c[k] = if k < n - 1 { 1.0 / denom } else { 0.0 };
            d[k] = (rhs - if k > 1 { d[k - 1] } else { 0.0 }) / denom;
        }
        for k in (1..n).rev() {
            slope[k] = d[k] - c[k] * if k < n - 1 { slope[k + 1] } else { 0.0 };
        }
        let zero = (-ModalElasticity::EPS_MIN / step).round() as usize;
        let mut energy = vec![0.0; n + 1];
        let interval = |k: usize| -step * (0.5 * (force[k] + force[k + 1]) + step * (slope[k] - slope[k + 1]) / 12.0);
        for k in zero..n {
            energy[k + 1] = energy[k] + interval(k);
        }
        for k in (0..zero).rev() {
            energy[k] = energy[k + 1] - interval(k);
        }
        let cubic = (0..n)
            .map(|k| {
                let (q0, q1) = (force[k], force[k + 1]);
                let (m0, m1) = (slope[k] * step, slope[k + 1] * step);
                [q0, m0, 3.0 * (q1 - q0) - 2.0 * m0 - m1, 2.0 * (q0 - q1) + m0 + m1]
            })
            .collect();
        Self {
            eps_min: ModalElasticity::EPS_MIN,
            step,
            energy,
            force,
            slope,
            cubic,
        }
    }

    /// Q alone (the Hermite cubic, without the integral for U).
    #[inline]
    fn force(&self, eps: f64) -> f64 {
        let n = self.cubic.len();
        let s = (eps - self.eps_min) / self.step;
        if !(0.0..=n as f64).contains(&s) {
            let k = if s < 0.0 { 0 } else { n };
            return self.force[k] + self.slope[k] * (eps - (self.eps_min + self.step * k as f64));
        }
        let k = (s as usize).min(n - 1);
        let t = s - k as f64;
        let c = &self.cubic[k];
        c[0] + t * (c[1] + t * (c[2] + t * c[3]))
    }

    /// (U, Q): Q the cubic, U its exact integral from the node.
    #[inline]
    fn eval(&self, eps: f64) -> (f64, f64) {
        let n = self.cubic.len();
        let h = self.step;
        let s = (eps - self.eps_min) / h;
        if !(0.0..=n as f64).contains(&s) {
            let k = if s < 0.0 { 0 } else { n };
            let d = eps - (self.eps_min + h * k as f64);
            let q = self.force[k] + self.slope[k] * d;
            let u = self.energy[k] - self.force[k] * d - 0.5 * self.slope[k] * d * d;
            return (u, q);
        }
        let k = (s as usize).min(n - 1);
        let t = s - k as f64;
        let c = &self.cubic[k];
        let q = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
        let integral = t * (c[0] + t * (0.5 * c[1] + t * (c[2] / 3.0 + t * 0.25 * c[3])));
        (self.energy[k] - h * integral, q)
    }
}

impl ModalElasticity {
    /// Lower end of the tabulated strain range (aspect ratio 42).
    pub const EPS_MIN: f64 = -2.5;
    /// Upper end of the tabulated strain range.
    pub const EPS_MAX: f64 = 2.0;
    /// Grid intervals (h = 0.025; eps = 0 is a node).
    pub const INTERVALS: usize = 180;

    /// The table of `law` scaled by `factor` (e.g. the Prony instantaneous factor) for a body
    /// of reference volume `volume` (m^3). The generalised force is the stress power of the
    /// mode, dW/deps = tau : diag(-1/2, 1, -1/2) with tau the isochoric Kirchhoff stress.
    pub fn new(law: &HyperelasticLaw, factor: f64, volume: f64) -> Self {
        Self::with_compression_scale(law, factor, volume, 1.0)
    }

    /// As [`Self::new`], with the energy of the flattened side (eps < 0) multiplied by
    /// `compression_scale` c: U = s(eps) U_law with s = c below -w, 1 above +w and a quintic
    /// blend between (w = [`SIDE_BLEND`]); Q = -dU/deps exactly.
    pub fn with_compression_scale(law: &HyperelasticLaw, factor: f64, volume: f64, compression_scale: f64) -> Self {
        let g = law.shear_modulus();
        let unit_law = law.scaled_shear(1.0 / g).with_bulk_modulus(1.0);
        let unit = TABLES.with(|cache| {
            let mut cache = cache.borrow_mut();
            if let Some(pos) = cache.iter().position(|(l, _)| *l == unit_law) {
                let entry = cache.remove(pos);
                let table = entry.1.clone();
                cache.push(entry);
                return table;
            }
            let table = Rc::new(UnitTable::build(&unit_law));
            if cache.len() == CACHE_LEN {
                cache.remove(0);
            }
            cache.push((unit_law, table.clone()));
            table
        });
        let scale = g * factor * volume;
        Self {
            unit,
            scale,
            compression_scale,
            stiffness: 3.0 * scale * compression_scale,
            stiffness_elongated: 3.0 * scale,
        }
    }

    /// Q(eps) from the law itself (J).
    pub fn force_exact(law: &HyperelasticLaw, factor: f64, volume: f64, eps: f64) -> f64 {
        let (l, t) = ((-0.5 * eps).exp(), eps.exp());
        let f = Matrix3::new(l, 0.0, 0.0, 0.0, t, 0.0, 0.0, 0.0, l);
        let tau = law.kirchhoff_isochoric(&f);
        -factor * volume * (tau[(1, 1)] - 0.5 * (tau[(0, 0)] + tau[(2, 2)]))
    }

    /// (U, Q) evaluated from the law itself (J, J).
    pub fn exact(law: &HyperelasticLaw, factor: f64, volume: f64, eps: f64) -> (f64, f64) {
        let (l, t) = ((-0.5 * eps).exp(), eps.exp());
        let f = Matrix3::new(l, 0.0, 0.0, 0.0, t, 0.0, 0.0, 0.0, l);
        (
            factor * volume * law.energy(&f),
            Self::force_exact(law, factor, volume, eps),
        )
    }

    /// The side factor s(eps) and ds/deps: s = c + (1 - c) S(eps / w), c the compression
    /// scale, S the quintic smoothstep from 0 (x <= -1) to 1 (x >= 1), w = [`SIDE_BLEND`].
    #[inline]
    fn side(&self, eps: f64) -> (f64, f64) {
        let c = self.compression_scale;
        let x = eps / SIDE_BLEND;
        if x <= -1.0 {
            (c, 0.0)
        } else if x >= 1.0 {
            (1.0, 0.0)
        } else {
            let x2 = x * x;
            let step = 0.5 + x * (15.0 - 10.0 * x2 + 3.0 * x2 * x2) / 16.0;
            let slope = 15.0 * (1.0 - x2) * (1.0 - x2) / 16.0 / SIDE_BLEND;
            (c + (1.0 - c) * step, (1.0 - c) * slope)
        }
    }

    /// (U(eps), Q(eps)) from the table (J, J): U = s(eps) U_law(eps), Q = -dU/deps.
    #[inline]
    pub fn eval(&self, eps: f64) -> (f64, f64) {
        let (u, q) = self.unit.eval(eps);
        let (s, ds) = self.side(eps);
        (self.scale * s * u, self.scale * (s * q - ds * u))
    }

    /// Q(eps) alone (J): skips the energy where the side factor is constant.
    #[inline]
    pub fn force(&self, eps: f64) -> f64 {
        if eps.abs() < SIDE_BLEND {
            return self.eval(eps).1;
        }
        let s = if eps < 0.0 { self.compression_scale } else { 1.0 };
        self.scale * s * self.unit.force(eps)
    }
}

/// Half-width (in eps) of the smooth blend between the softened flattened side and the
/// elongated side of the modal stiffness: keeps the equations of motion smooth (C2), so the
/// fourth-order integrator keeps its order through eps = 0.
pub const SIDE_BLEND: f64 = 0.05;

/// Inertia and stiffness constants of the two deformation coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalInertia {
    /// Flattening modal mass I_eps = 3 m R^2 s / Omega(nu)^2 (kg m^2), s the product of the
    /// closure's modal mass and flattening stiffness scales.
    pub flattening: f64,
    /// Volumetric modal mass I_theta (kg m^2): m R^2 / 15, raised if needed so that
    /// omega_theta <= cap omega_2.
    pub breathing: f64,
    /// Small-amplitude angular frequency of the flattening mode on its flattened side (rad/s).
    pub omega_flattening: f64,
    /// The same on the elongated side (rad/s): higher when the flattened side is softened.
    pub omega_elongated: f64,
    /// Angular frequency of the volumetric mode after the cap (rad/s).
    pub omega_breathing: f64,
}

impl ModalInertia {
    /// Inertias for a sphere of mass `mass` (kg) and radius `radius` (m), instantaneous
    /// modal stiffnesses `stiffness` (flattened side) and `stiffness_elongated` (J), bulk
    /// stiffness `bulk_stiffness` = K V (J), Poisson's ratio `poisson_ratio`, modal mass scale
    /// `scale` and breathing cap `cap`.
    pub fn new(
        mass: f64,
        radius: f64,
        stiffness: f64,
        stiffness_elongated: f64,
        bulk_stiffness: f64,
        poisson_ratio: f64,
        scale: f64,
        cap: f64,
    ) -> Self {
        let omega_l = lamb_n2_frequency(poisson_ratio);
        let flattening = 3.0 * mass * radius * radius / (omega_l * omega_l) * scale;
        let omega_flattening = (stiffness / flattening).sqrt();
        let affine = mass * radius * radius / 15.0;
        let limit = cap * omega_flattening;
        let breathing = affine.max(bulk_stiffness / (limit * limit));
        Self {
            flattening,
            breathing,
            omega_flattening,
            omega_elongated: (stiffness_elongated / flattening).sqrt(),
            omega_breathing: (bulk_stiffness / breathing).sqrt(),
        }
    }

    /// Small-amplitude period of the flattening mode (s): half a cycle on each side.
    pub fn period(&self) -> f64 {
        PI / self.omega_flattening + PI / self.omega_elongated
    }

    /// Period of a mode as stiff as the elongated side (s): what limits the time step.
    pub fn shortest_period(&self) -> f64 {
        2.0 * PI / self.omega_elongated.max(self.omega_flattening)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{NeoHookean, Ogden};

    /// Lamb's n = 2 frequencies from data/reference/README.md, 3 % suggested there; the
    /// root itself is exact, so 2e-4 (the reference's four digits).
    #[test]
    fn lamb_frequencies_match_reference() {
        assert!((lamb_n2_frequency(0.25) - 2.6399).abs() < 2e-4);
        assert!((lamb_n2_frequency(0.475) - 2.6636).abs() < 2e-4);
        assert!((lamb_n2_frequency(0.4999) - 2.6656).abs() < 2e-4);
    }

    fn laws() -> Vec<HyperelasticLaw> {
        vec![
            HyperelasticLaw::NeoHookean(NeoHookean {
                c10: 44_585.0,
                bulk_modulus: 3e6,
            }),
            HyperelasticLaw::Ogden(Ogden::with_shear_modulus(89_170.0, 2.8156, 3e6)),
            HyperelasticLaw::Ogden(Ogden::with_shear_modulus(89_170.0, 8.0, 3e6)),
        ]
    }

    /// The tabulated force is minus the derivative of the tabulated energy (central
    /// differences), the table reproduces the law between nodes (force 1e-5 |Q| + 1e-6 K,
    /// energy 1e-4 |U| + 1e-7 K, K the small-strain stiffness: a C2 cubic spline with
    /// h = 0.025 on Q has an error ~h^4 Q'''' / 384) and the small-strain stiffness of the
    /// table is 3 G V (1e-5).
    #[test]
    fn table_is_consistent_with_the_law() {
        let v = 6.86e-5;
        for law in laws() {
            let t = ModalElasticity::new(&law, 1.7, v);
            for k in 0..400 {
                let eps = -2.4 + 4.3 * k as f64 / 400.0 + 1e-3;
                let (u, q) = t.eval(eps);
                let (ue, qe) = ModalElasticity::exact(&law, 1.7, v, eps);
                let k = t.stiffness;
                assert!((u - ue).abs() < 1e-4 * ue.abs() + 1e-7 * k, "{eps}: U {u} vs {ue}");
                assert!((q - qe).abs() < 1e-5 * qe.abs() + 1e-6 * k, "{eps}: Q {q} vs {qe}");
                let h = 1e-6;
                let fd = -(t.eval(eps + h).0 - t.eval(eps - h).0) / (2.0 * h);
                assert!((fd - q).abs() < 1e-6 * (q.abs() + k), "{eps}: -dU {fd} vs Q {q}");
            }
            let h = 1e-4;
            let k_fd = (t.eval(-h).1 - t.eval(h).1) / (2.0 * h);
            let g = law.shear_modulus();
            assert!((t.stiffness / (3.0 * g * 1.7 * v) - 1.0).abs() < 1e-12);
            assert!(
                (k_fd / t.stiffness - 1.0).abs() < 1e-5,
                "stiffness {k_fd} vs {}",
                t.stiffness
            );
        }
    }

    /// With a compression scale the force is still minus the derivative of the energy
    /// (central differences, 1e-6 of the stiffness), the flattened side has c times the
    /// law's force and the elongated side the law's, and `force` agrees with `eval`.
    #[test]
    fn compression_scale_keeps_consistency() {
        let law = &laws()[0];
        let t = ModalElasticity::with_compression_scale(law, 1.0, 1.0, 0.2);
        let full = ModalElasticity::new(law, 1.0, 1.0);
        for k in 0..300 {
            let eps = -0.3 + 0.6 * k as f64 / 300.0 + 1e-4;
            let h = 1e-6;
            let fd = -(t.eval(eps + h).0 - t.eval(eps - h).0) / (2.0 * h);
            assert!((fd - t.eval(eps).1).abs() < 1e-6 * full.stiffness, "{eps}");
            assert!((t.force(eps) - t.eval(eps).1).abs() < 1e-9 * full.stiffness, "{eps}");
        }
        assert!((t.eval(-0.2).1 - 0.2 * full.eval(-0.2).1).abs() < 1e-12 * full.stiffness);
        assert_eq!(t.eval(0.2).1, full.eval(0.2).1);
    }

    /// Strain stiffening: at the same small-strain modulus, Ogden alpha > 2 resists large
    /// flattening more than neo-Hookean: at eps = -1 (aspect ratio 4.5) the restoring force of
    /// alpha = 2.8156 is 10.7 % larger, of alpha = 8 5.3 times (closed form
    /// Q = -(2G/alpha)(e^{alpha eps} - e^{-alpha eps/2}) V).
    #[test]
    fn ogden_stiffens_the_flattening() {
        let v = 1.0;
        let ls = laws();
        let q = |law: &HyperelasticLaw| ModalElasticity::exact(law, 1.0, v, -1.0).1;
        let r1 = q(&ls[1]) / q(&ls[0]);
        let r2 = q(&ls[2]) / q(&ls[0]);
        assert!((r1 - 1.107).abs() < 1e-3, "{r1}");
        assert!((r2 - 5.284).abs() < 1e-3, "{r2}");
    }
}
