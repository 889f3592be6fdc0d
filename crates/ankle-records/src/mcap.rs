//! A run as MCAP (the ROS 2 bag format, Foxglove's native log): one channel
//! per signal group, JSON messages described by JSON Schema, every message
//! stamped with the sample's MCU time (log time = publish time =
//! `mcu_time_us` × 1000 ns), zstd-compressed chunks of at most
//! [`CHUNK_BYTES`], so the writer holds one chunk in memory whatever the
//! length of the run.
//!
//! Why JSON Schema and not ROS 2 message types: Foxglove plots and tables
//! every field of a JSON-Schema channel without any message package, any
//! MCAP reader (the `mcap` CLI, its Python and C++ libraries) decodes it with
//! no code generation, and the fields keep the names and units of
//! [`SampleRow`] (a `sensor_msgs/JointState` would turn degrees into
//! radians, and the pressures, valves and recruitment have no standard ROS
//! type, so a ROS 2 replay would need a package of ours anyway).
//!
//! Channels (topic → fields):
//! * `/ankle/joint_state`: `sample_seq`, `mcu_time_us`, `host_rx_us`,
//!   `desired_deg`, `angle_deg`, `error_deg`
//! * `/ankle/pressures`: `sample_seq`, `pressure_a_kpa`, `pressure_b_kpa`
//! * `/ankle/valves`: `sample_seq`, `valve_mask`, `recruited_a`,
//!   `recruited_b`, `duty_a_permille`, `duty_b_permille`, `flags`
//! * `/ankle/force`: `sample_seq`, `force_n` and the plant-truth forces
//!   (`tendon_force_a_n` …, `null` off an emulator)
//! * `/ankle/events`: `kind`, `text`, `at` (host time) — the run's event log
//!
//! Each sample is one message on each of the four sample channels, with the
//! sample sequence as the message sequence (a reader sees gaps).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{WriteOptions, Writer};
use serde::Serialize;
use serde_json::json;

use crate::{RecordError, SampleRow};

/// Largest chunk before compression, bytes.
pub const CHUNK_BYTES: u64 = 1024 * 1024;
/// Topic of the joint state.
pub const TOPIC_JOINT_STATE: &str = "/ankle/joint_state";
/// Topic of the side pressures.
pub const TOPIC_PRESSURES: &str = "/ankle/pressures";
/// Topic of valves, recruitment and duty.
pub const TOPIC_VALVES: &str = "/ankle/valves";
/// Topic of the forces.
pub const TOPIC_FORCE: &str = "/ankle/force";
/// Topic of the run's events.
pub const TOPIC_EVENTS: &str = "/ankle/events";
/// The channels that carry one message per sample.
pub const SAMPLE_TOPICS: [&str; 4] = [
    TOPIC_JOINT_STATE,
    TOPIC_PRESSURES,
    TOPIC_VALVES,
    TOPIC_FORCE,
];

/// One event of the run's log, as written on `/ankle/events`.
#[derive(Debug, Clone, Copy)]
pub struct EventMessage<'a> {
    /// MCU time of the event, µs.
    pub mcu_time_us: u64,
    /// Kind (`state`, `fault`, `log`, `operator`, `link`, `run`).
    pub kind: &'a str,
    /// Text.
    pub text: &'a str,
    /// Host time, RFC 3339.
    pub at: Option<&'a str>,
}

#[derive(Serialize)]
struct JointState {
    sample_seq: u32,
    mcu_time_us: u64,
    host_rx_us: Option<u64>,
    desired_deg: f64,
    angle_deg: f64,
    error_deg: f64,
}

#[derive(Serialize)]
struct Pressures {
    sample_seq: u32,
    pressure_a_kpa: u16,
    pressure_b_kpa: u16,
}

#[derive(Serialize)]
struct Valves {
    sample_seq: u32,
    valve_mask: u8,
    recruited_a: u8,
    recruited_b: u8,
    duty_a_permille: u16,
    duty_b_permille: u16,
    flags: u8,
}

#[derive(Serialize)]
struct Force {
    sample_seq: u32,
    force_n: f64,
    tendon_force_a_n: Option<f64>,
    tendon_force_b_n: Option<f64>,
    max_force_a_n: Option<f64>,
    max_force_b_n: Option<f64>,
}

#[derive(Serialize)]
struct Event<'a> {
    kind: &'a str,
    text: &'a str,
    at: Option<&'a str>,
}

fn prop(ty: &str, description: &str) -> serde_json::Value {
    json!({ "type": ty, "description": description })
}

fn nullable(description: &str) -> serde_json::Value {
    json!({ "type": ["number", "null"], "description": description })
}

/// (schema name, topic, JSON Schema) of each channel, in channel order.
fn channel_schemas() -> [(&'static str, &'static str, serde_json::Value); 5] {
    let object = |title: &str, props: serde_json::Value| json!({ "title": title, "type": "object", "properties": props });
    let seq = prop("integer", "telemetry sample sequence number");
    [
        (
            "ankle_hil.JointState",
            TOPIC_JOINT_STATE,
            object(
                "ankle_hil.JointState",
                json!({
                    "sample_seq": seq,
                    "mcu_time_us": prop("integer", "MCU clock, µs"),
                    "host_rx_us": { "type": ["integer", "null"], "description": "host receive time, µs since the run started (daemon only)" },
                    "desired_deg": prop("number", "desired angle θd, degrees"),
                    "angle_deg": prop("number", "measured angle θ, degrees"),
                    "error_deg": prop("number", "angle error θd − θ, degrees"),
                }),
            ),
        ),
        (
            "ankle_hil.Pressures",
            TOPIC_PRESSURES,
            object(
                "ankle_hil.Pressures",
                json!({
                    "sample_seq": seq,
                    "pressure_a_kpa": prop("integer", "side A recruited PMAs, kPa gauge"),
                    "pressure_b_kpa": prop("integer", "side B recruited PMAs, kPa gauge"),
                }),
            ),
        ),
        (
            "ankle_hil.Valves",
            TOPIC_VALVES,
            object(
                "ankle_hil.Valves",
                json!({
                    "sample_seq": seq,
                    "valve_mask": prop("integer", "bit i = PMA i of side A open, bit 4 + i = PMA i of side B"),
                    "recruited_a": prop("integer", "PMAs recruited on side A"),
                    "recruited_b": prop("integer", "PMAs recruited on side B"),
                    "duty_a_permille": prop("integer", "PWM duty of side A, per mille"),
                    "duty_b_permille": prop("integer", "PWM duty of side B, per mille"),
                    "flags": prop("integer", "state flags"),
                }),
            ),
        ),
        (
            "ankle_hil.Force",
            TOPIC_FORCE,
            object(
                "ankle_hil.Force",
                json!({
                    "sample_seq": seq,
                    "force_n": prop("number", "force transducer F_A − F_B, N"),
                    "tendon_force_a_n": nullable("plant truth: tendon force of side A, N"),
                    "tendon_force_b_n": nullable("plant truth: tendon force of side B, N"),
                    "max_force_a_n": nullable("plant truth: most force of side A's recruited PMAs, N"),
                    "max_force_b_n": nullable("plant truth: most force of side B's recruited PMAs, N"),
                }),
            ),
        ),
        (
            "ankle_hil.Event",
            TOPIC_EVENTS,
            object(
                "ankle_hil.Event",
                json!({
                    "kind": prop("string", "state, fault, log, operator, link or run"),
                    "text": prop("string", "what happened"),
                    "at": { "type": ["string", "null"], "description": "host time, RFC 3339" },
                }),
            ),
        ),
    ]
}

/// Writes a run as MCAP on `W`.
pub struct McapRun<W: Write + Seek> {
    writer: Writer<W>,
    /// Channel ids: joint state, pressures, valves, force, events.
    channels: [u16; 5],
    samples: u64,
    events: u32,
    buf: Vec<u8>,
}

impl<W: Write + Seek> std::fmt::Debug for McapRun<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRun")
            .field("samples", &self.samples)
            .field("events", &self.events)
            .finish_non_exhaustive()
    }
}

fn options() -> WriteOptions {
    WriteOptions::new()
        .profile("")
        .library(format!("ankle-records {}", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .chunk_size(Some(CHUNK_BYTES))
}

impl<W: Write + Seek> McapRun<W> {
    /// A recording on a seekable sink (a file).
    pub fn new(sink: W, metadata: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        Self::with_options(sink, options(), metadata)
    }

    fn with_options(
        sink: W,
        options: WriteOptions,
        metadata: &BTreeMap<String, String>,
    ) -> Result<Self, RecordError> {
        let mut writer = options.create(sink)?;
        let mut channels = [0u16; 5];
        for (slot, (name, topic, schema)) in channels.iter_mut().zip(channel_schemas()) {
            let schema_id = writer.add_schema(name, "jsonschema", schema.to_string().as_bytes())?;
            *slot = writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?;
        }
        if !metadata.is_empty() {
            writer.write_metadata(&Metadata {
                name: "ankle-hil.run".into(),
                metadata: metadata.clone(),
            })?;
        }
        Ok(Self {
            writer,
            channels,
            samples: 0,
            events: 0,
            buf: Vec::with_capacity(256),
        })
    }

    fn put<T: Serialize>(
        &mut self,
        channel: usize,
        sequence: u32,
        time_us: u64,
        message: &T,
    ) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, message)?;
        let time_ns = time_us.saturating_mul(1000);
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id: self.channels[channel],
                sequence,
                log_time: time_ns,
                publish_time: time_ns,
            },
            &self.buf,
        )?;
        Ok(())
    }

    /// One sample: a message on each of the four sample channels.
    pub fn push(&mut self, r: &SampleRow) -> Result<(), RecordError> {
        let (seq, t) = (r.sample_seq, r.mcu_time_us);
        self.put(
            0,
            seq,
            t,
            &JointState {
                sample_seq: seq,
                mcu_time_us: t,
                host_rx_us: r.host_rx_us,
                desired_deg: r.desired_deg,
                angle_deg: r.angle_deg,
                error_deg: r.error_deg,
            },
        )?;
        self.put(
            1,
            seq,
            t,
            &Pressures {
                sample_seq: seq,
                pressure_a_kpa: r.pressure_a_kpa,
                pressure_b_kpa: r.pressure_b_kpa,
            },
        )?;
        self.put(
            2,
            seq,
            t,
            &Valves {
                sample_seq: seq,
                valve_mask: r.valve_mask,
                recruited_a: r.recruited_a,
                recruited_b: r.recruited_b,
                duty_a_permille: r.duty_a_permille,
                duty_b_permille: r.duty_b_permille,
                flags: r.flags,
            },
        )?;
        self.put(
            3,
            seq,
            t,
            &Force {
                sample_seq: seq,
                force_n: r.force_n,
                tendon_force_a_n: r.tendon_force_a_n,
                tendon_force_b_n: r.tendon_force_b_n,
                max_force_a_n: r.max_force_a_n,
                max_force_b_n: r.max_force_b_n,
            },
        )?;
        self.samples += 1;
        Ok(())
    }

    /// One event of the run's log.
    pub fn event(&mut self, e: &EventMessage<'_>) -> Result<(), RecordError> {
        let sequence = self.events;
        self.put(
            4,
            sequence,
            e.mcu_time_us,
            &Event {
                kind: e.kind,
                text: e.text,
                at: e.at,
            },
        )?;
        self.events += 1;
        Ok(())
    }

    /// Samples written.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Write the last chunk, the summary (schemas, channels, statistics,
    /// indexes) and the footer; the sink back.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

impl<W: Write> McapRun<NoSeek<W>> {
    /// A recording on a sink that cannot seek (an HTTP body): the writer
    /// keeps each chunk in memory until it is complete.
    pub fn streaming(sink: W, metadata: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        Self::with_options(NoSeek::new(sink), options().disable_seeking(true), metadata)
    }
}
