#!/usr/bin/env bash
# HTTP benchmark of the daemon (wrk, Debian package `wrk`; installed with
# apt-get when missing): requests/s, p50 and p99 at 100 connections on
# `GET /api/v1/runs/{id}` and `GET /api/v1/bench`, alone and while a
# realtime 1 kHz run streams every sample to 50 SSE subscribers. Prints the
# figures and checks that the run lost nothing (every sample, no sequence
# gap, completed: its heartbeat kept within the MCU's watchdog).
#
# Usage: scripts/http-bench.sh   (after `cargo build --bins`; release:
#        CARGO_PROFILE=release). Env: WRK_SECONDS (default 10), RUN_S (default 40).
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target="${CARGO_TARGET_DIR:-$repo_root/target}"
daemon_bin="$target/${CARGO_PROFILE:-debug}/ankle-daemon"
wrk_s="${WRK_SECONDS:-10}"
run_s="${RUN_S:-40}"

command -v wrk >/dev/null || { apt-get update -qq && apt-get install -y -qq wrk; }
[ -x "$daemon_bin" ] || { echo "build the daemon first: cargo build --bins" >&2; exit 2; }

data="$(mktemp -d)"
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')"
base="http://127.0.0.1:$port/api/v1"
"$daemon_bin" --emulate --data-dir "$data" --listen "127.0.0.1:$port" \
    --profiles "$repo_root/bench-configs" 2>"$data/daemon.log" &
daemon_pid=$!
sse_pids=()
cleanup() {
    for p in "${sse_pids[@]}"; do kill "$p" 2>/dev/null || true; done
    kill -TERM "$daemon_pid" 2>/dev/null || true
    wait "$daemon_pid" 2>/dev/null || true
    [ -n "${HTTP_BENCH_LOG:-}" ] && cp "$data/daemon.log" "$HTTP_BENCH_LOG"
    rm -rf "$data"
}
trap cleanup EXIT
for _ in $(seq 1 300); do
    curl -fsS "$base/bench" 2>/dev/null | grep -q '"state":"connected"' && break
    sleep 0.1
done

submit() {
    curl -fsS -X POST "$base/runs" -H 'content-type: application/json' -d "$1" |
        python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])'
}
wait_state() { # id → final run JSON
    while :; do
        run="$(curl -fsS "$base/runs/$1")"
        case "$(printf '%s' "$run" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')" in
            queued|running) sleep 0.2 ;;
            *) printf '%s' "$run"; return ;;
        esac
    done
}
bench() { # label url
    out="$(wrk -t2 -c100 -d"${wrk_s}s" --latency "$2")"
    rps="$(printf '%s\n' "$out" | awk '/Requests\/sec/ {print $2}')"
    p50="$(printf '%s\n' "$out" | awk '$1 == "50%" {print $2}')"
    p99="$(printf '%s\n' "$out" | awk '$1 == "99%" {print $2}')"
    errors="$(printf '%s\n' "$out" | awk '/Non-2xx|Socket errors/ {print}' | tr '\n' ' ')"
    printf '%-42s %10s req/s   p50 %8s   p99 %8s %s\n' "$1" "$rps" "$p50" "$p99" "$errors"
}

sine() { echo "{\"profile\":\"multi-pma-4\",\"trajectory\":{\"kind\":\"sine\",\"amplitude_deg\":20,\"omega_rad_s\":1,\"duration_s\":$1}}"; }
first="$(submit "$(sine 1)")"
wait_state "$first" >/dev/null

echo "== wrk, 100 connections, ${wrk_s} s each"
bench "GET /runs/{id} (idle bench)" "$base/runs/$first"
bench "GET /bench (idle bench)" "$base/bench"

long="$(submit "$(sine "$run_s")")"
for _ in $(seq 1 50); do
    curl -sN "$base/events?decimate=1" >/dev/null 2>&1 &
    sse_pids+=("$!")
done
while [ "$(curl -fsS "$base/runs/$long" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')" = queued ]; do sleep 0.1; done
bench "GET /runs/{id} (1 kHz run, 50 SSE clients)" "$base/runs/$first"
bench "GET /bench (1 kHz run, 50 SSE clients)" "$base/bench"
run="$(wait_state "$long")"
curl -fsS "$base/bench" | python3 -c 'import json,sys; l=json.load(sys.stdin)["link"]; print("== link: heartbeat_worst_gap_us", l.get("heartbeat_worst_gap_us"))' || true
printf '%s' "$run" | python3 -c '
import json, sys
run = json.load(sys.stdin)
m = run["metrics"] or {}
expected = int(round(run["request"]["trajectory"]["duration_s"] * 1000))
samples, dropped = m.get("samples"), m.get("dropped_frames")
print(f"== the run during the load: {run['"'"'state'"'"']} ({run.get('"'"'reason'"'"')}), {samples} samples of {expected}, {dropped} lost")
ok = run["state"] == "completed" and samples == expected and dropped == 0
sys.exit(0 if ok else 1)
'
