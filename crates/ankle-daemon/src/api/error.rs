//! Errors of the HTTP API: every one is a JSON body with a stable `error`
//! code, a human-readable `message`, and for validation errors the `field`.

use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::runs::manager::ManagerError;
use crate::runs::plan::PlanError;
use crate::store::StoreError;

/// JSON body of every error response.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct ErrorBody {
    /// Stable code: `malformed_json`, `validation_failed`, `conflict`,
    /// `not_found`, `unauthorized`, `unavailable`, `internal`.
    pub error: String,
    /// The request field at fault (dotted path), for validation errors.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// An API error and its status code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ApiError {
    /// 400: the body is not JSON.
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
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
    /// 409: conflicts with the bench's state.
    #[error("{0}")]
    Conflict(String),
    /// 404.
    #[error("{0}")]
    NotFound(String),
    /// 401: missing or wrong bearer token.
    #[error("a valid bearer token is required for this endpoint")]
    Unauthorized,
    /// 503: the bench is not connected.
    #[error("{0}")]
    Unavailable(String),
    /// 500.
    #[error("{0}")]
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

    fn status_and_code(&self) -> (StatusCode, &'static str) {
        match self {
            Self::MalformedJson(_) => (StatusCode::BAD_REQUEST, "malformed_json"),
            Self::BadQuery { .. } => (StatusCode::BAD_REQUEST, "bad_query"),
            Self::Validation { .. } => (StatusCode::UNPROCESSABLE_ENTITY, "validation_failed"),
            Self::Conflict(_) => (StatusCode::CONFLICT, "conflict"),
            Self::NotFound(_) => (StatusCode::NOT_FOUND, "not_found"),
            Self::Unauthorized => (StatusCode::UNAUTHORIZED, "unauthorized"),
            Self::Unavailable(_) => (StatusCode::SERVICE_UNAVAILABLE, "unavailable"),
            Self::Internal(_) => (StatusCode::INTERNAL_SERVER_ERROR, "internal"),
        }
    }

    /// The JSON body of this error.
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
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let (status, _) = self.status_and_code();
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
            ManagerError::EStopLatched | ManagerError::AlreadyFinished(..) => {
                Self::Conflict(e.to_string())
            }
            ManagerError::Refused(_) => Self::Conflict(e.to_string()),
            ManagerError::NotFound(_) => Self::NotFound(e.to_string()),
            ManagerError::NotConnected | ManagerError::Link(_) => Self::Unavailable(e.to_string()),
            ManagerError::Store(_) | ManagerError::Stopped => Self::Internal(e.to_string()),
        }
    }
}

/// Parse a JSON request body: not JSON → 400; JSON that does not fit `T`
/// (unknown field, missing field, wrong type) → 422 naming the field.
pub fn parse_json<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T, ApiError> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    serde_path_to_error::deserialize(value.clone()).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        let field = field_of(&path, &message);
        let field = inside_tagged(&value, &field, &message).unwrap_or(field);
        ApiError::validation(field, message)
    })
}

/// Serde does not track the path inside an internally tagged enum (the
/// trajectory, tagged by `kind`): for a wrong type there, name the first
/// member that is neither a number nor an array (all of a trajectory's
/// fields are numbers, its `points` an array).
fn inside_tagged(value: &serde_json::Value, field: &str, message: &str) -> Option<String> {
    if !message.starts_with("invalid type") {
        return None;
    }
    let object = field
        .split('.')
        .try_fold(value, |v, key| v.get(key))?
        .as_object()?;
    object.get("kind")?;
    object
        .iter()
        .find(|(k, v)| *k != "kind" && !(v.is_number() || v.is_array()))
        .map(|(k, _)| format!("{field}.{k}"))
}

/// The dotted field a serde error is about: its path, completed with the
/// field or tag the message names (`unknown field `x``, `missing field `x``,
/// `unknown variant` of a `kind` tag).
fn field_of(path: &str, message: &str) -> String {
    let base = if path == "." { "" } else { path };
    let named = ["unknown field `", "missing field `"]
        .iter()
        .find_map(|prefix| {
            let rest = message.strip_prefix(prefix)?;
            rest.split('`').next().map(str::to_owned)
        })
        .or_else(|| {
            message
                .starts_with("unknown variant")
                .then(|| "kind".to_owned())
        });
    match (base.is_empty(), named) {
        // An unknown field's path already ends with its name.
        (false, Some(n)) if base.rsplit('.').next() == Some(n.as_str()) => base.to_owned(),
        (true, Some(n)) => n,
        (false, Some(n)) => format!("{base}.{n}"),
        (_, None) if base.is_empty() => "body".to_owned(),
        (_, None) => base.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runs::model::RunRequest;

    fn err(body: &str) -> ApiError {
        match parse_json::<RunRequest>(body.as_bytes()) {
            Ok(r) => panic!("parsed {r:?}"),
            Err(e) => e,
        }
    }

    fn field(body: &str) -> Option<String> {
        err(body).body().field
    }

    #[test]
    fn malformed_json_is_a_400() {
        assert!(matches!(err("{\"profile\": "), ApiError::MalformedJson(_)));
    }

    #[test]
    fn serde_errors_name_the_field() {
        let sine =
            r#""trajectory":{"kind":"sine","amplitude_deg":20,"omega_rad_s":1,"duration_s":12}"#;
        assert_eq!(
            field(&format!(r#"{{"profile":"x",{sine},"colour":1}}"#)).as_deref(),
            Some("colour")
        );
        assert_eq!(field(&format!("{{{sine}}}")).as_deref(), Some("profile"));
        assert_eq!(
            field(r#"{"profile":"x","trajectory":{"kind":"zigzag"}}"#).as_deref(),
            Some("trajectory.kind")
        );
        assert_eq!(
            field(r#"{"profile":"x","trajectory":{"kind":"sine","amplitude_deg":"big","omega_rad_s":1,"duration_s":1}}"#)
                .as_deref(),
            Some("trajectory.amplitude_deg")
        );
    }
}
