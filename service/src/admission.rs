//! Admission: a case is accepted only if its estimated cost
//! ([`ricochet_solver::cost::estimate`]: water cells, sphere elements, steps, peak memory,
//! stored series) fits the limits, so that no accepted case can take a worker (or a server
//! with in-process workers) down. The same check runs at submission (a 422 naming the field,
//! the estimate and the limit) and again on the worker before the run (a case stored by an
//! older build, or under other limits, is discarded with the reason).
//!
//! The default memory budget per case is half of the host's memory shared among the worker
//! slots: `M_case = max(256 MiB, M_host / (2 n_slots))`.
use ricochet_solver::cost::{CostEstimate, CostLimits, estimate};
use ricochet_solver::scenario::Scenario;

use crate::model::FieldError;

/// The host's memory (`MemTotal` of `/proc/meminfo`), bytes; `None` where there is no such
/// file.
pub fn host_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The default limits for `slots` concurrent cases on this host (8 GiB assumed where the
/// host's memory cannot be read).
pub fn default_limits(slots: usize) -> CostLimits {
    CostLimits::for_host(host_memory().unwrap_or(8 << 30), slots)
}

/// Estimates a validated scenario and checks it against `limits`; the error names the
/// scenario's field (`scenario.tank.mesh_size`), the estimate and the limit.
pub fn check(scenario: &Scenario, limits: &CostLimits) -> Result<CostEstimate, FieldError> {
    let e = estimate(scenario);
    e.check(limits)
        .map_err(|over| FieldError::new(format!("scenario.{}", over.field), format!("over the limits: {over}")))?;
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_memory_is_read_and_budgets_are_shared() {
        if std::path::Path::new("/proc/meminfo").exists() {
            assert!(host_memory().unwrap() > 64 << 20);
        }
        let one = default_limits(1).max_memory;
        let four = default_limits(4).max_memory;
        assert!(one >= four && four >= 256 << 20);
    }

    #[test]
    fn errors_name_the_scenario_field() {
        let mut s = Scenario::default();
        s.tank.mesh_size = 1e-4;
        let e = check(&s, &CostLimits::default()).unwrap_err();
        assert_eq!(e.field, "scenario.tank.mesh_size");
        assert!(e.message.contains("limit is"), "{e}");
    }
}
