#!/usr/bin/env bash
# vcan-vm.sh - run a command where a SocketCAN vcan0 interface is up.
#
# Usage:
#   tools/vcan-vm.sh [--out DIR] -- CMD [ARGS...]
#   tools/vcan-vm.sh --check
#
# If the host kernel has vcan (vcan0 exists or `ip link add dev vcan0 type
# vcan` works), CMD runs natively after vcan0 is brought up.  Otherwise CMD
# runs inside a tiny QEMU guest (Debian 12 kernel + busybox initramfs) that
# sees the host root filesystem READ-ONLY over 9p, chroots into it, cds to
# the current directory and runs CMD with vcan0 (and lo) up.  Inside the
# guest only /tmp (a tmpfs) and the --out DIR are writable; --out DIR is
# mounted at the same absolute path as on the host, so results written there
# show up on the host.  CMD's stdout/stderr are streamed to the host's
# stdout/stderr and the script exits with CMD's exit status.
#
# Environment:
#   STRAPDOWN_VM_CACHE    cache dir (default ${XDG_CACHE_HOME:-$HOME/.cache}/strapdown/vcan-vm)
#   STRAPDOWN_VM_TIMEOUT  timeout of the whole qemu run in s (default 600)
#   STRAPDOWN_VM_ENV      space separated names of extra env vars passed to CMD
#                         (CMD always gets PATH, HOME=/tmp, TERM, LANG, LC_ALL)
#   STRAPDOWN_VM_ACCEL    qemu accelerator: tcg (default, software) or kvm
#   STRAPDOWN_VM_DEBUG=1  show kernel messages in the console log (no "quiet")
#   STRAPDOWN_VM_SMP, STRAPDOWN_VM_MEM, STRAPDOWN_VM_CPU   guest CPUs (default 1),
#                         RAM MiB (512), qemu -cpu model (max)
#   STRAPDOWN_VM_FORCE=1  use the VM even if the host has vcan
#
# Exit status: CMD's status; 125 = vcan-vm itself failed (setup, timeout, or
# the guest never reported a status); 126 = cannot cd/exec inside the guest.
#
# Measured (Debian 12 host, 2 cores shared with a parallel build, TCG
# software emulation, -smp 1, warm cache; wall clock, noisy):
#   vcan-vm.sh -- true                            8.5-10 s
#   candump/cansend round trip on vcan0           9-11.5 s
#   /usr/bin/python3 -c 'import can, canmatrix'   15-20 s  (30 s without cache=loose)
#   first run (download kernel .deb, unpack, build initramfs) adds ~5 s
set -euo pipefail

PROG=vcan-vm
die() { echo "$PROG: error: $*" >&2; exit 125; }
note() { echo "$PROG: $*" >&2; }

usage() {
    cat >&2 <<'EOF'
usage: tools/vcan-vm.sh [--out DIR] -- CMD [ARGS...]
       tools/vcan-vm.sh --check
Runs CMD with a SocketCAN vcan0 interface up: natively if the host kernel
has vcan, otherwise in a QEMU guest that sees the host root read-only
(writable: /tmp and --out DIR, mounted at the same path as on the host).
EOF
    exit 125
}

# ---------------------------------------------------------------- arguments
CHECK=0
OUTDIR=
while [ $# -gt 0 ]; do
    case "$1" in
        --check) CHECK=1; shift ;;
        --out) [ $# -ge 2 ] || usage; OUTDIR=$2; shift 2 ;;
        --out=*) OUTDIR=${1#--out=}; shift ;;
        --) shift; break ;;
        -h|--help) usage ;;
        *) break ;;
    esac
done
if [ "$CHECK" = 0 ] && [ $# -eq 0 ]; then usage; fi

CACHE=${STRAPDOWN_VM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/strapdown/vcan-vm}
TIMEOUT=${STRAPDOWN_VM_TIMEOUT:-600}
SMP=${STRAPDOWN_VM_SMP:-1}   # -smp 2 measured slower under TCG on a 2-core host
MEM=${STRAPDOWN_VM_MEM:-512}
ACCEL=${STRAPDOWN_VM_ACCEL:-tcg}
if [ "${STRAPDOWN_VM_DEBUG:-0}" = 1 ]; then KQUIET=; else KQUIET="quiet loglevel=0"; fi

IP=$(command -v ip || true)
[ -n "$IP" ] || for p in /sbin/ip /usr/sbin/ip /bin/ip; do [ -x "$p" ] && IP=$p && break; done

# ---------------------------------------------------------- native vcan?
# Returns 0 if vcan0 exists or could be created on the host.
# Sets NATIVE_CREATED=1 if this call created it.
NATIVE_CREATED=0
host_has_vcan() {
    [ "${STRAPDOWN_VM_FORCE:-0}" = 1 ] && return 1
    [ -e /sys/class/net/vcan0 ] && return 0
    [ -n "$IP" ] || return 1
    modprobe vcan >/dev/null 2>&1 || true
    if "$IP" link add dev vcan0 type vcan >/dev/null 2>&1; then
        NATIVE_CREATED=1
        return 0
    fi
    return 1
}

if [ "$CHECK" = 1 ]; then
    if host_has_vcan; then
        if [ "$NATIVE_CREATED" = 1 ]; then "$IP" link del dev vcan0 2>/dev/null || true; fi
        echo "native: host kernel has vcan; commands run directly on the host"
    else
        echo "vm: host kernel has no vcan; commands run in a QEMU guest (cache: $CACHE)"
    fi
    exit 0
fi

if [ -n "$OUTDIR" ]; then
    mkdir -p -- "$OUTDIR" || die "cannot create --out dir '$OUTDIR'"
    OUTDIR=$(cd -- "$OUTDIR" && pwd -P)
fi

if host_has_vcan; then
    if ! "$IP" link set up vcan0 2>/dev/null; then
        die "vcan0 exists but cannot be brought up (need root / CAP_NET_ADMIN?)"
    fi
    exec "$@"
fi

# =============================================================== VM path
CWD=$(pwd -P)
# The guest's /tmp is a fresh tmpfs. A working directory under /tmp (a CI clone, say) is brought
# in as a read-only share of its top folder below /tmp, mounted at the same path.
TMPSHARE=
case "$CWD/" in
    /tmp/*) rest=${CWD#/tmp/}; TMPSHARE=/tmp/${rest%%/*} ;;
esac
# ----------------------------------------------------------- host packages
SUDO=
if [ "$(id -u)" != 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then SUDO="sudo -n"; fi
fi
APT_UPDATED=0
apt_update() {
    [ "$APT_UPDATED" = 1 ] && return 0
    note "apt-get update"
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2 \
        || die "apt-get update failed"
    APT_UPDATED=1
}
need_pkgs=()
need() { # need PKG TEST-PATH...
    local pkg=$1; shift
    local f
    for f in "$@"; do [ -e "$f" ] && return 0; done
    need_pkgs+=("$pkg")
}
need qemu-system-x86 /usr/bin/qemu-system-x86_64
need cpio /usr/bin/cpio /bin/cpio
need can-utils /usr/bin/candump
need gzip /usr/bin/gzip /bin/gzip
need iproute2 /sbin/ip /usr/sbin/ip /bin/ip
# busybox-static: the plain "busybox" package also has /bin/busybox but is dynamic.
dpkg-query -W -f='${Status}' busybox-static 2>/dev/null | grep -q 'ok installed' \
    || need_pkgs+=(busybox-static)
if [ ${#need_pkgs[@]} -gt 0 ]; then
    if [ "$(id -u)" != 0 ] && [ -z "$SUDO" ]; then
        die "missing packages: ${need_pkgs[*]} (run as root: apt-get install ${need_pkgs[*]})"
    fi
    apt_update
    note "installing ${need_pkgs[*]}"
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends "${need_pkgs[@]}" >&2 \
        || die "apt-get install ${need_pkgs[*]} failed"
fi
[ -z "$IP" ] && IP=$(command -v ip || echo /sbin/ip)

# -------------------------------------------------------- kernel + initrd
mkdir -p "$CACHE" || die "cannot create cache dir $CACHE"
exec 9>"$CACHE/.lock"
flock 9 || die "cannot lock $CACHE/.lock"

resolve_kpkg() {
    apt-cache depends linux-image-amd64 2>/dev/null \
        | sed -n 's/^ *Depends: *\(linux-image-[0-9][^ ]*\).*/\1/p' | head -n1
}
KPKG=$(resolve_kpkg || true)
if [ -z "$KPKG" ]; then
    # no apt lists (fresh container)?  Use a cached kernel if there is one.
    KPKG=$(cd "$CACHE" && ls -d linux-image-*/ 2>/dev/null | sed 's#/$##' | sort -V | tail -n1 || true)
    if [ -z "$KPKG" ] || [ ! -e "$CACHE/$KPKG/.ok" ]; then
        apt_update
        KPKG=$(resolve_kpkg || true)
    fi
fi
[ -n "$KPKG" ] || die "cannot resolve the kernel package of linux-image-amd64 (apt-cache depends linux-image-amd64)"
KDIR=$CACHE/$KPKG
if [ ! -e "$KDIR/.ok" ]; then
    note "fetching $KPKG into $KDIR"
    tmp=$(mktemp -d "$CACHE/.dl.XXXXXX")
    if ! (cd "$tmp" && apt-get download "$KPKG" >&2 2>/dev/null); then
        apt_update
        (cd "$tmp" && apt-get download "$KPKG" >&2) || { rm -rf "$tmp"; die "apt-get download $KPKG failed"; }
    fi
    dpkg -x "$tmp"/*.deb "$tmp/x" || { rm -rf "$tmp"; die "dpkg -x failed"; }
    rm -rf "$KDIR"
    mkdir -p "$KDIR"
    mv "$tmp"/x/boot/vmlinuz-* "$KDIR/vmlinuz"
    # keep only the module folders we use (the full tree is ~400 MB)
    for d in net/can drivers/net/can drivers/virtio net/9p fs/netfs fs/fscache fs/9p; do
        mkdir -p "$KDIR/modules/kernel/$(dirname "$d")"
        mv "$tmp"/x/lib/modules/*/kernel/"$d" "$KDIR/modules/kernel/$d"
    done
    rm -rf "$tmp"
    touch "$KDIR/.ok"
fi

MODULES="drivers/virtio/virtio_ring drivers/virtio/virtio drivers/virtio/virtio_pci_modern_dev
drivers/virtio/virtio_pci_legacy_dev drivers/virtio/virtio_pci net/9p/9pnet net/9p/9pnet_virtio
fs/netfs/netfs fs/fscache/fscache fs/9p/9p
net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan"

# The guest's /init (busybox sh).  Per-run data comes through the "ctl" share.
# shellcheck disable=SC2016
INIT='#!/bin/busybox sh
/bin/busybox mkdir -p /proc /sys /dev /sbin /usr/bin /usr/sbin
/bin/busybox --install -s
export PATH=/bin:/sbin:/usr/bin:/usr/sbin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
msg() { echo "vcan-vm-guest: $*"; }
fail() { msg "FATAL: $*"; [ -d /ctl/. ] && echo "$*" > /ctl/guest-error; sync; poweroff -f; }
for m in $(cat /modules.list); do
    insmod "/mods/$m.ko" || fail "insmod $m failed"
done
O="trans=virtio,version=9p2000.L,msize=262144"
mkdir -p /ctl /host
mount -t 9p -o "$O" ctl /ctl || fail "mount ctl share"
mount -t 9p -o "$O,ro,cache=loose" hostroot /host || fail "mount hostroot share"
mount --bind /proc /host/proc || fail "bind /proc"
mount --bind /dev /host/dev || fail "bind /dev"
mount -t devpts -o newinstance,ptmxmode=0666 devpts /host/dev/pts 2>/dev/null || true
mount -t tmpfs -o mode=1777 shm /host/dev/shm 2>/dev/null || true
mount --bind /sys /host/sys || fail "bind /sys"
mount -t tmpfs -o mode=1777 tmpfs /host/tmp || fail "tmpfs /tmp"
mkdir -p /host/tmp/.vcan-vm && mount --bind /ctl /host/tmp/.vcan-vm || fail "bind ctl"
if [ -s /ctl/tmpshare ]; then
    T=$(cat /ctl/tmpshare)
    mkdir -p "/host$T" && mount -t 9p -o "$O,ro,cache=loose" tmpshare "/host$T" || fail "mount tmpshare at $T"
fi
if [ -s /ctl/outdir ]; then
    OUT=$(cat /ctl/outdir)
    mkdir -p "/host$OUT" 2>/dev/null
    mount -t 9p -o "$O" out "/host$OUT" || fail "mount out share at $OUT"
fi
if [ -x /host/sbin/ip ]; then IPC="chroot /host /sbin/ip"; else IPC=ip; fi
$IPC link set lo up || fail "lo up"
$IPC link add dev vcan0 type vcan || fail "ip link add vcan0"
$IPC link set up vcan0 || fail "vcan0 up"
echo booted > /ctl/booted
SH=/bin/sh; [ -x /host/bin/bash ] && SH=/bin/bash
chroot /host $SH /tmp/.vcan-vm/run.sh \
    >>/ctl/stdout 2>>/ctl/stderr </dev/null
rc=$?
echo $rc > /ctl/rc.tmp && mv /ctl/rc.tmp /ctl/rc
sync
umount -l /host/tmp/.vcan-vm 2>/dev/null
[ -n "$OUT" ] && umount "/host$OUT" 2>/dev/null
umount /ctl 2>/dev/null
poweroff -f
'

BUSYBOX=/bin/busybox
[ -x "$BUSYBOX" ] || die "$BUSYBOX missing (package busybox-static)"
file_is_static() { ! LC_ALL=C ldd "$1" >/dev/null 2>&1; }
file_is_static "$BUSYBOX" || die "$BUSYBOX is dynamically linked; install busybox-static"

KEY=$( { printf '%s\n%s\n' "$INIT" "$MODULES"; cksum < "$BUSYBOX"; } | sha256sum | cut -c1-16)
INITRD=$KDIR/initrd-$KEY.gz
if [ ! -e "$INITRD" ]; then
    note "building initramfs $INITRD"
    tmp=$(mktemp -d "$CACHE/.ird.XXXXXX")
    mkdir -p "$tmp/root/bin" "$tmp/root/mods"
    cp "$BUSYBOX" "$tmp/root/bin/busybox"
    for m in $MODULES; do
        f=$KDIR/modules/kernel/$m.ko
        [ -e "$f" ] || { rm -rf "$tmp"; die "module $m.ko missing in $KDIR (delete that folder to re-fetch)"; }
        mkdir -p "$tmp/root/mods/$(dirname "$m")"
        cp "$f" "$tmp/root/mods/$m.ko"
    done
    echo $MODULES | tr ' ' '\n' > "$tmp/root/modules.list"
    printf '%s' "$INIT" > "$tmp/root/init"
    chmod +x "$tmp/root/init"
    (cd "$tmp/root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet | gzip -1) > "$tmp/initrd.gz" \
        || { rm -rf "$tmp"; die "cannot build initramfs"; }
    rm -f "$KDIR"/initrd-*.gz   # stale builds of an older /init
    mv "$tmp/initrd.gz" "$INITRD"
    rm -rf "$tmp"
fi
exec 9>&-   # release cache lock

# ---------------------------------------------------------------- run

CTL=$(mktemp -d "${TMPDIR:-/tmp}/vcan-vm.XXXXXX")
QPID=
TPIDS=()
cleanup() {
    [ -n "$QPID" ] && kill "$QPID" 2>/dev/null
    for p in "${TPIDS[@]}"; do kill "$p" 2>/dev/null; done
    rm -rf "$CTL"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
: > "$CTL/stdout"
: > "$CTL/stderr"
[ -n "$OUTDIR" ] && printf '%s' "$OUTDIR" > "$CTL/outdir"
[ -n "$TMPSHARE" ] && printf '%s' "$TMPSHARE" > "$CTL/tmpshare"

# run.sh: executed by the host's /bin/sh inside the chroot.
{
    printf 'cd %q || { echo %q >&2; exit 126; }\n' "$CWD" "$PROG: cannot cd to $CWD in the guest"
    printf 'exec env -i'
    printf ' %q' "PATH=$PATH" "HOME=/tmp" "TERM=${TERM:-dumb}"
    [ -n "${LANG:-}" ] && printf ' %q' "LANG=$LANG"
    [ -n "${LC_ALL:-}" ] && printf ' %q' "LC_ALL=$LC_ALL"
    for v in ${STRAPDOWN_VM_ENV:-}; do
        [[ "$v" =~ ^[A-Za-z_][A-Za-z0-9_]*$ ]] || die "STRAPDOWN_VM_ENV: bad variable name '$v'"
        [ -n "${!v+x}" ] && printf ' %q' "$v=${!v}"
    done
    printf ' %q' "$@"
    echo
} > "$CTL/run.sh"

# Default is TCG: on the development host /dev/kvm exists but a KVM guest
# hangs before the BIOS prints anything (broken nested virt), so KVM is
# opt-in only.
case "$ACCEL" in
    tcg|kvm) ACCEL_ARGS=(-accel "$ACCEL") ;;
    *) die "STRAPDOWN_VM_ACCEL must be tcg or kvm" ;;
esac

QARGS=(
    "${ACCEL_ARGS[@]}" -cpu "${STRAPDOWN_VM_CPU:-max}" -m "$MEM" -smp "$SMP"
    -display none -monitor none -serial "file:$CTL/console.log"
    -nodefaults -no-reboot -nic none
    -kernel "$KDIR/vmlinuz" -initrd "$INITRD"
    -append "console=ttyS0 $KQUIET panic=-1 rdinit=/init"
    -virtfs "local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap"
    -virtfs "local,path=$CTL,mount_tag=ctl,security_model=none"
)
[ -n "$TMPSHARE" ] && QARGS+=(-virtfs "local,path=$TMPSHARE,mount_tag=tmpshare,security_model=none,readonly=on,multidevs=remap")
[ -n "$OUTDIR" ] && QARGS+=(-virtfs "local,path=$OUTDIR,mount_tag=out,security_model=none")

timeout --kill-after=10 "$TIMEOUT" qemu-system-x86_64 "${QARGS[@]}" \
    </dev/null >"$CTL/qemu.log" 2>&1 &
QPID=$!
# stream the guest command's output live
tail -n +1 -q -s 0.2 -f --pid="$QPID" "$CTL/stdout" & TPIDS+=($!)
tail -n +1 -q -s 0.2 -f --pid="$QPID" "$CTL/stderr" >&2 & TPIDS+=($!)
qrc=0
wait "$QPID" || qrc=$?
QPID=
for p in "${TPIDS[@]}"; do wait "$p" 2>/dev/null || true; done
TPIDS=()

if [ -s "$CTL/rc" ]; then
    rc=$(cat "$CTL/rc")
    [[ "$rc" =~ ^[0-9]+$ ]] || die "guest reported a bad exit status '$rc'"
    exit "$rc"
fi
if [ "$qrc" = 124 ] || [ "$qrc" = 137 ]; then
    note "guest timed out after ${TIMEOUT}s (STRAPDOWN_VM_TIMEOUT)"
else
    note "qemu exited with status $qrc"
fi
[ -s "$CTL/guest-error" ] && note "guest error: $(cat "$CTL/guest-error")"
[ -e "$CTL/booted" ] && note "the guest booted, vcan0 was up, but CMD never finished"
die "the guest never reported an exit status; qemu log and console follow:
$(tail -n 20 "$CTL/qemu.log" 2>/dev/null)
$(tail -n 40 "$CTL/console.log" 2>/dev/null)"
