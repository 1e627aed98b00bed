//! `/api/sweeps/{id}/phase-map`: a metric over V0 x beta at one stiffness, JSON, SVG or CSV.
use std::collections::HashMap;

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};

use super::{ApiError, AppState, path_id, query};
use crate::model::FieldError;
use crate::phase_map::{self, Metric, PhaseMap, Stiffness};
use crate::store::Store;

/// The formats of a phase map.
#[derive(Debug, Clone, Copy, utoipa::ToSchema)]
#[schema(rename_all = "lowercase")]
pub enum MapFormat {
    /// JSON (the default).
    Json,
    /// An SVG picture.
    Svg,
    /// CSV, one row per case drawn.
    Csv,
}

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/api/sweeps/{id}/phase-map", get(phase_map_any::<S>))
        .route("/api/sweeps/{id}/phase-map.svg", get(phase_map_svg::<S>))
}

async fn build<S: Store>(st: &AppState<S>, id: i64, q: &HashMap<String, String>) -> Result<PhaseMap, ApiError> {
    let metric = Metric::parse(q.get("metric").map_or("outcome", String::as_str)).map_err(ApiError::bad_request)?;
    let stiffness = Stiffness::parse(q.get("shear_modulus").map(String::as_str)).map_err(ApiError::bad_request)?;
    let sweep = st.store.sweep(id).await?;
    let cases = st.cache.cases(&st.store, id, super::read_cache::Use::Metrics).await?;
    // The one way a well-formed request fails here: the sweep has no cases at that stiffness.
    phase_map::build(id, &sweep.name, &cases, metric, stiffness)
        .map_err(|e| ApiError::new(StatusCode::NOT_FOUND, Some(&e.field), e.to_string()))
}

fn svg(map: &PhaseMap) -> Response {
    (
        StatusCode::OK,
        [(header::CONTENT_TYPE, "image/svg+xml")],
        phase_map::to_svg(map),
    )
        .into_response()
}

/// The phase map of a metric: `metric` = outcome (default), energy_ratio, collision_time or
/// deformation_time; `shear_modulus` = a modulus in Pa or `rigid` (needed when the sweep
/// has several); `format` = json (default), svg or csv. Each cell marks a censored value
/// (a collision time that is a lower bound) and the agreement with a reference outcome.
#[utoipa::path(
    get, path = "/api/sweeps/{id}/phase-map", tag = "phase maps",
    params(
        ("id" = i64, Path, description = "Sweep id"),
        ("metric" = Option<Metric>, Query, description = "outcome | energy_ratio | collision_time | deformation_time"),
        ("shear_modulus" = Option<String>, Query, description = "stiffness: a modulus in Pa, or `rigid` (default: the sweep's lowest modulus; 404 if the sweep has no cases at it)"),
        ("format" = Option<MapFormat>, Query, description = "json (default), svg or csv"),
    ),
    responses(
        (status = 200, description = "The grid as JSON, the picture with format=svg, a table with format=csv", content(
            (PhaseMap = "application/json"),
            (String = "image/svg+xml"),
            (String = "text/csv")
        )),
        (status = 400, body = super::error::ErrorBody), (status = 404, body = super::error::ErrorBody)
    )
)]
pub async fn phase_map_any<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let q = query(q, &["metric", "shear_modulus", "format"])?;
    let id = path_id(id)?;
    let map = build(&st, id, &q).await?;
    match q.get("format").map(String::as_str) {
        None | Some("json") => Ok(Json(map).into_response()),
        Some("svg") => Ok(svg(&map)),
        Some("csv") => Ok((
            StatusCode::OK,
            [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
            phase_map::to_csv(&map),
        )
            .into_response()),
        Some(other) => Err(ApiError::bad_request(FieldError::new(
            "format",
            format!("{other:?}: expected json, svg or csv"),
        ))),
    }
}

/// The phase map as an SVG picture (same parameters as `/phase-map`, without `format`).
#[utoipa::path(
    get, path = "/api/sweeps/{id}/phase-map.svg", tag = "phase maps",
    params(
        ("id" = i64, Path, description = "Sweep id"),
        ("metric" = Option<Metric>, Query, description = "outcome | energy_ratio | collision_time | deformation_time"),
        ("shear_modulus" = Option<String>, Query, description = "stiffness: a modulus in Pa, or `rigid` (default: the sweep's lowest modulus; 404 if the sweep has no cases at it)"),
    ),
    responses((status = 200, content_type = "image/svg+xml", body = String), (status = 400, body = super::error::ErrorBody))
)]
pub async fn phase_map_svg<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let q = query(q, &["metric", "shear_modulus"])?;
    let id = path_id(id)?;
    Ok(svg(&build(&st, id, &q).await?))
}
