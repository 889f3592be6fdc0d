#!/usr/bin/env bash
# Cross-build every firmware binary for the Cortex-M3 (thumbv7m-none-eabi)
# and check that the STM32F103C8 board binary fits its flash and RAM.
#
# Toolchain: Debian's packages (rustup cannot add targets or rust-src here):
# rustc-web + cargo-web (rustc/cargo 1.96 that know thumbv7m-none-eabi),
# rust-web-src (the core sources -Zbuild-std compiles), lld (ld.lld) and
# qemu-system-arm (the PIL tests run the firmware under QEMU). Installed
# with apt-get when missing. RUSTC_BOOTSTRAP=1 allows the -Z flags.
#
# Outputs: firmware/target/thumbv7m-none-eabi/release/{ankle-pil,ankle-stm32f103}
# and firmware/target/size-report.txt.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(rustc-web cargo-web rust-web-src lld qemu-system-arm)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "== installing ${missing[*]}"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO=sudo
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

export RUSTC=/usr/bin/rustc
export RUSTC_BOOTSTRAP=1
# The firmware has its own workspace and target directory, whatever the
# host build uses (the size check and the PIL tests look there).
export CARGO_TARGET_DIR="$PWD/firmware/target"
CARGO=/usr/bin/cargo
echo "== cross toolchain: $($RUSTC --version), $($CARGO --version)"

echo "== cargo build --release (firmware/: ankle-pil, ankle-stm32f103)"
start=$(date +%s)
(cd firmware && "$CARGO" build --release --locked)
echo "== firmware build took $(( $(date +%s) - start )) s"

bash scripts/firmware-size.sh
