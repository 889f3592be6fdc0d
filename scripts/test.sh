#!/usr/bin/env bash
# The one test command: installs what the tests need (the rerun viewer CLI
# from PyPI, into .venv/), checks the no_std crates, fuzzes the wire for a
# bounded time, cross-builds the firmware (installing the Debian cross
# toolchain and QEMU when missing; STM32F103C8 budget check), builds the
# binaries the end-to-end tests spawn, then runs every test of the workspace
# and schemathesis (pinned, from PyPI, into .venv/) against the live daemon.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== installing test tools"
bash scripts/install-rerun.sh

echo "== no_std check (protocol, firmware core)"
bash scripts/check-no-std.sh

echo "== bounded fuzzing of the wire (cargo-fuzz installed when missing)"
bash scripts/fuzz.sh

echo "== firmware for the Cortex-M3 (cross toolchain + QEMU installed when missing; STM32F103C8 budget check)"
bash scripts/cross-build.sh

echo "== building the binaries the end-to-end tests spawn, and the tests"
# One invocation for both, so the binaries are built with the same (dev-
# dependency-unified) features as the tests and `cargo test` rebuilds nothing.
cargo build --workspace --bins --tests

echo "== cargo test --workspace"
cargo test --workspace

echo "== schemathesis: the OpenAPI document against the live daemon"
bash scripts/schemathesis.sh
