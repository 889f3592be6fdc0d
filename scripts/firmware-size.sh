#!/usr/bin/env bash
# Flash and RAM of the firmware binaries (from the ELF section sizes) and the
# STM32F103C8 budget check: FAILS when the board binary does not fit 64 KiB of
# flash, or its static RAM plus a 4 KiB stack reserve does not fit 20 KiB.
# Flash = .vector_table + .text + .rodata + .data (its load image);
# static RAM = .data + .bss + .uninit. Written to firmware/target/size-report.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=firmware/target/thumbv7m-none-eabi/release
report=firmware/target/size-report.txt
FLASH_BUDGET=$((64 * 1024))
RAM_BUDGET=$((20 * 1024))
STACK_RESERVE=$((4 * 1024))

measure() { # ELF -> "flash ram"
    size -A "$1" | awk '
        $1 == ".vector_table" || $1 == ".text" || $1 == ".rodata" { flash += $2 }
        $1 == ".data" { flash += $2; ram += $2 }
        $1 == ".bss" || $1 == ".uninit" { ram += $2 }
        END { print flash + 0, ram + 0 }'
}

mkdir -p "$(dirname "$report")"
: > "$report"
status=0
for bin in ankle-pil ankle-stm32f103; do
    if [ ! -f "$dir/$bin" ]; then
        echo "FAIL: $dir/$bin is missing (run scripts/cross-build.sh)" >&2
        status=1
        continue
    fi
    read -r flash ram < <(measure "$dir/$bin")
    line=$(awk -v b="$bin" -v f="$flash" -v r="$ram" 'BEGIN {
        printf "%-16s flash %6d B (%5.1f KiB)  static RAM %6d B (%5.1f KiB)", b, f, f / 1024, r, r / 1024 }')
    if [ "$bin" = ankle-stm32f103 ]; then
        line+=$(awk -v f="$flash" -v r="$ram" -v fb="$FLASH_BUDGET" -v rb="$RAM_BUDGET" -v s="$STACK_RESERVE" 'BEGIN {
            printf "   STM32F103C8: %.0f %% of 64 KiB flash, %.0f %% of 20 KiB RAM with a 4 KiB stack", 100 * f / fb, 100 * (r + s) / rb }')
        if (( flash > FLASH_BUDGET )); then
            echo "FAIL: $bin needs $flash B of flash, the STM32F103C8 has $FLASH_BUDGET" >&2
            status=1
        fi
        if (( ram + STACK_RESERVE > RAM_BUDGET )); then
            echo "FAIL: $bin needs $ram B of static RAM + $STACK_RESERVE B stack, the STM32F103C8 has $RAM_BUDGET" >&2
            status=1
        fi
    fi
    echo "$line" | tee -a "$report"
done
exit $status
