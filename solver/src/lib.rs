//! # ricochet-solver
//!
//! Coupled Eulerian-Lagrangian (CEL) simulation of an elastomeric sphere striking a free water
//! surface. SI units throughout; y is up, the undisturbed surface is y = 0, the sphere travels
//! in +x and z = 0 is the symmetry plane of the half model (see `docs/model/design.md`).
//!
//! No async and no database here: the service crate drives this one.
#![warn(missing_docs)]

pub mod calibration;
pub mod cel;
pub mod cost;
pub mod coupling;
pub mod diagnosis;
pub mod fem;
pub mod fluid;
pub mod material;
pub mod mesh;
pub mod metrics;
pub mod output;
pub mod rom;
pub mod run;
pub mod run_types;
pub mod scenario;
pub mod throw;
pub mod validation;
