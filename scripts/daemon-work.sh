# Sourced by the scripts that start a daemon of their own (records-check.sh,
# records-size.sh, python-client.sh): a scratch directory `$work` removed at
# exit, with the daemon `$daemon_pid` (when set) stopped first; and
# `free_port`, a free TCP port on loopback; `start_max_speed_daemon`.
work="$(mktemp -d)"
daemon_pid=""
cleanup() {
    if [ -n "$daemon_pid" ]; then
        kill -TERM "$daemon_pid" 2>/dev/null || true
        wait "$daemon_pid" 2>/dev/null || true
    fi
    rm -rf "$work"
}
trap cleanup EXIT

free_port() {
    python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}

# start_max_speed_daemon BIN_DIR: a daemon on the emulated bench at max
# speed under $work/data (log: $work/daemon.log), on a free port; sets
# $port, $api and $daemon_pid and waits until its bench is connected.
start_max_speed_daemon() {
    local bin="$1"
    port="$(free_port)"
    api="http://127.0.0.1:$port/api/v1"
    "$bin/ankle-daemon" --emulate --emulate-speed max --data-dir "$work/data" --listen "127.0.0.1:$port" \
        --profiles "$repo_root/bench-configs" --emulator-bin "$bin/ankle-emulator" \
        --heartbeat-timeout-ms 300 2>"$work/daemon.log" &
    daemon_pid=$!
    for _ in $(seq 1 300); do
        curl -fsS "$api/health" 2>/dev/null | grep -q '"bench_connected":true' && return 0
        sleep 0.1
    done
    echo "the daemon's bench did not connect within 30 s:" >&2
    cat "$work/daemon.log" >&2
    return 1
}
