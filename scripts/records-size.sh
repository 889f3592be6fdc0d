#!/usr/bin/env bash
# What the daemon keeps of one long run, per sample: a daemon on the
# emulated bench at max speed runs DURATION s (default 600) of 20 sin t at
# 1 kHz on multi-pma-4; then every file under its data directory is listed
# with its bytes and bytes per sample (the samples file, the .rrd, the
# twin's CSV when the twin check ran, the database), and the total.
#
# Usage: scripts/records-size.sh [DURATION_S]   (after `cargo build --bins`)
# Env:   CARGO_TARGET_DIR; RECORDS_KEEP=DIR keeps a copy of the data directory
set -euo pipefail
duration="${1:-600}"
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${CARGO_TARGET_DIR:-$repo_root/target}/debug"
for b in ankle-emulator ankle-daemon; do
    [ -x "$bin/$b" ] || { echo "build the binaries first: cargo build --bins" >&2; exit 2; }
done
# $work, its cleanup at exit, free_port, start_max_speed_daemon.
# shellcheck source=daemon-work.sh
source "$repo_root/scripts/daemon-work.sh"
start_max_speed_daemon "$bin"
start=$(date +%s.%N)
id="$(curl -fsS -X POST "$api/runs" -H 'content-type: application/json' -d "{
  \"profile\": \"multi-pma-4\",
  \"trajectory\": {\"kind\": \"sine\", \"amplitude_deg\": 20, \"omega_rad_s\": 1, \"duration_s\": $duration}}" |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')"
state=""
for _ in $(seq 1 36000); do
    state="$(curl -fsS "$api/runs/$id" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')"
    case "$state" in queued|running) sleep 0.5 ;; *) break ;; esac
done
end=$(date +%s.%N)
# The twin check runs after the run: wait for its verdict (or its failure).
for _ in $(seq 1 600); do
    twin="$(curl -fsS "$api/runs/$id" | python3 -c 'import json,sys; t=json.load(sys.stdin).get("twin") or {}; print(t.get("state",""))')"
    case "$twin" in ""|pending|running) sleep 0.5 ;; *) break ;; esac
done
samples="$(curl -fsS "$api/runs/$id" | python3 -c 'import json,sys; print(json.load(sys.stdin)["metrics"]["samples"])')"
echo "run $id: $state, $samples samples, ${duration} s at max speed in $(python3 -c "print(round($end-$start,1))") s wall; twin: ${twin:-none}"
total=0
printf '%-28s %12s %10s\n' file bytes B/sample
while IFS= read -r f; do
    bytes=$(stat -c %s "$f")
    total=$((total + bytes))
    printf '%-28s %12d %10.1f\n' "${f#"$work/data/"}" "$bytes" "$(python3 -c "print($bytes/$samples)")"
done < <(find "$work/data" -type f | sort)
printf '%-28s %12d %10.1f\n' "total (data dir)" "$total" "$(python3 -c "print($total/$samples)")"
# RECORDS_KEEP=DIR: keep a copy of the data directory there (to inspect it).
if [ -n "${RECORDS_KEEP:-}" ]; then cp -r "$work/data" "$RECORDS_KEEP"; fi
