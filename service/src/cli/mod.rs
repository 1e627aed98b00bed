//! One module per `ricochet` subcommand.
pub mod common;
pub mod diagnose;
pub mod diagnose_synth;
pub mod material;
pub mod probe;
pub mod rom;
pub mod run;
pub mod serve;
pub mod status;
pub mod submit;
pub mod sweep;
pub mod throw;
pub mod worker;
