//! Decoding of query rows into the store's types, shared by the backends: both select the
//! same column names (`CASE_COLUMNS`, the sweep summary's aggregates, the workers and
//! attempts columns), so one function per type serves both. [`QueueRow`] hides the one
//! difference in representation: a boolean is `BOOLEAN` on Postgres and `INTEGER` 0/1 on
//! SQLite. Integers are `BIGINT`/`INTEGER` (i64) on both; counts and ordinals are narrowed
//! here, saturating (a row out of range is corrupt anyway, and these are for display).
use sqlx::Row;
use sqlx::postgres::PgRow;
use sqlx::sqlite::SqliteRow;

use super::{
    AttemptRow, CaseDetail, CaseRow, DesignRow, ReferenceAgreement, RunningCase, StateCounts, StoreError, SweepSummary,
    WorkerInfo, WorkerRow,
};
use crate::lease::CaseState;
use crate::model::{Metrics, Outcome};

/// A row of either backend, read by column name. Panics, as `sqlx::Row::get` does, on a
/// missing column or a type mismatch: those are bugs in the query, not bad data.
pub(crate) trait QueueRow {
    /// An integer column.
    fn int(&self, col: &str) -> i64;
    /// A nullable integer column.
    fn opt_int(&self, col: &str) -> Option<i64>;
    /// A floating-point column.
    fn real(&self, col: &str) -> f64;
    /// A nullable floating-point column.
    fn opt_real(&self, col: &str) -> Option<f64>;
    /// A text column.
    fn text(&self, col: &str) -> String;
    /// A nullable text column.
    fn opt_text(&self, col: &str) -> Option<String>;
    /// A boolean column (Postgres `BOOLEAN`, SQLite `INTEGER` 0/1).
    fn flag(&self, col: &str) -> bool;
}

/// The methods whose decoding is the same on both backends.
macro_rules! common_columns {
    () => {
        fn int(&self, col: &str) -> i64 {
            self.get(col)
        }
        fn opt_int(&self, col: &str) -> Option<i64> {
            self.get(col)
        }
        fn real(&self, col: &str) -> f64 {
            self.get(col)
        }
        fn opt_real(&self, col: &str) -> Option<f64> {
            self.get(col)
        }
        fn text(&self, col: &str) -> String {
            self.get(col)
        }
        fn opt_text(&self, col: &str) -> Option<String> {
            self.get(col)
        }
    };
}

impl QueueRow for PgRow {
    common_columns!();
    fn flag(&self, col: &str) -> bool {
        self.get(col)
    }
}

impl QueueRow for SqliteRow {
    common_columns!();
    fn flag(&self, col: &str) -> bool {
        self.get::<i64, _>(col) != 0
    }
}

/// An i64 column value as u32 (saturating; negative values become `u32::MAX`).
pub(crate) fn u32_of(v: i64) -> u32 {
    u32::try_from(v).unwrap_or(u32::MAX)
}

/// An i64 count as u64 (negative values become 0).
pub(crate) fn u64_of(v: i64) -> u64 {
    u64::try_from(v).unwrap_or(0)
}

/// A case row with its result's metrics (the columns of `CASE_COLUMNS`).
pub(crate) fn case_row(row: &impl QueueRow) -> Result<CaseRow, StoreError> {
    let state = row.text("state");
    let state = CaseState::parse(&state).ok_or_else(|| StoreError::Corrupt(format!("case state {state:?}")))?;
    let metrics = match row.opt_text("outcome") {
        None => None,
        Some(o) => Some(Metrics {
            outcome: Outcome::parse(&o).ok_or_else(|| StoreError::Corrupt(format!("outcome {o:?}")))?,
            energy_ratio: row.opt_real("energy_ratio"),
            collision_time: row.opt_real("collision_time"),
            collision_time_censored: row.flag("collision_time_censored"),
            deformation_time: row.opt_real("deformation_time"),
            exit_speed: row.opt_real("exit_speed"),
            exit_angle: row.opt_real("exit_angle"),
            max_aspect_ratio: row.opt_real("max_aspect_ratio"),
        }),
    };
    let reference_outcome = match row.opt_text("reference_outcome") {
        None => None,
        Some(o) => Some(Outcome::parse(&o).ok_or_else(|| StoreError::Corrupt(format!("reference outcome {o:?}")))?),
    };
    let agrees_with_reference = match (&metrics, reference_outcome) {
        (Some(m), Some(r)) => Some(m.outcome == r),
        _ => None,
    };
    Ok(CaseRow {
        id: row.int("id"),
        sweep_id: row.int("sweep_id"),
        ordinal: u32_of(row.int("ordinal")),
        state,
        attempt: u32_of(row.int("attempt")),
        v0: row.real("v0"),
        beta: row.real("beta"),
        shear_modulus: row.opt_real("shear_modulus"),
        rigid: row.flag("rigid"),
        input_hash: row.text("input_hash"),
        reused: row.flag("reused"),
        cancel_requested: row.flag("cancel_requested"),
        worker: row.opt_text("worker"),
        error: row.opt_text("last_error"),
        available_at: row.int("available_at"),
        started_at: row.opt_int("started_at"),
        finished_at: row.opt_int("finished_at"),
        metrics,
        wall_time: row.opt_real("wall_time"),
        solver_version: row.opt_text("solver_version"),
        reference_outcome,
        reference_source: row.opt_text("reference_source"),
        agrees_with_reference,
    })
}

/// A sweep summary (the columns of `SWEEP_SUMMARY`: the sweep's own and the `n_<state>`,
/// `n_reused`, time and compute aggregates, and the reference counts `n_reference`,
/// `n_compared`, `n_agree`).
pub(crate) fn sweep_summary(row: &impl QueueRow) -> SweepSummary {
    SweepSummary {
        id: row.int("id"),
        name: row.text("name"),
        priority: i32::try_from(row.int("priority")).unwrap_or(0),
        max_attempts: u32_of(row.int("max_attempts")),
        created_at: row.int("created_at"),
        cancelled_at: row.opt_int("cancelled_at"),
        counts: StateCounts {
            queued: u64_of(row.int("n_queued")),
            running: u64_of(row.int("n_running")),
            completed: u64_of(row.int("n_completed")),
            retryable: u64_of(row.int("n_retryable")),
            discarded: u64_of(row.int("n_discarded")),
            cancelled: u64_of(row.int("n_cancelled")),
        },
        reused: u64_of(row.int("n_reused")),
        started_at: row.opt_int("started_at"),
        finished_at: row.opt_int("finished_at"),
        compute_time: row.real("compute_time"),
        mean_case_time: row.opt_real("mean_case_time"),
        reference_agreement: ReferenceAgreement {
            with_reference: u64_of(row.int("n_reference")),
            compared: u64_of(row.int("n_compared")),
            agree: u64_of(row.int("n_agree")),
        },
    }
}

/// An attempt (columns `attempt, worker, started_at, finished_at, outcome, error`).
pub(crate) fn attempt_row(row: &impl QueueRow) -> AttemptRow {
    AttemptRow {
        attempt: u32_of(row.int("attempt")),
        worker: row.text("worker"),
        started_at: row.int("started_at"),
        finished_at: row.opt_int("finished_at"),
        outcome: row.opt_text("outcome"),
        error: row.opt_text("error"),
    }
}

/// A case without its series (columns `CASE_COLUMNS`, `input`, `series_of` and
/// `has_series`) with its attempts; and the result whose series pieces hold its series.
pub(crate) fn case_head<R: QueueRow>(
    case_id: i64,
    row: &R,
    attempts: &[R],
) -> Result<(CaseDetail, Option<i64>), StoreError> {
    let input = serde_json::from_str(&row.text("input"))
        .map_err(|e| StoreError::Corrupt(format!("case {case_id}: stored input: {e}")))?;
    let series = row.opt_int("series_of").filter(|_| row.flag("has_series"));
    Ok((
        CaseDetail {
            row: case_row(row)?,
            input,
            time_series: None,
            attempts: attempts.iter().map(attempt_row).collect(),
        },
        series,
    ))
}

/// A registered worker, without its running cases (columns `id, host, pid, slots, job,
/// version, started_at, last_seen, stopped_at`).
pub(crate) fn worker_row(row: &impl QueueRow) -> WorkerRow {
    WorkerRow {
        info: WorkerInfo {
            id: row.text("id"),
            host: row.text("host"),
            pid: u32_of(row.int("pid")),
            slots: u32_of(row.int("slots")),
            job: row.opt_text("job"),
            version: row.text("version"),
        },
        started_at: row.int("started_at"),
        last_seen: row.int("last_seen"),
        stopped_at: row.opt_int("stopped_at"),
        running: Vec::new(),
    }
}

/// A running case as its worker holds it (columns `id, sweep_id, worker, attempt,
/// lease_expires_at` of the case and `started_at` of its open attempt).
pub(crate) fn running_case(row: &impl QueueRow) -> RunningCase {
    RunningCase {
        case_id: row.int("id"),
        sweep_id: row.int("sweep_id"),
        slot: row.opt_text("worker").unwrap_or_default(),
        attempt: u32_of(row.int("attempt")),
        since: row.int("started_at"),
        lease_expires_at: row.opt_int("lease_expires_at").unwrap_or(0),
    }
}

/// The worker listing's two queries, the same on both backends but for the placeholder
/// (`$1` or `?`, passed in).
pub(crate) fn workers_query(placeholder: &str) -> String {
    format!(
        "SELECT id, host, pid, slots, job, version, started_at, last_seen, stopped_at FROM workers
         WHERE last_seen >= {placeholder} ORDER BY started_at DESC, id"
    )
}

/// The running cases with the start of their open attempt.
pub(crate) const RUNNING_CASES: &str = "SELECT c.id, c.sweep_id, c.worker, c.attempt, c.lease_expires_at, a.started_at
     FROM cases c JOIN attempts a ON a.case_id = c.id AND a.lease_token = c.lease_token
     WHERE c.state = 'running'";

/// The columns of a design row: the case's `id` and `input`, and the throw's `skip_count`,
/// `throw_range`, `energy_left`, `duration` and `end_reason` (NULL for one impact).
pub(crate) const DESIGN_ROWS: &str = "SELECT c.id, c.input, t.skip_count, t.throw_range, t.energy_left, t.duration,
       t.end_reason
     FROM cases c LEFT JOIN throw_results t ON t.result_id = c.result_id";

/// A design row (the columns of [`DESIGN_ROWS`]).
pub(crate) fn design_row(row: &impl QueueRow) -> DesignRow {
    let throw = row.opt_int("skip_count").map(|n| crate::design::ThrowMetrics {
        skip_count: u32_of(n),
        range: row.opt_real("throw_range").unwrap_or(f64::NAN),
        energy_left: row.opt_real("energy_left").unwrap_or(f64::NAN),
        duration: row.opt_real("duration").unwrap_or(f64::NAN),
        end: row.opt_text("end_reason").unwrap_or_default(),
    });
    DesignRow {
        case_id: row.int("id"),
        input: row.text("input"),
        throw,
    }
}
