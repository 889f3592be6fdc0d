//! Every bound the API enforces on a request field, stated once.
//!
//! [`BOUNDS`] names each field (by its schema and property) with its bound;
//! the bound's numbers are the constants the validation code checks
//! (`runs::model::bounds`, [`MAX_NAME_CHARS`], [`MAX_LEASE_S`], …), and
//! [`document`] writes every one of them into the generated OpenAPI document
//! (minimum/maximum, length and pattern, item counts). So the document can
//! never say less than the server checks; a test holds that every entry
//! reaches a property of the document, and the API tests that each bound is
//! refused just beyond it.
//!
//! What a schema cannot state — a bound that depends on the chosen profile
//! (its angle limits, run length, PMA count) or on the bench state — is
//! listed per operation in `scripts/schemathesis.toml`.

use serde_json::{Value, json};

use crate::record::MEASUREMENT_NAMES;
use crate::record::bounds::{
    ANGLE_DEG, DURATION_S, FREQUENCY_HZ, LEAK_ORIFICE_MM, LOAD_KG, MAX_POINTS, MAX_SEED,
    OMEGA_RAD_S, PER_MILLION_MAX, RATE_DEG_S,
};

/// Longest lease, seconds (30 days).
pub const MAX_LEASE_S: u64 = 30 * 24 * 3600;
/// Longest name (bench id, holder, submitter, suite or entry name), characters.
pub const MAX_NAME_CHARS: usize = 128;
/// Longest reason of a lease, characters.
pub const MAX_WHY_CHARS: usize = 500;
/// Most runs in one suite.
pub const MAX_SUITE_RUNS: usize = 1000;

/// Text without control characters (what `char::is_control` refuses: the
/// C0 and C1 controls and DEL), as a JSON Schema (ECMA-262) pattern.
pub const NO_CONTROL_PATTERN: &str = "^[^\\u0000-\\u001F\\u007F-\\u009F]*$";

/// One field's bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// A number within `[min, max]` (`min` exclusive when `exclusive_min`).
    Number {
        /// Lowest value.
        min: f64,
        /// Highest value.
        max: f64,
        /// `min` itself is refused.
        exclusive_min: bool,
    },
    /// An integer within `[min, max]`.
    Integer {
        /// Lowest value.
        min: u64,
        /// Highest value.
        max: u64,
    },
    /// Text of `min..=max` characters without control characters.
    Text {
        /// Fewest characters.
        min: usize,
        /// Most characters.
        max: usize,
    },
    /// An array of `min..=max` items.
    Items {
        /// Fewest items.
        min: usize,
        /// Most items.
        max: usize,
    },
    /// An object whose keys are among these names.
    Keys(&'static [&'static str]),
    /// One of these names.
    OneOf(&'static [&'static str]),
}

const fn number((min, max): (f64, f64)) -> Bound {
    Bound::Number {
        min,
        max,
        exclusive_min: false,
    }
}

const fn positive((_, max): (f64, f64)) -> Bound {
    Bound::Number {
        min: 0.0,
        max,
        exclusive_min: true,
    }
}

/// A name: 1 to [`MAX_NAME_CHARS`] characters, no control characters.
pub const NAME: Bound = Bound::Text {
    min: 1,
    max: MAX_NAME_CHARS,
};

/// Every bounded request field: (schema, property, bound). A property of a
/// tagged enum (the trajectory, the fault) is bounded in every variant.
pub const BOUNDS: &[(&str, &str, Bound)] = &[
    ("RunRequest", "load_kg", number(LOAD_KG)),
    (
        "RunRequest",
        "seed",
        Bound::Integer {
            min: 0,
            max: MAX_SEED,
        },
    ),
    ("RunRequest", "bench", NAME),
    (
        "RunRequest",
        "gains",
        Bound::OneOf(&ankle_profile::GAIN_SET_NAMES),
    ),
    ("RunRequest", "limits", Bound::Keys(MEASUREMENT_NAMES)),
    ("RunRequest", "submitted_by", NAME),
    ("TrajectoryRequest", "amplitude_deg", number(ANGLE_DEG)),
    ("TrajectoryRequest", "offset_deg", number(ANGLE_DEG)),
    ("TrajectoryRequest", "from_deg", number(ANGLE_DEG)),
    ("TrajectoryRequest", "to_deg", number(ANGLE_DEG)),
    ("TrajectoryRequest", "omega_rad_s", number(OMEGA_RAD_S)),
    ("TrajectoryRequest", "f0_hz", number(FREQUENCY_HZ)),
    ("TrajectoryRequest", "f1_hz", number(FREQUENCY_HZ)),
    ("TrajectoryRequest", "rate_deg_s", positive(RATE_DEG_S)),
    ("TrajectoryRequest", "at_s", number((0.0, DURATION_S.1))),
    ("TrajectoryRequest", "duration_s", number(DURATION_S)),
    (
        "TrajectoryRequest",
        "points",
        Bound::Items {
            min: 1,
            max: MAX_POINTS,
        },
    ),
    ("PointRequest", "t_s", number((0.0, DURATION_S.1))),
    ("PointRequest", "angle_deg", number(ANGLE_DEG)),
    ("FaultRequest", "at_s", number((0.0, DURATION_S.1))),
    (
        "FaultKind",
        "per_million",
        Bound::Integer {
            min: 0,
            max: PER_MILLION_MAX,
        },
    ),
    ("FaultKind", "leak_orifice_mm", positive(LEAK_ORIFICE_MM)),
    ("LeaseRequest", "holder", NAME),
    (
        "LeaseRequest",
        "why",
        Bound::Text {
            min: 0,
            max: MAX_WHY_CHARS,
        },
    ),
    (
        "LeaseRequest",
        "duration_s",
        Bound::Integer {
            min: 1,
            max: MAX_LEASE_S,
        },
    ),
    ("ReleaseRequest", "holder", NAME),
    ("SuiteRequest", "name", NAME),
    (
        "SuiteRequest",
        "runs",
        Bound::Items {
            min: 1,
            max: MAX_SUITE_RUNS,
        },
    ),
    ("SuiteEntryRequest", "name", NAME),
];

impl Bound {
    /// The JSON Schema keywords of the bound.
    fn keywords(self) -> Value {
        match self {
            Self::Number {
                min,
                max,
                exclusive_min: false,
            } => json!({"minimum": min, "maximum": max}),
            Self::Number {
                min,
                max,
                exclusive_min: true,
            } => json!({"exclusiveMinimum": min, "maximum": max}),
            Self::Integer { min, max } => json!({"minimum": min, "maximum": max}),
            Self::Text { min, max } => {
                json!({"minLength": min, "maxLength": max, "pattern": NO_CONTROL_PATTERN})
            }
            Self::Items { min, max } => json!({"minItems": min, "maxItems": max}),
            Self::Keys(names) => json!({"propertyNames": {"enum": names}}),
            Self::OneOf(names) => json!({"enum": names}),
        }
    }
}

/// Write [`BOUNDS`] into the OpenAPI document `doc` (JSON); returns how
/// many properties each entry reached, in [`BOUNDS`] order.
pub fn document(doc: &mut Value) -> Vec<usize> {
    BOUNDS
        .iter()
        .map(|(schema, property, bound)| {
            doc.pointer_mut(&format!("/components/schemas/{schema}"))
                .map_or(0, |s| apply(s, property, &bound.keywords()))
        })
        .collect()
}

/// One bounded query parameter of a `GET` operation: its bound (an
/// [`Bound::Integer`] or a [`Bound::Text`]) and its default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueryParam {
    /// The operation's path, as in its `#[utoipa::path]` (`/runs`).
    pub path: &'static str,
    /// The parameter.
    pub name: &'static str,
    /// What it may be.
    pub bound: Bound,
    /// Its value when absent (integers).
    pub default: Option<u64>,
}

/// Highest page number a paged list accepts (beyond any store's size).
pub const MAX_PAGE: u64 = 1_000_000_000;

const fn page(path: &'static str) -> QueryParam {
    QueryParam {
        path,
        name: "page",
        bound: Bound::Integer {
            min: 1,
            max: MAX_PAGE,
        },
        default: Some(1),
    }
}

const fn per_page(path: &'static str, default: u64, max: u64) -> QueryParam {
    QueryParam {
        path,
        name: "per_page",
        bound: Bound::Integer { min: 1, max },
        default: Some(default),
    }
}

/// `GET /runs?page`.
pub const RUNS_PAGE: QueryParam = page("/runs");
/// `GET /runs?per_page`.
pub const RUNS_PER_PAGE: QueryParam = per_page("/runs", 20, 200);
/// `GET /runs?bench`.
pub const RUNS_BENCH: QueryParam = QueryParam {
    path: "/runs",
    name: "bench",
    bound: NAME,
    default: None,
};
/// `GET /runs?profile`.
pub const RUNS_PROFILE: QueryParam = QueryParam {
    path: "/runs",
    name: "profile",
    bound: NAME,
    default: None,
};
/// `GET /runs/{id}/events?page`.
pub const EVENTS_PAGE: QueryParam = page("/runs/{id}/events");
/// `GET /runs/{id}/events?per_page`.
pub const EVENTS_PER_PAGE: QueryParam =
    per_page("/runs/{id}/events", 100, crate::record::MAX_EVENTS_PER_PAGE);
/// `GET /suites?page`.
pub const SUITES_PAGE: QueryParam = page("/suites");
/// `GET /suites?per_page`.
pub const SUITES_PER_PAGE: QueryParam = per_page("/suites", 20, 100);
/// `GET /events?decimate`: every N-th sample.
pub const SSE_DECIMATE: QueryParam = QueryParam {
    path: "/events",
    name: "decimate",
    bound: Bound::Integer {
        min: 1,
        max: 1_000_000,
    },
    default: Some(10),
};
/// `GET /events?max_events` (absent: the stream never ends by count).
pub const SSE_MAX_EVENTS: QueryParam = QueryParam {
    path: "/events",
    name: "max_events",
    bound: Bound::Integer {
        min: 1,
        max: 1_000_000,
    },
    default: Some(u64::MAX),
};

/// Every bounded query parameter.
pub const QUERY_PARAMS: &[QueryParam] = &[
    RUNS_PAGE,
    RUNS_PER_PAGE,
    RUNS_BENCH,
    RUNS_PROFILE,
    EVENTS_PAGE,
    EVENTS_PER_PAGE,
    SUITES_PAGE,
    SUITES_PER_PAGE,
    SSE_DECIMATE,
    SSE_MAX_EVENTS,
];

/// Write [`QUERY_PARAMS`] into the `GET` operations of `doc`; returns how
/// many parameters each entry reached, in [`QUERY_PARAMS`] order.
pub fn document_query(doc: &mut Value) -> Vec<usize> {
    QUERY_PARAMS
        .iter()
        .map(|q| {
            let Some(Value::Object(paths)) = doc.get_mut("paths") else {
                return 0;
            };
            let mut reached = 0;
            for (path, item) in paths.iter_mut() {
                if !matches!(path.strip_suffix(q.path), Some("" | "/api/v1")) {
                    continue;
                }
                let Some(Value::Array(params)) = item.pointer_mut("/get/parameters") else {
                    continue;
                };
                for p in params
                    .iter_mut()
                    .filter(|p| p["name"] == q.name && p["in"] == "query")
                {
                    let mut keywords = q.bound.keywords();
                    if let (Some(d), Some(k)) = (q.default, keywords.as_object_mut())
                        && d != u64::MAX
                    {
                        k.insert("default".into(), json!(d));
                    }
                    if let (Some(schema), Some(k)) = (
                        p.get_mut("schema").and_then(Value::as_object_mut),
                        keywords.as_object(),
                    ) {
                        schema.extend(k.iter().map(|(k, v)| (k.clone(), v.clone())));
                        reached += 1;
                    }
                }
            }
            reached
        })
        .collect()
}

/// Put `keywords` on every `property` of `schema` and of its `oneOf` /
/// `allOf` / `anyOf` members; how many it reached.
fn apply(schema: &mut Value, property: &str, keywords: &Value) -> usize {
    let mut reached = 0;
    if let Some(p) = schema.pointer_mut(&format!("/properties/{property}"))
        && let (Some(p), Some(k)) = (p.as_object_mut(), keywords.as_object())
    {
        p.extend(k.iter().map(|(k, v)| (k.clone(), v.clone())));
        reached += 1;
    }
    for composite in ["oneOf", "allOf", "anyOf"] {
        if let Some(Value::Array(members)) = schema.get_mut(composite) {
            reached += members
                .iter_mut()
                .map(|m| apply(m, property, keywords))
                .sum::<usize>();
        }
    }
    reached
}

/// A name given in a request ([`NAME`]), or the refusal naming `field`.
pub fn check_name(field: &str, value: &str) -> Result<(), super::error::ApiError> {
    check_text(field, value, NAME)
}

/// `value` within the text bound `bound`, or the refusal naming `field`.
pub fn check_text(field: &str, value: &str, bound: Bound) -> Result<(), super::error::ApiError> {
    let Bound::Text { min, max } = bound else {
        return Ok(());
    };
    let chars = value.chars().count();
    if chars < min || chars > max {
        return Err(super::error::ApiError::validation(
            field,
            format!("must be {min} to {max} characters"),
        ));
    }
    if value.chars().any(char::is_control) {
        return Err(super::error::ApiError::validation(
            field,
            "must not contain control characters",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every entry of [`BOUNDS`] reaches a property of the document (a
    /// renamed field or schema fails here, not silently).
    #[test]
    fn every_bound_reaches_the_document() {
        let (_, openapi) = super::super::api_parts();
        let mut doc = serde_json::to_value(&openapi).expect("document");
        for ((schema, property, _), reached) in BOUNDS.iter().zip(document(&mut doc)) {
            assert!(reached > 0, "{schema}.{property} is not in the document");
        }
        let holder = &doc["components"]["schemas"]["LeaseRequest"]["properties"]["holder"];
        assert_eq!(holder["pattern"], NO_CONTROL_PATTERN, "{holder}");
        assert_eq!(holder["maxLength"], MAX_NAME_CHARS);
    }

    /// Every query bound reaches its parameter in the document.
    #[test]
    fn every_query_bound_reaches_the_document() {
        let (_, openapi) = super::super::api_parts();
        let mut doc = serde_json::to_value(&openapi).expect("document");
        for (q, reached) in QUERY_PARAMS.iter().zip(document_query(&mut doc)) {
            assert!(
                reached > 0,
                "GET {}?{} is not in the document",
                q.path,
                q.name
            );
        }
        let per_page = doc["paths"]
            .as_object()
            .and_then(|p| p.iter().find(|(k, _)| k.ends_with("/runs")))
            .map(|(_, v)| v["get"]["parameters"].clone())
            .expect("GET /runs");
        let per_page = per_page
            .as_array()
            .and_then(|ps| ps.iter().find(|p| p["name"] == "per_page"))
            .expect("per_page");
        assert_eq!(per_page["schema"]["maximum"], 200, "{per_page}");
        assert_eq!(per_page["schema"]["default"], 20, "{per_page}");
    }

    #[test]
    fn names_are_refused_beyond_their_bound() {
        assert!(check_name("holder", "alice").is_ok());
        assert!(check_name("holder", "").is_err());
        assert!(check_name("holder", &"x".repeat(MAX_NAME_CHARS + 1)).is_err());
        assert!(check_name("holder", "a\u{7}b").is_err());
        assert!(check_name("holder", "a\u{85}b").is_err());
    }
}
