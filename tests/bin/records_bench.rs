//! Figures of a run's records: for a run of D seconds at 1 kHz (default 600
//! s, the multi-pma-4 bench, θd = 20 sin t, offline `simulate` in-process),
//! the size of each format, bytes per sample, and the time to write it and
//! to read it back:
//!
//! * the samples CSV (the daemon's rows), Parquet and MCAP
//!   (`ankle-records`), written from the same rows;
//! * the `.rrd` (`ankle-rerun`'s recorder, file sink only) with the batches
//!   the daemon hands it at 1 kHz in realtime (50 ms: `--rrd-batch 50`) and
//!   with full batches (1000 samples, as at `--emulate-speed max`).
//!
//! Run: `cargo run -p ankle-e2e --bin records-bench [-- DURATION_S]`
//! (`--release` for release figures).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use ankle_e2e::profile_path;
use ankle_emulator::offline::{SimulateRequest, simulate_with_truth};
use ankle_profile::{BenchProfile, TrajectorySpec};
use ankle_protocol::Telemetry;
use ankle_records::SampleRow;
use ankle_records::mcap::McapRun;
use ankle_records::parquet::ParquetSamples;
use ankle_rerun::{ReceivedSample, RecorderConfig, RunRecorder, RunSetup};

struct Figure {
    format: String,
    bytes: u64,
    write_s: f64,
    read_s: Option<f64>,
}

fn size(path: &Path) -> u64 {
    std::fs::metadata(path).map_or(0, |m| m.len())
}

fn main() {
    let duration_s: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(600.0);
    let profile = BenchProfile::load(profile_path("multi-pma-4")).expect("profile");
    let trajectory = TrajectorySpec::parse("sine:20:1").expect("trajectory");
    let req = SimulateRequest::new(
        &profile,
        trajectory,
        duration_s,
        profile.default_gain_set(),
        1,
    );
    let t0 = Instant::now();
    let mut telemetry: Vec<Telemetry> = Vec::new();
    simulate_with_truth(&req, |t, _| telemetry.push(*t)).expect("simulate");
    let n = telemetry.len() as u64;
    eprintln!(
        "simulated {n} samples in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let first_us = telemetry.first().map_or(0, |t| t.mcu_time_us);
    // The daemon's rows: the host receive time, no plant truth.
    let rows: Vec<SampleRow> = telemetry
        .iter()
        .map(|t| {
            let mut r = SampleRow::from_telemetry(t);
            r.host_rx_us = Some(t.mcu_time_us - first_us + 180);
            r
        })
        .collect();
    let dir = tempfile::tempdir().expect("temp dir");
    let mut figures = Vec::new();

    // CSV
    let csv_path = dir.path().join("run.csv");
    let t = Instant::now();
    {
        let mut w = csv::Writer::from_writer(BufWriter::new(File::create(&csv_path).expect("csv")));
        for r in &rows {
            w.serialize(r).expect("csv row");
        }
        w.flush().expect("flush");
    }
    let write_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let back = csv::Reader::from_reader(BufReader::new(File::open(&csv_path).expect("csv")))
        .into_deserialize::<SampleRow>()
        .map(|r| r.expect("csv row"))
        .count() as u64;
    assert_eq!(back, n);
    figures.push(Figure {
        format: "CSV".into(),
        bytes: size(&csv_path),
        write_s,
        read_s: Some(t.elapsed().as_secs_f64()),
    });

    // Parquet
    let pq_path = dir.path().join("run.parquet");
    let t = Instant::now();
    {
        let mut w = ParquetSamples::new(BufWriter::new(File::create(&pq_path).expect("parquet")))
            .expect("writer");
        for r in &rows {
            w.push(r).expect("row");
        }
        w.finish().expect("finish").flush().expect("flush");
    }
    let write_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(
        File::open(&pq_path).expect("parquet"),
    )
    .expect("reader")
    .build()
    .expect("reader");
    let back: u64 = reader.map(|b| b.expect("batch").num_rows() as u64).sum();
    assert_eq!(back, n);
    figures.push(Figure {
        format: "Parquet".into(),
        bytes: size(&pq_path),
        write_s,
        read_s: Some(t.elapsed().as_secs_f64()),
    });

    // MCAP
    let mcap_path = dir.path().join("run.mcap");
    let t = Instant::now();
    {
        let mut w = McapRun::new(
            BufWriter::new(File::create(&mcap_path).expect("mcap")),
            &BTreeMap::new(),
        )
        .expect("writer");
        for r in &rows {
            w.push(r).expect("row");
        }
        w.finish().expect("finish").flush().expect("flush");
    }
    let write_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let bytes = std::fs::read(&mcap_path).expect("mcap");
    let back = mcap::MessageStream::new(&bytes)
        .expect("mcap")
        .map(|m| m.expect("message"))
        .count() as u64;
    assert_eq!(back, 4 * n);
    figures.push(Figure {
        format: "MCAP".into(),
        bytes: size(&mcap_path),
        write_s,
        read_s: Some(t.elapsed().as_secs_f64()),
    });

    // .rrd
    for batch in [50usize, 1000] {
        let rrd_dir = dir.path().join(format!("rrd-{batch}"));
        let mut config = RecorderConfig::new(&rrd_dir);
        config.batch_max_samples = batch;
        config.batch_max_age = std::time::Duration::from_secs(3600);
        let t = Instant::now();
        let mut rec = RunRecorder::start(&config, &RunSetup::new("bench")).expect("recorder");
        let host0 = ankle_rerun::host_now_ns();
        for tm in &telemetry {
            rec.push_sample(ReceivedSample {
                telemetry: *tm,
                host_time_ns: host0
                    + i64::try_from((tm.mcu_time_us - first_us) * 1000).unwrap_or(0),
            });
        }
        let summary = rec.finish().expect("finish");
        figures.push(Figure {
            format: format!(".rrd (batches of {batch})"),
            bytes: size(&summary.path),
            write_s: t.elapsed().as_secs_f64(),
            read_s: None,
        });
    }

    println!(
        "records of a {duration_s} s run at 1 kHz ({n} samples), multi-pma-4, sine 20° 1 rad/s"
    );
    println!(
        "{:<24} {:>12} {:>10} {:>9} {:>9}",
        "format", "bytes", "B/sample", "write s", "read s"
    );
    for f in &figures {
        println!(
            "{:<24} {:>12} {:>10.1} {:>9.2} {:>9}",
            f.format,
            f.bytes,
            f.bytes as f64 / n as f64,
            f.write_s,
            f.read_s
                .map_or_else(|| "-".to_owned(), |r| format!("{r:.2}"))
        );
    }
}
