//! Meshes of solid, hollow and cored balls: the cubed-sphere O-grid with an inner spherical
//! surface.
//!
//! * **solid**: the 7-block O-grid of [`super::sphere`], unchanged (one layer).
//! * **hollow** (outer radius R, inner radius R_i = R - t): the six shell blocks alone, n x n
//!   cells per face and m >= 2 layers through the wall. A node at face coordinates
//!   (u, v) in [-1, 1]^2 and radial fraction s in [0, 1] sits at
//!
//!   x = (R_i + s (R - R_i)) d,  d = w / |w|,  w = e_face + tan(pi u / 4) e_1 + tan(pi v / 4) e_2
//!
//!   (equiangular on every sphere r = const, so both the outer and the cavity surface are
//!   exact spheres at the nodes). The cavity's faces are kept apart from the wetted surface
//!   ([`super::HexMesh::cavity_faces`]).
//! * **cored** (core radius R_c): the solid O-grid of radius R_c (its inner cube scaled to
//!   the core) is the core, layer 1; shell layers of the same equiangular grid from R_c to R
//!   are the outer layer 0. The core's surface nodes are the shell's innermost nodes (one
//!   node each, merged), so the interface is conforming: no tie is needed.
//!
//! Layer 0 is always the outer layer (the one the water touches); `element_layer[e]` names
//! the layer of element e. The nominal element size h sets n (the even number nearest to
//! (pi/2) R / h, so surface faces are about h wide) and the wall layers
//! max(2, round(t / h)).
use std::f64::consts::FRAC_PI_4;

use super::sphere::{SphereMesh, SphereMeshSpec};
use super::{HexMesh, MeshError, NodeMerger, Symmetry};

/// What kind of ball to mesh (lengths in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BallLayout {
    /// Solid: one material throughout.
    Solid,
    /// A spherical shell of outer radius R and wall thickness `wall` (m), 0 < wall < R.
    Hollow {
        /// Wall thickness t (m).
        wall: f64,
    },
    /// A core of radius `core_radius` (m), 0 < R_c < R, inside an outer shell.
    Cored {
        /// Core radius R_c (m).
        core_radius: f64,
    },
}

/// A ball mesh with each element's layer.
#[derive(Debug, Clone, PartialEq)]
pub struct BallMesh {
    /// The mesh, centred on the origin.
    pub mesh: HexMesh,
    /// Layer of each element: 0 the outer layer (the whole ball when solid), 1 the core.
    pub element_layer: Vec<u8>,
    /// Cells along each edge of a cube face (even).
    pub face_cells: usize,
    /// Element layers through the outer wall (hollow, cored) or the O-grid's shell layers
    /// (solid).
    pub wall_layers: usize,
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// The equiangular unit direction of face `axis` (outward sign `sign`) at face coordinates
/// (u, v), computed as [`super::sphere`] computes its surface nodes.
fn direction(axis: usize, sign: f64, u: f64, v: f64) -> [f64; 3] {
    let mut w = [0.0; 3];
    w[axis] = sign;
    w[(axis + 1) % 3] = (FRAC_PI_4 * u).tan();
    w[(axis + 2) % 3] = (FRAC_PI_4 * v).tan();
    let len = norm(w);
    w.map(|c| c / len)
}

/// Appends the six shell blocks between radii `r_in` and `r_out` (m): n x n cells per face,
/// `layers` cells through the wall, tagged `layer`.
#[allow(clippy::too_many_arguments)]
fn add_shell(
    nodes: &mut NodeMerger,
    elements: &mut Vec<[usize; 8]>,
    tags: &mut Vec<u8>,
    n: usize,
    layers: usize,
    r_in: f64,
    r_out: f64,
    half: bool,
    layer: u8,
) {
    let logical = |i: usize| -1.0 + 2.0 * i as f64 / n as f64;
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            for r in 0..layers {
                for j in 0..n {
                    for i in 0..n {
                        let corners: [[f64; 3]; 8] = std::array::from_fn(|c| {
                            let [di, dj, dr] = super::HEX_NATURAL[c].map(|s| usize::from(s > 0.0));
                            let k = r + dr;
                            let rho = if k == layers {
                                r_out
                            } else if k == 0 {
                                r_in
                            } else {
                                r_in + (r_out - r_in) * k as f64 / layers as f64
                            };
                            direction(axis, sign, logical(i + di), logical(j + dj)).map(|c| c * rho)
                        });
                        if half {
                            let zc: f64 = corners.iter().map(|p| p[2]).sum::<f64>() / 8.0;
                            if zc < 0.0 {
                                continue;
                            }
                        }
                        elements.push(corners.map(|p| nodes.insert(p)));
                        tags.push(layer);
                    }
                }
            }
        }
    }
}

impl BallMesh {
    /// Meshes a ball of radius `radius` (m) with nominal element size `element_size` (m) and
    /// the given symmetry. Errors name the parameter.
    pub fn generate(layout: BallLayout, radius: f64, element_size: f64, symmetry: Symmetry) -> Result<Self, MeshError> {
        Self::generate_with_wall_layers(layout, radius, element_size, symmetry, 2)
    }

    /// As [`BallMesh::generate`], with at least `min_wall_layers` (>= 2) element layers
    /// through the wall of a hollow or cored ball: a thin wall resolved through its thickness
    /// without refining the surface.
    pub fn generate_with_wall_layers(
        layout: BallLayout,
        radius: f64,
        element_size: f64,
        symmetry: Symmetry,
        min_wall_layers: usize,
    ) -> Result<Self, MeshError> {
        let min_layers = min_wall_layers.max(2);
        let spec = SphereMeshSpec {
            symmetry,
            ..SphereMeshSpec::half(radius, element_size)
        };
        spec.validate()?;
        let bad = |field, value, reason| Err(MeshError::InvalidParameter { field, value, reason });
        match layout {
            BallLayout::Solid => {
                let m = SphereMesh::generate(&spec)?;
                let count = m.mesh.element_count();
                Ok(Self {
                    mesh: m.mesh,
                    element_layer: vec![0; count],
                    face_cells: m.cube_cells,
                    wall_layers: m.shell_layers,
                })
            }
            BallLayout::Hollow { wall } => {
                if !(wall.is_finite() && wall > 0.0 && wall < radius) {
                    return bad("wall", wall, "must lie in (0, radius)");
                }
                if wall < 1e-3 * radius {
                    return bad("wall", wall, "thinner than radius / 1000");
                }
                let n = spec.cube_cells().max(4);
                let layers = ((wall / element_size).round() as usize).max(min_layers);
                let tol = 1e-9 * radius;
                let mut nodes = NodeMerger::new(tol);
                let (mut elements, mut tags) = (Vec::new(), Vec::new());
                let half = symmetry == Symmetry::PlaneZ;
                add_shell(
                    &mut nodes,
                    &mut elements,
                    &mut tags,
                    n,
                    layers,
                    radius - wall,
                    radius,
                    half,
                    0,
                );
                let NodeMerger { x, y, z, .. } = nodes;
                let mut mesh = HexMesh::from_parts(x, y, z, elements, symmetry, tol)?;
                let r_mid = radius - 0.5 * wall;
                mesh.split_cavity(|m, f| {
                    let c: [f64; 3] = std::array::from_fn(|i| f.iter().map(|&a| m.node(a)[i]).sum::<f64>() / 4.0);
                    norm(c) < r_mid
                });
                Ok(Self {
                    mesh,
                    element_layer: tags,
                    face_cells: n,
                    wall_layers: layers,
                })
            }
            BallLayout::Cored { core_radius } => {
                if !(core_radius.is_finite() && core_radius > 0.0 && core_radius < radius) {
                    return bad("core_radius", core_radius, "must lie in (0, radius)");
                }
                let wall = radius - core_radius;
                if wall < 1e-3 * radius {
                    return bad("core_radius", core_radius, "leaves a wall thinner than radius / 1000");
                }
                // The core's O-grid with the face cells the whole ball's surface needs.
                let n = spec.cube_cells().max(4);
                let core_h = std::f64::consts::FRAC_PI_2 * core_radius / n as f64;
                let core_spec = SphereMeshSpec {
                    radius: core_radius,
                    element_size: core_h,
                    ..spec
                };
                let core = SphereMesh::generate(&core_spec)?;
                if core.cube_cells != n {
                    return Err(MeshError::Inconsistent {
                        reason: format!("core grid has {} face cells, the shell {n}", core.cube_cells),
                    });
                }
                let layers = ((wall / element_size).round() as usize).max(min_layers);
                let tol = 1e-9 * radius;
                let mut nodes = NodeMerger::new(tol);
                let mut elements = Vec::new();
                let mut tags = Vec::new();
                let cm = &core.mesh;
                let map: Vec<usize> = (0..cm.node_count()).map(|a| nodes.insert(cm.node(a))).collect();
                for conn in &cm.elements {
                    elements.push(conn.map(|a| map[a]));
                    tags.push(1);
                }
                let half = symmetry == Symmetry::PlaneZ;
                add_shell(
                    &mut nodes,
                    &mut elements,
                    &mut tags,
                    n,
                    layers,
                    core_radius,
                    radius,
                    half,
                    0,
                );
                let NodeMerger { x, y, z, .. } = nodes;
                let mesh = HexMesh::from_parts(x, y, z, elements, symmetry, tol)?;
                Ok(Self {
                    mesh,
                    element_layer: tags,
                    face_cells: n,
                    wall_layers: layers,
                })
            }
        }
    }

    /// Number of layers (the largest tag plus one).
    pub fn layer_count(&self) -> usize {
        self.element_layer.iter().copied().max().map_or(1, |m| m as usize + 1)
    }

    /// Volume of each layer (m^3), exact for the trilinear elements.
    pub fn layer_volumes(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.layer_count()];
        for (e, vol) in self.mesh.element_volumes().into_iter().enumerate() {
            v[self.element_layer[e] as usize] += vol;
        }
        v
    }

    /// Volume enclosed by the cavity faces (m^3; 0 without a cavity), by the divergence
    /// theorem over the faces as [`cavity_volume`] evaluates it.
    pub fn cavity_volume(&self) -> f64 {
        let m = &self.mesh;
        cavity_volume(&m.x, &m.y, &m.z, &m.cavity_faces)
    }
}

/// Volume (m^3) bounded by `faces` (normals out of the solid, into the cavity) in the node
/// arrays `x, y, z` (m): V = -1/3 sum_f c_f . A_f with c_f the mean of the face's corners and
/// A_f = (x2 - x0) x (x3 - x1) / 2 its vector area. A half model's cavity is open on the
/// plane z = 0, where x . n = 0, so the sum is exact for the half too (and invariant under
/// the in-plane motions a half model allows).
pub fn cavity_volume(x: &[f64], y: &[f64], z: &[f64], faces: &[[usize; 4]]) -> f64 {
    let mut v = 0.0;
    for f in faces {
        let p = |k: usize| [x[f[k]], y[f[k]], z[f[k]]];
        let (p0, p1, p2, p3) = (p(0), p(1), p(2), p(3));
        let d1 = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
        let d2 = [p3[0] - p1[0], p3[1] - p1[1], p3[2] - p1[2]];
        let a = cross(d1, d2).map(|c| 0.5 * c);
        let c: [f64; 3] = std::array::from_fn(|i| 0.25 * (p0[i] + p1[i] + p2[i] + p3[i]));
        v -= (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) / 3.0;
    }
    v
}

/// Adds `pressure` (Pa, positive pushes the wall away from the cavity) times the gradient of
/// [`cavity_volume`] to the nodal forces `fx, fy, fz` (N): f_a = p dV/dx_a, so the force
/// does exactly the work p dV. With c the face centre, A its vector area and
/// d1 = x2 - x0, d2 = x3 - x1: d(c . A)/dx0 = A/4 - d2 x c / 2, d/dx2 = A/4 + d2 x c / 2,
/// d/dx1 = A/4 - c x d1 / 2, d/dx3 = A/4 + c x d1 / 2.
pub fn add_cavity_pressure_forces(
    x: &[f64],
    y: &[f64],
    z: &[f64],
    faces: &[[usize; 4]],
    pressure: f64,
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
) {
    for f in faces {
        let p = |k: usize| [x[f[k]], y[f[k]], z[f[k]]];
        let (p0, p1, p2, p3) = (p(0), p(1), p(2), p(3));
        let d1 = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
        let d2 = [p3[0] - p1[0], p3[1] - p1[1], p3[2] - p1[2]];
        let a = cross(d1, d2).map(|c| 0.5 * c);
        let c: [f64; 3] = std::array::from_fn(|i| 0.25 * (p0[i] + p1[i] + p2[i] + p3[i]));
        let g2 = cross(d2, c).map(|v| 0.5 * v);
        let g1 = cross(c, d1).map(|v| 0.5 * v);
        let grads = [
            std::array::from_fn::<f64, 3, _>(|i| 0.25 * a[i] - g2[i]),
            std::array::from_fn::<f64, 3, _>(|i| 0.25 * a[i] - g1[i]),
            std::array::from_fn::<f64, 3, _>(|i| 0.25 * a[i] + g2[i]),
            std::array::from_fn::<f64, 3, _>(|i| 0.25 * a[i] + g1[i]),
        ];
        // V = -1/3 sum c . A.
        let s = -pressure / 3.0;
        for (k, g) in grads.iter().enumerate() {
            fx[f[k]] += s * g[0];
            fy[f[k]] += s * g[1];
            fz[f[k]] += s * g[2];
        }
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const R: f64 = 0.0254;

    /// Hollow: >= 2 layers, the cavity split from the wetted surface, the shell's volume
    /// converging to 4/3 pi (R^3 - R_i^3), the cavity's to 4/3 pi R_i^3 (half model: half),
    /// wetted nodes all on r = R, cavity nodes on r = R_i.
    #[test]
    fn hollow_mesh_layers_surfaces_and_volumes() {
        let t = 0.1 * R;
        let b = BallMesh::generate(BallLayout::Hollow { wall: t }, R, 0.003, Symmetry::PlaneZ).unwrap();
        assert!(b.wall_layers >= 2);
        let m = &b.mesh;
        assert!(!m.cavity_faces.is_empty());
        for &a in &m.surface_nodes {
            assert!((norm(m.node(a)) - R).abs() < 1e-12, "wetted node {a} off the sphere");
        }
        for f in &m.cavity_faces {
            for &a in f {
                assert!((norm(m.node(a)) - (R - t)).abs() < 1e-12);
            }
        }
        let exact_shell = 2.0 / 3.0 * PI * (R.powi(3) - (R - t).powi(3));
        let exact_cavity = 2.0 / 3.0 * PI * (R - t).powi(3);
        let (vs, vc) = (m.volume(), b.cavity_volume());
        assert!(
            (vs / exact_shell - 1.0).abs() < 0.01,
            "shell volume {vs} vs {exact_shell}"
        );
        assert!(
            (vc / exact_cavity - 1.0).abs() < 0.01,
            "cavity volume {vc} vs {exact_cavity}"
        );
        // Solid plus cavity fill the polyhedral ball: outer surface volume by the same sum.
        let outer = -cavity_volume(&m.x, &m.y, &m.z, &m.surface_faces);
        assert!((vs + vc - outer).abs() < 1e-12 * outer, "{vs} + {vc} != {outer}");
        assert!(m.quality().worst_scaled_jacobian > 0.5);
    }

    /// The cavity force is the volume's gradient: a finite difference of the volume.
    #[test]
    fn cavity_force_is_the_volume_gradient() {
        let b = BallMesh::generate(BallLayout::Hollow { wall: 0.3 * R }, R, 0.006, Symmetry::None).unwrap();
        let m = &b.mesh;
        let n = m.node_count();
        let (mut fx, mut fy, mut fz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        add_cavity_pressure_forces(&m.x, &m.y, &m.z, &m.cavity_faces, 1.0, &mut fx, &mut fy, &mut fz);
        let a = m.cavity_faces[7][2];
        let h = 1e-7 * R;
        for (i, f) in [&fx, &fy, &fz].iter().enumerate() {
            let mut c = [m.x.clone(), m.y.clone(), m.z.clone()];
            c[i][a] += h;
            let vp = cavity_volume(&c[0], &c[1], &c[2], &m.cavity_faces);
            c[i][a] -= 2.0 * h;
            let vm = cavity_volume(&c[0], &c[1], &c[2], &m.cavity_faces);
            let fd = (vp - vm) / (2.0 * h);
            assert!(
                (f[a] - fd).abs() < 1e-6 * fd.abs().max(1e-9),
                "component {i}: {} vs {fd}",
                f[a]
            );
        }
        // Rigid translation keeps the volume: the forces sum to zero.
        let s: f64 = fx.iter().sum::<f64>().abs() + fy.iter().sum::<f64>().abs() + fz.iter().sum::<f64>().abs();
        assert!(s < 1e-12 * R * R);
    }

    /// Cored: conforming interface (no duplicate nodes at r = R_c), layer volumes converging
    /// to the exact ones, the wetted surface on r = R.
    #[test]
    fn cored_mesh_is_conforming_with_exact_layers() {
        let rc = 0.6 * R;
        let b = BallMesh::generate(BallLayout::Cored { core_radius: rc }, R, 0.003, Symmetry::PlaneZ).unwrap();
        assert_eq!(b.layer_count(), 2);
        let v = b.layer_volumes();
        let core = 2.0 / 3.0 * PI * rc.powi(3);
        let shell = 2.0 / 3.0 * PI * (R.powi(3) - rc.powi(3));
        assert!((v[1] / core - 1.0).abs() < 0.01, "core {} vs {core}", v[1]);
        assert!((v[0] / shell - 1.0).abs() < 0.01, "shell {} vs {shell}", v[0]);
        let m = &b.mesh;
        assert!(m.cavity_faces.is_empty());
        for &a in &m.surface_nodes {
            assert!((norm(m.node(a)) - R).abs() < 1e-12);
        }
        // A conforming interface leaves no internal boundary: every boundary face is on the
        // outer sphere or the symmetry plane.
        for f in &m.surface_faces {
            for &a in f {
                assert!((norm(m.node(a)) - R).abs() < 1e-12);
            }
        }
        assert!(m.quality().worst_scaled_jacobian > 0.3);
    }

    /// Solid is the O-grid of `SphereMesh`, node for node.
    #[test]
    fn solid_layout_is_the_sphere_mesh() {
        let b = BallMesh::generate(BallLayout::Solid, R, 0.006, Symmetry::PlaneZ).unwrap();
        let s = SphereMesh::generate(&SphereMeshSpec::half(R, 0.006)).unwrap();
        assert_eq!(b.mesh, s.mesh);
    }

    /// Bad parameters name the field.
    #[test]
    fn bad_layouts_name_the_field() {
        let e = BallMesh::generate(BallLayout::Hollow { wall: R }, R, 0.006, Symmetry::None).unwrap_err();
        assert!(e.to_string().contains("`wall`"), "{e}");
        let e = BallMesh::generate(BallLayout::Cored { core_radius: -1.0 }, R, 0.006, Symmetry::None).unwrap_err();
        assert!(e.to_string().contains("`core_radius`"), "{e}");
    }
}
