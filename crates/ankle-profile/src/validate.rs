//! Range checks that name the file, the key and the reason.

use crate::error::ProfileError;

/// Checks values of one file.
#[derive(Debug)]
pub(crate) struct Checker<'a> {
    file: &'a str,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(file: &'a str) -> Self {
        Self { file }
    }

    /// Fails with `reason` unless `ok`.
    pub(crate) fn require(
        &self,
        key: &str,
        value: &str,
        ok: bool,
        reason: &str,
    ) -> Result<(), ProfileError> {
        if ok {
            Ok(())
        } else {
            Err(ProfileError::Invalid {
                file: self.file.to_owned(),
                key: key.to_owned(),
                reason: format!("{value}: {reason}"),
            })
        }
    }

    /// `value` must be finite.
    pub(crate) fn finite(&self, key: &str, value: f64) -> Result<(), ProfileError> {
        self.require(
            key,
            &value.to_string(),
            value.is_finite(),
            "must be a finite number",
        )
    }

    /// `value` must lie in [min, max].
    pub(crate) fn range(
        &self,
        key: &str,
        value: f64,
        min: f64,
        max: f64,
    ) -> Result<(), ProfileError> {
        let ok = value.is_finite() && value >= min && value <= max;
        self.require(
            key,
            &value.to_string(),
            ok,
            &format!("out of range [{min}, {max}]"),
        )
    }

    /// `value` must lie in (min, max].
    pub(crate) fn range_open_low(
        &self,
        key: &str,
        value: f64,
        min: f64,
        max: f64,
    ) -> Result<(), ProfileError> {
        let ok = value.is_finite() && value > min && value <= max;
        self.require(
            key,
            &value.to_string(),
            ok,
            &format!("out of range ({min}, {max}]"),
        )
    }

    /// `value` must lie in (min, max).
    pub(crate) fn range_open(
        &self,
        key: &str,
        value: f64,
        min: f64,
        max: f64,
    ) -> Result<(), ProfileError> {
        let ok = value.is_finite() && value > min && value < max;
        self.require(
            key,
            &value.to_string(),
            ok,
            &format!("out of range ({min}, {max})"),
        )
    }

    /// Integer `value` must lie in [min, max].
    pub(crate) fn range_u(
        &self,
        key: &str,
        value: u64,
        min: u64,
        max: u64,
    ) -> Result<(), ProfileError> {
        let ok = (min..=max).contains(&value);
        self.require(
            key,
            &value.to_string(),
            ok,
            &format!("out of range [{min}, {max}]"),
        )
    }
}
