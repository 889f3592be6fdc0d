#!/usr/bin/env bash
# HTTP benchmark of the daemon (wrk, Debian package `wrk`; installed with
# apt-get when missing): requests/s, p50 and p99 at 100 connections on
# `GET /api/v1/runs/{id}` and `GET /api/v1/bench`, alone and while a
# realtime 1 kHz run streams every sample to 50 SSE subscribers.
#
# Each repetition starts a fresh daemon on the emulated bench (realtime), so
# the link's `heartbeat_worst_gap_us` is that repetition's. It checks that
# the run under load completed and passed with every sample (sequence
# accounting: 0 missing) and that the host's worst heartbeat gap stayed
# within the MCU watchdog (90 ms); prints each repetition and the medians;
# exits non-zero when any repetition failed. The SSE subscribers count the
# samples they got and the `lagged` events (what a slow client missed; that
# is the client's loss, not the run's).
#
# Usage: scripts/http-bench.sh   (after `cargo build --bins`; release:
#        CARGO_PROFILE=release). Env: REPS (3), WRK_SECONDS (10),
#        RUN_S (default: long enough to cover both wrk runs under load),
#        HTTP_BENCH_LOG (copy the last daemon log there).
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target="${CARGO_TARGET_DIR:-$repo_root/target}"
daemon_bin="$target/${CARGO_PROFILE:-debug}/ankle-daemon"
reps="${REPS:-3}"
wrk_s="${WRK_SECONDS:-10}"
run_s="${RUN_S:-$((2 * wrk_s + 8))}"
sse_clients=50
watchdog_ms=90

command -v wrk >/dev/null || { apt-get update -qq && apt-get install -y -qq wrk; }
[ -x "$daemon_bin" ] || { echo "build the daemon first: cargo build --bins" >&2; exit 2; }

work="$(mktemp -d)"
results="$work/results.jsonl"
daemon_pid=""
sse_pids=()
stop_daemon() {
    for p in "${sse_pids[@]}"; do kill "$p" 2>/dev/null || true; done
    sse_pids=()
    if [ -n "$daemon_pid" ]; then
        kill -TERM "$daemon_pid" 2>/dev/null || true
        wait "$daemon_pid" 2>/dev/null || true
        daemon_pid=""
    fi
}
cleanup() {
    stop_daemon
    rm -rf "$work"
}
trap cleanup EXIT

json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
wrk_json() { # label url → one JSON object: rps, p50_ms, p99_ms, errors
    wrk -t2 -c100 -d"${wrk_s}s" --latency "$2" | python3 -c '
import json, re, sys
out = sys.stdin.read()
def ms(v):
    m = re.fullmatch(r"([0-9.]+)(us|ms|s)", v)
    return float(m[1]) * {"us": 1e-3, "ms": 1.0, "s": 1e3}[m[2]]
lat = dict(re.findall(r"^\s+(50|99)%\s+(\S+)$", out, re.M))
rps = re.search(r"Requests/sec:\s+([0-9.]+)", out)
errors = " ".join(l.strip() for l in out.splitlines() if "Non-2xx" in l or "Socket errors" in l)
print(json.dumps({"label": sys.argv[1], "rps": float(rps[1]) if rps else None,
                  "p50_ms": ms(lat["50"]) if "50" in lat else None,
                  "p99_ms": ms(lat["99"]) if "99" in lat else None, "errors": errors}))
' "$1"
}

repetition() { # n → appends one JSON line to $results
    local data="$work/rep$1" port base
    mkdir -p "$data"
    port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')"
    base="http://127.0.0.1:$port/api/v1"
    "$daemon_bin" --emulate --data-dir "$data" --listen "127.0.0.1:$port" \
        --profiles "$repo_root/bench-configs" 2>"$data/daemon.log" &
    daemon_pid=$!
    for _ in $(seq 1 300); do
        curl -fsS "$base/bench" 2>/dev/null | grep -q '"state":"connected"' && break
        sleep 0.1
    done
    submit() {
        curl -fsS -X POST "$base/runs" -H 'content-type: application/json' -d "$1" | json 'd["id"]'
    }
    state_of() { curl -fsS "$base/runs/$1" | json 'd["state"]'; }
    sine() { echo "{\"profile\":\"multi-pma-4\",\"trajectory\":{\"kind\":\"sine\",\"amplitude_deg\":20,\"omega_rad_s\":1,\"duration_s\":$1}}"; }
    local first long
    first="$(submit "$(sine 1)")"
    while case "$(state_of "$first")" in queued|running) true ;; *) false ;; esac; do sleep 0.2; done

    local load_before idle_runs idle_bench
    load_before="$(cut -d' ' -f1 /proc/loadavg)"
    idle_runs="$(wrk_json "GET /runs/{id}" "$base/runs/$first")"
    idle_bench="$(wrk_json "GET /bench" "$base/bench")"

    local i
    for i in $(seq 1 "$sse_clients"); do
        curl -sN "$base/events?decimate=1" 2>/dev/null > >(awk '
            /^event: ?sample/ { s++ }
            /^event: ?lagged/ { l++; getline d; if (match(d, /[0-9]+/)) m += substr(d, RSTART, RLENGTH) }
            END { print s + 0, l + 0, m + 0 }' > "$data/sse.$i") &
        sse_pids+=("$!")
    done
    sleep 1 # the subscribers are connected before the run starts
    long="$(submit "$(sine "$run_s")")"
    while [ "$(state_of "$long")" = queued ]; do sleep 0.1; done
    local load_run run_runs run_bench
    run_runs="$(wrk_json "GET /runs/{id}" "$base/runs/$first")"
    run_bench="$(wrk_json "GET /bench" "$base/bench")"
    load_run="$(cut -d' ' -f1 /proc/loadavg)"
    while case "$(state_of "$long")" in queued|running) true ;; *) false ;; esac; do sleep 0.2; done
    curl -fsS "$base/runs/$long" > "$data/run.json"
    curl -fsS "$base/bench" > "$data/bench.json"
    sleep 5 # the SSE clients drain what the daemon still holds for them
    for p in "${sse_pids[@]}"; do kill "$p" 2>/dev/null || true; done
    sse_pids=()
    sleep 0.5
    stop_daemon
    [ -n "${HTTP_BENCH_LOG:-}" ] && cp "$data/daemon.log" "$HTTP_BENCH_LOG"
    python3 - "$data" "$1" "$load_before" "$load_run" "$idle_runs" "$idle_bench" "$run_runs" "$run_bench" >> "$results" <<'EOF'
import glob, json, sys
data, rep, load_before, load_run = sys.argv[1:5]
wrk = [json.loads(a) for a in sys.argv[5:9]]
run = json.load(open(f"{data}/run.json"))
link = json.load(open(f"{data}/bench.json"))["link"]
m = run.get("metrics") or {}
acc = m.get("accounting") or {}
sse = [tuple(map(int, open(f).read().split() or [0, 0, 0])) for f in glob.glob(f"{data}/sse.*")]
print(json.dumps({
    "rep": int(rep), "load_before": float(load_before), "load_run": float(load_run),
    "idle_runs": wrk[0], "idle_bench": wrk[1], "run_runs": wrk[2], "run_bench": wrk[3],
    "state": run["state"], "verdict": run.get("verdict"), "reason": run.get("reason"),
    "expected": int(round(run["request"]["trajectory"]["duration_s"] * 1000)),
    "samples": m.get("samples"), "missing": acc.get("missing_samples"),
    "dropped_frames": m.get("dropped_frames"),
    "heartbeat_worst_gap_us": link.get("heartbeat_worst_gap_us"),
    "scheduling": link.get("scheduling"), "target": link.get("target"),
    "sse_clients": len(sse), "sse_samples_min": min((s[0] for s in sse), default=0),
    "sse_lagged_events": sum(s[1] for s in sse), "sse_missed": sum(s[2] for s in sse),
    "late_heartbeat_warnings": open(f"{data}/daemon.log").read().count("heartbeat late"),
}))
EOF
    tail -n 1 "$results" | python3 -c "$print_rep"
}

print_rep='
import json, sys
r = json.loads(sys.stdin.read())
w = {k: r[k] for k in ("idle_runs", "idle_bench", "run_runs", "run_bench")}
print("rep %(rep)s: load %(load_before)s/%(load_run)s; run %(state)s %(verdict)s (%(reason)s), "
      "%(samples)s of %(expected)s samples, %(missing)s missing; worst heartbeat gap "
      "%(heartbeat_worst_gap_us)s us (%(late_heartbeat_warnings)s late-heartbeat warnings); "
      "link %(target)s %(scheduling)s" % r)
for k, v in w.items():
    print("    %-11s %-15s %9.0f req/s  p50 %7.2f ms  p99 %7.2f ms %s"
          % (k, v["label"], v["rps"], v["p50_ms"], v["p99_ms"], v["errors"]))
print("    SSE: %(sse_clients)s clients, fewest samples seen %(sse_samples_min)s, "
      "lagged events %(sse_lagged_events)s (missed %(sse_missed)s)" % r)
'

echo "== wrk -t2 -c100, ${wrk_s} s per figure; realtime run of ${run_s} s with ${sse_clients} SSE clients; ${reps} repetitions"
for n in $(seq 1 "$reps"); do repetition "$n"; done

python3 - "$results" "$watchdog_ms" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
watchdog_us = int(sys.argv[2]) * 1000
med = lambda xs: statistics.median(xs) if xs else float("nan")
print(f"== medians over {len(rows)} repetitions (load average {min(r['load_before'] for r in rows)}–{max(r['load_run'] for r in rows)})")
names = {"idle_runs": "GET /runs/{id}, idle bench", "idle_bench": "GET /bench, idle bench",
         "run_runs": "GET /runs/{id}, 1 kHz run + 50 SSE", "run_bench": "GET /bench, 1 kHz run + 50 SSE"}
for k, name in names.items():
    print(f"{name:<36} {med([r[k]['rps'] for r in rows]):>9.0f} req/s  p50 {med([r[k]['p50_ms'] for r in rows]):7.2f} ms  p99 {med([r[k]['p99_ms'] for r in rows]):7.2f} ms")
ok = [r["state"] == "completed" and r["verdict"] == "pass" and r["missing"] == 0
      and r["samples"] == r["expected"] and r["heartbeat_worst_gap_us"] < watchdog_us for r in rows]
print(f"run under load: {sum(ok)}/{len(rows)} passed with every sample; missing {[r['missing'] for r in rows]}; "
      f"worst heartbeat gap µs {[r['heartbeat_worst_gap_us'] for r in rows]} (median {med([r['heartbeat_worst_gap_us'] for r in rows]):.0f}; watchdog {watchdog_us})")
sys.exit(0 if all(ok) else 1)
EOF
