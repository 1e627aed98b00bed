//! Hexahedral meshes of the Lagrangian solid.
//!
//! * [`HexMesh`]: nodes as struct-of-arrays reference coordinates (m), 8-node hexahedra,
//!   the boundary split into the coupling surface and the symmetry plane z = 0, and the node
//!   sets on each.
//! * [`sphere`]: the cubed-sphere (7-block O-grid) mesh of a full or half ball.
//! * [`ball`]: solid, hollow and cored balls (the O-grid with an inner spherical surface),
//!   each element tagged with its layer.
//! * [`block`]: a rectangular box of hexahedra (patch and relaxation tests, simple parts).
//! * [`quality`]: the scaled Jacobian of a hexahedron.
//! * [`surface`]: vector area, unit normal and centroid of a bilinear quad face.
//!
//! Node order of a hexahedron (Abaqus C3D8 / VTK): with natural coordinates (xi, eta, zeta)
//! in [-1, 1]^3, nodes 0..3 are the zeta = -1 face counter-clockwise seen from +zeta,
//! (-,-,-) (+,-,-) (+,+,-) (-,+,-), and nodes 4..7 the same on zeta = +1. Every element
//! of a [`HexMesh`] has a positive Jacobian in this order.
pub mod ball;
pub mod block;
mod error;
pub mod quality;
pub mod shape;
pub mod sphere;
pub mod surface;

pub use ball::{BallLayout, BallMesh};
pub use error::MeshError;
pub use quality::{MeshQuality, scaled_jacobian};
pub use sphere::{SphereMesh, SphereMeshSpec};
pub use surface::{QuadGeometry, quad_geometry};

use std::collections::HashMap;

/// Natural coordinates (xi, eta, zeta) of the 8 nodes, in node order.
pub const HEX_NATURAL: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// The 6 faces of a hexahedron as local node indices, ordered so that the right-hand rule
/// gives the outward normal: zeta = -1, zeta = +1, eta = -1, eta = +1, xi = -1, xi = +1.
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 3, 2, 1],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 4, 7, 3],
    [1, 2, 6, 5],
];

/// For each corner, its three edge neighbours along xi, eta and zeta: with (b, c, d) these,
/// `HEX_CORNER_SIGN[a] * (x_b - x_a) . ((x_c - x_a) x (x_d - x_a))` is the corner Jacobian
/// (8 times the Jacobian determinant of the trilinear map at that corner), positive for a
/// valid element.
pub const HEX_CORNER_NEIGHBOURS: [[usize; 3]; 8] = [
    [1, 3, 4],
    [0, 2, 5],
    [3, 1, 6],
    [2, 0, 7],
    [5, 7, 0],
    [4, 6, 1],
    [7, 5, 2],
    [6, 4, 3],
];

/// The sign of the triple product of the [`HEX_CORNER_NEIGHBOURS`] edges of a right-handed
/// element: minus the product of the corner's natural coordinates (the edges point along
/// -xi_a, -eta_a, -zeta_a).
pub const HEX_CORNER_SIGN: [f64; 8] = [1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 1.0];

/// Which plane, if any, the mesh is cut at with a symmetry condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Symmetry {
    /// The whole body is meshed.
    None,
    /// Only z >= 0 is meshed; the nodes on z = 0 carry u_z = 0.
    PlaneZ,
}

/// A mesh of 8-node hexahedra.
#[derive(Debug, Clone, PartialEq)]
pub struct HexMesh {
    /// Reference x coordinate of each node (m).
    pub x: Vec<f64>,
    /// Reference y coordinate of each node (m).
    pub y: Vec<f64>,
    /// Reference z coordinate of each node (m).
    pub z: Vec<f64>,
    /// Connectivity, node order of the module docs.
    pub elements: Vec<[usize; 8]>,
    /// Boundary faces not on the symmetry plane (the surface the coupling sees), node order
    /// giving the outward normal by the right-hand rule.
    pub surface_faces: Vec<[usize; 4]>,
    /// Boundary faces on the symmetry plane z = 0 (empty without symmetry).
    pub symmetry_faces: Vec<[usize; 4]>,
    /// Nodes of `surface_faces`, ascending.
    pub surface_nodes: Vec<usize>,
    /// Nodes on the symmetry plane z = 0 (they carry u_z = 0), ascending.
    pub symmetry_nodes: Vec<usize>,
    /// Boundary faces of an inner cavity (a hollow ball's inner surface), node order giving
    /// the normal out of the solid (into the cavity); not part of `surface_faces`, so the
    /// water never wets them. Empty for a body without a cavity.
    pub cavity_faces: Vec<[usize; 4]>,
    /// The symmetry the mesh was built with.
    pub symmetry: Symmetry,
}

impl HexMesh {
    /// Builds a mesh from nodes and elements: orients every element to a positive Jacobian,
    /// finds the boundary faces and splits them into the coupling surface and, with
    /// `Symmetry::PlaneZ`, the faces whose nodes all lie on z = 0 (within `plane_tolerance`,
    /// m; such nodes are snapped to z = 0 exactly).
    pub fn from_parts(
        x: Vec<f64>,
        y: Vec<f64>,
        mut z: Vec<f64>,
        mut elements: Vec<[usize; 8]>,
        symmetry: Symmetry,
        plane_tolerance: f64,
    ) -> Result<Self, MeshError> {
        let n = x.len();
        if y.len() != n || z.len() != n {
            return Err(MeshError::Inconsistent {
                reason: format!("coordinate arrays differ in length: {} {} {}", n, y.len(), z.len()),
            });
        }
        for (e, conn) in elements.iter().enumerate() {
            if let Some(&bad) = conn.iter().find(|&&a| a >= n) {
                return Err(MeshError::Inconsistent {
                    reason: format!("element {e} refers to node {bad}, but there are {n} nodes"),
                });
            }
        }
        if symmetry == Symmetry::PlaneZ {
            for zi in z.iter_mut() {
                if zi.abs() <= plane_tolerance {
                    *zi = 0.0;
                }
            }
        }
        // Orient: a negative centre Jacobian means the element is mirrored; swapping the two
        // zeta faces mirrors it back.
        for (e, conn) in elements.iter_mut().enumerate() {
            let j = quality::centre_jacobian(&x, &y, &z, conn);
            if j < 0.0 {
                *conn = [conn[4], conn[5], conn[6], conn[7], conn[0], conn[1], conn[2], conn[3]];
            } else if j == 0.0 || !j.is_finite() {
                return Err(MeshError::DegenerateElement {
                    element: e,
                    jacobian: j,
                });
            }
        }
        // Boundary faces: those that belong to exactly one element.
        let mut count: HashMap<[usize; 4], (usize, [usize; 4])> = HashMap::new();
        for conn in &elements {
            for face in HEX_FACES {
                let f = [conn[face[0]], conn[face[1]], conn[face[2]], conn[face[3]]];
                let mut key = f;
                key.sort_unstable();
                count.entry(key).and_modify(|c| c.0 += 1).or_insert((1, f));
            }
        }
        let mut boundary: Vec<[usize; 4]> = count.into_values().filter(|(c, _)| *c == 1).map(|(_, f)| f).collect();
        boundary.sort_unstable();
        let mut surface_faces = Vec::new();
        let mut symmetry_faces = Vec::new();
        for f in boundary {
            let on_plane = symmetry == Symmetry::PlaneZ && f.iter().all(|&a| z[a] == 0.0);
            if on_plane {
                symmetry_faces.push(f);
            } else {
                surface_faces.push(f);
            }
        }
        let mut surface_nodes: Vec<usize> = surface_faces.iter().flatten().copied().collect();
        surface_nodes.sort_unstable();
        surface_nodes.dedup();
        let symmetry_nodes: Vec<usize> = if symmetry == Symmetry::PlaneZ {
            (0..n).filter(|&a| z[a] == 0.0).collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            x,
            y,
            z,
            elements,
            surface_faces,
            symmetry_faces,
            surface_nodes,
            symmetry_nodes,
            cavity_faces: Vec::new(),
            symmetry,
        })
    }

    /// Moves the boundary faces for which `inner(face)` holds from `surface_faces` to
    /// `cavity_faces` and recomputes `surface_nodes` from what remains.
    pub fn split_cavity(&mut self, inner: impl Fn(&HexMesh, &[usize; 4]) -> bool) {
        let faces = std::mem::take(&mut self.surface_faces);
        let (cavity, outer): (Vec<_>, Vec<_>) = faces.into_iter().partition(|f| inner(self, f));
        self.surface_faces = outer;
        self.cavity_faces.extend(cavity);
        let mut nodes: Vec<usize> = self.surface_faces.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        self.surface_nodes = nodes;
    }

    /// How many copies of the meshed part make the whole body: 2 for a half model (its
    /// masses, energies and forces are half the whole body's), else 1.
    pub fn mirror_factor(&self) -> f64 {
        match self.symmetry {
            Symmetry::None => 1.0,
            Symmetry::PlaneZ => 2.0,
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.x.len()
    }

    /// Number of elements.
    pub fn element_count(&self) -> usize {
        self.elements.len()
    }

    /// Reference position of node `a` (m).
    pub fn node(&self, a: usize) -> [f64; 3] {
        [self.x[a], self.y[a], self.z[a]]
    }

    /// The 8 reference node positions of element `e` (m).
    pub fn element_nodes(&self, e: usize) -> [[f64; 3]; 8] {
        let c = &self.elements[e];
        std::array::from_fn(|k| self.node(c[k]))
    }

    /// Exact volume of every element (m^3): the trilinear map's Jacobian integrated with
    /// 2 x 2 x 2 Gauss points (exact, the Jacobian being of degree 2 in each coordinate).
    pub fn element_volumes(&self) -> Vec<f64> {
        (0..self.element_count())
            .map(|e| quality::hex_volume(&self.element_nodes(e)))
            .collect()
    }

    /// Total volume (m^3).
    pub fn volume(&self) -> f64 {
        self.element_volumes().iter().sum()
    }

    /// Element quality: worst scaled Jacobian and edge lengths.
    pub fn quality(&self) -> MeshQuality {
        MeshQuality::of(self)
    }

    /// Translates every node by `d` (m).
    pub fn translate(&mut self, d: [f64; 3]) {
        self.x.iter_mut().for_each(|v| *v += d[0]);
        self.y.iter_mut().for_each(|v| *v += d[1]);
        self.z.iter_mut().for_each(|v| *v += d[2]);
    }
}

/// Merges nodes closer than a tolerance while a mesh is assembled from blocks.
#[derive(Debug)]
pub(crate) struct NodeMerger {
    tol: f64,
    bins: HashMap<[i64; 3], Vec<usize>>,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) z: Vec<f64>,
}

impl NodeMerger {
    pub(crate) fn new(tol: f64) -> Self {
        Self {
            tol,
            bins: HashMap::new(),
            x: Vec::new(),
            y: Vec::new(),
            z: Vec::new(),
        }
    }

    /// The index of the node at `p` (m), creating it if no node lies within the tolerance.
    pub(crate) fn insert(&mut self, p: [f64; 3]) -> usize {
        let key = p.map(|c| (c / self.tol).round() as i64);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let k = [key[0] + dx, key[1] + dy, key[2] + dz];
                    if let Some(list) = self.bins.get(&k) {
                        for &i in list {
                            let d2 =
                                (self.x[i] - p[0]).powi(2) + (self.y[i] - p[1]).powi(2) + (self.z[i] - p[2]).powi(2);
                            if d2 <= self.tol * self.tol {
                                return i;
                            }
                        }
                    }
                }
            }
        }
        let i = self.x.len();
        self.x.push(p[0]);
        self.y.push(p[1]);
        self.z.push(p[2]);
        self.bins.entry(key).or_default().push(i);
        i
    }
}

#[cfg(test)]
mod tests;
