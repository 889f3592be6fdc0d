#!/usr/bin/env bash
# Bounded fuzzing of the wire, run by the test command: the cargo-fuzz
# targets `decoder` (protocol/fuzz: the frame decoder of both directions) and
# `mcu_commands` (crates/ankle-firmware/fuzz: host byte streams through the
# decoder into the firmware's command handling, held to the protocol's state
# function), each for FUZZ_SECONDS (default 20) from the golden vectors as
# seed corpus. Installs cargo-fuzz when missing. A crash or a broken
# invariant fails the run and leaves its input in <project>/artifacts/<target>/.
#
# cargo-fuzz needs nightly -Z flags; RUSTC_BOOTSTRAP=1 unlocks them on the
# stable toolchain. No sanitizer (`-s none`): our crates forbid `unsafe`, and
# it halves the build; run with `-s address` by hand for the deep runs.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-20}

if ! cargo fuzz --version >/dev/null 2>&1; then
  echo "installing cargo-fuzz"
  cargo install cargo-fuzz --locked --version 0.13.2
fi

root=$(pwd)
for entry in protocol/fuzz:decoder crates/ankle-firmware/fuzz:mcu_commands; do
  project=${entry%%:*}
  target=${entry##*:}
  cd "$root/$project"
  mkdir -p "corpus/$target"
  python3 - "$target" "$root/protocol/vectors" <<'PY'
import glob, json, sys
target, vectors = sys.argv[1], sys.argv[2]
for f in glob.glob(f"{vectors}/*.json"):
    for v in json.load(open(f)):
        frame = bytes.fromhex(v["frame_hex"])
        if target == "mcu_commands" and "host_to_mcu" not in f:
            continue
        open(f"corpus/{target}/{v['name']}", "wb").write(frame)
if target == "mcu_commands":
    # A whole session: every host frame in order (hello, configure, … start).
    frames = b"".join(bytes.fromhex(v["frame_hex"]) for v in json.load(open(f"{vectors}/host_to_mcu.json")))
    open("corpus/mcu_commands/session", "wb").write(frames)
PY
  echo "== fuzzing $target for ${seconds} s"
  log="target/fuzz-$target.log"
  mkdir -p target
  status=0
  RUSTC_BOOTSTRAP=1 cargo fuzz run -s none "$target" -- -max_total_time="$seconds" \
    -print_final_stats=1 >"$log" 2>&1 || status=$?
  grep -E "^Done|^stat::number_of_executed_units|^SUMMARY|panicked|deadly signal" "$log" || true
  if [ "$status" -ne 0 ]; then
    tail -n 40 "$log"
    echo "FAIL: fuzz target $target (exit $status); inputs in $project/artifacts/$target/"
    exit 1
  fi
done
