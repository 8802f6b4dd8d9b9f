#!/bin/sh
# The real hmc5883l and mpu6050 IIO drivers on i2c-stub, in the vcan guest (tools/vcan-vm.sh
# boots it; ../shared/reference/iio-vm.md has the facts). Runs inside the guest as root:
#   tests/iio_vm/iio_vm_guest.sh BUILD_DIR MODULES_DIR OUT_DIR ALLOC_COUNTER_LIB
# MODULES_DIR: lib/modules/VERSION/kernel of the guest kernel's package (tests/iio_vm/run.sh
# extracts it). Checks: the drivers probe; `strapdown iio list` sees them with the hmc quirk;
# `record` reads the field and gravity the registers hold, in body FRD; `run` gives the heading
# they mean, valid; with the magnetometer unbound for ~2 s mid-run it is flagged, counted,
# reopened and valid again; and nothing of that allocates. Exit 0 when all pass.
set -u
BUILD=$1
MODS=$2
OUT=$3
ALLOC_LIB=$4
BIN=$BUILD/bin/strapdown
BB=/bin/busybox
failures=0
check() {  # check DESCRIPTION COMMAND...
    what=$1
    shift
    if "$@"; then echo "PASS: $what"; else echo "FAIL: $what"; failures=$((failures + 1)); fi
}

for m in drivers/iio/industrialio drivers/iio/buffer/kfifo_buf drivers/iio/buffer/industrialio-triggered-buffer \
         drivers/iio/magnetometer/hmc5843_core drivers/iio/magnetometer/hmc5843_i2c \
         drivers/iio/common/inv_sensors/inv_sensors_timestamp drivers/i2c/i2c-mux \
         drivers/iio/imu/inv_mpu6050/inv-mpu6050 drivers/iio/imu/inv_mpu6050/inv-mpu6050-i2c; do
    $BB insmod "$MODS/$m.ko" 2>/dev/null || { grep -q "^$(basename "$m" | tr - _) " /proc/modules || echo "insmod $m failed"; }
done
$BB insmod "$MODS/drivers/i2c/i2c-stub.ko" chip_addr=0x1e,0x68 || { echo "FAIL: insmod i2c-stub"; exit 1; }
$BB insmod "$MODS/drivers/i2c/i2c-dev.ko" || echo "insmod i2c-dev failed"  # /dev/i2c-N for i2cset
sleep 0.2
BUS=
for a in /sys/bus/i2c/devices/i2c-*; do
    grep -q "SMBus stub" "$a/name" 2>/dev/null && BUS=${a##*/i2c-}
done
[ -n "$BUS" ] || { echo "FAIL: no i2c-stub adapter"; exit 1; }
set_byte() { $BB i2cset -f -y "$BUS" "$1" "$2" "$3" b; }

# HMC5883L: identification "H43", data ready, X = 10, Z = -436 (0.4 G down: Z is up), Y = 545
# (0.5 G forward) at the default 1090 LSB/G. Data registers are X, Z, Y, big-endian.
set_byte 0x1e 0x0a 0x48; set_byte 0x1e 0x0b 0x34; set_byte 0x1e 0x0c 0x33; set_byte 0x1e 0x09 0x01
set_byte 0x1e 0x03 0x00; set_byte 0x1e 0x04 0x0a
set_byte 0x1e 0x05 0xfe; set_byte 0x1e 0x06 0x4c
set_byte 0x1e 0x07 0x02; set_byte 0x1e 0x08 0x21
# MPU-6050: WHO_AM_I.
set_byte 0x68 0x75 0x68
echo hmc5883l 0x1e > "/sys/bus/i2c/devices/i2c-$BUS/new_device"
echo mpu6050 0x68 > "/sys/bus/i2c/devices/i2c-$BUS/new_device"
sleep 1
HMC=
MPU=
for d in /sys/bus/iio/devices/iio:device*; do
    case $(cat "$d/name") in
        hmc5883l) HMC=$d ;;
        mpu6050) MPU=$d ;;
    esac
done
check "hmc5883l probed on i2c-stub" test -n "$HMC"
check "mpu6050 probed on i2c-stub" test -n "$MPU"
[ -n "$HMC" ] && [ -n "$MPU" ] || exit 1
# Gravity: 1 g up on Z at the driver's accel scale (whatever range it chose at probe).
ACC_SCALE=$(cat "$MPU/in_accel_scale")
Z=$(echo "$ACC_SCALE" | $BB awk '{ printf "%d", 9.80665 / $1 + 0.5 }')
set_byte 0x68 0x3f $(( (Z >> 8) & 0xff )); set_byte 0x68 0x40 $(( Z & 0xff ))
echo "mpu6050 in_accel_scale $ACC_SCALE: Z raw $Z; hmc5883l in_magn_scale $(cat "$HMC/in_magn_scale")"

"$BIN" iio list > "$OUT/iio-list.txt" 2>&1
cat "$OUT/iio-list.txt"
check "iio list: hmc5883l usable as MAG, with the x100 quirk" grep -q "used x 100" "$OUT/iio-list.txt"
check "iio list: mpu6050 usable as ACC, GYRO" grep -q "usable as: ACC, GYRO" "$OUT/iio-list.txt"

"$BIN" record --sensors iio:hmc5883l,mpu6050,mpu6050 --duration 1 --output "$OUT/sensors.csv" > "$OUT/record.txt" 2>&1
rc=$?
cat "$OUT/record.txt"
check "record exits 0" test "$rc" = 0
# Row 20: mag_x_G (0.5 G forward), mag_z_G (0.4 G down), acc_z_g (-1 g), within 1 %.
$BB awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i }
     NR == 21 { mx = $col["mag_x_G"]; mz = $col["mag_z_G"]; az = $col["acc_z_g"]
                printf "row 20: mag_x_G %s mag_z_G %s acc_z_g %s\n", mx, mz, az
                ok = (mx > 0.495 && mx < 0.505 && mz > 0.396 && mz < 0.404 && az < -0.99 && az > -1.01) }
     END { exit ok ? 0 : 1 }' "$OUT/sensors.csv"
check "record: the registers' field and gravity in body FRD (hmc quirk applied)" test $? = 0
"$BIN" replay --input "$OUT/sensors.csv" --output "$OUT/solution.csv" > "$OUT/replay.txt" 2>&1
check "replay accepts the recording" test $? = 0

# A stub holds its bytes for ever: a feeder wiggles one LSB of each sensor, as noise would. Each
# i2cset is a fork (~45 ms in the emulated guest, more on a busy host), so the stuck checks get a
# window of 10 s instead of 0.5 s: this test is about the drivers, not about stuck channels.
printf '[mag]\nstuck_count = 1000\n[acc]\nstuck_count = 1000\n[gyro]\nstuck_count = 1000\n' > /tmp/iio-vm.toml
feeder() {
    while :; do
        for v in 1 0; do
            set_byte 0x1e 0x04 $((10 + v)) 2>/dev/null; set_byte 0x68 0x3c $v 2>/dev/null; set_byte 0x68 0x44 $v 2>/dev/null
            sleep 0.05
        done
    done
}
feeder &
FEEDER=$!
DRIVER=$(readlink -f "/sys/bus/i2c/devices/$BUS-001e/driver")
ALLOC="env LD_PRELOAD=$ALLOC_LIB"

# A: compass only (valid after the gates' windows and hold, ~3 s), the magnetometer unbound at
# ~5 s and bound again at ~7 s: flagged while lost, counted, reopened, valid again.
STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-a $ALLOC "$BIN" run --config /tmp/iio-vm.toml --sensors iio:hmc5883l,mpu6050 --duration 14 \
    --can-log /tmp/can-a.log > "$OUT/run-a.txt" 2>&1 &
NODE=$!
sleep 5
echo "$BUS-001e" > "$DRIVER/unbind"
sleep 2
echo "$BUS-001e" > "$DRIVER/bind"
wait $NODE
rc=$?
cat "$OUT/run-a.txt"
check "run exits 0" test "$rc" = 0
check "run: the unbound magnetometer is counted lost once" grep -q "devices lost 1," "$OUT/run-a.txt"
check "run: and reopened after the bind" grep -q "reopened 1" "$OUT/run-a.txt"
check "run: flagged while lost (mag_not_finite, heading invalid)" grep -q "hdg .*? .*mag_not_finite" "$OUT/run-a.txt"
# The expected heading: field (0.5, 0.0092, 0.4) G in FRD -> atan2(-0.0092, 0.5) = 358.95 deg.
# Live lines (1 Hz) in order: valid before the loss, invalid while lost, valid again after it.
# (By order, not by time: on a busy host the emulated guest runs late.)
$BB awk '/^t=/ { h = $5 + 0
        valid = ($0 ~ /hdg +[0-9.]+  magnetic/ && h > 357.95 && h < 359.95)
        lost = ($0 ~ /mag_not_finite/)
        if (lost) { seen_lost = 1; valid_after = 0 }
        else if (valid && !seen_lost) valid_before = 1
        else if (valid && seen_lost) valid_after = 1 }
        END { printf "heading valid (within 1 deg of 358.95) before the loss: %d, lost: %d, valid after: %d\n",
                     valid_before, seen_lost, valid_after
              exit (valid_before && seen_lost && valid_after) ? 0 : 1 }' "$OUT/run-a.txt"
check "run: heading valid within 1 deg before the unbind, invalid while unbound, valid again after" test $? = 0

# C: the allocation twin of A, shorter and without events: the same count means neither the
# steady state nor the loss and reopen allocated.
STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-c $ALLOC "$BIN" run --config /tmp/iio-vm.toml --sensors iio:hmc5883l,mpu6050 --duration 4 \
    --can-log /tmp/can-c.log > "$OUT/run-c.txt" 2>&1
kill $FEEDER 2>/dev/null
A=$(cat /tmp/alloc-a 2>/dev/null || echo -1)
C=$(cat /tmp/alloc-c 2>/dev/null || echo -2)
echo "allocations: A (14 s, unbind and bind) $A, C (4 s) $C"
check "the allocation counter counts (start-up allocates)" test "$A" -gt 0
check "no allocation in the loop, the loss and the reopen included (A = C)" test "$A" = "$C"

echo "$failures failure(s)"
[ "$failures" = 0 ]
