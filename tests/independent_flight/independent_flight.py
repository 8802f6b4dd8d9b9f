#!/usr/bin/env python3
"""An independent flight generator and scorer for strapdown (pure Python, no project code).

Why: the project's own simulator (`strapdown simulate`) and its estimator share one author's idea
of a flight. This generator builds the flight a different way -- the aircraft is flown along a
path in the wind frame (flight-path angle gamma, track chi, velocity roll mu, coordinated: no
sideslip) with the body pitched up from the velocity by an angle of attack that grows with the
load factor -- and derives every sensor from the motion itself: the gyro from the change of the
body attitude matrix, the accelerometer as the specific force R^T (a - g) of the path's own
acceleration, the magnetometer as R^T m. Turbulence is a perturbation of the flight (bank, path
angle, speed), so the sensors stay consistent with it; engine vibration is added to the
accelerometer and gyro at the propeller's lines (aliased by the sampling). Sensors are MEMS-grade
by default. The truth is the body's Euler angles from the same attitude matrix.

  independent_flight.py generate --plan turn --output sensors.csv --truth truth.csv [options]
  independent_flight.py score --truth truth.csv --solution solution.csv [--json]

Conventions (DESIGN.md): NED navigation frame, body FRD, specific force in g (level at rest
reads z = -1), field in gauss, rates right-handed in deg/s, heading from magnetic north.
"""
import argparse
import csv
import json
import math
import random
import sys

G0 = 9.80665
KT = 0.514444


# --- small 3x3 helpers (row-major lists) ---
def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2] for i in range(3)]


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def log_so3(r):
    """Rotation vector of r (small to moderate angles)."""
    tr = max(-1.0, min(3.0, r[0][0] + r[1][1] + r[2][2]))
    ang = math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0)))
    v = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]]
    k = 0.5 if ang < 1e-9 else ang / (2.0 * math.sin(ang))
    return [k * x for x in v]


def euler(r):
    """Body-to-NED matrix -> heading, pitch, roll (rad), 3-2-1."""
    psi = math.atan2(r[1][0], r[0][0])
    theta = -math.asin(max(-1.0, min(1.0, r[2][0])))
    phi = math.atan2(r[2][1], r[2][2])
    return psi, theta, phi


class SmoothNoise:
    """Turbulence: white noise through two first-order lags of time constant tau, scaled to sigma.
    Its rate of change is finite (about sigma / tau), as a real gust's is; one lag alone has a white
    derivative, whose size would depend on the integration step."""

    def __init__(self, rng, sigma, tau):
        self.rng, self.sigma, self.tau, self.x, self.y = rng, sigma, tau, 0.0, 0.0

    def step(self, dt):
        if self.sigma <= 0.0:
            return 0.0
        a = math.exp(-dt / self.tau)
        # x: unit-variance Gauss-Markov; y: x lagged once more (variance 1/2 for equal taus).
        self.x = a * self.x + math.sqrt(1.0 - a * a) * self.rng.gauss(0.0, 1.0)
        self.y += (1.0 - a) * (self.x - self.y)
        return self.sigma * math.sqrt(2.0) * self.y


# --- flight plans: lists of (duration_s, target bank deg, target path angle deg, target speed kt) ---
def plan_segments(args):
    v = args.speed_kt
    b = args.bank_deg
    if args.plan == "level":
        return [(args.duration_s, 0.0, 0.0, v)]
    if args.plan == "turn":  # straight, a turn held, straight
        return [(args.straight_s, 0.0, 0.0, v), (args.turn_s, b, 0.0, v), (args.straight_s, 0.0, 0.0, v)]
    if args.plan == "s-turns":  # reversals, both ways
        seg = [(args.straight_s, 0.0, 0.0, v)]
        for k in range(args.reversals):
            seg.append((args.turn_s, b if k % 2 == 0 else -b, 0.0, v))
        seg.append((args.straight_s, 0.0, 0.0, v))
        return seg
    if args.plan == "climbing-turn":  # climb, climbing turn, level off, descend
        return [(args.straight_s, 0.0, 0.0, v), (30.0, 0.0, 5.0, v), (args.turn_s, b, 5.0, v),
                (30.0, 0.0, 0.0, v), (60.0, 0.0, -3.0, v + 20.0), (args.straight_s, 0.0, 0.0, v)]
    raise SystemExit("unknown plan")


def bank_for_rate(rate_dps, speed_kt):
    return math.degrees(math.atan(math.radians(rate_dps) * speed_kt * KT / G0))


def open_outputs(args):
    """The sensors file (sensors.csv's columns, the gyro's if asked for) and the truth file, their
    headers written: (sensor file, truth file, sensor writer, truth writer)."""
    out = open(args.output, "w", newline="")
    tru = open(args.truth, "w", newline="")
    ow, tw = csv.writer(out), csv.writer(tru)
    ow.writerow(["time_s", "mag_x_G", "mag_y_G", "mag_z_G", "acc_x_g", "acc_y_g", "acc_z_g", "temp_C"] +
                (["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"] if args.gyro else []))
    tw.writerow(["time_s", "heading_mag_deg", "pitch_deg", "roll_deg", "turn_rate_deg_s", "acc_norm_g", "segment"])
    return out, tru, ow, tw


def generate(args):
    rng = random.Random(args.seed)
    fs = args.rate_hz
    sub = max(2, int(math.ceil(200.0 / fs)))  # internal steps per sample (>= 200 Hz: the path changes slowly)
    if args.turn_rate_dps is not None:
        args.bank_deg = bank_for_rate(args.turn_rate_dps, args.speed_kt)
    segments = plan_segments(args)
    total_s = sum(s[0] for s in segments)

    # (bank sigma deg, bank tau s, path-angle sigma deg, path-angle tau s, speed sigma kt): light
    # turbulence about 0.05 g rms and 2 deg/s of roll rate, moderate about 0.15 g and 5 deg/s.
    turb = {"none": (0, 1, 0, 1, 0), "light": (2.0, 1.0, 0.5, 0.8, 1.0),
            "moderate": (4.0, 0.7, 1.0, 0.5, 2.5)}[args.turbulence]
    gm_bank = SmoothNoise(rng, math.radians(turb[0]), turb[1])
    gm_gamma = SmoothNoise(rng, math.radians(turb[2]), turb[3])
    gm_speed = SmoothNoise(rng, turb[4] * KT, 3.0)
    gm_heading = SmoothNoise(rng, math.radians(turb[0] * 0.3), turb[1])  # gust yaw about the path

    dip = math.radians(args.dip_deg)
    m_nav = [args.field_G * math.cos(dip), 0.0, args.field_G * math.sin(dip)]

    # Sensor errors (MEMS by default).
    gyro_bias = [math.radians(rng.uniform(-args.gyro_bias_dps, args.gyro_bias_dps)) for _ in range(3)]
    acc_bias = [rng.uniform(-args.acc_bias_g, args.acc_bias_g) for _ in range(3)]
    gyro_sigma = math.radians(args.gyro_noise_dps_rthz) * math.sqrt(fs / 2.0)

    # State of the path.
    chi = math.radians(args.heading_deg)
    gamma_cmd_prev = 0.0
    mu = 0.0
    speed = segments[0][3] * KT
    t = 0.0
    dt = 1.0 / (fs * sub)
    roll_rate = math.radians(args.roll_rate_dps)
    alpha0 = math.radians(args.alpha_deg)

    def body_matrix(chi_, gamma_, mu_, alpha_):
        return matmul(matmul(matmul(rot_z(chi_), rot_y(gamma_)), rot_x(mu_)), rot_y(alpha_))

    out, tru, ow, tw = open_outputs(args)

    seg_index, seg_t = 0, 0.0
    gamma = 0.0
    prev_r = None
    prev_v = None
    next_sample_t = 0.0
    acc_vib_phase = rng.uniform(0, 2 * math.pi)
    rate_sum = [0.0, 0.0, 0.0]
    force_sum = [0.0, 0.0, 0.0]
    n_sum = 0
    sample_index = 0
    while t < total_s:
        dur, bank_t, gam_t, spd_t = segments[seg_index]
        # Commanded bank reached at the roll rate; turbulence on top.
        mu_cmd = math.radians(bank_t)
        mu += max(-roll_rate * dt, min(roll_rate * dt, mu_cmd - mu))
        # Turbulence fades in over 5 s: switched on at once, the perturbations' step would be an
        # acceleration of several g in one step (the accelerometer out of range).
        rough = min(1.0, max(0.0, (t - args.turbulence_from_s) / 5.0)) if args.turbulence_from_s > 0 else 1.0
        mu_eff = mu + rough * gm_bank.step(dt)
        gamma_cmd = math.radians(gam_t)
        gamma += max(-math.radians(1.0) * dt, min(math.radians(1.0) * dt, gamma_cmd - gamma))
        gamma_eff = gamma + rough * gm_gamma.step(dt)
        accel = max(-0.5, min(0.5, (spd_t * KT - speed) / 10.0))  # speed changes over ~10 s
        speed += accel * dt
        speed_eff = speed + rough * gm_speed.step(dt)
        # Coordinated: the lift tilted by mu curves the path; chi_dot = (V gamma_dot + g cos gamma) tan mu / (V cos gamma).
        chi += G0 * math.tan(mu_eff) / speed_eff * dt
        yaw_gust = rough * gm_heading.step(dt)
        # The body: the wind frame (chi, gamma, mu) pitched up by the angle of attack, which grows
        # with the load factor (lift ~ n), and yawed by the gust about the body's own z.
        n_load = 1.0 / max(0.2, math.cos(mu_eff))
        alpha = alpha0 * n_load * (100.0 / max(40.0, speed_eff / KT)) ** 2
        r = matmul(body_matrix(chi, gamma_eff, mu_eff, alpha), rot_z(yaw_gust))
        v = [speed_eff * math.cos(gamma_eff) * math.cos(chi), speed_eff * math.cos(gamma_eff) * math.sin(chi),
             -speed_eff * math.sin(gamma_eff)]
        if prev_r is not None:
            rate = log_so3(matmul(transpose(prev_r), r))
            a_nav = [(v[i] - prev_v[i]) / dt for i in range(3)]
            f_nav = [a_nav[0], a_nav[1], a_nav[2] - G0]
            f_body = matvec(transpose(r), f_nav)
            for i in range(3):
                rate_sum[i] += rate[i] / dt
                force_sum[i] += f_body[i]
            n_sum += 1
        prev_r, prev_v = r, v
        t += dt
        seg_t += dt
        if seg_t >= dur and seg_index + 1 < len(segments):
            seg_index += 1
            seg_t = 0.0
        if t >= next_sample_t and n_sum > 0:
            ts = next_sample_t + rng.uniform(-args.jitter, args.jitter) / fs
            rate_b = [x / n_sum for x in rate_sum]
            force_b = [x / n_sum for x in force_sum]
            rate_sum, force_sum, n_sum = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0
            m_b = matvec(transpose(r), m_nav)
            # Engine vibration at the shaft and blade lines (rpm/60, 2 rpm/60), sampled.
            f1 = args.rpm / 60.0
            vib = rough * args.vibration_g * (math.sin(2 * math.pi * f1 * ts + acc_vib_phase) +
                                      math.sin(2 * math.pi * 2 * f1 * ts))
            vib_rate = rough * math.radians(args.vibration_dps) * math.sin(2 * math.pi * 2 * f1 * ts + 1.0)
            acc = [force_b[0] / G0 + 0.5 * vib + acc_bias[0] + rng.gauss(0, args.acc_noise_g),
                   force_b[1] / G0 + 0.5 * vib + acc_bias[1] + rng.gauss(0, args.acc_noise_g),
                   force_b[2] / G0 + vib + acc_bias[2] + rng.gauss(0, args.acc_noise_g)]
            mag = [m_b[i] + rng.gauss(0, args.mag_noise_mG * 1e-3) for i in range(3)]
            row = [f"{ts:.6f}"] + [f"{x:.6f}" for x in mag] + [f"{x:.6f}" for x in acc] + ["20"]
            if args.gyro:
                gyro = [math.degrees(rate_b[i] + gyro_bias[i] + (vib_rate if i == 2 else 0.5 * vib_rate) +
                                     rng.gauss(0, gyro_sigma)) for i in range(3)]
                row += [f"{x:.5f}" for x in gyro]
            ow.writerow(row)
            psi, theta, phi = euler(r)
            turn_dps = math.degrees(G0 * math.tan(mu_eff) / speed_eff)
            fn = math.sqrt(sum(x * x for x in force_b)) / G0
            tw.writerow([f"{ts:.6f}", f"{math.degrees(psi) % 360.0:.6f}", f"{math.degrees(theta):.6f}",
                         f"{math.degrees(phi):.6f}", f"{turn_dps:.4f}", f"{fn:.5f}", seg_index])
            sample_index += 1
            next_sample_t = sample_index / fs
    out.close()
    tru.close()


def generate_bench(args):
    """A hand-held IMU, as the recorded data sets with optical ground truth are: the sensor lies
    still, is picked up, turned by hand about every axis (tilts of tens of degrees, rates of tens
    of deg/s) and moved about (accelerations of a few tenths of a g), and is put down again at a
    new heading. No flight: nothing here is coordinated or slow. Motion and rest alternate with
    random lengths; the attitude is a smooth path in heading, pitch and roll, the sensors derived
    from it as for a flight (gyro from the change of the attitude matrix, accelerometer the specific
    force R^T (a - g), magnetometer R^T m)."""
    rng = random.Random(args.seed)
    fs = args.rate_hz
    sub = max(2, int(math.ceil(400.0 / fs)))
    dt = 1.0 / (fs * sub)
    total_s = args.duration_s
    # Phases: (start_s, end_s) of motion; rest between them.
    phases = []
    t0 = args.straight_s  # still at first (the node's start-up)
    while t0 < total_s - 10.0:
        move = rng.uniform(4.0, 15.0)
        phases.append((t0, min(total_s - 5.0, t0 + move)))
        t0 += move + rng.uniform(args.rest_min_s, args.rest_max_s)

    def envelope(t):  # 0 at rest, 1 in motion, 1 s smooth ramps (a hand does not jerk instantly)
        for a, b in phases:
            if a - 1.0 < t < b + 1.0:
                x = max(0.0, min(1.0, (t - a + 1.0) / 1.0, (b + 1.0 - t) / 1.0))
                return x * x * (3.0 - 2.0 * x)
        return 0.0

    # The hand's acceleration is a random process of its own, not the second derivative of a
    # bounded position (the sensors stay consistent with the motion; its velocity wanders).
    # Where each rest is: level (a table), or with --bench-rest-tilt-deg at a random pitch and roll
    # within it (put down on something). The first rest is level. Each motion blends from the rest
    # before it into the motion and out of it into the rest after it (switching at its middle).
    rest_tilt = math.radians(args.bench_rest_tilt_deg)
    rest_tilts = [(0.0, 0.0)] + [(rng.uniform(-0.75 * rest_tilt, 0.75 * rest_tilt), rng.uniform(-rest_tilt, rest_tilt))
                                 for _ in range(len(phases))] if rest_tilt > 0.0 else None
    tilt = math.radians(args.bench_tilt_deg)
    gm_pitch = SmoothNoise(rng, tilt * 0.6, 1.2)
    gm_roll = SmoothNoise(rng, tilt, 1.0)
    gm_yaw_rate = SmoothNoise(rng, math.radians(args.bench_yaw_rate_dps), 0.8)
    gm_acc = [SmoothNoise(rng, args.bench_accel_g * G0, 0.3) for _ in range(3)]

    dip = math.radians(args.dip_deg)
    m_nav = [args.field_G * math.cos(dip), 0.0, args.field_G * math.sin(dip)]
    gyro_bias = [math.radians(rng.uniform(-args.gyro_bias_dps, args.gyro_bias_dps)) for _ in range(3)]
    acc_bias = [rng.uniform(-args.acc_bias_g, args.acc_bias_g) for _ in range(3)]
    gyro_sigma = math.radians(args.gyro_noise_dps_rthz) * math.sqrt(fs / 2.0)

    out, tru, ow, tw = open_outputs(args)
    yaw = math.radians(args.heading_deg)
    t = 0.0
    prev_r = None
    rate_sum, force_sum, n_sum = [0.0] * 3, [0.0] * 3, 0
    next_sample_t, sample_index = 0.0, 0
    while t < total_s:
        e = envelope(t)
        p_dev, r_dev, y_rate = gm_pitch.step(dt), gm_roll.step(dt), gm_yaw_rate.step(dt)
        acc_dev = [g.step(dt) for g in gm_acc]
        yaw += e * y_rate * dt
        if rest_tilts is None:
            r = matmul(matmul(rot_z(yaw), rot_y(e * p_dev)), rot_x(e * r_dev))
        else:
            k = next((i for i, (a, b) in enumerate(phases) if t < 0.5 * (a + b)), len(phases))
            rest_p, rest_r = rest_tilts[k]
            r = matmul(matmul(rot_z(yaw), rot_y(e * p_dev + (1.0 - e) * rest_p)), rot_x(e * r_dev + (1.0 - e) * rest_r))
        a_nav = [e * x for x in acc_dev]
        if prev_r is not None:
            rate = log_so3(matmul(transpose(prev_r), r))
            f_body = matvec(transpose(r), [a_nav[0], a_nav[1], a_nav[2] - G0])
            for i in range(3):
                rate_sum[i] += rate[i] / dt
                force_sum[i] += f_body[i]
            n_sum += 1
        prev_r = r
        t += dt
        if t >= next_sample_t and n_sum > 0:
            ts = next_sample_t + rng.uniform(-args.jitter, args.jitter) / fs
            rate_b = [x / n_sum for x in rate_sum]
            force_b = [x / n_sum for x in force_sum]
            rate_sum, force_sum, n_sum = [0.0] * 3, [0.0] * 3, 0
            m_b = matvec(transpose(r), m_nav)
            acc = [force_b[i] / G0 + acc_bias[i] + rng.gauss(0, args.acc_noise_g) for i in range(3)]
            mag = [m_b[i] + rng.gauss(0, args.mag_noise_mG * 1e-3) for i in range(3)]
            row = [f"{ts:.6f}"] + [f"{x:.6f}" for x in mag] + [f"{x:.6f}" for x in acc] + ["20"]
            if args.gyro:
                row += [f"{math.degrees(rate_b[i] + gyro_bias[i] + rng.gauss(0, gyro_sigma)):.5f}" for i in range(3)]
            ow.writerow(row)
            psi, theta, phi = euler(r)
            fn = math.sqrt(sum(x * x for x in force_b)) / G0
            tw.writerow([f"{ts:.6f}", f"{math.degrees(psi) % 360.0:.6f}", f"{math.degrees(theta):.6f}",
                         f"{math.degrees(phi):.6f}", f"{math.degrees(rate_b[2]):.4f}", f"{fn:.5f}",
                         1 if e > 0.0 else 0])
            sample_index += 1
            next_sample_t = sample_index / fs
    out.close()
    tru.close()


def wrap180(x):
    return (x + 180.0) % 360.0 - 180.0


def score(args):
    with open(args.truth) as f:
        truth = list(csv.DictReader(f))
    with open(args.solution) as f:
        sol = list(csv.DictReader(f))
    if len(truth) != len(sol):
        raise SystemExit(f"row count differs: truth {len(truth)}, solution {len(sol)}")
    n = len(truth)
    att_valid = hdg_valid = 0
    worst_att = worst_hdg = 0.0
    worst_att_t = worst_hdg_t = None
    sq_att = sq_hdg = 0.0
    banked = banked_valid = 0
    for tr, so in zip(truth, sol):
        if abs(float(tr["time_s"]) - float(so["time_s"])) > 1e-5:
            raise SystemExit(f"time stamps differ at {tr['time_s']}")
        if abs(float(tr["roll_deg"])) > 5.0:
            banked += 1
        if so["attitude_valid"] == "1":
            att_valid += 1
            if abs(float(tr["roll_deg"])) > 5.0:
                banked_valid += 1
            e = max(abs(float(so["pitch_deg"]) - float(tr["pitch_deg"])),
                    abs(wrap180(float(so["roll_deg"]) - float(tr["roll_deg"]))))
            sq_att += e * e
            if e > worst_att:
                worst_att, worst_att_t = e, float(tr["time_s"])
        if so["heading_valid"] == "1":
            hdg_valid += 1
            e = abs(wrap180(float(so["heading_mag_deg"]) - float(tr["heading_mag_deg"])))
            sq_hdg += e * e
            if e > worst_hdg:
                worst_hdg, worst_hdg_t = e, float(tr["time_s"])
    result = {
        "samples": n,
        "attitude_valid_share": att_valid / n,
        "heading_valid_share": hdg_valid / n,
        "attitude_worst_deg": worst_att, "attitude_worst_at_s": worst_att_t,
        "attitude_rms_deg": math.sqrt(sq_att / att_valid) if att_valid else None,
        "heading_worst_deg": worst_hdg, "heading_worst_at_s": worst_hdg_t,
        "heading_rms_deg": math.sqrt(sq_hdg / hdg_valid) if hdg_valid else None,
        "banked_samples": banked, "banked_attitude_valid_share": banked_valid / banked if banked else None,
    }
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k}: {v}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sp = p.add_subparsers(dest="cmd", required=True)
    g = sp.add_parser("generate")
    g.add_argument("--plan", choices=["level", "turn", "s-turns", "climbing-turn", "bench"], default="turn")
    g.add_argument("--output", required=True)
    g.add_argument("--truth", required=True)
    g.add_argument("--rate-hz", type=float, default=100.0)
    g.add_argument("--jitter", type=float, default=0.05, help="time-stamp jitter, share of a period")
    g.add_argument("--speed-kt", type=float, default=100.0)
    g.add_argument("--bank-deg", type=float, default=15.0)
    g.add_argument("--turn-rate-dps", type=float, default=None, help="the bank for this rate at the speed")
    g.add_argument("--roll-rate-dps", type=float, default=5.0)
    g.add_argument("--alpha-deg", type=float, default=3.0, help="angle of attack at 1 g and 100 kt")
    g.add_argument("--heading-deg", type=float, default=30.0)
    g.add_argument("--straight-s", type=float, default=90.0)
    g.add_argument("--turn-s", type=float, default=120.0)
    g.add_argument("--reversals", type=int, default=4)
    g.add_argument("--duration-s", type=float, default=300.0)
    g.add_argument("--turbulence", choices=["none", "light", "moderate"], default="none")
    g.add_argument("--turbulence-from-s", type=float, default=0.0, help="turbulence and vibration start here (calm before)")
    g.add_argument("--vibration-g", type=float, default=0.0)
    g.add_argument("--vibration-dps", type=float, default=0.0)
    g.add_argument("--rpm", type=float, default=2400.0)
    g.add_argument("--dip-deg", type=float, default=65.0)
    g.add_argument("--field-G", type=float, default=0.5)
    g.add_argument("--gyro", action="store_true")
    g.add_argument("--gyro-bias-dps", type=float, default=0.5)
    g.add_argument("--gyro-noise-dps-rthz", type=float, default=0.01)
    g.add_argument("--acc-noise-g", type=float, default=0.003)
    g.add_argument("--acc-bias-g", type=float, default=0.002)
    g.add_argument("--mag-noise-mG", type=float, default=7.0)
    g.add_argument("--bench-tilt-deg", type=float, default=30.0, help="bench: roll sigma in motion (pitch 0.6 of it)")
    g.add_argument("--bench-yaw-rate-dps", type=float, default=40.0, help="bench: yaw rate sigma in motion")
    g.add_argument("--bench-accel-g", type=float, default=0.2, help="bench: acceleration sigma per axis in motion")
    g.add_argument("--bench-rest-tilt-deg", type=float, default=0.0,
                   help="bench: each rest after the first at a random roll within this (pitch 0.75 of it); 0: level")
    g.add_argument("--rest-min-s", type=float, default=5.0,
                   help="bench: rests between motions (each motion's 1 s ramps take 1 s of either rest)")
    g.add_argument("--rest-max-s", type=float, default=20.0)
    g.add_argument("--seed", type=int, default=1)
    s = sp.add_parser("score")
    s.add_argument("--truth", required=True)
    s.add_argument("--solution", required=True)
    s.add_argument("--json", action="store_true")
    args = p.parse_args()
    if args.cmd == "score":
        score(args)
    elif args.plan == "bench":
        generate_bench(args)
    else:
        generate(args)


if __name__ == "__main__":
    main()
