//! A run's records in the field's formats, produced on request from the
//! samples file the daemon keeps: Parquet ([`parquet`]) and MCAP
//! ([`mcap`]). Each is written on a blocking thread into a bounded channel
//! that is the HTTP body ([`stream_body`]): memory is one row group / one
//! chunk plus a few 64 KiB pieces, whatever the run's length, and a client
//! that goes away stops the writer.

pub mod mcap;
pub mod parquet;

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use ankle_records::{RecordError, SampleRow};
use axum::body::{Body, Bytes};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;

/// Bytes handed to the body at a time.
const PIECE_BYTES: usize = 64 * 1024;
/// Pieces in flight between the writer and the connection.
const PIECES_IN_FLIGHT: usize = 8;

/// The rows of a samples file, in file order. A missing file is no rows
/// (a queued run). `tolerate_tail`: the run is still being written, so a
/// last row cut short ends the rows instead of failing them.
pub fn read_rows(
    path: &Path,
    tolerate_tail: bool,
) -> Result<Box<dyn Iterator<Item = Result<SampleRow, RecordError>> + Send>, RecordError> {
    let file = match ankle_analysis::samples_file::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Box::new(std::iter::empty())),
        Err(e) => return Err(e.into()),
    };
    let rows = ankle_analysis::samples_csv::reader(file)
        .into_deserialize::<SampleRow>()
        .map(|r| r.map_err(|e| RecordError::Io(io::Error::other(e))));
    if tolerate_tail {
        Ok(Box::new(
            rows.map_while(Result::ok).map(Ok::<SampleRow, RecordError>),
        ))
    } else {
        Ok(Box::new(rows))
    }
}

/// The text of a kept file (the samples CSV, the `.rrd`) as the HTTP body,
/// decompressed as it is sent (the daemon keeps them as zstd streams; a
/// file still being written ends at its last complete block).
pub fn decompressed_body(what: String, path: PathBuf) -> Body {
    stream_body(what, move |out| {
        let mut text = ankle_analysis::samples_file::open(&path)?;
        io::copy(&mut text, out)?;
        Ok(())
    })
}

/// A `Write` whose bytes become the HTTP body, piece by piece.
#[derive(Debug)]
pub struct BodyWriter {
    tx: mpsc::Sender<Result<Bytes, io::Error>>,
    piece: Vec<u8>,
}

impl BodyWriter {
    fn send_piece(&mut self) -> io::Result<()> {
        if self.piece.is_empty() {
            return Ok(());
        }
        let piece = std::mem::replace(&mut self.piece, Vec::with_capacity(PIECE_BYTES));
        self.tx
            .blocking_send(Ok(Bytes::from(piece)))
            .map_err(|_| io::Error::new(io::ErrorKind::BrokenPipe, "the client went away"))
    }
}

impl Write for BodyWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.piece.extend_from_slice(buf);
        if self.piece.len() >= PIECE_BYTES {
            self.send_piece()?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.send_piece()
    }
}

/// A body written by `produce` on a blocking thread. A failure after the
/// first bytes ends the body with an error (the client sees a cut
/// transfer, never a well-formed but short file); it is logged unless the
/// client itself went away.
pub fn stream_body<F>(what: String, produce: F) -> Body
where
    F: FnOnce(&mut BodyWriter) -> Result<(), RecordError> + Send + 'static,
{
    let (tx, rx) = mpsc::channel(PIECES_IN_FLIGHT);
    let error_tx = tx.clone();
    tokio::task::spawn_blocking(move || {
        let mut writer = BodyWriter {
            tx,
            piece: Vec::with_capacity(PIECE_BYTES),
        };
        let result = produce(&mut writer).and_then(|()| Ok(writer.flush()?));
        match result {
            Ok(()) => {}
            Err(RecordError::Io(e)) if e.kind() == io::ErrorKind::BrokenPipe => {}
            Err(e) => {
                tracing::warn!(target: "ankle_daemon::records", "{what}: {e}");
                let _ = error_tx.blocking_send(Err(io::Error::other(e.to_string())));
            }
        }
    });
    Body::from_stream(ReceiverStream::new(rx))
}
