//! Hollow and cored balls in the FE sphere: the thick-shell n = 2 mode against the exact
//! elasticity solution, Reissner's thin shell between two plates, and a cored ball with one
//! material throughout against the solid ball.
use ricochet_solver::fem::{Solid, SolidOptions};
use ricochet_solver::material::{Elastomer, PronySeries};
use ricochet_solver::mesh::{BallLayout, BallMesh, Symmetry};

const R: f64 = 0.0254;
const RHO: f64 = 1050.0;
const NU: f64 = 0.25;
const G: f64 = 89_170.0;

fn elastic() -> Elastomer {
    Elastomer::neo_hookean(G, PronySeries::elastic(), NU, RHO)
}

// ---------------------------------------------------------------------------------------
// The exact n = 2 spheroidal modes of a hollow elastic sphere, free on both surfaces.
//
// Displacement u = grad phi + curl curl (r psi e_r), phi = f(r) P_n, psi = g(r) P_n, f and g
// combinations of the spherical Bessel functions j_n, y_n of k_p r and k_s r
// (k = omega / c). With u_r = U P_n, u_theta = V dP_n/dtheta:
//   phi part: U = f', V = f / r;           psi part: U = n(n+1) g / r, V = (r g)' / r;
//   sigma_rr / mu = (lambda/mu) div u + 2 U',  div u = -k_p^2 f (phi part), 0 (psi part);
//   sigma_rtheta / mu = U / r + V' - V / r.
// Zero traction at r = a and r = b for the four amplitudes gives a 4 x 4 determinant whose
// roots in omega are the frequencies (Lamb 1882; Shah, Teng and Lee 1969).
// ---------------------------------------------------------------------------------------

/// j_n(x) and y_n(x) for n = 0..=3 by upward recurrence.
fn sph_bessel(n: usize, x: f64) -> (f64, f64) {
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
fn radial(n: usize, k: f64, r: f64, second: bool) -> [f64; 3] {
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
fn traction_columns(n: usize, omega: f64, r: f64, cp: f64, cs: f64, lambda_over_mu: f64) -> [[f64; 2]; 4] {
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

fn det4(m: [[f64; 4]; 4]) -> f64 {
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
fn exact_n2_frequency(a: f64, b: f64, material: &Elastomer) -> f64 {
    let g = material.model.instantaneous_shear_modulus();
    let k = material.model.bulk_modulus();
    let lambda = k - 2.0 / 3.0 * g;
    let (cp, cs) = (((lambda + 2.0 * g) / RHO).sqrt(), (g / RHO).sqrt());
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
        assert!(lo < 20.0 * cs / b, "no n = 2 root found");
    }
}

/// The solid sphere's n = 2 fundamental from the same determinant's limit: Lamb's value
/// omega b / c_s = 2.6399 at nu = 0.25 (the root tabulated in `sphere_vibration.rs`) checks the
/// frequency equation above, with a nearly closed cavity.
#[test]
fn exact_frequency_equation_matches_lambs_solid_sphere() {
    let m = elastic();
    let w = exact_n2_frequency(1e-4 * R, R, &m);
    let cs = (m.model.instantaneous_shear_modulus() / RHO).sqrt();
    let nondim = w * R / cs;
    assert!((nondim - 2.6399).abs() < 0.01, "omega R / c_s = {nondim}");
}

/// Dominant angular frequency (rad/s) of a sampled signal: peak of the Hann-windowed
/// discrete-time Fourier transform, refined by golden-section search.
fn dominant_frequency(signal: &[f64], dt: f64, guess: f64) -> f64 {
    let n = signal.len();
    let mean = signal.iter().sum::<f64>() / n as f64;
    let power = |w: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, s) in signal.iter().enumerate() {
            let hann = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
            let (sn, cs) = (w * k as f64 * dt).sin_cos();
            re += (s - mean) * hann * cs;
            im -= (s - mean) * hann * sn;
        }
        re * re + im * im
    };
    // Coarse scan from 0.3 to 3 times the guess, then golden section around the best.
    let mut best = (0.0, 0.0);
    let steps = 400;
    for i in 0..=steps {
        let w = guess * (0.3 + 2.7 * i as f64 / steps as f64);
        let p = power(w);
        if p > best.1 {
            best = (w, p);
        }
    }
    let dw = 2.7 * guess / steps as f64;
    let (mut a, mut b) = (best.0 - dw, best.0 + dw);
    let gr = 0.618_033_988_749_895;
    for _ in 0..60 {
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if power(c) > power(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// The FE hollow ball's n = 2 frequency (rad/s): released with the velocity field
/// eps (-x, 2 y, -z) (the gradient of r^2 P_2 about y), the modal velocity
/// sum_a m_a v_a . (-x_a, 2 y_a, -z_a) recorded over six periods.
fn fe_n2_frequency(wall: f64, h: f64, guess: f64) -> f64 {
    let ball = BallMesh::generate(BallLayout::Hollow { wall }, R, h, Symmetry::PlaneZ).unwrap();
    let mesh = ball.mesh;
    let mut solid = Solid::new(mesh, elastic(), SolidOptions::without_gravity()).unwrap();
    let cs = (elastic().model.instantaneous_shear_modulus() / RHO).sqrt();
    let eps = 1e-3 * cs / R;
    {
        let x0 = solid.positions();
        let (px, py, pz) = (x0.x.to_vec(), x0.y.to_vec(), x0.z.to_vec());
        let v = solid.velocities_mut();
        for a in 0..px.len() {
            v.x[a] = -eps * px[a];
            v.y[a] = 2.0 * eps * py[a];
            v.z[a] = -eps * pz[a];
        }
    }
    let shape: Vec<[f64; 3]> = {
        let x0 = solid.positions();
        (0..x0.len()).map(|a| [-x0.x[a], 2.0 * x0.y[a], -x0.z[a]]).collect()
    };
    let period = 2.0 * std::f64::consts::PI / guess;
    let end = 6.0 * period;
    let sample = period / 40.0;
    let mut signal = Vec::new();
    let mut next = 0.0;
    while solid.time() < end {
        if solid.time() >= next {
            let v = solid.velocities();
            let m = solid.nodal_masses();
            let q: f64 = (0..v.len())
                .map(|a| m[a] * (v.x[a] * shape[a][0] + v.y[a] * shape[a][1] + v.z[a] * shape[a][2]))
                .sum();
            signal.push(q);
            next += sample;
        }
        let dt = solid.stable_dt().min(next - solid.time()).max(1e-12);
        solid.step(dt).unwrap();
    }
    dominant_frequency(&signal, sample, guess)
}

/// The hollow ball's n = 2 mode within 3 % of the exact thick-shell frequency at two wall
/// thicknesses, t / R = 0.25 and 0.5.
#[test]
fn hollow_n2_mode_matches_the_thick_shell_solution() {
    for (t_over_r, h) in [(0.25, R / 10.0), (0.5, R / 8.0)] {
        let wall = t_over_r * R;
        let exact = exact_n2_frequency(R - wall, R, &elastic());
        let fe = fe_n2_frequency(wall, h, exact);
        let err = fe / exact - 1.0;
        println!(
            "t/R {t_over_r}: exact {exact:.2} rad/s, FE {fe:.2} rad/s, error {:+.2} %",
            100.0 * err
        );
        assert!(err.abs() < 0.03, "t/R {t_over_r}: FE {fe} vs exact {exact}");
    }
}

/// A cored ball whose core has the shell's material is the one-material solid on the same
/// mesh to round-off (here: bit for bit), with the seed's viscoelastic material, spinning and
/// squeezed; its mass is exact to the mesh and its centre of mass at the centre.
#[test]
fn cored_ball_with_one_material_is_the_solid_ball() {
    let ball = BallMesh::generate(BallLayout::Cored { core_radius: 0.55 * R }, R, 0.006, Symmetry::PlaneZ).unwrap();
    let m = Elastomer::dragon_skin_10();
    let opts = SolidOptions::without_gravity();
    let mut layered = Solid::layered(
        ball.mesh.clone(),
        vec![m.clone(), m.clone()],
        ball.element_layer.clone(),
        None,
        opts,
    )
    .unwrap();
    let mut single = Solid::new(ball.mesh.clone(), m.clone(), opts).unwrap();
    let mass: f64 = layered.nodal_masses().iter().sum();
    assert!((mass - m.density * ball.mesh.volume()).abs() < 1e-12 * mass);
    let x0 = layered.positions();
    let cx: f64 = (0..x0.len()).map(|a| layered.nodal_masses()[a] * x0.x[a]).sum::<f64>() / mass;
    let cy: f64 = (0..x0.len()).map(|a| layered.nodal_masses()[a] * x0.y[a]).sum::<f64>() / mass;
    assert!(cx.abs() < 1e-15 && cy.abs() < 1e-15, "centre of mass ({cx}, {cy})");
    for s in [&mut layered, &mut single] {
        s.set_rigid_velocity([3.0, -1.0, 0.0], [0.0, 0.0, 40.0], [0.0; 3])
            .unwrap();
        let p: Vec<[f64; 2]> = {
            let x = s.positions();
            (0..x.len()).map(|a| [x.x[a], x.y[a]]).collect()
        };
        let v = s.velocities_mut();
        for (a, q) in p.iter().enumerate() {
            v.x[a] += 20.0 * q[0];
            v.y[a] -= 40.0 * q[1];
        }
    }
    for _ in 0..300 {
        let dt = layered.stable_dt();
        assert_eq!(dt, single.stable_dt());
        layered.step(dt).unwrap();
        single.step(dt).unwrap();
    }
    let (a, b) = (layered.positions(), single.positions());
    let worst = (0..a.len())
        .map(|i| {
            (a.x[i] - b.x[i])
                .abs()
                .max((a.y[i] - b.y[i]).abs())
                .max((a.z[i] - b.z[i]).abs())
        })
        .fold(0.0, f64::max);
    assert!(worst <= 1e-12 * R, "largest difference {worst} m");
    assert_eq!(layered.ledger(), single.ledger());
}

/// A cored ball with a stiffer, denser core: the nodal masses add up to rho_s V_s + rho_c V_c
/// of the meshed layers.
#[test]
fn cored_ball_mass_is_exact_to_the_mesh() {
    let ball = BallMesh::generate(BallLayout::Cored { core_radius: 0.5 * R }, R, 0.005, Symmetry::PlaneZ).unwrap();
    let shell = elastic();
    let core = Elastomer::neo_hookean(10.0 * G, PronySeries::elastic(), NU, 7800.0);
    let s = Solid::layered(
        ball.mesh.clone(),
        vec![shell, core],
        ball.element_layer.clone(),
        None,
        SolidOptions::without_gravity(),
    )
    .unwrap();
    let v = ball.layer_volumes();
    let exact = RHO * v[0] + 7800.0 * v[1];
    let mass: f64 = s.nodal_masses().iter().sum();
    assert!((mass / exact - 1.0).abs() < 1e-12, "{mass} vs {exact}");
}

/// Squeezes a ball between two rigid plates y = +-(R - delta) (kinematic contact: a node
/// that crosses a plate is put back on it), delta ramped over four periods of the lowest
/// n = 2 mode and held for four more with mass-proportional damping at the mode's frequency,
/// and returns the force on one plate (N, whole ball) and the inner pole's deflection (m).
fn plate_force(ball: BallMesh, material: Elastomer, delta: f64, omega1: f64) -> (f64, f64) {
    let mesh = ball.mesh;
    let top_inner = (0..mesh.node_count())
        .filter(|&a| mesh.x[a].abs() < 1e-12 && mesh.z[a].abs() < 1e-12 && mesh.y[a] > 0.0)
        .min_by(|&a, &b| mesh.y[a].total_cmp(&mesh.y[b]))
        .unwrap();
    let y_inner0 = mesh.y[top_inner];
    let mut solid = Solid::new(mesh, material, SolidOptions::without_gravity()).unwrap();
    let period = 2.0 * std::f64::consts::PI / omega1;
    let (ramp, end) = (4.0 * period, 8.0 * period);
    let c = omega1;
    let mut contact = Vec::new();
    while solid.time() < end {
        let t = solid.time();
        let s = (t / ramp).min(1.0);
        let plate = R - delta * s * s * (3.0 - 2.0 * s);
        // Damping forces.
        let damp: Vec<[f64; 3]> = {
            let v = solid.velocities();
            let m = solid.nodal_masses();
            (0..v.len())
                .map(|a| [-c * m[a] * v.x[a], -c * m[a] * v.y[a], -c * m[a] * v.z[a]])
                .collect()
        };
        {
            let f = solid.external_forces_mut();
            for (a, d) in damp.iter().enumerate() {
                f.x[a] += d[0];
                f.y[a] += d[1];
                f.z[a] += d[2];
            }
        }
        let dt = solid.stable_dt();
        solid.step(dt).unwrap();
        let s = (solid.time() / ramp).min(1.0);
        let plate = plate.min(R - delta * s * s * (3.0 - 2.0 * s));
        contact.clear();
        let ys: Vec<f64> = solid.positions().y.to_vec();
        let hit: Vec<(usize, f64)> = ys
            .iter()
            .enumerate()
            .filter(|(_, y)| y.abs() > plate)
            .map(|(a, y)| (a, plate * y.signum()))
            .collect();
        if !hit.is_empty() {
            let p = solid.positions_mut();
            for &(a, y) in &hit {
                p.y[a] = y;
            }
            let v = solid.velocities_mut();
            for &(a, _) in &hit {
                v.y[a] = 0.0;
            }
        }
        contact.extend(hit.iter().map(|h| h.0));
    }
    solid.evaluate_internal(0.0).unwrap();
    let f = solid.internal_forces();
    let ys = solid.positions().y.to_vec();
    let force: f64 = contact.iter().filter(|&&a| ys[a] > 0.0).map(|&a| f.y[a]).sum();
    let inner = y_inner0 - solid.positions().y[top_inner];
    // Half model: the whole ball's plate force is twice the simulated half's.
    (2.0 * force, inner)
}

/// The plate force of a hollow ball of wall `t_over_r` R pressed by `delta_over_t` t at each
/// plate, over Reissner's thin shell F = 4 E t^2 delta / (R sqrt(3 (1 - nu^2))) (delta the
/// deflection at each contact, half the plates' approach), on surface elements of R /
/// `divisions` with at least `layers` elements through the wall (the other meshes and
/// deflections in docs/guide/ball-designs.md were measured by changing these arguments).
/// Returns F / F_Reissner.
fn reissner_ratio(t_over_r: f64, delta_over_t: f64, divisions: f64, layers: usize) -> f64 {
    let t = t_over_r * R;
    let delta = delta_over_t * t;
    let m = elastic();
    let g = m.model.instantaneous_shear_modulus();
    let e = 2.0 * g * (1.0 + NU);
    let reissner = 4.0 * e * t * t * delta / (R * (3.0 * (1.0 - NU * NU)).sqrt());
    let omega1 = exact_n2_frequency(R - t, R, &m);
    let ball = BallMesh::generate_with_wall_layers(
        BallLayout::Hollow { wall: t },
        R,
        R / divisions,
        Symmetry::PlaneZ,
        layers,
    )
    .unwrap();
    let layers = ball.wall_layers;
    let (f, inner) = plate_force(ball, m, delta, omega1);
    println!(
        "t/R {}, delta/t {}, h R/{divisions}, {layers} layers through the wall: FE {f:.4e} N, Reissner {reissner:.4e} N, ratio {:.3}; inner pole deflection / delta {:.3}",
        t / R,
        delta / t,
        f / reissner,
        inner / delta
    );
    f / reissner
}

/// Reissner's thin shell between two plates at t / R = 0.1 and delta = t / 5, on surface
/// elements of R / 16 with two elements through the wall. Measured: 0.819 of Reissner. This
/// is not discretisation: R/8 and R/24 give 0.790 and 0.794, four layers 0.813, delta = t/20
/// 0.787 (docs/guide/ball-designs.md). The elastic wall of t/R = 0.1 is softer than the thin
/// shell (transverse shear, the wall's compression under the contact), so the test asserts
/// the band it measures (within 20 %), not the 10 % of the thin shell; the next test meets
/// 10 % where the wall is thin. 4-13 minutes on the loaded 2-core machine: run with
/// `--ignored`.
#[test]
#[ignore]
fn thin_shell_between_plates_follows_reissner() {
    let ratio = reissner_ratio(0.1, 0.2, 16.0, 2);
    assert!((ratio - 1.0).abs() < 0.20, "FE / Reissner {ratio}");
}

/// The same at t / R = 0.05 (the thin-shell regime), R / 16, two layers: within 10 % of
/// Reissner (measured 0.946). 4 minutes on the loaded 2-core machine: run with `--ignored`.
#[test]
#[ignore]
fn thinner_shell_between_plates_is_within_ten_percent_of_reissner() {
    let ratio = reissner_ratio(0.05, 0.2, 16.0, 2);
    assert!((ratio - 1.0).abs() < 0.10, "FE / Reissner {ratio}");
}

/// As the cavity shrinks the hollow ball's plate force rises to the solid ball's: at the same
/// approach the force grows with the wall, and a wall of 0.9 R is within 10 % of solid
/// (measured: 0.13495 N against 0.13494 N). 17 minutes on the loaded 2-core machine: run
/// with `--ignored`.
#[test]
#[ignore]
fn hollow_ball_tends_to_the_solid_ball_as_the_cavity_shrinks() {
    let delta = 0.01 * R;
    let m = elastic();
    let h = R / 8.0;
    let omega_solid = exact_n2_frequency(1e-4 * R, R, &m);
    let mut forces = Vec::new();
    for t_over_r in [0.2, 0.5, 0.9] {
        let wall = t_over_r * R;
        let omega1 = exact_n2_frequency(R - wall, R, &m);
        let ball = BallMesh::generate(BallLayout::Hollow { wall }, R, h, Symmetry::PlaneZ).unwrap();
        let (f, _) = plate_force(ball, m.clone(), delta, omega1);
        println!("t/R {t_over_r}: plate force {f:.4e} N");
        forces.push(f);
    }
    let solid = BallMesh::generate(BallLayout::Solid, R, h, Symmetry::PlaneZ).unwrap();
    let (fs, _) = plate_force(solid, m, delta, omega_solid);
    println!("solid: plate force {fs:.4e} N");
    for w in forces.windows(2) {
        assert!(w[1] > w[0], "force must grow with the wall: {forces:?}");
    }
    let last = *forces.last().unwrap();
    assert!((last / fs - 1.0).abs() < 0.10, "t/R 0.9: {last} N vs solid {fs} N");
}
