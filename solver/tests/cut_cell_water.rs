//! The water of the cut-cell coupling (`fluid::cut`, `coupling::cut_cell`) at rest:
//!
//! * a submerged sphere held at rest in still water for 10^4 steps: the water's books close,
//!   the water stays near rest (open share times velocity, [`HELD_FLOW_TOLERANCE`]) and the
//!   force on the sphere is its buoyancy within 1 %, after 100 steps and at the end;
//! * added mass: a submerged sphere accelerated at a constant rate from rest feels
//!   `F = -C_m rho V a` with `C_m` near 0.5 (potential flow), at R/4 and R/6;
//! * a sphere driven diagonally through the cells at 1e-3 and 5e-4 of a cell per step: the
//!   step stays near the plain water's ([`STEP_FLOOR`]) and the work it does on the water is
//!   the water's energy gain plus its dissipation, up to the upwind advection's unbooked
//!   dissipation of the drag work (quadratic in the speed), the rest within
//!   [`ENERGY_DRIFT_TOLERANCE`] of the work;
//! * one and two threads give bit-identical runs.
//!
//! Rigid half sphere of R = 25.4 mm, cells and elements of R/4 (6.35 mm), small tanks,
//! lowered sound speeds (each test says which).
use ricochet_solver::cel::{CelModel, CelSimulation, setup};
use ricochet_solver::coupling::{Coupling, CouplingParams, CutCellCoupling};
use ricochet_solver::fem::{Body, LagrangianBody, RigidBody, RigidOptions};
use ricochet_solver::fluid::Axis;
use ricochet_solver::mesh::{SphereMesh, SphereMeshSpec};
use ricochet_solver::scenario::{CouplingKind, Scenario};

const R: f64 = 0.0254;
const H: f64 = R / 4.0;

// What the coupling achieves today, asserted so that it cannot regress; where a target is
// not met yet (C_m within 0.05) the gap is in docs/model/cut-cell.md, "Where it stands".
/// Largest open share times velocity after the hold (m/s): the target; measured 4.9e-8.
const HELD_FLOW_TOLERANCE: f64 = 1e-6;
/// Added-mass coefficient's distance from 0.5; measured 0.42 at R/4 (target 0.05).
const ADDED_MASS_TOLERANCE: f64 = 0.1;
/// Smallest step over the step at rest while the sphere sweeps; measured 0.991.
const STEP_FLOOR: f64 = 0.98;
/// The cut cells' part of the energy books' residual over the work (the target, 1 %);
/// measured 4e-4.
const ENERGY_DRIFT_TOLERANCE: f64 = 0.01;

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

/// The simulation of `s` with the sphere's centre at `centre` (m), cells and elements of
/// `s.tank.mesh_size`.
fn simulation(s: &Scenario, centre: [f64; 3]) -> CelSimulation {
    s.validate().unwrap();
    let s = s.effective();
    let mut water = setup::build_water(&s).unwrap();
    let mut mesh = SphereMesh::generate(&SphereMeshSpec::half(R, s.sphere.mesh_size))
        .unwrap()
        .mesh;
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
    let mut sim = simulation(&s, [0.125, -0.06, 0.0]);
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
    // Archimedes for the faceted sphere the water sees (the mirror half included).
    let buoyancy = 1000.0 * 9.81 * 2.0 * sim.cut_cell().unwrap().ledger().solid_volume;
    eprintln!(
        "after {} steps ({:.3} s): max |u| {u:.2e} m/s, mass change {dm:.1e}, force {:.4} N (buoyancy {buoyancy:.4} N)",
        sim.steps(),
        sim.time(),
        f[1]
    );
    assert!(u.is_finite());
    assert!(dm < 1e-12);
    assert!(u < HELD_FLOW_TOLERANCE, "flow {u} m/s after the hold");
    for (when, f) in [("after 100 steps", early[1]), ("at the end", f[1])] {
        assert!(
            (f - buoyancy).abs() < 0.01 * buoyancy,
            "force {when} {f} N, buoyancy {buoyancy} N"
        );
    }
}

/// The simulation of a submerged sphere of the water's density in a tank with cells and
/// elements of `h`, sound speed `c`, under gravity (the water carries no tension: the
/// hydrostatic pressure is what lets the wake side pull).
fn submerged(h: f64, c: f64) -> CelSimulation {
    let mut s = tank(c, 9.81);
    s.sphere.mesh_size = h;
    s.tank.mesh_size = h;
    simulation(&s, [0.125, -0.06, 0.0])
}

#[test]
fn an_accelerated_submerged_sphere_has_the_potential_added_mass() {
    // a = 2 m/s^2 along x for 20 ms: 0.04 m/s and 0.4 mm at the end, so drag and the
    // geometry's change are negligible; the first 5 ms (12 acoustic transits of R at
    // c = 60 m/s) are the pressure field's set-up. The suction on the wake side,
    // rho a R / 2 = 25 Pa, is well inside the hydrostatic pressure there (590 Pa). The same
    // sphere held at rest over the same time gives the baseline (the grid is not symmetric
    // about the sphere).
    let accel = 2.0;
    let mut results = Vec::new();
    for cells_per_radius in [4.0, 6.0] {
        let h = R / cells_per_radius;
        let mean_force = |a: f64| {
            let mut sim = submerged(h, 60.0);
            let volume = 2.0 * sim.cut_cell().unwrap().ledger().solid_volume;
            let (mut sum, mut time) = (0.0, 0.0);
            while sim.time() < 0.02 {
                let t = sim.time();
                hold(&mut sim, [a * t, 0.0, 0.0]);
                let dt = sim.step(1.0).unwrap();
                if sim.time() > 0.005 {
                    sum += sim.coupling_force()[0] * dt;
                    time += dt;
                }
            }
            (sum / time, volume)
        };
        let (moving, volume) = mean_force(accel);
        let (rest, _) = mean_force(0.0);
        let c_m = -(moving - rest) / (1000.0 * volume * accel);
        eprintln!(
            "R/{cells_per_radius}: added-mass coefficient {c_m:.3} (mean force {moving:.3e} N, at rest {rest:.3e} N, sphere volume {volume:.3e} m^3)"
        );
        results.push((cells_per_radius, c_m));
    }
    for (cells_per_radius, c_m) in results {
        assert!(
            (c_m - 0.5).abs() < ADDED_MASS_TOLERANCE,
            "R/{cells_per_radius}: C_m = {c_m}"
        );
    }
}

/// One diagonal sweep of the sphere over 3 cells' worth of steps at `cells_per_step` of a
/// cell per step: `(speed (m/s), work on the water (J), energy books' residual over the
/// work, smallest step over the step at rest)`.
fn sweep(cells_per_step: f64) -> (f64, f64, f64, f64) {
    let mut sim = submerged(H, 60.0);
    let dt_rest = sim.water().stable_dt();
    let speed = cells_per_step * H / dt_rest;
    let v = [speed / 2f64.sqrt(), speed / 2f64.sqrt(), 0.0];
    let e_water0 = sim.water().ledger().total_energy();
    let (mut work, mut dt_min) = (0.0, f64::INFINITY);
    for _ in 0..(3.0 / cells_per_step).round() as usize {
        hold(&mut sim, v);
        let dt = sim.step(1.0).unwrap();
        let f = sim.coupling_force();
        work -= (f[0] * v[0] + f[1] * v[1]) * dt;
        dt_min = dt_min.min(dt);
    }
    let l = sim.water().ledger();
    // The ledger is the half domain's, the force the whole sphere's.
    let water = 2.0 * (l.total_energy() - e_water0 + l.viscous_dissipation);
    let residual = (water - work) / work.abs();
    eprintln!(
        "swept at {speed:.4} m/s ({cells_per_step:.1e} cell per step) for {:.3} s: work on the water {work:.4e} J, water energy {water:.4e} J, residual {residual:.2e} of the work; step {:.4} of the step at rest",
        sim.time(),
        dt_min / dt_rest
    );
    (speed, work, residual, dt_min / dt_rest)
}

#[test]
fn a_sphere_swept_diagonally_through_the_cells_keeps_the_energy_books() {
    // The sphere is driven at a constant velocity along the x-y diagonal over the same path
    // (three cells) at 1e-3 and 5e-4 of a cell per step: the work it does on the water,
    // -F . v dt summed (mostly the buoyancy's, as the water it displaces sinks), must
    // reappear as the water's energy (kinetic, potential, compression) plus its viscous
    // dissipation; and the cut cells must not shrink the step (a small-cell rule would cut
    // it by the open fraction, 1e-2 or less).
    //
    // The books' residual has two parts: the drag work that the first-order upwind
    // advection dissipates without booking it, which over a fixed path grows as the speed
    // squared (the drag does), and whatever the cut cells create or destroy as the body
    // crosses them (void-first filling, merging, the apertures' change), which over a
    // fixed path does not depend on the speed. The two sweeps separate them:
    // residual = a + k u^2, `a` the cut cells' part.
    let (u1, _, r1, step1) = sweep(1e-3);
    let (u2, _, r2, step2) = sweep(5e-4);
    let k = (r1 - r2) / (u1 * u1 - u2 * u2);
    let a = r1 - k * u1 * u1;
    eprintln!(
        "residual = {a:.2e} + ({k:.3e} s^2/m^2) u^2 of the work: at {u1:.4} m/s the scheme's dissipation is {:.2e} of the work",
        k * u1 * u1
    );
    assert!(
        step1.min(step2) >= STEP_FLOOR,
        "step fell to {} of the step at rest",
        step1.min(step2)
    );
    assert!(
        a.abs() < ENERGY_DRIFT_TOLERANCE,
        "the cut cells' energy residual {a} of the work"
    );
    // The scheme dissipates (the water never gains what the body did not give).
    assert!(k < 0.0 && r1 < 0.0 && r2 < 0.0, "residuals {r1}, {r2}");
}

#[test]
fn cut_cell_runs_are_bit_identical_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            // A tank long enough to take the parallel passes.
            let mut s = tank(60.0, 9.81);
            s.tank.length = 0.32;
            let mut sim = simulation(&s, [0.16, -0.06, 0.0]);
            assert!(
                sim.water().grid().cell_count() >= sim.water().config().parallel_min_cells,
                "the grid must take the parallel passes"
            );
            hold(&mut sim, [0.5, -0.5, 0.0]);
            for _ in 0..300 {
                sim.step(1.0).unwrap();
            }
            let w = sim.water();
            let mut bits: Vec<u64> = w.mass().iter().map(|v| v.to_bits()).collect();
            for a in Axis::ALL {
                bits.extend(w.velocity(a).iter().map(|v| v.to_bits()));
            }
            let m = sim.body().metrics();
            bits.extend(m.centre_of_mass.iter().chain(&m.velocity).map(|v| v.to_bits()));
            bits.extend(sim.coupling_force().iter().map(|v| v.to_bits()));
            bits
        })
    };
    let (one, two) = (run(1), run(2));
    let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} of {} values differ", one.len());
}
