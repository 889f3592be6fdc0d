#!/usr/bin/env bash
# Install the rerun viewer/CLI matching the pinned rerun crate (=0.36.3) from
# PyPI into a virtual environment (default: <repo>/.venv), and disable its
# analytics. Idempotent: does nothing when the right version is already there.
#
# Usage: scripts/install-rerun.sh [VENV_DIR]
# Afterwards: VENV_DIR/bin/rerun (the tests look there, or at $RERUN_BIN).
set -euo pipefail

RERUN_VERSION="0.36.3"
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${1:-$repo_root/.venv}"
python="${PYTHON:-python3}"

if [ -x "$venv/bin/rerun" ] && "$venv/bin/rerun" --version 2>/dev/null | grep -q "$RERUN_VERSION"; then
    echo "rerun $RERUN_VERSION already installed in $venv"
else
    # Debian's system python needs python3-venv for `-m venv` (the image's pyenv python has it).
    if ! "$python" -m venv --help >/dev/null 2>&1 && command -v apt-get >/dev/null; then
        apt-get update -qq && apt-get install -y -qq python3-venv
    fi
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    "$venv/bin/python" -m pip install --quiet "rerun-sdk==$RERUN_VERSION"
fi

"$venv/bin/rerun" analytics disable >/dev/null
"$venv/bin/rerun" --version
echo "rerun CLI: $venv/bin/rerun"
