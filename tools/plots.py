#!/usr/bin/python3
"""Draws the application note's figures from data our own code produced (tools/plots.sh)."""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

data, out = Path(sys.argv[1]), Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)


def table(name):
    with open(data / name) as f:
        rows = list(csv.DictReader(f))
    return {k: [r[k] for r in rows] for k in rows[0]}


def num(column):
    return [float(v) for v in column]


def wrap180(d):
    return (d + 180.0) % 360.0 - 180.0


def save(fig, name):
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    print(f"wrote {out / name}")


# Figure 4: heading error due to pitch without tilt compensation (dip 40 deg), and ours.
t = table("fig4.csv")
h = num(t["heading_deg"])
fig, ax = plt.subplots(figsize=(8, 4.5))
for p in (5, 10, 20, 30):
    ax.plot(h, num(t[f"uncompensated_pitch_{p}"]), label=f"uncompensated, pitch {p}°")
worst = max(abs(v) for p in (5, 10, 20, 30) for v in num(t[f"compensated_pitch_{p}"]))
ax.plot(h, num(t["compensated_pitch_30"]), "k--", label=f"strapdown (tilt-compensated), pitch 30°: max {worst:.0e}°")
ax.set(xlabel="heading (deg)", ylabel="heading error (deg)", xlim=(0, 360),
       title="Figure 4 redrawn: heading error due to pitch, dip 40°")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
save(fig, "figure4_pitch_error.png")

# Figure 14: heading error due to tilt-sensor errors.
t = table("fig14.csv")
h = num(t["heading_deg"])
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
for ax, dip in zip(axes, (40, 60)):
    for case in ("0.2P", "0.2R", "0.2P/0.2R", "0.3P"):
        ax.plot(h, num(t[f"dip{dip}_{case}"]), label=case)
    ax.set(xlabel="heading (deg)", title=f"dip {dip}°", xlim=(0, 360))
    ax.grid(True, alpha=0.3)
axes[0].set_ylabel("heading error (deg)")
axes[0].legend(title="tilt error (deg)", fontsize=8)
fig.suptitle("Figure 14 redrawn: heading error due to pitch (P) and roll (R) errors, level attitude")
save(fig, "figure14_tilt_error.png")

# The error budget: the note's figures beside our Monte Carlo.
t = table("budget.csv")
fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
for ax, dip in zip(axes, ("40", "70")):
    idx = [i for i, d in enumerate(t["dip_deg"]) if d == dip]
    names = [t["contribution"][i] for i in idx]
    note = [max(float(t["note_deg"][i]), 0.0) for i in idx]
    rms = [float(t["rms_deg"][i]) for i in idx]
    p95 = [float(t["p95_deg"][i]) for i in idx]
    y = range(len(idx))
    ax.barh([v - 0.27 for v in y], note, height=0.27, label="the note (Table 1, budget)")
    ax.barh(list(y), rms, height=0.27, label="strapdown Monte Carlo, rms")
    ax.barh([v + 0.27 for v in y], p95, height=0.27, label="strapdown Monte Carlo, 95 %")
    ax.set_yticks(list(y))
    ax.set_yticklabels(names, fontsize=8)
    ax.invert_yaxis()
    ax.set(xlabel="heading error (deg)", title=f"200 mG horizontal field, dip {dip}°, tilt to ±30°")
    ax.grid(True, axis="x", alpha=0.3)
axes[0].legend(fontsize=8)
save(fig, "error_budget.png")

# A standard-rate 360 deg turn at 100 kt (dip -66 deg), then a 30 s magnetic disturbance, the same
# sensor data in both modes (tools/figures/ahrs_data series): compass-only and AHRS.
series = table("ahrs_series.csv")
modes = {}
for i, m in enumerate(series["mode"]):
    modes.setdefault(m, []).append(i)


def column(mode, name):
    return [float(series[name][i]) for i in modes[mode]]


def text_column(mode, name):
    return [series[name][i] for i in modes[mode]]


fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
for ax, mode, title in [(axes[0], "compass", "compass only (no gyro)"), (axes[1], "ahrs", "AHRS (gyro, MEKF)")]:
    time = column(mode, "time_s")
    err = [wrap180(a - b) for a, b in zip(column(mode, "heading_deg"), column(mode, "truth_heading_deg"))]
    valid = column(mode, "heading_valid")
    ax.plot(time, err, lw=0.8, label="heading error (deg)")
    lo, hi = min(min(err), -2) - 1, max(max(err), 2) + 1
    ax.fill_between(time, lo, hi, where=[v == 0 for v in valid], color="red", alpha=0.15, label="heading_valid = 0")
    if mode == "ahrs":
        free = [m == "free" for m in text_column(mode, "heading_mode")]
        ax.fill_between(time, lo, hi, where=free, color="orange", alpha=0.2, label="heading_mode = free (gyro alone)")
    ax2 = ax.twinx()
    ax2.plot(time, column(mode, "truth_roll_deg"), "g--", lw=0.8, label="true bank (deg)")
    ax2.set_ylabel("true bank (deg)")
    ax.set(ylabel="heading error (deg)", title=f"Standard-rate 360° turn at 100 kt near Wellington (dip −66°): {title}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper right", fontsize=8)
axes[1].set_xlabel("time (s)")
save(fig, "turn_flagged_interval.png")

fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
ax = axes[0]
ax.plot(column("ahrs", "time_s"), column("ahrs", "truth_roll_deg"), "k-", lw=1.5, label="true roll")
ax.plot(column("compass", "time_s"), column("compass", "roll_deg"), lw=0.8, label="compass only: accelerometer roll")
ax.plot(column("ahrs", "time_s"), column("ahrs", "roll_deg"), lw=0.8, label="AHRS roll")
ax.set(ylabel="roll (deg)", title="A 360° standard-rate turn at 100 kt (dip −66°), then a 150 mG magnetic disturbance (200-230 s)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
ax = axes[1]
for mode, label in [("compass", "compass only"), ("ahrs", "AHRS")]:
    time = column(mode, "time_s")
    err = [wrap180(a - b) if v else float("nan")
           for a, b, v in zip(column(mode, "heading_deg"), column(mode, "truth_heading_deg"), column(mode, "heading_valid"))]
    ax.plot(time, err, lw=0.9, label=f"{label}: heading error where valid")
ax.axvspan(200, 230, color="red", alpha=0.1, label="magnetic disturbance")
ax.set(xlabel="time (s)", ylabel="heading error (deg)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
save(fig, "ahrs_vs_compass.png")

# Figures 9-13, when the iron data is present (needs the calibrator).
if (data / "iron.csv").exists():
    t = table("iron.csv")
    h = num(t["heading_deg"])
    fig, axes = plt.subplots(2, 3, figsize=(14, 8))
    for col, (case, title) in enumerate([("clean", "Figure 9: no disturbance"),
                                         ("hard", "Figures 10-11: hard iron"),
                                         ("soft", "Figures 12-13: soft iron")]):
        ax = axes[0][col]
        ax.plot(num(t[f"{case}_raw_xh_mG"]), num(t[f"{case}_raw_yh_mG"]), label="measured")
        if f"{case}_cal_xh_mG" in t:
            ax.plot(num(t[f"{case}_cal_xh_mG"]), num(t[f"{case}_cal_yh_mG"]), "--", label="after calibration")
        ax.set(aspect="equal", xlabel="Xh (mG)", ylabel="Yh (mG)", title=title)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.legend(fontsize=8)
        ax = axes[1][col]
        ax.plot(h, num(t[f"{case}_raw_error_deg"]), label="before")
        if f"{case}_cal_error_deg" in t:
            ax.plot(h, num(t[f"{case}_cal_error_deg"]), label="after calibration")
        ax.set(xlabel="heading (deg)", ylabel="heading error (deg)", xlim=(0, 360))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, "figures9-13_hard_soft_iron.png")
