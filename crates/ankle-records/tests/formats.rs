//! The Parquet and MCAP writers read back with the crates' own readers:
//! every row, every column, the types, the times; and the Parquet columns
//! are the CSV's columns (names, order) of the one row type.

use std::collections::BTreeMap;
use std::io::Cursor;

use ankle_protocol::Telemetry;
use ankle_records::SampleRow;
use ankle_records::mcap::{EventMessage, McapRun, SAMPLE_TOPICS, TOPIC_EVENTS};
use ankle_records::parquet::{ParquetSamples, RunKey, SAMPLE_COLUMNS, schema};
use arrow_array::Array;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type, UInt8Type, UInt16Type, UInt64Type};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn row(i: u32) -> SampleRow {
    let t = Telemetry {
        mcu_time_us: 5_000_000 + 1_000 * u64::from(i),
        sample_seq: i,
        encoder_counts: -5_000 + 37 * i as i32,
        desired_angle_mdeg: -12_345 + 7 * i as i32,
        force_cn: -98_765 + 13 * i as i32,
        pressure_a_kpa: 400 + (i % 7) as u16,
        pressure_b_kpa: 123,
        valve_mask: (i % 256) as u8,
        recruited_a: 2,
        recruited_b: 1,
        duty_a_permille: 500,
        duty_b_permille: 1000,
        flags: 3,
    };
    let mut r = SampleRow::from_telemetry(&t);
    if i.is_multiple_of(3) {
        r.host_rx_us = Some(17 + 1_000 * u64::from(i));
    }
    if i.is_multiple_of(2) {
        r.tendon_force_a_n = Some(f64::from(i) * 0.5);
    }
    r
}

/// Enough rows for several batches and two row groups.
const ROWS: u32 = 70_000;

#[test]
fn parquet_columns_are_the_csv_columns() {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(row(0)).unwrap();
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let names: Vec<&str> = SAMPLE_COLUMNS.iter().map(|c| c.0).collect();
    assert_eq!(names, header);
    let names: Vec<String> = schema(false)
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, header);
}

#[test]
fn a_runs_parquet_reads_back_row_for_row_and_typed() {
    let mut w = ParquetSamples::new(Vec::new()).unwrap();
    for i in 0..ROWS {
        w.push(&row(i)).unwrap();
    }
    assert_eq!(w.rows(), u64::from(ROWS));
    let bytes = w.finish().unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes)).unwrap();
    assert_eq!(builder.metadata().num_row_groups(), 2);
    let schema = builder.schema().clone();
    assert_eq!(
        schema.field_with_name("sample_seq").unwrap().data_type(),
        &DataType::UInt32
    );
    assert_eq!(
        schema.field_with_name("valve_mask").unwrap().data_type(),
        &DataType::UInt8
    );
    assert_eq!(
        schema
            .field_with_name("pressure_a_kpa")
            .unwrap()
            .data_type(),
        &DataType::UInt16
    );
    assert!(schema.field_with_name("host_rx_us").unwrap().is_nullable());
    let mut i = 0u32;
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        let time = batch
            .column_by_name("mcu_time_us")
            .unwrap()
            .as_primitive::<UInt64Type>();
        let host = batch
            .column_by_name("host_rx_us")
            .unwrap()
            .as_primitive::<UInt64Type>();
        let angle = batch
            .column_by_name("angle_deg")
            .unwrap()
            .as_primitive::<Float64Type>();
        let pa = batch
            .column_by_name("pressure_a_kpa")
            .unwrap()
            .as_primitive::<UInt16Type>();
        let mask = batch
            .column_by_name("valve_mask")
            .unwrap()
            .as_primitive::<UInt8Type>();
        let tendon = batch
            .column_by_name("tendon_force_a_n")
            .unwrap()
            .as_primitive::<Float64Type>();
        for k in 0..batch.num_rows() {
            let want = row(i);
            assert_eq!(time.value(k), want.mcu_time_us);
            assert_eq!(host.is_valid(k).then(|| host.value(k)), want.host_rx_us);
            assert_eq!(angle.value(k).to_bits(), want.angle_deg.to_bits());
            assert_eq!(pa.value(k), want.pressure_a_kpa);
            assert_eq!(mask.value(k), want.valve_mask);
            assert_eq!(
                tendon.is_valid(k).then(|| tendon.value(k)),
                want.tendon_force_a_n
            );
            i += 1;
        }
    }
    assert_eq!(i, ROWS);
}

#[test]
fn a_suites_parquet_says_whose_each_row_is() {
    let mut w = ParquetSamples::with_run_columns(Vec::new()).unwrap();
    let runs = [
        RunKey {
            run_id: 4,
            entry: "case-1".into(),
            bench_id: Some("rig-1".into()),
        },
        RunKey {
            run_id: 9,
            entry: "case-2".into(),
            bench_id: None,
        },
    ];
    assert!(w.push(&row(0)).is_err(), "a suite's row needs its run");
    for (n, run) in runs.iter().enumerate() {
        for i in 0..(10 + n as u32) {
            w.push_for(run, &row(i)).unwrap();
        }
    }
    let bytes = w.finish().unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))
        .unwrap()
        .build()
        .unwrap();
    let mut ids = Vec::new();
    let mut entries = Vec::new();
    for batch in reader {
        let batch = batch.unwrap();
        assert_eq!(batch.schema().field(0).name(), "run_id");
        let id = batch.column(0).as_primitive::<Int64Type>();
        let entry = batch.column(1).as_string::<i32>();
        for k in 0..batch.num_rows() {
            ids.push(id.value(k));
            entries.push(entry.value(k).to_owned());
        }
    }
    assert_eq!(ids.iter().filter(|&&id| id == 4).count(), 10);
    assert_eq!(ids.iter().filter(|&&id| id == 9).count(), 11);
    assert_eq!(entries.last().map(String::as_str), Some("case-2"));
}

fn mcap_bytes(streaming: bool, rows: u32) -> Vec<u8> {
    let meta = BTreeMap::from([("run_id".to_owned(), "7".to_owned())]);
    let events = [
        EventMessage {
            mcu_time_us: 5_000_000,
            kind: "state",
            text: "running",
            at: None,
        },
        EventMessage {
            mcu_time_us: 5_000_000 + 1_000 * u64::from(rows - 1),
            kind: "run",
            text: "done",
            at: Some("2026-01-01T00:00:00Z"),
        },
    ];
    if streaming {
        let mut w = McapRun::streaming(Vec::new(), &meta).unwrap();
        for i in 0..rows {
            w.push(&row(i)).unwrap();
        }
        for e in &events {
            w.event(e).unwrap();
        }
        w.finish().unwrap().into_inner()
    } else {
        let mut w = McapRun::new(Cursor::new(Vec::new()), &meta).unwrap();
        for i in 0..rows {
            w.push(&row(i)).unwrap();
        }
        for e in &events {
            w.event(e).unwrap();
        }
        w.finish().unwrap().into_inner()
    }
}

#[test]
fn mcap_has_every_sample_on_every_channel_at_mcu_time() {
    let rows = 20_000;
    for streaming in [false, true] {
        let bytes = mcap_bytes(streaming, rows);
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a summary section");
        let stats = summary.stats.expect("statistics");
        assert_eq!(stats.message_count, 4 * u64::from(rows) + 2);
        assert_eq!(stats.message_start_time, 5_000_000_000);
        let mut per_topic: BTreeMap<String, (u64, u64, u64)> = BTreeMap::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let e = per_topic
                .entry(m.channel.topic.clone())
                .or_insert((0, u64::MAX, 0));
            e.0 += 1;
            e.1 = e.1.min(m.log_time);
            e.2 = e.2.max(m.log_time);
            let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            assert!(value.is_object());
            assert_eq!(m.channel.message_encoding, "json");
            assert_eq!(m.channel.schema.as_ref().unwrap().encoding, "jsonschema");
        }
        for topic in SAMPLE_TOPICS {
            let (n, first, last) = per_topic[topic];
            assert_eq!(n, u64::from(rows), "{topic}");
            assert_eq!(first, row(0).mcu_time_us * 1000);
            assert_eq!(last, row(rows - 1).mcu_time_us * 1000);
        }
        assert_eq!(per_topic[TOPIC_EVENTS].0, 2);
    }
}
