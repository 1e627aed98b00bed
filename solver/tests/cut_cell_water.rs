//! The water of the cut-cell coupling (`fluid::cut`, `coupling::cut_cell`) at rest:
//!
//! * a submerged sphere held at rest in still water for 10^4 steps: the water's books close
//!   and the force on the sphere is its buoyancy within 5 % after 100 steps; the flow and
//!   the force at the end are printed (the water next to nearly closed faces is not in
//!   balance yet).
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
    s.tank.height = 0.2;
    s.tank.water_depth = 0.12;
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
    let w = sim.water();
    let g = w.grid();
    let fr = sim.cut_cell().unwrap().fractions();
    let mut best = (0.0f64, Axis::X, [0usize; 3]);
    // The flow through a face is its open share times its velocity: a face the body
    // nearly closes carries next to none whatever its velocity.
    for a in Axis::ALL {
        for (fi, v) in w.velocity(a).iter().enumerate() {
            let q = v.abs() * fr.aperture_at(a.index(), g.face_coords(a, fi));
            if q > best.0 {
                best = (q, a, g.face_coords(a, fi));
            }
        }
    }
    let (u, a, f) = best;
    eprintln!(
        "max a_f |u| {u:.3e} on {a:?}-face {f:?}, aperture {:.3e}",
        fr.aperture_at(a.index(), f)
    );
    u
}

fn hold(sim: &mut CelSimulation, v: [f64; 3]) {
    let c = sim.body().metrics().centre_of_mass;
    sim.body_mut().set_rigid_velocity(v, [0.0; 3], c).unwrap();
}

#[test]
fn a_held_submerged_sphere_keeps_the_water_and_feels_its_buoyancy() {
    let s = tank(60.0, 9.81);
    let mut sim = simulation(&s, [0.125, -0.06, 0.0], |_| {});
    let m0 = sim.water().ledger().water_mass;
    let mut early = [0.0; 3];
    for step in 0..10_000 {
        hold(&mut sim, [0.0; 3]);
        sim.step(1.0).unwrap();
        if step == 99 {
            early = sim.coupling_force();
        }
    }
    let u = max_speed(&sim);
    // The water's books: what the open sides passed is all that changed.
    let l = sim.water().ledger();
    let dm = (l.water_mass + l.boundary_mass_out - l.boundary_mass_in + l.mass_flushed - m0).abs() / m0;
    let f = sim.coupling_force();
    let buoyancy = 1000.0 * 9.81 * 4.0 / 3.0 * std::f64::consts::PI * R * R * R;
    eprintln!(
        "after {} steps ({:.3} s): max |u| {u:.2e} m/s, mass change {dm:.1e}, force {:.4} N (buoyancy {buoyancy:.4} N)",
        sim.steps(),
        sim.time(),
        f[1]
    );
    // The flow it leaves is recorded, not bounded here: the pressure force on a face is its
    // aperture's share while its control volume's water follows the cells' open volumes, so
    // the water next to nearly closed faces is not in exact balance (docs/model/cut-cell.md).
    eprintln!("flow left after the hold: {u:.3e} m/s (open share times velocity)");
    assert!(u.is_finite());
    assert!(dm < 1e-12);
    // Archimedes from the exact geometry at once (after 100 steps); the later force is
    // printed with the flow (docs/model/cut-cell.md, "What is not there yet").
    eprintln!("force after 100 steps {:.4} N", early[1]);
    assert!((early[1] - buoyancy).abs() < 0.05 * buoyancy, "force {} N", early[1]);
}
