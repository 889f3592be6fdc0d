#!/usr/bin/env bash
# Browser tests of the bench console (console/test/console.test.mjs):
# Debian's chromium driven by playwright-core (pinned in console/package.json
# and package-lock.json, installed with `npm ci`; no browser download), with
# axe-core for accessibility, against daemons on the emulated bench.
# Installs chromium + chromium-driver when missing. Needs the debug binaries
# ankle-daemon and ankle-emulator (built here when missing; scripts/test.sh
# has built them). Writes docs/console-lab.png and docs/console-run.png.
#   scripts/console-test.sh            the tests (80–115 s on 2 busy cores, most of it the viewer's wasm)
#   scripts/console-test.sh --figures  the figures of the console (page ready, e-stop, 10 000 runs)
#   scripts/console-test.sh --live-viewer  also the viewer on the LIVE run with --protect-reads
#                                      (opt-in: on a busy 2-core machine the live viewer's software
#                                      rendering starves the page and the test times out)
#   scripts/console-test.sh --token-only   only the --token --protect-reads tests
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
    echo "== installing Debian's chromium and chromium-driver"
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver
fi
(cd console && npm ci --no-audit --no-fund --loglevel=error)
target="${CARGO_TARGET_DIR:-target}"
if [ ! -x "$target/debug/ankle-daemon" ] || [ ! -x "$target/debug/ankle-emulator" ]; then
    cargo build -p ankle-daemon -p ankle-emulator --bins
fi
exec node console/test/console.test.mjs "$@"
