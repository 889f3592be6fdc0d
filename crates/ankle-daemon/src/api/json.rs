//! JSON request bodies: syntax and duplicate keys (400), then the shape of
//! the request type with the offending field named (422).

use std::collections::HashSet;
use std::fmt;

use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};

use super::error::ApiError;

/// Parse a JSON request body: not JSON → 400; an object naming a key twice
/// → 400; JSON that does not fit `T` (unknown field, missing field, wrong
/// type) → 422 naming the field.
pub fn parse_json<T: DeserializeOwned>(body: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(body);
    match de::Deserialize::deserialize(&mut de).and_then(|Unique| de.end()) {
        Ok(()) => {}
        Err(e) if e.is_data() => return Err(ApiError::DuplicateKey(e.to_string())),
        Err(e) => return Err(ApiError::MalformedJson(e.to_string())),
    }
    let mut value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    integral_numbers_as_integers(&mut value);
    serde_path_to_error::deserialize(value.clone()).map_err(|e| {
        let path = e.path().to_string();
        let message = e.inner().to_string();
        let field = field_of(&path, &message, &value);
        let field = inside_tagged(&value, &field, &message).unwrap_or(field);
        ApiError::validation(field, message)
    })
}

/// JSON Schema's `integer` is any number with a zero fractional part
/// (`972434.0` is one): such numbers become JSON integers before the body is
/// read into its type, so an integer field (`u64`) takes what the OpenAPI
/// document allows. A number field (`f64`) gets the same value either way.
fn integral_numbers_as_integers(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            if let Some(f) = n.as_f64().filter(|f| f.fract() == 0.0) {
                // Exactly representable: the integer is the same value.
                if (0.0..18_446_744_073_709_551_616.0).contains(&f) {
                    *n = serde_json::Number::from(f as u64);
                } else if (-9_223_372_036_854_775_808.0..0.0).contains(&f) {
                    *n = serde_json::Number::from(f as i64);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(integral_numbers_as_integers),
        serde_json::Value::Object(map) => map.values_mut().for_each(integral_numbers_as_integers),
        _ => {}
    }
}

/// Any JSON value whose objects name each key once (serde_json's own
/// `Value` keeps the last of duplicates, which would hide the first).
struct Unique;

impl<'de> de::Deserialize<'de> for Unique {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueVisitor)
    }
}

struct UniqueVisitor;

impl<'de> Visitor<'de> for UniqueVisitor {
    type Value = Unique;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_str<E>(self, _: &str) -> Result<Unique, E> {
        Ok(Unique)
    }
    fn visit_unit<E>(self) -> Result<Unique, E> {
        Ok(Unique)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Unique, A::Error> {
        while seq.next_element::<Unique>()?.is_some() {}
        Ok(Unique)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Unique, A::Error> {
        let mut keys = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !keys.insert(key.clone()) {
                let shown: String = key.chars().take(64).collect();
                return Err(de::Error::custom(format!("duplicate key `{shown}`")));
            }
            map.next_value::<Unique>()?;
        }
        Ok(Unique)
    }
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
/// `unknown variant` of a `kind` tag — not of a plain string enum such as
/// `gains` or `controller`, whose path already names the field).
fn field_of(path: &str, message: &str, value: &serde_json::Value) -> String {
    let base = if path == "." { "" } else { path };
    let tagged = base
        .split('.')
        .filter(|k| !k.is_empty())
        .try_fold(value, |v, key| v.get(key))
        .is_some_and(serde_json::Value::is_object);
    let named = ["unknown field `", "missing field `"]
        .iter()
        .find_map(|prefix| {
            let rest = message.strip_prefix(prefix)?;
            rest.split('`').next().map(str::to_owned)
        })
        .or_else(|| (tagged && message.starts_with("unknown variant")).then(|| "kind".to_owned()));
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
    use crate::record::RunRequest;

    fn err(body: &str) -> ApiError {
        match parse_json::<RunRequest>(body.as_bytes()) {
            Ok(r) => panic!("parsed {r:?}"),
            Err(e) => e,
        }
    }

    fn field(body: &str) -> Option<String> {
        err(body).body().field
    }

    /// `972434.0` is an integer to JSON Schema: an integer field takes it;
    /// `1.5` it refuses, naming the field.
    #[test]
    fn integral_floats_are_integers() {
        let r: RunRequest = parse_json(
            br#"{"profile":"x","seed":972434.0,
                 "trajectory":{"kind":"sine","amplitude_deg":20.0,"omega_rad_s":1,"duration_s":12.0}}"#,
        )
        .expect("parses");
        assert_eq!(r.seed, Some(972_434));
        assert_eq!(r.trajectory.duration_s(), 12.0);
        assert_eq!(
            field(r#"{"profile":"x","seed":1.5,"trajectory":{"kind":"sine","amplitude_deg":20,"omega_rad_s":1,"duration_s":12}}"#)
                .as_deref(),
            Some("seed")
        );
    }

    #[test]
    fn malformed_json_is_a_400() {
        assert!(matches!(err("{\"profile\": "), ApiError::MalformedJson(_)));
        assert!(matches!(err("{} trailing"), ApiError::MalformedJson(_)));
    }

    #[test]
    fn duplicate_keys_are_refused_at_any_depth() {
        assert!(matches!(
            err(r#"{"profile":"a","profile":"b"}"#),
            ApiError::DuplicateKey(_)
        ));
        assert!(matches!(
            err(r#"{"profile":"a","trajectory":{"kind":"sine","kind":"step"}}"#),
            ApiError::DuplicateKey(_)
        ));
        assert!(matches!(
            err(r#"{"limits":{"rmse_deg":{"max":1},"rmse_deg":{"max":2}}}"#),
            ApiError::DuplicateKey(_)
        ));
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
