#!/usr/bin/python3
"""The node on a real SocketCAN bus (vcan0), every check in one run so the VM boots once.

Run through tools/vcan-vm.sh (a QEMU guest with vcan0 where the host kernel has no CAN; natively
where vcan exists). Everything on the bus is recorded by `candump -L -D vcan0`; the checks read
that log, and decode values with python3-canmatrix per dbc/*.dbc:

  A  CANaerospace node 1, static attitude, 16 s: every periodic DBC frame at its cycle time
     (count and period from candump time stamps); message codes count up per ID without gaps
     (outside the interface-down window); pitch/roll/heading decode to the simulated truth with
     service code 0; IDS requests (ours, broadcast, another node's) answered / not answered and
     the response time measured; TIS changes 1133's interval, a bad TIS is rejected; malformed
     requests get no answer and show in the status frame's RX error count; cangen random frames
     on ID 128 and a flood on all IDs neither stop nor corrupt the output; an injected bus-off
     error frame is counted in the status frame; `ip link set vcan0 down` / `up`: the node keeps
     running and resumes sending.
  B  CAN-FIX node 1, 6 s: the same rate and value checks with quality/failure bits clear, and
     `strapdown monitor --can vcan0` decoding the live bus per the CAN-FIX DBC; four true
     airspeed frames (397: good, quality set, meta, short) counted by reason.
  C  (alongside B) CANaerospace node 2, run A's arguments but 6 s instead of 16 s, under an
     LD_PRELOAD allocation counter: A and C allocate the same number of times, so the steady
     state allocates nothing (A's IDS/TIS/flood/down-up included).
  D  CANaerospace node 4, `--sensors sim:tumble --rest-s 6` at a configured 45 N 10 E, a store
     file in /tmp: `strapdown calibrate --can vcan0 --node 4` starts during the rest (accepted
     at rest), collects through the tumble, finishes, commits: exit 0, and the status frame's
     Uncalibrated bit clears once the new table is swapped in. Meanwhile cangen sends random
     frames on every ID the node consumes (128, 316, 1036-1038, 1200) and output continues with
     gapless message codes; GPS frames sent with cansend (60 N 150 W) move 1121 magnetic
     variation; 316 true-airspeed frames are counted (a short one as a wrong length). A start
     sent while the node tumbles is refused (not at rest).
  E  node 4 restarted on the same store file: Uncalibrated clear from the first status frame.
  G  node 4 on E's calibrated store, `--sensors sim:swing --rest-s 9 --swing-rate-deg-s 30` (a
     compass rose: still on every 45 deg line): `strapdown swing --can vcan0 --node 4 --points 8
     --average-s 2`, each answer written while the aircraft stands on its line: 8 points taken
     by the node, its fit committed (exit 0, ACCEPTED, the deviation card printed), the swing
     responses decoded per the DBC (SWINGSTATUS); a swing point sent while it turns is refused
     (not at rest: refused in flight).
  F  eight nodes on one bus (1-5 CANaerospace, 6-8 CAN-FIX) for 30 s at their default rates: no
     frame lost, every identification answered, the bus load of the real frame mix with bit
     stuffing (tests/can_bus/many_nodes_vcan.py, which also runs alone).
Writes RESULTS (JSON) into --out and prints a summary; exit status 0 only if every check passed.
"""
import argparse
import json
import os
import re
import socket
import statistics
import struct
import subprocess
import sys
import time

import canmatrix
import canmatrix.formats

failures = []
results = {}


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def under_vm():
    with open("/proc/mounts") as m:
        return any(line.split()[1] == "/" and line.split()[2] == "9p" for line in m if len(line.split()) > 2)


def read_log(path):
    frames = []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or "#" not in parts[2]:
                continue
            ident, data = parts[2].split("#", 1)
            if data.startswith("R") or data.startswith("#"):
                continue
            frames.append((float(parts[0].strip("()")), int(ident, 16), bytes.fromhex(data)))
    return frames


def sh(*cmd):
    subprocess.run(cmd, check=False)


def cansend(frame):
    sh("cansend", "vcan0", frame)


def send_raw(frames):
    """Frames (id, data) from this process on one raw socket: no cansend process start per frame
    (each is seconds in the emulated guest when the host is busy)."""
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.bind(("vcan0",))
    for ident, data in frames:
        s.send(struct.pack("=IB3x8s", ident, len(data), data.ljust(8, b"\0")))
    s.close()


def wait_for_first_frame(log, ident_hex, node_hex, timeout_s):
    """Wall-clock time when candump's log first shows our node's frame on ident (the node's start:
    it publishes from its first cycle), or None."""
    end = time.time() + timeout_s
    needle = f" {ident_hex}#{node_hex}"
    while time.time() < end:
        with open(log) as f:
            if needle in f.read():
                return time.time()
        time.sleep(0.05)
    return None


def inject_bus_off():
    """An error frame as a controller would report bus-off (CAN_ERR_FLAG | CAN_ERR_BUSOFF)."""
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        s.bind(("vcan0",))
        s.send(struct.pack("=IB3x8s", 0x20000000 | 0x40, 8, bytes(8)))
        s.close()
        return True
    except OSError as e:
        print(f"note: cannot inject an error frame: {e}")
        return False


def own(frames, ident, node, dlc, node_byte=0):
    """The frames of our node on `ident`: the flood's payload is 0xAA..., never our node ID."""
    return [(t, d) for (t, i, d) in frames if i == ident and len(d) == dlc and d[node_byte] == node]


def rate_check(label, frames, ident, cycle_ms, t_from, t_to, tolerance, node, dlc):
    sel = [t for (t, d) in own(frames, ident, node, dlc) if t_from <= t <= t_to]
    expected = (t_to - t_from) * 1000.0 / cycle_ms
    periods = [b - a for a, b in zip(sel, sel[1:])]
    median_ms = statistics.median(periods) * 1000 if periods else float("nan")
    results.setdefault(label, {})[str(ident)] = {"count": len(sel), "expected": round(expected, 1),
                                                  "median_period_ms": round(median_ms, 2),
                                                  "rate_Hz": round(len(sel) / (t_to - t_from), 2)}
    check(abs(len(sel) - expected) <= max(2.0, tolerance * expected),
          f"{label}: ID {ident} sent {len(sel)} frames in {t_to - t_from:.1f} s, expected {expected:.1f} "
          f"(median period {median_ms:.1f} ms, cycle {cycle_ms} ms)")
    check(abs(median_ms - cycle_ms) <= max(10.5, tolerance * cycle_ms),
          f"{label}: ID {ident} median period {median_ms:.1f} ms vs {cycle_ms} ms")


def decode(db, ident, data):
    frame = db.frame_by_id(canmatrix.ArbitrationId(ident))
    return {k: float(v.phys_value) for k, v in frame.decode(data).items()}


def angle_error(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--strapdown", required=True)
    p.add_argument("--alloc-lib", required=True)
    p.add_argument("--dbc-dir", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    vm = under_vm()
    results["under_vm"] = vm
    tol = 0.25 if vm else 0.10
    print(f"{'VM (software emulation)' if vm else 'native'}: rate tolerance {tol * 100:.0f} %", flush=True)
    cas_db = canmatrix.formats.loadp_flat(f"{a.dbc_dir}/strapdown-canaerospace.dbc")
    fix_db = canmatrix.formats.loadp_flat(f"{a.dbc_dir}/strapdown-canfix.dbc")
    truth = {"heading": 123.4, "pitch": 5.0, "roll": -10.0}
    common = ["run", "--sensors", "sim:static", "--heading-deg", "123.4", "--pitch-deg", "5", "--roll-deg", "-10",
              "--can", "vcan0"]
    env = dict(os.environ)
    # Every node runs as the service should on a busy computer: SCHED_FIFO, memory locked
    # ([realtime], docs/service.md). At the default scheduler, under the load of phase B/C and a
    # busy host, a CANaerospace node's 20 Hz heading frames went 304-389 ms without a frame.
    realtime_toml = "/tmp/strapdown-realtime.toml"
    with open(realtime_toml, "w") as f:
        f.write("[realtime]\nfifo_priority = 50\nlock_memory = true\nprefault_stack_kB = 256\n")
    common += ["--config", realtime_toml]

    # ---- A: CANaerospace, with every disturbance --------------------------------------------
    log_a = "/tmp/candump-a.log"
    # A large receive buffer (root: SO_RCVBUFFORCE) so the observer keeps up with the flood.
    dump = subprocess.Popen(["candump", "-L", "-D", "-r", "16777216", "vcan0"], stdout=open(log_a, "w"), stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    env_a = dict(env, LD_PRELOAD=a.alloc_lib, STRAPDOWN_ALLOC_COUNT_FILE="/tmp/alloc-a")
    t_start_a = time.time()
    node_a = subprocess.Popen([a.strapdown] + common + ["--node-id", "1", "--duration", "16"], env=env_a,
                              stdout=open("/tmp/node-a.out", "w"), stderr=subprocess.STDOUT)
    events = {}
    # The disturbances are scheduled from the node's start (its first pitch frame, 311 = 0x137),
    # not the process start: in the emulated guest on a busy host that took up to 1.8 s.
    seen = wait_for_first_frame(log_a, "137", "01", 20.0)
    t0 = seen if seen is not None else t_start_a

    def at(t):
        delay = t0 + t - time.time()
        if delay > 0:
            time.sleep(delay)

    at(4.0)
    events["ids"] = time.time()
    for frame in ("080#01000000", "080#00000005", "080#07000000"):
        cansend(frame)
        time.sleep(0.4)
    for frame in ("080#0100", "080#01020000", "080#01006300"):  # short, IDS with FLOAT, service 99
        cansend(frame)
        time.sleep(0.1)
    events["tis"] = time.time()
    cansend("080#010C0500046D00C8")  # TIS: ID 1133 every 200 ms
    time.sleep(0.3)
    cansend("080#010C050003E700C8")  # TIS: ID 999 (not ours): rejected
    at(6.0)
    events["random"] = time.time()
    sh("cangen", "vcan0", "-I", "080", "-L", "r", "-D", "r", "-g", "2", "-n", "300")
    events["random_end"] = time.time()
    at(7.5)
    events["flood"] = time.time()
    flood = subprocess.Popen(["cangen", "vcan0", "-g", "0", "-I", "r", "-L", "r", "-D", "AAAAAAAAAAAAAAAA", "-i"],
                             stderr=subprocess.DEVNULL)
    time.sleep(1.5)
    flood.terminate()
    flood.wait()
    events["flood_end"] = time.time()
    at(9.2)
    events["bus_off"] = time.time()
    injected = inject_bus_off()
    at(10.0)
    events["down"] = time.time()
    sh("ip", "link", "set", "vcan0", "down")
    time.sleep(1.0)
    sh("ip", "link", "set", "vcan0", "up")
    events["up"] = time.time()
    rc_a = node_a.wait(timeout=120)
    time.sleep(0.3)

    # ---- B (CAN-FIX) and C (allocation twin of A) together ------------------------------------
    env_c = dict(env, LD_PRELOAD=a.alloc_lib, STRAPDOWN_ALLOC_COUNT_FILE="/tmp/alloc-c")
    t0b = time.time()
    # Both CPUs busy during B and C (issue 11: no consumer-timeout gap under load): one burner
    # per guest CPU at the node's own (normal) priority.
    # They start once the nodes run (start-up under load is not what this measures) and stop
    # before the service requests.
    # B has the simulated rate gyro (AHRS mode): its body rates go out on 1024-1026. It runs as the
    # service would on a busy computer: SCHED_FIFO, memory locked ([realtime], docs/service.md).
    # Without it, at the default scheduler, gaps of 100-105 ms were measured here (one emulated
    # CPU shared with a busy loop, node C and the monitor).
    node_b = subprocess.Popen([a.strapdown] + common + ["--profile", "canfix", "--gyro",
                                                         "--duration", "12"],
                              stdout=open("/tmp/node-b.out", "w"), stderr=subprocess.STDOUT)
    node_c = subprocess.Popen([a.strapdown] + common + ["--node-id", "2", "--duration", "06"], env=env_c,
                              stdout=open("/tmp/node-c.out", "w"), stderr=subprocess.STDOUT)
    # B's schedule from its start (its first CAN-FIX pitch frame, 384 = 0x180), as A's.
    wait_for_first_frame(log_a, "180", "01", 20.0)
    time.sleep(1.5)
    burners = [subprocess.Popen(["python3", "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]
    time.sleep(1.5)
    mon = subprocess.run([a.strapdown, "monitor", "--dbc", f"{a.dbc_dir}/strapdown-canfix.dbc", "--can", "vcan0",
                          "--duration", "1.5"], capture_output=True, text=True, timeout=60)
    for burner in burners:  # the load ends before the requests (cansend would wait for a CPU too)
        burner.kill()
        burner.wait()
    t_load_end = time.time()
    results["B_load_cpus_busy"] = len(burners)
    # (B runs 12 s: the six requests below take a few seconds when the host is busy, since each
    # cansend is a process start in the emulated guest, and every one must reach a running node.)
    # CAN-FIX node-specific requests from node 145 (its channel 1760 + 145 = 0x771) to node 1:
    # identification, bit rate set (refused: 0xFF), node ID set (refused: no answer), disable and
    # enable parameter 389 (heading), an unknown parameter 387 (answered 1).
    fix_requests = {}
    for name, frame in (("ids", "771#0001"), ("bitrate", "771#010102"), ("nodeid", "771#020107"),
                        ("disable", "771#03018501"), ("enable", "771#04018501"), ("unknown", "771#03018301")):
        fix_requests[name] = time.time()
        cansend(frame)
        time.sleep(0.12)
    # CAN-FIX true airspeed (0x18D) from an air data node 48: good (146.8 kn), quality set, its
    # Max (meta 2), too short. Node B's sensors are simulated, so it counts them only.
    results["B_running_at_tas"] = node_b.poll() is None
    send_raw([(0x18D, bytes.fromhex("300000BC05")), (0x18D, bytes.fromhex("300002BC05")),
              (0x18D, bytes.fromhex("300020BC05")), (0x18D, bytes.fromhex("300000BC"))])
    rc_b = node_b.wait(timeout=120)
    rc_c = node_c.wait(timeout=120)
    time.sleep(0.3)
    dump.terminate()
    dump.wait()
    frames = read_log(log_a)
    node_out = open("/tmp/node-a.out").read()
    can_lines = [line.strip() for line in node_out.splitlines() if line.strip().startswith("CAN ")]
    results["node_a_can"] = can_lines[-1] if can_lines else ""
    print("node A: " + results["node_a_can"])

    # ---- checks A ---------------------------------------------------------------------------
    # The node's clock starts at its first frame (it publishes from its first cycle), not at the
    # process start: that took 0.56 s in the guest on a quiet host, 1.25 s on a loaded one.
    own_a = [t for (t, i, d) in frames if i in (311, 312, 321, 1069) and len(d) == 8 and d[0] == 1]
    node_start = own_a[0] if own_a else t0
    results["A_first_frame_after_start_s"] = round(node_start - t_start_a, 3)
    print(f"measured A: first frame {node_start - t_start_a:.2f} s after the process start", flush=True)
    check(rc_a == 0, f"A: node exited {rc_a} after IDS/TIS/random/flood/bus-off/down-up")
    # Node A has no gyro: the body-rate frames (303-305) are not sent at all.
    gyro_only = {303, 304, 305}
    periodic = [m for m in cas_db.frames if int(m.cycle_time or 0) > 0 and m.arbitration_id.id not in gyro_only]
    rates_without_gyro = [i for (t, i, d) in frames if i in gyro_only and len(d) == 8 and d[0] == 1]
    check(not rates_without_gyro, f"A: no body-rate frame from a node without a gyro ({len(rates_without_gyro)})")
    for m in periodic:
        rate_check("A", frames, m.arbitration_id.id, int(m.cycle_time), node_start + 0.4, events["ids"] - 0.1, tol, 1, 8)
    # 1133 after the TIS change, until the interface goes down.
    rate_check("A_after_TIS", frames, 1133, 200, events["tis"] + 0.5, events["down"] - 0.1, tol, 1, 8)
    # Message codes: +1 per frame per ID, everywhere except across the interface-down window.
    for m in periodic:
        ident = m.arbitration_id.id
        seq = [(t, d[3]) for (t, d) in own(frames, ident, 1, 8)]
        gaps = [(t1, c0, c1) for (t0_, c0), (t1, c1) in zip(seq, seq[1:])
                if c1 != (c0 + 1) % 256 and not (events["down"] - 0.1 <= t1 <= events["up"] + 1.5)]
        check(not gaps and len(seq) > 10, f"A: ID {ident} message codes count up without gaps over {len(seq)} frames"
              + (f" (gaps: {gaps[:3]})" if gaps else ""))
    # Values per the DBC (canmatrix), after the start-up, through the random and flood phases.
    # The node's clock starts at its first frame (it publishes from its first cycle, invalid), not
    # at the process start: in an emulated guest on a loaded host that took 1.2 s on one run and
    # more on another (CI: 7 frames still invalid at 4.0 s after the start, 2.8 s of node time
    # plus 1.2 s). First valid at 2.8 s of node time (components/accel_monitor/README.md), +0.5 s
    # for the guest's scheduling.
    value_window = [(t, i, d) for (t, i, d) in frames if node_start + 3.3 <= t <= events["down"] - 0.1]
    worst = {"pitch": 0.0, "roll": 0.0, "heading": 0.0}
    bad_codes = []
    first_valid = {}
    decoded_a = {}
    for ident, sig, key in ((311, "BodyPitchAngle", "pitch"), (312, "BodyRollAngle", "roll"),
                            (321, "HeadingAngle", "heading"), (1069, "MagneticHeading", "heading")):
        for (t, d) in own(frames, ident, 1, 8):
            if decode(cas_db, ident, d)["ServiceCode"] == 0:
                first_valid[ident] = round(t - node_start, 2)
                break
        sel = own(value_window, ident, 1, 8)
        decoded_a[ident] = len(sel[::3])
        for (t, d) in sel[::3]:
            v = decode(cas_db, ident, d)
            worst[key] = max(worst[key], angle_error(v[sig], truth[key]))
            if v["ServiceCode"] != 0:
                bad_codes.append((ident, round(t - node_start, 2), v["ServiceCode"]))
    results["A_worst_error_deg"] = {k: round(v, 3) for k, v in worst.items()}
    results["A_first_valid_node_s"] = first_valid
    print(f"measured A: first valid frame per ID at node time {first_valid} s", flush=True)
    check(all(n >= 10 for n in decoded_a.values()), f"A: at least 10 decoded frames per value ID ({decoded_a})")
    check(worst["pitch"] < 0.5 and worst["roll"] < 0.5, f"A: pitch/roll within 0.5 deg of truth (worst {worst})")
    check(worst["heading"] < 1.5, f"A: heading within 1.5 deg of truth (worst {worst['heading']:.3f})")
    check(not bad_codes, f"A: service code 0 on every decoded pitch/roll/heading frame "
          f"from 3.3 s of node time ({len(bad_codes)} not: (ID, node time s, code) {bad_codes[:8]})")
    # IDS answers and their response time (request and response both time-stamped by candump's socket).
    requests = [(t, d) for (t, i, d) in frames if i == 128]
    responses = [(t, d) for (t, i, d) in frames if i == 129 and len(d) >= 4 and d[0] == 1]

    def answer_to(request_bytes, service):
        req = [t for (t, d) in requests if d == bytes.fromhex(request_bytes)]
        if not req:
            return None, None
        r = [(t, d) for (t, d) in responses if req[0] <= t <= req[0] + 0.35 and d[2] == service]
        return req[0], r[0] if r else None

    ids_ms = []
    for request, code in (("01000000", 0), ("00000005", 5)):
        t_req, resp = answer_to(request, 0)
        check(resp is not None and len(resp[1]) == 8 and resp[1][1] == 16 and resp[1][3] == code,
              f"A: IDS request {request} answered with UCHAR4 identification, message code {code}")
        if resp is not None:
            ids_ms.append((resp[0] - t_req) * 1000)
    results["ids_response_ms"] = [round(x, 2) for x in ids_ms]
    if ids_ms:
        # The spec's 100 ms, in the emulated guest too (measured there: 7-9 ms).
        check(max(ids_ms) < 100.0, f"A: IDS response time {max(ids_ms):.1f} ms < 100 ms")
    t_other, resp_other = answer_to("07000000", 0)
    check(t_other is not None and resp_other is None, "A: IDS request for node 7 not answered")
    for request in ("0100", "01020000", "01006300"):
        t_req = [t for (t, d) in requests if d == bytes.fromhex(request)]
        answered = t_req and any(t_req[0] <= t <= t_req[0] + 0.09 for (t, d) in responses)
        check(bool(t_req) and not answered, f"A: malformed request {request} not answered")
    t_req, resp = answer_to("010C0500046D00C8", 5)
    check(resp is not None and resp[1][3] == 0, "A: TIS 1133 -> 200 ms acknowledged (message code 0)")
    t_req, resp = answer_to("010C050003E700C8", 5)
    check(resp is not None and resp[1][3] == 0xFA, "A: TIS for an unknown ID refused with the spec's -6 (0xFA), out of range")
    # Status counters: malformed requests (and random frames) counted; the injected bus-off counted.
    counters = [(t, decode(cas_db, 1801, d)) for (t, d) in own(frames, 1801, 1, 8)]
    late = [c for (t, c) in counters if t > events["random_end"] + 0.6]
    check(bool(late) and late[-1]["CanRxErrorCount"] > 0, f"A: status frame counts RX errors "
          f"({late[-1]['CanRxErrorCount'] if late else '-'})")
    if injected:
        after = [c for (t, c) in counters if t > events["bus_off"] + 0.6]
        check(bool(after) and after[-1]["CanBusOffCount"] >= 1, "A: the injected bus-off is counted in the status frame")
    # Flood: the output kept coming during it.
    during = [t for (t, d) in own(frames, 311, 1, 8) if events["flood"] <= t <= events["flood_end"]]
    flood_frames = sum(1 for (t, i, d) in frames if events["flood"] <= t <= events["flood_end"] and d[:1] == b"\xaa")
    results["flood_frames_seen"] = flood_frames
    check(len(during) >= 0.5 * 50 * (events["flood_end"] - events["flood"]),
          f"A: pitch kept flowing during a flood of {flood_frames} frames ({len(during)} frames)")
    # Down / up: the node resumed.
    after_up = {ident: len([t for (t, d) in own(frames, ident, 1, 8) if events["up"] + 1.0 <= t <= events["up"] + 4.0])
                for ident in (311, 321, 1800)}
    check(all(n > 0 for n in after_up.values()), f"A: sending resumed after ip link down/up ({after_up})")

    # ---- checks B (CAN-FIX) -------------------------------------------------------------------
    check(rc_b == 0, f"B: CAN-FIX node exited {rc_b}")
    # Node B's clock starts at its first frame, as A's.
    own_b = [t for (t, i, d) in frames if i in (384, 385, 389) and len(d) == 5 and d[0] == 1]
    start_b = own_b[0] if own_b else t0b
    results["B_first_frame_after_start_s"] = round(start_b - t0b, 3)
    print(f"measured B: first frame {start_b - t0b:.2f} s after the process start", flush=True)
    node_b_out = open("/tmp/node-b.out").read()
    check("real time: SCHED_FIFO priority 50" in node_b_out and "real time: memory locked" in node_b_out,
          "B: the node ran SCHED_FIFO with its memory locked (as configured)")
    tas_line = [line.strip() for line in node_b_out.splitlines() if "CAN airspeed input" in line]
    results["B_can_airspeed"] = tas_line[-1] if tas_line else ""
    check(results["B_running_at_tas"] and bool(tas_line)
          and "(TAS, 397): 1 frames; rejected 2 (length 1, type 0, index 0, not good 1, range 0); meta 1;" in tas_line[-1]
          and "counted only" in tas_line[-1],
          f"B: CAN-FIX true airspeed frames counted by reason (node running when sent: {results['B_running_at_tas']}; "
          f"{results['B_can_airspeed']})")
    for m in fix_db.frames:
        if int(m.cycle_time or 0) == 0 or m.arbitration_id.id >= 1760:
            continue  # received requests; node status is checked per status type below
        rate_check("B", frames, m.arbitration_id.id, int(m.cycle_time), start_b + 0.4, t0b + 5.5, tol, 1, m.size)
    # Node status (spec: control code 6, parameter type in bytes 1-2, value from byte 3): the
    # status word (type 0, WORD, DLC 5) and the CAN error counters (types 5-7, UDINT, DLC 7), each
    # once per status cycle.
    status_cycle_ms = int(fix_db.frame_by_id(canmatrix.ArbitrationId(1761)).cycle_time)
    for status_type, dlc in ((0, 5), (5, 7), (6, 7), (7, 7), (256, 7), (257, 7), (258, 7)):
        sel = [t for (t, i, d) in frames if i == 1761 and len(d) == dlc and d[0] == 6 and d[1] | (d[2] << 8) == status_type
               and start_b + 0.4 <= t <= t0b + 5.5]
        expected = (t0b + 5.5 - start_b - 0.4) * 1000.0 / status_cycle_ms
        check(abs(len(sel) - expected) <= 1.5,
              f"B: node status type {status_type} (DLC {dlc}) sent {len(sel)} times in "
              f"{t0b + 5.1 - start_b:.1f} s, expected {expected:.1f}")
    bad_status = [d.hex() for (t, i, d) in frames if t >= t0b and i == 1761 and d[:1] == b"\x06" and len(d) not in (5, 7)]
    check(not bad_status, f"B: every node status message has the spec's length ({bad_status[:3]})")
    # Node-specific responses, on node 1's channel 1761, addressed back to node 145 (byte 1).
    def fix_response(name, code):
        after = [(t, d) for (t, i, d) in frames if i == 1761 and len(d) >= 2 and d[0] == code and d[1] == 145
                 and t >= fix_requests[name]]
        return after[0] if after else None
    ids = fix_response("ids", 0)
    # Response time on the bus: from the request frame as candump saw it to the answer.
    ids_request = [t for (t, i, d) in frames if i == 0x771 and d == bytes([0, 1]) and t >= fix_requests["ids"]]
    ids_ms = (ids[0] - ids_request[0]) * 1000.0 if ids and ids_request else float("nan")
    results["canfix_ids_response_ms"] = round(ids_ms, 2)
    check(ids is not None and len(ids[1]) == 8 and ids[1][2] == 1 and ids[1][3] == 0x31,
          f"B: CAN-FIX node identification answered: spec 1, device type 0x31 ({ids[1].hex() if ids else None})")
    check(ids_ms < 100.0, f"B: CAN-FIX identification response time {ids_ms:.1f} ms < 100 ms")
    rate = fix_response("bitrate", 1)
    check(rate is not None and rate[1][:3] == bytes([1, 145, 0xFF]), f"B: bit rate set refused with 0xFF ({rate})")
    nodeid = fix_response("nodeid", 2)
    check(nodeid is None, "B: node ID set refused: no answer (the spec's failure)")
    for name, code, result in (("disable", 3, 0), ("enable", 4, 0), ("unknown", 3, 1)):
        r = fix_response(name, code)
        check(r is not None and len(r[1]) == 3 and r[1][2] == result,
              f"B: {name} parameter answered with result {result} ({r[1].hex() if r else None})")
    # From the disable's answer to the enable's answer (the request times include cansend's
    # start-up in the guest), less one minor frame for a frame published before the answer.
    disabled, enabled = fix_response("disable", 3), fix_response("enable", 4)
    heading_during = [t for (t, d) in own(frames, 389, 1, 5)
                      if disabled and enabled and disabled[0] + 0.015 <= t < enabled[0]]
    check(not heading_during, f"B: a disabled parameter (389) is not sent ({len(heading_during)} frames)")
    # Consumer timeouts (issue 11): FIX-Gateway marks a key `old` 300 ms after its last update, the
    # shortest consumer timeout documented for either profile. The design rule, three sends within
    # that (every 50 ms, six), is asserted from the DBC in tests/can_publisher; here, under load
    # (node C, the monitor and a busy loop per guest CPU), no parameter may go 300 ms without a
    # frame: that is the gap a consumer would show as `old`. The gap against the design's 100 ms
    # (timeout / 3) is printed: in the emulated guest it sits at 55-64 ms on a quiet host but
    # reached 101-109 ms in clean CI runs when the host itself was busy (the host does not run the
    # guest's CPU for that long; FIFO inside cannot help). tools/measure-node.sh --under-load
    # measures the node natively.
    consumer_timeout_ms = 300.0
    for m in fix_db.frames:
        if int(m.cycle_time or 0) == 0 or m.arbitration_id.id >= 1760:
            continue
        sel = [t for (t, d) in own(frames, m.arbitration_id.id, 1, m.size) if t0b + 1.5 <= t <= fix_requests["ids"]]
        gap_ms = max((b - a for a, b in zip(sel, sel[1:])), default=float("inf")) * 1000.0
        results.setdefault("B_worst_gap_ms_under_load", {})[str(m.arbitration_id.id)] = round(gap_ms, 1)
        print(f"measured B: CAN-FIX {m.name} ({m.arbitration_id.id}) worst gap {gap_ms:.0f} ms under load "
              f"(design: timeout 300 ms / 3 = 100 ms)")
        check(len(sel) > 20 and gap_ms < consumer_timeout_ms,
              f"B: CAN-FIX {m.name} ({m.arbitration_id.id}) under load: worst gap {gap_ms:.0f} ms < the "
              f"300 ms consumer timeout over {len(sel)} frames")
    # Values from 3.3 s of node B's own time (its first frame) for 1.5 s, as for A.
    window_b = (start_b + 3.3, min(start_b + 4.8, fix_requests["disable"]))  # before 389 is disabled
    worst_b = {"pitch": 0.0, "roll": 0.0, "heading": 0.0}
    flags_b = []
    decoded_b = {}
    for ident, sig, key in ((384, "PitchAngle", "pitch"), (385, "RollAngle", "roll"), (389, "Heading", "heading")):
        sel_b = [x for x in own(frames, ident, 1, 5) if window_b[0] <= x[0] <= window_b[1]][::2]
        decoded_b[ident] = len(sel_b)
        for (t, d) in sel_b:
            v = decode(fix_db, ident, d)
            worst_b[key] = max(worst_b[key], angle_error(v[sig], truth[key]))
            if v["Quality"] or v["Failure"]:
                flags_b.append((ident, round(t - start_b, 2), int(v["Quality"]), int(v["Failure"])))
    results["B_worst_error_deg"] = {k: round(v, 3) for k, v in worst_b.items()}
    check(all(n >= 5 for n in decoded_b.values()), f"B: at least 5 decoded frames per value ID ({decoded_b})")
    check(worst_b["pitch"] < 0.5 and worst_b["roll"] < 0.5 and worst_b["heading"] < 1.5,
          f"B: CAN-FIX pitch/roll/heading match the truth (worst {worst_b})")
    check(not flags_b, "B: quality and failure bits clear while the solution is valid"
          + (f" ({len(flags_b)} not: (ID, node time s, quality, failure) {flags_b[:8]})" if flags_b else ""))
    # Body rates (gyro): at rest each is the gyro noise less the AHRS's bias estimate, near 0:
    # the simulated turn-on bias (up to 0.2 deg/s, only partly estimated 4 s after start) + 4 sigma
    # of noise (0.07 deg/s rms at 100 Hz) + the 0.1 deg/s resolution bound it by 0.6 deg/s. Signs
    # and scale are tests/can_publisher's (BodyRatesGoOutBiasCorrectedOnlyWhenAGyroIsFitted).
    worst_rate, rate_flags, rate_frames = 0.0, 0, 0
    for ident, sig in ((1024, "PitchRate"), (1025, "RollRate"), (1026, "YawRate")):
        for (t, d) in [x for x in own(frames, ident, 1, 5) if window_b[0] <= x[0] <= window_b[1]]:
            v = decode(fix_db, ident, d)
            worst_rate = max(worst_rate, abs(v[sig]))
            rate_flags += v["Quality"] + v["Failure"]
            rate_frames += 1
    results["B_worst_body_rate_dps"] = round(worst_rate, 2)
    check(rate_frames >= 3 * 25 and worst_rate <= 0.6 and rate_flags == 0,
          f"B: body rates 1024-1026 at rest within 0.6 deg/s of 0, good ({rate_frames} frames, worst {worst_rate:.2f})")
    check("PitchAngle NodeId=1" in mon.stdout and "Heading=" in mon.stdout,
          "B: strapdown monitor --can vcan0 decodes the live CAN-FIX frames per the DBC")

    # ---- checks C (CANaerospace under load) ----------------------------------------------------
    # CANaerospace documents no consumer timeout; the shortest one documented for any consumer
    # (FIX-Gateway's 300 ms) is applied: node C (SCHED_FIFO, as every node here) runs beside B,
    # the monitor and the busy loops.
    for m in cas_db.frames:
        ident = m.arbitration_id.id
        if int(m.cycle_time or 0) == 0 or ident in gyro_only:
            continue
        sel = [t for (t, d) in own(frames, ident, 2, m.size) if t0b + 3.0 <= t <= t_load_end]
        gap_ms = max((b - a for a, b in zip(sel, sel[1:])), default=float("inf")) * 1000.0
        results.setdefault("C_worst_gap_ms_under_load", {})[str(ident)] = round(gap_ms, 1)
        # The status (2 Hz) and variation (1 Hz) frames are slower than three per timeout by
        # design: no consumer can time them out at 300 ms; for them the limit is two cycles.
        cycle_ms = float(m.cycle_time)
        limit_ms = consumer_timeout_ms if 3 * cycle_ms <= consumer_timeout_ms else 2 * cycle_ms
        check(len(sel) >= 2 and gap_ms < limit_ms,
              f"C: CANaerospace {m.name} ({ident}) under load: worst gap {gap_ms:.0f} ms "
              f"< {limit_ms:.0f} ms over {len(sel)} frames")

    # ---- checks C (allocations) ---------------------------------------------------------------
    check(rc_c == 0, f"C: node 2 exited {rc_c}")
    try:
        alloc_a = int(open("/tmp/alloc-a").read())
        alloc_c = int(open("/tmp/alloc-c").read())
    except (OSError, ValueError):
        alloc_a = alloc_c = -1
    results["allocations"] = {"A_16s_with_events": alloc_a, "C_6s": alloc_c}
    check(alloc_a > 0 and alloc_a == alloc_c,
          f"C: same allocation count for a 16 s and a 6 s run ({alloc_a} vs {alloc_c}): none in the steady state")

    # ---- D: calibration over CAN during a rest-then-tumble, GPS, random frames on our inputs ----
    log_d = "/tmp/candump-d.log"
    store = "/tmp/cal-d.bin"
    dump = subprocess.Popen(["candump", "-L", "-D", "-r", "16777216", "vcan0"], stdout=open(log_d, "w"),
                            stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    node_args = ["run", "--sensors", "sim:tumble", "--rest-s", "6", "--lat", "45", "--lon", "10", "--can", "vcan0",
                 "--node-id", "4", "--calibration", store]
    t0d = time.time()
    node_d = subprocess.Popen([a.strapdown] + node_args + ["--duration", "36"], stdout=open("/tmp/node-d.out", "w"),
                              stderr=subprocess.STDOUT)
    ev = {}

    def at_d(t):
        delay = t0d + t - time.time()
        if delay > 0:
            time.sleep(delay)

    at_d(3.5)  # at rest, past the start-up hold-off
    ev["client"] = time.time()
    client = subprocess.Popen([a.strapdown, "calibrate", "--can", "vcan0", "--node", "4", "--method", "ellipsoid",
                               "--duration", "27"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    at_d(5.0)
    ev["gps"] = time.time()
    cansend("40C#04020000" + struct.pack(">f", 60.0).hex().upper())   # 1036 latitude 60 N, FLOAT
    cansend("40D#04030000" + struct.pack(">i", -1500000000).hex().upper())  # 1037 longitude 150 W, LONG 1e-7
    cansend("40E#04020000" + struct.pack(">f", 100.0).hex().upper())  # 1038 height 100 m
    cansend("4B0#0410000017000000")  # 1200 UTC 23:00:00
    for _ in range(3):  # 316 true airspeed 51.4 m/s (100 kt), FLOAT: the AHRS's centripetal correction
        cansend("13C#04020000" + struct.pack(">f", 51.4).hex().upper())
    cansend("13C#040200004248")  # 316 with DLC 6: counted as a wrong length, ignored
    at_d(9.0)
    ev["random"] = time.time()
    for ident in ("080", "13C", "40C", "40D", "40E", "4B0"):
        sh("cangen", "vcan0", "-I", ident, "-L", "r", "-D", "r", "-g", "1", "-n", "150")
    ev["random_end"] = time.time()
    client_out, _ = client.communicate(timeout=150)
    ev["client_done"] = time.time()
    time.sleep(0.5)
    ev["tumbling_start"] = time.time()  # committed, idle again, but tumbling: a start is refused
    cansend("080#040A640002")
    rc_client = client.returncode
    rc_d = node_d.wait(timeout=150)
    t0e = time.time()
    rc_e = subprocess.run([a.strapdown] + node_args + ["--duration", "4"], stdout=open("/tmp/node-e.out", "w"),
                          stderr=subprocess.STDOUT, timeout=120).returncode
    time.sleep(0.3)
    dump.terminate()
    dump.wait()
    frames_d = read_log(log_d)
    results["D_client_output"] = client_out.strip().splitlines()[-4:]
    print("calibrate client: " + " | ".join(results["D_client_output"]))

    check(rc_client == 0 and "ACCEPTED" in client_out, f"D: calibrate --can exited {rc_client} (want 0, committed)")
    check(rc_d == 0, f"D: node 4 exited {rc_d}")
    cal_resp = [(t, d) for (t, i, d) in frames_d if i == 129 and len(d) == 8 and d[0] == 4 and d[1] == 100]
    starts = [(t, d) for (t, d) in cal_resp if d[2] == 100]
    check(bool(starts) and starts[0][1][3] == 0, "D: the start during the rest accepted (result 0)")
    refused = [d for (t, d) in starts if ev["tumbling_start"] <= t <= ev["tumbling_start"] + 1.0]
    check(bool(refused) and refused[0][3] == 1, f"D: a start while tumbling refused as not at rest ({refused[:1]})")
    commits = [(t, d) for (t, d) in cal_resp if d[2] == 103 and d[3] == 0]
    check(bool(commits), "D: commit accepted")
    statuses = [decode(cas_db, 129, d) for (t, d) in cal_resp if d[2] == 101]
    fitted = [st for st in statuses if st["CalState"] in (4, 6, 7)]
    if fitted:
        results["D_fit"] = {k: fitted[-1][k] for k in ("CalCoverage", "CalSampleCount", "CalResidual")}
    flags_d = [(t, decode(cas_db, 1800, d)) for (t, d) in own(frames_d, 1800, 4, 8)]
    before = [f for (t, f) in flags_d if t < ev["client"]]
    after = [f for (t, f) in flags_d if commits and t > commits[0][0] + 1.0]
    check(bool(before) and all(f["Uncalibrated"] == 1 for f in before), "D: uncalibrated before the calibration")
    check(bool(after) and all(f["Uncalibrated"] == 0 for f in after),
          f"D: Uncalibrated clear after the commit ({len(after)} status frames)")
    # GPS: 1121 before and after.
    var = [(t, decode(cas_db, 1121, d)["MagneticVariation"]) for (t, d) in own(frames_d, 1121, 4, 8)]
    v_before = [v for (t, v) in var if t0d + 1.5 <= t < ev["gps"]]
    v_after = [v for (t, v) in var if ev["gps"] + 1.5 <= t <= ev["gps"] + 6.0]
    results["D_declination_before_after"] = [round(v_before[-1], 3) if v_before else None,
                                             round(v_after[-1], 3) if v_after else None]
    check(bool(v_before) and bool(v_after) and abs(v_after[-1] - v_before[-1]) > 5.0,
          f"D: GPS frames moved the declination (1121 {results['D_declination_before_after']})")
    # Random frames on our inputs: output continued with gapless message codes.
    for ident in (311, 1069, 1800):
        seq = [(t, d[3]) for (t, d) in own(frames_d, ident, 4, 8) if t < t0e]
        gaps = [(round(t1 - t0d, 2), c0, c1) for (t_, c0), (t1, c1) in zip(seq, seq[1:]) if c1 != (c0 + 1) % 256]
        check(len(seq) > 10 and not gaps, f"D: ID {ident} gapless over {len(seq)} frames through the random frames"
              + (f" (gaps at s: {gaps[:5]})" if gaps else ""))
    during = [t for (t, d) in own(frames_d, 311, 4, 8) if ev["random"] <= t <= ev["random_end"] + 0.5]
    check(len(during) >= 0.5 * 50 * (ev["random_end"] + 0.5 - ev["random"]),
          f"D: pitch kept flowing during the random frames ({len(during)} frames)")
    node_d_out = open("/tmp/node-d.out").read()
    gps_lines = [line.strip() for line in node_d_out.splitlines() if "CAN GPS input" in line]
    results["D_gps_input"] = gps_lines[-1] if gps_lines else ""
    print("node D: " + results["D_gps_input"])
    tas_lines = [line.strip() for line in node_d_out.splitlines() if "CAN airspeed input" in line]
    results["D_airspeed_input"] = tas_lines[-1] if tas_lines else ""
    print("node D: " + results["D_airspeed_input"])
    tas = re.search(r"(\d+) frames; rejected (\d+) \(length (\d+)", results["D_airspeed_input"])
    check(bool(tas) and int(tas.group(1)) >= 3 and int(tas.group(3)) >= 1,
          f"D: 316 true-airspeed frames taken (3 sent) and a short one counted ({results['D_airspeed_input']})")
    # No node 9 on the bus: the client says so and exits 2.
    t_q = time.time()
    quiet = subprocess.run([a.strapdown, "calibrate", "--can", "vcan0", "--node", "9", "--duration", "2"],
                           capture_output=True, text=True, timeout=60)
    results["D_no_answer_s"] = round(time.time() - t_q, 2)
    check(quiet.returncode == 2 and "no answer from node 9" in quiet.stderr,
          f"D: calibrate --can to a missing node exits 2 with a clear message ({quiet.returncode}: {quiet.stderr.strip()})")
    # ---- E: restart on the committed store --------------------------------------------------
    check(rc_e == 0, f"E: restarted node exited {rc_e}")
    flags_e = [decode(cas_db, 1800, d) for (t, d) in own(frames_d, 1800, 4, 8) if t >= t0e]
    check(bool(flags_e) and all(f["Uncalibrated"] == 0 for f in flags_e),
          f"E: the restarted node loads the new calibration (Uncalibrated clear in {len(flags_e)} status frames)")

    # ---- G: the compass swing over CAN on a simulated compass rose --------------------------------
    log_g = "/tmp/candump-g.log"
    dump = subprocess.Popen(["candump", "-L", "-D", "-r", "16777216", "vcan0"], stdout=open(log_g, "w"),
                            stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    rest_s, turn_s = 9.0, 45.0 / 30.0
    cycle_s = rest_s + turn_s
    # The simulator's headings are true, the rose's lines magnetic: the stops are put on the magnetic
    # lines with the declination the node published at 45 N 10 E in D (1121).
    declination = results["D_declination_before_after"][0] or 0.0
    node_g = subprocess.Popen([a.strapdown, "run", "--sensors", "sim:swing", "--rest-s", str(rest_s), "--swing-rate-deg-s",
                               "30", "--heading-deg", str(declination), "--lat", "45", "--lon", "10", "--can", "vcan0",
                               "--node-id", "4",
                               "--calibration", store, "--duration", str(8 * cycle_s + 8)],
                              stdout=open("/tmp/node-g.out", "w"), stderr=subprocess.STDOUT)
    t0g = time.time()

    def at_g(t):
        delay = t0g + t - time.time()
        if delay > 0:
            time.sleep(delay)

    # The node's heading is valid about 2.8 s after its start and 4.1 s after each stop (the turn
    # gate's rate window and the 2 s hold); its clock starts a little after t0g.
    at_g(3.5)  # still on the 000 line, past the start-up hold-off
    swing = subprocess.Popen([a.strapdown, "swing", "--can", "vcan0", "--node", "4", "--points", "8", "--average-s", "2"],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    ev_g = {}
    for k in range(8):
        at_g(k * cycle_s + 5.0)  # on the line, the gates quiet and held; 2 s averaged before it turns on
        swing.stdin.write("ok\n")
        swing.stdin.flush()
        if k == 0:
            at_g(rest_s + 1.0)  # turning to 045: a point is refused at once
            ev_g["turning_point"] = time.time()
            cansend("080#040D690011940014")  # 105 USHORT2 [45.00 deg, 2.0 s]
    swing_out, _ = swing.communicate(timeout=120)  # closes its standard input
    rc_swing = swing.returncode
    rc_g = node_g.wait(timeout=120)
    time.sleep(0.3)
    dump.terminate()
    dump.wait()
    frames_g = read_log(log_g)
    results["G_swing_output"] = [line for line in swing_out.strip().splitlines() if line.startswith(("heading", "A ", "swing:", "ACCEPTED", "REJECTED", "REFUSED"))]
    print("swing client: " + " | ".join(results["G_swing_output"]))
    check(rc_swing == 0 and "ACCEPTED" in swing_out and "DEVIATION CARD" in swing_out,
          f"G: swing --can exited {rc_swing} (want 0, committed, a deviation card): {swing_out.strip().splitlines()[-3:]}")
    check(rc_g == 0, f"G: node 4 exited {rc_g}")
    # The compass calibrated in D: what the node averaged on each line is within 1 deg of it.
    deviations = [float(line.split("deviation")[1].split()[0]) for line in swing_out.splitlines()
                  if line.startswith("heading") and "deviation" in line]
    results["G_deviation_deg"] = deviations
    check(len(deviations) == 8 and all(abs(d) < 1.0 for d in deviations),
          f"G: the node's heading on each of the 8 lines within 1 deg ({deviations})")
    swing_resp = [(t, d) for (t, i, d) in frames_g if i == 129 and len(d) == 8 and d[0] == 4 and d[1] == 101]
    words = [decode(cas_db, 129, d) for (t, d) in swing_resp]
    check(bool(words) and max(w["SwingPointCount"] for w in words) == 8,
          f"G: the node held 8 swing points ({max((w['SwingPointCount'] for w in words), default=None)})")
    refused_g = [d for (t, d) in swing_resp if d[2] == 105 and ev_g["turning_point"] <= t <= ev_g["turning_point"] + 1.0
                 and d[3] != 0]
    check(bool(refused_g) and refused_g[0][3] == 1, f"G: a swing point while turning refused as not at rest ({refused_g[:1]})")
    commits_g = [d for (t, i, d) in frames_g if i == 129 and len(d) == 8 and d[0] == 4 and d[1] == 100 and d[2] == 103]
    check(bool(commits_g) and commits_g[0][3] == 0, "G: the swing's commit accepted")

    # ---- F: eight nodes on one bus -------------------------------------------------------------
    import many_nodes_vcan  # beside this script; sharing its canmatrix import saves the guest ~15 s
    many_nodes_vcan.phase(a, check, results.setdefault("F_many_nodes", {}), read_log, cas_db, fix_db, vm)

    results["failures"] = failures
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "can_bus_vcan.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(json.dumps({k: results.get(k) for k in ("under_vm", "ids_response_ms", "allocations", "A_worst_error_deg",
                                                   "B_worst_error_deg", "flood_frames_seen", "D_fit",
                                                   "D_declination_before_after")}))
    print(json.dumps({"F_bus_load": results["F_many_nodes"].get("bus_load", {}).get("percent"),
                      "F_ids_response_ms": results["F_many_nodes"].get("ids_response_ms")}))
    print(f"{len(failures)} failed checks" if failures else "all vcan checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
