//! Errors of profile and trajectory loading: each names the file (or
//! spec), the key and the reason.

use serde::de::DeserializeOwned;

/// Why a bench profile could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("{file}: cannot read the profile: {source}")]
    Read {
        /// Path of the file.
        file: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The directory could not be listed.
    #[error("{dir}: cannot list the profiles: {source}")]
    ListDir {
        /// Path of the directory.
        dir: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A key is unknown, missing, of the wrong type, or out of range, or the
    /// TOML itself is malformed (then `key` is the dotted path reached, or
    /// `(document)`).
    #[error("{file}: key `{key}`: {reason}")]
    Invalid {
        /// Path (or name) of the file.
        file: String,
        /// Dotted key, e.g. `ankle.load_mass_kg`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A gain set name other than `experiment` or `simulation`.
    #[error("unknown gain set `{0}` (expected `experiment` or `simulation`)")]
    UnknownGainSet(String),
    /// A controller name other than `paper` or `model`.
    #[error("unknown controller `{0}` (expected `paper` or `model`)")]
    UnknownController(String),
}

impl ProfileError {
    /// The offending key, for `Invalid`.
    pub fn key(&self) -> Option<&str> {
        match self {
            ProfileError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }
}

/// Deserialises TOML with the dotted path of the failing key in the error.
pub(crate) fn deserialize_toml<T: DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, ProfileError> {
    let invalid = |key: String, reason: String| ProfileError::Invalid {
        file: file.to_owned(),
        key,
        reason,
    };
    let deserializer = toml::Deserializer::parse(text)
        .map_err(|e| invalid("(document)".to_owned(), describe(text, &e)))?;
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.inner();
        let key = key_of(&path, inner.message());
        invalid(key, describe(text, inner))
    })
}

/// The dotted key an error is about: serde reports a missing or unknown
/// field by name inside the table whose path we have.
fn key_of(path: &str, message: &str) -> String {
    let table = if path == "." { "" } else { path };
    let field = ["missing field `", "unknown field `"]
        .iter()
        .find_map(|prefix| message.strip_prefix(prefix))
        .and_then(|rest| rest.split('`').next());
    match field {
        // An unknown field's path may already end with its name.
        Some(name) if table.rsplit('.').next() == Some(name) => table.to_owned(),
        Some(name) if table.is_empty() => name.to_owned(),
        Some(name) => format!("{table}.{name}"),
        None if table.is_empty() => "(document)".to_owned(),
        None => table.to_owned(),
    }
}

/// The parser's message with the line it points at.
fn describe(text: &str, error: &toml::de::Error) -> String {
    let message = error.message().trim();
    match error.span() {
        Some(span) => {
            let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
            format!("{message} (line {line})")
        }
        None => message.to_owned(),
    }
}
