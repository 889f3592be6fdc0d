//! Opening the byte stream to the MCU: a serial device (or pseudo-terminal)
//! through tokio-serial, or a TCP connection.

use std::fmt;
use std::pin::Pin;

use tokio::io::{AsyncRead, AsyncWrite};
use tokio_serial::SerialPortBuilderExt;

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
            // able to open it again.
            let port = tokio_serial::new(path, *baud)
                .exclusive(false)
                .open_native_async()
                .map_err(std::io::Error::other)?;
            Ok(Box::pin(port))
        }
        LinkTarget::Tcp(addr) => {
            let stream = tokio::net::TcpStream::connect(addr).await?;
            stream.set_nodelay(true)?;
            Ok(Box::pin(stream))
        }
    }
}
