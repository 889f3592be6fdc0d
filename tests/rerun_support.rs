//! Helpers of the rerun tests: the real `rerun` CLI (rerun-sdk 0.36.3 from
//! PyPI, installed by `scripts/install-rerun.sh`), `.rrd` inspection through
//! it, and a headless receiving viewer.
#![allow(dead_code)] // each test file uses its own subset

use std::collections::BTreeMap;
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `rerun` CLI: `$RERUN_BIN`, else `<workspace>/.venv/bin/rerun`.
/// Panics (fails the test) when neither exists: the test command installs it.
pub fn rerun_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("RERUN_BIN") {
        let p = PathBuf::from(p);
        assert!(p.is_file(), "RERUN_BIN={} does not exist", p.display());
        return p;
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/rerun");
    assert!(
        venv.is_file(),
        "the rerun CLI is missing: run scripts/install-rerun.sh (installs rerun-sdk==0.36.3 \
         into .venv) or set RERUN_BIN to a rerun 0.36.3 binary; looked for {}",
        venv.display()
    );
    venv
}

/// The `.rrd` that `rerun` opens for `path`: the run's `.rrd.zst` (the
/// form the recorder keeps) decompressed beside it (`zstd -d`), any other
/// file as it is.
pub fn plain_rrd(path: &Path) -> PathBuf {
    if path.extension().is_none_or(|e| e != "zst") {
        return path.to_owned();
    }
    let plain = path.with_extension("");
    let mut text = zstd::stream::read::Decoder::new(
        std::fs::File::open(path).unwrap_or_else(|e| panic!("open {}: {e}", path.display())),
    )
    .expect("zstd decoder");
    let mut out = std::fs::File::create(&plain).expect("create the plain .rrd");
    std::io::copy(&mut text, &mut out)
        .unwrap_or_else(|e| panic!("decompress {}: {e}", path.display()));
    plain
}

fn run(args: &[&std::ffi::OsStr]) -> Output {
    let args: Vec<std::ffi::OsString> = args
        .iter()
        .map(|a| {
            let p = Path::new(a);
            if p.extension().is_some_and(|e| e == "zst") && p.is_file() {
                plain_rrd(p).into_os_string()
            } else {
                a.to_os_string()
            }
        })
        .collect();
    Command::new(rerun_bin())
        .args(&args)
        .env("RERUN_ANALYTICS", "0")
        .output()
        .expect("run the rerun CLI")
}

/// `rerun rrd verify PATH` must succeed (footers checked).
pub fn verify(path: &Path) {
    verify_with(path, &[]);
}

/// `rerun rrd verify --check-footers false PATH`: for the file a receiving
/// viewer writes with `--save`, which never gets a footer (rerun 0.36.3 ends
/// that file only when the log stream disconnects, which a gRPC server's
/// stream never does; Ctrl-C just exits).
pub fn verify_without_footer(path: &Path) {
    verify_with(path, &["--check-footers", "false"]);
}

fn verify_with(path: &Path, options: &[&str]) {
    let mut args: Vec<&std::ffi::OsStr> = vec!["rrd".as_ref(), "verify".as_ref()];
    args.extend(options.iter().map(|o| std::ffi::OsStr::new(*o)));
    args.push(path.as_os_str());
    let out = run(&args);
    assert!(
        out.status.success(),
        "rerun rrd verify {} failed:\n{}{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `rerun rrd optimize` with no size or row bound: every entity's data in
/// as few chunks as the data allows, however it was chunked when logged
/// (the recorder's file gathers 8192 samples per chunk, the live stream
/// sends small batches). Written beside `path` as `<path>.optimized.rrd`.
pub fn optimized(path: &Path) -> PathBuf {
    let out = PathBuf::from(format!("{}.optimized.rrd", path.display()));
    let result = run(&[
        "rrd".as_ref(),
        "optimize".as_ref(),
        "--max-rows".as_ref(),
        "1000000000".as_ref(),
        "--max-rows-if-unsorted".as_ref(),
        "1000000000".as_ref(),
        "--max-size".as_ref(),
        "64GiB".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
        path.as_os_str(),
    ]);
    assert!(
        result.status.success(),
        "rerun rrd optimize {} failed:\n{}{}",
        path.display(),
        String::from_utf8_lossy(&result.stdout),
        String::from_utf8_lossy(&result.stderr)
    );
    out
}

/// Both recordings hold the same data (every component value at every time
/// point, both timelines), whatever their chunks: `rerun rrd compare
/// --unordered` of the two, each compacted alike first ([`optimized`]).
pub fn assert_same_data(a: &Path, b: &Path) {
    let out = compare_optimized(a, b);
    assert!(
        out.status.success(),
        "rerun rrd compare --unordered (optimized) {} {} found differences:\n{}{}",
        a.display(),
        b.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The comparison of [`assert_same_data`] finds a difference (the check
/// that it can).
pub fn assert_different_data(a: &Path, b: &Path) {
    let out = compare_optimized(a, b);
    assert!(
        !out.status.success(),
        "rerun rrd compare found {} and {} the same",
        a.display(),
        b.display()
    );
}

fn compare_optimized(a: &Path, b: &Path) -> Output {
    let (oa, ob) = (optimized(a), optimized(b));
    run(&[
        "rrd".as_ref(),
        "compare".as_ref(),
        "--unordered".as_ref(),
        oa.as_os_str(),
        ob.as_os_str(),
    ])
}

/// `rerun rrd filter --drop-entity E… A -o B`: `a` without the entities
/// `drop` (exact paths), written to `b`.
pub fn without_entities(a: &Path, drop: &[String], b: &Path) {
    let mut args: Vec<&std::ffi::OsStr> = vec!["rrd".as_ref(), "filter".as_ref()];
    for e in drop {
        args.push("--drop-entity".as_ref());
        args.push(e.as_ref());
    }
    args.extend(["-o".as_ref(), b.as_os_str(), a.as_os_str()]);
    let out = run(&args);
    assert!(
        out.status.success(),
        "rerun rrd filter {} failed:\n{}{}",
        a.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Rows per (entity path, component), summed over chunks, as `rerun rrd
/// print` lists them.
#[derive(Debug, Default)]
pub struct Rows(BTreeMap<(String, String), u64>);

impl Rows {
    /// Rows of `component` (e.g. `Scalars:scalars`) at `entity` (no leading `/`).
    pub fn get(&self, entity: &str, component: &str) -> u64 {
        let key = (
            format!("/{}", entity.trim_start_matches('/')),
            component.to_owned(),
        );
        self.0.get(&key).copied().unwrap_or(0)
    }

    /// Every entity path that has rows.
    pub fn entities(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self.0.keys().map(|(e, _)| e.as_str()).collect();
        v.dedup();
        v
    }
}

/// Parses `rerun rrd print PATH`: a line per chunk,
/// `Chunk(…) with N rows (…) - /entity - data columns: [Archetype:field …]`.
pub fn rows(path: &Path) -> Rows {
    let out = run(&["rrd".as_ref(), "print".as_ref(), path.as_os_str()]);
    assert!(
        out.status.success(),
        "rerun rrd print {} failed: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let mut rows = Rows::default();
    // The blueprint store's chunks are listed too, at their own paths
    // (`/viewport`, `/view/…`, `/container/…`), which never collide with ours.
    for line in text.lines().filter(|l| l.starts_with("Chunk(")) {
        if let Some((entity, n, components)) = parse_chunk_line(line) {
            for c in components {
                *rows.0.entry((entity.clone(), c)).or_default() += n;
            }
        }
    }
    rows
}

fn parse_chunk_line(line: &str) -> Option<(String, u64, Vec<String>)> {
    let after_with = line.split_once(" with ")?.1;
    let n: u64 = after_with.split_once(" rows")?.0.trim().parse().ok()?;
    let mut parts = after_with.split(" - ");
    parts.next()?;
    let entity = parts.next()?.trim().to_owned();
    let columns = parts.next()?.trim().strip_prefix("data columns: [")?;
    let columns = columns.strip_suffix(']')?;
    Some((
        entity,
        n,
        columns.split_whitespace().map(str::to_owned).collect(),
    ))
}

/// The timelines of a recording (`index_name`s in `rerun rrd print -vv`).
pub fn timelines(path: &Path) -> std::collections::BTreeSet<String> {
    let out = run(&[
        "rrd".as_ref(),
        "print".as_ref(),
        "-vv".as_ref(),
        path.as_os_str(),
    ]);
    assert!(out.status.success(), "rerun rrd print -vv failed");
    String::from_utf8_lossy(&out.stdout)
        .split("index_name: ")
        .skip(1)
        .filter_map(|rest| rest.split_whitespace().next())
        .map(str::to_owned)
        .collect()
}

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .port()
}

/// A headless receiving viewer: `rerun --port P --save FILE`.
pub struct LiveReceiver {
    child: Option<Child>,
    port: u16,
    path: PathBuf,
}

impl LiveReceiver {
    /// Starts it and waits until its gRPC port accepts connections.
    pub fn start(path: PathBuf) -> Self {
        let port = free_port();
        // Its own process group: `.venv/bin/rerun` is a Python wrapper around
        // the native binary, and [`stop`](Self::stop) signals both, as Ctrl-C would.
        let child = Command::new(rerun_bin())
            .process_group(0)
            .arg("--port")
            .arg(port.to_string())
            .arg("--save")
            .arg(&path)
            .env("RERUN_ANALYTICS", "0")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start rerun --port P --save FILE");
        let receiver = Self {
            child: Some(child),
            port,
            path,
        };
        let deadline = Instant::now() + Duration::from_secs(30);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                Instant::now() < deadline,
                "rerun receiver did not listen on {port}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        receiver
    }

    /// The address to stream to.
    pub fn url(&self) -> String {
        format!("rerun+http://127.0.0.1:{}/proxy", self.port)
    }

    /// Waits until the file it writes holds `n` rows of `component` at
    /// `entity` (the viewer writes what it receives asynchronously), or
    /// `timeout` passes; returns the rows seen last.
    pub fn wait_for_rows(&self, entity: &str, component: &str, n: u64, timeout: Duration) -> u64 {
        let deadline = Instant::now() + timeout;
        loop {
            let seen = rows(&self.path).get(entity, component);
            if seen >= n || Instant::now() >= deadline {
                return seen;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Freezes it (SIGSTOP): it stops reading, as a viewer too slow to keep up.
    pub fn freeze(&self) {
        self.signal(nix::sys::signal::Signal::SIGSTOP);
    }

    /// Lets a frozen receiver go on (SIGCONT).
    pub fn thaw(&self) {
        self.signal(nix::sys::signal::Signal::SIGCONT);
    }

    fn signal(&self, signal: nix::sys::signal::Signal) {
        if let Some(child) = &self.child {
            let group = nix::unistd::Pid::from_raw(child.id() as i32);
            nix::sys::signal::killpg(group, signal).expect("signal the receiver");
        }
    }

    /// Asks it to stop (SIGINT, as Ctrl-C), waits for it, and returns the file.
    pub fn stop(mut self) -> PathBuf {
        if let Some(mut child) = self.child.take() {
            let group = nix::unistd::Pid::from_raw(child.id() as i32);
            nix::sys::signal::killpg(group, nix::sys::signal::Signal::SIGINT).ok();
            let deadline = Instant::now() + Duration::from_secs(20);
            while child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(50));
            }
            nix::sys::signal::killpg(group, nix::sys::signal::Signal::SIGKILL).ok();
            child.wait().ok();
        }
        self.path.clone()
    }
}

impl Drop for LiveReceiver {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let group = nix::unistd::Pid::from_raw(child.id() as i32);
            nix::sys::signal::killpg(group, nix::sys::signal::Signal::SIGKILL).ok();
            child.wait().ok();
        }
    }
}

/// A real emulated run recorded by a [`RunRecorder`]: `ankle-emulator`'s
/// offline `simulate` (the firmware core driving the plant, with the daemon's
/// message sequence) on the `multi-pma-4` profile, 20 sin t for `duration_s`,
/// every run sample pushed with its host receive time, plus the run's events.
pub fn record_emulated_run(
    config: &ankle_rerun::RecorderConfig,
    run_id: &str,
    duration_s: f64,
) -> ankle_rerun::RecordingSummary {
    use ankle_emulator::offline::{SimulateRequest, simulate};
    use ankle_profile::{BenchProfile, TrajectorySpec};
    use ankle_rerun::{
        EventLevel, ReceivedSample, RecordedEvent, RunRecorder, RunSetup, host_now_ns,
    };

    let profile_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench-configs/multi-pma-4.toml");
    let profile = BenchProfile::load(&profile_path).expect("load multi-pma-4 profile");
    let gains = profile.default_gain_set();
    let setup = RunSetup::from_configure(run_id, &profile.to_configure(gains))
        .with_name(format!("{} sine 20° 1 rad/s", profile.name()));
    let mut recorder = RunRecorder::start(config, &setup).expect("start recorder");
    recorder.push_event(RecordedEvent::new(EventLevel::Info, "run started"));
    let spec = TrajectorySpec::parse("sine:20:1").expect("trajectory spec");
    let req = SimulateRequest::new(&profile, spec, duration_s, gains, 1);
    let outcome = simulate(&req, |t| {
        recorder.push_sample(ReceivedSample {
            telemetry: *t,
            host_time_ns: host_now_ns(),
        });
    })
    .expect("simulate");
    for fault in &outcome.faults {
        recorder.push_event(RecordedEvent::new(
            EventLevel::Error,
            format!("fault {fault}"),
        ));
    }
    recorder.push_event(RecordedEvent::new(
        EventLevel::Info,
        format!("run finished: {}", outcome.finish_reason),
    ));
    let summary = recorder.finish().expect("finish recording");
    assert_eq!(summary.samples, u64::from(outcome.mcu_reported_samples));
    assert_eq!(summary.samples, outcome.metrics.samples);
    summary
}

/// Every entity of a recording with its expected row count, entity by entity:
/// one row per sample for the telemetry series, one per frame for the
/// schematic, one per event, one per link report.
pub fn assert_rows_match(rows: &Rows, summary: &ankle_rerun::RecordingSummary, pmas_per_side: u8) {
    use ankle_rerun::entities as ent;
    assert!(summary.samples > 0, "no samples recorded");
    for entity in ent::per_sample_entities(pmas_per_side) {
        assert_eq!(
            rows.get(&entity, "Scalars:scalars"),
            summary.samples,
            "rows of {entity}; entities present: {:?}",
            rows.entities()
        );
    }
    for entity in [
        ent::SCHEMATIC_FOOT,
        ent::SCHEMATIC_FOOT_DESIRED,
        ent::SCHEMATIC_PMAS,
    ] {
        assert_eq!(
            rows.get(entity, "LineStrips2D:strips"),
            summary.schematic_frames,
            "{entity}"
        );
    }
    assert!(summary.schematic_frames > 0);
    assert_eq!(rows.get(ent::EVENTS, "TextLog:text"), summary.events);
    for counter in ["frames_ok", "crc_errors", "seq_gaps", "frames_missing"] {
        assert_eq!(
            rows.get(&ent::link(counter), "Scalars:scalars"),
            summary.link_reports,
            "link/{counter}"
        );
    }
}
