#!/usr/bin/env bash
# The OpenAPI document is the truth: run schemathesis (pinned, from PyPI,
# into .venv/) with every check against a live daemon on the emulated bench
# (realtime, so the runs it submits stay small), the SSE endpoint included.
# Bounded: at most $ST_MAX_EXAMPLES cases per operation (default 10), so the
# run stays within a few minutes on 2 cores. Exits non-zero on any failure.
#
# Usage: scripts/schemathesis.sh   (after `cargo build --bins`)
# Env:   CARGO_TARGET_DIR, VENV (default .venv), ST_MAX_EXAMPLES, ST_REPORT_DIR
set -euo pipefail

SCHEMATHESIS_VERSION="4.32.5"
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${VENV:-$repo_root/.venv}"
python="${PYTHON:-python3}"
target="${CARGO_TARGET_DIR:-$repo_root/target}"
daemon_bin="$target/debug/ankle-daemon"
max_examples="${ST_MAX_EXAMPLES:-10}"
report_dir="${ST_REPORT_DIR:-$target/schemathesis}"

if ! [ -x "$venv/bin/python" ]; then
    if ! "$python" -m venv --help >/dev/null 2>&1 && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq python3-venv
    fi
    "$python" -m venv "$venv"
fi
if ! "$venv/bin/schemathesis" --version 2>/dev/null | grep -q "$SCHEMATHESIS_VERSION"; then
    "$venv/bin/python" -m pip install --quiet "schemathesis==$SCHEMATHESIS_VERSION"
fi
"$venv/bin/schemathesis" --version

[ -x "$daemon_bin" ] || { echo "build the daemon first: cargo build --bins" >&2; exit 2; }
data="$(mktemp -d)"
port="$("$venv/bin/python" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')"
"$daemon_bin" --emulate --data-dir "$data" --listen "127.0.0.1:$port" \
    --profiles "$repo_root/bench-configs" --heartbeat-timeout-ms 300 \
    2>"$data/daemon.log" &
daemon_pid=$!
cleanup() {
    kill -TERM "$daemon_pid" 2>/dev/null || true
    wait "$daemon_pid" 2>/dev/null || true
    rm -rf "$data"
}
trap cleanup EXIT
for _ in $(seq 1 200); do
    curl -fsS "http://127.0.0.1:$port/api/v1/health" >/dev/null 2>&1 && break
    sleep 0.1
done

# One run on record, so the operations on /runs/{id} reach their logic.
curl -fsS -X POST "http://127.0.0.1:$port/api/v1/runs" -H 'content-type: application/json' \
    -d '{"profile":"multi-pma-4","trajectory":{"kind":"sine","amplitude_deg":10,"omega_rad_s":1,"duration_s":0.5}}' >/dev/null

mkdir -p "$report_dir"
status=0
# One worker: with two, Hypothesis' concurrent ast.parse calls (describing
# its strategies) trip CPython 3.11's shared AST recursion-depth counter
# ("SystemError: AST constructor recursion depth mismatch") on a random
# operation — a runtime error of the tool, not of the API.
(cd "$repo_root" && "$venv/bin/schemathesis" --config-file "$repo_root/scripts/schemathesis.toml" run \
    "http://127.0.0.1:$port/api/v1/openapi.json" \
    --url "http://127.0.0.1:$port" \
    --checks all \
    --max-examples "$max_examples" \
    --workers 1 \
    --request-timeout 15 \
    --seed 1 \
    --report junit --report-dir "$report_dir") || status=$?
if [ "$status" -ne 0 ]; then
    echo "== daemon log (tail)"
    tail -n 40 "$data/daemon.log"
fi
exit "$status"
