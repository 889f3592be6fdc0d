#!/usr/bin/env bash
# A throw-away PostgreSQL server for the tests and the lab demo, on loopback.
#
#   scripts/postgres.sh start   # start it (installing Debian's `postgresql` when
#                               # missing); prints the server URL on stdout
#   scripts/postgres.sh url     # the URL of the running server
#   scripts/postgres.sh env     # `export ANKLE_TEST_PG_URL=…` for `eval`
#   scripts/postgres.sh stop    # stop it and delete its data directory
#
# The server has its own data directory (ANKLE_PG_DIR, default
# /tmp/ankle-hil-pg-<hash of this checkout's path>), a free port on
# 127.0.0.1, its socket in that directory, `trust` authentication for the
# superuser `postgres` on loopback only, and fsync off (test data; nothing
# survives `stop`). Tests create their own databases on it
# (ANKLE_TEST_PG_URL is a server URL: `CREATE DATABASE` is allowed).
#
# postgres refuses to run as root: as root the server runs as the `postgres`
# user (created when the package did not). Any failure exits non-zero with
# the server's log on stderr: nothing is skipped.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
hash="$(printf '%s' "$repo" | md5sum | cut -c1-8)"
dir="${ANKLE_PG_DIR:-/tmp/ankle-hil-pg-$hash}"
data="$dir/data"
log="$dir/server.log"
url_file="$dir/url"

say() { echo "postgres.sh: $*" >&2; }

pg_bindir() {
    local d
    for d in $(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V -r); do
        if [[ -x "$d/postgres" && -x "$d/initdb" && -x "$d/pg_ctl" ]]; then
            echo "$d"
            return 0
        fi
    done
    return 1
}

install_postgres() {
    if pg_bindir >/dev/null && command -v psql >/dev/null; then
        return 0
    fi
    if [[ $(id -u) -ne 0 ]]; then
        say "PostgreSQL is not installed and this is not root: apt-get install postgresql"
        exit 1
    fi
    say "installing Debian's postgresql package"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2
    # The package's own cluster (and its start) is not used: our server has
    # its own data directory and port.
    apt-get install -y -qq --no-install-recommends postgresql postgresql-client >&2
    pg_bindir >/dev/null || { say "no postgres binaries after the install"; exit 1; }
}

# Run a command as the server's owner.
as_owner() {
    if [[ $(id -u) -eq 0 ]]; then
        runuser -u postgres -- "$@"
    else
        "$@"
    fi
}

ensure_user() {
    [[ $(id -u) -eq 0 ]] || return 0
    if ! id -u postgres >/dev/null 2>&1; then
        say "creating the postgres system user"
        useradd --system --home-dir /var/lib/postgresql --shell /bin/bash --user-group postgres
    fi
}

# A port nobody listens on, from a per-checkout base (two checkouts rarely collide).
free_port() {
    local base=$(( 20000 + (0x${hash:0:4} % 20000) )) p
    for p in $(seq "$base" $((base + 200))); do
        if ! (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
            echo "$p"
            return 0
        fi
    done
    return 1
}

running() {
    local bin
    bin="$(pg_bindir)" || return 1
    [[ -f "$data/postmaster.pid" ]] && as_owner "$bin/pg_ctl" -D "$data" status >/dev/null 2>&1
}

start() {
    install_postgres
    ensure_user
    local bin
    bin="$(pg_bindir)"
    if running && [[ -f "$url_file" ]]; then
        cat "$url_file"
        return 0
    fi
    rm -rf "$dir"
    mkdir -p "$dir"
    [[ $(id -u) -eq 0 ]] && chown postgres: "$dir"
    chmod 700 "$dir"
    as_owner "$bin/initdb" -D "$data" -U postgres -A trust --no-sync -E UTF8 --locale=C.UTF-8 \
        >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; say "initdb failed"; exit 1; }
    # Loopback only, trust only there (initdb's -A trust, and no TCP beyond 127.0.0.1).
    local port attempt
    for attempt in 1 2 3; do
        port="$(free_port)" || { say "no free port"; exit 1; }
        if as_owner "$bin/pg_ctl" -D "$data" -l "$log" -w -t 60 start -o \
            "-p $port -k $dir -c listen_addresses=127.0.0.1 -c max_connections=400 \
             -c fsync=off -c synchronous_commit=off -c full_page_writes=off \
             -c shared_buffers=64MB" >&2; then
            local url="postgres://postgres@127.0.0.1:$port/postgres"
            echo "$url" >"$url_file"
            say "PostgreSQL ($("$bin/postgres" --version)) at $url, data in $data"
            echo "$url"
            return 0
        fi
        say "start on port $port failed (attempt $attempt):"
        tail -n 20 "$log" >&2 || true
    done
    exit 1
}

stop() {
    local bin
    if bin="$(pg_bindir)" && [[ -f "$data/postmaster.pid" ]]; then
        as_owner "$bin/pg_ctl" -D "$data" -m fast -w stop >&2 || true
    fi
    rm -rf "$dir"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    url)
        running && [[ -f "$url_file" ]] || { say "not running (scripts/postgres.sh start)"; exit 1; }
        cat "$url_file"
        ;;
    env)
        running && [[ -f "$url_file" ]] || { say "not running (scripts/postgres.sh start)"; exit 1; }
        echo "export ANKLE_TEST_PG_URL=$(cat "$url_file")"
        ;;
    *)
        echo "usage: $0 start|stop|url|env" >&2
        exit 2
        ;;
esac
