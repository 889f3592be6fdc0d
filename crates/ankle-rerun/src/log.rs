//! Turning telemetry, events and link health into rerun chunks.
//!
//! Samples are logged column-wise with [`RecordingStream::send_columns`]: one
//! chunk per entity per batch, carrying both timelines, instead of one call
//! per scalar — that is what lets 1 kHz telemetry keep up.

use ankle_protocol::{
    ActuatorModel, BenchState, Fault, LinkCounters, Side, StateChange, Telemetry,
};
use rerun::components::{Color, InterpolationMode, Radius, TextLogLevel};
use rerun::datatypes::Rgba32;
use rerun::{
    LineStrips2D, RecordingStream, Scalars, SerializedComponentColumn, SeriesLines, TextLog,
    TimeColumn,
};

use crate::entities::{self as ent, SIDES, side_name};
use crate::force::side_forces_n;
use crate::schematic::{self, Activation, SchematicGeometry};
use crate::{RecorderError, RunSetup};

/// One telemetry sample with the host's receive time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReceivedSample {
    /// The sample as the MCU sent it.
    pub telemetry: Telemetry,
    /// When the host received it, nanoseconds since the Unix epoch (UTC).
    pub host_time_ns: i64,
}

/// Severity of a [`RecordedEvent`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventLevel {
    /// A fault, a failed run.
    Error,
    /// Something suspicious (e.g. frames lost).
    Warn,
    /// Normal operation: state changes, run start and end.
    Info,
    /// Developer detail.
    Debug,
}

impl EventLevel {
    fn text_log_level(self) -> &'static str {
        match self {
            Self::Error => TextLogLevel::ERROR,
            Self::Warn => TextLogLevel::WARN,
            Self::Info => TextLogLevel::INFO,
            Self::Debug => TextLogLevel::DEBUG,
        }
    }
}

/// A state change, fault or run event, logged as a text log entry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedEvent {
    /// Host time of the event, nanoseconds since the Unix epoch (UTC).
    pub host_time_ns: i64,
    /// MCU time of the event, microseconds, when the MCU reported it; `None`
    /// places it at the newest sample's bench time.
    pub mcu_time_us: Option<u64>,
    /// Severity.
    pub level: EventLevel,
    /// Human-readable text, e.g. `"state Running (HostCommand)"`.
    pub text: String,
}

impl RecordedEvent {
    /// An event with the given level and text, at host time now.
    pub fn new(level: EventLevel, text: impl Into<String>) -> Self {
        Self {
            host_time_ns: crate::host_now_ns(),
            mcu_time_us: None,
            level,
            text: text.into(),
        }
    }

    /// A supervisor state change reported by the MCU. Entering the safe state
    /// or the e-stop latch is a warning, the rest is information.
    pub fn state_change(change: &StateChange) -> Self {
        let level = match change.state {
            BenchState::SafeState | BenchState::EStopLatched => EventLevel::Warn,
            _ => EventLevel::Info,
        };
        Self::new(
            level,
            format!("state {:?} ({:?})", change.state, change.reason),
        )
    }

    /// A fault reported by the MCU (the bench goes to the safe state).
    pub fn fault(fault: &Fault) -> Self {
        Self::new(
            EventLevel::Error,
            format!("fault {:?} (detail {})", fault.reason, fault.detail),
        )
    }

    /// Places the event at this MCU time (microseconds) on `bench_time`.
    pub fn at_mcu_time(mut self, mcu_time_us: u64) -> Self {
        self.mcu_time_us = Some(mcu_time_us);
        self
    }
}

/// The link's counters at one moment (totals since the link came up; the
/// daemon's `LinkHealth` is its whole state, this the time series logged),
/// logged under `link/*`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkSample {
    /// Host time of the report, nanoseconds since the Unix epoch (UTC).
    pub host_time_ns: i64,
    /// Bytes received from the MCU.
    pub rx_bytes: u64,
    /// Good frames received.
    pub rx_frames: u64,
    /// Frames rejected for any reason (CRC, COBS, runt, oversize, payload).
    pub bad_frames: u64,
    /// Frames whose CRC did not match.
    pub crc_errors: u64,
    /// Places where the MCU's envelope sequence skipped.
    pub seq_gaps: u64,
    /// Frames missing according to the envelope sequence.
    pub frames_missing: u64,
    /// Command round-trip time, milliseconds, if measured.
    pub rtt_ms: Option<f64>,
}

impl LinkSample {
    /// From one decoder's [`LinkCounters`], at host time `host_time_ns`.
    pub fn from_counters(host_time_ns: i64, rx: &LinkCounters, rtt_ms: Option<f64>) -> Self {
        Self {
            host_time_ns,
            rx_bytes: rx.bytes,
            rx_frames: u64::from(rx.frames_ok),
            bad_frames: rx.frames_bad(),
            crc_errors: u64::from(rx.crc_errors),
            seq_gaps: u64::from(rx.seq_gaps),
            frames_missing: rx.frames_missing,
            rtt_ms,
        }
    }
}

/// A batch of samples on its way to a sink; `frames` are indices of the
/// samples that are also schematic frames (decimated in bench time).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleBatch {
    /// The samples, in arrival order.
    pub samples: Vec<ReceivedSample>,
    /// Indices into `samples` of the schematic frames.
    pub frames: Vec<usize>,
}

/// Precomputed paths and parameters for one run's logging.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pmas_per_side: u8,
    actuator: ActuatorModel,
    geometry: SchematicGeometry,
    pressure_paths: [Vec<String>; 2],
    valve_paths: [Vec<String>; 2],
}

impl Layout {
    pub(crate) fn new(setup: &RunSetup) -> Self {
        let n = setup.pmas_per_side();
        let paths = |f: fn(Side, u8) -> String| SIDES.map(|s| (0..n).map(|i| f(s, i)).collect());
        Self {
            pmas_per_side: n,
            actuator: setup.actuator,
            geometry: setup.geometry,
            pressure_paths: paths(ent::pma_pressure),
            valve_paths: paths(ent::pma_valve),
        }
    }
}

/// A colour usable in constants.
const fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color(Rgba32::from_rgb(r, g, b))
}

const GREEN: Color = rgb(80, 200, 120);
const BLUE: Color = rgb(70, 140, 255);
const RED: Color = rgb(235, 70, 60);
const GREY: Color = rgb(200, 200, 200);
const ORANGE: Color = rgb(255, 150, 40);
const PURPLE: Color = rgb(170, 100, 255);
const IDLE_PMA: Color = rgb(90, 90, 90);

fn side_color(side: Side) -> Color {
    match side {
        Side::A => ORANGE,
        Side::B => PURPLE,
    }
}

fn shade(c: Color, index: u8) -> Color {
    let [r, g, b, _] = c.to_array();
    let k = 1.0 - 0.18 * f32::from(index);
    let f = |v: u8| (f32::from(v) * k) as u8;
    Color::from_rgb(f(r), f(g), f(b))
}

fn style(
    rec: &RecordingStream,
    path: &str,
    name: String,
    color: Color,
    step: bool,
) -> Result<(), RecorderError> {
    let mut lines = SeriesLines::new()
        .with_names([name])
        .with_colors([color])
        .with_widths([1.5]);
    if step {
        lines = lines.with_interpolation_mode(InterpolationMode::StepAfter);
    }
    rec.log_static(path, &lines)?;
    Ok(())
}

/// Static data: series names, units and colours; the schematic's fixed parts.
pub(crate) fn log_static_setup(
    rec: &RecordingStream,
    layout: &Layout,
) -> Result<(), RecorderError> {
    style(
        rec,
        ent::ANGLE_DESIRED,
        "θd desired (deg)".into(),
        GREEN,
        false,
    )?;
    style(
        rec,
        ent::ANGLE_ACTUAL,
        "θ measured (deg)".into(),
        BLUE,
        false,
    )?;
    style(rec, ent::ANGLE_ERROR, "e = θd − θ (deg)".into(), RED, false)?;
    style(
        rec,
        ent::NET_FORCE,
        "F_A − F_B transducer (N)".into(),
        GREY,
        false,
    )?;
    style(
        rec,
        ent::STATE_FLAGS,
        "state flags (bits)".into(),
        GREY,
        true,
    )?;
    for (k, side) in SIDES.into_iter().enumerate() {
        let s = side_name(side);
        let c = side_color(side);
        style(
            rec,
            &ent::side_force(side),
            format!("F_{s} eq 13 estimate (N)"),
            c,
            false,
        )?;
        style(
            rec,
            &ent::side_recruited(side),
            format!("n_{s} recruited (PMAs)"),
            c,
            true,
        )?;
        style(rec, &ent::side_duty(side), format!("duty {s} (%)"), c, true)?;
        for i in 0..layout.pmas_per_side {
            let shaded = shade(c, i);
            let p = &layout.pressure_paths[k][i as usize];
            style(rec, p, format!("p {s}{i} (MPa)"), shaded, false)?;
            let v = &layout.valve_paths[k][i as usize];
            style(rec, v, format!("valve {s}{i} open (0/1)"), shaded, true)?;
        }
    }
    for (counter, name) in LINK_SERIES {
        style(rec, &ent::link(counter), (*name).to_owned(), GREY, true)?;
    }
    log_schematic_static(rec, layout)
}

/// The `link/*` series and their display names.
const LINK_SERIES: &[(&str, &str)] = &[
    ("bytes", "bytes received"),
    ("frames_ok", "frames ok"),
    ("frames_bad", "frames rejected"),
    ("crc_errors", "CRC errors"),
    ("seq_gaps", "sequence gaps"),
    ("frames_missing", "frames missing"),
    ("live_dropped_samples", "samples the live viewer missed"),
    ("rtt_ms", "heartbeat round trip (ms)"),
];

fn log_schematic_static(rec: &RecordingStream, layout: &Layout) -> Result<(), RecorderError> {
    let geo = &layout.geometry;
    let view =
        |pts: Vec<schematic::Point>| pts.into_iter().map(schematic::to_view).collect::<Vec<_>>();
    rec.log_static(
        ent::SCHEMATIC_SHANK,
        &LineStrips2D::new([view(schematic::shank(geo))])
            .with_colors([GREY])
            .with_radii([Radius::new_scene_units(0.008)])
            .with_labels(["shank"]),
    )?;
    rec.log_static(
        ent::SCHEMATIC_FRAME,
        &LineStrips2D::new([view(schematic::frame_outline(geo))])
            .with_colors([Color::from_unmultiplied_rgba(120, 120, 120, 60)])
            .with_radii([Radius::new_ui_points(0.5)]),
    )?;
    rec.log_static(
        ent::SCHEMATIC_PULLEY,
        &LineStrips2D::new([view(schematic::pulley(geo, 48))])
            .with_colors([GREY])
            .with_radii([Radius::new_scene_units(0.003)]),
    )?;
    rec.log_static(
        ent::SCHEMATIC_FOOT,
        &LineStrips2D::update_fields()
            .with_colors([BLUE])
            .with_radii([Radius::new_scene_units(0.008)]),
    )?;
    rec.log_static(
        ent::SCHEMATIC_FOOT_DESIRED,
        &LineStrips2D::update_fields()
            .with_colors([Color::from_unmultiplied_rgba(80, 200, 120, 110)])
            .with_radii([Radius::new_scene_units(0.004)]),
    )?;
    Ok(())
}

fn time_columns(bench_ns: Vec<i64>, host_ns: Vec<i64>) -> [TimeColumn; 2] {
    [
        TimeColumn::new_duration_nanos(ent::BENCH_TIME, bench_ns),
        TimeColumn::new_timestamp_nanos_since_epoch(ent::HOST_TIME, host_ns),
    ]
}

fn bench_ns(mcu_time_us: u64) -> i64 {
    i64::try_from(mcu_time_us.saturating_mul(1000)).unwrap_or(i64::MAX)
}

fn send_scalars(
    rec: &RecordingStream,
    path: &str,
    times: &[TimeColumn; 2],
    values: Vec<f64>,
) -> Result<(), RecorderError> {
    let columns: Vec<SerializedComponentColumn> =
        Scalars::new(values).columns_of_unit_batches()?.collect();
    rec.send_columns(path, times.clone(), columns)?;
    Ok(())
}

fn column(samples: &[ReceivedSample], f: impl Fn(&Telemetry) -> f64) -> Vec<f64> {
    samples.iter().map(|s| f(&s.telemetry)).collect()
}

/// Logs a batch of samples: every per-sample entity, then the schematic frames.
pub(crate) fn log_samples(
    rec: &RecordingStream,
    layout: &Layout,
    batch: &SampleBatch,
) -> Result<(), RecorderError> {
    let samples = &batch.samples;
    if samples.is_empty() {
        return Ok(());
    }
    let times = time_columns(
        samples
            .iter()
            .map(|s| bench_ns(s.telemetry.mcu_time_us))
            .collect(),
        samples.iter().map(|s| s.host_time_ns).collect(),
    );
    send_scalars(
        rec,
        ent::ANGLE_DESIRED,
        &times,
        column(samples, Telemetry::desired_deg),
    )?;
    send_scalars(
        rec,
        ent::ANGLE_ACTUAL,
        &times,
        column(samples, Telemetry::angle_deg),
    )?;
    send_scalars(
        rec,
        ent::ANGLE_ERROR,
        &times,
        column(samples, Telemetry::error_deg),
    )?;
    send_scalars(
        rec,
        ent::NET_FORCE,
        &times,
        column(samples, Telemetry::force_n),
    )?;
    send_scalars(
        rec,
        ent::STATE_FLAGS,
        &times,
        column(samples, |t| f64::from(t.flags)),
    )?;
    let forces: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| side_forces_n(&layout.actuator, &s.telemetry))
        .collect();
    send_scalars(
        rec,
        &ent::side_force(Side::A),
        &times,
        forces.iter().map(|f| f.0).collect(),
    )?;
    send_scalars(
        rec,
        &ent::side_force(Side::B),
        &times,
        forces.iter().map(|f| f.1).collect(),
    )?;
    for (k, side) in SIDES.into_iter().enumerate() {
        log_side(rec, layout, &times, samples, side, k)?;
    }
    log_schematic_frames(rec, layout, batch)
}

fn side_fields(t: &Telemetry, side: Side) -> (u8, f64, f64) {
    match side {
        Side::A => (t.recruited_a, t.duty_a(), t.pressure_a_mpa()),
        Side::B => (t.recruited_b, t.duty_b(), t.pressure_b_mpa()),
    }
}

fn log_side(
    rec: &RecordingStream,
    layout: &Layout,
    times: &[TimeColumn; 2],
    samples: &[ReceivedSample],
    side: Side,
    k: usize,
) -> Result<(), RecorderError> {
    let recruited = column(samples, |t| f64::from(side_fields(t, side).0));
    send_scalars(rec, &ent::side_recruited(side), times, recruited)?;
    let duty = column(samples, |t| side_fields(t, side).1 * 100.0);
    send_scalars(rec, &ent::side_duty(side), times, duty)?;
    for i in 0..layout.pmas_per_side {
        // The recruited PMAs (indices 0..n) share the side pressure; the others are vented.
        let pressure = column(samples, |t| {
            let (n, _, p) = side_fields(t, side);
            if i < n { p } else { 0.0 }
        });
        send_scalars(rec, &layout.pressure_paths[k][i as usize], times, pressure)?;
        let valve = column(samples, |t| f64::from(u8::from(t.valve_open(side, i))));
        send_scalars(rec, &layout.valve_paths[k][i as usize], times, valve)?;
    }
    Ok(())
}

fn pma_style(activation: Activation) -> (Color, Radius) {
    match activation {
        Activation::Idle => (IDLE_PMA, Radius::new_scene_units(0.002)),
        Activation::Recruited {
            pressure_fraction,
            valve_open,
        } => {
            // Blue (vented) → red (at supply pressure).
            let f = pressure_fraction as f32;
            let lerp = |a: u8, b: u8| (f32::from(a) + (f32::from(b) - f32::from(a)) * f) as u8;
            let color = Color::from_rgb(lerp(70, 255), lerp(140, 50), lerp(255, 40));
            let radius = if valve_open { 0.007 } else { 0.005 };
            (color, Radius::new_scene_units(radius))
        }
    }
}

fn log_schematic_frames(
    rec: &RecordingStream,
    layout: &Layout,
    batch: &SampleBatch,
) -> Result<(), RecorderError> {
    let picked: Vec<&ReceivedSample> = batch
        .frames
        .iter()
        .filter_map(|&i| batch.samples.get(i))
        .collect();
    if picked.is_empty() {
        return Ok(());
    }
    let times = time_columns(
        picked
            .iter()
            .map(|s| bench_ns(s.telemetry.mcu_time_us))
            .collect(),
        picked.iter().map(|s| s.host_time_ns).collect(),
    );
    let supply_mpa = f64::from(layout.actuator.supply_mpa);
    let frames: Vec<schematic::Frame> = picked
        .iter()
        .map(|s| {
            schematic::frame(
                &layout.geometry,
                &s.telemetry,
                layout.pmas_per_side,
                supply_mpa,
            )
        })
        .collect();
    let to_view = |pts: &[schematic::Point]| {
        pts.iter()
            .copied()
            .map(schematic::to_view)
            .collect::<Vec<_>>()
    };
    let unit = vec![1usize; frames.len()];
    let foot = LineStrips2D::new(frames.iter().map(|f| to_view(&f.foot)));
    rec.send_columns(
        ent::SCHEMATIC_FOOT,
        times.clone(),
        foot.columns(unit.clone())?,
    )?;
    let ghost = LineStrips2D::new(frames.iter().map(|f| to_view(&f.foot_desired)));
    rec.send_columns(
        ent::SCHEMATIC_FOOT_DESIRED,
        times.clone(),
        ghost.columns(unit)?,
    )?;

    let per_frame = frames.first().map_or(0, |f| f.pmas.len());
    let pmas = frames.iter().flat_map(|f| f.pmas.iter());
    let strips: Vec<Vec<[f32; 2]>> = pmas.clone().map(|p| to_view(&p.strip)).collect();
    let (colors, radii): (Vec<Color>, Vec<Radius>) = pmas.map(|p| pma_style(p.activation)).unzip();
    let drawn = LineStrips2D::new(strips)
        .with_colors(colors)
        .with_radii(radii);
    let lengths = vec![per_frame; frames.len()];
    rec.send_columns(ent::SCHEMATIC_PMAS, times, drawn.columns(lengths)?)?;
    Ok(())
}

/// Logs one event as a text log entry at `bench_time_us` (the event's own MCU
/// time, else the newest sample's).
pub(crate) fn log_event(
    rec: &RecordingStream,
    event: &RecordedEvent,
    bench_time_us: u64,
) -> Result<(), RecorderError> {
    let times = time_columns(vec![bench_ns(bench_time_us)], vec![event.host_time_ns]);
    let entry = TextLog::new(event.text.as_str()).with_level(event.level.text_log_level());
    rec.send_columns(ent::EVENTS, times, entry.columns_of_unit_batches()?)?;
    Ok(())
}

/// The `link/*` counters of one health report, as (entity, value).
pub(crate) fn link_values(health: &LinkSample, live_dropped_samples: u64) -> Vec<(String, f64)> {
    let mut values = vec![
        (ent::link("bytes"), health.rx_bytes as f64),
        (ent::link("frames_ok"), health.rx_frames as f64),
        (ent::link("frames_bad"), health.bad_frames as f64),
        (ent::link("crc_errors"), health.crc_errors as f64),
        (ent::link("seq_gaps"), health.seq_gaps as f64),
        (ent::link("frames_missing"), health.frames_missing as f64),
        (
            ent::LIVE_DROPPED_SAMPLES.to_owned(),
            live_dropped_samples as f64,
        ),
    ];
    if let Some(rtt) = health.rtt_ms {
        values.push((ent::link("rtt_ms"), rtt));
    }
    values
}

/// Logs one link-health report under `link/*`.
pub(crate) fn log_link_health(
    rec: &RecordingStream,
    health: &LinkSample,
    bench_time_us: u64,
    live_dropped_samples: u64,
) -> Result<(), RecorderError> {
    let times = time_columns(vec![bench_ns(bench_time_us)], vec![health.host_time_ns]);
    for (path, value) in link_values(health, live_dropped_samples) {
        send_scalars(rec, &path, &times, vec![value])?;
    }
    Ok(())
}
