//! A fast entry at CI resolution: V_H at 30 deg of the seed's Table 7 (V0 = 38.9 m/s, the
//! compliant sphere, rho V0^2 = 10 G0), 12 mm sphere and water meshes, sound speed lowered to
//! 400 m/s (10 V0), the first 4 ms of the entry (first contact at once).
//!
//! * With the one-point element (Flanagan-Belytschko hourglass control) and no distortion
//!   control, a corner of a loaded element folds within the first millisecond (at 0.8 ms, det F at the element's centre still about 0.9);
//! * the default solid (selective-reduced element with distortion control,
//!   [`ricochet_solver::fem::formulation`]) carries the entry: no element inverts, the corner
//!   volume ratios stay positive, and the coupled energy balance stays within 2 % of E0.
use ricochet_solver::cel::{CelSimulation, build, run_detailed};
use ricochet_solver::fem::{Body, ElementFormulation, FemError, Solid, SolidOptions};
use ricochet_solver::run::{RunControl, RunError};
use ricochet_solver::scenario::Scenario;

fn fast_entry() -> Scenario {
    let mut s = Scenario::default();
    s.impact.v0 = 38.9;
    s.impact.beta = 30.0;
    s.sphere.mesh_size = 0.012;
    s.tank.mesh_size = 0.012;
    s.water.sound_speed = 400.0;
    s.duration = 0.004;
    s.outputs.snapshot_times.clear();
    s
}

/// The simulation of `s` with the sphere rebuilt with `options` (same mesh, material and
/// initial velocity).
fn with_options(s: &Scenario, options: impl Fn(SolidOptions) -> SolidOptions) -> CelSimulation {
    let s = s.effective();
    let mut model = build(&s).unwrap();
    let Body::Deformable(b) = &model.body else {
        unreachable!("a deformable sphere")
    };
    let mut solid = Solid::new(b.mesh().clone(), b.material().clone(), options(*b.options())).unwrap();
    let v = b.velocities();
    let (vx, vy, vz) = (v.x.to_vec(), v.y.to_vec(), v.z.to_vec());
    let w = solid.velocities_mut();
    w.x.copy_from_slice(&vx);
    w.y.copy_from_slice(&vy);
    w.z.copy_from_slice(&vz);
    model.body = Body::Deformable(Box::new(solid));
    CelSimulation::new(model, s.sphere.radius)
}

#[test]
fn one_point_element_folds_a_corner_in_the_fast_entry() {
    let s = fast_entry();
    let mut sim = with_options(&s, |o| SolidOptions {
        formulation: ElementFormulation::UniformGradient,
        distortion: None,
        ..o
    });
    let err = loop {
        match sim.step(1.0) {
            Ok(_) if sim.time() < s.duration => {}
            Ok(_) => panic!("the one-point element survived the fast entry"),
            Err(e) => break e,
        }
    };
    let RunError::Fem {
        time,
        source: FemError::InvertedElement { element, .. },
    } = err
    else {
        panic!("not an inverted element: {err}")
    };
    let Body::Deformable(b) = sim.body() else {
        unreachable!()
    };
    let f = b.element_deformation_gradient(element);
    let det =
        f[0] * (f[4] * f[8] - f[5] * f[7]) - f[1] * (f[3] * f[8] - f[5] * f[6]) + f[2] * (f[3] * f[7] - f[4] * f[6]);
    println!(
        "one-point element: element {element} folds a corner at {:.2} ms, centre det F {det:.3} just before",
        time * 1e3
    );
    assert!(time < 0.002, "{time}");
    assert!(det > 0.5, "the centre is not crushed: det F {det}");
}

#[test]
fn default_element_carries_the_fast_entry() {
    let s = fast_entry();
    let r = run_detailed(&s, &RunControl::default(), None).expect("the fast entry runs");
    let sm = &r.report.summary;
    println!(
        "default element: {:.1} ms simulated, energy balance error {:.2e} of E0, max AR {:.2}, hourglass+distortion energy {:.2e} J, steps {}",
        sm.final_time * 1e3,
        sm.energy_balance_error,
        sm.max_aspect_ratio,
        r.report.series.hourglass.iter().fold(0.0_f64, |m, &e| m.max(e)),
        r.report.steps
    );
    assert!(sm.final_time >= s.duration * (1.0 - 1e-9), "{}", sm.final_time);
    assert!(
        sm.energy_balance_error <= 0.02,
        "energy balance error {}",
        sm.energy_balance_error
    );
    // The sphere did deform strongly (this is the regime that folded the one-point element).
    assert!(sm.max_aspect_ratio > 1.2, "max AR {}", sm.max_aspect_ratio);
}
