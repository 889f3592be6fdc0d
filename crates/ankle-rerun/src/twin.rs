//! The twin's signals in a run's recording (docs/model.md §5.1): the
//! model's angle and side pressures for the run's inputs, logged beside the
//! bench's on the same `bench_time` timeline, one entity per signal
//! ([`TWIN_ANGLE`], [`TWIN_ANGLE_DIVERGENCE`], [`twin_pressure`]); the default
//! blueprint plots them with the bench's ([`crate::blueprint`]).
//!
//! The twin is replayed after the run has ended, when the run's `.rrd` is
//! already complete (its footer written). Appending a second RRD stream of
//! the same recording to the file would give the file two footers for one
//! recording, which `rerun rrd verify` refuses ("More than one RRD
//! manifest"). So [`add_twin`] rewrites the file instead: it decodes every
//! message of the recording (rerun's own decoder), encodes them again with
//! the twin's chunks after them into one stream with one footer (rerun's own
//! encoder, which builds the footer's manifests), and renames the new file
//! over the old one — a reader of the recording sees the old file or the new
//! one, never a partial one. A twin already in the file (a second check of
//! the same run) is replaced, not doubled. A kept `<id>.rrd.zst` (the
//! daemon's default, [`crate::rrd_zstd`]) is read through zstd and written
//! back as one zstd stream again; a plain `.rrd` stays plain.

use std::io::{BufReader, Read, Write as _};
use std::path::{Path, PathBuf};

use rerun::external::re_log_encoding::{DecoderApp, Encoder, EncodingOptions};
use rerun::log::{Chunk, ChunkComponents, ChunkId, LogMsg};
use rerun::{Scalars, SerializedComponentColumn, StoreKind, TimeColumn};

use crate::entities as ent;

/// Root of the twin's entities.
pub const TWIN_ROOT: &str = "twin";
/// The twin's measured angle θ (the model's encoder), degrees.
pub const TWIN_ANGLE: &str = "twin/angle/actual";
/// Bench minus twin of the measured angle, degrees.
pub const TWIN_ANGLE_DIVERGENCE: &str = "twin/angle/divergence";

/// The twin's side pressure (the telemetry's side reading), MPa gauge.
pub fn twin_pressure(side: ankle_protocol::Side) -> String {
    format!("twin/pma/{}/pressure_mpa", ent::side_letter(side))
}

/// Every twin entity, one row per compared sample each.
pub fn twin_entities() -> Vec<String> {
    let mut v = vec![TWIN_ANGLE.to_owned(), TWIN_ANGLE_DIVERGENCE.to_owned()];
    v.extend(ent::SIDES.into_iter().map(twin_pressure));
    v
}

/// One compared sample of the twin, at the bench sample's MCU time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwinSample {
    /// The bench sample's `mcu_time_us` (the recording's `bench_time`).
    pub bench_time_us: u64,
    /// The bench's measured angle, degrees.
    pub bench_angle_deg: f64,
    /// The twin's measured angle, degrees.
    pub twin_angle_deg: f64,
    /// The twin's side A pressure, kPa gauge.
    pub twin_pressure_a_kpa: f64,
    /// The twin's side B pressure, kPa gauge.
    pub twin_pressure_b_kpa: f64,
}

/// Why the twin could not be written into a recording.
#[derive(Debug, thiserror::Error)]
pub enum TwinRecordingError {
    /// The recording could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The recording is not a readable RRD stream.
    #[error("{path}: cannot decode the recording: {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        message: String,
    },
    /// The recording holds no recording store (only a blueprint, or nothing).
    #[error("{0}: the file holds no recording")]
    NoRecording(PathBuf),
    /// A chunk could not be made or encoded.
    #[error("cannot encode the twin: {0}")]
    Encode(String),
}

/// What [`add_twin`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TwinRecordingSummary {
    /// Messages of the recording kept as they were.
    pub messages_kept: u64,
    /// Chunks of an earlier twin replaced.
    pub twin_chunks_replaced: u64,
    /// Rows per twin entity (one per compared sample).
    pub rows: u64,
}

fn encode_err(e: impl std::fmt::Display) -> TwinRecordingError {
    TwinRecordingError::Encode(e.to_string())
}

/// The twin's chunks: per entity one chunk of every
/// [`crate::recorder::FILE_BATCH_SAMPLES`] samples (as the recorder chunks
/// the bench's signals in the file), every sample a row on `bench_time`.
fn twin_chunks(samples: &[TwinSample]) -> Result<Vec<Chunk>, TwinRecordingError> {
    let mut chunks = Vec::new();
    for part in samples.chunks(crate::recorder::FILE_BATCH_SAMPLES) {
        chunks.extend(twin_chunks_of(part)?);
    }
    Ok(chunks)
}

/// One chunk per entity of `samples`.
fn twin_chunks_of(samples: &[TwinSample]) -> Result<Vec<Chunk>, TwinRecordingError> {
    let bench_ns: Vec<i64> = samples
        .iter()
        .map(|s| i64::try_from(s.bench_time_us.saturating_mul(1000)).unwrap_or(i64::MAX))
        .collect();
    let signals: [(String, Vec<f64>); 4] = [
        (
            TWIN_ANGLE.to_owned(),
            samples.iter().map(|s| s.twin_angle_deg).collect(),
        ),
        (
            TWIN_ANGLE_DIVERGENCE.to_owned(),
            samples
                .iter()
                .map(|s| s.bench_angle_deg - s.twin_angle_deg)
                .collect(),
        ),
        (
            twin_pressure(ankle_protocol::Side::A),
            samples
                .iter()
                .map(|s| s.twin_pressure_a_kpa * 1e-3)
                .collect(),
        ),
        (
            twin_pressure(ankle_protocol::Side::B),
            samples
                .iter()
                .map(|s| s.twin_pressure_b_kpa * 1e-3)
                .collect(),
        ),
    ];
    let mut chunks = Vec::with_capacity(signals.len());
    for (path, values) in signals {
        let time = TimeColumn::new_duration_nanos(ent::BENCH_TIME, bench_ns.clone());
        let indexes = std::iter::once((*time.timeline().name(), time)).collect();
        let columns: Vec<SerializedComponentColumn> = Scalars::new(values)
            .columns_of_unit_batches()
            .map_err(encode_err)?
            .collect();
        let components: ChunkComponents = columns
            .into_iter()
            .map(|c| (c.descriptor, c.list_array))
            .collect();
        chunks.push(
            Chunk::from_auto_row_ids(ChunkId::new(), path.as_str().into(), indexes, components)
                .map_err(encode_err)?,
        );
    }
    Ok(chunks)
}

fn is_twin_chunk(msg: &LogMsg) -> bool {
    let LogMsg::ArrowMsg(store_id, arrow) = msg else {
        return false;
    };
    store_id.kind() == StoreKind::Recording
        && Chunk::from_arrow_msg(arrow).is_ok_and(|c| {
            let path = c.entity_path().to_string();
            path.trim_start_matches('/')
                .split('/')
                .next()
                .is_some_and(|root| root == TWIN_ROOT)
        })
}

/// Writes `samples` (the twin of the run recorded in `rrd`) into the
/// recording `rrd`, replacing any twin it held (see the module's text).
pub fn add_twin(
    rrd: &Path,
    samples: &[TwinSample],
) -> Result<TwinRecordingSummary, TwinRecordingError> {
    let io = |source| TwinRecordingError::Io {
        path: rrd.to_owned(),
        source,
    };
    let zstd_form = rrd.extension().is_some_and(|e| e == "zst");
    let file = std::fs::File::open(rrd).map_err(io)?;
    let reader: Box<dyn Read> = if zstd_form {
        Box::new(zstd::Decoder::new(file).map_err(io)?)
    } else {
        Box::new(BufReader::new(file))
    };
    let mut kept = Vec::new();
    let mut replaced = 0u64;
    for msg in DecoderApp::decode_lazy(BufReader::new(reader)) {
        let msg = msg.map_err(|e| TwinRecordingError::Decode {
            path: rrd.to_owned(),
            message: e.to_string(),
        })?;
        if is_twin_chunk(&msg) {
            replaced += 1;
        } else {
            kept.push(msg);
        }
    }
    let store_id = kept
        .iter()
        .map(LogMsg::store_id)
        .find(|id| id.kind() == StoreKind::Recording)
        .cloned()
        .ok_or_else(|| TwinRecordingError::NoRecording(rrd.to_owned()))?;
    let mut twin = Vec::new();
    for chunk in twin_chunks(samples)? {
        twin.push(LogMsg::ArrowMsg(
            store_id.clone(),
            chunk.to_arrow_msg().map_err(encode_err)?,
        ));
    }
    let name = rrd
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = rrd.with_file_name(format!("{name}.twin-tmp"));
    let written = if zstd_form {
        write_zstd(&tmp, kept.iter().chain(&twin))
    } else {
        write_plain(&tmp, kept.iter().chain(&twin))
    };
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, rrd).map_err(|e| io_at(&tmp, e))) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    Ok(TwinRecordingSummary {
        messages_kept: kept.len() as u64,
        twin_chunks_replaced: replaced,
        rows: samples.len() as u64,
    })
}

fn io_at(path: &Path, source: std::io::Error) -> TwinRecordingError {
    TwinRecordingError::Io {
        path: path.to_owned(),
        source,
    }
}

/// `msgs` as a plain `.rrd` (rerun's default encoding) in `path`, synced.
fn write_plain<'a>(
    path: &Path,
    msgs: impl Iterator<Item = &'a LogMsg>,
) -> Result<(), TwinRecordingError> {
    let mut encoder = Encoder::local().map_err(encode_err)?;
    for msg in msgs {
        encoder.append(msg).map_err(encode_err)?;
    }
    encoder.finish().map_err(encode_err)?;
    let bytes = encoder.into_inner().map_err(encode_err)?;
    let mut f = std::fs::File::create(path).map_err(|e| io_at(path, e))?;
    f.write_all(&bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| io_at(path, e))
}

/// `msgs` as a kept `.rrd.zst` (as the recorder writes it) in `path`, synced.
fn write_zstd<'a>(
    path: &Path,
    msgs: impl Iterator<Item = &'a LogMsg>,
) -> Result<(), TwinRecordingError> {
    let file = std::fs::File::create(path).map_err(|e| io_at(path, e))?;
    let mut encoder = crate::rrd_zstd::encoder(file, EncodingOptions::PROTOBUF_UNCOMPRESSED)
        .map_err(|e| io_at(path, e))?
        .map_err(encode_err)?;
    for msg in msgs {
        encoder.append(msg).map_err(encode_err)?;
    }
    crate::rrd_zstd::end(encoder).map_err(encode_err)
}
