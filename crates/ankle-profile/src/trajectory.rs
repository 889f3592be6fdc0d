//! Trajectory specs of the command line: `sine:AMPLITUDE_DEG:OMEGA_RAD_S`,
//! `step:FROM_DEG:TO_DEG:AT_S`, `ramp:FROM_DEG:TO_DEG:RATE_DEG_S`,
//! `chirp:AMPLITUDE_DEG:F0_HZ:F1_HZ`, turned into the protocol's
//! [`Trajectory`] with a run length.

use ankle_protocol::Trajectory;

/// Longest run a trajectory may ask for, s (24 h).
pub const MAX_DURATION_S: f64 = 86_400.0;

/// Why a trajectory spec was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("trajectory `{spec}`: {reason}")]
pub struct TrajectoryError {
    /// The spec as given.
    pub spec: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A parametric reference θd(t), as named on the command line. It
/// serialises tagged by `kind` (`{"kind":"sine","amplitude_deg":…}`), the
/// shape of the daemon's run request without its `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrajectorySpec {
    /// θd = offset + amplitude · sin(ω t); `sine:AMPLITUDE_DEG:OMEGA_RAD_S[:OFFSET_DEG]`.
    Sine {
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Angular frequency ω, rad/s.
        omega_rad_s: f64,
        /// Offset, degrees (0 unless given).
        offset_deg: f64,
    },
    /// θd = from before `at`, to afterwards; `step:FROM_DEG:TO_DEG:AT_S`.
    Step {
        /// Angle before the step, degrees.
        from_deg: f64,
        /// Angle after the step, degrees.
        to_deg: f64,
        /// Time of the step, s.
        at_s: f64,
    },
    /// θd moves from `from` to `to` at `rate`, then holds; `ramp:FROM_DEG:TO_DEG:RATE_DEG_S`.
    Ramp {
        /// Start angle, degrees.
        from_deg: f64,
        /// End angle, degrees.
        to_deg: f64,
        /// Rate magnitude, degrees per second.
        rate_deg_s: f64,
    },
    /// Linear chirp from f0 to f1 over the run; `chirp:AMPLITUDE_DEG:F0_HZ:F1_HZ`.
    Chirp {
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Start frequency, Hz.
        f0_hz: f64,
        /// End frequency, Hz.
        f1_hz: f64,
    },
}

impl TrajectorySpec {
    /// Parses `kind:a:b[:c]` (see the type's variants).
    pub fn parse(spec: &str) -> Result<Self, TrajectoryError> {
        let fail = |reason: String| TrajectoryError {
            spec: spec.to_owned(),
            reason,
        };
        let mut parts = spec.trim().split(':');
        let kind = parts.next().unwrap_or_default().to_ascii_lowercase();
        let numbers = parts
            .map(|p| {
                p.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| fail(format!("`{p}` is not a finite number")))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        let parsed = match (kind.as_str(), numbers.as_slice()) {
            ("sine", &[amplitude_deg, omega_rad_s]) => TrajectorySpec::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg: 0.0,
            },
            ("sine", &[amplitude_deg, omega_rad_s, offset_deg]) => TrajectorySpec::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg,
            },
            ("step", &[from_deg, to_deg, at_s]) => TrajectorySpec::Step {
                from_deg,
                to_deg,
                at_s,
            },
            ("ramp", &[from_deg, to_deg, rate_deg_s]) => TrajectorySpec::Ramp {
                from_deg,
                to_deg,
                rate_deg_s,
            },
            ("chirp", &[amplitude_deg, f0_hz, f1_hz]) => TrajectorySpec::Chirp {
                amplitude_deg,
                f0_hz,
                f1_hz,
            },
            ("sine" | "step" | "ramp" | "chirp", _) => {
                return Err(fail(format!(
                    "wrong number of fields for `{kind}` (expected {})",
                    Self::usage(&kind)
                )));
            }
            _ => {
                return Err(fail(format!(
                    "unknown kind `{kind}` (expected sine, step, ramp or chirp)"
                )));
            }
        };
        parsed.check().map_err(fail)?;
        Ok(parsed)
    }

    fn usage(kind: &str) -> &'static str {
        match kind {
            "sine" => "sine:AMPLITUDE_DEG:OMEGA_RAD_S[:OFFSET_DEG]",
            "step" => "step:FROM_DEG:TO_DEG:AT_S",
            "ramp" => "ramp:FROM_DEG:TO_DEG:RATE_DEG_S",
            _ => "chirp:AMPLITUDE_DEG:F0_HZ:F1_HZ",
        }
    }

    fn check(&self) -> Result<(), String> {
        let (lo, hi) = self.angle_range_deg();
        if lo < -90.0 || hi > 90.0 {
            return Err(format!("reaches [{lo}, {hi}] degrees, beyond ±90"));
        }
        match *self {
            TrajectorySpec::Sine { omega_rad_s, .. } if omega_rad_s < 0.0 => {
                Err("omega_rad_s must be >= 0".to_owned())
            }
            TrajectorySpec::Step { at_s, .. } if at_s < 0.0 => Err("at_s must be >= 0".to_owned()),
            TrajectorySpec::Ramp { rate_deg_s, .. } if rate_deg_s <= 0.0 => {
                Err("rate_deg_s must be > 0".to_owned())
            }
            TrajectorySpec::Chirp { f0_hz, f1_hz, .. } if f0_hz < 0.0 || f1_hz < 0.0 => {
                Err("f0_hz and f1_hz must be >= 0".to_owned())
            }
            _ => Ok(()),
        }
    }

    /// Lowest and highest desired angle the trajectory reaches, degrees.
    pub fn angle_range_deg(&self) -> (f64, f64) {
        match *self {
            TrajectorySpec::Sine {
                amplitude_deg,
                offset_deg,
                ..
            } => (
                offset_deg - amplitude_deg.abs(),
                offset_deg + amplitude_deg.abs(),
            ),
            TrajectorySpec::Step {
                from_deg, to_deg, ..
            }
            | TrajectorySpec::Ramp {
                from_deg, to_deg, ..
            } => (from_deg.min(to_deg), from_deg.max(to_deg)),
            TrajectorySpec::Chirp { amplitude_deg, .. } => {
                (-amplitude_deg.abs(), amplitude_deg.abs())
            }
        }
    }

    /// The protocol's trajectory for a run of `duration_s` seconds
    /// (0 < duration ≤ 24 h).
    pub fn to_trajectory(&self, duration_s: f64) -> Result<Trajectory, TrajectoryError> {
        if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
            return Err(TrajectoryError {
                spec: self.to_string(),
                reason: format!("duration {duration_s} s out of range (0, {MAX_DURATION_S}]"),
            });
        }
        let d = duration_s as f32;
        Ok(match *self {
            TrajectorySpec::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg,
            } => Trajectory::Sine {
                amplitude_deg: amplitude_deg as f32,
                omega_rad_s: omega_rad_s as f32,
                offset_deg: offset_deg as f32,
                duration_s: d,
            },
            TrajectorySpec::Step {
                from_deg,
                to_deg,
                at_s,
            } => Trajectory::Step {
                from_deg: from_deg as f32,
                to_deg: to_deg as f32,
                at_s: at_s as f32,
                duration_s: d,
            },
            TrajectorySpec::Ramp {
                from_deg,
                to_deg,
                rate_deg_s,
            } => Trajectory::Ramp {
                from_deg: from_deg as f32,
                to_deg: to_deg as f32,
                rate_deg_s: rate_deg_s as f32,
                duration_s: d,
            },
            TrajectorySpec::Chirp {
                amplitude_deg,
                f0_hz,
                f1_hz,
            } => Trajectory::Chirp {
                amplitude_deg: amplitude_deg as f32,
                f0_hz: f0_hz as f32,
                f1_hz: f1_hz as f32,
                duration_s: d,
            },
        })
    }
}

impl std::str::FromStr for TrajectorySpec {
    type Err = TrajectoryError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl std::fmt::Display for TrajectorySpec {
    /// The spec in the form `parse` reads.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            TrajectorySpec::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg,
            } => {
                write!(f, "sine:{amplitude_deg}:{omega_rad_s}")?;
                if offset_deg != 0.0 {
                    write!(f, ":{offset_deg}")?;
                }
                Ok(())
            }
            TrajectorySpec::Step {
                from_deg,
                to_deg,
                at_s,
            } => write!(f, "step:{from_deg}:{to_deg}:{at_s}"),
            TrajectorySpec::Ramp {
                from_deg,
                to_deg,
                rate_deg_s,
            } => write!(f, "ramp:{from_deg}:{to_deg}:{rate_deg_s}"),
            TrajectorySpec::Chirp {
                amplitude_deg,
                f0_hz,
                f1_hz,
            } => write!(f, "chirp:{amplitude_deg}:{f0_hz}:{f1_hz}"),
        }
    }
}
