#!/usr/bin/env python3
"""Flights from the independent generator (independent_flight.py) through `strapdown replay`.

usage: check.py STRAPDOWN_BINARY WORK_DIR

What it claims, per flight (MEMS sensors: 7 mG field noise, 3 mg accelerometer noise, a 0.01
deg/s/rtHz gyro with up to 0.5 deg/s of bias; 100 Hz with 5 % time-stamp jitter unless named):
  * calm flight with a gyro: the issue-10 targets -- bank/pitch within 1 deg, heading within 2 deg
    on every valid sample, valid on >= 95 % of the samples;
  * light turbulence after a calm start (the aircraft aligned on the ground or in calm air): valid
    on >= 95 %, attitude within 1.5 deg and heading within 3 deg;
  * coordinated turbulence from the start, or moderate turbulence: never valid and wrong
    (attitude beyond 2 deg or heading beyond 3 deg on a valid sample);
  * a hand-held IMU (rest, motion about every axis, rest; put down level or at a tilt): the cases
    with a gyro within 1 deg
    of attitude and 2 deg of heading on valid samples (other seeds and faster motion are not:
    components/ahrs/README.md has the known limits); the case without a gyro within the bound of
    its motion detection (5 deg / 6 deg);
  * compass-only: heading within 1.5 deg in calm level flight (valid >= 95 %); in a standard-rate
    turn no banked sample (|roll| > 5 deg) valid; never valid and wrong in turbulence.
The generator itself is checked first: its gyro, integrated, must reproduce its own truth, and its
accelerometer must read its truth's tilt in steady flight (else the flights would test nothing).
"""
import concurrent.futures
import csv
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
GEN = os.path.join(HERE, "independent_flight.py")

# name, generator arguments, checks: (min attitude valid share, max attitude error on valid,
# min heading valid share, max heading error on valid, max share of banked samples valid or None)
CALM = (0.95, 1.0, 0.95, 2.0, None)
ROUGH_AFTER_CALM = (0.95, 1.5, 0.95, 3.0, None)
NEVER_WRONG = (0.0, 2.0, 0.0, 3.0, None)
CASES = [
    ("ahrs_level_dip65", "--plan level --gyro --dip-deg 65", CALM),
    ("ahrs_std_turn_100kt", "--plan turn --gyro --turn-rate-dps 3", CALM),
    ("ahrs_std_turn_60kt_south", "--plan turn --gyro --turn-rate-dps 3 --speed-kt 60 --dip-deg -65", CALM),
    ("ahrs_bank45_turn", "--plan turn --gyro --bank-deg 45 --turn-s 60", CALM),
    ("ahrs_left_turn_285Hz_dip70", "--plan turn --gyro --turn-rate-dps -3 --rate-hz 285.7 --dip-deg 70 --seed 3", CALM),
    ("ahrs_std_turn_50Hz", "--plan turn --gyro --turn-rate-dps 3 --rate-hz 50 --seed 5", CALM),
    ("ahrs_s_turns_6dps", "--plan s-turns --gyro --turn-rate-dps 6 --turn-s 30 --seed 7", CALM),
    ("ahrs_std_turn_10Hz", "--plan turn --gyro --turn-rate-dps 3 --rate-hz 10 --seed 4", (0.95, 1.0, 0.95, 2.0, None)),
    ("ahrs_std_turn_400Hz_vibration", "--plan turn --gyro --turn-rate-dps 3 --rate-hz 400 --vibration-g 0.3 --vibration-dps 0.5",
     CALM),
    ("ahrs_light_after_calm_dip65", "--plan level --gyro --dip-deg 65 --turbulence light --turbulence-from-s 60",
     ROUGH_AFTER_CALM),
    ("ahrs_light_vibration_after_calm_dipm70",
     "--plan level --gyro --dip-deg -70 --turbulence light --vibration-g 0.3 --vibration-dps 0.5 --turbulence-from-s 60",
     ROUGH_AFTER_CALM),
    ("ahrs_light_std_turn_after_calm", "--plan turn --gyro --turn-rate-dps 3 --turbulence light --turbulence-from-s 60",
     ROUGH_AFTER_CALM),
    ("ahrs_moderate_after_calm", "--plan level --gyro --dip-deg 65 --turbulence moderate --turbulence-from-s 60",
     NEVER_WRONG),
    ("ahrs_light_vibration_from_start_dipm70",
     "--plan level --gyro --dip-deg -70 --turbulence light --vibration-g 0.3 --vibration-dps 0.5", NEVER_WRONG),
    ("ahrs_light_s_turns_from_start", "--plan s-turns --gyro --turn-rate-dps 3 --turbulence light --turn-s 40",
     NEVER_WRONG),
    ("ahrs_light_gentle_turn_from_start", "--plan turn --gyro --turn-rate-dps 0.5 --speed-kt 120 --turn-s 600 --turbulence light",
     NEVER_WRONG),
    # A hand-held IMU (--plan bench: at rest, picked up, turned about every axis at tens of deg/s,
    # put down): the compass-only solution published while the filter aligns lagged the motion and
    # was valid 8-16 deg off at its onset (the gyro now sees the motion at once), and the hand's
    # turns kept the filter from aligning at all (valid 3-10 %; measured now 89.6 and 23.8 %).
    ("ahrs_bench_285Hz_dip65", "--plan bench --gyro --rate-hz 285.7 --dip-deg 65 --straight-s 10 --seed 51",
     (0.80, 1.0, 0.80, 2.0, None)),
    ("ahrs_bench_fast_200Hz_dip70", "--plan bench --gyro --rate-hz 200 --dip-deg 70 --straight-s 10 "
     "--bench-yaw-rate-dps 90 --bench-tilt-deg 40 --seed 53", (0.15, 1.0, 0.15, 2.0, None)),
    # Aligned, then motion after motion with short rests: a hand's turns held the aligned filter's
    # 10 s turn means up and kept gravity out of the rests, and the tilt and free heading drifted
    # to 2.6 / 6.5 deg off, valid (found by review); measured now 0.86 / 1.13 deg, valid 77 %.
    ("ahrs_bench_100Hz_dip65_short_rests", "--plan bench --gyro --rate-hz 100 --dip-deg 65 --straight-s 10 --seed 62",
     (0.60, 1.0, 0.60, 2.0, None)),
    # Put down at a tilt (up to 20 deg of roll, 15 of pitch) after each motion, aligned in the
    # 20 s of rest first: 1.25 deg of attitude before the aligned means skipped a hand's motion.
    ("ahrs_bench_tilted_rests", "--plan bench --gyro --rate-hz 100 --dip-deg 65 --straight-s 20 --seed 81 "
     "--bench-rest-tilt-deg 20", (0.95, 1.0, 0.95, 2.0, None)),
    ("compass_level_dip65", "--plan level --dip-deg 65", (0.95, 1.0, 0.95, 1.5, None)),
    # The same hand-held motion without a gyro: the field turning in the body closes the turn gate
    # 3 deg into a motion. Its bound is that detection, not a target: the tilt the solution has
    # then lagged and a hand's first acceleration (4.5 / 5.7 deg measured; 14.8 deg before).
    ("compass_bench_285Hz_dip65", "--plan bench --rate-hz 285.7 --dip-deg 65 --straight-s 10 --seed 51",
     (0.20, 5.0, 0.20, 6.0, None)),
    ("compass_bench_tilted_rests", "--plan bench --rate-hz 100 --dip-deg 65 --straight-s 20 --seed 81 --bench-rest-tilt-deg 20",
     (0.20, 5.0, 0.20, 6.0, None)),  # 12.8 deg before the field-rotation gate; 4.5 now
    ("compass_std_turn_100kt", "--plan turn --turn-rate-dps 3", (0.0, 3.0, 0.0, 3.0, 0.0)),
    ("compass_s_turns_6dps", "--plan s-turns --turn-rate-dps 6 --turn-s 30 --seed 16", (0.0, 3.0, 0.0, 3.0, 0.0)),
    ("compass_light_after_calm", "--plan level --dip-deg 65 --turbulence light --turbulence-from-s 60", NEVER_WRONG),
    # Gentle turns under the 1.5 deg/s turn gate: 1 deg/s at 160 kt banks 8.3 deg, 0.5 deg/s at
    # 120 kt 3.2 deg, and the accelerometer reads level (the gentle-turn gate, accel_monitor).
    ("compass_gentle_turn_1dps_160kt", "--plan turn --turn-rate-dps 1 --speed-kt 160 --turn-s 300 --seed 17",
     (0.0, 3.0, 0.0, 3.0, 0.0)),
    # At dip 70 the roll-in's first 0.45 s (before any gate can see it: 2.3 deg of bank) cost
    # tan(70) x that in heading, 3.07 deg: the known roll-in limit, not this turn's.
    ("compass_gentle_turn_05dps_120kt_dip70",
     "--plan turn --turn-rate-dps -0.5 --speed-kt 120 --turn-s 300 --dip-deg 70 --seed 18", (0.0, 2.5, 0.0, 3.5, None)),
    # A MEMS compass at 50 Hz, level: its heading rate's noise must not hold it invalid. Its heading
    # scatters by ~3.5 deg per sample here (8 mG on a 130 mG horizontal field at dip -75).
    ("compass_level_50Hz_dipm75", "--plan level --dip-deg -75 --rate-hz 50 --mag-noise-mG 8 --duration-s 200 --seed 19",
     (0.95, 1.0, 0.95, 4.0, None)),
]


def generate(args, out_dir):
    sensors, truth = os.path.join(out_dir, "sensors.csv"), os.path.join(out_dir, "truth.csv")
    subprocess.run([sys.executable, GEN, "generate", *args.split(), "--output", sensors, "--truth", truth], check=True)
    return sensors, truth


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def wrap180(x):
    return (x + 180.0) % 360.0 - 180.0


def integrated_gyro_worst_deg(s, t):
    """The generator's gyro integrated from the first truth attitude: its worst distance from the truth."""

    def matrix(h, p, r):
        ch, sh, cp, sp, cr, sr = math.cos(h), math.sin(h), math.cos(p), math.sin(p), math.cos(r), math.sin(r)
        return [[ch * cp, ch * sp * sr - sh * cr, ch * sp * cr + sh * sr],
                [sh * cp, sh * sp * sr + ch * cr, sh * sp * cr - ch * sr],
                [-sp, cp * sr, cp * cr]]

    def mul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    rad = math.radians
    r = matrix(rad(float(t[0]["heading_mag_deg"])), rad(float(t[0]["pitch_deg"])), rad(float(t[0]["roll_deg"])))
    worst = 0.0
    for k in range(1, len(s)):
        dt = float(s[k]["time_s"]) - float(s[k - 1]["time_s"])
        w = [rad(float(s[k][c])) * dt for c in ("gyro_x_dps", "gyro_y_dps", "gyro_z_dps")]
        a = math.sqrt(sum(x * x for x in w))
        if a > 0:
            kx, ky, kz = (x / a for x in w)
            c, sn, v = math.cos(a), math.sin(a), 1 - math.cos(a)
            step = [[c + kx * kx * v, kx * ky * v - kz * sn, kx * kz * v + ky * sn],
                    [ky * kx * v + kz * sn, c + ky * ky * v, ky * kz * v - kx * sn],
                    [kz * kx * v - ky * sn, kz * ky * v + kx * sn, c + kz * kz * v]]
            r = mul(r, step)
        h, p, ro = math.atan2(r[1][0], r[0][0]), -math.asin(max(-1, min(1, r[2][0]))), math.atan2(r[2][1], r[2][2])
        e = max(abs(wrap180(math.degrees(h) - float(t[k]["heading_mag_deg"]))),
                abs(math.degrees(p) - float(t[k]["pitch_deg"])), abs(wrap180(math.degrees(ro) - float(t[k]["roll_deg"]))))
        worst = max(worst, e)
    return worst


def check_generator(work):
    """The gyro integrated reproduces the truth; the accelerometer reads the truth's tilt."""
    d = os.path.join(work, "generator_self_check")
    os.makedirs(d, exist_ok=True)
    exact = "--gyro-bias-dps 0 --gyro-noise-dps-rthz 0 --acc-noise-g 0 --acc-bias-g 0 --mag-noise-mG 0 --jitter 0"
    sensors, truth = generate(f"--plan turn --gyro --turn-rate-dps 3 {exact} --straight-s 20 --turn-s 120", d)
    s, t = rows(sensors), rows(truth)
    worst = integrated_gyro_worst_deg(s, t)
    # Steady level flight: the accelerometer's pitch is the truth's (gravity is the only force).
    k = 1000
    ax, ay, az = (float(s[k][c]) for c in ("acc_x_g", "acc_y_g", "acc_z_g"))
    acc_pitch = math.degrees(math.atan2(ax, math.hypot(ay, az)))
    pitch_error = abs(acc_pitch - float(t[k]["pitch_deg"]))
    # In the held coordinated turn there is no side force.
    turn_rows = [x for x, y in zip(s, t) if abs(float(y["roll_deg"])) > 10.0]
    side_g = max(abs(float(x["acc_y_g"])) for x in turn_rows)
    ok = worst < 0.05 and pitch_error < 0.01 and side_g < 0.01
    print(f"generator self-check: gyro integrated vs truth worst {worst:.4f} deg (< 0.05), accelerometer pitch "
          f"{pitch_error:.4f} deg (< 0.01), side force in the turn {side_g:.4f} g (< 0.01): {'ok' if ok else 'FAILED'}")
    # The hand-held plan: its fast rotations integrate to its truth too -- within 0.2 deg over 90 s,
    # not 0.05: a rate averaged over a sample, as a real gyro's is, leaves the coning of rotations
    # about changing axes out (0.07 deg here), which is the sensor's, not the truth's -- and at
    # rest (segment 0, after the motion) the accelerometer reads the truth's level.
    sensors, truth = generate(f"--plan bench --gyro --rate-hz 285.7 {exact} --straight-s 5 --duration-s 90 --seed 2", d)
    s, t = rows(sensors), rows(truth)
    bench_worst = integrated_gyro_worst_deg(s, t)
    rest = [k for k in range(1, len(t)) if t[k]["segment"] == "0" and t[k - 1]["segment"] == "0" and float(t[k]["time_s"]) > 10.0]
    rest_tilt = max(abs(math.degrees(math.atan2(float(s[k]["acc_x_g"]), -float(s[k]["acc_z_g"])))) +
                    abs(math.degrees(math.atan2(float(s[k]["acc_y_g"]), -float(s[k]["acc_z_g"])))) for k in rest)
    moved = max(abs(float(x["roll_deg"])) for x in t)
    bench_ok = bench_worst < 0.2 and rest_tilt < 0.01 and moved > 20.0 and len(rest) > 0
    print(f"generator self-check, hand-held: gyro integrated vs truth worst {bench_worst:.4f} deg (< 0.2), tilt at rest "
          f"{rest_tilt:.4f} deg (< 0.01), largest roll {moved:.1f} deg (> 20): {'ok' if bench_ok else 'FAILED'}")
    # Put down at a tilt: at rest the accelerometer's pitch and roll are the truth's.
    sensors, truth = generate(f"--plan bench --gyro --rate-hz 100 {exact} --straight-s 5 --duration-s 90 --seed 2 "
                              "--bench-rest-tilt-deg 20", d)
    s, t = rows(sensors), rows(truth)
    tilted = [k for k in range(1, len(t)) if t[k]["segment"] == "0" and t[k - 1]["segment"] == "0" and float(t[k]["time_s"]) > 10.0]

    def acc_tilt_error(k):
        ax, ay, az = (float(s[k][c]) for c in ("acc_x_g", "acc_y_g", "acc_z_g"))
        pitch = math.degrees(math.atan2(ax, math.hypot(ay, az)))
        roll = math.degrees(math.atan2(-ay, -az))
        return max(abs(pitch - float(t[k]["pitch_deg"])), abs(wrap180(roll - float(t[k]["roll_deg"]))))
    tilted_error = max(acc_tilt_error(k) for k in tilted)
    tilted_largest = max(abs(float(t[k]["roll_deg"])) for k in tilted)
    tilted_ok = tilted_error < 0.01 and tilted_largest > 5.0 and integrated_gyro_worst_deg(s, t) < 0.2
    print(f"generator self-check, hand-held put down tilted: accelerometer tilt vs truth at rest worst {tilted_error:.4f} "
          f"deg (< 0.01), largest roll at rest {tilted_largest:.1f} deg (> 5): {'ok' if tilted_ok else 'FAILED'}")
    return ok and bench_ok and tilted_ok


def fly(binary, work, case):
    name, args, limits = case
    d = os.path.join(work, name)
    os.makedirs(d, exist_ok=True)
    sensors, truth = generate(args, d)
    solution = os.path.join(d, "solution.csv")
    run = subprocess.run([binary, "replay", "--input", sensors, "--output", solution, "--quiet"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        return name, None, [f"{name}: replay exited {run.returncode}: {run.stderr.strip()}"]
    t, o = rows(truth), rows(solution)
    if len(t) != len(o):
        return name, None, [f"{name}: {len(o)} solution rows for {len(t)} sensor rows"]
    n = len(t)
    att_valid = hdg_valid = banked = banked_valid = 0
    worst_att = worst_hdg = 0.0
    for a, b in zip(t, o):
        roll_true = float(a["roll_deg"])
        if abs(roll_true) > 5.0:
            banked += 1
        if b["attitude_valid"] == "1":
            att_valid += 1
            banked_valid += abs(roll_true) > 5.0
            worst_att = max(worst_att, abs(float(b["pitch_deg"]) - float(a["pitch_deg"])),
                            abs(wrap180(float(b["roll_deg"]) - roll_true)))
        if b["heading_valid"] == "1":
            hdg_valid += 1
            worst_hdg = max(worst_hdg, abs(wrap180(float(b["heading_mag_deg"]) - float(a["heading_mag_deg"]))))
    got = (att_valid / n, worst_att, hdg_valid / n, worst_hdg, banked_valid / banked if banked else 0.0)
    min_att, max_att, min_hdg, max_hdg, max_banked = limits
    failures = []
    if got[0] < min_att:
        failures.append(f"{name}: attitude valid on {100 * got[0]:.1f} % of the samples (< {100 * min_att:.0f} %)")
    if got[1] > max_att:
        failures.append(f"{name}: attitude {got[1]:.2f} deg off on a valid sample (> {max_att} deg)")
    if got[2] < min_hdg:
        failures.append(f"{name}: heading valid on {100 * got[2]:.1f} % of the samples (< {100 * min_hdg:.0f} %)")
    if got[3] > max_hdg:
        failures.append(f"{name}: heading {got[3]:.2f} deg off on a valid sample (> {max_hdg} deg)")
    if max_banked is not None and got[4] > max_banked:
        failures.append(f"{name}: attitude valid on {100 * got[4]:.1f} % of the banked samples")
    return name, got, failures


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    binary, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    os.makedirs(work, exist_ok=True)
    failures = [] if check_generator(work) else ["the generator does not reproduce its own truth"]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda c: fly(binary, work, c), CASES))
    print(f"{'flight':40s} {'att valid':>9s} {'att worst':>9s} {'hdg valid':>9s} {'hdg worst':>9s} {'banked valid':>12s}")
    for name, got, fails in results:
        if got is not None:
            print(f"{name:40s} {100 * got[0]:8.1f}% {got[1]:9.2f} {100 * got[2]:8.1f}% {got[3]:9.2f} {100 * got[4]:11.1f}%")
        failures += fails
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
