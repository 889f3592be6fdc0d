//! Errors of the HTTP API: every one is a JSON body with a stable `error`
//! code, a human-readable `message`, and for validation errors the `field`.
//!
//! Internal errors are logged here, once, when they become a response; the
//! client gets only "internal error" (no paths, no SQL, no OS messages).

use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

pub use super::model::ErrorBody;
use crate::runs::manager::ManagerError;
use crate::runs::plan::PlanError;
use crate::store::StoreError;
use crate::store::disk::DiskFull;

/// An API error and its status code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ApiError {
    /// 400: the body is not JSON.
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    /// 400: an object of the body names the same key twice.
    #[error("{0}")]
    DuplicateKey(String),
    /// 400: a query parameter is not valid.
    #[error("bad query parameter {field}: {message}")]
    BadQuery {
        /// Parameter name.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// 422: JSON, but not a valid request.
    #[error("{field}: {message}")]
    Validation {
        /// Dotted path of the field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// 401: missing or wrong bearer token.
    #[error("a valid bearer token is required for this endpoint")]
    Unauthorized,
    /// 403: a cross-origin request (an `Origin` the daemon does not allow).
    #[error("{0}")]
    CrossOrigin(String),
    /// 404.
    #[error("{0}")]
    NotFound(String),
    /// 405: the path exists, the method does not.
    #[error("method not allowed on this endpoint")]
    MethodNotAllowed,
    /// 408: the request took longer than the request timeout.
    #[error("the request took longer than {0} s")]
    Timeout(u64),
    /// 409: conflicts with the bench's state.
    #[error("{0}")]
    Conflict(String),
    /// 413: the body is larger than the endpoint accepts.
    #[error("the request body exceeds {0} bytes")]
    PayloadTooLarge(usize),
    /// 415: a body that is not `application/json`.
    #[error("{0}")]
    UnsupportedMediaType(String),
    /// 421: the `Host` header does not name this daemon (DNS rebinding).
    #[error("{0}")]
    MisdirectedHost(String),
    /// 400: more than one `Host` header (RFC 9112 §3.2: which one names
    /// the daemon is ambiguous).
    #[error("{0}")]
    AmbiguousHost(String),
    /// 503: the bench is not connected, or the daemon is out of disk.
    #[error("{0}")]
    Unavailable(String),
    /// 507: the data directory has too little free space for a run.
    #[error("{0}")]
    InsufficientStorage(String),
    /// 500: logged with its detail; the client gets only the code.
    #[error("internal error")]
    Internal(String),
}

impl ApiError {
    /// A validation error on `field`.
    pub fn validation(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Validation {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The status code and the stable `error` code.
    pub fn status_and_code(&self) -> (StatusCode, &'static str) {
        match self {
            Self::MalformedJson(_) => (StatusCode::BAD_REQUEST, "malformed_json"),
            Self::DuplicateKey(_) => (StatusCode::BAD_REQUEST, "duplicate_key"),
            Self::BadQuery { .. } => (StatusCode::BAD_REQUEST, "bad_query"),
            Self::Validation { .. } => (StatusCode::UNPROCESSABLE_ENTITY, "validation_failed"),
            Self::Unauthorized => (StatusCode::UNAUTHORIZED, "unauthorized"),
            Self::CrossOrigin(_) => (StatusCode::FORBIDDEN, "cross_origin"),
            Self::NotFound(_) => (StatusCode::NOT_FOUND, "not_found"),
            Self::MethodNotAllowed => (StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed"),
            Self::Timeout(_) => (StatusCode::REQUEST_TIMEOUT, "timeout"),
            Self::Conflict(_) => (StatusCode::CONFLICT, "conflict"),
            Self::PayloadTooLarge(_) => (StatusCode::PAYLOAD_TOO_LARGE, "payload_too_large"),
            Self::UnsupportedMediaType(_) => {
                (StatusCode::UNSUPPORTED_MEDIA_TYPE, "unsupported_media_type")
            }
            Self::MisdirectedHost(_) => (StatusCode::MISDIRECTED_REQUEST, "misdirected_host"),
            Self::AmbiguousHost(_) => (StatusCode::BAD_REQUEST, "ambiguous_host"),
            Self::Unavailable(_) => (StatusCode::SERVICE_UNAVAILABLE, "unavailable"),
            Self::InsufficientStorage(_) => (StatusCode::INSUFFICIENT_STORAGE, "disk_full"),
            Self::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "internal"),
        }
    }

    /// The JSON body of this error (never an internal error's detail).
    pub fn body(&self) -> ErrorBody {
        let (_, code) = self.status_and_code();
        let (field, message) = match self {
            Self::Validation { field, message } | Self::BadQuery { field, message } => {
                (Some(field.clone()), message.clone())
            }
            other => (None, other.to_string()),
        };
        ErrorBody {
            error: code.to_owned(),
            field,
            message,
        }
    }

    /// The error for a status code some layer produced without a JSON body
    /// (see [`super::normalize`]).
    pub fn for_status(status: StatusCode) -> Option<Self> {
        Some(match status {
            StatusCode::METHOD_NOT_ALLOWED => Self::MethodNotAllowed,
            StatusCode::REQUEST_TIMEOUT => Self::Timeout(super::REQUEST_TIMEOUT.as_secs()),
            StatusCode::PAYLOAD_TOO_LARGE => Self::PayloadTooLarge(super::MAX_BODY_BYTES),
            StatusCode::NOT_FOUND => Self::NotFound("not found".into()),
            StatusCode::UNSUPPORTED_MEDIA_TYPE => {
                Self::UnsupportedMediaType("the body must be application/json".into())
            }
            _ => return None,
        })
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, _) = self.status_and_code();
        if let Self::Internal(detail) = &self {
            // The one place an internal error is logged.
            tracing::error!(%detail, "internal error answering a request");
        }
        let mut response = (status, Json(self.body())).into_response();
        if self == Self::Unauthorized {
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        Self::Internal(e.to_string())
    }
}

impl From<DiskFull> for ApiError {
    fn from(e: DiskFull) -> Self {
        Self::InsufficientStorage(e.to_string())
    }
}

impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        Self::Validation {
            field: e.field,
            message: e.message,
        }
    }
}

impl From<ManagerError> for ApiError {
    fn from(e: ManagerError) -> Self {
        match e {
            ManagerError::EStopLatched
            | ManagerError::AlreadyFinished(..)
            | ManagerError::OnOtherBench(..) => Self::Conflict(e.to_string()),
            ManagerError::Refused(_) => Self::Conflict(e.to_string()),
            ManagerError::NotFound(_) => Self::NotFound(e.to_string()),
            ManagerError::NotConnected | ManagerError::Link(_) | ManagerError::Stopped => {
                Self::Unavailable(e.to_string())
            }
            ManagerError::Store(_) => Self::Internal(e.to_string()),
        }
    }
}
