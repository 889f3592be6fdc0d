#![no_std]
//! `ankle-protocol`: the wire protocol between the ankle-hil host and the bench
//! MCU (real STM32F103 firmware or the virtual MCU).
//!
//! * [`messages`]: every message with its units ([`HostToMcu`], [`McuToHost`],
//!   [`Telemetry`] …), each sent inside an [`Envelope`] with a per-direction
//!   sequence number.
//! * [`framing`]: `COBS(postcard(envelope) ‖ CRC-32/ISO-HDLC as u32 LE) ‖ 0x00`,
//!   [`encode_frame`], the streaming [`FrameDecoder`] and [`LinkCounters`].
//! * [`plant_link`]: the processor-in-the-loop plant link (firmware under
//!   QEMU ↔ `ankle-emulator plant`), [`McuToPlant`] / [`PlantToMcu`].
//! * [`contract`]: the command table ([`CommandKind`], each command's
//!   [`Reply`]) and the MCU's state machine, as data ([`rule`]) and as the one
//!   function every MCU executes ([`decide`], [`on_event`]).
//! * [`version`]: [`PROTOCOL_VERSION`], [`SCHEMA_FINGERPRINT`] and
//!   [`check_handshake`].
//!
//! The crate is `no_std` without an allocator (`cargo build -p ankle-protocol
//! --no-default-features`); the `std` feature only switches on the `std`
//! features of serde and postcard. Byte-level specification:
//! `protocol/SPEC.md`.

pub mod conformance;
pub mod contract;
pub mod fault_detail;
pub mod framing;
pub mod messages;
pub mod plant_link;
pub mod samples;
pub mod version;

pub use contract::{
    Change, CommandKind, Handshake, Loaded, McuEvent, McuView, Reply, Rule, Verdict, decide,
    on_event, rule,
};
pub use fault_detail::FaultText;
pub use framing::*;
pub use messages::*;
pub use plant_link::{
    Actuation, McuToPlant, Pacing, PeriodKind, PlantToMcu, RunReport, SensorReadings, StepCost,
    TraceEvent,
};
pub use version::*;
