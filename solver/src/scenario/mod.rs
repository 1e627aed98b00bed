//! The impact scenario: every input of one simulated impact, with the seed's defaults
//! (docs/model/design.md section 3). Serde, TOML and JSON; unknown fields are rejected, and
//! [`Scenario::validate`] rejects out-of-range values naming the field.
//!
//! Units: SI, except angles, which users give in degrees (`impact.beta`), as in the paper.
//! A scenario is what the CEL run, the reduced-order model, the service and the diagnosis all
//! share: a sweep case is a scenario with `impact.v0`, `impact.beta` and
//! `sphere.shear_modulus` (or `sphere.rigid`) set.

mod error;
mod extension;
mod geometry;
mod overrides;

pub use error::ScenarioError;
pub use extension::{Extension, ExtensionParseError};
pub use geometry::{BallGeometry, CoreMaterial};
pub use overrides::merge_json;

use serde::{Deserialize, Serialize};

use crate::material::{Elastomer, HyperelasticLaw, NeoHookean, Ogden, PronySeries, ViscoHyperelastic};

/// The version string that goes into every input hash: results computed by another solver
/// version are never reused. It names the revision of the metric definitions too
/// ([`crate::metrics`]; 2: the outcome read at the observation time), so stored results whose
/// outcome was read at the end of the run are not reused, and of the ROM's default closure
/// (`rom-closure-2`: calibrated against the 6 mm CEL, [`crate::rom::RomClosure`]), so ROM
/// results of the earlier closure are not reused either, and of the sphere's default element
/// (`element-2`: selective-reduced with distortion control, [`crate::fem`]), so CEL results of
/// the one-point element are not reused, and of the default coupling (`coupling-2`: the split
/// stencil sampled a quarter cell inside, [`crate::coupling`]), and of the cut-cell coupling's
/// rules (`cut-cell-2`: closed faces take their open neighbours' velocities, full merge groups
/// mix hydrostatically, [`crate::fluid::SolidFractions`]).
pub const SOLVER_VERSION: &str = concat!(
    "ricochet-solver ",
    env!("CARGO_PKG_VERSION"),
    " metrics-2 rom-closure-2 element-2 coupling-2 cut-cell-2"
);

/// Which impact model runs the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The coupled Eulerian-Lagrangian simulation (about a minute per impact).
    #[default]
    Cel,
    /// The reduced-order ODE model (milliseconds per impact).
    Rom,
}

impl ModelKind {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cel => "cel",
            Self::Rom => "rom",
        }
    }
}

/// The hyperelastic law of the sphere, parameterised by its long-term small-strain shear
/// modulus `sphere.shear_modulus` so a stiffness sweep changes one number.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LawSpec {
    /// Neo-Hookean (the paper's choice, section 4.1).
    #[default]
    NeoHookean,
    /// Ogden N = 1 with exponent `alpha` and the same small-strain modulus
    /// (mu = 2 G / alpha in the convention of the paper's equation 5; alpha = 2 is neo-Hookean).
    Ogden {
        /// Exponent alpha (the seed's fit: 2.8156).
        alpha: f64,
    },
}

/// The sphere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SphereSpec {
    /// Radius (m). Seed: 25.4 mm.
    pub radius: f64,
    /// Density (kg/m^3). Seed: 1050 (specific gravity 1.05).
    pub density: f64,
    /// Long-term small-strain shear modulus G_inf (Pa). Seed: 89,170 Pa.
    pub shear_modulus: f64,
    /// Hyperelastic law.
    pub law: LawSpec,
    /// Prony series on the shear response; the law's modulus is long-term unless
    /// `prony.basis = "instantaneous"`. Seed: Table 3.
    pub prony: PronySeries,
    /// Poisson's ratio that sets the bulk modulus from the instantaneous shear modulus
    /// (Abaqus/Explicit's default 0.475 for D1 = 0).
    pub poisson_ratio: f64,
    /// Nominal element size of the Lagrangian mesh (m). Seed: 6 mm.
    pub mesh_size: f64,
    /// Rigid sphere (the rigid-sphere limit; material ignored except density).
    pub rigid: bool,
    /// The ball's construction (solid, hollow, cored); solid is not serialised, so solid
    /// scenarios keep their files and input hashes.
    #[serde(skip_serializing_if = "BallGeometry::is_solid")]
    pub geometry: BallGeometry,
}

impl Default for SphereSpec {
    fn default() -> Self {
        Self {
            radius: 0.0254,
            density: 1050.0,
            shear_modulus: crate::material::elastomer::SEED_NEO_HOOKEAN_MU,
            law: LawSpec::NeoHookean,
            prony: PronySeries::dragon_skin_10(),
            poisson_ratio: crate::material::ABAQUS_EXPLICIT_DEFAULT_POISSON,
            mesh_size: 0.006,
            rigid: false,
            geometry: BallGeometry::Solid,
        }
    }
}

impl SphereSpec {
    /// The complete material.
    pub fn elastomer(&self) -> Elastomer {
        let k = Elastomer::default_bulk_modulus(self.shear_modulus, &self.prony, self.poisson_ratio);
        let law_g = self.shear_modulus / self.prony.long_term_factor();
        let law = match self.law {
            LawSpec::NeoHookean => HyperelasticLaw::NeoHookean(NeoHookean {
                c10: 0.5 * law_g,
                bulk_modulus: k,
            }),
            LawSpec::Ogden { alpha } => HyperelasticLaw::Ogden(Ogden::with_shear_modulus(law_g, alpha, k)),
        };
        Elastomer {
            density: self.density,
            model: ViscoHyperelastic {
                law,
                prony: self.prony.clone(),
            },
        }
    }

    /// Mass of the full ball (kg): rho 4/3 pi R^3 for a solid ball; the shell only for a
    /// hollow one (the gas's mass neglected); shell plus core for a cored one.
    pub fn mass(&self) -> f64 {
        let ball = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        match self.geometry {
            BallGeometry::Solid => self.density * ball(self.radius),
            BallGeometry::Hollow { wall_thickness, .. } => {
                self.density * (ball(self.radius) - ball(self.radius - wall_thickness))
            }
            BallGeometry::Cored { core_radius, core } => {
                self.density * (ball(self.radius) - ball(core_radius)) + core.density() * ball(core_radius)
            }
        }
    }

    /// Volume of the whole ball, cavity included (m^3): 4/3 pi R^3.
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3)
    }

    /// Mean density, mass over volume (kg/m^3): what buoyancy sees.
    pub fn mean_density(&self) -> f64 {
        self.mass() / self.volume()
    }

    /// Moment of inertia of the full ball about a diameter (kg m^2): 2/5 m R^2 for a solid
    /// ball, 8/15 pi rho (R^5 - R_i^5) for a shell, the sum of shell and core for a cored ball.
    pub fn moment_of_inertia(&self) -> f64 {
        let i = |rho: f64, r: f64| 8.0 / 15.0 * std::f64::consts::PI * rho * r.powi(5);
        match self.geometry {
            BallGeometry::Solid => i(self.density, self.radius),
            BallGeometry::Hollow { wall_thickness, .. } => {
                i(self.density, self.radius) - i(self.density, self.radius - wall_thickness)
            }
            BallGeometry::Cored { core_radius, core } => {
                i(self.density, self.radius) - i(self.density, core_radius) + i(core.density(), core_radius)
            }
        }
    }

    /// The mesh layout of the geometry.
    pub fn ball_layout(&self) -> crate::mesh::BallLayout {
        use crate::mesh::BallLayout;
        match self.geometry {
            BallGeometry::Solid => BallLayout::Solid,
            BallGeometry::Hollow { wall_thickness, .. } => BallLayout::Hollow { wall: wall_thickness },
            BallGeometry::Cored { core_radius, .. } => BallLayout::Cored { core_radius },
        }
    }

    /// The FE ball of this sphere (half model, z >= 0, centred on the origin): mesh, layer
    /// materials (layer 0 the outer one, layer 1 a core) and cavity gas. A rigid core is
    /// refused (the FE ball takes elastomer cores), naming the field.
    pub fn fe_ball(&self) -> Result<FeBall, ScenarioError> {
        let mesh = crate::mesh::BallMesh::generate(
            self.ball_layout(),
            self.radius,
            self.mesh_size,
            crate::mesh::Symmetry::PlaneZ,
        )
        .map_err(|e| ScenarioError::Invalid {
            field: "sphere.geometry".into(),
            value: f64::NAN,
            reason: e.to_string(),
        })?;
        let shell = self.elastomer();
        let mut materials = vec![shell];
        if let BallGeometry::Cored { core, .. } = self.geometry {
            match core {
                CoreMaterial::Elastomer { shear_modulus, density } => {
                    let core_spec = Self {
                        shear_modulus,
                        density,
                        geometry: BallGeometry::Solid,
                        ..self.clone()
                    };
                    materials.push(core_spec.elastomer());
                }
                CoreMaterial::Rigid { .. } => {
                    return Err(ScenarioError::Invalid {
                        field: "sphere.geometry.core.kind".into(),
                        value: f64::NAN,
                        reason: "a rigid core runs in the ROM (model = \"rom\"); the FE ball takes an elastomer core"
                            .into(),
                    });
                }
            }
        }
        Ok((mesh, materials, self.geometry.cavity_gas()))
    }
}

/// The FE ball of a [`SphereSpec`]: the mesh with its layers, one material per layer (outer
/// first) and the cavity gas of a hollow ball.
pub type FeBall = (crate::mesh::BallMesh, Vec<Elastomer>, Option<crate::fem::CavityGas>);

/// Which condition a face of the water box imposes (the seed's section 6, plus walls).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryKind {
    /// Mirror plane: zero normal velocity, zero shear.
    Symmetry,
    /// Solid slip wall.
    Wall,
    /// No inflow, non-reflecting outflow (the seed's tank bottom).
    NoInflowOutflow,
    /// Free inflow, non-reflecting outflow (the seed's tank sides).
    FreeInflowOutflow,
    /// Unconstrained (the seed's top).
    Open,
}

/// The six faces of the water box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TankBoundaries {
    /// x = 0 face.
    pub x_min: BoundaryKind,
    /// x = length face.
    pub x_max: BoundaryKind,
    /// Bottom.
    pub y_min: BoundaryKind,
    /// Top.
    pub y_max: BoundaryKind,
    /// z = 0: the symmetry plane of the half model.
    pub z_min: BoundaryKind,
    /// Far side.
    pub z_max: BoundaryKind,
}

impl Default for TankBoundaries {
    fn default() -> Self {
        Self {
            x_min: BoundaryKind::FreeInflowOutflow,
            x_max: BoundaryKind::FreeInflowOutflow,
            y_min: BoundaryKind::NoInflowOutflow,
            y_max: BoundaryKind::Open,
            z_min: BoundaryKind::Symmetry,
            z_max: BoundaryKind::FreeInflowOutflow,
        }
    }
}

/// The water tank (half model, z >= 0). The box spans x in [0, length],
/// y in [-water_depth, height - water_depth], z in [0, width].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TankSpec {
    /// Length along x (m). Seed: 0.80.
    pub length: f64,
    /// Height along y, water plus void (m). Seed: 0.25.
    pub height: f64,
    /// Width along z of the half model (m). Seed: 0.10.
    pub width: f64,
    /// Water depth (m). Not in the seed; 0.15 m assumed (docs/model/design.md section 3).
    pub water_depth: f64,
    /// Eulerian cell size (m). Seed: 6 mm.
    pub mesh_size: f64,
    /// Boundary conditions.
    pub boundaries: TankBoundaries,
}

impl Default for TankSpec {
    fn default() -> Self {
        Self {
            length: 0.80,
            height: 0.25,
            width: 0.10,
            water_depth: 0.15,
            mesh_size: 0.006,
            boundaries: TankBoundaries::default(),
        }
    }
}

/// The water (the seed's Table 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WaterSpec {
    /// Reference density rho0 (kg/m^3).
    pub density: f64,
    /// Sound speed c (m/s): the physical 1483 by default; a lowered value (at least 10 V0)
    /// makes quick runs and is recorded with every result.
    pub sound_speed: f64,
    /// Dynamic viscosity (Pa s).
    pub viscosity: f64,
}

impl Default for WaterSpec {
    fn default() -> Self {
        Self {
            density: 1000.0,
            sound_speed: 1483.0,
            viscosity: 8.9e-4,
        }
    }
}

/// The impact conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImpactSpec {
    /// Impact speed V0 (m/s). Default: Table 7's V_L at 20 deg.
    pub v0: f64,
    /// Impact angle beta below the horizontal (degrees): V0 (cos b, -sin b, 0).
    pub beta: f64,
    /// Initial spin about z (rad/s, positive counter-clockwise seen from +z).
    pub spin: f64,
    /// Initial x of the centre (m). docs/model/design.md: 0.10.
    pub start_x: f64,
    /// Gap between the lowest point and the surface at the start (m). docs/model/design.md: 1 mm.
    pub clearance: f64,
}

impl Default for ImpactSpec {
    fn default() -> Self {
        Self {
            v0: 16.83,
            beta: 20.0,
            spin: 0.0,
            start_x: 0.10,
            clearance: 0.001,
        }
    }
}

impl ImpactSpec {
    /// Initial velocity vector (m/s).
    pub fn velocity(&self) -> [f64; 3] {
        let b = self.beta.to_radians();
        [self.v0 * b.cos(), -self.v0 * b.sin(), 0.0]
    }
}

/// Tangential behaviour of the sphere-water interface.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Friction {
    /// Frictionless (the seed's default, section 6).
    #[default]
    None,
    /// Coulomb friction with coefficient `mu` on the normal coupling force.
    Coulomb {
        /// Friction coefficient (-).
        mu: f64,
    },
    /// No slip: the tangential relative velocity is penalised like the normal one
    /// (the seed's "rough" contact, section 8.1).
    NoSlip,
}

/// How the sphere and the water are coupled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingKind {
    /// Penalty springs at points on the sphere's surface ([`crate::coupling`]).
    #[default]
    Penalty,
    /// Cut cells: the water keeps out of the sphere's volume and pushes on it through the
    /// obstructed faces ([`crate::coupling::cut_cell`]); frictionless.
    CutCell,
}

impl CouplingKind {
    /// Whether this is the default (left out of a serialised scenario, so that the inputs
    /// hash of a scenario that does not choose is the same as before the choice existed).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Sphere-water coupling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CouplingSpec {
    /// The coupling method; the penalty fields below apply to `penalty`.
    #[serde(skip_serializing_if = "CouplingKind::is_default")]
    pub kind: CouplingKind,
    /// Tangential behaviour.
    pub friction: Friction,
    /// Penalty factor PFAC (-): k = PFAC K A^2 / V.
    pub penalty_factor: f64,
    /// Damping of the penalty spring as a fraction of critical (-).
    pub damping_ratio: f64,
    /// Coupling points per face edge (n x n points per face, at least 2 where a face is
    /// coarser than a cell).
    pub points_per_edge: usize,
    /// Water fraction at a coupling point that makes it wet (-): `coupling` module docs.
    pub wet_on: f64,
    /// Water fraction below which a wet point dries (-), at most `wet_on`.
    pub wet_off: f64,
    /// Offset of each point's water stencil along the outward normal, in cells (-);
    /// negative is inside the sphere.
    pub sample_offset: f64,
    /// Split each point's stencil into the faces in front of the surface and those behind,
    /// one penalty spring each (`coupling` module docs, "Split stencil").
    pub split_stencil: bool,
}

impl CouplingSpec {
    /// Stencil offset of the default (split) scheme, in cells along the outward normal: a
    /// quarter of a cell inside the surface ([`crate::coupling`] module docs, "Stencil
    /// offset").
    pub const DEFAULT_SAMPLE_OFFSET: f64 = -0.25;
}

impl Default for CouplingSpec {
    fn default() -> Self {
        Self {
            kind: CouplingKind::default(),
            friction: Friction::None,
            penalty_factor: 0.1,
            damping_ratio: 0.5,
            points_per_edge: 2,
            wet_on: 0.35,
            wet_off: 0.1,
            sample_offset: Self::DEFAULT_SAMPLE_OFFSET,
            split_stencil: true,
        }
    }
}

/// What a run writes besides its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSpec {
    /// Times (s) of z = 0 slice pictures and VTK snapshots.
    pub snapshot_times: Vec<f64>,
    /// Interval (s) between time-series samples.
    pub sample_interval: f64,
    /// Write VTK files for ParaView at the snapshot times.
    pub vtk: bool,
    /// Delay (s) from the first contact to the observation time at which the outcome is read
    /// (`metrics` module docs). Default [`crate::metrics::OUTCOME_OBSERVATION_DELAY`], 10 ms
    /// (the seed's Figure 6). Scenario files written before it existed read the default.
    pub outcome_observation_delay: f64,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            snapshot_times: vec![0.0025, 0.005, 0.0075, 0.01, 0.02],
            sample_interval: 1e-4,
            vtk: true,
            outcome_observation_delay: crate::metrics::OUTCOME_OBSERVATION_DELAY,
        }
    }
}

/// One impact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The model that runs it.
    pub model: ModelKind,
    /// The sphere.
    pub sphere: SphereSpec,
    /// The tank.
    pub tank: TankSpec,
    /// The water.
    pub water: WaterSpec,
    /// The impact.
    pub impact: ImpactSpec,
    /// The coupling.
    pub coupling: CouplingSpec,
    /// Gravity (m/s^2), acting along -y.
    pub gravity: f64,
    /// Simulated time (s). Seed: 100 ms.
    pub duration: f64,
    /// Stop as soon as the outcome is settled (clear of the water and rising, or sunk).
    pub stop_when_settled: bool,
    /// Model extensions (docs/model/design.md section 7), applied by [`Scenario::effective`].
    pub extensions: Vec<Extension>,
    /// Outputs.
    pub outputs: OutputSpec,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            model: ModelKind::Cel,
            sphere: SphereSpec::default(),
            tank: TankSpec::default(),
            water: WaterSpec::default(),
            impact: ImpactSpec::default(),
            coupling: CouplingSpec::default(),
            gravity: 9.81,
            duration: 0.1,
            stop_when_settled: true,
            extensions: Vec::new(),
            outputs: OutputSpec::default(),
        }
    }
}

impl Scenario {
    /// The default scenario (the seed case) run with `model` at impact speed `v0` (m/s) and
    /// angle `beta` below the horizontal (deg).
    pub fn impact_at(model: ModelKind, v0: f64, beta: f64) -> Self {
        let mut s = Self {
            model,
            ..Self::default()
        };
        s.impact.v0 = v0;
        s.impact.beta = beta;
        s
    }

    /// Parses TOML; unknown fields and type errors name the field.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let mut s: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        let given = toml::from_str::<toml::Table>(text)
            .ok()
            .and_then(|t| t.get("outputs")?.get("snapshot_times").cloned())
            .is_some();
        if !given {
            s.drop_snapshots_after_end();
        }
        s.validate()?;
        Ok(s)
    }

    /// Parses JSON; unknown fields and type errors name the field.
    pub fn from_json_str(text: &str) -> Result<Self, ScenarioError> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        Self::from_overrides(&value)
    }

    /// The default scenario with `overrides` (a JSON object with any subset of the fields,
    /// nested) merged over it, then validated.
    pub fn from_overrides(overrides: &serde_json::Value) -> Result<Self, ScenarioError> {
        let mut base = serde_json::to_value(Self::default()).expect("the default scenario serialises");
        merge_json(&mut base, overrides)?;
        let mut s: Self = serde_json::from_value(base).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        if overrides.pointer("/outputs/snapshot_times").is_none() {
            s.drop_snapshots_after_end();
        }
        s.validate()?;
        Ok(s)
    }

    /// Drops the snapshot times after the end of the run. The parsers call it when the input
    /// does not list `outputs.snapshot_times`, so that a run shortened below 20 ms keeps the
    /// default snapshots that fit; times the input lists itself are validated as given (an
    /// error names the one after the end).
    pub fn drop_snapshots_after_end(&mut self) {
        let end = self.duration;
        self.outputs.snapshot_times.retain(|&t| t <= end);
    }

    /// The scenario the physics runs: extensions applied (the recorded V0 corrected for a
    /// speed bias, an extra Prony term, Ogden stiffening, friction, a Poisson's ratio, a
    /// fluid cell size). Each model calls this once and never looks at `extensions` again.
    pub fn effective(&self) -> Self {
        let mut s = self.clone();
        for e in &self.extensions {
            e.apply(&mut s);
        }
        s.extensions.clear();
        s
    }

    /// Canonical JSON of the scenario with the solver version: the input of [`Self::input_hash`].
    pub fn canonical_json(&self) -> String {
        serde_json::json!({ "solver": SOLVER_VERSION, "scenario": self }).to_string()
    }

    /// SHA-256 of [`Self::canonical_json`], hex: equal inputs give equal hashes.
    pub fn input_hash(&self) -> String {
        use sha2::Digest;
        hex::encode(sha2::Sha256::digest(self.canonical_json().as_bytes()))
    }

    /// Initial kinetic energy of the full sphere (J).
    pub fn initial_kinetic_energy(&self) -> f64 {
        0.5 * self.sphere.mass() * self.impact.v0 * self.impact.v0
    }

    /// Checks every value; the error names the field and the reason.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        use error::{check_positive, check_range};
        let sp = &self.sphere;
        check_positive("sphere.radius", sp.radius)?;
        check_range("sphere.radius", sp.radius, 1e-3, 1.0)?;
        check_range("sphere.density", sp.density, 10.0, 3.0e4)?;
        check_range("sphere.shear_modulus", sp.shear_modulus, 100.0, 1.0e10)?;
        check_range("sphere.poisson_ratio", sp.poisson_ratio, 0.0, 0.4999)?;
        check_range("sphere.mesh_size", sp.mesh_size, sp.radius / 40.0, sp.radius)?;
        if let LawSpec::Ogden { alpha } = sp.law {
            check_range("sphere.law.alpha", alpha, 0.1, 20.0)?;
        }
        sp.prony.validate().map_err(ScenarioError::from_material)?;
        sp.geometry.validate(sp.radius)?;
        if sp.rigid && matches!(sp.geometry, BallGeometry::Cored { .. }) {
            return Err(ScenarioError::Invalid {
                field: "sphere.rigid".into(),
                value: 1.0,
                reason: "a rigid ball has one density; a cored ball needs `rigid = false`".into(),
            });
        }
        let t = &self.tank;
        check_range("tank.length", t.length, 4.0 * sp.radius, 100.0)?;
        check_range("tank.height", t.height, 2.0 * sp.radius, 100.0)?;
        check_range("tank.width", t.width, sp.radius, 100.0)?;
        check_range("tank.water_depth", t.water_depth, sp.radius, t.height)?;
        check_range("tank.mesh_size", t.mesh_size, 1e-4, sp.radius)?;
        let w = &self.water;
        check_range("water.density", w.density, 1.0, 2.0e4)?;
        check_range("water.viscosity", w.viscosity, 0.0, 10.0)?;
        let i = &self.impact;
        check_range("impact.v0", i.v0, 0.0, 200.0)?;
        check_range("impact.beta", i.beta, -90.0, 90.0)?;
        check_range("impact.spin", i.spin, -1e4, 1e4)?;
        check_range("impact.start_x", i.start_x, sp.radius, t.length - sp.radius)?;
        check_range(
            "impact.clearance",
            i.clearance,
            0.0,
            t.height - t.water_depth - 2.0 * sp.radius,
        )?;
        check_positive("water.sound_speed", w.sound_speed)?;
        if w.sound_speed < 10.0 * i.v0 {
            return Err(ScenarioError::Invalid {
                field: "water.sound_speed".into(),
                value: w.sound_speed,
                reason: format!("must be at least 10 x impact.v0 = {} m/s (Mach < 0.1)", 10.0 * i.v0),
            });
        }
        let c = &self.coupling;
        check_range("coupling.penalty_factor", c.penalty_factor, 1e-4, 10.0)?;
        check_range("coupling.damping_ratio", c.damping_ratio, 0.0, 2.0)?;
        check_range("coupling.points_per_edge", c.points_per_edge as f64, 1.0, 8.0)?;
        check_range("coupling.wet_on", c.wet_on, 0.01, 0.99)?;
        check_range("coupling.wet_off", c.wet_off, 0.0, c.wet_on)?;
        check_range("coupling.sample_offset", c.sample_offset, -1.0, 1.0)?;
        if let Friction::Coulomb { mu } = c.friction {
            check_range("coupling.friction.mu", mu, 0.0, 10.0)?;
        }
        if c.kind == CouplingKind::CutCell && c.friction != Friction::None {
            return Err(ScenarioError::Invalid {
                field: "coupling.friction".into(),
                value: f64::NAN,
                reason: "the cut-cell coupling is frictionless: choose coupling.kind = \"penalty\" for friction".into(),
            });
        }
        check_range("gravity", self.gravity, 0.0, 100.0)?;
        check_range("duration", self.duration, 1e-6, 10.0)?;
        check_range(
            "outputs.sample_interval",
            self.outputs.sample_interval,
            1e-7,
            self.duration,
        )?;
        // After the end of the run is allowed: the outcome is then read at the last sample.
        check_range(
            "outputs.outcome_observation_delay",
            self.outputs.outcome_observation_delay,
            1e-6,
            10.0,
        )?;
        for (k, &t) in self.outputs.snapshot_times.iter().enumerate() {
            check_range(&format!("outputs.snapshot_times[{k}]"), t, 0.0, self.duration)?;
        }
        for (k, e) in self.extensions.iter().enumerate() {
            e.validate().map_err(|err| err.prefixed(&format!("extensions[{k}]")))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
