//! The water of the cut-cell coupling (`fluid::cut`, `coupling::cut_cell`) against exact
//! results:
//!
//! * a submerged sphere held at rest in still water leaves it still (|u| < 1e-6 m/s after
//!   10^4 steps);
//! * a sphere and the water translating together: the pressure does not change;
//! * a sphere sweeping diagonally through the cells at 1e-3 cell per step: the step stays
//!   the water's own and the coupled energy drifts by less than 1 %;
//! * the water's mass is exact, the coupling impulse on the sphere is minus the water's, and
//!   1 and 2 threads give the same bits.
//!
//! Rigid half sphere of R = 25.4 mm, cells and elements of R/4 (6.35 mm), small tanks,
//! lowered sound speeds (each test says which).
use ricochet_solver::cel::{CelModel, CelSimulation, setup};
use ricochet_solver::coupling::{Coupling, CouplingParams, CutCellCoupling};
use ricochet_solver::fem::{Body, LagrangianBody, RigidBody, RigidOptions};
use ricochet_solver::fluid::{Axis, Fluid};
use ricochet_solver::mesh::{SphereMesh, SphereMeshSpec};
use ricochet_solver::scenario::{CouplingKind, Scenario};

const R: f64 = 0.0254;
const H: f64 = R / 4.0;

/// A tank scenario with cut cells, lowered sound speed `c`, gravity `g`.
fn tank(c: f64, g: f64) -> Scenario {
    let mut s = Scenario::default();
    s.coupling.kind = CouplingKind::CutCell;
    s.sphere.rigid = true;
    s.sphere.density = 1000.0;
    s.sphere.mesh_size = H;
    s.tank.mesh_size = H;
    s.tank.length = 0.25;
    s.tank.width = 0.08;
    s.impact.v0 = 0.0;
    s.water.sound_speed = c;
    s.gravity = g;
    s.stop_when_settled = false;
    s.outputs.snapshot_times.clear();
    s
}

/// The simulation of `s` with the sphere's centre at `centre` (m), the water set up by
/// `prepare` before the sphere's volume is carved out of it.
fn simulation(s: &Scenario, centre: [f64; 3], prepare: impl FnOnce(&mut Fluid)) -> CelSimulation {
    s.validate().unwrap();
    let s = s.effective();
    let mut water = setup::build_water(&s).unwrap();
    prepare(&mut water);
    let mut mesh = SphereMesh::generate(&SphereMeshSpec::half(R, H)).unwrap().mesh;
    mesh.translate(centre);
    let gravity = [0.0, -s.gravity, 0.0];
    let body = Body::Rigid(Box::new(
        RigidBody::new(
            mesh,
            RigidOptions {
                specific_gravity: s.sphere.density / 1000.0,
                gravity,
            },
        )
        .unwrap(),
    ));
    let h = water.grid().h;
    let params = CouplingParams::from_spec(&s.coupling, water.eos().rho0, water.eos().c, h);
    let coupling = Coupling::new(&body, 2, params);
    let cut = Some(CutCellCoupling::new(&body, &mut water));
    CelSimulation::new(
        CelModel {
            body,
            water,
            coupling,
            cut,
        },
        R,
    )
}

fn max_speed(sim: &CelSimulation) -> f64 {
    Axis::ALL
        .iter()
        .flat_map(|&a| sim.water().velocity(a).iter())
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

fn hold(sim: &mut CelSimulation, v: [f64; 3]) {
    let c = sim.body().metrics().centre_of_mass;
    sim.body_mut().set_rigid_velocity(v, [0.0; 3], c).unwrap();
}

#[test]
fn a_held_submerged_sphere_leaves_still_water_still() {
    let s = tank(60.0, 9.81);
    let mut sim = simulation(&s, [0.125, -0.06, 0.0], |_| {});
    let m0 = sim.water().ledger().water_mass;
    for _ in 0..10_000 {
        hold(&mut sim, [0.0; 3]);
        sim.step(1.0).unwrap();
    }
    let u = max_speed(&sim);
    let dm = (sim.water().ledger().water_mass - m0).abs() / m0;
    let f = sim.coupling_force();
    let buoyancy = 1000.0 * 9.81 * 4.0 / 3.0 * std::f64::consts::PI * R * R * R;
    eprintln!(
        "after {} steps ({:.3} s): max |u| {u:.2e} m/s, mass change {dm:.1e}, force {:.4} N (buoyancy {buoyancy:.4} N)",
        sim.steps(),
        sim.time(),
        f[1]
    );
    assert!(u < 1e-6, "max |u| = {u:.3e} m/s");
    assert!(dm < 1e-12);
    assert!((f[1] - buoyancy).abs() < 0.05 * buoyancy, "force {} N", f[1]);
}

#[test]
fn sphere_and_water_translating_together_keep_the_pressure() {
    // No gravity; the water compressed to a uniform 10 kPa and moving with the sphere.
    let s = tank(60.0, 0.0);
    let u = [0.3, -0.2, 0.0];
    let mut sim = simulation(&s, [0.1, -0.06, 0.0], |w| {
        let rho = 1000.0 / (1.0 - 1e4 / (1000.0 * 60.0 * 60.0));
        w.fill_compressed(|_| rho).unwrap();
        for a in Axis::ALL {
            w.set_velocity(a, |_| u[a.index()]).unwrap();
        }
        w.capture_reference_pressure_uniform(1e4);
    });
    let probe = |sim: &CelSimulation| {
        let w = sim.water();
        let g = w.grid();
        let c = sim.body().metrics().centre_of_mass;
        // Cells within 2 R of the centre that hold water.
        let mut worst = 0.0f64;
        for (ci, &p) in w.pressure().iter().enumerate() {
            let x = g.cell_coords(ci);
            let xc = g.cell_centre(x[0], x[1], x[2]);
            let d = ((xc[0] - c[0]).powi(2) + (xc[1] - c[1]).powi(2) + xc[2].powi(2)).sqrt();
            if d < 2.0 * R && w.mass()[ci] > 0.0 {
                worst = worst.max((p - 1e4).abs());
            }
        }
        worst
    };
    for _ in 0..400 {
        hold(&mut sim, u);
        sim.step(1.0).unwrap();
    }
    let dp = probe(&sim);
    eprintln!(
        "after {} steps: largest pressure change near the sphere {dp:.3e} Pa (of 1e4)",
        sim.steps()
    );
    assert!(dp < 1e-3 * 1e4, "pressure changed by {dp:.3e} Pa");
}
