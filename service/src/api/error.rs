//! The API's error type: every error is JSON `{"error": {"status", "field", "message"}}`,
//! 4xx for the client's mistakes (with the field named), 5xx only for the server's own.
use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::model::FieldError;
use crate::store::StoreError;

/// An error answer.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// HTTP status.
    pub status: StatusCode,
    /// The offending field or parameter, if one.
    pub field: Option<String>,
    /// What went wrong.
    pub message: String,
}

/// The JSON body of an error.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorBody {
    /// The error.
    pub error: ErrorDetail,
}

/// The error itself.
#[derive(Debug, Serialize, ToSchema)]
pub struct ErrorDetail {
    /// HTTP status code.
    pub status: u16,
    /// The offending field (a path such as `grid.v0[2]`) or query parameter.
    pub field: Option<String>,
    /// What went wrong, naming the field and the reason.
    pub message: String,
}

impl ApiError {
    /// An error with a status, field and message.
    pub fn new(status: StatusCode, field: Option<&str>, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            field: field.filter(|f| !f.is_empty()).map(str::to_owned),
            message: message.into(),
        }
    }

    /// 400 for a malformed request, naming the field.
    pub fn bad_request(e: FieldError) -> ApiError {
        ApiError::from_field(StatusCode::BAD_REQUEST, e)
    }

    /// 422 for a well-formed request with invalid values, naming the field.
    pub fn invalid(e: FieldError) -> ApiError {
        ApiError::from_field(StatusCode::UNPROCESSABLE_ENTITY, e)
    }

    fn from_field(status: StatusCode, e: FieldError) -> ApiError {
        let message = if e.field.is_empty() {
            e.message.clone()
        } else {
            e.to_string()
        };
        ApiError::new(status, Some(&e.field), message)
    }

    /// 500 for a fault of the server's own.
    pub fn internal(message: impl Into<String>) -> ApiError {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            None,
            format!("internal error: {}", message.into()),
        )
    }

    /// 404.
    pub fn not_found(message: impl Into<String>) -> ApiError {
        ApiError::new(StatusCode::NOT_FOUND, None, message)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> ApiError {
        match e {
            StoreError::NotFound { .. } => ApiError::not_found(e.to_string()),
            StoreError::LeaseLost { .. } => ApiError::new(StatusCode::CONFLICT, None, e.to_string()),
            StoreError::KeyReused { .. } => {
                ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, Some("idempotency-key"), e.to_string())
            }
            other => {
                tracing::error!("store error: {other}");
                ApiError::new(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    None,
                    format!("internal error: {other}"),
                )
            }
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = ErrorBody {
            error: ErrorDetail {
                status: self.status.as_u16(),
                field: self.field,
                message: self.message,
            },
        };
        (self.status, Json(body)).into_response()
    }
}
