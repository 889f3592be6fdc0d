#!/usr/bin/env bash
# The protocol and the firmware core must build without std and without an
# allocator. No embedded target can be installed here, so check the three
# things that make that true on the host: each crate is #![no_std], neither
# names the alloc crate, and their dependency trees, resolved on their own,
# enable no "std" / "alloc" feature anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
for crate in protocol:ankle-protocol crates/ankle-firmware:ankle-firmware; do
  dir=${crate%%:*}; name=${crate##*:}
  cargo build -q -p "$name" --no-default-features
  if ! grep -q '^#!\[no_std\]' "$dir/src/lib.rs"; then
    echo "FAIL: $name: src/lib.rs is not #![no_std]"; status=1
  fi
  # `extern crate std` is allowed only in unit tests: right under
  # `#[cfg(test)]`, or in src/tests.rs / src/tests/ when lib.rs includes it
  # as `#[cfg(test)] mod tests;`.
  exempt=()
  if grep -qzP '#\[cfg\(test\)\]\s*mod tests;' "$dir/src/lib.rs"; then
    exempt=(--exclude=tests.rs --exclude-dir=tests)
  fi
  if grep -rnE -B1 "${exempt[@]}" 'extern crate (alloc|std)' "$dir/src" | grep -vE 'cfg\(test\)|^--$' | grep -E 'extern crate'; then
    echo "FAIL: $name names alloc/std outside #[cfg(test)]"; status=1
  fi
  enabled=$(cargo tree -q -p "$name" --no-default-features -e features,normal --prefix none \
    | grep -E 'feature "(std|alloc|use-std|alloc-[a-z]+)"' | sort -u || true)
  if [ -n "$enabled" ]; then
    echo "FAIL: $name pulls std/alloc through its dependencies:"; echo "$enabled"; status=1
  else
    echo "ok: $name is no_std with no allocator"
  fi
done
exit $status
