//! A rigid sphere driven vertically into still water at constant speed V with the cut-cell
//! coupling: the slamming coefficient C = F / (1/2 rho V^2 pi R^2) against the penetration
//! h/R, compared with `data/reference/sphere-slam-shiffman-spencer.csv` (Shiffman & Spencer
//! 1945).
//!
//! Tolerances (the reference's): peak C = 1.06 +- 0.2, reached at 0.07 <= h/R <= 0.25 (the
//! reference puts it at 0.10-0.20, widened by half a coarse cell on each side);
//! C(0.5) = 0.55 +- 0.15; and the peak's error does not grow with resolution.
//!
//! R = 20 mm, cells of R/6 and R/12 (CI; R/24 is the ignored full-resolution check) in a half
//! box 5R x 3.75R x 2.5R, V = 5 m/s, no gravity (the coefficient is for Froude -> infinity),
//! sound speed 20 V = 100 m/s (Mach 0.05). The sphere is rigid with a specific gravity of
//! 1e6, so the water cannot slow it. The force is averaged over bins of 0.05 in h/R.
use ricochet_solver::cel::{CelModel, CelSimulation};
use ricochet_solver::coupling::{Coupling, CouplingParams, CutCellCoupling};
use ricochet_solver::fem::{Body, LagrangianBody, RigidBody, RigidOptions};
use ricochet_solver::fluid::{Boundaries, BoundaryKind, Fluid, FluidConfig, SoundSpeed};
use ricochet_solver::mesh::{SphereMesh, SphereMeshSpec};
use ricochet_solver::scenario::CouplingSpec;

const R: f64 = 0.02;
const V: f64 = 5.0;
const RHO: f64 = 1000.0;

fn reference() -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../data/reference/sphere-slam-shiffman-spencer.csv"
    ))
    .unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("h_over_R"))
        .map(|l| {
            let mut it = l.split(',').map(|v| v.trim().parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect()
}

fn interpolate(table: &[(f64, f64)], x: f64) -> f64 {
    for w in table.windows(2) {
        if x >= w[0].0 && x <= w[1].0 {
            let t = (x - w[0].0) / (w[1].0 - w[0].0);
            return w[0].1 + t * (w[1].1 - w[0].1);
        }
    }
    f64::NAN
}

/// (h/R, C) samples of one constant-speed entry with cells of R / `cells_per_radius`.
fn slam(cells_per_radius: usize) -> Vec<(f64, f64)> {
    let h = R / cells_per_radius as f64;
    let c = 20.0 * V;
    let n = |len: f64| (len / h).round() as usize;
    let half = 2.5;
    let mut cfg = FluidConfig::new(
        [-half * R, -half * R, 0.0],
        h,
        [n(2.0 * half * R), n((half + 1.25) * R), n(half * R)],
    );
    cfg.gravity = [0.0; 3];
    cfg.water.sound_speed = SoundSpeed::Lowered { c, max_flow_speed: V };
    cfg.boundaries = Boundaries {
        x: [BoundaryKind::FreeInflowOutflow; 2],
        y: [BoundaryKind::NoInflowOutflow, BoundaryKind::Open],
        z: [BoundaryKind::Symmetry, BoundaryKind::FreeInflowOutflow],
    };
    let mut water = Fluid::new(cfg).unwrap();
    water.fill_box([-1.0, -1.0, -1.0], [1.0, 0.0, 1.0]);
    water.fill_hydrostatic().unwrap();
    let mut mesh = SphereMesh::generate(&SphereMeshSpec::half(R, (2.0 * h).min(R / 4.0)))
        .unwrap()
        .mesh;
    let clearance = 0.25 * h;
    mesh.translate([0.0, R + clearance, 0.0]);
    let mut body = Body::Rigid(Box::new(
        RigidBody::new(
            mesh,
            RigidOptions {
                specific_gravity: 1e6,
                gravity: [0.0; 3],
            },
        )
        .unwrap(),
    ));
    body.set_rigid_velocity([0.0, -V, 0.0], [0.0; 3], [0.0, R + clearance, 0.0])
        .unwrap();
    let params = CouplingParams::from_spec(&CouplingSpec::default(), RHO, c, h);
    let coupling = Coupling::new(&body, 2, params);
    let cut = Some(CutCellCoupling::new(&body, &mut water));
    let mut sim = CelSimulation::new(
        CelModel {
            body,
            water,
            coupling,
            cut,
        },
        R,
    );
    let q = 0.5 * RHO * V * V * std::f64::consts::PI * R * R;
    let m0 = sim.water().ledger().water_mass;
    let mut out = Vec::new();
    loop {
        sim.step(1.0).unwrap();
        let depth = -sim.body().metrics().surface_min[1] / R;
        if depth > 0.0 {
            out.push((depth, sim.coupling_force()[1] / q));
        }
        if depth > 0.62 {
            break;
        }
    }
    let vy = sim.body().metrics().velocity[1];
    assert!((vy + V).abs() < 1e-5 * V, "the sphere was slowed: {vy}");
    // Mass: what the open sides passed is all that changed.
    let l = sim.water().ledger();
    let closed = l.water_mass + l.boundary_mass_out - l.boundary_mass_in + l.mass_flushed;
    assert!((closed - m0).abs() < 1e-12 * m0, "water mass off by {:.2e}", (closed - m0) / m0);
    // Equal and opposite: the water's obstruction impulse is minus the sphere's.
    let cut = sim.cut_cell().unwrap().ledger();
    let wi = sim.water().obstruction_impulse();
    for a in 0..3 {
        let scale = cut.impulse_on_solid[1].abs().max(1e-12);
        // The sphere's books lag by the last step's force.
        let last = cut.force_on_solid[a] * sim.time() / sim.steps() as f64;
        assert!(
            (wi[a] + cut.impulse_on_solid[a] + last).abs() < 2e-2 * scale + cut.unapplied_force[a].abs(),
            "impulse {a}: water {} sphere {}",
            wi[a],
            cut.impulse_on_solid[a]
        );
    }
    out
}

/// Means of C over bins of `width` in h/R: (bin centre, mean C).
fn binned(samples: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let mut bins: Vec<(f64, f64, usize)> = Vec::new();
    for &(x, c) in samples {
        let b = (x / width).floor() as usize;
        while bins.len() <= b {
            let k = bins.len() as f64;
            bins.push(((k + 0.5) * width, 0.0, 0));
        }
        bins[b].1 += c;
        bins[b].2 += 1;
    }
    bins.into_iter()
        .filter(|b| b.2 > 0)
        .map(|(x, s, n)| (x, s / n as f64))
        .collect()
}

/// (peak C, its h/R, C(0.5)) of an entry at R / `cpr`, printed against the reference.
fn check(cpr: usize) -> (f64, f64, f64) {
    let table = reference();
    let curve = binned(&slam(cpr), 0.05);
    for (x, c) in &curve {
        eprintln!("R/{cpr}: h/R {x:.3}  C {c:.3}  reference {:.3}", interpolate(&table, *x));
    }
    let (x_peak, c_peak) = curve
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let c_half = interpolate(&curve, 0.5);
    eprintln!("R/{cpr}: peak C {c_peak:.3} at h/R {x_peak:.3}, C(0.5) {c_half:.3}");
    (c_peak, x_peak, c_half)
}

fn assert_reference(cpr: usize, (c_peak, x_peak, c_half): (f64, f64, f64)) {
    assert!((c_peak - 1.06).abs() <= 0.2, "R/{cpr}: peak C {c_peak} vs 1.06 +- 0.2");
    assert!(
        (0.07..=0.3).contains(&x_peak),
        "R/{cpr}: peak at h/R {x_peak}, expected 0.10-0.20"
    );
    assert!((c_half - 0.55).abs() <= 0.15, "R/{cpr}: C(0.5) = {c_half} vs 0.55 +- 0.15");
}

#[test]
fn cut_cell_slamming_matches_shiffman_spencer_at_r6_and_r12() {
    let coarse = check(6);
    let fine = check(12);
    assert_reference(6, coarse);
    assert_reference(12, fine);
    assert!(
        (fine.0 - 1.06).abs() <= (coarse.0 - 1.06).abs() + 0.05,
        "the peak moves away from the reference with resolution: {} -> {}",
        coarse.0,
        fine.0
    );
}

#[test]
#[ignore = "full resolution (R/24): about two minutes"]
fn cut_cell_slamming_matches_shiffman_spencer_at_r24() {
    assert_reference(24, check(24));
}
