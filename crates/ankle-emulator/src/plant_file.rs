//! A plant file (`serve --plant FILE.toml`, `ankle-daemon --emulate-plant`,
//! the TOML `calibrate --out` writes): profile keys of the plant's sections
//! that override a bench profile inside the emulator only.
//!
//! The file uses the profile's own names and units: `[pma]`, `[pma.force]`,
//! `[valve]`, `[air]`, `[ankle]`, `[sensors]`, `[physics]`. Every key is
//! optional; a key the profile does not know, a section outside the plant
//! or a value out of the profile's range is refused with the file and the
//! dotted key. The overrides are applied by merging the file into the
//! profile's TOML and loading the result as strictly as a profile.

use std::path::Path;

use ankle_profile::{BenchProfile, ProfileError};

/// The sections a plant file may set.
pub const PLANT_SECTIONS: [&str; 6] = ["pma", "valve", "air", "ankle", "sensors", "physics"];

/// Why a plant file was refused.
#[derive(Debug, thiserror::Error)]
pub enum PlantFileError {
    /// The file could not be read.
    #[error("reading plant file {file}: {source}")]
    Read {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not TOML.
    #[error("plant file {file}: not TOML: {reason}")]
    Syntax {
        /// The file.
        file: String,
        /// The parser's message.
        reason: String,
    },
    /// A section or key the plant file may not set.
    #[error("plant file {file}: `{key}`: {reason}")]
    Key {
        /// The file.
        file: String,
        /// The dotted key.
        key: String,
        /// Why.
        reason: String,
    },
    /// The merged profile does not validate (names the key and range).
    #[error(transparent)]
    Profile(#[from] ProfileError),
}

/// A parsed plant file.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFile {
    file: String,
    table: toml::Table,
}

impl PlantFile {
    /// Reads and parses `path` (the keys are checked against a profile by
    /// [`PlantFile::apply`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PlantFileError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| PlantFileError::Read {
            file: file.clone(),
            source,
        })?;
        Self::parse(&file, &text)
    }

    /// Parses plant-file text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Self, PlantFileError> {
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| PlantFileError::Syntax {
                    file: file.to_owned(),
                    reason: e.message().to_owned(),
                })?;
        for (section, value) in &table {
            if !PLANT_SECTIONS.contains(&section.as_str()) {
                return Err(PlantFileError::Key {
                    file: file.to_owned(),
                    key: section.clone(),
                    reason: format!(
                        "not a plant section (allowed: {})",
                        PLANT_SECTIONS.join(", ")
                    ),
                });
            }
            if !value.is_table() {
                return Err(PlantFileError::Key {
                    file: file.to_owned(),
                    key: section.clone(),
                    reason: "must be a table".to_owned(),
                });
            }
        }
        Ok(Self {
            file: file.to_owned(),
            table,
        })
    }

    /// A plant file from dotted keys and values (`("valve.dead_time_ms", 8.0)`),
    /// as `calibrate --out` writes it.
    pub fn from_values<'a>(
        file: &str,
        values: impl IntoIterator<Item = (&'a str, f64)>,
    ) -> Result<Self, PlantFileError> {
        let mut table = toml::Table::new();
        for (key, value) in values {
            let mut parts: Vec<&str> = key.split('.').collect();
            let leaf = parts.pop().unwrap_or_default();
            let mut node = &mut table;
            for part in parts {
                node = node
                    .entry(part.to_owned())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .ok_or_else(|| PlantFileError::Key {
                        file: file.to_owned(),
                        key: key.to_owned(),
                        reason: "a value where a table is needed".to_owned(),
                    })?;
            }
            node.insert(leaf.to_owned(), toml::Value::Float(value));
        }
        Self::parse(file, &toml::to_string(&table).unwrap_or_default())
    }

    /// The file's name, as given.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Whether the file sets `section.key` (e.g. `ankle.load_mass_kg`).
    pub fn sets(&self, dotted: &str) -> bool {
        let mut node = &self.table;
        let mut parts = dotted.split('.').peekable();
        while let Some(part) = parts.next() {
            match node.get(part) {
                Some(toml::Value::Table(t)) if parts.peek().is_some() => node = t,
                Some(_) if parts.peek().is_none() => return true,
                _ => return false,
            }
        }
        false
    }

    /// The file as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }

    /// `profile` with this file's keys over its own, loaded as strictly as
    /// a profile file (unknown keys and out-of-range values name this file).
    pub fn apply(&self, profile: &BenchProfile) -> Result<BenchProfile, PlantFileError> {
        let mut merged = toml::Table::try_from(profile).map_err(|e| PlantFileError::Syntax {
            file: profile.name().to_owned(),
            reason: e.to_string(),
        })?;
        merge(&mut merged, &self.table, "", &self.file)?;
        let text = toml::to_string(&merged).map_err(|e| PlantFileError::Syntax {
            file: self.file.clone(),
            reason: e.to_string(),
        })?;
        let mut out = BenchProfile::from_toml_str(&self.file, &text)?;
        out.set_name(profile.name());
        Ok(out)
    }
}

fn merge(
    into: &mut toml::Table,
    from: &toml::Table,
    prefix: &str,
    file: &str,
) -> Result<(), PlantFileError> {
    for (key, value) in from {
        let dotted = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (into.get_mut(key), value) {
            (Some(toml::Value::Table(target)), toml::Value::Table(source)) => {
                merge(target, source, &dotted, file)?;
            }
            (Some(toml::Value::Table(_)), _) => {
                return Err(PlantFileError::Key {
                    file: file.to_owned(),
                    key: dotted,
                    reason: "must be a table".to_owned(),
                });
            }
            (Some(slot), _) => {
                // Integers are accepted where the profile holds a float.
                *slot = match (&*slot, value) {
                    (toml::Value::Float(_), toml::Value::Integer(i)) => {
                        toml::Value::Float(*i as f64)
                    }
                    _ => value.clone(),
                };
            }
            (None, _) => {
                return Err(PlantFileError::Key {
                    file: file.to_owned(),
                    key: dotted,
                    reason: "unknown key (the plant file takes the profile's keys)".to_owned(),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> BenchProfile {
        BenchProfile::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../bench-configs/multi-pma-4.toml"
        ))
        .expect("profile")
    }

    #[test]
    fn overrides_keys_and_keeps_the_rest() {
        let file = PlantFile::parse(
            "true.toml",
            "[valve]\ndead_time_ms = 8\n[pma]\nforce_scale = 0.9\n",
        )
        .expect("parse");
        let base = profile();
        let merged = file.apply(&base).expect("apply");
        assert_eq!(merged.valve.dead_time_ms, 8.0);
        assert_eq!(merged.pma.force_scale, 0.9);
        assert_eq!(merged.ankle, base.ankle);
        assert_eq!(merged.name(), base.name());
        assert!(file.sets("valve.dead_time_ms"));
        assert!(!file.sets("ankle.load_mass_kg"));
    }

    #[test]
    fn refuses_unknown_keys_sections_and_ranges() {
        let base = profile();
        let unknown = PlantFile::parse("p.toml", "[valve]\ndead_tim_ms = 8\n")
            .expect("parse")
            .apply(&base)
            .expect_err("unknown key");
        assert!(
            unknown.to_string().contains("valve.dead_tim_ms"),
            "{unknown}"
        );
        let section =
            PlantFile::parse("p.toml", "[control]\ncontrol_period_us = 1\n").expect_err("section");
        assert!(section.to_string().contains("`control`"), "{section}");
        let range = PlantFile::parse("p.toml", "[valve]\ndead_time_ms = -1\n")
            .expect("parse")
            .apply(&base)
            .expect_err("range");
        assert!(range.to_string().contains("valve.dead_time_ms"), "{range}");
    }

    #[test]
    fn from_values_round_trips() {
        let file = PlantFile::from_values(
            "out.toml",
            [("valve.dead_time_ms", 6.5), ("pma.force_scale", 0.95)],
        )
        .expect("values");
        let again = PlantFile::parse("out.toml", &file.to_toml_string()).expect("parse");
        assert_eq!(file, again);
        let merged = file.apply(&profile()).expect("apply");
        assert_eq!(merged.valve.dead_time_ms, 6.5);
    }
}
