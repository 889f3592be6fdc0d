# Sourced by the scripts that start a daemon of their own (records-check.sh,
# records-size.sh, python-client.sh): a scratch directory `$work` removed at
# exit, with the daemon `$daemon_pid` (when set) stopped first; and
# `free_port`, a free TCP port on loopback.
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
