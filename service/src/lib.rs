//! # ricochet-service
//!
//! The sweep service: sweep definitions ([`sweep`]), the case state machine and leases
//! ([`lease`]), stores behind one trait ([`store`], SQLite now), the worker pool that runs
//! cases on blocking threads with heartbeats ([`worker`]), the REST API and HTML pages
//! ([`api`]), phase maps ([`phase_map`]) and the `ricochet` CLI ([`cli`]).
//!
//! The physics is reached through the [`model::CaseRunner`] trait; [`synthetic`] is the
//! closed-form test model, [`solver_model`] the solver's models.
#![warn(missing_docs)]

pub mod admission;
pub mod api;
pub mod design;
pub mod json_input;
pub mod lease;
pub mod model;
pub mod phase_map;
pub mod queue_forward;
pub mod solver_model;
mod standard_models;
pub mod store;
pub mod sweep;
pub mod synthetic;
pub mod worker;
