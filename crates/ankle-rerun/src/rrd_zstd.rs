//! The run's `.rrd` kept as one zstd stream (`<data-dir>/runs/<id>.rrd.zst`):
//! a rerun [`LogSink`] that encodes every message with rerun's own
//! [`Encoder`] (the `.rrd` format, footer and chunk manifest included) into
//! a zstd encoder instead of a plain file.
//!
//! Why: rerun's encoder compresses each chunk on its own with LZ4 (the only
//! codec of the format in 0.36). A run logs 27 scalar entities per sample,
//! and every chunk carries its own row ids and both timelines, the same
//! timestamps 27 times; LZ4 sees one chunk at a time and cannot remove that.
//! A zstd stream over the whole recording does (its window spans the
//! chunks of a batch), for about a tenth of the bytes (docs/records.md).
//! Decompressed, the stream is a valid `.rrd` byte for byte as rerun writes
//! it; the daemon serves it decompressed (`GET /runs/{id}/recording.rrd`)
//! and `zstd -d` gives the file `rerun` opens.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use rerun::external::re_build_info::CrateVersion;
use rerun::external::re_log_encoding::{Encoder, EncodingOptions};
use rerun::external::re_log_types::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};

use crate::RecorderError;

/// zstd level of the recording (level 3: a 1 kHz run costs a few percent
/// of a core; see `records-bench`).
pub const RRD_ZSTD_LEVEL: i32 = 3;
/// zstd window, log2 bytes (16 MiB): spans the chunks of one gathered
/// batch of every entity, so the timelines they share are stored once.
pub const RRD_ZSTD_WINDOW_LOG: u32 = 24;

type Stream = zstd::stream::write::Encoder<'static, BufWriter<File>>;

struct State {
    encoder: Option<Encoder<Stream>>,
    error: Option<String>,
}

/// The sink (owned by the run's `RecordingStream`).
pub(crate) struct ZstdRrdSink {
    state: Arc<Mutex<State>>,
}

/// The recorder's hold on the same file: [`ZstdRrdFile::finish`] ends it.
pub(crate) struct ZstdRrdFile {
    state: Arc<Mutex<State>>,
    path: PathBuf,
}

fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    state.lock().unwrap_or_else(|e| e.into_inner())
}

/// Rerun's encoder over a zstd stream into `file`, as every kept
/// `.rrd.zst` is written (the recorder's sink and the twin's rewrite).
pub(crate) fn encoder(
    file: File,
    per_chunk: EncodingOptions,
) -> std::io::Result<Result<Encoder<Stream>, String>> {
    let mut stream = zstd::stream::write::Encoder::new(BufWriter::new(file), RRD_ZSTD_LEVEL)?;
    stream.window_log(RRD_ZSTD_WINDOW_LOG)?;
    Ok(Encoder::new_eager(CrateVersion::LOCAL, per_chunk, stream).map_err(|e| e.to_string()))
}

/// Creates `path` and a sink writing rerun messages into it as a zstd
/// stream; `per_chunk`: rerun's own per-message encoding (LZ4 or none).
pub(crate) fn create(
    path: &Path,
    per_chunk: EncodingOptions,
) -> Result<(ZstdRrdSink, ZstdRrdFile), RecorderError> {
    let io = |source: std::io::Error| RecorderError::Write {
        path: path.to_owned(),
        source,
    };
    let file = File::create(path).map_err(io)?;
    let encoder = encoder(file, per_chunk)
        .map_err(io)?
        .map_err(|e| RecorderError::Encode(e.to_string()))?;
    let state = Arc::new(Mutex::new(State {
        encoder: Some(encoder),
        error: None,
    }));
    Ok((
        ZstdRrdSink {
            state: state.clone(),
        },
        ZstdRrdFile {
            state,
            path: path.to_owned(),
        },
    ))
}

impl LogSink for ZstdRrdSink {
    fn send(&self, msg: LogMsg) {
        let mut state = lock(&self.state);
        let result = match state.encoder.as_mut() {
            Some(encoder) => encoder.append(&msg).map(|_| ()).map_err(|e| e.to_string()),
            None => Err("a message came after the recording was closed".to_owned()),
        };
        if let Err(e) = result {
            state.error.get_or_insert(e);
        }
    }

    /// Ends the current zstd block, so the file holds every message so far.
    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut state = lock(&self.state);
        match state.encoder.as_mut() {
            Some(encoder) => encoder
                .flush_blocking()
                .map_err(|e| SinkFlushError::Failed {
                    message: e.to_string(),
                }),
            None => Ok(()),
        }
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

/// Writes rerun's footer, ends the zstd frame and syncs the file.
pub(crate) fn end(mut encoder: Encoder<Stream>) -> Result<(), String> {
    encoder.finish().map_err(|e| e.to_string())?;
    let stream = encoder.into_inner().map_err(|e| e.to_string())?;
    let mut file = stream.finish().map_err(|e| e.to_string())?;
    file.flush().map_err(|e| e.to_string())?;
    file.get_ref().sync_all().map_err(|e| e.to_string())
}

impl ZstdRrdFile {
    /// Writes rerun's footer, ends the zstd frame and syncs the file (unless
    /// the sink, dropped with its recording, did); the first error of the
    /// whole recording, if any.
    pub(crate) fn finish(self) -> Result<(), RecorderError> {
        let mut state = lock(&self.state);
        if let Some(encoder) = state.encoder.take()
            && let Err(e) = end(encoder)
        {
            state.error.get_or_insert(e);
        }
        match state.error.take() {
            Some(e) => Err(RecorderError::Encode(format!(
                "{}: {e}",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }
}

impl Drop for ZstdRrdSink {
    /// The recording dropped its sink: the file is ended here (its error
    /// kept for [`ZstdRrdFile::finish`]), so even a recorder that was never
    /// finished leaves a complete file.
    fn drop(&mut self) {
        let mut state = lock(&self.state);
        if let Some(encoder) = state.encoder.take()
            && let Err(e) = end(encoder)
        {
            state.error.get_or_insert(e);
        }
    }
}
