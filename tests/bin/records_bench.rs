//! Size and speed of a run's records: one long emulated run (default 600 s
//! at 1 kHz, `multi-pma-4`, 20 sin t: `ankle-emulator simulate`'s firmware
//! core and plant, in process), written in every form the daemon keeps or
//! serves, each read back; prints bytes, bytes per sample, the time to
//! write and the time to read back.
//!
//! * `csv`: the samples CSV as text (what the daemon kept before);
//! * `csv.zst`: the daemon's kept samples file, written by the daemon's own
//!   `SampleWriter` (a zstd stream, a block flushed every 100 ms of samples);
//! * `parquet`, `mcap`: `ankle-records`, as `GET …/samples.parquet` and
//!   `GET …/recording.mcap` make them;
//! * `rrd` (rerun's own file sink, each chunk LZ4: the form before),
//!   `rrd.zst over lz4` and `rrd.zst` (the default): `ankle-rerun`'s
//!   `RunRecorder`, every sample, the schematic and the events.
//!
//! Read back: every row deserialised (CSV, Parquet batches, MCAP messages),
//! every rerun message decoded.
//!
//! The host receive time of a sample is the run's start plus its MCU time
//! plus a pseudo-random 0–300 µs (a realtime link's arrival jitter; offline
//! the real clock would tick microseconds apart). The plant-truth columns
//! stay empty, as in the daemon's files.
//!
//! Run: `cargo run --release -p ankle-e2e --bin records-bench -- [SECONDS] [DIR]`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read};
use std::path::{Path, PathBuf};
use std::time::Instant;

use ankle_analysis::{RunInputs, SampleRow, SamplesCsvWriter};
use ankle_emulator::offline::{SimulateRequest, simulate};
use ankle_profile::{BenchProfile, TrajectorySpec};
use ankle_protocol::Telemetry;
use ankle_records::mcap::McapRun;
use ankle_records::parquet::ParquetSamples;
use ankle_rerun::{ReceivedSample, RecorderConfig, RrdForm, RunRecorder, RunSetup};
use anyhow::{Context, Result};

struct Figure {
    form: &'static str,
    path: PathBuf,
    write_s: f64,
    read_s: f64,
    read_items: u64,
}

fn size(path: &Path) -> u64 {
    std::fs::metadata(path).map_or(0, |m| m.len())
}

/// A small deterministic jitter, µs (xorshift).
fn jitter(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state % 300
}

fn read_csv(path: &Path) -> Result<u64> {
    let text = ankle_analysis::samples_file::open(path)?;
    let mut n = 0;
    for row in ankle_analysis::samples_csv::reader(text).deserialize::<SampleRow>() {
        row?;
        n += 1;
    }
    Ok(n)
}

fn read_parquet(path: &Path) -> Result<u64> {
    let reader =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(File::open(path)?)?
            .build()?;
    let mut n = 0;
    for batch in reader {
        n += batch?.num_rows() as u64;
    }
    Ok(n)
}

fn read_mcap(path: &Path) -> Result<u64> {
    let bytes = std::fs::read(path)?;
    let mut n = 0;
    for message in mcap::MessageStream::new(&bytes)? {
        message?;
        n += 1;
    }
    Ok(n)
}

fn read_rrd(path: &Path) -> Result<u64> {
    use rerun::external::re_log_encoding::DecoderApp;
    let text: Box<dyn Read> = if ankle_analysis::samples_file::is_zstd(path)? {
        Box::new(zstd::stream::read::Decoder::new(File::open(path)?)?)
    } else {
        Box::new(File::open(path)?)
    };
    let mut n = 0;
    for msg in DecoderApp::decode_lazy(BufReader::with_capacity(1 << 20, text)) {
        drop(msg?);
        n += 1;
    }
    Ok(n)
}

fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64)> {
    let t0 = Instant::now();
    let v = f()?;
    Ok((v, t0.elapsed().as_secs_f64()))
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let duration_s: f64 = args.next().map_or(Ok(600.0), |s| s.parse())?;
    let scratch = tempfile::tempdir()?;
    let dir = args
        .next()
        .map_or_else(|| scratch.path().to_owned(), PathBuf::from);
    std::fs::create_dir_all(&dir)?;

    let profile_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench-configs/multi-pma-4.toml");
    let profile = BenchProfile::load(&profile_path)?;
    let gains = profile.default_gain_set();
    let spec = TrajectorySpec::parse("sine:20:1").context("trajectory")?;
    let req = SimulateRequest::new(&profile, spec, duration_s, gains, 1);
    let mut telemetry: Vec<Telemetry> = Vec::new();
    let (outcome, sim_s) = timed(|| Ok(simulate(&req, |t| telemetry.push(*t))?))?;
    let start_us: u64 = 1_766_000_000_000_000;
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let host_us: Vec<u64> = telemetry
        .iter()
        .map(|t| start_us + t.mcu_time_us + jitter(&mut seed))
        .collect();
    let rows: Vec<SampleRow> = telemetry
        .iter()
        .zip(&host_us)
        .map(|(t, &h)| SampleRow::from_telemetry(t).with_host_rx_us(h))
        .collect();
    let n = rows.len() as u64;
    println!(
        "{duration_s} s of multi-pma-4 sine:20:1: {n} samples (simulated in {sim_s:.1} s; {})",
        outcome.finish_reason
    );
    let inputs = RunInputs {
        profile: Some(profile.name().to_owned()),
        seed: Some(1),
        duration_s: Some(duration_s),
        ..RunInputs::default()
    };
    let mut figures = Vec::new();

    // The samples CSV, plain text (the kept form before).
    let path = dir.join("run.csv");
    let ((), write_s) = timed(|| {
        let mut w = SamplesCsvWriter::new(BufWriter::new(File::create(&path)?), Some(&inputs))?;
        for r in &rows {
            w.write(r)?;
        }
        w.flush()?;
        Ok(())
    })?;
    let (read_items, read_s) = timed(|| read_csv(&path))?;
    figures.push(Figure {
        form: "csv",
        path,
        write_s,
        read_s,
        read_items,
    });

    // The daemon's kept samples file: its own writer.
    let path = dir.join("run.csv.zst");
    let ((), write_s) = timed(|| {
        let mut w = ankle_daemon::store::SampleWriter::create(&path, &inputs)?;
        for r in &rows {
            w.write(r)?;
        }
        w.finish()?;
        Ok(())
    })?;
    let (read_items, read_s) = timed(|| read_csv(&path))?;
    figures.push(Figure {
        form: "csv.zst (kept)",
        path,
        write_s,
        read_s,
        read_items,
    });

    let path = dir.join("run.parquet");
    let ((), write_s) = timed(|| {
        let mut p = ParquetSamples::new(BufWriter::new(File::create(&path)?))?;
        for r in &rows {
            p.push(r)?;
        }
        p.finish()?;
        Ok(())
    })?;
    let (read_items, read_s) = timed(|| read_parquet(&path))?;
    figures.push(Figure {
        form: "parquet",
        path,
        write_s,
        read_s,
        read_items,
    });

    let path = dir.join("run.mcap");
    let ((), write_s) = timed(|| {
        let meta = BTreeMap::from([("profile".to_owned(), profile.name().to_owned())]);
        let mut m = McapRun::new(BufWriter::new(File::create(&path)?), &meta)?;
        for r in &rows {
            m.push(r)?;
        }
        m.finish()?;
        Ok(())
    })?;
    let (read_items, read_s) = timed(|| read_mcap(&path))?;
    figures.push(Figure {
        form: "mcap",
        path,
        write_s,
        read_s,
        read_items,
    });

    for (form, rrd_form) in [
        ("rrd (before)", RrdForm::Plain),
        ("rrd.zst over lz4", RrdForm::ZstdOverLz4),
        ("rrd.zst (kept)", RrdForm::Zstd),
    ] {
        let sub = dir.join(format!("rrd-{rrd_form:?}"));
        let mut config = RecorderConfig::new(&sub);
        config.rrd_form = rrd_form;
        let setup = RunSetup::from_configure("bench", &profile.to_configure(gains));
        let (path, write_s) = timed(|| {
            let mut rec = RunRecorder::start(&config, &setup)?;
            for (t, &h) in telemetry.iter().zip(&host_us) {
                rec.push_sample(ReceivedSample {
                    telemetry: *t,
                    host_time_ns: i64::try_from(h * 1000)?,
                });
            }
            Ok(rec.finish()?.path)
        })?;
        let (read_items, read_s) = timed(|| read_rrd(&path))?;
        figures.push(Figure {
            form,
            path,
            write_s,
            read_s,
            read_items,
        });
    }

    println!(
        "{:<18} {:>12} {:>9} {:>9} {:>9} {:>10}",
        "form", "bytes", "B/sample", "write s", "read s", "read items"
    );
    for f in &figures {
        let bytes = size(&f.path);
        println!(
            "{:<18} {:>12} {:>9.1} {:>9.2} {:>9.2} {:>10}",
            f.form,
            bytes,
            bytes as f64 / n as f64,
            f.write_s,
            f.read_s,
            f.read_items
        );
    }
    let bytes_of = |form: &str| {
        figures
            .iter()
            .find(|f| f.form == form)
            .map_or(0, |f| size(&f.path))
    };
    let before = bytes_of("csv") + bytes_of("rrd (before)");
    let kept = bytes_of("csv.zst (kept)") + bytes_of("rrd.zst (kept)");
    println!(
        "kept by default, samples + recording: before {:.1} B/sample (csv + rrd), now {:.1} B/sample (csv.zst + rrd.zst)",
        before as f64 / n as f64,
        kept as f64 / n as f64
    );
    Ok(())
}
