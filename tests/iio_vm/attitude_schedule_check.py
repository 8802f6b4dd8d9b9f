#!/usr/bin/env python3
"""The guest test's trajectory check (tests/iio_vm/iio_vm_guest.sh, phase T): decode the node's
CANaerospace frames from a candump log -- 1069 magnetic heading, 311 pitch, 312 roll; FLOAT, big
endian, in bytes 4-7, the service code in byte 2 (0: good) -- and judge them against the attitudes
the test played into the i2c-stub's registers, in order.

  attitude_schedule_check.py LOG [--moves T0,T1 ...] HEADING,PITCH,ROLL [HEADING,PITCH,ROLL ...]

--moves: the wall-clock spans (the log's clock) in which the test rewrote the registers for the
next attitude, one per attitude after the first. Passes when
  - every attitude of the schedule is seen, in order, as a run of at least MIN_RUN good heading
    frames within 1 deg of it (the issue's "heading within 1 deg"), and
  - at rest -- outside a move and the SETTLE_S after it -- every good frame is right: heading
    within 1 deg, pitch and roll within 0.5 deg of the attitude of that span.
A move is, to the node, a fast rotation (the registers change a byte at a time: a jump of a few
degrees each); the good frames published in one are counted and printed, not judged.
Standard library only: the emulated guest takes ~15 s to import canmatrix.
"""
import struct
import sys

SETTLE_S = 1.0  # after a move: the two low-pass stages (0.1 s each) have settled to 1e-3
MIN_RUN = 10  # good heading frames in a row (half a second at the heading's 20 Hz)
IDS = {0x42D: "heading", 0x137: "pitch", 0x138: "roll"}


def frames(path):
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) < 3 or "#" not in parts[2]:
                continue
            ident, data = parts[2].split("#", 1)
            ident = int(ident, 16)
            if ident not in IDS or len(data) != 16:
                continue
            raw = bytes.fromhex(data)
            yield float(parts[0].strip("()")), IDS[ident], raw[2], struct.unpack(">f", raw[4:8])[0]


def angle_error(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


def main():
    args = sys.argv[1:]
    log = args.pop(0)
    moves = []
    if args and args[0] == "--moves":
        args.pop(0)
        moves = [tuple(float(t) for t in m.split(",")) for m in args.pop(0).split()]
    schedule = [tuple(float(v) for v in a.split(",")) for a in args]
    if len(moves) != len(schedule) - 1:
        print(f"{len(moves)} moves for {len(schedule)} attitudes")
        return 2
    stage = -1        # index of the attitude last seen as a run of good headings
    run = 0           # good headings in a row matching schedule[stage + 1]
    wrong = []
    good = {"heading": 0, "pitch": 0, "roll": 0}
    moving = 0        # good frames published during a move (not judged)
    for t, name, service, value in frames(log):
        if service != 0:
            if name == "heading":
                run = 0
            continue
        good[name] += 1
        # The attitude the registers hold at t (its index), and whether they are at rest there.
        span = sum(1 for m in moves if t >= m[0])
        at_rest = span == 0 or t > moves[span - 1][1] + SETTLE_S
        if name == "heading":
            nxt = schedule[stage + 1] if stage + 1 < len(schedule) else None
            if nxt is not None and angle_error(value, nxt[0]) <= 1.0:
                run += 1
                if run >= MIN_RUN:
                    stage += 1
                    run = 0
                    print(f"attitude {stage + 1} {schedule[stage]}: seen, heading {value:.2f}")
        if not at_rest:
            moving += 1
            continue
        a = schedule[span]
        k = {"heading": 0, "pitch": 1, "roll": 2}[name]
        error = angle_error(value, a[0]) if k == 0 else abs(value - a[k])
        if error > (1.0 if k == 0 else 0.5):
            wrong.append((round(t, 3), name, round(value, 2), a))
    print(f"good frames: {good}; attitudes seen in order: {stage + 1} of {len(schedule)}; "
          f"good frames during the moves (not judged): {moving}; at rest off their attitude: {len(wrong)} {wrong[:5]}")
    return 0 if stage + 1 == len(schedule) and not wrong and min(good.values()) > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
