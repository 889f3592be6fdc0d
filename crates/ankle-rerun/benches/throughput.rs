//! Telemetry throughput into rerun, against the link's 1 kHz telemetry rate.
//!
//! * file: samples per second from `RunRecorder::start` through the last
//!   `push_sample` to `finish` returning with the `.rrd` complete on disk;
//! * live: the same with a live sink to a headless receiving viewer
//!   (`rerun --port P --save …`, the CLI from `scripts/install-rerun.sh` or
//!   `$RERUN_BIN`), until the live sink has handed every sample to the viewer's
//!   connection (none dropped: the live queue is made deep enough);
//! * caller cost: nanoseconds per `push_sample` (what the serial-link task pays).
//!
//! Run: `cargo bench -p ankle-rerun --bench throughput` (medians of 5 runs of
//! 60 000 samples, i.e. one minute of 1 kHz telemetry each).
//!
//! The telemetry is a generated 20 sin t run with every field varying (the
//! cost of logging depends on the number of samples, not on their values).

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use ankle_protocol::{Telemetry, deg_to_counts, deg_to_mdeg, n_to_cn};
use ankle_rerun::{ReceivedSample, RecorderConfig, RunRecorder, RunSetup, host_now_ns};

const SAMPLES: u32 = 60_000;
const REPEATS: usize = 5;
const LINK_RATE_HZ: f64 = 1000.0;

fn samples(n: u32) -> Vec<ReceivedSample> {
    let t0 = host_now_ns();
    (0..n)
        .map(|k| {
            let t_s = f64::from(k) * 1e-3;
            let desired = 20.0 * t_s.sin();
            let actual = 20.0 * (t_s - 0.05).sin();
            let a = desired >= actual;
            ReceivedSample {
                telemetry: Telemetry {
                    mcu_time_us: u64::from(k) * 1000,
                    sample_seq: k,
                    encoder_counts: deg_to_counts(actual),
                    desired_angle_mdeg: deg_to_mdeg(desired),
                    force_cn: n_to_cn(30.0 * t_s.cos()),
                    pressure_a_kpa: if a { 300 } else { 0 },
                    pressure_b_kpa: if a { 0 } else { 250 },
                    valve_mask: if a { 0b0000_0011 } else { 0b0001_0000 },
                    recruited_a: 1 + (k / 3000 % 4) as u8,
                    recruited_b: 1,
                    duty_a_permille: if a { (k % 1000) as u16 } else { 0 },
                    duty_b_permille: if a { 0 } else { (k % 700) as u16 },
                    flags: 0b11,
                },
                host_time_ns: t0 + i64::from(k) * 1_000_000,
            }
        })
        .collect()
}

struct Figures {
    samples_per_s: f64,
    push_ns_per_sample: f64,
    dropped: u64,
}

fn one_run(config: &RecorderConfig, run_id: &str, data: &[ReceivedSample]) -> Figures {
    let started = Instant::now();
    let mut rec = RunRecorder::start(config, &RunSetup::new(run_id)).expect("start recorder");
    let push_started = Instant::now();
    rec.push_samples(data.iter().copied());
    let push = push_started.elapsed();
    let summary = rec.finish().expect("finish recorder");
    let elapsed = started.elapsed();
    let dropped = summary.live.as_ref().map_or(0, |l| l.samples_dropped);
    if config.live.is_some() {
        assert!(summary.live_drained, "live sink did not drain in time");
    }
    Figures {
        samples_per_s: data.len() as f64 / elapsed.as_secs_f64(),
        push_ns_per_sample: push.as_nanos() as f64 / data.len() as f64,
        dropped,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn report(label: &str, runs: &[Figures]) {
    let rate = median(runs.iter().map(|f| f.samples_per_s).collect());
    let push = median(runs.iter().map(|f| f.push_ns_per_sample).collect());
    let dropped: u64 = runs.iter().map(|f| f.dropped).sum();
    println!(
        "{label:<28} median {rate:>10.0} samples/s = {:>6.1}× the 1 kHz link; push {push:>6.0} ns/sample; dropped {dropped}",
        rate / LINK_RATE_HZ
    );
}

fn rerun_bin() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("RERUN_BIN") {
        return Some(PathBuf::from(p));
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/rerun");
    venv.is_file().then_some(venv)
}

/// A headless `rerun --port P --save FILE`, killed on drop.
struct Receiver(Child);

impl Drop for Receiver {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

fn start_receiver(bin: &Path, dir: &Path) -> (Receiver, u16) {
    let port = TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("free port")
        .port();
    let child = Command::new(bin)
        .args(["--port", &port.to_string(), "--save"])
        .arg(dir.join("live.rrd"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start rerun receiver");
    let receiver = Receiver(child);
    let deadline = Instant::now() + Duration::from_secs(20);
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "rerun receiver did not listen");
        std::thread::sleep(Duration::from_millis(50));
    }
    (receiver, port)
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` does not: run one
    // short pass then, so the bench is compiled and exercised by CI.
    let quick = !std::env::args().any(|a| a == "--bench");
    let (n, repeats) = if quick {
        (2_000, 1)
    } else {
        (SAMPLES, REPEATS)
    };
    let data = samples(n);
    let dir = tempfile::tempdir().expect("tempdir");
    println!("{n} samples per run, {repeats} runs, medians");

    let file_config = RecorderConfig::new(dir.path());
    let runs: Vec<Figures> = (0..repeats)
        .map(|i| one_run(&file_config, &format!("file-{i}"), &data))
        .collect();
    report(".rrd file", &runs);

    let Some(bin) = rerun_bin() else {
        println!("live: skipped (no rerun CLI: run scripts/install-rerun.sh or set RERUN_BIN)");
        return;
    };
    let (_receiver, port) = start_receiver(&bin, dir.path());
    let mut live_config = RecorderConfig::new(dir.path())
        .with_live_url(&format!("rerun+http://127.0.0.1:{port}/proxy"))
        .expect("live url");
    live_config.live_queue_batches = 100_000;
    live_config.live_connect_grace = Duration::from_secs(10);
    live_config.live_finish_timeout = Duration::from_secs(120);
    let runs: Vec<Figures> = (0..repeats)
        .map(|i| one_run(&live_config, &format!("live-{i}"), &data))
        .collect();
    report(".rrd file + live viewer", &runs);
}
