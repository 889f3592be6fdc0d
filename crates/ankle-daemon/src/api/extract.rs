//! Request parsing as axum extractors whose rejection is [`ApiError`]:
//! a JSON body ([`ApiJson`]), a run id in the path ([`RunId`]) and the
//! query string ([`ApiQuery`]). A handler that takes them never sees an
//! unparsed request, and every refusal is a JSON error.

use std::collections::HashMap;
use std::ops::RangeInclusive;

use axum::body::Bytes;
use axum::extract::{FromRequest, FromRequestParts, Path, Query, Request};
use axum::http::{HeaderMap, StatusCode, header, request::Parts};
use serde::de::DeserializeOwned;

use super::MAX_BODY_BYTES;
use super::error::ApiError;
use super::json::parse_json;

/// A JSON request body: `Content-Type: application/json` (415 otherwise),
/// at most [`MAX_BODY_BYTES`] (413), valid JSON without duplicate keys
/// (400), of the shape of `T` (422 naming the field).
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

/// Whether the headers declare a JSON body (`application/json`, any
/// parameters such as `charset=utf-8`).
pub fn is_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|essence| essence.trim().eq_ignore_ascii_case("application/json"))
}

impl<S: Send + Sync, T: DeserializeOwned> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        if !is_json(req.headers()) {
            return Err(ApiError::UnsupportedMediaType(
                "the body must be application/json".into(),
            ));
        }
        let body = Bytes::from_request(req, state)
            .await
            .map_err(|e| match e.status() {
                StatusCode::PAYLOAD_TOO_LARGE => ApiError::PayloadTooLarge(MAX_BODY_BYTES),
                _ => ApiError::MalformedJson("the body could not be read".into()),
            })?;
        parse_json(&body).map(Self)
    }
}

/// A run id in the path: a canonical decimal integer (`1`, `42`; not `+1`,
/// `01`, `1.0` or beyond `i64`). Anything else is a 404 that does not
/// echo what was sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunId(pub i64);

/// The canonical decimal id `raw` stands for, if it is one.
pub fn canonical_id(raw: &str) -> Option<i64> {
    let canonical = !raw.is_empty()
        && raw.len() <= 19
        && raw.bytes().all(|b| b.is_ascii_digit())
        && (raw == "0" || !raw.starts_with('0'));
    canonical.then(|| raw.parse().ok()).flatten()
}

impl<S: Send + Sync> FromRequestParts<S> for RunId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        let not_a_run = || ApiError::NotFound("no such run: ids are decimal integers".into());
        let Path(raw) = Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|_| not_a_run())?;
        canonical_id(&raw).map(Self).ok_or_else(not_a_run)
    }
}

/// The query string as name → value (400 when it cannot be decoded).
#[derive(Debug, Clone, Default)]
pub struct ApiQuery(pub HashMap<String, String>);

impl<S: Send + Sync> FromRequestParts<S> for ApiQuery {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        Query::<HashMap<String, String>>::from_request_parts(parts, state)
            .await
            .map(|Query(q)| Self(q))
            .map_err(|_| ApiError::BadQuery {
                field: "query".into(),
                message: "the query string cannot be decoded".into(),
            })
    }
}

impl ApiQuery {
    /// Integer parameter `name` within `range` (400 otherwise), `default`
    /// when absent.
    pub fn u64(
        &self,
        name: &str,
        default: u64,
        range: RangeInclusive<u64>,
    ) -> Result<u64, ApiError> {
        let Some(raw) = self.0.get(name) else {
            return Ok(default);
        };
        match canonical_id(raw).and_then(|v| u64::try_from(v).ok()) {
            Some(v) if range.contains(&v) => Ok(v),
            _ => Err(ApiError::BadQuery {
                field: name.to_owned(),
                message: format!("must be an integer in {}..={}", range.start(), range.end()),
            }),
        }
    }

    /// Integer parameter `p` within its stated bound, its default when
    /// absent (the bound and default are [`super::bounds::QueryParam`]'s,
    /// the same the OpenAPI document states).
    pub fn bounded(&self, p: &super::bounds::QueryParam) -> Result<u64, ApiError> {
        let super::bounds::Bound::Integer { min, max } = p.bound else {
            return Err(ApiError::Internal(format!(
                "{} is not an integer parameter",
                p.name
            )));
        };
        self.u64(p.name, p.default.unwrap_or(min), min..=max)
    }

    /// Text parameter `p` within its stated bound (`None` when absent).
    pub fn bounded_text(&self, p: &super::bounds::QueryParam) -> Result<Option<String>, ApiError> {
        let Some(v) = self.0.get(p.name) else {
            return Ok(None);
        };
        super::bounds::check_text(p.name, v, p.bound).map_err(|e| match e {
            ApiError::Validation { field, message } => ApiError::BadQuery { field, message },
            other => other,
        })?;
        Ok(Some(v.clone()))
    }

    /// Boolean parameter `name` (`true`/`false`/`1`/`0`), `default` when absent.
    pub fn bool(&self, name: &str, default: bool) -> Result<bool, ApiError> {
        match self.0.get(name).map(String::as_str) {
            None => Ok(default),
            Some("true" | "1") => Ok(true),
            Some("false" | "0") => Ok(false),
            Some(_) => Err(ApiError::BadQuery {
                field: name.to_owned(),
                message: "must be true or false".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::canonical_id;

    #[test]
    fn only_canonical_decimal_ids() {
        assert_eq!(canonical_id("1"), Some(1));
        assert_eq!(canonical_id("42"), Some(42));
        assert_eq!(canonical_id("0"), Some(0));
        assert_eq!(canonical_id("9223372036854775807"), Some(i64::MAX));
        for bad in [
            "",
            "+1",
            "-1",
            "01",
            "1.0",
            " 1",
            "1 ",
            "9223372036854775808",
            "1e3",
            "٣",
        ] {
            assert_eq!(canonical_id(bad), None, "{bad:?}");
        }
        assert_eq!(canonical_id(&"9".repeat(10_000)), None);
    }
}
