#!/usr/bin/env bash
# The IIO guest test (tests/iio_vm/iio_vm_guest.sh) from the host: the guest kernel's modules
# extracted once into BUILD_DIR/iio-vm (apt-get download of the guest's linux-image package,
# the one tools/vcan-vm.sh boots), then one guest boot for every check.
# The test GPIO chip for the bridge's strap and the test IIO trigger for the triggered buffer are
# built against the guest kernel's headers.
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
# The bridge circuit's strap needs a GPIO chip the guest kernel lacks: a test chip module
# (tests/iio_vm/strapdown_test_gpio/), built here against the guest kernel's headers
# (linux-headers-VERSION, installed by tools/install-deps.sh), a few seconds.
kver=${kpkg#linux-image-}
headers=/usr/src/linux-headers-$kver
gpio_build=$work/strapdown_test_gpio
if [ ! -d "$headers" ]; then
  echo "FAIL: no $headers: the guest kernel's headers are needed to build the test GPIO chip (apt-get install" \
       "linux-headers-$kver, or tools/install-deps.sh test)" >&2
  exit 1
fi
src=tests/iio_vm/strapdown_test_gpio
if [ ! -e "$gpio_build/strapdown_test_gpio.ko" ] || [ "$src/strapdown_test_gpio.c" -nt "$gpio_build/strapdown_test_gpio.ko" ]; then
  rm -rf "$gpio_build" && mkdir -p "$gpio_build" && cp "$src/strapdown_test_gpio.c" "$src/Kbuild" "$gpio_build/"
  make -s -C "$headers" M="$gpio_build" modules >"$gpio_build/make.log" 2>&1 ||
    { cat "$gpio_build/make.log" >&2; echo "FAIL: the test GPIO chip module did not build against $headers" >&2; exit 1; }
fi
# The triggered-buffer check needs a trigger the guest kernel lacks (no software triggers, no IRQ
# on i2c-stub): tests/iio_vm/strapdown_test_trigger/, an hrtimer-driven IIO trigger, built the same way.
trig_build=$work/strapdown_test_trigger
src=tests/iio_vm/strapdown_test_trigger
if [ ! -e "$trig_build/strapdown_test_trigger.ko" ] || [ "$src/strapdown_test_trigger.c" -nt "$trig_build/strapdown_test_trigger.ko" ]; then
  rm -rf "$trig_build" && mkdir -p "$trig_build" && cp "$src/strapdown_test_trigger.c" "$src/Kbuild" "$trig_build/"
  make -s -C "$headers" M="$trig_build" modules >"$trig_build/make.log" 2>&1 ||
    { cat "$trig_build/make.log" >&2; echo "FAIL: the test trigger module did not build against $headers" >&2; exit 1; }
fi
out=$(mktemp -d "${TMPDIR:-/tmp}/strapdown-iio-vm.XXXXXX")
trap 'rm -rf "$out"' EXIT
tools/vcan-vm.sh --out "$out" -- /bin/sh tests/iio_vm/iio_vm_guest.sh "$build" "$mods" "$out" "$build/tests/liballoc_counter.so" \
  "$gpio_build/strapdown_test_gpio.ko" "$trig_build/strapdown_test_trigger.ko"
