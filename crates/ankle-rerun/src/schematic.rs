//! Geometry of the animated 2D ankle schematic.
//!
//! A side view of the bench (docs/model.md §1–2): the shank stands above the
//! joint, the driving wheel (pulley, radius r) sits on the joint, the foot link
//! hangs from the joint to the sole (distance d1, eq 9–12: the load torque is
//! ∝ sin θ, so θ = 0 is the foot straight below the shaft) and is rotated by the
//! measured angle θ (counterclockwise positive). Each PMA is drawn on its side
//! as a line from its top anchor down to its length L0 − ε (eq 16), then a cable
//! to the pulley's tangent point: side A on the +x side (pulling up there turns
//! the wheel counterclockwise, so side A contracts as θ grows), side B on −x.
//!
//! Coordinates are metres with y up; [`to_view`] flips them to the y-down
//! convention of rerun's 2D view.

use ankle_protocol::{ActuatorModel, Configure, MAX_PMAS_PER_SIDE, Side, Telemetry};

/// Fixed dimensions of the drawing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SchematicGeometry {
    /// Pulley (driving wheel) radius r, metres.
    pub pulley_radius_m: f64,
    /// Pretension contraction ε0 at θ = 0, millimetres (eq 16).
    pub pretension_mm: f64,
    /// Shaft to sole d1, metres.
    pub sole_distance_m: f64,
    /// Shank length above the joint d0, metres.
    pub shank_length_m: f64,
    /// PMA rest length L0, metres.
    pub pma_rest_length_m: f64,
    /// Sole plate length, metres (drawing only).
    pub sole_length_m: f64,
    /// Height of the PMAs' top anchors above the joint, metres (drawing only).
    pub anchor_height_m: f64,
    /// Horizontal spacing of the PMAs of one side, metres (drawing only).
    pub pma_spacing_m: f64,
}

impl Default for SchematicGeometry {
    /// The paper's bench with the calibrated geometry of docs/model.md §2.8
    /// (r = 0.045 m, ε0 = 2 mm, d1 = 0.172 m, d0 = 0.40 m, L0 = 200 mm).
    fn default() -> Self {
        Self {
            pulley_radius_m: 0.045,
            pretension_mm: 2.0,
            sole_distance_m: 0.172,
            shank_length_m: 0.40,
            pma_rest_length_m: 0.200,
            sole_length_m: 0.22,
            anchor_height_m: 0.38,
            pma_spacing_m: 0.018,
        }
    }
}

impl SchematicGeometry {
    /// The geometry of a configured bench: r and ε0 from the actuator model,
    /// d1 from the load model; the rest is drawing layout.
    pub fn from_configure(cfg: &Configure) -> Self {
        Self {
            sole_distance_m: f64::from(cfg.load_model.sole_distance_m),
            ..Self::from_actuator(&cfg.actuator)
        }
    }

    /// The default geometry with r and ε0 of `actuator`.
    pub fn from_actuator(actuator: &ActuatorModel) -> Self {
        Self {
            pulley_radius_m: f64::from(actuator.pulley_radius_m),
            pretension_mm: f64::from(actuator.pretension_mm),
            ..Self::default()
        }
    }
}

/// A point in schematic coordinates (metres, y up).
pub type Point = [f64; 2];

/// How one PMA is drawn in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PmaDrawing {
    /// Top anchor, bottom of the muscle, pulley tangent point.
    pub strip: [Point; 3],
    /// Activation of this PMA.
    pub activation: Activation,
}

/// The state of a PMA, which sets its colour and width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Activation {
    /// Not recruited: slack, no force.
    Idle,
    /// Recruited; `pressure_fraction` = p / p_supply in 0..=1; `valve_open`
    /// whether its valve connects it to the supply right now.
    Recruited {
        /// p / p_supply, clamped to 0..=1.
        pressure_fraction: f64,
        /// The valve is open (PWM on).
        valve_open: bool,
    },
}

/// One frame of the schematic.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Foot link and sole plate at the measured angle.
    pub foot: Vec<Point>,
    /// Foot link and sole plate at the desired angle.
    pub foot_desired: Vec<Point>,
    /// Side A's PMAs then side B's, `pmas_per_side` each.
    pub pmas: Vec<PmaDrawing>,
}

/// The static shank: from the joint straight up.
pub fn shank(geo: &SchematicGeometry) -> Vec<Point> {
    vec![[0.0, 0.0], [0.0, geo.shank_length_m]]
}

/// A rectangle around everything the schematic can draw (the foot swept
/// through ±90°, the PMAs, the shank).
pub fn frame_outline(geo: &SchematicGeometry) -> Vec<Point> {
    let reach = geo.sole_distance_m.hypot(0.7 * geo.sole_length_m) + 0.02;
    let half_width = reach.max(geo.pulley_radius_m + 4.0 * geo.pma_spacing_m + 0.02);
    let top = geo.shank_length_m.max(geo.anchor_height_m) + 0.02;
    vec![
        [-half_width, -reach],
        [half_width, -reach],
        [half_width, top],
        [-half_width, top],
        [-half_width, -reach],
    ]
}

/// The pulley outline, a closed polygon of `segments` sides.
pub fn pulley(geo: &SchematicGeometry, segments: usize) -> Vec<Point> {
    let n = segments.max(3);
    (0..=n)
        .map(|i| {
            let phi = std::f64::consts::TAU * i as f64 / n as f64;
            [
                geo.pulley_radius_m * phi.cos(),
                geo.pulley_radius_m * phi.sin(),
            ]
        })
        .collect()
}

/// Foot link (joint → sole) and sole plate, rotated by `angle_deg`
/// (counterclockwise positive).
pub fn foot(geo: &SchematicGeometry, angle_deg: f64) -> Vec<Point> {
    let sole_back = -0.3 * geo.sole_length_m;
    let sole_front = 0.7 * geo.sole_length_m;
    let d1 = geo.sole_distance_m;
    [
        [0.0, 0.0],
        [0.0, -d1],
        [sole_back, -d1],
        [sole_front, -d1],
        [0.0, -d1],
    ]
    .iter()
    .map(|p| rotate(*p, angle_deg.to_radians()))
    .collect()
}

/// Draws PMA `index` of `side` for the sample `t`, with the pressure fraction
/// against `supply_mpa`.
pub fn pma(
    geo: &SchematicGeometry,
    t: &Telemetry,
    side: Side,
    index: u8,
    supply_mpa: f64,
) -> PmaDrawing {
    let (sign, recruited, pressure_mpa) = match side {
        Side::A => (1.0, t.recruited_a, t.pressure_a_mpa()),
        Side::B => (-1.0, t.recruited_b, t.pressure_b_mpa()),
    };
    let r = geo.pulley_radius_m;
    let x = sign * (r + geo.pma_spacing_m * (f64::from(index) + 0.5));
    let top = [x, geo.anchor_height_m];
    let tangent = [sign * r, 0.0];
    let is_recruited = index < recruited;
    // Recruited PMAs follow the drive (eq 16); idle ones are slack at L0.
    let contraction_m = if is_recruited {
        let rot_mm = r * t.angle_deg().to_radians() * 1000.0;
        (geo.pretension_mm + sign * rot_mm) / 1000.0
    } else {
        0.0
    };
    let length_m = (geo.pma_rest_length_m - contraction_m).max(0.0);
    let bottom = [x, geo.anchor_height_m - length_m];
    let activation = if is_recruited {
        let fraction = if supply_mpa > 0.0 {
            (pressure_mpa / supply_mpa).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Activation::Recruited {
            pressure_fraction: fraction,
            valve_open: t.valve_open(side, index),
        }
    } else {
        Activation::Idle
    };
    PmaDrawing {
        strip: [top, bottom, tangent],
        activation,
    }
}

/// The whole moving part of the schematic for one sample.
pub fn frame(geo: &SchematicGeometry, t: &Telemetry, pmas_per_side: u8, supply_mpa: f64) -> Frame {
    let n = pmas_per_side.min(MAX_PMAS_PER_SIDE);
    let pmas = [Side::A, Side::B]
        .into_iter()
        .flat_map(|side| (0..n).map(move |i| (side, i)))
        .map(|(side, i)| pma(geo, t, side, i, supply_mpa))
        .collect();
    Frame {
        foot: foot(geo, t.angle_deg()),
        foot_desired: foot(geo, t.desired_deg()),
        pmas,
    }
}

/// Schematic coordinates (y up) → rerun 2D view coordinates (y down), as f32.
pub fn to_view(p: Point) -> [f32; 2] {
    [p[0] as f32, -p[1] as f32]
}

fn rotate(p: Point, angle_rad: f64) -> Point {
    let (s, c) = angle_rad.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Decides which samples become schematic frames: the first sample, then the
/// first sample at or after each multiple of the frame period of bench time.
#[derive(Debug, Clone)]
pub struct FrameDecimator {
    period_us: u64,
    next_us: Option<u64>,
}

impl FrameDecimator {
    /// One frame every `1 / rate_hz` seconds of bench time (`rate_hz` > 0).
    pub fn new(rate_hz: f64) -> Self {
        let period_us = if rate_hz.is_finite() && rate_hz > 0.0 {
            (1e6 / rate_hz).round().max(1.0) as u64
        } else {
            u64::MAX
        };
        Self {
            period_us,
            next_us: None,
        }
    }

    /// Whether the sample at `mcu_time_us` is a frame. An MCU clock that jumps
    /// backwards (MCU reset) restarts the schedule.
    pub fn take(&mut self, mcu_time_us: u64) -> bool {
        let due = match self.next_us {
            None => true,
            Some(next) => mcu_time_us >= next || mcu_time_us + self.period_us < next,
        };
        if due {
            self.next_us = Some(mcu_time_us.saturating_add(self.period_us));
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Point, b: Point) -> bool {
        (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9
    }

    #[test]
    fn foot_hangs_below_the_joint_at_zero_and_turns_counterclockwise() {
        let geo = SchematicGeometry::default();
        let f0 = foot(&geo, 0.0);
        assert!(close(f0[1], [0.0, -geo.sole_distance_m]));
        // +90° counterclockwise: the link that pointed down now points to +x.
        let f90 = foot(&geo, 90.0);
        assert!(close(f90[1], [geo.sole_distance_m, 0.0]));
    }

    #[test]
    fn recruited_side_a_pma_shortens_as_the_angle_grows() {
        let geo = SchematicGeometry::default();
        let base = Telemetry {
            recruited_a: 1,
            recruited_b: 1,
            pressure_a_kpa: 200,
            valve_mask: 0b0000_0001,
            ..Telemetry::default()
        };
        let turned = Telemetry {
            encoder_counts: 278, // ≈ +10°
            ..base
        };
        let len = |d: &PmaDrawing| d.strip[0][1] - d.strip[1][1];
        let a0 = pma(&geo, &base, Side::A, 0, 0.4);
        let a10 = pma(&geo, &turned, Side::A, 0, 0.4);
        let b10 = pma(&geo, &turned, Side::B, 0, 0.4);
        assert!(len(&a10) < len(&a0));
        assert!(len(&b10) > len(&a10));
        assert_eq!(
            a0.activation,
            Activation::Recruited {
                pressure_fraction: 0.5,
                valve_open: true
            }
        );
        assert_eq!(
            pma(&geo, &base, Side::A, 1, 0.4).activation,
            Activation::Idle
        );
        assert!(a0.strip[2][0] > 0.0 && b10.strip[2][0] < 0.0);
    }

    #[test]
    fn frame_holds_both_sides_pmas() {
        let geo = SchematicGeometry::default();
        let f = frame(&geo, &Telemetry::default(), 4, 0.4);
        assert_eq!(f.pmas.len(), 8);
        assert_eq!(frame(&geo, &Telemetry::default(), 9, 0.4).pmas.len(), 8);
    }

    #[test]
    fn decimator_gives_one_frame_per_period_and_survives_a_clock_reset() {
        let mut d = FrameDecimator::new(30.0);
        let frames = (0..3000u64).filter(|ms| d.take(ms * 1000)).count();
        // 3 s of 1 ms samples at 30 Hz: a frame every 33 or 34 ms.
        assert!((89..=91).contains(&frames), "{frames} frames");
        assert!(d.take(0), "a clock that jumps back restarts the schedule");
    }
}
