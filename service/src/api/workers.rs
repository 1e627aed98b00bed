//! `GET /api/workers`: the worker processes pulling from this queue, on any host: who they
//! are (host, pid, batch job), since when, their last heartbeat, whether they are alive, and
//! the cases their slots run.
use std::collections::HashMap;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use utoipa::ToSchema;

use super::{ApiError, AppState, query};
use crate::model::FieldError;
use crate::store::{Store, WorkerRow};

/// Workers listed unless `?within=` says otherwise: those seen in the last hour, s.
pub const DEFAULT_WITHIN: f64 = 3600.0;

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new().route("/api/workers", get(list_workers::<S>))
}

/// Whether a worker is running.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum WorkerStatus {
    /// Heartbeat within the last lease.
    Alive,
    /// Exited cleanly.
    Stopped,
    /// No heartbeat for longer than a lease and no clean exit: presumed dead (its cases
    /// are rescued when their leases expire).
    Lost,
}

/// A worker with its status.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct WorkerView {
    /// The stored row.
    #[serde(flatten)]
    pub worker: WorkerRow,
    /// Alive, stopped or lost.
    pub status: WorkerStatus,
    /// Time since its last heartbeat, s.
    pub seen_ago: f64,
}

impl WorkerView {
    /// The status of `worker` at `now` (ms), with leases of `lease_ms`.
    pub fn new(worker: WorkerRow, now: i64, lease_ms: i64) -> WorkerView {
        let status = if worker.stopped_at.is_some() {
            WorkerStatus::Stopped
        } else if now - worker.last_seen <= lease_ms {
            WorkerStatus::Alive
        } else {
            WorkerStatus::Lost
        };
        WorkerView {
            seen_ago: (now - worker.last_seen).max(0) as f64 / 1e3,
            worker,
            status,
        }
    }
}

/// Lists the workers seen in the last `within` seconds (default 3600).
#[utoipa::path(
    get, path = "/api/workers", tag = "workers",
    params(("within" = Option<f64>, Query, minimum = 0, description = "Only workers seen in the last this many seconds (default 3600)")),
    responses((status = 200, body = [WorkerView]), (status = 400, body = super::error::ErrorBody))
)]
pub async fn list_workers<S: Store>(
    State(st): State<AppState<S>>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Json<Vec<WorkerView>>, ApiError> {
    let q = query(q, &["within"])?;
    let within = match q.get("within") {
        None => DEFAULT_WITHIN,
        Some(raw) => match raw.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => v,
            _ => {
                return Err(ApiError::bad_request(FieldError::new(
                    "within",
                    format!("{raw:?} is not a non-negative number of seconds"),
                )));
            }
        },
    };
    Ok(Json(workers_now(&st.store, within).await?))
}

/// The workers seen in the last `within` s, with their status now.
pub async fn workers_now<S: Store>(store: &S, within: f64) -> Result<Vec<WorkerView>, crate::store::StoreError> {
    let now = store.now_ms();
    let lease = store.policy().lease_ms();
    let since = now.saturating_sub((within * 1e3).min(i64::MAX as f64 / 2.0) as i64);
    Ok(store
        .list_workers(since)
        .await?
        .into_iter()
        .map(|w| WorkerView::new(w, now, lease))
        .collect())
}
