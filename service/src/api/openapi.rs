//! `GET /api/openapi.json` (utoipa) and `GET /healthz`.
use axum::extract::State;
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use utoipa::{OpenApi, ToSchema};

use super::{ApiError, AppState};
use crate::store::{StateCounts, Store};

/// The OpenAPI document of the service.
#[derive(Debug, OpenApi)]
#[openapi(
    info(
        title = "Ricochet sweep service",
        description = "Queue sweeps of elastomeric-sphere water impacts, follow them, read their phase maps."
    ),
    paths(
        super::sweeps::create_sweep,
        super::sweeps::list_sweeps,
        super::sweeps::get_sweep,
        super::sweeps::cancel_sweep,
        super::sweeps::retry_sweep,
        super::cases::list_cases,
        super::cases::get_case,
        super::phase_map::phase_map_any,
        super::phase_map::phase_map_svg,
        super::workers::list_workers,
        healthz,
    ),
    components(schemas(
        crate::sweep::SweepSpec,
        crate::sweep::Grid,
        crate::sweep::CaseSpec,
        crate::store::CaseRow,
        crate::store::CaseDetail,
        crate::store::AttemptRow,
        crate::store::StateCounts,
        crate::store::SweepSummary,
        crate::store::ReferenceAgreement,
        crate::store::SweepCreated,
        crate::store::CancelSummary,
        crate::model::Metrics,
        crate::model::Outcome,
        crate::lease::CaseState,
        crate::phase_map::PhaseMap,
        crate::phase_map::PhaseCell,
        crate::phase_map::Metric,
        super::sweeps::SweepView,
        super::sweeps::Submitted,
        super::sweeps::Retried,
        super::error::ErrorBody,
        super::error::ErrorDetail,
        super::workers::WorkerView,
        super::workers::WorkerStatus,
        crate::store::WorkerRow,
        crate::store::WorkerInfo,
        crate::store::RunningCase,
        Health,
        super::cases::CasesFormat,
        super::phase_map::MapFormat,
    )),
    modifiers(&CommonAnswers)
)]
pub struct ApiDoc;

/// What every route may answer besides its own responses, from the middleware
/// ([`super::security`]) and the router: 401 (token), 403 (Origin, Host), 405, 415 on the
/// POSTs, 400 and 404 on routes with an id, each the JSON error body; the bearer scheme; and
/// the TOML body of a submission.
#[derive(Debug)]
pub struct CommonAnswers;

impl utoipa::Modify for CommonAnswers {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
        use utoipa::openapi::{Content, Ref, RefOr, ResponseBuilder};
        let error = |what: &str| {
            RefOr::T(
                ResponseBuilder::new()
                    .description(what)
                    .content(
                        "application/json",
                        Content::new(Some(Ref::from_schema_name("ErrorBody"))),
                    )
                    .build(),
            )
        };
        if let Some(c) = doc.components.as_mut() {
            c.add_security_scheme(
                "bearer",
                SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
            );
        }
        for (path, item) in doc.paths.paths.iter_mut() {
            let has_id = path.contains("{id}");
            let api = path.starts_with("/api/");
            let ops = [
                (item.get.as_mut(), false),
                (item.post.as_mut(), true),
                (item.put.as_mut(), true),
                (item.delete.as_mut(), true),
            ];
            for (op, post) in ops {
                let Some(op) = op else { continue };
                let r = &mut op.responses.responses;
                let mut add = |code: &str, what: &str| {
                    r.entry(code.to_owned()).or_insert_with(|| error(what));
                };
                add(
                    "403",
                    "Refused: a foreign Origin or a Host name this server does not answer to",
                );
                add("405", "The route does not take this method");
                if api {
                    add("401", "The server has a token and the request did not carry it");
                    add("400", "A malformed request (the field or query parameter is named)");
                }
                if has_id {
                    add("404", "No such sweep or case");
                }
                if post {
                    add("415", "The body's content type is not accepted");
                }
                if api {
                    op.security = Some(vec![SecurityRequirement::new("bearer", Vec::<String>::new())]);
                }
            }
        }
        // A submission may be TOML, the text of a `sweeps/*.toml` file.
        if let Some(item) = doc.paths.paths.get_mut("/api/sweeps")
            && let Some(post) = item.post.as_mut()
            && let Some(body) = post.request_body.as_mut()
            && let Some(json) = body.content.get("application/json").cloned()
        {
            let mut toml = json;
            toml.example = None;
            body.content.insert("application/toml".to_owned(), toml);
        }
    }
}

/// The routes of this module.
pub fn routes<S: Store>() -> Router<AppState<S>> {
    Router::new()
        .route("/api/openapi.json", get(|| async { Json(ApiDoc::openapi()) }))
        .route("/healthz", get(healthz::<S>))
}

/// Liveness: the store answers, with the queue's counts.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: String,
    /// Cases by state over the whole queue.
    pub queue: StateCounts,
    /// Models this server accepts.
    pub models: Vec<String>,
    /// The service's version.
    pub version: String,
}

/// Liveness and the queue's counts.
#[utoipa::path(get, path = "/healthz", tag = "service", responses((status = 200, body = Health)))]
pub async fn healthz<S: Store>(State(st): State<AppState<S>>) -> Result<Json<Health>, ApiError> {
    Ok(Json(Health {
        status: "ok".into(),
        queue: st.store.queue_counts().await?,
        models: st.models.names().into_iter().map(str::to_owned).collect(),
        version: env!("CARGO_PKG_VERSION").into(),
    }))
}
