#!/usr/bin/env bash
# The Python client of the daemon (clients/python/ankle_hil_client),
# generated from the daemon's OpenAPI document by openapi-python-client
# (pinned, from PyPI, into .venv-records/).
#
# Usage: scripts/python-client.sh            regenerate clients/python/ (after `cargo build --bins`)
#        scripts/python-client.sh --check    fail when the checked-in client is not what the
#                                            daemon's document generates now
# Env:   CARGO_TARGET_DIR, RECORDS_VENV (default .venv-records)
set -euo pipefail

GENERATOR_VERSION="0.29.1"
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${RECORDS_VENV:-$repo_root/.venv-records}"
python="${PYTHON:-python3}"
target="${CARGO_TARGET_DIR:-$repo_root/target}"
out="$repo_root/clients/python"

if ! [ -x "$venv/bin/python" ]; then
    if ! "$python" -m venv --help >/dev/null 2>&1 && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq python3-venv
    fi
    "$python" -m venv "$venv"
fi
if ! "$venv/bin/openapi-python-client" --version 2>/dev/null | grep -q "$GENERATOR_VERSION"; then
    "$venv/bin/python" -m pip install --quiet "openapi-python-client==$GENERATOR_VERSION"
fi
[ -x "$target/debug/ankle-daemon" ] || { echo "build the daemon first: cargo build --bins" >&2; exit 2; }

# $work, its cleanup at exit, free_port.
# shellcheck source=daemon-work.sh
source "$repo_root/scripts/daemon-work.sh"

# The document as a daemon serves it (its profile enum from bench-configs/).
port="$(free_port)"
"$target/debug/ankle-daemon" --emulate --data-dir "$work/data" --listen "127.0.0.1:$port" \
    --profiles "$repo_root/bench-configs" --emulator-bin "$target/debug/ankle-emulator" 2>"$work/daemon.log" &
daemon_pid=$!
for _ in $(seq 1 200); do
    curl -fsS "http://127.0.0.1:$port/api/v1/openapi.json" -o "$work/openapi.json" 2>/dev/null && break
    sleep 0.1
done
[ -s "$work/openapi.json" ] || { echo "the daemon did not serve its OpenAPI document"; cat "$work/daemon.log"; exit 1; }
kill -TERM "$daemon_pid"; wait "$daemon_pid" 2>/dev/null || true; daemon_pid=""
"$venv/bin/python" -m json.tool --sort-keys "$work/openapi.json" >"$work/openapi.sorted.json"

(cd "$work" && PATH="$venv/bin:$PATH" "$venv/bin/openapi-python-client" generate \
    --path "$work/openapi.sorted.json" --config "$out/config.yaml" --meta none \
    --output-path "$work/ankle_hil_client" --overwrite >/dev/null)
rm -rf "$work/ankle_hil_client/.ruff_cache"

if [ "${1:-}" = "--check" ]; then
    if ! diff -r -q "$out/ankle_hil_client" "$work/ankle_hil_client" >/dev/null \
        || ! diff -q "$out/openapi.json" "$work/openapi.sorted.json" >/dev/null; then
        diff -r -u "$out/ankle_hil_client" "$work/ankle_hil_client" | head -40 || true
        echo "clients/python is not current: run scripts/python-client.sh and commit the result" >&2
        exit 1
    fi
    echo "python client: current (openapi-python-client $GENERATOR_VERSION)"
else
    rm -rf "$out/ankle_hil_client"
    cp -r "$work/ankle_hil_client" "$out/ankle_hil_client"
    cp "$work/openapi.sorted.json" "$out/openapi.json"
    echo "python client regenerated in $out/ankle_hil_client"
fi
