//! Rerun logging of bench telemetry: one recording per run, always written to
//! `<data-dir>/runs/<id>.rrd.zst` (the `.rrd` as one zstd stream) and
//! optionally streamed live to a viewer.
//!
//! The daemon's run manager creates a [`RunRecorder`] when a run starts
//! ([`RunRecorder::start`]), feeds it every received sample
//! ([`RunRecorder::push_sample`]), state changes and faults
//! ([`RunRecorder::push_event`]) and periodic link health
//! ([`RunRecorder::push_link_sample`]), and calls [`RunRecorder::finish`] at
//! the end. Nothing here blocks the caller: the sinks run on their own
//! threads; the file loses nothing, the live viewer drops and counts what it
//! cannot take (see [`recorder`]).
//!
//! What is logged (entity paths in [`entities`]): the timelines `bench_time`
//! (MCU clock) and `host_time` (receive time); the angles; the measured net
//! force and each side's force estimated with eq 13; recruitment, duty,
//! per-PMA pressure and valve state; `link/*` counters; `events` as text log;
//! an animated schematic (see [`schematic`]); and a default layout
//! ([`blueprint::default_blueprint`]). After the run, the daemon writes the
//! run's twin (the model's angle and pressures) into the same recording
//! ([`twin::add_twin`]).

pub mod blueprint;
pub mod entities;
pub mod force;
mod log;
pub mod recorder;
mod rrd_zstd;
pub mod schematic;
pub mod twin;

pub use log::{EventLevel, LinkSample, ReceivedSample, RecordedEvent, SampleBatch};
pub use recorder::{
    APPLICATION_ID, LiveStats, LiveTarget, RecorderConfig, RecorderError, RecordingSummary,
    RrdForm, RunRecorder, RunSetup, host_now_ns, recording_path,
};
