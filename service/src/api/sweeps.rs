//! `/api/sweeps`: submit, list, inspect, cancel and retry sweeps.
use std::collections::HashMap;

use axum::body::{Body, to_bytes};
use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::IntoResponse;
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Serialize;
use utoipa::ToSchema;

use super::{ApiError, AppState, path_id, query};
use crate::lease::now_ms;
use crate::model::FieldError;
use crate::store::{CancelSummary, Store, SweepCreated, SweepSummary};
use crate::sweep::{self, SweepSpec};

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/api/sweeps", post(create_sweep::<S>).get(list_sweeps::<S>))
        .route("/api/sweeps/{id}", get(get_sweep::<S>))
        .route("/api/sweeps/{id}/cancel", post(cancel_sweep::<S>))
        .route("/api/sweeps/{id}/retry", post(retry_sweep::<S>))
}

/// A sweep as the API shows it: the store's summary plus derived progress.
#[derive(Debug, Serialize, ToSchema)]
pub struct SweepView {
    /// Counts, times.
    #[serde(flatten)]
    pub summary: SweepSummary,
    /// Total cases.
    pub total: u64,
    /// Fraction of cases in a terminal state, 0..=1.
    pub progress: f64,
    /// `queued` (nothing started), `running`, `finished` or `cancelled`.
    pub status: String,
    /// Wall-clock time from the first start to the last end (or to now), s.
    pub elapsed: Option<f64>,
}

impl SweepView {
    /// Derives progress and status.
    pub fn new(summary: SweepSummary) -> SweepView {
        let c = summary.counts;
        let total = c.total();
        let progress = if total == 0 {
            1.0
        } else {
            c.finished() as f64 / total as f64
        };
        let status = if c.finished() == total {
            if summary.cancelled_at.is_some() && c.cancelled > 0 {
                "cancelled"
            } else {
                "finished"
            }
        } else if c.running > 0 || c.finished() > 0 || summary.started_at.is_some() {
            "running"
        } else {
            "queued"
        };
        let elapsed = summary
            .started_at
            .map(|s| (summary.finished_at.unwrap_or_else(now_ms) - s) as f64 / 1e3);
        SweepView {
            summary,
            total,
            progress,
            status: status.to_owned(),
            elapsed,
        }
    }
}

/// The answer to a submission.
#[derive(Debug, Serialize, ToSchema)]
pub struct Submitted {
    /// Id, case count, reused count.
    #[serde(flatten)]
    pub created: SweepCreated,
    /// The sweep's name.
    pub name: String,
    /// Where to follow it.
    pub url: String,
}

/// Reads the body within the limit; 413 past it.
async fn read_body(headers: &HeaderMap, body: Body, limit: usize) -> Result<String, ApiError> {
    let too_big = || {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            Some("body"),
            format!("body: larger than the limit of {limit} bytes"),
        )
    };
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<usize>().ok());
    if declared.is_some_and(|n| n > limit) {
        return Err(too_big());
    }
    let bytes = to_bytes(body, limit).await.map_err(|_| too_big())?;
    String::from_utf8(bytes.to_vec())
        .map_err(|e| ApiError::bad_request(FieldError::new("body", format!("not UTF-8 text: {e}"))))
}

/// Longest accepted `Idempotency-Key`, characters.
pub const MAX_IDEMPOTENCY_KEY: usize = 200;

/// The `Idempotency-Key` header: 1 to 200 printable ASCII characters, or absent.
fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let bad = |why: &str| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            Some("idempotency-key"),
            format!("idempotency-key: {why}"),
        )
    };
    let s = v.to_str().map_err(|_| bad("must be printable ASCII"))?.trim();
    if s.is_empty() || s.len() > MAX_IDEMPOTENCY_KEY || !s.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(bad("must be 1 to 200 printable ASCII characters without spaces"));
    }
    Ok(Some(s.to_owned()))
}

/// Submit a sweep.
///
/// The body is a sweep definition (the schema of `sweeps/*.toml`) as JSON, or as TOML with
/// `Content-Type: application/toml`. Cases whose input hash matches a completed case are
/// completed at once by reuse. With an `Idempotency-Key` header, a retry with the same key
/// and definition answers 200 with the sweep the first one created, and creates nothing.
#[utoipa::path(
    post, path = "/api/sweeps", tag = "sweeps",
    request_body(content = SweepSpec, description = "A sweep definition (JSON, or TOML with Content-Type application/toml)"),
    responses(
        (status = 201, description = "Accepted", body = Submitted),
        (status = 200, description = "Already accepted under the same Idempotency-Key; nothing created", body = Submitted),
        (status = 400, description = "Malformed body (the field is named)", body = super::error::ErrorBody),
        (status = 413, description = "Body over the size limit", body = super::error::ErrorBody),
        (status = 415, description = "Unsupported content type", body = super::error::ErrorBody),
        (status = 422, description = "Invalid or out-of-range values, including values the schema admits that the model's checks across fields or the admission limits (cost estimate, cases per sweep) refuse (the field is named)", body = super::error::ErrorBody),
    )
)]
pub async fn create_sweep<S: Store>(
    State(st): State<AppState<S>>,
    headers: HeaderMap,
    body: Body,
) -> Result<impl IntoResponse, ApiError> {
    let ctype = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("application/json")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    let toml = match ctype.as_str() {
        "application/json" | "text/json" | "" => false,
        "application/toml" | "text/toml" | "text/x-toml" => true,
        other => {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                Some("content-type"),
                format!("content-type: {other:?} is not accepted; send application/json or application/toml"),
            ));
        }
    };
    let text = read_body(&headers, body, st.body_limit).await?;
    let value = if toml {
        crate::json_input::parse_toml(&text)
    } else {
        crate::json_input::parse_json(&text)
    }
    .map_err(|e| {
        // A well-formed number out of range is a bad value like any other (422); broken
        // syntax and duplicate keys are a malformed body (400).
        if crate::json_input::is_non_finite(&e) {
            ApiError::invalid(e)
        } else {
            ApiError::bad_request(e)
        }
    })?;
    let mut validated = sweep::validate(&value, &st.models, &st.limits).map_err(ApiError::invalid)?;
    validated.idempotency_key = idempotency_key(&headers)?;
    let created = st.store.create_sweep(&validated, st.store.now_ms()).await?;
    if created.replayed {
        let url = format!("/api/sweeps/{}", created.id);
        tracing::info!(sweep_id = created.id, "submission replayed (same Idempotency-Key)");
        return Ok((
            StatusCode::OK,
            [(header::LOCATION, url.clone())],
            Json(Submitted {
                created,
                name: validated.spec.name,
                url,
            }),
        ));
    }
    tracing::info!(
        sweep_id = created.id,
        cases = created.cases,
        reused = created.reused,
        "sweep {:?} submitted",
        validated.spec.name
    );
    st.wake_workers();
    let url = format!("/api/sweeps/{}", created.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, url.clone())],
        Json(Submitted {
            created,
            name: validated.spec.name,
            url,
        }),
    ))
}

/// Every sweep, newest first, with progress.
#[utoipa::path(get, path = "/api/sweeps", tag = "sweeps", responses((status = 200, body = [SweepView])))]
pub async fn list_sweeps<S: Store>(State(st): State<AppState<S>>) -> Result<Json<Vec<SweepView>>, ApiError> {
    Ok(Json(
        st.store.list_sweeps().await?.into_iter().map(SweepView::new).collect(),
    ))
}

/// One sweep: counts by state, progress, timings.
#[utoipa::path(
    get, path = "/api/sweeps/{id}", tag = "sweeps",
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, body = SweepView), (status = 404, body = super::error::ErrorBody))
)]
pub async fn get_sweep<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Json<SweepView>, ApiError> {
    query(q, &[])?;
    let id = path_id(id)?;
    Ok(Json(SweepView::new(st.store.sweep(id).await?)))
}

/// Cancel a sweep: queued cases become cancelled, running ones are asked to stop.
#[utoipa::path(
    post, path = "/api/sweeps/{id}/cancel", tag = "sweeps",
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, body = CancelSummary), (status = 404, body = super::error::ErrorBody))
)]
pub async fn cancel_sweep<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<CancelSummary>, ApiError> {
    let id = path_id(id)?;
    let s = st.store.cancel_sweep(id, st.store.now_ms()).await?;
    tracing::info!(
        sweep_id = id,
        cancelled = s.cancelled,
        stopping = s.stopping,
        "sweep cancelled"
    );
    Ok(Json(s))
}

/// The answer to a retry.
#[derive(Debug, Serialize, ToSchema)]
pub struct Retried {
    /// Cases queued again.
    pub requeued: u64,
}

/// Queue a sweep's discarded and cancelled cases again, with fresh attempts.
#[utoipa::path(
    post, path = "/api/sweeps/{id}/retry", tag = "sweeps",
    params(("id" = i64, Path, description = "Sweep id")),
    responses((status = 200, body = Retried), (status = 404, body = super::error::ErrorBody))
)]
pub async fn retry_sweep<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
) -> Result<Json<Retried>, ApiError> {
    let id = path_id(id)?;
    let requeued = st.store.retry_sweep(id, st.store.now_ms()).await?;
    tracing::info!(sweep_id = id, requeued, "sweep retried");
    st.wake_workers();
    Ok(Json(Retried { requeued }))
}
