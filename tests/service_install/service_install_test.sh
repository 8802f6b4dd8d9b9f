#!/usr/bin/env bash
# The installable node: `cmake --install` into a scratch root and the .deb unpacked into another;
# in both the unit passes `systemd-analyze verify`, the installed configuration loads, and the
# installed binary finds its geomagnetic model; the .deb is lintian-clean (no error or warning).
# Usage: service_install_test.sh BUILD_DIR
set -euo pipefail
build=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

check_root() {
  local root=$1 what=$2
  for f in usr/bin/strapdown etc/strapdown/strapdown.toml etc/default/strapdown lib/systemd/system/strapdown.service \
           usr/share/strapdown/dbc/strapdown-canaerospace.dbc usr/share/strapdown/dbc/strapdown-canfix.dbc \
           usr/share/strapdown/magnetic/wmm2025.wmm usr/share/man/man1/strapdown.1.gz usr/share/doc/strapdown/copyright; do
    [[ -e $root/$f ]] || fail "$what: $f not installed"
  done
  grep -q '^calibration_file = "/var/lib/strapdown/strapdown-cal.bin"' "$root/etc/strapdown/strapdown.toml" ||
    fail "$what: the installed config does not keep its calibration in the state directory"
  # The service runs SCHED_FIFO with memory locked (what keeps the CAN gaps under a consumer's
  # timeout on a loaded computer, docs/can.md); the unit grants the capabilities for it.
  grep -q '^fifo_priority = 50' "$root/etc/strapdown/strapdown.toml" && grep -q '^lock_memory = true' "$root/etc/strapdown/strapdown.toml" ||
    fail "$what: the installed config does not run the node real time"
  grep -q '^AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK' "$root/lib/systemd/system/strapdown.service" ||
    fail "$what: the unit does not grant the real-time capabilities"
  # systemd-analyze resolves the unit's dependencies (sysinit.target, ...) inside the root: give
  # it the system's own units, as a real root has; MANPATH lets it check Documentation=man:.
  mkdir -p "$root/lib/systemd/system"
  cp -an /lib/systemd/system/. "$root/lib/systemd/system/"
  MANPATH=$root/usr/share/man systemd-analyze verify --root="$root" strapdown.service ||
    fail "$what: systemd-analyze verify"
  # The installed binary with the installed configuration (paths redirected into the scratch
  # folder: the test must not write /var/lib): config, model, calibration, a few frames.
  local out
  out=$("$root/usr/bin/strapdown" run --config "$root/etc/strapdown/strapdown.toml" --duration 0.2 \
        --calibration "$work/cal.bin" --can-log "$work/can.log" 2>&1) || fail "$what: run with the installed config: $out"
  grep -q "frames" <<<"$out" || fail "$what: no summary: $out"
  out=$(env -u GEOGRAPHICLIB_MAGNETIC_PATH "$root/usr/bin/strapdown" declination --lat 45 --lon -75 --year 2026.5 2>&1) ||
    fail "$what: declination with the installed model: $out"
  echo "$what: ok"
}

DESTDIR=$work/install cmake --install "$build" >/dev/null
check_root "$work/install" "cmake --install"

(cd "$build" && cpack -G DEB -B "$work/deb" >/dev/null)
deb=$(ls "$work"/deb/strapdown_*.deb)
dpkg-deb -x "$deb" "$work/debroot"
check_root "$work/debroot" ".deb"
[[ $(dpkg-deb -f "$deb" Depends) == *libsystemd0* ]] || fail ".deb does not depend on libsystemd0"
# cairo is opened with dlopen (libraries/deviation_card), so dpkg-shlibdeps cannot find it: named by hand.
[[ $(dpkg-deb -f "$deb" Depends) == *libcairo2* ]] || fail ".deb does not depend on libcairo2"
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles | grep -qx /etc/strapdown/strapdown.toml || fail "config is not a conffile"
report=$(lintian --tag-display-limit 0 "$deb" 2>&1 | grep -v 'running with root privileges' || true)
if grep -qE '^(E|W):' <<<"$report"; then fail "lintian: $report"; fi
echo "lintian: clean"
