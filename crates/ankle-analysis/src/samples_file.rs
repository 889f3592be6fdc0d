//! A samples file on disk, plain or zstd-compressed: the daemon keeps each
//! run's samples CSV as a zstd stream (`runs/<id>.csv.zst`), older records
//! and `simulate --csv` are plain text. [`open`] tells them apart by the
//! first four bytes and gives the CSV text either way.
//!
//! A compressed file that is still being written (a running run), or that a
//! crash cut short, ends with an incomplete frame: the text ends where its
//! last complete block ends (the writer flushes a block at least every
//! 100 ms, so that is the moment before) instead of failing — the same as a
//! plain file whose last row is cut short, which the CSV readers already
//! stop at.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Write};
use std::path::Path;

/// The first four bytes of a zstd frame.
pub const ZSTD_MAGIC: [u8; 4] = [0x28, 0xB5, 0x2F, 0xFD];

/// zstd level of the files the daemon keeps: level 3 writes a 1 kHz run's
/// samples at well under 1 % of a core; higher levels gain little on this
/// data (see `records-bench`).
pub const ZSTD_LEVEL: i32 = 3;

/// Whether the file at `path` starts with a zstd frame.
pub fn is_zstd(path: &Path) -> io::Result<bool> {
    let mut head = [0u8; 4];
    let mut f = File::open(path)?;
    let mut got = 0;
    while got < head.len() {
        match f.read(&mut head[got..])? {
            0 => break,
            n => got += n,
        }
    }
    Ok(got == head.len() && head == ZSTD_MAGIC)
}

/// The text of the samples file at `path` (decompressed when it is a zstd
/// stream; see the module documentation for a stream cut short).
pub fn open(path: &Path) -> io::Result<Box<dyn BufRead + Send>> {
    let compressed = is_zstd(path)?;
    let file = File::open(path)?;
    if compressed {
        let decoder = zstd::stream::read::Decoder::new(file)?;
        Ok(Box::new(BufReader::new(UntilCut { inner: decoder })))
    } else {
        Ok(Box::new(BufReader::new(file)))
    }
}

/// A file written plain, or as a zstd stream when its name ends in `.zst`
/// (call [`FileWriter::finish`] to end the stream).
pub enum FileWriter {
    /// Plain text.
    Plain(io::BufWriter<File>),
    /// A zstd stream at [`ZSTD_LEVEL`].
    Zstd(zstd::stream::write::Encoder<'static, File>),
}

impl std::fmt::Debug for FileWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Plain(_) => "FileWriter::Plain",
            Self::Zstd(_) => "FileWriter::Zstd",
        })
    }
}

impl FileWriter {
    /// Create (truncate) `path`: a zstd stream when it ends in `.zst`.
    pub fn create(path: &Path) -> io::Result<Self> {
        let file = File::create(path)?;
        if path.extension().is_some_and(|e| e == "zst") {
            Ok(Self::Zstd(zstd::stream::write::Encoder::new(
                file, ZSTD_LEVEL,
            )?))
        } else {
            Ok(Self::Plain(io::BufWriter::new(file)))
        }
    }

    /// Everything written, the stream ended, the file flushed.
    pub fn finish(self) -> io::Result<()> {
        match self {
            Self::Plain(mut w) => w.flush(),
            Self::Zstd(z) => z.finish()?.flush(),
        }
    }
}

impl io::Write for FileWriter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Self::Plain(w) => w.write(buf),
            Self::Zstd(z) => z.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Self::Plain(w) => w.flush(),
            Self::Zstd(z) => z.flush(),
        }
    }
}

/// A zstd reader whose end is the end of the last complete block: an
/// incomplete last frame (a file being written) is the end of the data,
/// not an error. Any other error is one.
struct UntilCut<R> {
    inner: R,
}

impl<R: Read> Read for UntilCut<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.inner.read(buf) {
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => Ok(0),
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_and_compressed_files_read_the_same_and_a_cut_stream_ends_at_its_last_block() {
        let dir = std::env::temp_dir().join(format!("ankle-samples-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text: String = (0..2000).map(|i| format!("{i},{}\n", i * 7)).collect();
        let plain = dir.join("a.csv");
        std::fs::write(&plain, &text).unwrap();
        let packed = dir.join("a.csv.zst");
        let mut enc = zstd::Encoder::new(File::create(&packed).unwrap(), ZSTD_LEVEL).unwrap();
        enc.write_all(text.as_bytes()[..10_000].as_ref()).unwrap();
        enc.flush().unwrap();
        let cut_at = std::fs::metadata(&packed).unwrap().len();
        enc.write_all(text.as_bytes()[10_000..].as_ref()).unwrap();
        enc.finish().unwrap();
        let read = |p: &Path| {
            let mut s = String::new();
            open(p).unwrap().read_to_string(&mut s).unwrap();
            s
        };
        assert!(!is_zstd(&plain).unwrap() && is_zstd(&packed).unwrap());
        assert_eq!(read(&plain), text);
        assert_eq!(read(&packed), text);
        // A writer that flushed once and was then cut: the first block's text.
        let cut = dir.join("cut.csv.zst");
        let bytes = std::fs::read(&packed).unwrap();
        std::fs::write(&cut, &bytes[..cut_at as usize]).unwrap();
        assert_eq!(read(&cut), text[..10_000]);
        std::fs::remove_dir_all(&dir).ok();
    }
}
