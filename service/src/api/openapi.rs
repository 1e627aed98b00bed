//! `GET /api/openapi.json` (utoipa) and `GET /healthz`.
use axum::extract::State;
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use serde_json::{Value, json};
use utoipa::{OpenApi, ToSchema};

use super::{ApiError, AppState};
use crate::model::ModelRegistry;
use crate::store::{StateCounts, Store};
use crate::sweep;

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
        super::design::ranking,
        super::design::design_map,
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
        crate::design::Ranking,
        crate::design::RankedRow,
        crate::design::DesignMap,
        crate::design::ThrowMetrics,
        crate::design::ThrowSettings,
        crate::design::AirDragSettings,
        crate::design::Order,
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
        .route(
            "/api/openapi.json",
            get(|State(st): State<AppState<S>>| async move { Json(document(&st.models)) }),
        )
        .route("/healthz", get(healthz::<S>))
}

/// The OpenAPI document of a server with these models: [`ApiDoc`] completed with what the
/// derive cannot state, from the constants and models the validation itself uses: the
/// bounds of every grid value and that values are distinct, the name's rule
/// ([`sweep::name_pattern`]), a case that is rigid has no modulus, the `scenario` of each
/// model this server has ([`crate::model::Model::scenario_schema`]; `model` is required
/// unless the default model is among them), an example submission, and the shapes of
/// values the derive takes for objects, and the stiffness parameter of the phase maps.
pub fn document(models: &ModelRegistry) -> Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).expect("the document serialises");
    let schemas = &mut doc["components"]["schemas"];
    let lists = [
        ("v0", sweep::MIN_V0, sweep::MAX_V0),
        ("beta", sweep::MIN_BETA, sweep::MAX_BETA),
        ("shear_modulus", sweep::MIN_SHEAR_MODULUS, sweep::MAX_SHEAR_MODULUS),
        ("spin", -1e4, 1e4),
        ("core_shear_modulus", sweep::MIN_SHEAR_MODULUS, sweep::MAX_SHEAR_MODULUS),
        ("core_density", 10.0, 3.0e4),
    ];
    for (key, lo, hi) in lists {
        let list = &mut schemas["Grid"]["properties"][key];
        list["items"] = json!({"type": "number", "minimum": lo, "maximum": hi});
        list["uniqueItems"] = json!(true);
    }
    schemas["CaseSpec"]["not"] = json!({
        "description": "rigid = true with a shear_modulus",
        "required": ["rigid", "shear_modulus"],
        "properties": {"rigid": {"const": true}},
    });
    schemas["SweepSpec"]["properties"]["name"]["pattern"] = json!(sweep::name_pattern());
    let branches: Vec<Value> = models
        .names()
        .into_iter()
        .filter_map(|name| models.get(name).map(|m| (name, m)))
        .map(|(name, m)| {
            let mut s = m.scenario_schema();
            s["properties"]["model"] = json!({"const": name});
            if name != crate::model::default_model() {
                s["required"] = json!(["model"]);
            }
            s["title"] = json!(name);
            s
        })
        .collect();
    schemas["SweepSpec"]["properties"]["scenario"] = json!({
        "description": "Overrides of the default scenario of the model that `model` names (the default model when absent); its keys, as in a scenario file",
        "oneOf": branches,
    });
    // Without the default model, a submission must name one of this server's.
    if models.get(crate::model::default_model()).is_none() {
        let required = &mut schemas["SweepSpec"]["required"];
        if !required.is_array() {
            *required = json!([]);
        }
        if let Some(list) = required.as_array_mut()
            && !list.iter().any(|r| r == "scenario")
        {
            list.push(json!("scenario"));
        }
    }
    // A sweep has at least one case: a grid, or at least one explicit case.
    schemas["SweepSpec"]["anyOf"] = json!([
        {"required": ["grid"]},
        {"required": ["cases"], "properties": {"cases": {"minItems": 1}}},
    ]);
    schemas["PhaseCell"]["properties"]["value"] = json!({
        "type": ["string", "number", "null"],
        "description": "The metric: the outcome's name for `outcome`, a number (SI units) otherwise; null until completed or where undefined",
    });
    if let Some(parts) = schemas["CaseDetail"]["allOf"].as_array_mut() {
        for part in parts {
            if part["properties"]["time_series"].is_object() {
                part["properties"]["time_series"]["type"] = json!(["object", "null"]);
            }
        }
    }
    for path in ["/api/sweeps/{id}/phase-map", "/api/sweeps/{id}/phase-map.svg"] {
        if let Some(params) = doc["paths"][path]["get"]["parameters"].as_array_mut() {
            for p in params.iter_mut().filter(|p| p["name"] == "shear_modulus") {
                p["schema"] = json!({"anyOf": [
                    {"type": "string", "enum": ["rigid"]},
                    {"type": "number", "exclusiveMinimum": 0},
                ]});
            }
        }
    }
    // The design-study routes take their names from the lists they check against.
    let metrics: Vec<&str> = crate::design::THROW_METRICS
        .iter()
        .chain(crate::design::IMPACT_METRICS.iter())
        .copied()
        .collect();
    let axes = json!({"type": "string", "enum": ricochet_solver::throw::study::AXES});
    let design_params = [
        (
            "/api/sweeps/{id}/ranking",
            "metric",
            json!({"type": "string", "enum": metrics}),
        ),
        (
            "/api/sweeps/{id}/ranking",
            "limit",
            json!({"type": "integer", "minimum": 1, "maximum": 100_000}),
        ),
        (
            "/api/sweeps/{id}/ranking",
            "format",
            json!({"type": "string", "enum": ["json", "csv"]}),
        ),
        (
            "/api/sweeps/{id}/design-map",
            "metric",
            json!({"type": "string", "enum": metrics}),
        ),
        (
            "/api/sweeps/{id}/design-map",
            "format",
            json!({"type": "string", "enum": ["json", "svg"]}),
        ),
        ("/api/sweeps/{id}/design-map", "x", axes.clone()),
        ("/api/sweeps/{id}/design-map", "y", axes),
    ];
    for (path, name, schema) in design_params {
        if let Some(list) = doc["paths"][path]["get"]["parameters"].as_array_mut() {
            for p in list.iter_mut().filter(|p| p["name"] == name) {
                p["schema"] = schema.clone();
            }
        }
    }
    let example_model = ["rom", "synthetic"]
        .into_iter()
        .find(|m| models.get(m).is_some())
        .or_else(|| models.names().first().copied());
    if let Some(model) = example_model {
        doc["paths"]["/api/sweeps"]["post"]["requestBody"]["content"]["application/json"]["example"] = json!({
            "name": "example",
            "scenario": {"model": model},
            "grid": {"v0": [12.0, 20.7], "beta": [20.0, 30.0]},
        });
    }
    doc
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
