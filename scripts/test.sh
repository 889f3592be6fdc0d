#!/usr/bin/env bash
# The one test command: installs what the tests need (the rerun viewer CLI
# from PyPI, into .venv/), builds the binaries the end-to-end tests spawn,
<<<<<<< HEAD
# checks the no_std crates, cross-builds the firmware (installing the Debian
# cross toolchain and QEMU when missing), then runs every test of the workspace.
=======
# checks the no_std crates, fuzzes the wire for a bounded time, then runs
# every test of the workspace.
>>>>>>> main
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== installing test tools"
bash scripts/install-rerun.sh

echo "== no_std check (protocol, firmware core)"
bash scripts/check-no-std.sh

<<<<<<< HEAD
echo "== firmware for the Cortex-M3 (cross toolchain + QEMU installed when missing; STM32F103C8 budget check)"
bash scripts/cross-build.sh
=======
echo "== bounded fuzzing of the wire (cargo-fuzz installed when missing)"
bash scripts/fuzz.sh
>>>>>>> main

echo "== building the binaries the end-to-end tests spawn, and the tests"
# One invocation for both, so the binaries are built with the same (dev-
# dependency-unified) features as the tests and `cargo test` rebuilds nothing.
cargo build --workspace --bins --tests

echo "== cargo test --workspace"
cargo test --workspace
