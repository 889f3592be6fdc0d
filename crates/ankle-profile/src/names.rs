//! The names a profile, the command line and the API give the protocol's
//! [`Mode`] and [`ControllerKind`]: `"s-pma"`, `"d-pma"`, `"multi-pma"`;
//! `"paper"`, `"model"`.
//!
//! The host crates hold the wire types themselves (one type per meaning);
//! this module is the one place their spelling outside the wire is given.
//! Every `match` here is exhaustive, so a new variant in the protocol does
//! not compile until it has a name.

use ankle_protocol::{ControllerKind, Mode};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serializer};

use crate::error::ProfileError;

/// The mode names, in the protocol's variant order.
pub const MODE_NAMES: [&str; 3] = ["s-pma", "d-pma", "multi-pma"];

/// The control-law names, in the protocol's variant order.
pub const CONTROLLER_NAMES: [&str; 2] = ["paper", "model"];

/// The profile's name of a mode: `"s-pma"`, `"d-pma"` or `"multi-pma"`.
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::SPma => MODE_NAMES[0],
        Mode::DPma => MODE_NAMES[1],
        Mode::MultiPma => MODE_NAMES[2],
    }
}

/// The mode of a profile name (`None` for any other string).
pub fn mode_from_name(name: &str) -> Option<Mode> {
    [Mode::SPma, Mode::DPma, Mode::MultiPma]
        .into_iter()
        .find(|m| mode_name(*m) == name)
}

/// The name of a control law: `"paper"` (PID + 20 Hz PWM + force-matching
/// recruitment, docs/model.md §3.1–3.4) or `"model"` (the model-based law,
/// §3.5).
pub fn controller_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Paper => CONTROLLER_NAMES[0],
        ControllerKind::ModelBased => CONTROLLER_NAMES[1],
    }
}

/// The control law of a name, as the command line and the API give it.
pub fn parse_controller(name: &str) -> Result<ControllerKind, ProfileError> {
    [ControllerKind::Paper, ControllerKind::ModelBased]
        .into_iter()
        .find(|k| controller_name(*k) == name)
        .ok_or_else(|| ProfileError::UnknownController(name.to_owned()))
}

/// `#[serde(with = "ankle_profile::mode_serde")]`: a [`Mode`] by its
/// profile name.
pub mod mode_serde {
    use super::*;

    /// Writes the mode's name.
    pub fn serialize<S: Serializer>(mode: &Mode, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(mode_name(*mode))
    }

    /// Reads a mode name; any other string is serde's "unknown variant".
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Mode, D::Error> {
        let name = String::deserialize(deserializer)?;
        mode_from_name(&name).ok_or_else(|| D::Error::unknown_variant(&name, &MODE_NAMES))
    }
}

/// `#[serde(with = "ankle_profile::controller_serde")]`: a
/// [`ControllerKind`] by its name.
pub mod controller_serde {
    use super::*;

    /// Writes the law's name.
    pub fn serialize<S: Serializer>(
        kind: &ControllerKind,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(controller_name(*kind))
    }

    /// Reads a law name; any other string is serde's "unknown variant".
    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<ControllerKind, D::Error> {
        let name = String::deserialize(deserializer)?;
        parse_controller(&name).map_err(|_| D::Error::unknown_variant(&name, &CONTROLLER_NAMES))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_reads_back_as_its_variant() {
        for mode in [Mode::SPma, Mode::DPma, Mode::MultiPma] {
            assert_eq!(mode_from_name(mode_name(mode)), Some(mode));
        }
        for kind in [ControllerKind::Paper, ControllerKind::ModelBased] {
            assert_eq!(parse_controller(controller_name(kind)).ok(), Some(kind));
        }
        assert_eq!(mode_from_name("MultiPma"), None);
        assert!(parse_controller("pid").is_err());
    }
}
