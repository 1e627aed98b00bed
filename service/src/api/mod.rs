//! The REST API and HTML pages (axum), one router per resource:
//!
//! | route | what |
//! | --- | --- |
//! | `POST /api/sweeps` | submit a sweep (JSON, or TOML with `Content-Type: application/toml`) |
//! | `GET /api/sweeps` | every sweep with its progress |
//! | `GET /api/sweeps/{id}` | counts by state, progress, timings |
//! | `GET /api/sweeps/{id}/cases` | the cases and their metrics (`?format=csv` for CSV, `?after=ID&limit=N` for a page) |
//! | `POST /api/sweeps/{id}/cancel` | cancel queued cases, stop running ones |
//! | `POST /api/sweeps/{id}/retry` | queue discarded and cancelled cases again |
//! | `GET /api/sweeps/{id}/phase-map` | `?metric=&shear_modulus=&format=json|svg|csv` |
//! | `GET /api/sweeps/{id}/phase-map.svg` | the same as a picture |
//! | `GET /api/sweeps/{id}/ranking` | the cases ranked as designs, `?metric=skip_count&order=&limit=&format=json|csv` |
//! | `GET /api/sweeps/{id}/design-map` | the best of a metric over two axes, `?x=&y=&metric=&format=json|svg` |
//! | `GET /api/cases/{id}` | a case: inputs, metrics, time series, attempts |
//! | `GET /api/workers` | worker processes (host, pid, job), heartbeats, what each runs |
//! | `GET /api/openapi.json` | the OpenAPI document |
//! | `GET /healthz` | liveness and queue counts |
//! | `GET /`, `GET /sweeps/{id}` | HTML pages |
use std::collections::HashMap;
use std::sync::Arc;

use axum::Router;
use axum::extract::rejection::{PathRejection, QueryRejection};
use axum::extract::{Path, Query};
use axum::http::StatusCode;
use tokio::sync::Notify;

use crate::model::{FieldError, ModelRegistry};
use crate::store::Store;
use crate::sweep::Limits;

pub mod cases;
pub mod design;
pub mod error;
pub mod openapi;
pub mod pages;
pub mod phase_map;
pub mod read_cache;
pub mod security;
pub mod sweeps;
pub mod workers;

pub use error::ApiError;

/// Largest accepted request body, bytes.
pub const DEFAULT_BODY_LIMIT: usize = 1 << 20;

/// What every handler shares.
#[derive(Debug, Clone)]
pub struct AppState<S: Store> {
    /// The queue.
    pub store: S,
    /// Models, for validating submissions.
    pub models: Arc<ModelRegistry>,
    /// Limits on submissions.
    pub limits: Limits,
    /// Largest request body, bytes.
    pub body_limit: usize,
    /// Wakes the in-process workers after a submission or retry.
    pub wake: Option<Arc<Notify>>,
    /// Token and Host allow-list ([`security`]).
    pub security: Arc<security::Security>,
    /// Case rows of recently read sweeps ([`read_cache`]).
    pub cache: read_cache::ReadCache,
}

impl<S: Store> AppState<S> {
    /// A state with the standard models and default limits.
    pub fn new(store: S) -> AppState<S> {
        AppState {
            store,
            models: Arc::new(ModelRegistry::standard()),
            limits: Limits::default(),
            body_limit: DEFAULT_BODY_LIMIT,
            wake: None,
            security: Arc::new(security::Security::default()),
            cache: read_cache::ReadCache::default(),
        }
    }

    pub(crate) fn wake_workers(&self) {
        if let Some(w) = &self.wake {
            w.notify_waiters();
        }
    }
}

/// The whole application: API, OpenAPI document, health check and pages.
pub fn router<S: Store>(state: AppState<S>) -> Router {
    let security = state.security.clone();
    Router::new()
        .merge(sweeps::routes())
        .merge(cases::routes())
        .merge(phase_map::routes())
        .merge(design::routes())
        .merge(workers::routes())
        .merge(pages::routes())
        .merge(openapi::routes())
        .fallback(|| async { ApiError::not_found("no such route") })
        .with_state(state)
        .layer(axum::middleware::from_fn_with_state(security, security::guard))
        .layer(tower_http::trace::TraceLayer::new_for_http())
}

/// Reads a numeric id from the path, as a 400 naming `id` if it is not one.
pub(crate) fn path_id(p: Result<Path<String>, PathRejection>) -> Result<i64, ApiError> {
    let Path(raw) = p.map_err(|e| ApiError::new(StatusCode::BAD_REQUEST, Some("id"), e.body_text()))?;
    raw.parse::<i64>()
        .map_err(|_| ApiError::bad_request(FieldError::new("id", format!("{raw:?} is not an integer id"))))
}

/// Reads the query string, refusing parameters outside `allowed` (400 naming it).
pub(crate) fn query(
    q: Result<Query<HashMap<String, String>>, QueryRejection>,
    allowed: &[&str],
) -> Result<HashMap<String, String>, ApiError> {
    let Query(map) = q.map_err(|e| ApiError::new(StatusCode::BAD_REQUEST, Some("query"), e.body_text()))?;
    if let Some(k) = map.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(ApiError::bad_request(FieldError::new(
            k.as_str(),
            format!("unknown query parameter; expected one of: {}", allowed.join(", ")),
        )));
    }
    Ok(map)
}

/// Serves `router` on `listener` until `shutdown` resolves, then finishes the requests in
/// flight.
pub async fn serve(
    listener: tokio::net::TcpListener,
    router: Router,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    axum::serve(listener, router).with_graceful_shutdown(shutdown).await
}
