//! The core's own reference generator: θd(t) and its first two derivatives.
//!
//! Parametric shapes are the protocol's own `Trajectory` (sine, step, ramp,
//! chirp), evaluated here; [`PointTable`] is a fixed-capacity ring buffer of piecewise-linear
//! vertices filled in chunks (the protocol's `BeginPoints` / `PointsChunk`),
//! consumed as time passes, so a table longer than [`TABLE_CAPACITY`] can be
//! streamed during the run under the flow-control window [`PointTable::window`].

use core::f32::consts::PI;

use heapless::Deque;

use ankle_protocol::{SafetyLimits, TrajPoint};

/// A table vertex: the protocol's `TrajPoint` (t in ms, angle in mdeg).
pub type TablePoint = TrajPoint;

/// Vertices a [`PointTable`] buffers at once (8 bytes each: 2 KiB of RAM).
pub const TABLE_CAPACITY: usize = 256;

/// The reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// Desired angle θd, degrees.
    pub angle_deg: f32,
    /// Desired angular velocity θ̇d, degrees per second.
    pub velocity_deg_s: f32,
    /// Desired angular acceleration θ̈d, degrees per second².
    pub accel_deg_s2: f32,
}

impl Reference {
    /// A reference standing still at `angle_deg`.
    pub const fn hold(angle_deg: f32) -> Self {
        Self {
            angle_deg,
            velocity_deg_s: 0.0,
            accel_deg_s2: 0.0,
        }
    }
}

/// Where a trajectory stands at a given time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Within its run length.
    Running,
    /// At or past its run length.
    Done,
    /// A point table ran past its last received vertex while more were due.
    Underrun,
}

fn t_s(p: &TablePoint) -> f32 {
    p.t_ms as f32 * 1e-3
}

fn angle_deg(p: &TablePoint) -> f32 {
    p.angle_mdeg as f32 * 1e-3
}

/// A piecewise-linear trajectory table streamed in chunks.
#[derive(Debug, Clone)]
pub struct PointTable {
    points: Deque<TablePoint, TABLE_CAPACITY>,
    total_points: u32,
    received: u32,
    duration_s: f32,
    last_t_ms: Option<u32>,
}

impl PointTable {
    /// An empty table that will receive `total_points` vertices and runs for
    /// `duration_s` (θd holds the last vertex after it).
    pub fn new(total_points: u32, duration_s: f32) -> Result<Self, TrajectoryError> {
        if total_points == 0 {
            return Err(TrajectoryError::EmptyTable);
        }
        check_duration(duration_s)?;
        Ok(Self {
            points: Deque::new(),
            total_points,
            received: 0,
            duration_s,
            last_t_ms: None,
        })
    }

    /// Append a chunk whose first vertex has index `offset` in the table.
    /// All or nothing: on error nothing is appended. Returns the next offset
    /// expected. Each angle must lie within `limits`' angle range.
    pub fn push_chunk(
        &mut self,
        offset: u32,
        chunk: &[TablePoint],
        limits: &SafetyLimits,
    ) -> Result<u32, TrajectoryError> {
        if offset != self.received {
            return Err(TrajectoryError::ChunkOutOfOrder {
                expected: self.received,
                got: offset,
            });
        }
        let remaining = (self.total_points - self.received) as usize;
        if chunk.len() > remaining {
            return Err(TrajectoryError::TooManyPoints {
                total_points: self.total_points,
            });
        }
        if chunk.len() > self.window_len() {
            return Err(TrajectoryError::WindowFull {
                window: self.window(),
            });
        }
        self.check_chunk(chunk, limits)?;
        for p in chunk {
            // Cannot fail: the window was checked above.
            let _ = self.points.push_back(*p);
        }
        self.received += chunk.len() as u32;
        self.last_t_ms = chunk.last().map(|p| p.t_ms).or(self.last_t_ms);
        Ok(self.received)
    }

    fn check_chunk(
        &self,
        chunk: &[TablePoint],
        limits: &SafetyLimits,
    ) -> Result<(), TrajectoryError> {
        let mut last = self.last_t_ms;
        for (i, p) in chunk.iter().enumerate() {
            let index = self.received + i as u32;
            if last.is_some_and(|t| p.t_ms <= t) {
                return Err(TrajectoryError::TableNotIncreasing { index });
            }
            check_angle(angle_deg(p), limits)?;
            last = Some(p.t_ms);
        }
        Ok(())
    }

    /// Free slots: how many more vertices the buffer takes now (flow-control window).
    pub fn window(&self) -> u16 {
        self.window_len().min(u16::MAX as usize) as u16
    }

    fn window_len(&self) -> usize {
        TABLE_CAPACITY - self.points.len()
    }

    /// Index of the next vertex expected (= vertices received so far).
    pub fn next_offset(&self) -> u32 {
        self.received
    }

    /// Whether every announced vertex has arrived.
    pub fn is_complete(&self) -> bool {
        self.received == self.total_points
    }

    /// Vertices currently buffered.
    pub fn buffered(&self) -> usize {
        self.points.len()
    }

    /// Time of the last buffered vertex, ms since start (`None` when empty).
    pub fn last_buffered_t_ms(&self) -> Option<u32> {
        self.points.back().map(|p| p.t_ms)
    }

    /// Run length, seconds.
    pub fn duration_s(&self) -> f32 {
        self.duration_s
    }

    fn reference(&self, t_s: f32) -> Reference {
        let mut iter = self.points.iter();
        let Some(mut prev) = iter.next() else {
            return Reference::hold(0.0);
        };
        if t_s <= self::t_s(prev) {
            return Reference::hold(angle_deg(prev));
        }
        for next in iter {
            if t_s < self::t_s(next) {
                return interpolate(prev, next, t_s);
            }
            prev = next;
        }
        Reference::hold(angle_deg(prev))
    }

    fn last_buffered_t_s(&self) -> Option<f32> {
        self.points.back().map(t_s)
    }

    /// Drop vertices wholly in the past: keep the one at or before `t_s`.
    fn consume(&mut self, t_s: f32) {
        while self.points.len() >= 2 {
            let second_t = self.points.iter().nth(1).map_or(f32::INFINITY, self::t_s);
            if second_t > t_s {
                break;
            }
            self.points.pop_front();
        }
    }
}

fn interpolate(p0: &TablePoint, p1: &TablePoint, t_s: f32) -> Reference {
    let dt = self::t_s(p1) - self::t_s(p0);
    let slope = (angle_deg(p1) - angle_deg(p0)) / dt;
    Reference {
        angle_deg: angle_deg(p0) + slope * (t_s - self::t_s(p0)),
        velocity_deg_s: slope,
        accel_deg_s2: 0.0,
    }
}

/// A reference trajectory θd(t), t = 0 at the first control period of the run:
/// a parametric shape as the protocol carries it, or a streamed table.
///
/// The `Table` variant is large (the 2 KiB ring buffer lives inline): there
/// is no heap to box it on, and the controller holds exactly one trajectory.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Trajectory {
    /// Sine, step, ramp or chirp (`HostToMcu::SetTrajectory`).
    Parametric(Parametric),
    /// Piecewise-linear vertices streamed in chunks.
    Table(PointTable),
}

/// The protocol's parametric trajectory (sine, step, ramp, chirp).
pub use ankle_protocol::Trajectory as Parametric;

impl From<Parametric> for Trajectory {
    fn from(p: Parametric) -> Self {
        Trajectory::Parametric(p)
    }
}

impl Trajectory {
    /// Run length, seconds.
    pub fn duration_s(&self) -> f32 {
        match self {
            Trajectory::Parametric(
                Parametric::Sine { duration_s, .. }
                | Parametric::Step { duration_s, .. }
                | Parametric::Ramp { duration_s, .. }
                | Parametric::Chirp { duration_s, .. },
            ) => *duration_s,
            Trajectory::Table(table) => table.duration_s,
        }
    }

    /// Check the parameters: finite, positive run length, every angle the
    /// trajectory can reach within `limits`' angle range.
    pub fn validate(&self, limits: &SafetyLimits) -> Result<(), TrajectoryError> {
        check_duration(self.duration_s())?;
        match self {
            Trajectory::Parametric(Parametric::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg,
                ..
            }) => {
                check_finite("omega_rad_s", *omega_rad_s)?;
                check_swing(*offset_deg, *amplitude_deg, limits)
            }
            Trajectory::Parametric(Parametric::Step {
                from_deg,
                to_deg,
                at_s,
                ..
            }) => {
                check_finite("at_s", *at_s)?;
                check_angle(*from_deg, limits)?;
                check_angle(*to_deg, limits)
            }
            Trajectory::Parametric(Parametric::Ramp {
                from_deg,
                to_deg,
                rate_deg_s,
                ..
            }) => {
                check_angle(*from_deg, limits)?;
                check_angle(*to_deg, limits)?;
                check_finite("rate_deg_s", *rate_deg_s)?;
                if *rate_deg_s > 0.0 || from_deg == to_deg {
                    Ok(())
                } else {
                    Err(TrajectoryError::OutOfRange {
                        field: "rate_deg_s",
                    })
                }
            }
            Trajectory::Parametric(Parametric::Chirp {
                amplitude_deg,
                f0_hz,
                f1_hz,
                ..
            }) => {
                check_non_negative("f0_hz", *f0_hz)?;
                check_non_negative("f1_hz", *f1_hz)?;
                check_swing(0.0, *amplitude_deg, limits)
            }
            Trajectory::Table(table) => {
                for p in table.points.iter() {
                    check_angle(angle_deg(p), limits)?;
                }
                Ok(())
            }
        }
    }

    /// θd and its derivatives at `t_s` (t clamped to [0, duration]; a table
    /// holds its last buffered vertex). Does not change the trajectory, so a
    /// control law may look ahead.
    pub fn reference(&self, t_s: f32) -> Reference {
        let t = t_s.clamp(0.0, self.duration_s());
        match self {
            Trajectory::Parametric(Parametric::Sine {
                amplitude_deg,
                omega_rad_s,
                offset_deg,
                ..
            }) => sine(*amplitude_deg, *omega_rad_s, *offset_deg, t),
            Trajectory::Parametric(Parametric::Step {
                from_deg,
                to_deg,
                at_s,
                ..
            }) => Reference::hold(if t < *at_s { *from_deg } else { *to_deg }),
            Trajectory::Parametric(Parametric::Ramp {
                from_deg,
                to_deg,
                rate_deg_s,
                ..
            }) => ramp(*from_deg, *to_deg, *rate_deg_s, t),
            Trajectory::Parametric(Parametric::Chirp {
                amplitude_deg,
                f0_hz,
                f1_hz,
                duration_s,
            }) => chirp(*amplitude_deg, *f0_hz, *f1_hz, *duration_s, t),
            Trajectory::Table(table) => table.reference(t),
        }
    }

    /// Whether the trajectory is running, done, or (a table) starved at `t_s`.
    pub fn progress(&self, t_s: f32) -> Progress {
        if t_s >= self.duration_s() {
            return Progress::Done;
        }
        match self {
            Trajectory::Table(table) if !table.is_complete() => match table.last_buffered_t_s() {
                Some(last) if t_s <= last => Progress::Running,
                _ => Progress::Underrun,
            },
            _ => Progress::Running,
        }
    }

    /// Release what lies wholly before `t_s` (table vertices), making room in
    /// the flow-control window.
    pub fn consume(&mut self, t_s: f32) {
        if let Trajectory::Table(table) = self {
            table.consume(t_s);
        }
    }
}

fn sine(amplitude_deg: f32, omega_rad_s: f32, offset_deg: f32, t_s: f32) -> Reference {
    let phase = omega_rad_s * t_s;
    let (s, c) = crate::trig::sincos(phase);
    Reference {
        angle_deg: offset_deg + amplitude_deg * s,
        velocity_deg_s: amplitude_deg * omega_rad_s * c,
        accel_deg_s2: -amplitude_deg * omega_rad_s * omega_rad_s * s,
    }
}

fn ramp(from_deg: f32, to_deg: f32, rate_deg_s: f32, t_s: f32) -> Reference {
    let span = to_deg - from_deg;
    if span == 0.0 || rate_deg_s <= 0.0 {
        return Reference::hold(to_deg);
    }
    let ramp_time_s = span.abs() / rate_deg_s;
    if t_s >= ramp_time_s {
        return Reference::hold(to_deg);
    }
    let velocity = rate_deg_s.copysign(span);
    Reference {
        angle_deg: from_deg + velocity * t_s,
        velocity_deg_s: velocity,
        accel_deg_s2: 0.0,
    }
}

fn chirp(amplitude_deg: f32, f0_hz: f32, f1_hz: f32, duration_s: f32, t_s: f32) -> Reference {
    let sweep = (f1_hz - f0_hz) / duration_s;
    let phase = 2.0 * PI * (f0_hz * t_s + 0.5 * sweep * t_s * t_s);
    let phase_rate = 2.0 * PI * (f0_hz + sweep * t_s);
    let phase_accel = 2.0 * PI * sweep;
    let (s, c) = crate::trig::sincos(phase);
    Reference {
        angle_deg: amplitude_deg * s,
        velocity_deg_s: amplitude_deg * c * phase_rate,
        accel_deg_s2: amplitude_deg * (c * phase_accel - s * phase_rate * phase_rate),
    }
}

fn check_finite(field: &'static str, value: f32) -> Result<(), TrajectoryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TrajectoryError::NotFinite { field })
    }
}

fn check_non_negative(field: &'static str, value: f32) -> Result<(), TrajectoryError> {
    check_finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(TrajectoryError::OutOfRange { field })
    }
}

fn check_duration(duration_s: f32) -> Result<(), TrajectoryError> {
    check_finite("duration_s", duration_s)?;
    if duration_s > 0.0 {
        Ok(())
    } else {
        Err(TrajectoryError::OutOfRange {
            field: "duration_s",
        })
    }
}

fn check_angle(angle_deg: f32, limits: &SafetyLimits) -> Result<(), TrajectoryError> {
    check_finite("angle", angle_deg)?;
    if (limits.angle_min_deg..=limits.angle_max_deg).contains(&angle_deg) {
        Ok(())
    } else {
        Err(TrajectoryError::OutsideAngleLimits { angle_deg })
    }
}

fn check_swing(
    center_deg: f32,
    amplitude_deg: f32,
    limits: &SafetyLimits,
) -> Result<(), TrajectoryError> {
    check_finite("amplitude_deg", amplitude_deg)?;
    check_angle(center_deg + amplitude_deg.abs(), limits)?;
    check_angle(center_deg - amplitude_deg.abs(), limits)
}

/// Why a trajectory or a table chunk was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// A parameter is NaN or infinite.
    #[error("trajectory parameter {field} is not finite")]
    NotFinite {
        /// The offending parameter.
        field: &'static str,
    },
    /// A parameter is out of its range (non-positive duration or rate, negative frequency).
    #[error("trajectory parameter {field} is out of range")]
    OutOfRange {
        /// The offending parameter.
        field: &'static str,
    },
    /// The trajectory reaches an angle outside the safety limits.
    #[error("the trajectory reaches {angle_deg}°, outside the angle limits")]
    OutsideAngleLimits {
        /// The offending angle, degrees.
        angle_deg: f32,
    },
    /// A table announced with 0 points.
    #[error("a point table needs at least one point")]
    EmptyTable,
    /// A chunk did not start at the next expected index.
    #[error("chunk starts at {got}, expected {expected}")]
    ChunkOutOfOrder {
        /// The index expected.
        expected: u32,
        /// The chunk's offset.
        got: u32,
    },
    /// A chunk carries more points than the table announced.
    #[error("more points than the {total_points} announced")]
    TooManyPoints {
        /// Points announced.
        total_points: u32,
    },
    /// A chunk does not fit the free buffer (the host exceeded the window;
    /// protocol `Busy`: poll, and send it when the window has reopened).
    #[error("chunk exceeds the free window of {window} points")]
    WindowFull {
        /// Free slots now.
        window: u16,
    },
    /// Vertex times are not strictly increasing.
    #[error("point {index}: time not strictly increasing")]
    TableNotIncreasing {
        /// Index of the offending vertex in the table.
        index: u32,
    },
}
