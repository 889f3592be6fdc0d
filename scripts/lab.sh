#!/usr/bin/env bash
# A lab on one machine: PostgreSQL (scripts/postgres.sh) and N emulated-bench
# daemons sharing its database `ankle_lab`.
#
#   scripts/lab.sh start [N]   # default N = 4: rig-1 s-pma, rig-2 d-pma,
#                              # rig-3 multi-pma-2, rig-4 multi-pma-4, …
#   scripts/lab.sh status      # GET /api/v1/benches
#   scripts/lab.sh stop        # SIGTERM the daemons, stop PostgreSQL
#
# rig-K listens on 127.0.0.1:$((8079 + K)) (rig-1 on 8080, the CLI's default
# URL); its records are under target/lab/rig-K, its log target/lab/rig-K.log.
# LAB_SPEED=max runs the emulated benches as fast as the link carries the
# telemetry (default: realtime).
set -euo pipefail
cd "$(dirname "$0")/.."
lab="target/lab"
profiles=(s-pma d-pma multi-pma-2 multi-pma-4)

start() {
    local n="${1:-4}"
    [[ "$n" =~ ^[1-9][0-9]?$ ]] || { echo "lab.sh: N must be 1..99" >&2; exit 2; }
    if [[ -f "$lab/pids" ]]; then
        echo "lab.sh: a lab is running (scripts/lab.sh stop first)" >&2
        exit 1
    fi
    cargo build -p ankle-daemon -p ankle-emulator >&2
    local server db
    server="$(bash scripts/postgres.sh start)"
    db="${server%/*}/ankle_lab"
    if [[ -z "$(psql -X -tA -d "$server" -c "SELECT 1 FROM pg_database WHERE datname = 'ankle_lab'")" ]]; then
        psql -X -q -d "$server" -c "CREATE DATABASE ankle_lab"
    fi
    mkdir -p "$lab"
    : >"$lab/pids"
    local k
    for k in $(seq 1 "$n"); do
        local id="rig-$k" port=$((8079 + k)) profile="${profiles[$(( (k - 1) % 4 ))]}"
        target/debug/ankle-daemon --emulate --emulate-speed "${LAB_SPEED:-realtime}" \
            --emulator-arg="--profile=bench-configs/$profile.toml" \
            --bench-profile "$profile" --bench-id "$id" --db "$db" \
            --listen "127.0.0.1:$port" --data-dir "$lab/$id" \
            >"$lab/$id.log" 2>&1 &
        echo "$!" >>"$lab/pids"
        echo "lab.sh: $id ($profile) on http://127.0.0.1:$port, log $lab/$id.log"
    done
    for k in $(seq 1 "$n"); do
        local port=$((8079 + k)) tries=0
        until curl -fsS "http://127.0.0.1:$port/api/v1/health" >/dev/null 2>&1; do
            tries=$((tries + 1))
            if [[ $tries -gt 200 ]]; then
                echo "lab.sh: rig-$k did not answer; its log:" >&2
                tail -n 30 "$lab/rig-$k.log" >&2
                stop
                exit 1
            fi
            sleep 0.1
        done
    done
    echo "lab.sh: $n benches up, database $db"
    echo "lab.sh: try  target/debug/ankle-daemon suite bench-configs/suites/paper.toml --wait"
}

stop() {
    if [[ -f "$lab/pids" ]]; then
        local pid
        while read -r pid; do
            kill -TERM "$pid" 2>/dev/null || true
        done <"$lab/pids"
        while read -r pid; do
            while kill -0 "$pid" 2>/dev/null; do sleep 0.1; done
        done <"$lab/pids"
        rm -f "$lab/pids"
    fi
    bash scripts/postgres.sh stop
}

case "${1:-}" in
    start) start "${2:-4}" ;;
    stop) stop ;;
    status) curl -fsS http://127.0.0.1:8080/api/v1/benches && echo ;;
    *)
        echo "usage: $0 start [N] | status | stop" >&2
        exit 2
        ;;
esac
