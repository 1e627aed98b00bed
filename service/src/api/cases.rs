//! `/api/sweeps/{id}/cases` and `/api/cases/{id}`.
use std::collections::HashMap;

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};

use super::{ApiError, AppState, path_id, query};
use crate::model::FieldError;
use crate::store::{CaseDetail, CaseRow, SERIES_BATCH, Store};

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/api/sweeps/{id}/cases", get(list_cases::<S>))
        .route("/api/cases/{id}", get(get_case::<S>))
}

/// The CSV columns of `?format=csv`, SI units (times in s).
pub const CSV_HEADER: [&str; 22] = [
    "case_id",
    "ordinal",
    "state",
    "v0",
    "beta",
    "shear_modulus",
    "rigid",
    "attempt",
    "reused",
    "outcome",
    "energy_ratio",
    "collision_time",
    "collision_time_censored",
    "deformation_time",
    "exit_speed",
    "exit_angle",
    "max_aspect_ratio",
    "wall_time",
    "error",
    "reference_outcome",
    "reference_source",
    "agrees_with_reference",
];

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// The cases as CSV text.
pub fn to_csv(cases: &[CaseRow]) -> String {
    let mut out = csv_rows(&[], true);
    for chunk in cases.chunks(CSV_CHUNK) {
        out.push_str(&csv_rows(chunk, false));
    }
    out
}

/// Rows per chunk of a streamed CSV answer.
pub const CSV_CHUNK: usize = 256;

/// CSV text of `cases`, with the header line first when `header`.
fn csv_rows(cases: &[CaseRow], header: bool) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    if header {
        let _ = w.write_record(CSV_HEADER);
    }
    for c in cases {
        let m = c.metrics.as_ref();
        let _ = w.write_record([
            c.id.to_string(),
            c.ordinal.to_string(),
            c.state.as_str().to_owned(),
            format!("{}", c.v0),
            format!("{}", c.beta),
            opt(c.shear_modulus),
            c.rigid.to_string(),
            c.attempt.to_string(),
            c.reused.to_string(),
            m.map(|m| m.outcome.name().to_owned()).unwrap_or_default(),
            opt(m.and_then(|m| m.energy_ratio)),
            opt(m.and_then(|m| m.collision_time)),
            m.map(|m| m.collision_time_censored.to_string()).unwrap_or_default(),
            opt(m.and_then(|m| m.deformation_time)),
            opt(m.and_then(|m| m.exit_speed)),
            opt(m.and_then(|m| m.exit_angle)),
            opt(m.and_then(|m| m.max_aspect_ratio)),
            opt(c.wall_time),
            c.error.clone().unwrap_or_default(),
            c.reference_outcome.map(|o| o.name().to_owned()).unwrap_or_default(),
            c.reference_source.clone().unwrap_or_default(),
            c.agrees_with_reference.map(|a| a.to_string()).unwrap_or_default(),
        ]);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// The formats of a case list.
#[derive(Debug, Clone, Copy, utoipa::ToSchema)]
#[schema(rename_all = "lowercase")]
pub enum CasesFormat {
    /// JSON (the default).
    Json,
    /// CSV, one row per case.
    Csv,
}

/// Largest page of `?limit=`.
pub const MAX_PAGE: usize = 10_000;

/// A sweep's cases with their metrics, as JSON or (`?format=csv`) CSV; `?after=ID` starts
/// after the case with that id and `?limit=N` (1..=10000) bounds the page (cases in id
/// order, which is the sweep's order).
#[utoipa::path(
    get, path = "/api/sweeps/{id}/cases", tag = "cases",
    params(
        ("id" = i64, Path, description = "Sweep id"),
        ("format" = Option<CasesFormat>, Query, description = "json (default) or csv"),
        ("after" = Option<i64>, Query, description = "Only cases with a larger id"),
        ("limit" = Option<usize>, Query, minimum = 1, maximum = 10000, description = "At most this many cases"),
    ),
    responses(
        (status = 200, description = "The cases: JSON, or CSV with ?format=csv", content(
            (Vec<CaseRow> = "application/json"),
            (String = "text/csv")
        )),
        (status = 400, body = super::error::ErrorBody), (status = 404, body = super::error::ErrorBody)
    )
)]
pub async fn list_cases<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let q = query(q, &["format", "after", "limit"])?;
    let id = path_id(id)?;
    let after = match q.get("after") {
        None => None,
        Some(a) => Some(a.parse::<i64>().map_err(|_| {
            ApiError::bad_request(FieldError::new("after", format!("{a:?} is not an integer case id")))
        })?),
    };
    let limit = match q.get("limit") {
        None => None,
        Some(l) => match l.parse::<usize>() {
            Ok(n) if (1..=MAX_PAGE).contains(&n) => Some(n),
            _ => {
                return Err(ApiError::bad_request(FieldError::new(
                    "limit",
                    format!("{l:?}: expected an integer 1..={MAX_PAGE}"),
                )));
            }
        },
    };
    let csv = match q.get("format").map(String::as_str) {
        None | Some("json") => false,
        Some("csv") => true,
        Some(other) => {
            return Err(ApiError::bad_request(FieldError::new(
                "format",
                format!("{other:?}: expected json or csv"),
            )));
        }
    };
    let all = st.cache.cases(&st.store, id, super::read_cache::Use::Rows).await?;
    let start = after.map_or(0, |a| all.partition_point(|c| c.id <= a));
    let end = limit.map_or(all.len(), |n| (start + n).min(all.len()));
    if csv {
        // Streamed in chunks of rows: the text of a large sweep is never held whole.
        let chunks = (start..end)
            .step_by(CSV_CHUNK)
            .map(move |i| (i, (i + CSV_CHUNK).min(end)));
        let header = std::iter::once(Ok::<_, std::convert::Infallible>(csv_rows(&[], true)));
        let body = header.chain(chunks.map(move |(a, b)| Ok(csv_rows(&all[a..b], false))));
        Ok((
            StatusCode::OK,
            [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
            axum::body::Body::from_stream(futures_util::stream::iter(body)),
        )
            .into_response())
    } else {
        Ok(Json(&all[start..end]).into_response())
    }
}

/// One case: resolved inputs, metrics, time series, attempts.
///
/// The series is streamed from its stored pieces as they are read, a batch at a time: a
/// long series is never held whole (nor parsed) by the server.
#[utoipa::path(
    get, path = "/api/cases/{id}", tag = "cases",
    params(("id" = i64, Path, description = "Case id")),
    responses((status = 200, body = CaseDetail), (status = 404, body = super::error::ErrorBody))
)]
pub async fn get_case<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    query(q, &[])?;
    let id = path_id(id)?;
    let (detail, series) = st.store.case_head(id).await?;
    let mut head = serde_json::to_value(&detail).map_err(|e| ApiError::internal(e.to_string()))?;
    if let Some(m) = head.as_object_mut() {
        m.remove("time_series");
    }
    // `{...head fields..., "time_series": <series or null>}`
    let mut text = head.to_string();
    text.pop();
    text.push_str(if text.ends_with('{') {
        "\"time_series\":"
    } else {
        ",\"time_series\":"
    });
    let opening = futures_util::stream::iter([Ok::<_, std::io::Error>(text)]);
    let store = st.store.clone();
    let pieces = futures_util::stream::unfold(Some(0i64), move |from| {
        let store = store.clone();
        async move {
            let from = from?;
            let Some(result_id) = series else {
                return Some((Ok("null}".to_owned()), None));
            };
            match store.series_chunks(result_id, from, SERIES_BATCH).await {
                Ok(batch) => {
                    let done = (batch.len() as i64) < SERIES_BATCH;
                    let mut out = batch.concat();
                    if done {
                        out.push('}');
                    }
                    Some((Ok(out), (!done).then_some(from + SERIES_BATCH)))
                }
                Err(e) => {
                    tracing::error!(case_id = id, "reading the series: {e}");
                    Some((Err(std::io::Error::other(e.to_string())), None))
                }
            }
        }
    });
    Ok((
        StatusCode::OK,
        [(header::CONTENT_TYPE, "application/json")],
        axum::body::Body::from_stream(futures_util::StreamExt::chain(opening, pieces)),
    )
        .into_response())
}
