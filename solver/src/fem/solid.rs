//! The deformable solid: state, explicit central-difference time integration, constraints.
//!
//! Equations of motion M a = f_int(x) + f_ext + M g with the lumped mass M, advanced by the
//! central-difference (leapfrog) scheme with a step dt that may change from step to step:
//!
//! v^(n+1/2) = v^(n-1/2) + (dt_(n-1) + dt_n) / 2 a^n,   x^(n+1) = x^n + dt_n v^(n+1/2),
//!
//! starting with v^(1/2) = v^0 + dt_0 / 2 a^0. The scheme is second order, symplectic for
//! constant dt, and conserves linear and angular momentum exactly (the internal forces of an
//! element sum to zero and have no moment, see [`super::element`] and
//! [`super::hourglass`]). It is stable for dt below [`Solid::stable_dt`].
//!
//! The caller's protocol each step (what the coupling does):
//!
//! 1. read [`Solid::positions`] (x^n) and [`Solid::velocities`] (v^(n-1/2), the velocity of
//!    the last step, (x^n - x^(n-1)) / dt exactly);
//! 2. add nodal forces (N) into [`Solid::external_forces_mut`] (zeroed after every step);
//! 3. call [`Solid::step`] with any dt <= `stable_dt()`.
//!
//! `step` then kicks and drifts, evaluates every element at x^(n+1) (stress, forces, Prony
//! variables advanced over dt, energies, the next stable step) and writes the ledger of t^n.
//!
//! Symmetry: nodes on the plane z = 0 of a half model have a_z = v_z = 0; the z component
//! of any force on them is the plane's reaction and does no work.
use rayon::prelude::*;

use super::cavity::CavityGas;
use super::distortion::DistortionControl;
use super::element::ElementGeometry;
use super::error::{FemError, require_positive};
use super::formulation::ElementFormulation;
use super::hourglass::HourglassControl;
use super::internal_force::{
    ElementBuffers, ElementKernel, Layer, NodeAdjacency, S_HOURGLASS, S_JACOBIAN, S_OMEGA2, S_STORED, S_WORK, SCALARS,
};
use super::ledger::EnergyLedger;
use super::mass::lumped_masses_layered;
use super::nodal::{Nodal, NodalMut};
use super::prony_step::refresh_step_coefficients;
use super::{BodyMetrics, STANDARD_GRAVITY};
use crate::material::{Elastomer, poisson_from_moduli};
use crate::mesh::ball::add_cavity_pressure_forces;
use crate::mesh::{HexMesh, Symmetry};

/// Options of a deformable solid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidOptions {
    /// Gravitational acceleration (m/s^2); the seed's is 9.81 m/s^2 along -y.
    pub gravity: [f64; 3],
    /// Hourglass control; `None` takes [`HourglassControl::exact_bending`] for the
    /// material's instantaneous Poisson's ratio.
    pub hourglass: Option<HourglassControl>,
    /// Fraction of the element stability bound used as the stable step, in (0, 1].
    pub time_step_safety: f64,
    /// Also require every corner Jacobian to stay positive (not only the centre's).
    pub check_corner_jacobians: bool,
    /// Distortion control (a corner-volume barrier, [`DistortionControl`]); `None` is off.
    #[serde(default)]
    pub distortion: Option<DistortionControl>,
    /// The element formulation.
    #[serde(default)]
    pub formulation: ElementFormulation,
}

impl Default for SolidOptions {
    fn default() -> Self {
        Self {
            gravity: [0.0, -STANDARD_GRAVITY, 0.0],
            hourglass: None,
            time_step_safety: 0.9,
            check_corner_jacobians: true,
            distortion: Some(DistortionControl::default()),
            formulation: ElementFormulation::default(),
        }
    }
}

impl SolidOptions {
    /// The defaults without gravity.
    pub fn without_gravity() -> Self {
        Self {
            gravity: [0.0; 3],
            ..Self::default()
        }
    }
}

/// A deformable solid of 8-node hexahedra (selective-reduced by default, or one-point with
/// Flanagan-Belytschko hourglass control; distortion control; viscoelastic hyperelastic
/// material).
#[derive(Debug, Clone)]
pub struct Solid {
    mesh: HexMesh,
    material: Elastomer,
    layers: Vec<Layer>,
    element_layer: Vec<u8>,
    cavity: Option<CavityGas>,
    cavity_energy: f64,
    options: SolidOptions,
    hourglass: HourglassControl,
    geometry: ElementGeometry,
    hourglass_stiffness: Vec<f64>,
    adjacency: NodeAdjacency,
    mass: Vec<f64>,
    constrained_z: Vec<bool>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
    ex: Vec<f64>,
    ey: Vec<f64>,
    ez: Vec<f64>,
    elements: ElementBuffers,
    time: f64,
    previous_dt: Option<f64>,
    stable_dt: f64,
    positions_changed: bool,
    ledger: EnergyLedger,
    external_work: f64,
    gravity_potential0: f64,
    steps: u64,
}

impl Solid {
    /// Builds the solid on `mesh` (reference configuration, m) with `material`, at rest and
    /// stress-free.
    pub fn new(mesh: HexMesh, material: Elastomer, options: SolidOptions) -> Result<Self, FemError> {
        let layer = vec![0; mesh.element_count()];
        Self::layered(mesh, vec![material], layer, None, options)
    }

    /// Builds a solid of several material layers: element e is made of
    /// `materials[element_layer[e]]`. With `cavity`, the gas in the mesh's cavity
    /// ([`HexMesh::cavity_faces`]) pushes on the cavity wall ([`CavityGas`]). One layer and
    /// no cavity is exactly [`Solid::new`].
    pub fn layered(
        mesh: HexMesh,
        materials: Vec<Elastomer>,
        element_layer: Vec<u8>,
        cavity: Option<CavityGas>,
        options: SolidOptions,
    ) -> Result<Self, FemError> {
        if materials.is_empty() {
            return Err(FemError::InvalidParameter {
                field: "materials",
                value: 0.0,
                reason: "at least one material is needed",
            });
        }
        for m in &materials {
            m.validate()?;
        }
        if element_layer.len() != mesh.element_count() {
            return Err(FemError::InvalidParameter {
                field: "element_layer",
                value: element_layer.len() as f64,
                reason: "must name one layer per element",
            });
        }
        if let Some(&bad) = element_layer.iter().find(|&&l| l as usize >= materials.len()) {
            return Err(FemError::InvalidParameter {
                field: "element_layer",
                value: f64::from(bad),
                reason: "names a layer without a material",
            });
        }
        if let Some(gas) = &cavity {
            gas.validate()?;
            if mesh.cavity_faces.is_empty() {
                return Err(FemError::InvalidParameter {
                    field: "cavity",
                    value: 0.0,
                    reason: "the mesh has no cavity faces",
                });
            }
        }
        require_positive("time_step_safety", options.time_step_safety)?;
        if options.time_step_safety > 1.0 {
            return Err(FemError::InvalidParameter {
                field: "time_step_safety",
                value: options.time_step_safety,
                reason: "must not exceed 1",
            });
        }
        if options.gravity.iter().any(|g| !g.is_finite()) {
            return Err(FemError::InvalidParameter {
                field: "gravity",
                value: options
                    .gravity
                    .iter()
                    .copied()
                    .find(|g| !g.is_finite())
                    .unwrap_or(f64::NAN),
                reason: "must be finite",
            });
        }
        if mesh.element_count() == 0 {
            return Err(FemError::InvalidParameter {
                field: "mesh.elements",
                value: 0.0,
                reason: "the mesh has no elements",
            });
        }
        if let Some(d) = options.distortion
            && !(d.threshold > 0.0 && d.threshold <= 1.0)
        {
            return Err(FemError::InvalidParameter {
                field: "distortion.threshold",
                value: d.threshold,
                reason: "must lie in (0, 1]",
            });
        }
        let layers: Vec<Layer> = materials.into_iter().map(Layer::new).collect();
        let controls: Vec<HourglassControl> = layers
            .iter()
            .map(|l| {
                let model = &l.material.model;
                options.hourglass.unwrap_or_else(|| {
                    HourglassControl::exact_bending(poisson_from_moduli(
                        model.bulk_modulus(),
                        model.instantaneous_shear_modulus(),
                    ))
                })
            })
            .collect();
        let hourglass = controls[0];
        if !(hourglass.coefficient.is_finite() && hourglass.coefficient >= 0.0) {
            return Err(FemError::InvalidParameter {
                field: "hourglass.coefficient",
                value: hourglass.coefficient,
                reason: "must be finite and non-negative",
            });
        }
        let geometry = ElementGeometry::new(&mesh);
        let hourglass_stiffness = (0..mesh.element_count())
            .map(|e| {
                let l = element_layer[e] as usize;
                let g0 = layers[l].material.model.instantaneous_shear_modulus();
                controls[l].stiffness(g0, geometry.volume[e], geometry.gradient_norm2(e))
            })
            .collect();
        let n = mesh.node_count();
        let adjacency = NodeAdjacency::new(n, &mesh.elements);
        let densities: Vec<f64> = layers.iter().map(|l| l.material.density).collect();
        let mass = lumped_masses_layered(n, &mesh.elements, &geometry, &densities, &element_layer);
        let mut constrained_z = vec![false; n];
        if mesh.symmetry == Symmetry::PlaneZ {
            for &a in &mesh.symmetry_nodes {
                constrained_z[a] = true;
            }
        }
        let state_len = layers.iter().map(|l| l.material.model.state_len()).max().unwrap_or(0);
        let elements = ElementBuffers::new(mesh.element_count(), state_len * options.formulation.points());
        let cavity = cavity.map(|g| {
            g.at_volume(crate::mesh::ball::cavity_volume(
                &mesh.x,
                &mesh.y,
                &mesh.z,
                &mesh.cavity_faces,
            ))
        });
        let mut solid = Self {
            x: mesh.x.clone(),
            y: mesh.y.clone(),
            z: mesh.z.clone(),
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            vz: vec![0.0; n],
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            fz: vec![0.0; n],
            ex: vec![0.0; n],
            ey: vec![0.0; n],
            ez: vec![0.0; n],
            mesh,
            material: layers[0].material.clone(),
            layers,
            element_layer,
            cavity,
            cavity_energy: 0.0,
            options,
            hourglass,
            geometry,
            hourglass_stiffness,
            adjacency,
            mass,
            constrained_z,
            elements,
            time: 0.0,
            previous_dt: None,
            stable_dt: 0.0,
            positions_changed: false,
            ledger: EnergyLedger::default(),
            external_work: 0.0,
            gravity_potential0: 0.0,
            steps: 0,
        };
        solid.evaluate_internal(0.0)?;
        Ok(solid)
    }

    /// The mesh (reference configuration).
    pub fn mesh(&self) -> &HexMesh {
        &self.mesh
    }

    /// The material (of the outer layer, layer 0, when there are several).
    pub fn material(&self) -> &Elastomer {
        &self.material
    }

    /// The material of every layer.
    pub fn layer_materials(&self) -> impl Iterator<Item = &Elastomer> {
        self.layers.iter().map(|l| &l.material)
    }

    /// The layer of each element.
    pub fn element_layers(&self) -> &[u8] {
        &self.element_layer
    }

    /// The cavity gas, if any, with its state at the last evaluation.
    pub fn cavity(&self) -> Option<&CavityGas> {
        self.cavity.as_ref()
    }

    /// The options.
    pub fn options(&self) -> &SolidOptions {
        &self.options
    }

    /// The hourglass control in use.
    pub fn hourglass(&self) -> HourglassControl {
        self.hourglass
    }

    /// Reference element data.
    pub fn geometry(&self) -> &ElementGeometry {
        &self.geometry
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Lumped nodal masses (kg).
    pub fn nodal_masses(&self) -> &[f64] {
        &self.mass
    }

    /// Mass of the simulated part (kg).
    pub fn mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Current nodal positions x^n (m).
    pub fn positions(&self) -> Nodal<'_> {
        Nodal {
            x: &self.x,
            y: &self.y,
            z: &self.z,
        }
    }

    /// Nodal velocities (m/s): v^(n-1/2) = (x^n - x^(n-1)) / dt after a step, the initial
    /// velocity before the first.
    pub fn velocities(&self) -> Nodal<'_> {
        Nodal {
            x: &self.vx,
            y: &self.vy,
            z: &self.vz,
        }
    }

    /// Internal (element) nodal forces at x^n (N), hourglass included.
    pub fn internal_forces(&self) -> Nodal<'_> {
        Nodal {
            x: &self.fx,
            y: &self.fy,
            z: &self.fz,
        }
    }

    /// External nodal forces (N) for the next step; zero after every step, so the caller adds
    /// this step's forces.
    pub fn external_forces_mut(&mut self) -> NodalMut<'_> {
        NodalMut {
            x: &mut self.ex,
            y: &mut self.ey,
            z: &mut self.ez,
        }
    }

    /// The external forces set for the next step (N).
    pub fn external_forces(&self) -> Nodal<'_> {
        Nodal {
            x: &self.ex,
            y: &self.ey,
            z: &self.ez,
        }
    }

    /// Mutable positions (m), for prescribing a configuration (initial placement,
    /// quasi-static drivers). The elements are re-evaluated, as an instantaneous change,
    /// before the next step, or by [`Solid::evaluate_internal`].
    pub fn positions_mut(&mut self) -> NodalMut<'_> {
        self.positions_changed = true;
        NodalMut {
            x: &mut self.x,
            y: &mut self.y,
            z: &mut self.z,
        }
    }

    /// Mutable velocities (m/s), for initial conditions. The z velocity of nodes on the
    /// symmetry plane is reset to zero at the next step.
    pub fn velocities_mut(&mut self) -> NodalMut<'_> {
        NodalMut {
            x: &mut self.vx,
            y: &mut self.vy,
            z: &mut self.vz,
        }
    }

    /// Sets a rigid-body velocity field v_a = v + omega x (x_a - centre): `velocity` (m/s),
    /// `angular_velocity` (rad/s), `centre` (m). A half model only admits motions that keep
    /// the plane z = 0: v_z = 0 and omega along z.
    pub fn set_rigid_velocity(
        &mut self,
        velocity: [f64; 3],
        angular_velocity: [f64; 3],
        centre: [f64; 3],
    ) -> Result<(), FemError> {
        check_symmetric_motion(self.mesh.symmetry, velocity, angular_velocity, centre)?;
        for a in 0..self.x.len() {
            let r = [self.x[a] - centre[0], self.y[a] - centre[1], self.z[a] - centre[2]];
            let w = angular_velocity;
            self.vx[a] = velocity[0] + w[1] * r[2] - w[2] * r[1];
            self.vy[a] = velocity[1] + w[2] * r[0] - w[0] * r[2];
            self.vz[a] = velocity[2] + w[0] * r[1] - w[1] * r[0];
        }
        Ok(())
    }

    /// The largest step (s) the next [`Solid::step`] accepts: the safety factor times the
    /// smallest element bound 2 / omega_e at the current configuration.
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// The energy ledger (of the instant `ledger().time`, the start of the last step).
    pub fn ledger(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// Whole-body kinematics and shape (mirror included for a half model).
    pub fn metrics(&self) -> BodyMetrics {
        BodyMetrics::measure(
            &self.mass,
            self.positions(),
            self.velocities(),
            &self.mesh.surface_nodes,
            self.mesh.symmetry,
        )
    }

    /// Kirchhoff stress tau = J sigma of element `e` at the last evaluation (Pa), Voigt
    /// order xx yy zz yz xz xy.
    pub fn element_kirchhoff(&self, e: usize) -> [f64; 6] {
        let h = &self.elements.history[super::internal_force::HISTORY * e + 18..][..6];
        [h[0], h[1], h[2], h[3], h[4], h[5]]
    }

    /// Strain energy stored in element `e` at the last evaluation (J): the elastic and
    /// Maxwell-branch energy of the law with the mean-dilatation volumetric part.
    pub fn element_stored_energy(&self, e: usize) -> f64 {
        self.elements.scalars[SCALARS * e + S_STORED]
    }

    /// Deformation gradient of element `e` at the last evaluation (row-major).
    pub fn element_deformation_gradient(&self, e: usize) -> [f64; 9] {
        let h = &self.elements.history[super::internal_force::HISTORY * e..][..9];
        std::array::from_fn(|k| h[k])
    }

    /// Smallest of det F and the corner Jacobian ratios of element `e` at the last
    /// evaluation (1 undeformed, <= 0 inverted).
    pub fn element_jacobian_ratio(&self, e: usize) -> f64 {
        self.elements.scalars[SCALARS * e + S_JACOBIAN]
    }

    /// The Prony internal variables of element `e` (layout of
    /// [`crate::material::ViscoHyperelastic`]).
    pub fn element_viscous_state(&self, e: usize) -> &[f64] {
        let sl = self.elements.state_len;
        &self.elements.viscous[sl * e..sl * (e + 1)]
    }

    /// Re-evaluates every element at the current positions, advancing the Prony variables
    /// over `elapsed` seconds (0 for an instantaneous change), and refreshes the internal
    /// forces and the stable step. Time and velocities are untouched: this is for prescribed
    /// motion; [`Solid::step`] calls it itself.
    pub fn evaluate_internal(&mut self, elapsed: f64) -> Result<(), FemError> {
        if !(elapsed.is_finite() && elapsed >= 0.0) {
            return Err(FemError::InvalidParameter {
                field: "elapsed",
                value: elapsed,
                reason: "must be finite and non-negative",
            });
        }
        if let Some(node) = first_non_finite(&self.x, &self.y, &self.z) {
            return Err(FemError::NonFinite {
                node,
                time: self.time + elapsed,
                quantity: "position",
            });
        }
        for layer in &mut self.layers {
            refresh_step_coefficients(&layer.material.model.prony, elapsed, &mut layer.coefficients);
        }
        let kernel = ElementKernel {
            geometry: &self.geometry,
            elements: &self.mesh.elements,
            layers: &self.layers,
            element_layer: &self.element_layer,
            hourglass_stiffness: &self.hourglass_stiffness,
            check_corners: self.options.check_corner_jacobians,
            selective_reduced: self.options.formulation == ElementFormulation::SelectiveReduced,
            distortion_threshold: self.options.distortion.map(|d| d.threshold),
        };
        kernel.evaluate(&self.x, &self.y, &self.z, &mut self.elements);
        self.adjacency
            .gather(&self.elements.force, &mut self.fx, &mut self.fy, &mut self.fz);
        if let Some(gas) = &mut self.cavity {
            let faces = &self.mesh.cavity_faces;
            let volume = crate::mesh::ball::cavity_volume(&self.x, &self.y, &self.z, faces);
            if !(volume.is_finite() && volume > 0.0) {
                return Err(FemError::InvalidParameter {
                    field: "cavity volume",
                    value: volume,
                    reason: "the cavity has collapsed",
                });
            }
            gas.update(volume);
            self.cavity_energy = gas.energy();
            let gauge = gas.gauge_pressure();
            add_cavity_pressure_forces(
                &self.x,
                &self.y,
                &self.z,
                faces,
                gauge,
                &mut self.fx,
                &mut self.fy,
                &mut self.fz,
            );
        }
        self.positions_changed = false;
        let mut omega2_max = 0.0_f64;
        for (e, s) in self.elements.scalars.chunks_exact(SCALARS).enumerate() {
            let jac = s[S_JACOBIAN];
            if jac.is_nan() || jac <= 0.0 {
                return Err(FemError::InvertedElement {
                    element: e,
                    time: self.time + elapsed,
                    jacobian: jac,
                });
            }
            omega2_max = omega2_max.max(s[S_OMEGA2]);
        }
        self.stable_dt = self.options.time_step_safety * 2.0 / omega2_max.sqrt();
        Ok(())
    }

    /// Sums of the element energies: (stored, hourglass, stress work) (J), in element order.
    fn element_energies(&self) -> (f64, f64, f64) {
        let (mut stored, mut hg, mut work) = (0.0, 0.0, 0.0);
        for s in self.elements.scalars.chunks_exact(SCALARS) {
            stored += s[S_STORED];
            hg += s[S_HOURGLASS];
            work += s[S_WORK];
        }
        (stored, hg, work)
    }

    /// Advances by `dt` (s) with the external forces set since the last step (see the
    /// module docs). `dt` must not exceed [`Solid::stable_dt`] (a relative 1e-12 is allowed
    /// for round-off in the caller's minimum).
    pub fn step(&mut self, dt: f64) -> Result<(), FemError> {
        require_positive("dt", dt)?;
        if self.positions_changed {
            self.evaluate_internal(0.0)?;
        }
        if dt > self.stable_dt * (1.0 + 1e-12) {
            return Err(FemError::UnstableTimeStep {
                dt,
                stable: self.stable_dt,
            });
        }
        if let Some(node) = first_non_finite(&self.ex, &self.ey, &self.ez) {
            return Err(FemError::NonFinite {
                node,
                time: self.time,
                quantity: "external force",
            });
        }
        let first = self.previous_dt.is_none();
        let half_prev = 0.5 * self.previous_dt.unwrap_or(0.0);
        let half = 0.5 * dt;
        let g = self.options.gravity;
        // Kick, drift and the nodal sums of the ledger, serial in node order.
        let (mut kinetic, mut potential, mut work_before, mut work_after) = (0.0, 0.0, 0.0, 0.0);
        for a in 0..self.x.len() {
            let m = self.mass[a];
            let inv = 1.0 / m;
            let fext = [self.ex[a], self.ey[a], self.ez[a]];
            let mut acc = [
                (self.fx[a] + fext[0]) * inv + g[0],
                (self.fy[a] + fext[1]) * inv + g[1],
                (self.fz[a] + fext[2]) * inv + g[2],
            ];
            let mut v_old = [self.vx[a], self.vy[a], self.vz[a]];
            if self.constrained_z[a] {
                acc[2] = 0.0;
                v_old[2] = 0.0;
            }
            let v_now: [f64; 3] = std::array::from_fn(|i| v_old[i] + half_prev * acc[i]);
            let v_new: [f64; 3] = std::array::from_fn(|i| v_now[i] + half * acc[i]);
            kinetic += 0.5 * m * (v_now[0] * v_now[0] + v_now[1] * v_now[1] + v_now[2] * v_now[2]);
            potential -= m * (g[0] * self.x[a] + g[1] * self.y[a] + g[2] * self.z[a]);
            work_before += fext[0] * v_old[0] + fext[1] * v_old[1] + fext[2] * v_old[2];
            work_after += fext[0] * v_new[0] + fext[1] * v_new[1] + fext[2] * v_new[2];
            self.vx[a] = v_new[0];
            self.vy[a] = v_new[1];
            self.vz[a] = v_new[2];
            self.x[a] += dt * v_new[0];
            self.y[a] += dt * v_new[1];
            self.z[a] += dt * v_new[2];
        }
        // Ledger of t^n.
        if first {
            self.gravity_potential0 = potential;
        }
        self.external_work += half_prev * work_before;
        let (stored, hg, work) = self.element_energies();
        self.ledger.time = self.time;
        self.ledger.kinetic = kinetic;
        // The cavity gas's potential is stored energy of the body.
        self.ledger.strain = if self.cavity.is_some() {
            stored + self.cavity_energy
        } else {
            stored
        };
        self.ledger.hourglass = hg;
        // An elastic law dissipates nothing by definition; the trapezoidal stress work
        // would only add its own O(dt^2) integration error here.
        self.ledger.viscous_dissipation = if self.layers.iter().all(|l| l.material.model.prony.terms.is_empty()) {
            0.0
        } else {
            work - stored
        };
        self.ledger.external_work = self.external_work;
        self.ledger.gravity_potential = potential - self.gravity_potential0;
        self.ledger.close(first);
        self.external_work += half * work_after;
        if let Some(node) = first_non_finite(&self.vx, &self.vy, &self.vz) {
            return Err(FemError::NonFinite {
                node,
                time: self.time + dt,
                quantity: "velocity",
            });
        }
        self.ex.fill(0.0);
        self.ey.fill(0.0);
        self.ez.fill(0.0);
        self.evaluate_internal(dt)?;
        self.time += dt;
        self.previous_dt = Some(dt);
        self.steps += 1;
        Ok(())
    }
}

/// A deformable ball's state at one instant t^n, free of external forces: what a solid
/// carries from one phase of a throw to the next (an impact, a flight, the next impact).
///
/// * the centre of mass c (m) and the nodal offsets r_a = x_a - c (m);
/// * the synchronized nodal velocities v_a^n = v_a^(n-1/2) + dt_(n-1) / 2 a_a^n with
///   a_a^n = f_int,a(x^n) / m_a + g (m/s): the leapfrog's half-step velocity brought to t^n, so
///   that a solid started from it (whose first step kicks v^(1/2) = v^n + dt / 2 a^n) goes on
///   with the same arithmetic as the solid it came from;
/// * every element's internal variables: the Prony branch stresses and the previous S0
///   (the viscoelastic memory), the last F and P and, for the selective-reduced element, the
///   node coordinates (stored relative to c) and forces of the last evaluation (its stress
///   work increment).
///
/// The mesh, materials and options are not part of it: it is applied to a solid built on the
/// same mesh ([`Solid::set_ball_state`]). A cavity's gas is adiabatic, a function of the
/// cavity volume, so it follows from the positions.
#[derive(Debug, Clone, PartialEq)]
pub struct BallState {
    centre: [f64; 3],
    offset: [Vec<f64>; 3],
    velocity: [Vec<f64>; 3],
    elements: ElementBuffers,
    selective_reduced: bool,
}

impl BallState {
    /// Centre of mass (m) when the state was taken (of the whole ball for a half model).
    pub fn centre(&self) -> [f64; 3] {
        self.centre
    }

    /// Nodal positions relative to the centre of mass, r_a = x_a - c (m).
    pub fn offsets(&self) -> Nodal<'_> {
        Nodal {
            x: &self.offset[0],
            y: &self.offset[1],
            z: &self.offset[2],
        }
    }

    /// Synchronized nodal velocities v^n (m/s).
    pub fn velocities(&self) -> Nodal<'_> {
        Nodal {
            x: &self.velocity[0],
            y: &self.velocity[1],
            z: &self.velocity[2],
        }
    }

    /// The Prony internal variables of every element (layout of
    /// [`crate::material::ViscoHyperelastic`], `state_len` per material point).
    pub fn viscous_state(&self) -> &[f64] {
        &self.elements.viscous
    }
}

/// The energies of a solid at the instant of its current positions (J, simulated part):
/// unlike the ledger (one step behind, at t^n of the last step) this is the instant of
/// [`Solid::ball_state`].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct EnergySnapshot {
    /// Kinetic energy 1/2 sum m_a |v_a^n|^2 of the synchronized velocities (J).
    pub kinetic: f64,
    /// Strain energy stored by the material, cavity gas included (J).
    pub strain: f64,
    /// Hourglass and distortion-control energy (J).
    pub hourglass: f64,
    /// Gravity potential -sum m_a g . x_a, from the origin (J).
    pub gravity: f64,
    /// Viscous dissipation since the solid's start or its last [`Solid::set_ball_state`] (J).
    pub dissipation: f64,
}

impl EnergySnapshot {
    /// Mechanical energy: kinetic + strain + hourglass + gravity (J).
    pub fn mechanical(&self) -> f64 {
        self.kinetic + self.strain + self.hourglass + self.gravity
    }
}

impl Solid {
    /// The synchronized velocity v^n of node `a` (module docs of [`BallState`]), with the
    /// external forces now set (zero after a step).
    #[inline]
    fn synchronized_velocity(&self, a: usize) -> [f64; 3] {
        let half_prev = 0.5 * self.previous_dt.unwrap_or(0.0);
        let inv = 1.0 / self.mass[a];
        let g = self.options.gravity;
        let mut acc = [
            (self.fx[a] + self.ex[a]) * inv + g[0],
            (self.fy[a] + self.ey[a]) * inv + g[1],
            (self.fz[a] + self.ez[a]) * inv + g[2],
        ];
        let mut v = [self.vx[a], self.vy[a], self.vz[a]];
        if self.constrained_z[a] {
            acc[2] = 0.0;
            v[2] = 0.0;
        }
        std::array::from_fn(|i| v[i] + half_prev * acc[i])
    }

    /// The ball's state now ([`BallState`]).
    pub fn ball_state(&self) -> BallState {
        let c = self.metrics().centre_of_mass;
        let n = self.x.len();
        let mut velocity = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for a in 0..n {
            let v = self.synchronized_velocity(a);
            for i in 0..3 {
                velocity[i][a] = v[i];
            }
        }
        let selective_reduced = self.options.formulation == ElementFormulation::SelectiveReduced;
        let mut elements = self.elements.clone();
        if selective_reduced {
            shift_history_nodes(&mut elements.history, c, -1.0);
        }
        BallState {
            centre: c,
            offset: [
                self.x.iter().map(|x| x - c[0]).collect(),
                self.y.iter().map(|y| y - c[1]).collect(),
                self.z.iter().map(|z| z - c[2]).collect(),
            ],
            velocity,
            elements,
            selective_reduced,
        }
    }

    /// Puts the solid in `state` with its centre of mass at `centre` (m): x_a = centre + r_a,
    /// the state's velocities and element variables. The solid then starts anew: its next
    /// step is a first step from v^n (which continues the leapfrog of the solid the state came
    /// from), and its ledger (external work, gravity potential, viscous dissipation) counts
    /// from here. A half model keeps its plane: `centre[2]` must be 0.
    pub fn set_ball_state(&mut self, state: &BallState, centre: [f64; 3]) -> Result<(), FemError> {
        let n = self.x.len();
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(FemError::InvalidParameter { field, value, reason })
        };
        if state.offset[0].len() != n {
            return bad(
                "ball_state",
                state.offset[0].len() as f64,
                "has another node count than the solid",
            );
        }
        if state.elements.viscous.len() != self.elements.viscous.len()
            || state.elements.history.len() != self.elements.history.len()
        {
            return bad(
                "ball_state",
                state.elements.viscous.len() as f64,
                "has another element layout than the solid",
            );
        }
        let selective_reduced = self.options.formulation == ElementFormulation::SelectiveReduced;
        if state.selective_reduced != selective_reduced {
            return bad("ball_state", f64::NAN, "comes from another element formulation");
        }
        if centre.iter().any(|c| !c.is_finite()) {
            return bad("centre", f64::NAN, "must be finite");
        }
        if self.mesh.symmetry == Symmetry::PlaneZ && centre[2] != 0.0 {
            return bad("centre[2]", centre[2], "a half model is centred on its plane z = 0");
        }
        for a in 0..n {
            self.x[a] = centre[0] + state.offset[0][a];
            self.y[a] = centre[1] + state.offset[1][a];
            self.z[a] = centre[2] + state.offset[2][a];
            self.vx[a] = state.velocity[0][a];
            self.vy[a] = state.velocity[1][a];
            self.vz[a] = state.velocity[2][a];
        }
        self.elements.clone_from(&state.elements);
        if selective_reduced {
            shift_history_nodes(&mut self.elements.history, centre, 1.0);
        }
        self.ex.fill(0.0);
        self.ey.fill(0.0);
        self.ez.fill(0.0);
        // The same configuration and no elapsed time: the Prony variables and the stress work
        // are unchanged (up to the translation's round-off).
        self.evaluate_internal(0.0)?;
        // Dissipation counts from here: work = stored.
        for s in self.elements.scalars.chunks_exact_mut(SCALARS) {
            s[S_WORK] = s[S_STORED];
        }
        self.previous_dt = None;
        self.ledger = EnergyLedger::default();
        self.external_work = 0.0;
        self.gravity_potential0 = 0.0;
        Ok(())
    }

    /// The energies now ([`EnergySnapshot`]), without allocating.
    pub fn energy_snapshot(&self) -> EnergySnapshot {
        let g = self.options.gravity;
        let (mut kinetic, mut gravity) = (0.0, 0.0);
        for a in 0..self.x.len() {
            let v = self.synchronized_velocity(a);
            let m = self.mass[a];
            kinetic += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            gravity -= m * (g[0] * self.x[a] + g[1] * self.y[a] + g[2] * self.z[a]);
        }
        let (stored, hourglass, work) = self.element_energies();
        let elastic = self.layers.iter().all(|l| l.material.model.prony.terms.is_empty());
        EnergySnapshot {
            kinetic,
            strain: stored + if self.cavity.is_some() { self.cavity_energy } else { 0.0 },
            hourglass,
            gravity,
            dissipation: if elastic { 0.0 } else { work - stored },
        }
    }

    /// Lowest y over the surface nodes (m), of the current positions.
    pub fn surface_min_y(&self) -> f64 {
        self.mesh
            .surface_nodes
            .iter()
            .fold(f64::INFINITY, |lo, &a| lo.min(self.y[a]))
    }

    /// Velocity of the centre of mass (m/s) from the nodal velocities of the last step,
    /// v^(n-1/2), in the plane of a half model (x, y; z of the whole body is 0).
    pub fn centre_velocity(&self) -> [f64; 3] {
        let (mut m, mut p) = (0.0, [0.0; 3]);
        for a in 0..self.x.len() {
            m += self.mass[a];
            p[0] += self.mass[a] * self.vx[a];
            p[1] += self.mass[a] * self.vy[a];
            p[2] += self.mass[a] * self.vz[a];
        }
        if self.mesh.symmetry == Symmetry::PlaneZ {
            p[2] = 0.0;
        }
        p.map(|p| p / m)
    }
}

/// Adds `sign` x `centre` (m) to the node coordinates the selective-reduced element keeps in
/// its history (slots 24..48 of each element).
fn shift_history_nodes(history: &mut [f64], centre: [f64; 3], sign: f64) {
    for h in history.chunks_exact_mut(super::internal_force::HISTORY) {
        for a in 0..8 {
            for i in 0..3 {
                h[24 + 3 * a + i] += sign * centre[i];
            }
        }
    }
}

/// The first node with a non-finite component.
pub(crate) fn first_non_finite(x: &[f64], y: &[f64], z: &[f64]) -> Option<usize> {
    x.par_iter()
        .zip(y.par_iter())
        .zip(z.par_iter())
        .with_min_len(1024)
        .position_first(|((a, b), c)| !(a.is_finite() && b.is_finite() && c.is_finite()))
}

/// A half model only admits motions that keep the plane z = 0.
pub(crate) fn check_symmetric_motion(
    symmetry: Symmetry,
    velocity: [f64; 3],
    angular_velocity: [f64; 3],
    centre: [f64; 3],
) -> Result<(), FemError> {
    if velocity
        .iter()
        .chain(&angular_velocity)
        .chain(&centre)
        .any(|v| !v.is_finite())
    {
        return Err(FemError::InvalidParameter {
            field: "velocity",
            value: f64::NAN,
            reason: "velocity, angular velocity and centre must be finite",
        });
    }
    if symmetry == Symmetry::PlaneZ {
        if velocity[2] != 0.0 {
            return Err(FemError::InvalidParameter {
                field: "velocity[2]",
                value: velocity[2],
                reason: "a half model (symmetry plane z = 0) cannot move along z",
            });
        }
        if angular_velocity[0] != 0.0 || angular_velocity[1] != 0.0 {
            return Err(FemError::InvalidParameter {
                field: "angular_velocity",
                value: angular_velocity[0].abs().max(angular_velocity[1].abs()),
                reason: "a half model (symmetry plane z = 0) can only spin about z",
            });
        }
        if centre[2] != 0.0 {
            return Err(FemError::InvalidParameter {
                field: "centre[2]",
                value: centre[2],
                reason: "the spin axis of a half model lies in the plane z = 0",
            });
        }
    }
    Ok(())
}
