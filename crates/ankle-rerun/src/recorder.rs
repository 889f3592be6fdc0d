//! One recording per run: the `.rrd` file sink (loses nothing; by default
//! the `.rrd` as one zstd stream, [`crate::rrd_zstd`]) and the optional
//! live gRPC sink (drops and counts what it cannot take).
//!
//! The caller (the daemon's run manager) only appends to an in-memory batch
//! and hands full batches to two dedicated threads through channels, so
//! neither the file nor a slow, absent or dead viewer can block the serial
//! link or the run:
//!
//! ```text
//! push_sample ─▶ batch ─┬─ unbounded channel ─▶ file thread ─▶ RecordingStream ─▶ zstd .rrd sink (<id>.rrd.zst)
//!                       └─ bounded, try_send ─▶ live thread ─▶ RecordingStream ─▶ LiveSink ─▶ GrpcSink
//!                            (full: drop + count)   (not connected: drop + count)
//! ```
//!
//! The two streams are separate `RecordingStream`s with the same application
//! id (`ankle-hil`) and recording id (the run id), so a viewer that has both
//! the live stream and the file sees one recording.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use ankle_protocol::{ActuatorModel, Configure, MAX_PMAS_PER_SIDE};
use rerun::external::re_log_encoding::EncodingOptions;
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_uri::{ProxyUri, RedapUri};
use rerun::log::ChunkBatcherConfig;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::blueprint::blueprint_msgs;
use crate::log::{self as logging, Layout, LinkSample, ReceivedSample, RecordedEvent, SampleBatch};
use crate::rrd_zstd::{self, ZstdRrdFile};
use crate::schematic::{FrameDecimator, SchematicGeometry};

/// Application id of every recording.
pub const APPLICATION_ID: &str = "ankle-hil";

/// Errors of the recorder.
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// The run id cannot name a file.
    #[error(
        "run id {0:?} is not usable as a file name (letters, digits, '-', '_', '.'; 1..=128 chars; no leading '.')"
    )]
    InvalidRunId(String),
    /// The `--rerun` URL is not a rerun gRPC proxy address.
    #[error(
        "live viewer URL {url:?} is not a rerun gRPC proxy address (e.g. rerun+http://127.0.0.1:9876/proxy): {reason}"
    )]
    InvalidLiveUrl {
        /// The URL given.
        url: String,
        /// Why it was refused.
        reason: String,
    },
    /// The `runs/` directory could not be created.
    #[error("cannot create {path}: {source}")]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The `.rrd` file could not be opened.
    #[error("cannot open the recording {path}: {source}")]
    OpenRecording {
        /// The file.
        path: PathBuf,
        /// Rerun's error.
        #[source]
        source: rerun::RecordingStreamError,
    },
    /// Rerun refused data.
    #[error("rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    /// A column could not be serialised.
    #[error("rerun serialisation: {0}")]
    Serialize(#[from] rerun::SerializationError),
    /// The file could not be flushed at the end of the run.
    #[error("flushing the recording failed: {0}")]
    Flush(String),
    /// A recorder thread could not be started.
    #[error("cannot start the {0} thread: {1}")]
    Spawn(&'static str, #[source] std::io::Error),
    /// The recording could not be written.
    #[error("writing the recording {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// Rerun's encoder refused a message.
    #[error("encoding the recording: {0}")]
    Encode(String),
    /// The file thread ended before the run did.
    #[error("the recording thread of {0} stopped unexpectedly")]
    WorkerGone(PathBuf),
}

/// A validated live-viewer address (`--rerun URL`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveTarget {
    url: String,
}

impl LiveTarget {
    /// Checks `url` is a rerun gRPC proxy address, e.g.
    /// `rerun+http://127.0.0.1:9876/proxy`.
    pub fn parse(url: &str) -> Result<Self, RecorderError> {
        parse_proxy(url)?;
        Ok(Self {
            url: url.to_owned(),
        })
    }

    /// The URL.
    pub fn url(&self) -> &str {
        &self.url
    }
}

fn parse_proxy(url: &str) -> Result<ProxyUri, RecorderError> {
    let invalid = |reason: String| RecorderError::InvalidLiveUrl {
        url: url.to_owned(),
        reason,
    };
    match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => Ok(uri),
        Ok(_) => Err(invalid("not a /proxy endpoint".to_owned())),
        Err(e) => Err(invalid(e.to_string())),
    }
}

/// How the `.rrd` of a run is kept on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RrdForm {
    /// `<id>.rrd.zst`: rerun's encoding with its chunks left unencoded,
    /// inside one zstd stream (the default: see [`crate::rrd_zstd`]).
    #[default]
    Zstd,
    /// `<id>.rrd.zst`, each chunk LZ4 as rerun writes it, inside one zstd
    /// stream (in `records-bench` about 15 % fewer bytes than
    /// [`RrdForm::Zstd`], slower to write and to read back).
    ZstdOverLz4,
    /// `<id>.rrd`: rerun's own file sink, each chunk LZ4 (the form before;
    /// opens in `rerun` directly, about ten times the bytes).
    Plain,
}

impl RrdForm {
    /// The file name's ending: `.rrd.zst` or `.rrd`.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Zstd | Self::ZstdOverLz4 => "rrd.zst",
            Self::Plain => "rrd",
        }
    }
}

/// How the daemon records runs (one per daemon).
#[derive(Debug, Clone)]
pub struct RecorderConfig {
    /// `--data-dir`; recordings go to `<data_dir>/runs/<id>.rrd.zst`.
    pub data_dir: PathBuf,
    /// How the file is kept (default: one zstd stream).
    pub rrd_form: RrdForm,
    /// `--rerun URL`: also stream every run live to this viewer.
    pub live: Option<LiveTarget>,
    /// A batch is handed to the sinks when it holds this many samples …
    pub batch_max_samples: usize,
    /// … or when its first sample is this old (host time), whichever is first.
    pub batch_max_age: Duration,
    /// Schematic frames per second of bench time.
    pub schematic_rate_hz: f64,
    /// Batches the live sink may have queued before new ones are dropped.
    pub live_queue_batches: usize,
    /// How long the live thread waits for the viewer at the start of a run
    /// before it drops (and counts) what it cannot deliver.
    pub live_connect_grace: Duration,
    /// How long [`RunRecorder::finish`] waits for the live sink to drain.
    pub live_finish_timeout: Duration,
    /// Bytes the live stream's rerun pipeline may hold before it stops taking
    /// batches (then the live queue fills and new batches are dropped): this
    /// bounds both the memory and the lag behind a slow viewer.
    pub live_max_bytes_in_flight: u64,
}

impl RecorderConfig {
    /// Defaults: batches of ≤ 1000 samples or 50 ms, schematic at 30 Hz,
    /// 256 queued live batches, 8 MiB in the live pipeline, 2 s connect
    /// grace, 3 s live drain at the end.
    pub fn new(data_dir: impl Into<PathBuf>) -> Self {
        Self {
            data_dir: data_dir.into(),
            rrd_form: RrdForm::default(),
            live: None,
            batch_max_samples: 1000,
            batch_max_age: Duration::from_millis(50),
            schematic_rate_hz: 30.0,
            live_queue_batches: 256,
            live_connect_grace: Duration::from_secs(2),
            live_finish_timeout: Duration::from_secs(3),
            live_max_bytes_in_flight: 8 * 1024 * 1024,
        }
    }

    /// Also stream live to the viewer at `url` (see [`LiveTarget::parse`]).
    pub fn with_live_url(mut self, url: &str) -> Result<Self, RecorderError> {
        self.live = Some(LiveTarget::parse(url)?);
        Ok(self)
    }

    /// Where the recording of `run_id` is written.
    pub fn recording_path(&self, run_id: &str) -> Result<PathBuf, RecorderError> {
        recording_path_as(&self.data_dir, run_id, self.rrd_form)
    }
}

/// `<data_dir>/runs/<run_id>.rrd.zst` (the default [`RrdForm`]), after
/// checking the run id is a plain file name.
pub fn recording_path(data_dir: &Path, run_id: &str) -> Result<PathBuf, RecorderError> {
    recording_path_as(data_dir, run_id, RrdForm::default())
}

fn recording_path_as(
    data_dir: &Path,
    run_id: &str,
    form: RrdForm,
) -> Result<PathBuf, RecorderError> {
    let ok_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    let valid = (1..=128).contains(&run_id.len())
        && !run_id.starts_with('.')
        && run_id.chars().all(ok_char);
    if !valid {
        return Err(RecorderError::InvalidRunId(run_id.to_owned()));
    }
    Ok(data_dir
        .join("runs")
        .join(format!("{run_id}.{}", form.extension())))
}

/// What the recorder needs to know about a run.
#[derive(Debug, Clone)]
pub struct RunSetup {
    /// The run id: the recording id and the file name.
    pub run_id: String,
    /// Shown in the viewer (e.g. `"multi-pma-4 sine 20° 1 rad/s"`).
    pub recording_name: Option<String>,
    /// PMAs per side N (1..=4), how many per-PMA series to log.
    pub pmas_per_side: u8,
    /// The PMA model for the per-side force estimate (eq 13) and the schematic.
    pub actuator: ActuatorModel,
    /// Drawing geometry of the schematic.
    pub geometry: SchematicGeometry,
}

impl RunSetup {
    /// A run on the paper's bench with 4 PMAs per side.
    pub fn new(run_id: impl Into<String>) -> Self {
        Self {
            run_id: run_id.into(),
            recording_name: None,
            pmas_per_side: MAX_PMAS_PER_SIDE,
            actuator: ActuatorModel::PAPER,
            geometry: SchematicGeometry::default(),
        }
    }

    /// A run with the bench configuration `cfg` (N, actuator model, geometry).
    pub fn from_configure(run_id: impl Into<String>, cfg: &Configure) -> Self {
        Self {
            pmas_per_side: cfg.pmas_per_side,
            actuator: cfg.actuator,
            geometry: SchematicGeometry::from_configure(cfg),
            ..Self::new(run_id)
        }
    }

    /// Sets the recording's display name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.recording_name = Some(name.into());
        self
    }

    /// N clamped to 1..=4.
    pub fn pmas_per_side(&self) -> u8 {
        self.pmas_per_side.clamp(1, MAX_PMAS_PER_SIDE)
    }
}

/// The host clock now, nanoseconds since the Unix epoch (for
/// [`ReceivedSample::host_time_ns`]).
pub fn host_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// What the live sink delivered and dropped so far.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveStats {
    /// The viewer's address.
    pub url: String,
    /// Whether the gRPC connection is up.
    pub connected: bool,
    /// Samples handed to the viewer's connection.
    pub samples_sent: u64,
    /// Samples dropped: the live queue was full or the viewer was not connected.
    pub samples_dropped: u64,
    /// Rerun messages the live sink dropped because the viewer was not connected.
    pub messages_dropped: u64,
    /// Samples recorded but neither sent nor dropped yet (still queued for,
    /// or being handed to, a slow viewer).
    pub samples_pending: u64,
}

#[derive(Debug, Default)]
struct LiveCounters {
    connected: AtomicBool,
    samples_sent: AtomicU64,
    samples_dropped: AtomicU64,
    messages_dropped: AtomicU64,
}

impl LiveCounters {
    /// The counts now, with `samples` recorded in total.
    fn snapshot(&self, url: &str, samples: u64) -> LiveStats {
        let samples_sent = self.samples_sent.load(Ordering::Relaxed);
        let samples_dropped = self.samples_dropped.load(Ordering::Relaxed);
        LiveStats {
            url: url.to_owned(),
            connected: self.connected.load(Ordering::Relaxed),
            samples_sent,
            samples_dropped,
            messages_dropped: self.messages_dropped.load(Ordering::Relaxed),
            samples_pending: samples.saturating_sub(samples_sent + samples_dropped),
        }
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingSummary {
    /// The run id (= recording id).
    pub run_id: String,
    /// The `.rrd` file, complete and closed.
    pub path: PathBuf,
    /// Samples written: rows of every per-sample entity.
    pub samples: u64,
    /// Schematic frames written.
    pub schematic_frames: u64,
    /// Text log entries written to `events`.
    pub events: u64,
    /// Link-health reports written (rows of each `link/*` entity).
    pub link_reports: u64,
    /// The live sink's counts, when streaming live.
    pub live: Option<LiveStats>,
    /// Whether the live sink drained within `live_finish_timeout`.
    pub live_drained: bool,
}

/// A unit of work for a sink thread.
#[derive(Debug, Clone)]
enum Work {
    Samples(Arc<SampleBatch>),
    Event {
        event: Arc<RecordedEvent>,
        bench_time_us: u64,
    },
    Link {
        health: LinkSample,
        bench_time_us: u64,
        live_dropped_samples: u64,
    },
}

fn apply(rec: &RecordingStream, layout: &Layout, work: &Work) -> Result<(), RecorderError> {
    match work {
        Work::Samples(batch) => logging::log_samples(rec, layout, batch),
        Work::Event {
            event,
            bench_time_us,
        } => logging::log_event(rec, event, *bench_time_us),
        Work::Link {
            health,
            bench_time_us,
            live_dropped_samples,
        } => logging::log_link_health(rec, health, *bench_time_us, *live_dropped_samples),
    }
}

struct LiveHandle {
    url: String,
    tx: Option<SyncSender<Work>>,
    counters: Arc<LiveCounters>,
    done: Receiver<()>,
}

/// Records one run: always to `<data_dir>/runs/<id>.rrd`, optionally live.
///
/// All `push_*` methods return at once (they never wait on a sink); call
/// [`finish`](Self::finish) at the end of the run (it blocks until the file
/// is complete — from async code, use `spawn_blocking`).
pub struct RunRecorder {
    run_id: String,
    path: PathBuf,
    batch_max_samples: usize,
    batch_max_age: Duration,
    live_finish_timeout: Duration,
    pending: SampleBatch,
    pending_since: Option<Instant>,
    decimator: FrameDecimator,
    last_mcu_time_us: u64,
    /// Whether a sample has arrived (until then events without an MCU time wait).
    seen_sample: bool,
    /// Events without an MCU time that came before the first sample.
    early_events: Vec<RecordedEvent>,
    counts: Counts,
    file_tx: Option<Sender<Work>>,
    file_thread: Option<JoinHandle<Result<(), RecorderError>>>,
    live: Option<LiveHandle>,
}

impl std::fmt::Debug for RunRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunRecorder")
            .field("run_id", &self.run_id)
            .field("path", &self.path)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    samples: u64,
    frames: u64,
    events: u64,
    link_reports: u64,
}

impl RunRecorder {
    /// Opens `<data_dir>/runs/<id>.rrd` (creating `runs/`), sends the default
    /// blueprint and the static styling, and, with a live target, starts
    /// streaming to the viewer.
    pub fn start(config: &RecorderConfig, setup: &RunSetup) -> Result<Self, RecorderError> {
        let path = config.recording_path(&setup.run_id)?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| RecorderError::CreateDir {
                path: dir.to_owned(),
                source,
            })?;
        }
        let layout = Layout::new(setup);
        let blueprint = blueprint_msgs(APPLICATION_ID, setup.pmas_per_side())?;
        let open_err = |source| RecorderError::OpenRecording {
            path: path.clone(),
            source,
        };
        let (file_rec, zstd_file) = match config.rrd_form {
            RrdForm::Plain => (builder(setup).save(&path).map_err(open_err)?, None),
            form => {
                let per_chunk = if form == RrdForm::ZstdOverLz4 {
                    EncodingOptions::PROTOBUF_COMPRESSED
                } else {
                    EncodingOptions::PROTOBUF_UNCOMPRESSED
                };
                let (sink, file) = rrd_zstd::create(&path, per_chunk)?;
                let sinks: Vec<Box<dyn LogSink>> = vec![Box::new(sink)];
                let rec = builder(setup).set_sinks(sinks).map_err(open_err)?;
                (rec, Some(file))
            }
        };
        for msg in &blueprint {
            file_rec.record_msg(msg.clone());
        }
        let (file_tx, file_rx) = mpsc::channel();
        let file_layout = layout.clone();
        let file_thread = std::thread::Builder::new()
            .name("ankle-rerun-file".into())
            .spawn(move || file_worker(file_rec, zstd_file, file_layout, file_rx))
            .map_err(|e| RecorderError::Spawn("rerun file", e))?;
        let live = match &config.live {
            Some(target) => Some(start_live(config, target, setup, layout, &blueprint)?),
            None => None,
        };
        Ok(Self {
            run_id: setup.run_id.clone(),
            path,
            batch_max_samples: config.batch_max_samples.max(1),
            batch_max_age: config.batch_max_age,
            live_finish_timeout: config.live_finish_timeout,
            pending: SampleBatch::default(),
            pending_since: None,
            decimator: FrameDecimator::new(config.schematic_rate_hz),
            last_mcu_time_us: 0,
            seen_sample: false,
            early_events: Vec::new(),
            counts: Counts::default(),
            file_tx: Some(file_tx),
            file_thread: Some(file_thread),
            live,
        })
    }

    /// The `.rrd` being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The run id.
    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    /// Samples recorded so far.
    pub fn samples(&self) -> u64 {
        self.counts.samples
    }

    /// The live sink's counts so far (`None` without `--rerun`).
    pub fn live_stats(&self) -> Option<LiveStats> {
        let samples = self.counts.samples;
        self.live
            .as_ref()
            .map(|l| l.counters.snapshot(&l.url, samples))
    }

    /// Appends one sample; hands the batch to the sinks when it is full or old.
    pub fn push_sample(&mut self, sample: ReceivedSample) {
        if !self.seen_sample {
            self.seen_sample = true;
            self.last_mcu_time_us = sample.telemetry.mcu_time_us;
            self.send_early_events();
        }
        if self.pending.samples.is_empty() {
            self.pending_since = Some(Instant::now());
        }
        let t = &sample.telemetry;
        if self.decimator.take(t.mcu_time_us) {
            self.pending.frames.push(self.pending.samples.len());
        }
        self.last_mcu_time_us = t.mcu_time_us;
        self.pending.samples.push(sample);
        self.counts.samples += 1;
        let old = self
            .pending_since
            .is_some_and(|since| since.elapsed() >= self.batch_max_age);
        if self.pending.samples.len() >= self.batch_max_samples || old {
            self.flush();
        }
    }

    /// Appends samples in order.
    pub fn push_samples(&mut self, samples: impl IntoIterator<Item = ReceivedSample>) {
        for s in samples {
            self.push_sample(s);
        }
    }

    /// Logs a state change, fault or run event (after the samples before it)
    /// at its MCU time, else at the newest sample's; events without an MCU
    /// time before the first sample are placed at the first sample's time.
    pub fn push_event(&mut self, event: RecordedEvent) {
        if event.mcu_time_us.is_none() && !self.seen_sample {
            self.early_events.push(event);
            return;
        }
        self.flush();
        let bench_time_us = event.mcu_time_us.unwrap_or(self.last_mcu_time_us);
        self.counts.events += 1;
        self.send(Work::Event {
            event: Arc::new(event),
            bench_time_us,
        });
    }

    fn send_early_events(&mut self) {
        for event in std::mem::take(&mut self.early_events) {
            self.counts.events += 1;
            self.send(Work::Event {
                event: Arc::new(event),
                bench_time_us: self.last_mcu_time_us,
            });
        }
    }

    /// Logs a link-health report under `link/*` (call it periodically, e.g. 2 Hz).
    pub fn push_link_sample(&mut self, health: LinkSample) {
        self.flush();
        self.counts.link_reports += 1;
        let live_dropped_samples = self
            .live
            .as_ref()
            .map_or(0, |l| l.counters.samples_dropped.load(Ordering::Relaxed));
        self.send(Work::Link {
            health,
            bench_time_us: self.last_mcu_time_us,
            live_dropped_samples,
        });
    }

    /// Hands the pending samples to the sinks now (also done automatically
    /// by size and age, by events and by [`finish`](Self::finish)).
    pub fn flush(&mut self) {
        if self.pending.samples.is_empty() {
            return;
        }
        let batch = std::mem::take(&mut self.pending);
        self.pending_since = None;
        self.counts.frames += batch.frames.len() as u64;
        self.send(Work::Samples(Arc::new(batch)));
    }

    fn send(&mut self, work: Work) {
        if let Some(live) = &self.live
            && let Some(tx) = &live.tx
        {
            let samples = match &work {
                Work::Samples(b) => b.samples.len() as u64,
                _ => 0,
            };
            match tx.try_send(work.clone()) {
                Ok(()) => {}
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                    live.counters
                        .samples_dropped
                        .fetch_add(samples, Ordering::Relaxed);
                }
            }
        }
        if let Some(tx) = &self.file_tx
            && tx.send(work).is_err()
        {
            // The file thread is gone; `finish` reports why.
            self.file_tx = None;
        }
    }

    /// Ends the recording: flushes and closes the `.rrd` (blocking until it is
    /// complete on disk) and gives the live sink up to `live_finish_timeout`
    /// to drain (it goes on in the background after that).
    pub fn finish(mut self) -> Result<RecordingSummary, RecorderError> {
        self.send_early_events();
        self.flush();
        let file_gone = self.file_tx.is_none();
        self.file_tx = None;
        let joined = self.file_thread.take().map(JoinHandle::join);
        let (live, live_drained) = match self.live.take() {
            Some(mut l) => {
                l.tx = None;
                let drained = l.done.recv_timeout(self.live_finish_timeout).is_ok();
                (
                    Some(l.counters.snapshot(&l.url, self.counts.samples)),
                    drained,
                )
            }
            None => (None, true),
        };
        match joined {
            Some(Ok(Ok(()))) if !file_gone => {}
            Some(Ok(Err(e))) => return Err(e),
            _ => return Err(RecorderError::WorkerGone(self.path.clone())),
        }
        Ok(RecordingSummary {
            run_id: self.run_id.clone(),
            path: self.path.clone(),
            samples: self.counts.samples,
            schematic_frames: self.counts.frames,
            events: self.counts.events,
            link_reports: self.counts.link_reports,
            live,
            live_drained,
        })
    }
}

impl Drop for RunRecorder {
    /// A recorder dropped without [`finish`](RunRecorder::finish) still hands
    /// over its pending samples; the threads then close the file on their own.
    fn drop(&mut self) {
        self.send_early_events();
        self.flush();
    }
}

fn builder(setup: &RunSetup) -> RecordingStreamBuilder {
    let mut b = RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(setup.run_id.clone())
        .send_properties(true)
        .enabled(true);
    if let Some(name) = &setup.recording_name {
        b = b.recording_name(name.clone());
    }
    b
}

/// Samples the file thread gathers into one batch (one chunk per entity)
/// before logging them: rerun stores each `send_columns` call as a chunk
/// with its own schema and index, so a 50 ms batch of a 1 kHz run (what
/// the daemon hands over in realtime) costs more in chunk overhead than in
/// data (docs/records.md). The events and link reports that arrive
/// meanwhile are logged right after the gathered samples (each at its own
/// time on the timelines). The live stream keeps the small batches (the
/// viewer sees samples at once): the two hold the same data in different
/// chunks, and the tests compare them compacted alike (`rerun rrd
/// optimize`).
pub const FILE_BATCH_SAMPLES: usize = 8192;

/// How often the file thread ends a zstd block of a running run's
/// recording (a download of a running run gets what was logged until then).
const FILE_FLUSH_INTERVAL: Duration = Duration::from_millis(100);

/// Gathers sample batches for the file (see [`FILE_BATCH_SAMPLES`]).
#[derive(Default)]
struct FileBatch {
    samples: SampleBatch,
    deferred: Vec<Work>,
}

impl FileBatch {
    fn add(&mut self, work: Work) {
        match work {
            Work::Samples(batch) => {
                let offset = self.samples.samples.len();
                self.samples.samples.extend_from_slice(&batch.samples);
                self.samples
                    .frames
                    .extend(batch.frames.iter().map(|i| i + offset));
            }
            other => self.deferred.push(other),
        }
    }

    fn full(&self) -> bool {
        self.samples.samples.len() >= FILE_BATCH_SAMPLES
    }

    /// Log everything gathered: the samples, then what came meanwhile.
    fn log(&mut self, rec: &RecordingStream, layout: &Layout) -> Vec<RecorderError> {
        let mut errors = Vec::new();
        let samples = std::mem::take(&mut self.samples);
        let gathered = Work::Samples(Arc::new(samples));
        for work in std::iter::once(gathered).chain(std::mem::take(&mut self.deferred)) {
            if let Err(e) = apply(rec, layout, &work) {
                errors.push(e);
            }
        }
        errors
    }
}

fn file_worker(
    rec: RecordingStream,
    zstd_file: Option<ZstdRrdFile>,
    layout: Layout,
    rx: Receiver<Work>,
) -> Result<(), RecorderError> {
    let mut first_error = logging::log_static_setup(&rec, &layout).err();
    let mut gathered = FileBatch::default();
    let log = |gathered: &mut FileBatch, first_error: &mut Option<RecorderError>| {
        for e in gathered.log(&rec, &layout) {
            tracing::warn!("rerun recording: {e}");
            first_error.get_or_insert(e);
        }
    };
    let mut last_flush = Instant::now();
    for work in rx {
        gathered.add(work);
        if gathered.full() {
            log(&mut gathered, &mut first_error);
        }
        // The file holds what was logged so far (a complete zstd block, at
        // most every FILE_FLUSH_INTERVAL).
        if zstd_file.is_some() && last_flush.elapsed() >= FILE_FLUSH_INTERVAL {
            last_flush = Instant::now();
            if let Err(e) = rec.flush_blocking() {
                first_error.get_or_insert(RecorderError::Flush(e.to_string()));
            }
        }
    }
    log(&mut gathered, &mut first_error);
    let flushed = rec.flush_blocking();
    if let Err(e) = flushed {
        first_error.get_or_insert(RecorderError::Flush(e.to_string()));
    }
    // The zstd file is ended here (rerun's footer, the end of the frame);
    // rerun's own file sink writes its footer when the last handle drops.
    let ended = zstd_file.map_or(Ok(()), ZstdRrdFile::finish);
    drop(rec);
    if let Err(e) = ended {
        first_error.get_or_insert(e);
    }
    first_error.map_or(Ok(()), Err)
}

/// The live sink: forwards to a [`GrpcSink`] while the viewer is connected;
/// while it is still connecting it forwards only the first few messages (the
/// store info and blueprint, which then wait in the client's queue), so a
/// missing viewer can never fill that queue and block; everything else it
/// drops and counts.
struct LiveSink {
    grpc: Arc<GrpcSink>,
    unconnected_budget: AtomicI64,
    counters: Arc<LiveCounters>,
}

/// Messages forwarded before the viewer is connected (its client queues 100).
const UNCONNECTED_BUDGET: i64 = 64;

impl LogSink for LiveSink {
    fn send(&self, msg: LogMsg) {
        let forward = match self.grpc.status() {
            GrpcSinkConnectionState::Connected => true,
            GrpcSinkConnectionState::Connecting { .. } => {
                self.unconnected_budget.fetch_sub(1, Ordering::Relaxed) > 0
            }
            GrpcSinkConnectionState::Disconnected(_) => false,
        };
        if forward {
            self.grpc.send(msg);
        } else {
            self.counters
                .messages_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.grpc.flush_blocking(timeout)
    }

    fn send_blueprint(&self, blueprint: Vec<LogMsg>, activation_cmd: BlueprintActivationCommand) {
        self.grpc.send_blueprint(blueprint, activation_cmd);
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        ChunkBatcherConfig::LOW_LATENCY
    }
}

fn start_live(
    config: &RecorderConfig,
    target: &LiveTarget,
    setup: &RunSetup,
    layout: Layout,
    blueprint: &[LogMsg],
) -> Result<LiveHandle, RecorderError> {
    let counters = Arc::new(LiveCounters::default());
    let grpc = Arc::new(GrpcSink::new(parse_proxy(target.url())?));
    let sink: Box<dyn LogSink> = Box::new(LiveSink {
        grpc: grpc.clone(),
        unconnected_budget: AtomicI64::new(UNCONNECTED_BUDGET),
        counters: counters.clone(),
    });
    // Built with its sink (not swapped in later: a swap flushes the new sink,
    // which waits for a connection that may never come).
    let rec = builder(setup)
        .batcher_config(ChunkBatcherConfig {
            max_bytes_in_flight: config.live_max_bytes_in_flight,
            ..ChunkBatcherConfig::LOW_LATENCY
        })
        .set_sinks(vec![sink])?;
    for msg in blueprint {
        rec.record_msg(msg.clone());
    }
    let (tx, rx) = mpsc::sync_channel(config.live_queue_batches.max(1));
    let (done_tx, done) = mpsc::channel();
    let worker = LiveWorker {
        rec,
        layout,
        grpc,
        counters: counters.clone(),
        grace: config.live_connect_grace,
        setup_sent: false,
    };
    std::thread::Builder::new()
        .name("ankle-rerun-live".into())
        .spawn(move || {
            let mut worker = worker;
            worker.run(rx);
            // Drained: everything was handed to the connection (and flushed if
            // connected). Dropping the worker may still wait for the gRPC client.
            done_tx.send(()).ok();
        })
        .map_err(|e| RecorderError::Spawn("rerun live", e))?;
    Ok(LiveHandle {
        url: target.url().to_owned(),
        tx: Some(tx),
        counters,
        done,
    })
}

struct LiveWorker {
    rec: RecordingStream,
    layout: Layout,
    grpc: Arc<GrpcSink>,
    counters: Arc<LiveCounters>,
    grace: Duration,
    setup_sent: bool,
}

impl LiveWorker {
    fn connected(&self) -> bool {
        let up = matches!(self.grpc.status(), GrpcSinkConnectionState::Connected);
        self.counters.connected.store(up, Ordering::Relaxed);
        up
    }

    fn wait_for_viewer(&self) {
        let deadline = Instant::now() + self.grace;
        while Instant::now() < deadline {
            match self.grpc.status() {
                GrpcSinkConnectionState::Connecting { .. } => {
                    std::thread::sleep(Duration::from_millis(10));
                }
                _ => break,
            }
        }
    }

    /// Sends the static styling once, when the viewer is first connected.
    fn ensure_setup(&mut self) {
        if !self.setup_sent {
            self.setup_sent = true;
            if let Err(e) = logging::log_static_setup(&self.rec, &self.layout) {
                tracing::warn!("rerun live: {e}");
            }
        }
    }

    fn run(&mut self, rx: Receiver<Work>) {
        self.wait_for_viewer();
        for work in rx {
            let samples = match &work {
                Work::Samples(b) => b.samples.len() as u64,
                _ => 0,
            };
            if !self.connected() {
                self.counters
                    .samples_dropped
                    .fetch_add(samples, Ordering::Relaxed);
                continue;
            }
            self.ensure_setup();
            match apply(&self.rec, &self.layout, &work) {
                Ok(()) => {
                    self.counters
                        .samples_sent
                        .fetch_add(samples, Ordering::Relaxed);
                }
                Err(e) => tracing::warn!("rerun live: {e}"),
            }
        }
        if self.connected()
            && let Err(e) = self.rec.flush_blocking()
        {
            tracing::debug!("rerun live flush: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_that_could_escape_the_runs_directory_are_refused() {
        let dir = Path::new("/data");
        for bad in [
            "",
            "../x",
            "a/b",
            ".hidden",
            "a\\b",
            "x y",
            &"x".repeat(129),
        ] {
            assert!(recording_path(dir, bad).is_err(), "{bad:?} accepted");
        }
        let ok = recording_path(dir, "9f1c-22_a.1").ok();
        assert_eq!(ok, Some(PathBuf::from("/data/runs/9f1c-22_a.1.rrd.zst")));
    }

    #[test]
    fn live_urls_must_be_proxy_endpoints() {
        assert!(LiveTarget::parse("rerun+http://127.0.0.1:9876/proxy").is_ok());
        assert!(LiveTarget::parse("http://127.0.0.1:9876").is_err());
        assert!(LiveTarget::parse("not a url").is_err());
    }
}
