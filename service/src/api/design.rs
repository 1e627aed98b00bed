//! `/api/sweeps/{id}/ranking` and `/api/sweeps/{id}/design-map`: a sweep's completed cases
//! ranked as designs by a metric, and the best value of a metric over any two axes
//! ([`crate::design`]).
use std::collections::HashMap;
use std::fmt::Write as _;

use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};

use super::pages::escape;
use super::{ApiError, AppState, path_id, query};
use crate::design::{self, DesignMap, DesignPoint, Order, Ranking};
use crate::model::FieldError;
use crate::store::Store;

/// Rows a ranking returns unless `limit` says otherwise.
pub const DEFAULT_LIMIT: usize = 50;
/// Most rows a ranking returns.
pub const MAX_LIMIT: usize = 100_000;

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/api/sweeps/{id}/ranking", get(ranking::<S>))
        .route("/api/sweeps/{id}/design-map", get(design_map::<S>))
}

/// The sweep's name and its completed cases as designs; with `throws_only`, none unless
/// some case is a throw (the inputs are then not parsed).
async fn load<S: Store>(st: &AppState<S>, id: i64, throws_only: bool) -> Result<(String, Vec<DesignPoint>), ApiError> {
    let sweep = st.store.sweep(id).await?;
    let rows = st.store.design_rows(id).await?;
    if throws_only && !rows.iter().any(|r| r.throw.is_some()) {
        return Ok((sweep.name, Vec::new()));
    }
    let cases = st.cache.cases(&st.store, id, super::read_cache::Use::Metrics).await?;
    let points = design::points(&cases, &rows).map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            None,
            format!("stored data is inconsistent: {e}"),
        )
    })?;
    Ok((sweep.name, points))
}

/// A metric the request names that the sweep cannot rank by: 400 for an unknown name, 404
/// when no completed case has it.
fn metric_error(e: FieldError) -> ApiError {
    if e.message.starts_with("unknown") {
        ApiError::bad_request(e)
    } else {
        ApiError::new(StatusCode::NOT_FOUND, Some(&e.field), e.to_string())
    }
}

fn limit(q: &HashMap<String, String>) -> Result<usize, ApiError> {
    match q.get("limit") {
        None => Ok(DEFAULT_LIMIT),
        Some(s) => match s.parse::<usize>() {
            Ok(n) if (1..=MAX_LIMIT).contains(&n) => Ok(n),
            _ => Err(ApiError::bad_request(FieldError::new(
                "limit",
                format!("{s:?}: expected an integer from 1 to {MAX_LIMIT}"),
            ))),
        },
    }
}

/// Whether `format` asks for `other` rather than json (the default); a 400 naming `format`
/// for anything else.
fn other_format(q: &HashMap<String, String>, other: &str) -> Result<bool, ApiError> {
    match q.get("format").map(String::as_str) {
        None | Some("json") => Ok(false),
        Some(f) if f == other => Ok(true),
        Some(f) => Err(ApiError::bad_request(FieldError::new(
            "format",
            format!("{f:?}: expected json or {other}"),
        ))),
    }
}

/// The ranking as CSV: rank, case, ball, every axis, the throw's metrics, the value.
fn ranking_csv(r: &Ranking) -> String {
    let mut out = String::from("rank,case_id,geometry,");
    out.push_str(&ricochet_solver::throw::study::AXES.join(","));
    out.push_str(",outcome,skip_count,range_m,energy_left,duration_s,end,");
    out.push_str(&r.metric);
    out.push('\n');
    for row in &r.rows {
        let _ = write!(out, "{},{},{},", row.rank, row.case_id, row.geometry);
        for a in ricochet_solver::throw::study::AXES {
            let _ = write!(out, "{},", row.design.get(a).map_or(String::new(), |v| v.to_string()));
        }
        let _ = write!(out, "{},", row.outcome.map_or("", |o| o.name()));
        match &row.throw {
            Some(t) => {
                let _ = write!(
                    out,
                    "{},{},{},{},{},",
                    t.skip_count, t.range, t.energy_left, t.duration, t.end
                );
            }
            None => out.push_str(",,,,,"),
        }
        let _ = writeln!(out, "{}", row.value);
    }
    out
}

/// The sweep's completed cases ranked as designs: `metric` = skip_count (default), range,
/// energy_left or duration (a throw's), or energy_ratio, collision_time, deformation_time,
/// exit_speed, exit_angle or max_aspect_ratio (the first impact's); `order` = desc (default)
/// or asc; `limit` rows (default 50); `format` = json (default) or csv. Ties in skip_count go
/// to the longer range, ties in range to the more skips, then to the sweep's order.
#[utoipa::path(
    get, path = "/api/sweeps/{id}/ranking", tag = "design studies",
    params(
        ("id" = i64, Path, description = "Sweep id"),
        ("metric" = Option<String>, Query, description = "skip_count (default) | range | energy_left | duration | energy_ratio | collision_time | deformation_time | exit_speed | exit_angle | max_aspect_ratio"),
        ("order" = Option<Order>, Query, description = "desc (largest first, the default) or asc"),
        ("limit" = Option<usize>, Query, description = "rows returned, 1..=100000 (default 50); `ranked` counts them all"),
        ("format" = Option<String>, Query, description = "json (default) or csv"),
    ),
    responses(
        (status = 200, description = "The ranked designs as JSON, or a table with format=csv", content(
            (Ranking = "application/json"),
            (String = "text/csv")
        )),
        (status = 400, description = "An unknown metric, order, limit or format (the parameter is named)", body = super::error::ErrorBody),
        (status = 404, description = "No such sweep, or no completed case of it has the metric (a throw's metric on a sweep without throws)", body = super::error::ErrorBody),
    )
)]
pub async fn ranking<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let q = query(q, &["metric", "order", "limit", "format"])?;
    let id = path_id(id)?;
    let metric = q.get("metric").map_or("skip_count", String::as_str);
    design::check_metric(metric).map_err(ApiError::bad_request)?;
    let order = Order::parse(q.get("order").map(String::as_str)).map_err(ApiError::bad_request)?;
    let n = limit(&q)?;
    let csv = other_format(&q, "csv")?;
    let (name, points) = load(&st, id, false).await?;
    let r = design::rank(id, &name, &points, metric, order, n).map_err(metric_error)?;
    if csv {
        return Ok((
            StatusCode::OK,
            [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
            ranking_csv(&r),
        )
            .into_response());
    }
    Ok(Json(r).into_response())
}

/// The best value of a metric over two axes, each cell the best over every other axis: `x`
/// and `y` = v0, beta, spin, shear_modulus, wall_thickness, core_radius, core_shear_modulus
/// or core_density (default v0 and beta); `metric` as for the ranking (default skip_count);
/// `format` = json (default) or svg.
#[utoipa::path(
    get, path = "/api/sweeps/{id}/design-map", tag = "design studies",
    params(
        ("id" = i64, Path, description = "Sweep id"),
        ("x" = Option<String>, Query, description = "the axis across (default v0)"),
        ("y" = Option<String>, Query, description = "the axis down (default beta)"),
        ("metric" = Option<String>, Query, description = "as for /ranking (default skip_count)"),
        ("format" = Option<String>, Query, description = "json (default) or svg"),
    ),
    responses(
        (status = 200, description = "The map as JSON, or the picture with format=svg", content(
            (DesignMap = "application/json"),
            (String = "image/svg+xml")
        )),
        (status = 400, description = "An unknown axis, metric or format (the parameter is named)", body = super::error::ErrorBody),
        (status = 422, description = "x and y name the same axis", body = super::error::ErrorBody),
        (status = 404, description = "No such sweep, or no completed case of it has the metric", body = super::error::ErrorBody),
    )
)]
pub async fn design_map<S: Store>(
    State(st): State<AppState<S>>,
    id: Result<Path<String>, PathRejection>,
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let q = query(q, &["x", "y", "metric", "format"])?;
    let id = path_id(id)?;
    let metric = q.get("metric").map_or("skip_count", String::as_str);
    let (x, y) = (
        q.get("x").map_or("v0", String::as_str),
        q.get("y").map_or("beta", String::as_str),
    );
    design::check_metric(metric).map_err(ApiError::bad_request)?;
    design::axis_index(x, "x").map_err(ApiError::bad_request)?;
    design::axis_index(y, "y").map_err(ApiError::bad_request)?;
    let svg = other_format(&q, "svg")?;
    let (name, points) = load(&st, id, false).await?;
    let map: DesignMap = design::design_map(id, &name, &points, metric, x, y).map_err(|e| {
        if e.field == "metric" {
            metric_error(e)
        } else {
            // Two known axes that are the same one: well-formed, but no map.
            ApiError::invalid(e)
        }
    })?;
    if svg {
        return Ok((
            StatusCode::OK,
            [(header::CONTENT_TYPE, "image/svg+xml")],
            design::design_map_svg(&map),
        )
            .into_response());
    }
    Ok(Json(map).into_response())
}

/// Rows of the ranking on a sweep's page.
pub const PAGE_ROWS: usize = 20;

/// The design section of a sweep's page: the ranked table by skip count and the design maps,
/// for a sweep with throws (empty otherwise).
pub(crate) async fn page_section<S: Store>(st: &AppState<S>, id: i64) -> Result<String, ApiError> {
    let (name, points) = load(st, id, true).await?;
    if !points.iter().any(|p| p.throw.is_some()) {
        return Ok(String::new());
    }
    let r = design::rank(id, &name, &points, "skip_count", Order::Desc, PAGE_ROWS)
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, None, e.to_string()))?;
    let mut b = String::from("<h2>Design ranking</h2>");
    if let Some(best) = &r.best {
        let case = r.rows.first().map_or(0, |row| row.case_id);
        let _ = write!(
            b,
            "<p id=\"best-design\" data-case=\"{case}\"><strong>{}</strong></p>",
            escape(best)
        );
    }
    let _ = write!(
        b,
        "<p>{} of {} completed cases ranked by skip count (ties: the longer range). \
         <a href=\"/api/sweeps/{id}/ranking?limit={MAX_LIMIT}&amp;format=csv\">CSV</a> · \
         <a href=\"/api/sweeps/{id}/ranking\">JSON</a></p><table id=\"ranking\"><tr><th>rank</th><th>case</th><th class=\"l\">ball</th>",
        r.rows.len(),
        r.ranked
    );
    for a in &r.varying {
        let _ = write!(b, "<th>{}</th>", escape(a));
    }
    b.push_str("<th>skips</th><th>range (m)</th><th>energy left</th><th class=\"l\">end</th></tr>");
    for row in &r.rows {
        let _ = write!(
            b,
            "<tr class=\"design\" data-rank=\"{}\" data-case=\"{}\"><td>{}</td><td><a href=\"/api/cases/{}\">{}</a></td><td class=\"l\">{}</td>",
            row.rank, row.case_id, row.rank, row.case_id, row.case_id, row.geometry
        );
        for a in &r.varying {
            let _ = write!(
                b,
                "<td>{}</td>",
                row.design.get(a).map_or("–".to_owned(), |v| v.to_string())
            );
        }
        match &row.throw {
            Some(t) => {
                let _ = write!(
                    b,
                    "<td class=\"skips\">{}</td><td>{:.2}</td><td>{:.1} %</td><td class=\"l\">{}</td></tr>",
                    t.skip_count,
                    t.range,
                    100.0 * t.energy_left,
                    escape(&t.end)
                );
            }
            None => b.push_str("<td></td><td></td><td></td><td></td></tr>"),
        }
    }
    b.push_str("</table><div class=\"maps\">");
    for (x, y) in design::map_pairs(&r.varying) {
        let src = format!("/api/sweeps/{id}/design-map?x={x}&y={y}&format=svg");
        let alt = format!("best skip count over {x} and {y}");
        let _ = write!(
            b,
            "<figure><img class=\"design-map\" src=\"{src}\" alt=\"{alt}\" onload=\"{}\"><figcaption>{alt}</figcaption></figure>",
            super::pages::IMG_ONLOAD,
            src = escape(&src),
            alt = escape(&alt),
        );
    }
    b.push_str("</div>");
    Ok(b)
}
