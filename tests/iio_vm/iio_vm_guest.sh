#!/bin/sh
# The real hmc5883l and mpu6050 IIO drivers on i2c-stub, in the vcan guest (tools/vcan-vm.sh
# boots it; ../shared/reference/iio-vm.md has the facts). Runs inside the guest as root:
#   tests/iio_vm/iio_vm_guest.sh BUILD_DIR MODULES_DIR OUT_DIR ALLOC_COUNTER_LIB GPIO_CHIP_MODULE TRIGGER_MODULE
# MODULES_DIR: lib/modules/VERSION/kernel of the guest kernel's package (tests/iio_vm/run.sh
# extracts it). Checks: the drivers probe; `strapdown iio list` sees them with the hmc quirk;
# `record` reads the field and gravity the registers hold, in body FRD; `run` gives the heading
# they mean, valid; with the magnetometer unbound for ~2 s mid-run it is flagged, counted,
# reopened and valid again; and nothing of that allocates. Then the triggered buffer: the
# magnetometer read from /dev/iio:deviceN, its scans driven by our test trigger (TRIGGER_MODULE,
# built by run.sh), the heading it gives, an unbind mid-run, and sensor_acquisition's time a frame
# against sysfs polling in the same boot. Then the note's circuit (bridge:): the
# real ti-ads1015 driver on the stub and the strap on a test GPIO chip (GPIO_CHIP_MODULE, built by
# run.sh): strap pulses counted by the chip at the configured set/reset rate, the ADC's volts
# through the real driver as the set/reset offset, `record` on the circuit (pulses on the chip,
# the file replays), a busy or missing line refused (exit 2), and no allocation in the loop.
# Exit 0 when all pass.
set -u
BUILD=$1
MODS=$2
OUT=$3
ALLOC_LIB=$4
GPIO_KO=$5
TRIG_KO=$6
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
         drivers/iio/imu/inv_mpu6050/inv-mpu6050 drivers/iio/imu/inv_mpu6050/inv-mpu6050-i2c drivers/iio/adc/ti-ads1015; do
    $BB insmod "$MODS/$m.ko" 2>/dev/null || { grep -q "^$(basename "$m" | tr - _) " /proc/modules || echo "insmod $m failed"; }
done
$BB insmod "$MODS/drivers/i2c/i2c-stub.ko" chip_addr=0x1e,0x48,0x68 || { echo "FAIL: insmod i2c-stub"; exit 1; }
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

# T: a trajectory. Four attitudes played into the chips' registers one after another, each held
# 7 s, the last 15 s (an Earth field of 0.5 G north and 0.4 G down, 1 g of gravity), the node on the real
# drivers publishing its CANaerospace frames; the frames decoded (tests/iio_vm/
# attitude_schedule_check.py) against the attitudes: each seen in order with the heading within
# 1 deg, and at rest no good frame off (heading 1 deg, pitch and roll 0.5 deg). While the registers
# change (a byte at a time: the chips hold a mix of two attitudes, a jump of a few degrees) the
# node sees a fast rotation; what it publishes then is counted, not judged (the compass chain's
# known limit: the first samples of a rotation pass before its rate gates close).
attitude_bytes() {  # HEADING PITCH ROLL (deg): the 12 register bytes, HMC X Z Y then MPU X Y Z
    # The host's awk (the guest shares its root): busybox's has no sin() or cos().
    awk -v psi="$1" -v th="$2" -v ph="$3" -v sc="$ACC_SCALE" 'BEGIN {
        d = atan2(0, -1) / 180; cp = cos(psi * d); sp = sin(psi * d); ct = cos(th * d); st = sin(th * d)
        cf = cos(ph * d); sf = sin(ph * d)
        # body from NED, 3-2-1: C = R1(roll) R2(pitch) R3(heading), applied to the field and to -g
        split("0.5 0 0.4", m, " "); split("0 0 -1", g, " ")
        for (k = 0; k < 2; k++) {
            vx = k ? g[1] : m[1]; vy = k ? g[2] : m[2]; vz = k ? g[3] : m[3]
            x1 = cp * vx + sp * vy; y1 = -sp * vx + cp * vy; z1 = vz
            x2 = ct * x1 - st * z1; y2 = y1; z2 = st * x1 + ct * z1
            bx[k] = x2; by[k] = cf * y2 + sf * z2; bz[k] = -sf * y2 + cf * z2
        }
        # IIO frame (X right, Y forward, Z up) = (body y, body x, -body z); 1090 LSB/G, g / scale
        hx = int(by[0] * 1090 + (by[0] < 0 ? -0.5 : 0.5)); hy = int(bx[0] * 1090 + (bx[0] < 0 ? -0.5 : 0.5))
        hz = int(-bz[0] * 1090 + (bz[0] > 0 ? -0.5 : 0.5))
        f = 9.80665 / sc
        ax = int(by[1] * f + (by[1] < 0 ? -0.5 : 0.5)); ay = int(bx[1] * f + (bx[1] < 0 ? -0.5 : 0.5))
        az = int(-bz[1] * f + (bz[1] > 0 ? -0.5 : 0.5))
        n = split(hx " " hz " " hy " " ax " " ay " " az, v, " ")
        for (i = 1; i <= n; i++) { w = v[i] < 0 ? v[i] + 65536 : v[i]; printf "%d %d ", int(w / 256), w % 256 }
    }'
}
write_bytes() {  # the 12 bytes of attitude_bytes
    set_byte 0x1e 0x03 "$1"; set_byte 0x1e 0x04 "$2"; set_byte 0x1e 0x05 "$3"; set_byte 0x1e 0x06 "$4"
    set_byte 0x1e 0x07 "$5"; set_byte 0x1e 0x08 "$6"
    set_byte 0x68 0x3b "$7"; set_byte 0x68 0x3c "$8"; set_byte 0x68 0x3d "$9"; set_byte 0x68 0x3e "${10}"
    set_byte 0x68 0x3f "${11}"; set_byte 0x68 0x40 "${12}"
}
set_attitude() { write_bytes $(attitude_bytes "$@"); }
SCHEDULE="30,0,0 120,5,-10 250,-8,12 330,3,20"
# Each move: the wall-clock times (the candump log's) when the writes start and end.
move() { b=$(attitude_bytes "$@"); m0=$(date +%s.%N); write_bytes $b; MOVES="$MOVES $m0,$(date +%s.%N)"; }
MOVES=
set_attitude 30 0 0
"$BIN" run --config /tmp/iio-vm.toml --sensors iio:hmc5883l,mpu6050 --duration 40 --can-log "$OUT/can-t.log" \
    > "$OUT/run-t.txt" 2>&1 &
NODE=$!
sleep 7; move 120 5 -10
sleep 7; move 250 -8 12
sleep 7; move 330 3 20
wait $NODE
rc=$?
tail -n 4 "$OUT/run-t.txt"
check "trajectory: run exits 0" test "$rc" = 0
python3 tests/iio_vm/attitude_schedule_check.py "$OUT/can-t.log" --moves "${MOVES# }" $SCHEDULE
check "trajectory: each attitude on the bus in order, at rest heading within 1 deg and pitch and roll within 0.5 deg" test $? = 0
# Back to the registers of the first phases (the checks below expect them).
set_byte 0x1e 0x03 0x00; set_byte 0x1e 0x04 0x0a; set_byte 0x1e 0x05 0xfe; set_byte 0x1e 0x06 0x4c
set_byte 0x1e 0x07 0x02; set_byte 0x1e 0x08 0x21
set_byte 0x68 0x3b 0; set_byte 0x68 0x3c 0; set_byte 0x68 0x3d 0; set_byte 0x68 0x3e 0
set_byte 0x68 0x3f $(( (Z >> 8) & 0xff )); set_byte 0x68 0x40 $(( Z & 0xff ))

# ---- The triggered buffer: /dev/iio:deviceN instead of sysfs polling ---------------------------
# The guest kernel has no software trigger and i2c-stub no interrupt line, so the scans are driven
# by our test trigger (an hrtimer at 200 Hz, twice the frame rate: each frame finds a scan).
$BB insmod "$TRIG_KO" rate_Hz=200 || echo "insmod $TRIG_KO failed"
sleep 0.2
TRIG=
for t in /sys/bus/iio/devices/trigger*; do [ "$(cat "$t/name" 2>/dev/null)" = strapdown-test-trig ] && TRIG=$t; done
check "the test trigger is registered (strapdown-test-trig)" test -n "$TRIG"
for d in /sys/bus/iio/devices/iio:device*; do
    case $(cat "$d/name") in
        hmc5883l) HMC=$d ;;
        mpu6050) MPU=$d ;;
    esac
done
echo "hmc5883l ($HMC): buffer: $(ls "$HMC/buffer" 2>&1 | tr '\n' ' '); scan_elements: $(ls "$HMC/scan_elements" 2>&1 | tr '\n' ' ')"
echo "mpu6050 ($MPU): buffer: $(ls "$MPU/buffer" 2>&1 | tr '\n' ' ')"
# What the MPU-6050's driver says to a foreign trigger (it reads its own FIFO, which needs its IRQ).
echo "mpu6050: setting current_trigger to strapdown-test-trig: $( (echo strapdown-test-trig > "$MPU/trigger/current_trigger") 2>&1 || true)" \
     "(now '$(cat "$MPU/trigger/current_trigger" 2>&1)')"
echo > "$MPU/trigger/current_trigger" 2>/dev/null
FIRED=/sys/module/strapdown_test_trigger/parameters/fired
printf '[mag]\nstuck_count = 1000\n[acc]\nstuck_count = 1000\n[gyro]\nstuck_count = 1000\n[iio]\nmag_buffer_trigger = "strapdown-test-trig"\n' \
    > /tmp/iio-buffer.toml
feeder &
FEEDER=$!
# S and M: the same 10 s run on sysfs polling and on the buffer, one after the other in this boot,
# the feeder running in both. sensor_acquisition's time includes the port's reads.
"$BIN" run --config /tmp/iio-vm.toml --sensors iio:hmc5883l,mpu6050 --duration 10 --can-log /tmp/can-s.log \
    > "$OUT/run-sysfs.txt" 2>&1
rc_s=$?
F0=$(cat "$FIRED")
"$BIN" run --config /tmp/iio-buffer.toml --sensors iio:hmc5883l,mpu6050 --duration 10 --can-log /tmp/can-m.log \
    > "$OUT/run-buffer.txt" 2>&1
rc_m=$?
F1=$(cat "$FIRED")
cat "$OUT/run-buffer.txt"
check "buffer: sysfs and buffer runs exit 0" test "$rc_s" = 0 -a "$rc_m" = 0
# The driver's scan: its registers' order X, Z, Y (big-endian s16), the timestamp at 8.
check "buffer: the node reads the magnetometer's scans (16 bytes: X, Z, Y as be:s16, the timestamp at 8)" \
    grep -q "triggered buffer: in_magn_x be:s16/16>>0 @0, in_magn_y be:s16/16>>0 @4, in_magn_z be:s16/16>>0 @2, in_timestamp le:s64/64>>0 @8; 16 bytes" \
    "$OUT/run-buffer.txt"
check "buffer: the node disabled the buffer at exit" test "$(cat "$HMC/buffer/enable")" = 0
$BB awk '/^t=/ { h = $5 + 0; n++
        if ($0 ~ /hdg +[0-9.]+  magnetic/ && h > 357.95 && h < 359.95) valid++ }
        END { printf "buffer run: %d live lines, %d with the heading valid within 1 deg of 358.95\n", n, valid
              exit (valid >= 4) ? 0 : 1 }' "$OUT/run-buffer.txt"
check "buffer: heading valid within 1 deg, as on sysfs" test $? = 0
# Frames without a scan young enough (NaN) and frames that reused the newest (iio.buffer_max_age_s).
$BB awk -v fired=$((F1 - F0)) '/^strapdown run: [0-9]+ frames/ { frames = $3 }
        /frames without a scan/ { line = $0; sub(/.*frames without a scan /, "", line); split(line, a, /[ ,]+/); n = a[1]
                                  sub(/.*scans reused /, "", line); reused = line + 0 }
        END { printf "buffer run: %d frames, %d without a scan young enough, %d reused the newest, trigger fired %d times\n",
                     frames, n, reused, fired
              exit (frames > 500 && n < frames / 100) ? 0 : 1 }' "$OUT/run-buffer.txt"
check "buffer: fewer than 1 % of the frames without data" test $? = 0
# The measurement: sensor_acquisition's mean and max a frame, MAG+ACC, sysfs against buffer.
for f in sysfs buffer; do
    $BB awk -v what=$f '/^strapdown run: [0-9]+ frames/ { frames = $3 }
        /^  sensor_acquisition / { for (i = 1; i <= NF; i++) { if ($i == "max") max = $(i + 1); if ($i == "mean") mean = $(i + 1) } }
        END { printf "MEASURED %s: sensor_acquisition mean %s us, max %s us over %d frames (MAG hmc5883l + ACC mpu6050)\n",
                     what, mean, max, frames }' "$OUT/run-$f.txt"
    grep "IIO read time" "$OUT/run-$f.txt" | sed "s/^ */MEASURED $f: /"
done | tee "$OUT/buffer-measurement.txt"
# F: the buffered magnetometer unbound mid-run: the read fails (ENODEV), lost, counted, and set up
# again when it is bound.
STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-f $ALLOC "$BIN" run --config /tmp/iio-buffer.toml --sensors iio:hmc5883l,mpu6050 \
    --duration 14 --can-log /tmp/can-f.log > "$OUT/run-buffer-f.txt" 2>&1 &
NODE=$!
sleep 5
echo "$BUS-001e" > "$DRIVER/unbind"
sleep 2
echo "$BUS-001e" > "$DRIVER/bind"
wait $NODE
rc=$?
cat "$OUT/run-buffer-f.txt"
check "buffer, unbind: run exits 0" test "$rc" = 0
check "buffer, unbind: counted lost once and set up again after the bind" \
    sh -c "grep -q 'devices lost 1,' '$OUT/run-buffer-f.txt' && grep -q 'reopened 1 ' '$OUT/run-buffer-f.txt'"
$BB awk '/^t=/ { h = $5 + 0
        valid = ($0 ~ /hdg +[0-9.]+  magnetic/ && h > 357.95 && h < 359.95)
        lost = ($0 ~ /mag_not_finite/)
        if (lost) { seen_lost = 1; valid_after = 0 }
        else if (valid && !seen_lost) valid_before = 1
        else if (valid && seen_lost) valid_after = 1 }
        END { printf "buffer: heading valid before the loss: %d, lost: %d, valid after: %d\n", valid_before, seen_lost, valid_after
              exit (valid_before && seen_lost && valid_after) ? 0 : 1 }' "$OUT/run-buffer-f.txt"
check "buffer, unbind: heading valid before, invalid while unbound, valid again after" test $? = 0
# Its allocation twin, shorter and without the unbind: the same count means the drains, the loss
# and the set-up again allocated nothing.
STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-g $ALLOC "$BIN" run --config /tmp/iio-buffer.toml --sensors iio:hmc5883l,mpu6050 \
    --duration 4 --can-log /tmp/can-g.log > "$OUT/run-buffer-g.txt" 2>&1
kill $FEEDER 2>/dev/null
AF=$(cat /tmp/alloc-f 2>/dev/null || echo -1)
AG=$(cat /tmp/alloc-g 2>/dev/null || echo -2)
echo "buffer allocations: F (14 s, unbind and bind) $AF, G (4 s) $AG"
check "buffer: no allocation in the loop, the loss and the set-up again included (F = G)" test "$AF" = "$AG"

# ---- The note's circuit: bridge:ADC,STRAP;iio:ACC --------------------------------------------
# The ADC: ti-ads1015 at 0x48 (no ID register to preload). One conversion register serves every
# channel, so all three bridges read the same: raw 1100 (12 bits left-justified, big-endian on
# the wire: the word 0xc044 as i2cset stores it) = 1.100 V at the default 2.048 V range, 76 mV
# above the configured 1.024 V zero-field voltage. A stub cannot flip with the strap, so
# Vset = Vreset: the field is 0 (heading invalid, mag_out_of_range) and the set/reset offset is
# the whole 76 mV, 118.75 mG at 0.64 V/G on each axis -- the real driver's volts, through the
# real sequencer.
$BB i2cset -f -y "$BUS" 0x48 0x00 0xc044 w
echo ads1015 0x48 > "/sys/bus/i2c/devices/i2c-$BUS/new_device"
sleep 0.5
ADS=
for d in /sys/bus/iio/devices/iio:device*; do [ "$(cat "$d/name")" = ads1015 ] && ADS=$d; done
check "ads1015 (ti-ads1015) probed on i2c-stub" test -n "$ADS"
if [ -n "$ADS" ]; then
    echo "ads1015: in_voltage0_raw $(cat "$ADS/in_voltage0_raw"), in_voltage0_scale $(cat "$ADS/in_voltage0_scale") mV," \
         "in_voltage0-voltage1_raw $(cat "$ADS/in_voltage0-voltage1_raw")"
    check "ads1015: the stub's conversion register reads raw 1100" test "$(cat "$ADS/in_voltage2_raw")" = 1100
fi
# The strap's chip: the test GPIO module (8 lines, toggles counted).
$BB insmod "$GPIO_KO" || echo "insmod $GPIO_KO failed"
sleep 0.2
# libgpiod's own view of it (gpiodetect, Debian gpiod): "gpiochip0 [strapdown-test-gpio] (8 lines)".
gpiodetect > "$OUT/gpiodetect.txt" 2>&1
cat "$OUT/gpiodetect.txt"
CHIP=$($BB awk '/\[strapdown-test-gpio\] \(8 lines\)/ { print $1 }' "$OUT/gpiodetect.txt")
check "the test GPIO chip is a character device (/dev/$CHIP)" test -n "$CHIP" -a -c "/dev/$CHIP"
TOGGLES=/sys/module/strapdown_test_gpio/parameters/toggles
toggles() { tr ',' ' ' < "$TOGGLES" | $BB awk -v n="$1" '{ print $(n + 1) }'; }
if [ -n "$CHIP" ] && [ -n "$ADS" ]; then
    # 50 Hz frames, a set/reset cycle every 5th: 10 cycles/s, 20 strap edges/s on one line.
    printf '[frame]\nrate_Hz = 50.0\n[set_reset]\ncycle_every_frames = 5\n[mag]\nstuck_count = 1000\n[acc]\nstuck_count = 1000\n' \
        > /tmp/bridge.toml
    SENSORS="bridge:ads1015,$CHIP:3;iio:mpu6050"
    feeder &
    FEEDER=$!
    # B: one strap line (3), edges are the pulses: SET = 1, RESET = 0.
    STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-b $ALLOC "$BIN" run --config /tmp/bridge.toml --sensors "$SENSORS" \
        --duration 8 --can-log /tmp/can-b.log > "$OUT/run-bridge-b.txt" 2>&1
    rc=$?
    cat "$OUT/run-bridge-b.txt"
    check "bridge run exits 0" test "$rc" = 0
    T3=$(toggles 3)
    echo "test chip: line 3 toggled $T3 times; lines: $(cat "$TOGGLES")"
    # The node's own counts against the chip's: every pulse it reports reached the line.
    $BB awk -v t="$T3" '/^strapdown run: [0-9]+ frames/ { frames = $3 }
        /^  strap: SET pulses/ { gsub("[,;]", ""); set = $4; reset = $7; errors = $10; cycles = $13; strap_faults = $16; adc_faults = $19 }
        /set\/reset offset/ { for (i = 1; i <= NF; i++) if ($i == "offset") { ox = $(i + 1); oy = $(i + 2); oz = $(i + 3) } }
        END {
          expected = frames / 5
          printf "frames %d, set/reset cycles %d (expected %.1f), SET %d RESET %d pulses, chip toggles %d, write errors %d, " \
                 "strap faults %d, ADC faults %d, offset %s %s %s mG (expected 118.75)\n",
                 frames, cycles, expected, set, reset, t, errors, strap_faults, adc_faults, ox, oy, oz
          ok = frames > 50 && set + reset == t && reset == cycles && set >= cycles && set <= cycles + 1 &&
               cycles >= expected - 1 && cycles <= expected + 1 && errors == 0 && strap_faults == 0 && adc_faults == 0
          okoff = ox > 116 && ox < 121.5 && oy > 116 && oy < 121.5 && oz > 116 && oz < 121.5
          exit ok ? (okoff ? 0 : 2) : 1 }' "$OUT/run-bridge-b.txt"
    r=$?
    check "bridge: strap pulses counted by the chip at the configured rate (a cycle every 5 frames, 2 edges each)" \
        test "$r" != 1
    check "bridge: the ads1015's volts through the real driver as the set/reset offset (118.75 mG each axis)" test "$r" = 0
    # C: its allocation twin, shorter: the same count means the loop (pulses, conversions) allocated nothing.
    STRAPDOWN_ALLOC_COUNT_FILE=/tmp/alloc-bc $ALLOC "$BIN" run --config /tmp/bridge.toml --sensors "$SENSORS" \
        --duration 3 --can-log /tmp/can-bc.log > "$OUT/run-bridge-c.txt" 2>&1
    B=$(cat /tmp/alloc-b 2>/dev/null || echo -1)
    BC=$(cat /tmp/alloc-bc 2>/dev/null || echo -2)
    echo "bridge allocations: B (8 s) $B, C (3 s) $BC"
    check "bridge: no allocation in the loop (B = C)" test "$B" = "$BC"
    # E: `record` on the circuit, through the node's sequencer: the real line pulsed as in run
    # (every pulse it reports reached the chip), 2 s at 50 Hz = 100 rows, and the file replays.
    R3=$(toggles 3)
    "$BIN" record --config /tmp/bridge.toml --sensors "$SENSORS" --duration 2 --output /tmp/bridge.csv \
        > "$OUT/record-bridge.txt" 2>&1
    rc=$?
    cat "$OUT/record-bridge.txt"
    RT=$(( $(toggles 3) - R3 ))
    RSET=$(sed -n 's/.*SET pulses \([0-9]*\), RESET pulses \([0-9]*\).*/\1/p' "$OUT/record-bridge.txt")
    RRESET=$(sed -n 's/.*SET pulses \([0-9]*\), RESET pulses \([0-9]*\).*/\2/p' "$OUT/record-bridge.txt")
    ROWS=$($BB wc -l < /tmp/bridge.csv)
    # The earlier runs left the line at SET; requesting it at the RESET level (so that the first
    # SET is an edge) is one more edge than the pulses.
    RP=$(( ${RSET:-0} + ${RRESET:-0} ))
    echo "bridge record: $ROWS lines, SET $RSET RESET $RRESET pulses, line 3 toggled $RT times"
    check "bridge record: exits 0, 100 rows, the chip saw every reported pulse, a cycle every 5 frames" \
        test "$rc" = 0 -a "$ROWS" = 101 -a \( "$RT" = "$RP" -o "$RT" = "$(( RP + 1 ))" \) -a "${RRESET:-0}" -ge 19
    "$BIN" replay --config /tmp/bridge.toml --input /tmp/bridge.csv --output /tmp/bridge-solution.csv \
        > "$OUT/replay-bridge.txt" 2>&1
    check "bridge record: the file replays" test $? = 0
    # Two lines: SET on 4, RESET on 5, each pulsed high and back (active 1).
    printf '[bridge]\nstrap_set_line = 4\nstrap_reset_line = 5\nstrap_set_level = 1\nstrap_reset_level = 1\n' >> /tmp/bridge.toml
    B4=$(toggles 4); B5=$(toggles 5)
    "$BIN" run --config /tmp/bridge.toml --sensors "bridge:ads1015,$CHIP:4/5;iio:mpu6050" --duration 3 \
        --can-log /tmp/can-bd.log > "$OUT/run-bridge-d.txt" 2>&1
    rc=$?
    grep "strap" "$OUT/run-bridge-d.txt"
    D4=$(( $(toggles 4) - B4 )); D5=$(( $(toggles 5) - B5 ))
    DSET=$(sed -n 's/^  strap: SET pulses \([0-9]*\), RESET pulses \([0-9]*\),.*/\1/p' "$OUT/run-bridge-d.txt")
    DRESET=$(sed -n 's/^  strap: SET pulses \([0-9]*\), RESET pulses \([0-9]*\),.*/\2/p' "$OUT/run-bridge-d.txt")
    echo "two lines: SET line toggled $D4 ($DSET pulses), RESET line $D5 ($DRESET pulses)"
    check "bridge, two lines: each pulse is two edges on its own line" \
        test "$rc" = 0 -a -n "$DSET" -a "$D4" = "$(( 2 * ${DSET:-0} ))" -a "$D5" = "$(( 2 * ${DRESET:-0} ))" -a "${DRESET:-0}" -gt 10
    kill $FEEDER 2>/dev/null
    # Faults: a line that does not exist, and one another process holds (gpioset keeps it).
    sed -i '/^\[bridge\]/,$d' /tmp/bridge.toml
    "$BIN" run --config /tmp/bridge.toml --sensors "bridge:ads1015,$CHIP:9;iio:mpu6050" --duration 1 > "$OUT/run-bridge-e.txt" 2>&1
    rc=$?
    cat "$OUT/run-bridge-e.txt"
    check "bridge: a line the chip does not have is exit 2 naming chip and line" \
        sh -c "test $rc = 2 && grep -q 'GPIO chip $CHIP .*no SET/RESET line 9' '$OUT/run-bridge-e.txt'"
    # Not permitted: /dev/gpiochipN is root's (0600) without the udev rule of docs/hardware.md.
    echo "/dev/$CHIP: $(ls -l "/dev/$CHIP")"
    (cd /tmp && setpriv --reuid=65534 --regid=65534 --clear-groups "$BIN" run --config /tmp/bridge.toml \
        --sensors "bridge:ads1015,$CHIP:3;iio:mpu6050" --duration 1 --can-log /tmp/can-bg.log) > "$OUT/run-bridge-g.txt" 2>&1
    rc=$?
    cat "$OUT/run-bridge-g.txt"
    check "bridge: a chip the user may not open is exit 2 naming it and the udev rule" \
        sh -c "test $rc = 2 && grep -q \"permission denied opening GPIO chip '$CHIP'.*udev rule\" '$OUT/run-bridge-g.txt'"
    if command -v gpioset >/dev/null; then
        gpioset --mode=signal "$CHIP" 6=1 &
        HOLDER=$!
        sleep 0.5
        "$BIN" run --config /tmp/bridge.toml --sensors "bridge:ads1015,$CHIP:6;iio:mpu6050" --duration 1 > "$OUT/run-bridge-f.txt" 2>&1
        rc=$?
        kill $HOLDER 2>/dev/null
        cat "$OUT/run-bridge-f.txt"
        check "bridge: a busy line is exit 2 naming chip, line and its holder" \
            sh -c "test $rc = 2 && grep -q 'line 6 of GPIO chip $CHIP.*busy: already requested by .gpioset.' '$OUT/run-bridge-f.txt'"
    else
        check "gpioset (Debian gpiod) is installed for the busy-line check" false
    fi
fi

echo "$failures failure(s)"
[ "$failures" = 0 ]
