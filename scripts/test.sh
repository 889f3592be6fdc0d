#!/usr/bin/env bash
# The one test command: installs what the tests need (the rerun viewer CLI
# from PyPI, into .venv/), checks the no_std crates, fuzzes the wire for a
# bounded time, cross-builds the firmware (installing the Debian cross
# toolchain and QEMU when missing; STM32F103C8 budget check), builds the
# binaries the end-to-end tests spawn, starts a throw-away PostgreSQL server
# (Debian's postgresql, installed when missing; stopped at the end, also on
# failure), then runs every test of the workspace, the daemon-facing
# end-to-end tests a second time with every daemon on PostgreSQL, and
# schemathesis (pinned, from PyPI, into .venv/) against the live daemon; the
# bench console's browser tests (Debian's chromium, installed when missing;
# playwright-core and axe-core from npm, pinned in console/package-lock.json).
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

echo "== the bench console in a browser (scripts/console-test.sh: chromium + playwright-core + axe-core)"
bash scripts/console-test.sh
echo "== the Python client is current (scripts/python-client.sh --check), and the records in the field's formats: Parquet, MCAP and /metrics read back by pyarrow, mcap, prometheus_client (scripts/records-check.sh)"
bash scripts/python-client.sh --check
bash scripts/records-check.sh

echo "== PostgreSQL for the lab tests (scripts/postgres.sh; a failure to start fails the run)"
trap 'bash scripts/postgres.sh stop' EXIT
ANKLE_TEST_PG_URL="$(bash scripts/postgres.sh start)"
export ANKLE_TEST_PG_URL

echo "== cargo test --workspace"
cargo test --workspace

echo "== the daemon-facing end-to-end tests again, every daemon on PostgreSQL (ANKLE_TEST_DB=postgres)"
pg_start=$(date +%s)
ANKLE_TEST_DB=postgres cargo test --workspace \
    --test e2e_api --test e2e_http_records --test e2e_abort_estop --test e2e_shutdown_disk
echo "== the PostgreSQL pass took $(( $(date +%s) - pg_start )) s"

echo "== schemathesis: the OpenAPI document against the live daemon"
bash scripts/schemathesis.sh
