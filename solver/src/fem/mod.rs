//! The Lagrangian sphere: explicit finite elements for a hyperelastic, viscoelastic ball,
//! and its rigid limit.
//!
//! # Formulation (decided here, see `docs/model/design.md` section 4)
//!
//! 8-node hexahedra, total Lagrangian (each step F from the reference and current
//! coordinates, so a spinning sphere is objective with no rotation update; the Prony branches
//! live in the reference frame). Two elements ([`formulation`]):
//!
//! * **selective-reduced (mean dilatation), the default**: the isochoric response and the
//!   Prony states at the 2 x 2 x 2 Gauss points, the volumetric response from the element's
//!   mean dilatation. No volumetric locking at nu = 0.475 and no hourglass modes; the
//!   material resists every non-uniform pattern itself. Chosen after the fast Table 7 entries
//!   (rho V0^2 = 5-10 G0) folded corners of the one-point element within 1 ms;
//! * one-point (uniform gradient) with **Flanagan-Belytschko hourglass control, stiffness
//!   form, scaled by the instantaneous shear modulus** (the first choice: one stress
//!   evaluation per element, as Abaqus' C3D8R); its coefficient makes a cubic element bend
//!   exactly ([`hourglass`]), its energy is reported.
//!
//! Both carry the **distortion control** ([`distortion`]): a corner-volume barrier, zero
//! while every corner keeps half its reference volume, that keeps the trilinear map
//! invertible (Abaqus/Explicit offers a distortion control for the same purpose). Its
//! energy is reported with the hourglass energy.
//!
//! Lumped (row-sum) mass, explicit central differences with a variable step, the stable
//! step from the dilatational wave speed of the instantaneous moduli and the element's
//! gradient operator ([`internal_force`]), gravity, the z = 0 symmetry plane, external nodal
//! forces from the caller ([`Solid`]), an energy ledger ([`EnergyLedger`]) and whole-body
//! metrics ([`BodyMetrics`]). [`RigidBody`] is the rigid-sphere limit with the same surface,
//! and [`Body`] / [`LagrangianBody`] is what the coupling drives.
//!
//! Element loops run in parallel over fixed chunks and gather per node in a fixed order,
//! so results are identical for any thread count; `step` does not allocate.
mod body;
mod body_metrics;
pub mod cavity;
pub(crate) mod distortion;
pub(crate) mod element;
mod error;
pub mod formulation;
pub mod hourglass;
pub(crate) mod internal_force;
mod ledger;
pub(crate) mod mass;
mod nodal;
mod prony_step;
mod rigid;
mod solid;

pub use body::{Body, LagrangianBody};
pub use body_metrics::BodyMetrics;
pub use cavity::CavityGas;
pub use distortion::DistortionControl;
pub use element::ElementGeometry;
pub use error::FemError;
pub use formulation::ElementFormulation;
pub use hourglass::HourglassControl;
pub use ledger::EnergyLedger;
pub use nodal::{Nodal, NodalMut};
pub use rigid::{MassProperties, RigidBody, RigidOptions};
pub use solid::{BallState, EnergySnapshot, Solid, SolidOptions};

/// Gravitational acceleration of the seed case (m/s^2), section 6.
pub const STANDARD_GRAVITY: f64 = 9.81;
/// Density of water the specific gravity refers to (kg/m^3), the seed's Table 5.
pub const WATER_DENSITY: f64 = 1000.0;
