//! The byte link of `serve`: a pseudo-terminal it creates, an existing
//! serial device, or a TCP listener; one reader thread decoding host frames,
//! one writer thread pacing bytes like an 8N1 UART when `--baud` is given.
//!
//! The UART is modelled on the bench loop's side, in virtual line time:
//! each frame is scheduled on the wire when it is queued (after the frames
//! before it, at the line rate), and the transmit buffer's fill is the
//! frames whose scheduled end has not passed yet ([`Link::on_wire`]) — so
//! whether a frame fits depends on the line rate only, never on when the
//! writer thread happens to be scheduled. The writer thread delivers each
//! frame at its scheduled end or, when it was held up (a loaded machine, a
//! host that did not read), as soon as it runs again, several frames in one
//! write: late, never lost.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use ankle_protocol::{Envelope, HostToMcu, McuDecoder};
use serialport::{SerialPort, TTYPort};

/// Where `serve` speaks the protocol.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// A new pseudo-terminal; its slave path is printed, and symlinked at `link` if given.
    Pty {
        /// Symlink to create to the slave side.
        link: Option<PathBuf>,
    },
    /// An existing serial device (8N1 at `baud`).
    Device {
        /// Device path.
        path: String,
        /// Baud rate.
        baud: u32,
    },
    /// Listen on this TCP address; one host at a time.
    Tcp(String),
}

/// What the reader threads hand to the bench loop.
#[derive(Debug)]
pub enum Inbound {
    /// A decoded host message.
    Message(Envelope<HostToMcu>),
    /// A host connected (TCP) — informative.
    Connected(String),
    /// The host went away (TCP EOF / error) — informative.
    Disconnected(String),
    /// Frames the decoder rejected since the last report.
    BadFrames(u64),
}

/// The open link.
#[derive(Debug)]
pub struct Link {
    /// Host messages, in arrival order.
    pub inbound: Receiver<Inbound>,
    outbound: Sender<Outgoing>,
    in_flight: Arc<AtomicUsize>,
    /// The virtual UART, when `--baud` paces the link.
    line: Option<Line>,
    /// Human-readable description (PTY slave path, device, address).
    pub description: String,
    /// The slave side of our PTY, held open so that the link survives a
    /// host closing and reopening it (and keeps its raw settings).
    _pty_slave: Option<TTYPort>,
}

/// A frame for the writer thread and when the wire has delivered it.
#[derive(Debug)]
struct Outgoing {
    frame: Vec<u8>,
    /// Scheduled end of the frame on a paced line (`None`: at once).
    deliver_at: Option<Instant>,
}

/// The virtual 8N1 UART of a paced link (see the module documentation).
#[derive(Debug)]
struct Line {
    byte_time: Duration,
    /// When the last frame scheduled leaves the wire.
    busy_until: Instant,
    /// Scheduled ends of the frames still on the wire (transmit buffer).
    ends: VecDeque<Instant>,
}

impl Line {
    fn schedule(&mut self, now: Instant, len: usize) -> Instant {
        let start = self.busy_until.max(now);
        self.busy_until = start + self.byte_time * len as u32;
        self.ends.push_back(self.busy_until);
        self.busy_until
    }

    fn on_wire(&mut self, now: Instant) -> usize {
        while self.ends.front().is_some_and(|end| *end <= now) {
            self.ends.pop_front();
        }
        self.ends.len()
    }
}

impl Link {
    /// Frames queued for the writer thread and not yet written (how far
    /// the host's reading lags).
    pub fn in_flight(&self) -> usize {
        self.in_flight.load(Ordering::Acquire)
    }

    /// Frames in the transmit buffer: on a paced link those whose scheduled
    /// end on the wire has not passed; an unpaced line is infinitely fast.
    pub fn on_wire(&mut self) -> usize {
        self.line
            .as_mut()
            .map_or(0, |line| line.on_wire(Instant::now()))
    }

    /// Queue one frame for the wire.
    pub fn send(&mut self, frame: Vec<u8>) {
        let deliver_at = self
            .line
            .as_mut()
            .map(|line| line.schedule(Instant::now(), frame.len()));
        self.in_flight.fetch_add(1, Ordering::AcqRel);
        if self.outbound.send(Outgoing { frame, deliver_at }).is_err() {
            // The writer thread is gone (the process is ending).
            self.in_flight.fetch_sub(1, Ordering::AcqRel);
        }
    }
}

/// Open `endpoint`; `pace_baud` paces the writer like an 8N1 UART of that rate.
pub fn open_link(endpoint: &Endpoint, pace_baud: Option<u32>) -> anyhow::Result<Link> {
    let (in_tx, inbound) = mpsc::channel();
    let (outbound, out_rx) = mpsc::channel::<Outgoing>();
    let in_flight = Arc::new(AtomicUsize::new(0));
    let line = pace_baud.map(|baud| Line {
        byte_time: byte_time(baud),
        busy_until: Instant::now(),
        ends: VecDeque::new(),
    });
    match endpoint {
        Endpoint::Pty { link } => {
            let (master, slave) = TTYPort::pair()?;
            let slave_path = slave
                .name()
                .ok_or_else(|| anyhow::anyhow!("the new pseudo-terminal has no name"))?;
            if let Some(link) = link {
                make_symlink(Path::new(&slave_path), link)?;
            }
            let mut reader = master.try_clone_native()?;
            reader.set_timeout(Duration::from_millis(100))?;
            spawn_reader(reader, in_tx);
            spawn_writer(PortSink(master), out_rx, in_flight.clone());
            Ok(Link {
                inbound,
                outbound,
                in_flight,
                line,
                description: slave_path,
                _pty_slave: Some(slave),
            })
        }
        Endpoint::Device { path, baud } => {
            let port = serialport::new(path, *baud)
                .timeout(Duration::from_millis(100))
                .open_native()?;
            let reader = port.try_clone_native()?;
            spawn_reader(reader, in_tx);
            spawn_writer(PortSink(port), out_rx, in_flight.clone());
            Ok(Link {
                inbound,
                outbound,
                in_flight,
                line,
                description: path.clone(),
                _pty_slave: None,
            })
        }
        Endpoint::Tcp(addr) => {
            let listener = TcpListener::bind(addr)?;
            let description = listener.local_addr()?.to_string();
            let current: Arc<Mutex<Option<TcpStream>>> = Arc::new(Mutex::new(None));
            spawn_acceptor(listener, current.clone(), in_tx);
            spawn_writer(TcpSink(current), out_rx, in_flight.clone());
            Ok(Link {
                inbound,
                outbound,
                in_flight,
                line,
                description,
                _pty_slave: None,
            })
        }
    }
}

/// Wire time of one byte of an 8N1 UART (start + 8 data + stop bits).
fn byte_time(baud: u32) -> Duration {
    Duration::from_secs_f64(10.0 / f64::from(baud.max(1)))
}

fn make_symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(link) {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    std::os::unix::fs::symlink(target, link)
}

/// Decode host frames from `port` until the channel closes. Frames that
/// fail to decode are counted and reported.
fn spawn_reader<R: Read + Send + 'static>(mut port: R, tx: Sender<Inbound>) {
    thread::spawn(move || {
        let mut decoder = McuDecoder::new();
        let mut buf = [0u8; 1024];
        let mut bad_reported = 0u64;
        loop {
            let n = match port.read(&mut buf) {
                Ok(0) => {
                    // A PTY master with no slave open; wait for a host.
                    thread::sleep(Duration::from_millis(20));
                    continue;
                }
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::TimedOut | ErrorKind::Interrupted | ErrorKind::WouldBlock
                    ) =>
                {
                    continue;
                }
                Err(_) => {
                    thread::sleep(Duration::from_millis(20));
                    continue;
                }
            };
            if !forward(&mut decoder, &buf[..n], &tx, &mut bad_reported) {
                return;
            }
        }
    });
}

/// Decode `bytes` and forward the messages; false when the bench loop is gone.
fn forward(
    decoder: &mut McuDecoder,
    bytes: &[u8],
    tx: &Sender<Inbound>,
    bad_reported: &mut u64,
) -> bool {
    let mut alive = true;
    decoder.push(bytes, |env| {
        alive &= tx.send(Inbound::Message(env)).is_ok();
    });
    let bad = decoder.counters().frames_bad();
    if bad > *bad_reported {
        alive &= tx.send(Inbound::BadFrames(bad - *bad_reported)).is_ok();
        *bad_reported = bad;
    }
    alive
}

fn spawn_acceptor(
    listener: TcpListener,
    current: Arc<Mutex<Option<TcpStream>>>,
    tx: Sender<Inbound>,
) {
    thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let peer = stream
                .peer_addr()
                .map_or_else(|_| "?".to_owned(), |a| a.to_string());
            let _ = stream.set_nodelay(true);
            let Ok(reader) = stream.try_clone() else {
                continue;
            };
            *current.lock().unwrap_or_else(|e| e.into_inner()) = Some(stream);
            if tx.send(Inbound::Connected(peer.clone())).is_err() {
                return;
            }
            let tx = tx.clone();
            thread::spawn(move || tcp_reader(reader, peer, tx));
        }
    });
}

fn tcp_reader(mut stream: TcpStream, peer: String, tx: Sender<Inbound>) {
    let mut decoder = McuDecoder::new();
    let mut buf = [0u8; 1024];
    let mut bad_reported = 0u64;
    loop {
        match stream.read(&mut buf) {
            Ok(0) | Err(_) => {
                let _ = tx.send(Inbound::Disconnected(peer));
                return;
            }
            Ok(n) => {
                if !forward(&mut decoder, &buf[..n], &tx, &mut bad_reported) {
                    return;
                }
            }
        }
    }
}

/// Where the writer puts bytes.
trait Sink: Send + 'static {
    fn write_frame(&mut self, frame: &[u8]) -> std::io::Result<()>;
}

struct PortSink(TTYPort);

impl Sink for PortSink {
    /// Write the whole frame, waiting as long as the other side does not
    /// read (a UART's transmitter waits for nobody, but a PTY's buffer is
    /// finite): the bench loop sees the frames pile up and drops telemetry
    /// unless the host paces it.
    fn write_frame(&mut self, frame: &[u8]) -> std::io::Result<()> {
        let mut rest = frame;
        while !rest.is_empty() {
            match self.0.write(rest) {
                Ok(n) => rest = &rest[n..],
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::TimedOut | ErrorKind::Interrupted | ErrorKind::WouldBlock
                    ) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}

struct TcpSink(Arc<Mutex<Option<TcpStream>>>);

impl Sink for TcpSink {
    fn write_frame(&mut self, frame: &[u8]) -> std::io::Result<()> {
        let mut guard = self.0.lock().unwrap_or_else(|e| e.into_inner());
        match guard.as_mut() {
            // No host connected: the bytes go nowhere, as on an unplugged UART.
            None => Ok(()),
            Some(s) => {
                let r = s.write_all(frame);
                if r.is_err() {
                    *guard = None;
                }
                r
            }
        }
    }
}

fn spawn_writer<S: Sink>(mut sink: S, rx: Receiver<Outgoing>, in_flight: Arc<AtomicUsize>) {
    thread::spawn(move || {
        let mut batch = Vec::new();
        let mut held: Option<Outgoing> = None;
        loop {
            let Some(first) = held.take().or_else(|| rx.recv().ok()) else {
                return;
            };
            if let Some(at) = first.deliver_at {
                let now = Instant::now();
                if at > now {
                    thread::sleep(at - now);
                }
            }
            // Everything else already due goes in the same write.
            batch.clear();
            batch.extend_from_slice(&first.frame);
            let mut frames = 1;
            while let Ok(next) = rx.try_recv() {
                if next.deliver_at.is_some_and(|at| at > Instant::now()) {
                    held = Some(next);
                    break;
                }
                batch.extend_from_slice(&next.frame);
                frames += 1;
            }
            // A write error (host gone) loses the frames, like bytes on a
            // disconnected wire; the bench loop keeps running.
            let _ = sink.write_frame(&batch);
            in_flight.fetch_sub(frames, Ordering::AcqRel);
        }
    });
}
