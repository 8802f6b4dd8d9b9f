#!/usr/bin/env bash
# Installs the Debian packages strapdown needs, and only those that are missing.
# Usage: tools/install-deps.sh [build|test|all]   (default: test)
set -euo pipefail

build_packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libgeographiclib-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev libsocketcan-dev zlib1g-dev
  libcairo2-dev libgpiod-dev
)
test_packages=(
  python3 python3-can python3-canmatrix can-utils iproute2
  qemu-system-x86 busybox-static cpio
  gpiod make
  clang libclang-rt-14-dev
  lintian systemd
)

what=${1:-test}
wanted=("${build_packages[@]}")
[[ $what == test || $what == all ]] && wanted+=("${test_packages[@]}")
# The guest kernel's headers (the kernel tools/vcan-vm.sh boots): tests/iio_vm builds its test
# GPIO chip module against them at test time.
if [[ $what == test || $what == all ]]; then
  guest_kernel=$(apt-cache depends linux-image-amd64 2>/dev/null |
                 sed -n 's/^ *Depends: *linux-image-\([0-9][^ ]*\).*/\1/p' | head -n1 || true)
  [[ -n $guest_kernel ]] && wanted+=("linux-headers-$guest_kernel")
fi

missing=()
for p in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ $status == "install ok installed" ]] || missing+=("$p")
done
((${#missing[@]} == 0)) && exit 0

echo "strapdown: installing missing Debian packages: ${missing[*]}"
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "strapdown: need root (or sudo) to install: ${missing[*]}" >&2; exit 2; }
  sudo=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
