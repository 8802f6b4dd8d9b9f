#!/usr/bin/env bash
# The IIO guest test (tests/iio_vm/iio_vm_guest.sh) from the host: the guest kernel's modules
# extracted once into BUILD_DIR/iio-vm (apt-get download of the guest's linux-image package,
# the one tools/vcan-vm.sh boots), then one guest boot for every check.
#   tests/iio_vm/run.sh BUILD_DIR   (needs BUILD_DIR/bin/strapdown and BUILD_DIR/tests/liballoc_counter.so)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=$(cd "${1:-build}" && pwd)
work=$build/iio-vm
kpkg=$(ls -d "${STRAPDOWN_VM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/strapdown/vcan-vm}"/linux-image-*/ 2>/dev/null |
       sed 's#/$##; s#.*/##' | sort -V | tail -n1 || true)
[ -n "$kpkg" ] || kpkg=$(apt-cache depends linux-image-amd64 | sed -n 's/^ *Depends: *\(linux-image-[0-9][^ ]*\).*/\1/p' | head -n1)
mods=$work/kernel
if [ ! -e "$mods/.ok" ]; then
  rm -rf "$work" && mkdir -p "$work"
  (cd "$work" && apt-get download "$kpkg" >/dev/null && dpkg -x ./*.deb x)
  # Only the I2C and IIO module folders (the whole tree is ~400 MB).
  mkdir -p "$mods/drivers"
  mv "$work"/x/lib/modules/*/kernel/drivers/i2c "$work"/x/lib/modules/*/kernel/drivers/iio "$mods/drivers/"
  rm -rf "$work/x" "$work"/*.deb
  touch "$mods/.ok"
fi
out=$(mktemp -d "${TMPDIR:-/tmp}/strapdown-iio-vm.XXXXXX")
trap 'rm -rf "$out"' EXIT
tools/vcan-vm.sh --out "$out" -- /bin/sh tests/iio_vm/iio_vm_guest.sh "$build" "$mods" "$out" "$build/tests/liballoc_counter.so"
