//! Running one impact with any model: the entry point the CLI, the service and the
//! diagnosis call. The run's types are defined in [`crate::run_types`] and re-exported here.
pub use crate::run_types::{Progress, RunControl, RunError, RunReport, StopReason};
use crate::scenario::{ModelKind, Scenario};

/// Runs one impact with the model the scenario names.
pub fn run(scenario: &Scenario, control: &RunControl) -> Result<RunReport, RunError> {
    scenario.validate()?;
    match scenario.model {
        ModelKind::Cel => crate::cel::run(scenario, control),
        ModelKind::Rom => crate::rom::run(scenario, control),
    }
}
