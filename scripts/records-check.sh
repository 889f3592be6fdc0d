#!/usr/bin/env bash
# The records in the field's formats, read back by independent readers
# (pinned, from PyPI, into .venv-records/): pyarrow reads the Parquet of
# `simulate --parquet`, of a run and of a suite, and finds the CSV's rows,
# columns, types and values; the `mcap` package reads the MCAP of
# `simulate --mcap` and of a run and finds every sample on every channel
# at the run's first and last MCU times; prometheus_client's parser (and
# promtool, when installed) reads GET /metrics, and a suite's completion
# moves the counters it should. A few seconds on the emulated bench.
#
# Usage: scripts/records-check.sh   (after `cargo build --bins`)
# Env:   CARGO_TARGET_DIR, RECORDS_VENV (default .venv-records)
set -euo pipefail

PYARROW_VERSION="26.0.1"
MCAP_VERSION="1.6.0"
PROMETHEUS_CLIENT_VERSION="0.27.0"
PANDAS_VERSION="2.3.3"

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${RECORDS_VENV:-$repo_root/.venv-records}"
python="${PYTHON:-python3}"
target="${CARGO_TARGET_DIR:-$repo_root/target}"
bin="$target/debug"
check="$venv/bin/python $repo_root/scripts/records_check.py"

if ! [ -x "$venv/bin/python" ]; then
    if ! "$python" -m venv --help >/dev/null 2>&1 && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq python3-venv
    fi
    "$python" -m venv "$venv"
fi
if ! "$venv/bin/python" - <<PY 2>/dev/null
import importlib.metadata as m
want = {"pyarrow": "$PYARROW_VERSION", "mcap": "$MCAP_VERSION",
        "prometheus_client": "$PROMETHEUS_CLIENT_VERSION", "pandas": "$PANDAS_VERSION"}
raise SystemExit(any(m.version(k) != v for k, v in want.items()))
PY
then
    "$venv/bin/python" -m pip install --quiet "pyarrow==$PYARROW_VERSION" "mcap==$MCAP_VERSION" \
        "prometheus-client==$PROMETHEUS_CLIENT_VERSION" "pandas==$PANDAS_VERSION"
fi

for b in ankle-emulator ankle-daemon; do
    [ -x "$bin/$b" ] || { echo "build the binaries first: cargo build --bins" >&2; exit 2; }
done
# $work, its cleanup at exit, free_port, start_max_speed_daemon.
# shellcheck source=daemon-work.sh
source "$repo_root/scripts/daemon-work.sh"

echo "-- simulate --csv --parquet --mcap"
"$bin/ankle-emulator" simulate --profile "$repo_root/bench-configs/multi-pma-4.toml" \
    --trajectory sine:20:1 --duration 2 \
    --csv "$work/sim.csv" --parquet "$work/sim.parquet" --mcap "$work/sim.mcap" >"$work/sim.json"
$check parquet "$work/sim.csv" "$work/sim.parquet" common
$check mcap "$work/sim.csv" "$work/sim.mcap" 1

echo "-- a daemon on the emulated bench: a suite of two runs"
start_max_speed_daemon "$bin"
curl -fsS "http://127.0.0.1:$port/metrics" >"$work/metrics-before.txt"
suite="$(curl -fsS -X POST "$api/suites" -H 'content-type: application/json' -d '{
  "name": "records-check",
  "runs": [
    {"name": "sine", "request": {"profile": "multi-pma-4", "trajectory": {"kind": "sine", "amplitude_deg": 20, "omega_rad_s": 1, "duration_s": 1.5}}},
    {"name": "step", "request": {"profile": "multi-pma-4", "trajectory": {"kind": "step", "from_deg": 0, "to_deg": 10, "at_s": 0.2, "duration_s": 1}}}
  ]}')"
suite_id="$(echo "$suite" | "$venv/bin/python" -c 'import json,sys; print(json.load(sys.stdin)["id"])')"
for _ in $(seq 1 600); do
    curl -fsS "$api/suites/$suite_id" | grep -q '"state":"finished"' && break
    sleep 0.1
done
curl -fsS "$api/suites/$suite_id" | grep -q '"state":"finished"' || { echo "suite did not finish"; tail -20 "$work/daemon.log"; exit 1; }
members=()
for run in $(curl -fsS "$api/suites/$suite_id" | "$venv/bin/python" -c 'import json,sys; print(" ".join(str(r["run_id"]) for r in json.load(sys.stdin)["runs"]))'); do
    curl -fsS "$api/runs/$run/samples" -o "$work/run-$run.csv"
    curl -fsS "$api/runs/$run/samples.parquet" -o "$work/run-$run.parquet"
    curl -fsS "$api/runs/$run/recording.mcap" -o "$work/run-$run.mcap"
    $check parquet "$work/run-$run.csv" "$work/run-$run.parquet" common
    $check mcap "$work/run-$run.csv" "$work/run-$run.mcap" 2
    members+=("$run=$work/run-$run.csv")
done
curl -fsS "$api/suites/$suite_id/samples.parquet" -o "$work/suite.parquet"
$check suite "$work/suite.parquet" "${members[@]}"

echo "-- GET /metrics"
curl -fsS "http://127.0.0.1:$port/metrics" >"$work/metrics-after.txt"
$check metrics "$work/metrics-after.txt" ankle_http_requests ankle_http_request_duration_seconds \
    ankle_link_heartbeat_gap_seconds ankle_ingest_samples ankle_runs_finished ankle_runs \
    ankle_run_queue_depth ankle_link_up ankle_link_rx_bytes ankle_link_frame_errors ankle_store_pool_connections
$check moved "$work/metrics-before.txt" "$work/metrics-after.txt" "${members[@]}"
if command -v promtool >/dev/null; then
    promtool check metrics <"$work/metrics-after.txt"
    echo "promtool check metrics: ok"
fi
echo "-- the Python client's example (clients/python/example.py: a suite, waited for, its Parquet in pandas)"
if "$venv/bin/python" -c 'import httpx, attrs, dateutil' 2>/dev/null; then
    PYTHONPATH="$repo_root/clients/python" "$venv/bin/python" "$repo_root/clients/python/example.py" "http://127.0.0.1:$port"
else
    echo "the client's dependencies are missing: run scripts/python-client.sh --check first" >&2
    exit 1
fi
echo "records check: ok"
