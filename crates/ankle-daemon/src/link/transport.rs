//! Opening the byte stream to the MCU: a serial device (or pseudo-terminal),
//! or a TCP connection.
//!
//! A serial device is served by two threads of blocking I/O of its own
//! ([`serial_bridge`]), and the link's runtime sees only an in-memory pipe:
//! the thread that sends the heartbeat never polls or reads a tty. That is
//! deliberate. On Linux, `poll` and `read` on a tty (`n_tty_poll`,
//! `n_tty_read`) wait for the tty's receive work (`flush_to_ldisc`, run by an
//! `events_unbound` kworker at the normal priority) — measured: a real-time
//! link thread sat in that wait (`__flush_work`, state D) for up to 400 ms
//! with the machine's cores saturated, so the heartbeat was late although
//! the thread had the CPU whenever it could run. A plain `write(2)` to the tty
//! never waits for that work, so the writer thread (real-time, like the
//! link) sends each frame when the link hands it over.

use std::fmt;
use std::io::{Read, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, DuplexStream};

use super::priority::{LINK_RT_PRIORITY, raise_current_thread};

/// How long the serial reader waits for bytes before it looks whether the
/// session ended (its thread then exits and closes its descriptor).
const SERIAL_READ_TIMEOUT: Duration = Duration::from_millis(50);
/// Bytes the in-memory pipe between the serial threads and the link holds
/// in each direction (the tty's own buffers come behind it).
const BRIDGE_BUFFER: usize = 64 * 1024;

/// Where the bench is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkTarget {
    /// A serial device or pseudo-terminal (symlinks are followed).
    Serial {
        /// Device path, e.g. `/dev/ttyUSB0`.
        path: String,
        /// Baud rate (8N1).
        baud: u32,
    },
    /// A TCP address (`ankle-emulator serve --tcp ADDR`).
    Tcp(String),
}

impl fmt::Display for LinkTarget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Serial { path, baud } => write!(f, "{path}@{baud}"),
            Self::Tcp(addr) => write!(f, "tcp://{addr}"),
        }
    }
}

/// A duplex byte stream to the MCU.
pub trait Duplex: AsyncRead + AsyncWrite + Send {}
impl<T: AsyncRead + AsyncWrite + Send> Duplex for T {}

/// Open the stream to `target`.
pub async fn open_transport(target: &LinkTarget) -> std::io::Result<Pin<Box<dyn Duplex>>> {
    match target {
        LinkTarget::Serial { path, baud } => {
            // Not exclusive: a virtual MCU keeps its own handle on the slave
            // side of its pseudo-terminal, and a restarted daemon must be
            // able to open it again. This open sets the line (raw, 8N1, baud).
            let reader = tokio_serial::new(path, *baud)
                .exclusive(false)
                .timeout(SERIAL_READ_TIMEOUT)
                .open_native()
                .map_err(std::io::Error::other)?;
            // A second, plain descriptor of the same line for writing: its
            // writes are bare write(2) calls, never preceded by a poll.
            let writer = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .custom_flags(nix::fcntl::OFlag::O_NOCTTY.bits())
                .open(path)?;
            Ok(Box::pin(serial_bridge(reader, writer)?))
        }
        LinkTarget::Tcp(addr) => {
            let stream = tokio::net::TcpStream::connect(addr).await?;
            stream.set_nodelay(true)?;
            Ok(Box::pin(stream))
        }
    }
}

/// Serve a serial line through two threads of blocking I/O, returning the
/// link's end of an in-memory pipe. The reader thread forwards what the line
/// receives; the writer thread writes what the link sends, frame by frame as
/// handed over. When the link drops its end, the writer thread ends, and the
/// reader thread within [`SERIAL_READ_TIMEOUT`]; when the line closes
/// the link reads EOF, when it fails the link reads the line's error.
fn serial_bridge(
    mut line_in: impl Read + Send + 'static,
    mut line_out: impl Write + Send + 'static,
) -> std::io::Result<BridgeEnd> {
    // Dropping the link's end closes both directions (the writer thread
    // reads EOF); the reader thread closes its direction by shutting it down.
    let (link_end, bridge_end) = tokio::io::duplex(BRIDGE_BUFFER);
    let (mut from_link, mut to_link) = tokio::io::split(bridge_end);
    let ended = Arc::new(AtomicBool::new(false));
    let writer_ended = ended.clone();
    let failure = Arc::new(OnceLock::new());
    let (read_failure, write_failure) = (failure.clone(), failure.clone());
    std::thread::Builder::new()
        .name("bench-link-tx".into())
        .spawn(move || {
            raise_current_thread(LINK_RT_PRIORITY);
            let mut buf = vec![0u8; 4096];
            loop {
                let n = match futures::executor::block_on(from_link.read(&mut buf)) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => n,
                };
                if let Err(e) = line_out.write_all(&buf[..n]) {
                    let _ = write_failure.set((e.kind(), format!("serial write: {e}")));
                    break;
                }
            }
            writer_ended.store(true, Ordering::Release);
        })?;
    std::thread::Builder::new()
        .name("bench-link-rx".into())
        .spawn(move || {
            raise_current_thread(LINK_RT_PRIORITY);
            let mut buf = vec![0u8; 4096];
            while !ended.load(Ordering::Acquire) {
                let n = match line_in.read(&mut buf) {
                    Ok(0) => break,
                    Ok(n) => n,
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::TimedOut
                                | std::io::ErrorKind::WouldBlock
                                | std::io::ErrorKind::Interrupted
                        ) =>
                    {
                        continue;
                    }
                    Err(e) => {
                        let _ = read_failure.set((e.kind(), e.to_string()));
                        break;
                    }
                };
                if futures::executor::block_on(to_link.write_all(&buf[..n])).is_err() {
                    break;
                }
            }
            // The link reads EOF: the line closed or failed.
            let _ = futures::executor::block_on(to_link.shutdown());
        })?;
    Ok(BridgeEnd {
        pipe: link_end,
        failure,
    })
}

/// The link's end of a served serial line: the pipe, and at its end the
/// line's error (if it failed) instead of a plain EOF.
#[derive(Debug)]
pub struct BridgeEnd {
    pipe: DuplexStream,
    failure: Arc<OnceLock<(std::io::ErrorKind, String)>>,
}

impl AsyncRead for BridgeEnd {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut tokio::io::ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let before = buf.filled().len();
        let this = &mut *self;
        match Pin::new(&mut this.pipe).poll_read(cx, buf) {
            Poll::Ready(Ok(())) if buf.filled().len() == before && buf.remaining() > 0 => {
                match this.failure.get() {
                    Some((kind, text)) => {
                        Poll::Ready(Err(std::io::Error::new(*kind, text.clone())))
                    }
                    None => Poll::Ready(Ok(())),
                }
            }
            other => other,
        }
    }
}

impl AsyncWrite for BridgeEnd {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.pipe).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.pipe).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.pipe).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bridge carries both directions, in order, and ends the link's
    /// stream (EOF) when the line closes.
    #[tokio::test]
    async fn the_serial_bridge_carries_both_ways_and_ends_with_the_line() {
        let (line_rx, mut mcu_tx) = std::io::pipe().expect("pipe");
        let (mut mcu_rx, line_tx) = std::io::pipe().expect("pipe");
        let mut link = serial_bridge(line_rx, line_tx).expect("bridge");
        mcu_tx.write_all(b"from the mcu").expect("write");
        let mut got = [0u8; 12];
        link.read_exact(&mut got).await.expect("read");
        assert_eq!(&got, b"from the mcu");
        link.write_all(b"heartbeat").await.expect("write");
        let mut sent = [0u8; 9];
        tokio::task::spawn_blocking(move || {
            mcu_rx.read_exact(&mut sent).expect("read");
            sent
        })
        .await
        .map(|sent| assert_eq!(&sent, b"heartbeat"))
        .expect("reader");
        drop(mcu_tx);
        let mut rest = Vec::new();
        link.read_to_end(&mut rest).await.expect("eof");
        assert!(rest.is_empty());
    }

    /// A line that fails ends the link's stream with the line's error.
    #[tokio::test]
    async fn a_failing_line_ends_the_stream_with_its_error() {
        struct Broken;
        impl Read for Broken {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("the adapter is gone"))
            }
        }
        let (_mcu_rx, line_tx) = std::io::pipe().expect("pipe");
        let mut link = serial_bridge(Broken, line_tx).expect("bridge");
        let mut buf = [0u8; 8];
        let err = link.read(&mut buf).await.expect_err("the line's error");
        assert!(err.to_string().contains("the adapter is gone"), "{err}");
    }

    /// The link's end dropped (the session ended): the writer thread ends
    /// and closes its side of the line.
    #[tokio::test]
    async fn dropping_the_links_end_closes_the_line() {
        let (line_rx, _mcu_tx) = std::io::pipe().expect("pipe");
        let (mut mcu_rx, line_tx) = std::io::pipe().expect("pipe");
        let link = serial_bridge(line_rx, line_tx).expect("bridge");
        drop(link);
        let rest = tokio::task::spawn_blocking(move || {
            let mut rest = Vec::new();
            mcu_rx.read_to_end(&mut rest).map(|_| rest)
        })
        .await
        .expect("reader")
        .expect("EOF");
        assert!(rest.is_empty());
    }
}
