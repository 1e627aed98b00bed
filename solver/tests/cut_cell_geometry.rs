//! The cut-cell geometry (`coupling::cut_cell`): the solid fractions and face apertures a
//! sphere's surface mesh leaves to the water.
//!
//! * volume: `sum (1 - theta) h^3` equals the faceted body's volume (its surface triangles'
//!   divergence-theorem volume, computed here independently) to 1e-12 relative;
//! * closure: per cell `sum_f (1 - a_f) h^2 n_f + integral n dA = 0` to round-off;
//! * continuity: a node moved by 1e-9 h changes every fraction by O(1e-9).
//!
//! Half sphere of R = 25.4 mm, 6 mm elements, in 6 mm and 4.1 mm cells at an offset that
//! puts no node on a grid plane.
use ricochet_solver::coupling::CutCellCoupling;
use ricochet_solver::fem::{Body, LagrangianBody, RigidBody, RigidOptions};
use ricochet_solver::fluid::{Fluid, FluidConfig, SolidFractions};
use ricochet_solver::mesh::{HexMesh, SphereMesh, SphereMeshSpec};

const R: f64 = 0.0254;

fn mesh_at(centre: [f64; 3]) -> HexMesh {
    let mut mesh = SphereMesh::generate(&SphereMeshSpec::half(R, 0.006)).unwrap().mesh;
    mesh.translate(centre);
    mesh
}

fn body(mesh: HexMesh) -> Body {
    Body::Rigid(Box::new(RigidBody::new(mesh, RigidOptions::default()).unwrap()))
}

fn water(h: f64) -> Fluid {
    let n = [(0.2 / h) as usize, (0.2 / h) as usize, (0.1 / h) as usize];
    Fluid::new(FluidConfig::new([0.0, -0.1, 0.0], h, n)).unwrap()
}

fn fractions(b: &Body, h: f64) -> SolidFractions {
    let mut w = water(h);
    CutCellCoupling::new(b, &mut w).fractions().clone()
}

/// Volume enclosed by the surface quads split into four triangles about their centroids,
/// with the symmetry plane z = 0 (x . n = 0 there): (1/3) sum over triangles of centroid . S.
fn faceted_volume(b: &Body) -> f64 {
    let m = b.mesh();
    let p = b.positions();
    let mut v = 0.0;
    for q in &m.surface_faces {
        let x: Vec<[f64; 3]> = q.iter().map(|&a| p.get(a)).collect();
        let c: [f64; 3] = std::array::from_fn(|k| 0.25 * (x[0][k] + x[1][k] + x[2][k] + x[3][k]));
        for t in 0..4 {
            let (a, bb) = (x[t], x[(t + 1) % 4]);
            let e1 = [bb[0] - a[0], bb[1] - a[1], bb[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let s = [
                0.5 * (e1[1] * e2[2] - e1[2] * e2[1]),
                0.5 * (e1[2] * e2[0] - e1[0] * e2[2]),
                0.5 * (e1[0] * e2[1] - e1[1] * e2[0]),
            ];
            let g: [f64; 3] = std::array::from_fn(|k| (a[k] + bb[k] + c[k]) / 3.0);
            v += (g[0] * s[0] + g[1] * s[1] + g[2] * s[2]) / 3.0;
        }
    }
    v
}

#[test]
fn solid_volume_is_the_faceted_volume() {
    for (h, centre) in [(0.006, [0.1013, 0.0031, 0.0]), (0.0041, [0.0977, -0.0123, 0.0])] {
        let b = body(mesh_at(centre));
        let fr = fractions(&b, h);
        let vs = fr.solid_volume(h);
        let vf = faceted_volume(&b);
        let rel = (vs - vf).abs() / vf;
        eprintln!("h = {h}: solid volume {vs:.9e} m^3, faceted {vf:.9e} m^3, relative {rel:.1e}");
        assert!(rel < 1e-12, "relative volume error {rel:.2e}");
        // And it is the half ball's volume to the faceting error (3 % at 6 mm elements).
        let ball = 2.0 / 3.0 * std::f64::consts::PI * R * R * R;
        assert!((vs - ball).abs() / ball < 0.05);
    }
}

#[test]
fn each_cell_closes() {
    let h = 0.006;
    let b = body(mesh_at([0.1013, 0.0031, 0.0]));
    let fr = fractions(&b, h);
    let d = fr.dims;
    let mut worst = 0.0f64;
    let mut cut = 0;
    for k in 0..d[2] {
        for j in 0..d[1] {
            for i in 0..d[0] {
                let c = [fr.lo[0] + i, fr.lo[1] + j, fr.lo[2] + k];
                let s = fr.surface_at(c);
                if s != [0.0; 3] {
                    cut += 1;
                }
                for a in 0..3 {
                    let mut hi = c;
                    hi[a] += 1;
                    // Solid share of the faces times their outward normals, plus the surface.
                    let sum = (fr.aperture_at(a, c) - fr.aperture_at(a, hi)) * h * h + s[a];
                    worst = worst.max(sum.abs() / (h * h));
                }
            }
        }
    }
    eprintln!("{cut} cut cells; worst closure {worst:.1e} of h^2");
    assert!(cut > 50);
    assert!(worst < 1e-12, "closure error {worst:.2e} of h^2");
}

#[test]
fn fractions_are_continuous_in_the_node_positions() {
    let h = 0.006;
    let centre = [0.1013, 0.0031, 0.0];
    let base = fractions(&body(mesh_at(centre)), h);
    let mut moved = mesh_at(centre);
    // A surface node near the bottom, moved by 1e-9 h in each direction.
    let node = moved.surface_nodes[moved.surface_nodes.len() / 3];
    moved.x[node] += 1e-9 * h;
    moved.y[node] -= 1e-9 * h;
    moved.z[node] += 0.5e-9 * h;
    let other = fractions(&body(moved), h);
    assert_eq!(base.dims, other.dims);
    let mut worst = 0.0f64;
    let mut changed = 0;
    for (a, b) in base.open.iter().zip(&other.open) {
        worst = worst.max((a - b).abs());
        changed += usize::from(a != b);
    }
    for ax in 0..3 {
        for (a, b) in base.aperture[ax].iter().zip(&other.aperture[ax]) {
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!("{changed} open fractions changed, by at most {worst:.1e}");
    assert!(changed > 0, "the move must change something");
    assert!(worst < 1e-8, "a 1e-9 h move changed a fraction by {worst:.2e}");
}
