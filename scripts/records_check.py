#!/usr/bin/env python3
"""Independent readers of the daemon's and the emulator's records (CI,
scripts/records-check.sh): pyarrow for Parquet, the `mcap` package for MCAP,
`prometheus_client`'s parser for /metrics.

  records_check.py parquet CSV PARQUET          rows, columns, dtypes, values equal the CSV's
  records_check.py suite PARQUET RUN_ID=CSV...  a suite's table: run columns, each run's rows equal its CSV
  records_check.py mcap CSV MCAP [EVENTS]       messages per channel = samples, first/last times = the CSV's
  records_check.py metrics FILE NAME...         parses as Prometheus text, every NAME is a family
  records_check.py moved BEFORE AFTER RUN_ID=CSV...  the runs' completion moved the counters it should
"""
import csv
import math
import sys

# Arrow types of the samples' columns (SampleRow: integers stay integers).
DTYPES = {
    "host_rx_us": "uint64",
    "mcu_time_us": "uint64",
    "sample_seq": "uint32",
    "desired_deg": "double",
    "angle_deg": "double",
    "error_deg": "double",
    "force_n": "double",
    "pressure_a_kpa": "uint16",
    "pressure_b_kpa": "uint16",
    "valve_mask": "uint8",
    "recruited_a": "uint8",
    "recruited_b": "uint8",
    "duty_a_permille": "uint16",
    "duty_b_permille": "uint16",
    "flags": "uint8",
    "tendon_force_a_n": "double",
    "tendon_force_b_n": "double",
    "max_force_a_n": "double",
    "max_force_b_n": "double",
}
SAMPLE_TOPICS = ["/ankle/joint_state", "/ankle/pressures", "/ankle/valves", "/ankle/force"]


def fail(msg):
    print(f"records check FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def read_csv(path):
    with open(path, newline="") as f:
        lines = [l for l in f if not l.startswith("#")]
    reader = csv.DictReader(lines)
    return reader.fieldnames or [], list(reader)


def typed(column, text):
    if text == "":
        return None
    return float(text) if DTYPES[column] == "double" else int(text)


def same(a, b):
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return a == b


def compare_table(columns, table, rows, label):
    if table.num_rows != len(rows):
        fail(f"{label}: {table.num_rows} Parquet rows, {len(rows)} CSV rows")
    data = {c: table.column(c).to_pylist() for c in columns}
    for i, row in enumerate(rows):
        for c in columns:
            want = typed(c, row[c])
            if not same(data[c][i], want):
                fail(f"{label}: row {i} column {c}: Parquet {data[c][i]!r}, CSV {want!r}")


def check_dtypes(schema, label):
    for name, want in DTYPES.items():
        got = str(schema.field(name).type)
        if got != want:
            fail(f"{label}: column {name} is {got}, expected {want}")


def parquet(csv_path, parquet_path, mode="same"):
    import pyarrow.parquet as pq

    header, rows = read_csv(csv_path)
    table = pq.read_table(parquet_path)
    if mode == "common":
        # simulate's CSV until the one SampleRow (branch rows) is merged:
        # the columns both have must agree.
        header = [c for c in header if c in table.column_names]
        if len(header) < 8:
            fail(f"only {header} in common")
    elif table.column_names != header:
        fail(f"Parquet columns {table.column_names} != CSV columns {header}")
    check_dtypes(table.schema, parquet_path)
    compare_table(header, table, rows, parquet_path)
    groups = pq.ParquetFile(parquet_path).metadata.num_row_groups
    print(f"parquet ok: {parquet_path}: {len(rows)} rows, {len(header)} typed columns, {groups} row groups, values equal {csv_path}")


def suite(parquet_path, *members):
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    table = pq.read_table(parquet_path)
    if table.column_names[:3] != ["run_id", "entry", "bench_id"]:
        fail(f"suite table starts {table.column_names[:3]}")
    check_dtypes(table.schema, parquet_path)
    total = 0
    for member in members:
        run_id, csv_path = member.split("=", 1)
        header, rows = read_csv(csv_path)
        header = [c for c in header if c in table.column_names]
        part = table.filter(pc.equal(table["run_id"], int(run_id)))
        compare_table(header, part, rows, f"{parquet_path} run {run_id}")
        total += len(rows)
    if total != table.num_rows:
        fail(f"suite table has {table.num_rows} rows, its runs' CSVs {total}")
    print(f"suite parquet ok: {parquet_path}: {len(members)} runs, {total} rows")


def mcap_check(csv_path, mcap_path, min_events="0"):
    from mcap.reader import make_reader

    _, rows = read_csv(csv_path)
    first = int(rows[0]["mcu_time_us"]) * 1000 if rows else None
    last = int(rows[-1]["mcu_time_us"]) * 1000 if rows else None
    seen = {}
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            n, lo, hi = seen.get(channel.topic, (0, None, None))
            t = message.log_time
            seen[channel.topic] = (n + 1, t if lo is None else min(lo, t), t if hi is None else max(hi, t))
            if schema.encoding != "jsonschema" or channel.message_encoding != "json":
                fail(f"{channel.topic}: schema {schema.encoding}, messages {channel.message_encoding}")
    for topic in SAMPLE_TOPICS:
        n, lo, hi = seen.get(topic, (0, None, None))
        if n != len(rows):
            fail(f"{mcap_path} {topic}: {n} messages, {len(rows)} samples")
        if (lo, hi) != (first, last):
            fail(f"{mcap_path} {topic}: times {lo}..{hi} ns, the run's {first}..{last} ns")
    events = seen.get("/ankle/events", (0, None, None))[0]
    if events < int(min_events):
        fail(f"{mcap_path}: {events} events, expected at least {min_events}")
    stats = summary.statistics
    if stats.message_count != 4 * len(rows) + events:
        fail(f"{mcap_path}: statistics count {stats.message_count} messages")
    print(f"mcap ok: {mcap_path}: {len(rows)} messages on each of {len(SAMPLE_TOPICS)} sample channels, {events} events, {first}..{last} ns")


def metrics(path, *names):
    from prometheus_client.parser import text_string_to_metric_families

    with open(path) as f:
        text = f.read()
    families = {fam.name: fam for fam in text_string_to_metric_families(text)}
    missing = [n for n in names if n not in families]
    if missing:
        fail(f"{path}: no metric families {missing} (have {sorted(families)})")
    print(f"metrics ok: {path}: {len(families)} families parse as Prometheus text")


def samples_of(path):
    from prometheus_client.parser import text_string_to_metric_families

    with open(path) as f:
        text = f.read()
    return [s for fam in text_string_to_metric_families(text) for s in fam.samples]


def total(samples, name, **labels):
    return sum(s.value for s in samples if s.name == name and all(s.labels.get(k) == v for k, v in labels.items()))


def moved(before_path, after_path, *members):
    before, after = samples_of(before_path), samples_of(after_path)
    rows = sum(len(read_csv(m.split("=", 1)[1])[1]) for m in members)
    checks = [
        ("runs finished (completed)", total(after, "ankle_runs_finished_total", state="completed")
         - total(before, "ankle_runs_finished_total", state="completed"), len(members)),
        ("runs in the store (completed)", total(after, "ankle_runs", state="completed")
         - total(before, "ankle_runs", state="completed"), len(members)),
        ("samples ingested", total(after, "ankle_ingest_samples_total") - total(before, "ankle_ingest_samples_total"), rows),
        ("POST /suites answered 201", total(after, "ankle_http_requests_total", method="POST", route="/api/v1/suites", status="201")
         - total(before, "ankle_http_requests_total", method="POST", route="/api/v1/suites", status="201"), 1),
        ("queue depth after", total(after, "ankle_run_queue_depth"), 0),
    ]
    for what, got, want in checks:
        if got != want:
            fail(f"metrics: {what} moved by {got}, expected {want}")
    if total(after, "ankle_link_heartbeat_gap_seconds_count") <= total(before, "ankle_link_heartbeat_gap_seconds_count"):
        fail("metrics: no heartbeat gaps observed during the suite")
    print(f"metrics moved as they should: {len(members)} runs completed, {rows} samples ingested")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        fail(__doc__)
    command, args = sys.argv[1], sys.argv[2:]
    {"parquet": parquet, "suite": suite, "mcap": mcap_check, "metrics": metrics, "moved": moved}.get(command, lambda *a: fail(__doc__))(*args)
