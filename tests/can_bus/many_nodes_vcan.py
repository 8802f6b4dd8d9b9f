#!/usr/bin/python3
"""Scale of the bus (issue 13 item 5): eight nodes on one vcan0 at their default rates.

Nodes 1-5 CANaerospace, 6-8 CAN-FIX, `run --sensors sim:static` for 30 s each, all at once, the
bus recorded by `candump -L -d -r 16777216` (a large receive buffer; -d reports its own drops).
Checks:
  - no frame lost: per node, the periodic frames on the bus equal the node's own "frames sent"
    count, none dropped; CANaerospace message codes count up without a gap per (ID, node);
    candump reports no drop; per (ID, node) (CAN-FIX status: per type too) the count is within
    tolerance of 30 s / the DBC cycle time;
  - every node answers its identification (CANaerospace IDS on 128 -> 129 byte 0 = node;
    CAN-FIX control code 0 from node 145 on 1905 -> 1760 + node, [0, 145, ...]) and no other
    node answers it;
  - the bus load of the real frame mix over the window where all eight run: bits per frame
    47 + 8*DLC nominal, the frame's actual stuff bits (computed from its bits and CRC), and the
    worst-case bound, for 125k / 250k / 500k / 1M; below 80 % at 500 kbit/s (worst case);
  - the frame rate on the bus is the sum of the nodes' tables (5 x 327 + 3 x 147 frames/s).

Runs as the last phase of can_bus_vcan.py (one guest boot, canmatrix imported once), or alone:
  tools/vcan-vm.sh -- python3 tests/can_bus/many_nodes_vcan.py --strapdown build/bin/strapdown \
      --dbc-dir dbc --out /tmp
"""
import argparse
import json
import os
import random
import re
import subprocess
import sys
import time

CAS_NODES = (1, 2, 3, 4, 5)
FIX_NODES = (6, 7, 8)
DURATION_S = 30
REQUESTER = 145          # the CAN-FIX node we pretend to be: its channel is 1760 + 145 = 0x771
FIX_NODE_SPECIFIC = 1760
FIX_STATUS_TYPES = {0: 5, 5: 7, 6: 7, 7: 7, 256: 7, 257: 7, 258: 7}   # node status type -> DLC
BITRATES = (125000, 250000, 500000, 1000000)

# ---- bits on the wire (classic CAN, 11-bit ID, data frame) -------------------------------------
CRC15_POLY = 0x4599


def _crc15_bits(crc, value, nbits):
    for k in range(nbits - 1, -1, -1):
        bit = (value >> k) & 1
        top = (crc >> 14) & 1
        crc = (crc << 1) & 0x7FFF
        if bit ^ top:
            crc ^= CRC15_POLY
    return crc


_CRC15_TABLE = [_crc15_bits(0, i, 8) for i in range(256)]


_HEADERS = {}


def _header(ident, dlc):
    """SOF 0, ID 11, RTR 0, IDE 0, r0 0, DLC 4 = 19 bits: as text, and the CRC register after them."""
    h = _HEADERS.get((ident, dlc))
    if h is None:
        value = (ident << 7) | dlc
        h = _HEADERS[(ident, dlc)] = (format(value, "019b"), _crc15_bits(0, value, 19))
    return h


def crc15(ident, data):
    """CRC-15 over SOF, ID, RTR, IDE, r0, DLC and the data (ISO 11898-1): the header bitwise,
    the data bytewise through a table (checked against the bitwise form by self_test)."""
    crc = _header(ident, len(data))[1]
    for b in data:
        crc = ((crc << 8) & 0x7FFF) ^ _CRC15_TABLE[((crc >> 7) ^ b) & 0xFF]
    return crc


def crc15_bitwise(ident, data):
    value = (ident << 7) | len(data)
    nbits = 19
    for b in data:
        value = (value << 8) | b
        nbits += 8
    return _crc15_bits(0, value, nbits)


def stuffable_bits(ident, data):
    """SOF .. end of the CRC sequence as a '0'/'1' string: the 34 + 8*DLC bits stuffing covers."""
    body = format(int.from_bytes(data, "big"), f"0{8 * len(data)}b") if data else ""
    return _header(ident, len(data))[0] + body + format(crc15(ident, data), "015b")


_RUNS = re.compile(r"0{4,}|1{4,}")


def stuff_bit_count(bits):
    """Stuff bits for a bit string: after five equal bits the transmitter inserts the complement,
    which counts toward the next run. Run by run: a run of L (plus a stuff bit carried into it)
    gets L // 5 stuff bits; when it ends exactly on one, that stuff bit (the opposite value) joins
    the next run. Only runs of four or more can reach five, so only they are visited (a carry
    counts only into the run right after)."""
    end = -1
    carry = 0
    count = 0
    for m in _RUNS.finditer(bits):
        n = m.end() - m.start() + (carry if m.start() == end else 0)
        count += n // 5
        carry = 1 if n % 5 == 0 else 0
        end = m.end()
    return count


def stuff_bitwise(bits):
    """The reference: insert the stuff bits one by one."""
    out = []
    last, run = None, 0
    for b in bits:
        out.append(b)
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            s = "1" if b == "0" else "0"
            out.append(s)
            last, run = s, 1
    return "".join(out)


def destuff(bits):
    out = []
    last, run, i = None, 0, 0
    while i < len(bits):
        b = bits[i]
        out.append(b)
        run = run + 1 if b == last else 1
        last = b
        i += 1
        if run == 5 and i < len(bits):
            last, run = bits[i], 1  # the stuff bit: dropped, but it starts the next run
            i += 1
    return "".join(out)


def bits_nominal(dlc):
    return 47 + 8 * dlc


def bits_worst(dlc):
    return bits_nominal(dlc) + (34 + 8 * dlc - 1) // 4


def self_test(check):
    """The bit counting, against the bitwise references, so a wrong figure fails here."""
    rng = random.Random(13)
    frames = [(0, bytes(8)), (0x7FF, b"\xff" * 8), (0x555, b"\x55" * 8), (0, b""), (0x7C0, b"\x00\xf0")]
    frames += [(rng.randrange(2048), bytes(rng.randrange(256) for _ in range(rng.randrange(9)))) for _ in range(2000)]
    bad = []
    for ident, data in frames:
        bits = stuffable_bits(ident, data)
        stuffed = stuff_bitwise(bits)
        n = stuff_bit_count(bits)
        if (crc15(ident, data) != crc15_bitwise(ident, data) or len(bits) != 34 + 8 * len(data)
                or len(stuffed) - len(bits) != n or destuff(stuffed) != bits or "000000" in stuffed
                or "111111" in stuffed or not 0 <= n <= bits_worst(len(data)) - bits_nominal(len(data))):
            bad.append((hex(ident), data.hex()))
    check(not bad, f"bus: stuff-bit count of {len(frames)} frames (random and extreme) matches bit-by-bit "
                   f"stuffing, destuffs back, stays within the worst-case bound ({bad[:3]})")
    # The CRC: a message followed by its CRC divides by the generator (remainder 0).
    ok = all(_crc15_bits(crc15_bitwise(i, d), crc15_bitwise(i, d), 15) == 0 for i, d in frames[:50])
    check(ok, "bus: CRC-15 of a frame followed by the CRC leaves remainder 0")
    # Zeros: ID 0, DLC 8, all-zero data is the classic heavy-stuffing frame.
    zeros = stuff_bit_count(stuffable_bits(0, bytes(8)))
    check(zeros >= 15, f"bus: ID 0 with eight zero bytes gets {zeros} stuff bits (>= 15, one per five zeros)")


# ---- the run ------------------------------------------------------------------------------------
def periodic_messages(db):
    # The body rates (CANaerospace 303-305, CAN-FIX 1024-1026) are sent only by a node with a rate
    # gyro; these nodes have none.
    gyro_only = {303, 304, 305, 1024, 1025, 1026}
    return [(m.arbitration_id.id, int(m.cycle_time), m.size) for m in db.frames
            if int(m.cycle_time or 0) > 0 and m.arbitration_id.id not in gyro_only]


def phase(a, check, results, read_log, cas_db, fix_db, vm):
    """Eight nodes, one bus. `results` is filled with the figures (JSON-able)."""
    self_test(check)
    # In the guest eight nodes share one emulated CPU (each ~11 % of it): with the host busy
    # 150-220 of each node's 3000 frames came late, publish ticks were missed and a stream fell
    # 8 % short of its node's time on the bus (on a quiet host: 12-24 late, within a frame;
    # measured 2026-12-16). Natively frames are not late. The loss checks
    # (frames sent = frames on the bus, gapless message codes) are exact either way.
    tol = 0.15 if vm else 0.02
    cas_periodic = periodic_messages(cas_db)
    fix_params = [(i, c, s) for (i, c, s) in periodic_messages(fix_db) if i < FIX_NODE_SPECIFIC]
    status_cycle_ms = [c for (i, c, s) in periodic_messages(fix_db) if i == FIX_NODE_SPECIFIC + 1][0]
    log = "/tmp/candump-many.log"
    dump = subprocess.Popen(["candump", "-L", "-d", "-D", "-r", "16777216", "vcan0"], stdout=open(log, "w"),
                            stderr=subprocess.DEVNULL)
    time.sleep(0.5)
    nodes = {}
    t0 = time.time()
    for n in CAS_NODES + FIX_NODES:
        profile = "canaerospace" if n in CAS_NODES else "canfix"
        nodes[n] = subprocess.Popen([a.strapdown, "run", "--sensors", "sim:static", "--can", "vcan0", "--node-id",
                                     str(n), "--profile", profile, "--duration", str(DURATION_S), "--calibration",
                                     f"/tmp/many-cal-{n}.bin"],
                                    stdout=open(f"/tmp/many-node-{n}.out", "w"), stderr=subprocess.STDOUT)
    started_s = time.time() - t0
    # Identification requests from the 12th second, one node at a time, 0.5 s apart.
    delay = t0 + 12.0 - time.time()
    if delay > 0:
        time.sleep(delay)
    requested = {}
    for n in CAS_NODES + FIX_NODES:
        requested[n] = time.time()
        if n in CAS_NODES:
            subprocess.run(["cansend", "vcan0", f"080#{n:02X}000000"], check=False)
        else:
            subprocess.run(["cansend", "vcan0", f"{FIX_NODE_SPECIFIC + REQUESTER:03X}#00{n:02X}"], check=False)
        time.sleep(0.5)
    rcs = {n: p.wait(timeout=DURATION_S + 120) for n, p in nodes.items()}
    time.sleep(0.3)
    dump.terminate()
    dump.wait()
    frames = read_log(log)
    dump_text = open(log).read()
    outputs = {n: open(f"/tmp/many-node-{n}.out").read() for n in nodes}

    # ---- no frame lost -----------------------------------------------------------------------
    check(all(rc == 0 for rc in rcs.values()), f"bus: all eight nodes exited 0 ({rcs})")
    check("DROPCOUNT" not in dump_text, "bus: candump (16 MiB receive buffer) dropped nothing")
    cas_ids = {i for (i, c, s) in cas_periodic}
    fix_ids = {i for (i, c, s) in fix_params}
    per_node = {n: [] for n in nodes}   # (t, ident, data, key)
    for (t, i, d) in frames:
        if i in cas_ids and len(d) == 8 and d[0] in CAS_NODES:
            per_node[d[0]].append((t, i, d, (i, d[0])))
        elif i in fix_ids and len(d) == 5 and d[0] in FIX_NODES:
            per_node[d[0]].append((t, i, d, (i, d[0])))
        elif i - FIX_NODE_SPECIFIC in FIX_NODES and len(d) >= 3 and d[0] == 6:
            per_node[i - FIX_NODE_SPECIFIC].append((t, i, d, (i, i - FIX_NODE_SPECIFIC, d[1] | (d[2] << 8))))
    summary = {}
    for n, out in outputs.items():
        m = re.search(r"CAN \S+ node (\d+) on vcan0: (\d+) frames sent, (\d+) dropped", out)
        late = re.search(r"strapdown run: (\d+) frames, (\d+) overruns, (\d+) late frames", out)
        cpu = re.search(r"\(([0-9.]+) % of one core\)", out)
        outage = re.search(r"outages: (\d+), longest ([0-9.]+) ms", out)
        sent, dropped = (int(m.group(2)), int(m.group(3))) if m and int(m.group(1)) == n else (-1, -1)
        summary[n] = {"sent": sent, "dropped": dropped, "on_bus": len(per_node[n]),
                      "frames": int(late.group(1)) if late else -1, "late": int(late.group(3)) if late else -1,
                      "cpu_pct": float(cpu.group(1)) if cpu else -1.0,
                      "longest_outage_ms": float(outage.group(2)) if outage else -1.0}
        check(sent > 0 and dropped == 0 and len(per_node[n]) == sent,
              f"bus: node {n}: {len(per_node[n])} periodic frames on the bus = {sent} it sent, {dropped} dropped")
        check("warning" not in out, f"bus: node {n}: no bus-share warning at the default 250 kbit/s, 25 %")
    results["nodes"] = summary
    gaps = {}
    for n in CAS_NODES:
        for ident in sorted(cas_ids):
            codes = [d[3] for (t, i, d, k) in per_node[n] if i == ident]
            bad = sum(1 for c0, c1 in zip(codes, codes[1:]) if c1 != (c0 + 1) % 256)
            if bad or len(codes) < 10:
                gaps[f"{ident}/{n}"] = (len(codes), bad)
    check(not gaps, f"bus: CANaerospace message codes count up without a gap on every (ID, node) "
                    f"({len(CAS_NODES) * len(cas_ids)} streams; {gaps})")
    expected = {}
    for n in CAS_NODES:
        for (i, c, s) in cas_periodic:
            expected[(i, n)] = DURATION_S * 1000.0 / c
    for n in FIX_NODES:
        for (i, c, s) in fix_params:
            expected[(i, n)] = DURATION_S * 1000.0 / c
        for st in FIX_STATUS_TYPES:
            expected[(FIX_NODE_SPECIFIC + n, n, st)] = DURATION_S * 1000.0 / status_cycle_ms
    # The publisher runs on the node's clock: a node that ran its 3000 frames in more than 30 s
    # (late frames re-anchor the schedule) sends for longer, so the expectation is its own span on
    # the bus. The span itself is checked against the 30 s and the late frames.
    counts = {k: 0 for k in expected}
    for n in nodes:
        for (t, i, d, k) in per_node[n]:
            counts[k] = counts.get(k, 0) + 1
    on_bus_s = {n: (max(t for (t, i, d, k) in per_node[n]) - min(t for (t, i, d, k) in per_node[n])) if per_node[n] else 0.0
            for n in nodes}
    for n in nodes:
        summary[n]["span_s"] = round(on_bus_s[n], 3)
    expected = {k: e * on_bus_s[k[1]] / DURATION_S for k, e in expected.items()}
    # A node whose frames mostly came late (the guest's CPU starved by a busy host: 10 % of its
    # frames or more) cannot keep its rates by design (the publisher re-anchors rather than burst);
    # its rates are reported, not judged. The loss checks above and below judge every node.
    starved = sorted(n for n in nodes if summary[n]["late"] < 0 or summary[n]["late"] > 0.1 * max(summary[n]["frames"], 1))
    results["starved_nodes"] = starved
    if starved:
        print(f"note: nodes {starved} had more than 10 % late frames (guest CPU starved): their rates are not judged")
    expected_all = expected
    expected = {k: e for k, e in expected.items() if k[1] not in starved}
    off = {str(k): (counts[k], round(e, 1)) for k, e in expected.items() if abs(counts[k] - e) > max(1.5, tol * e)}
    if not expected:  # every node starved: judge nothing here, but say so
        expected = expected_all
    worst = max(expected, key=lambda k: abs(counts[k] - expected[k]) / max(expected[k], 1e-9))
    results["streams"] = len(expected)
    results["worst_count"] = {"stream": str(worst), "count": counts[worst], "expected": round(expected[worst], 1)}
    check((not off or expected is expected_all and len(starved) == len(nodes)) and len(counts) == len(expected_all),
          f"bus: every one of {len(expected)} (ID, node) streams sent its node's span on the bus / its DBC cycle "
          f"time within {tol * 100:.0f} % or 1.5 frames (worst {worst}: {counts[worst]} vs {expected[worst]:.1f}; "
          f"off: {off})")
    # --duration is time on the node's clock (issue 14): a node ends on time however many of its
    # frames came late; it falls short of 30 s on the bus only by a stall (an outage) at the start
    # or the end of its run, which its summary reports.
    stretch = {n: round(on_bus_s[n] - DURATION_S, 2) for n in nodes}
    longest = {n: summary[n]["longest_outage_ms"] for n in nodes}
    check(all(longest[n] >= 0 and -0.1 - longest[n] / 1000.0 <= stretch[n] <= 0.1 for n in nodes),
          f"bus: each node on the bus for its 30 s (no more than 0.1 s over; short only by its longest outage) "
          f"(over 30 s by {stretch} s; longest outages {longest} ms)")

    # ---- identification -------------------------------------------------------------------
    ids_ms = {}
    for n in CAS_NODES + FIX_NODES:
        if n in CAS_NODES:
            req = [t for (t, i, d) in frames if i == 128 and d == bytes([n, 0, 0, 0])]
            answers = lambda t_, i, d: i == 129 and len(d) == 8 and d[2] == 0 and d[1] == 16  # UCHAR4 IDS
            node_of = lambda i, d: d[0]
        else:
            req = [t for (t, i, d) in frames if i == FIX_NODE_SPECIFIC + REQUESTER and d == bytes([0, n])]
            answers = lambda t_, i, d: (FIX_NODE_SPECIFIC < i < FIX_NODE_SPECIFIC + 256 and len(d) == 8
                                        and d[0] == 0 and d[1] == REQUESTER)
            node_of = lambda i, d: i - FIX_NODE_SPECIFIC
        window = [(t, node_of(i, d)) for (t, i, d) in frames if req and req[0] <= t <= req[0] + 0.45 and answers(t, i, d)]
        ours = [t for (t, who) in window if who == n]
        others = sorted({who for (t, who) in window if who != n})
        ids_ms[n] = round((ours[0] - req[0]) * 1000.0, 2) if ours else None
        check(bool(req) and bool(ours) and not others,
              f"bus: node {n} answered its identification request"
              f"{f' in {ids_ms[n]:.1f} ms' if ours else ''}, no other node did ({others})")
    results["ids_response_ms"] = ids_ms

    # ---- bus load of the real mix ------------------------------------------------------------
    firsts = [min(t for (t, i, d, k) in per_node[n]) for n in nodes if per_node[n]]
    lasts = [max(t for (t, i, d, k) in per_node[n]) for n in nodes if per_node[n]]
    if len(firsts) != len(nodes):
        check(False, "bus: every node on the bus (for the load window)")
        return
    w0, w1 = max(firsts) + 0.5, min(lasts) - 0.5
    span = w1 - w0
    mix = [(i, d) for (t, i, d) in frames if w0 <= t <= w1]
    stuff_cache = {}
    nominal = actual = worst_bits = 0
    for (i, d) in mix:
        key = (i, d)
        s = stuff_cache.get(key)
        if s is None:
            s = stuff_cache[key] = stuff_bit_count(stuffable_bits(i, d))
        nominal += bits_nominal(len(d))
        actual += bits_nominal(len(d)) + s
        worst_bits += bits_worst(len(d))
    fps = len(mix) / span
    table_fps = len(CAS_NODES) * sum(1000.0 / c for (i, c, s) in cas_periodic) + len(FIX_NODES) * (
        sum(1000.0 / c for (i, c, s) in fix_params) + len(FIX_STATUS_TYPES) * 1000.0 / status_cycle_ms)
    # The same mix at the tables' rates (what a node that never runs late sends): nominal and
    # worst case exactly, the actual stuffing as measured per frame.
    table_nominal = len(CAS_NODES) * sum(1000.0 / c * bits_nominal(s) for (i, c, s) in cas_periodic) + len(FIX_NODES) * (
        sum(1000.0 / c * bits_nominal(s) for (i, c, s) in fix_params)
        + sum(1000.0 / status_cycle_ms * bits_nominal(dlc) for dlc in FIX_STATUS_TYPES.values()))
    table_worst = len(CAS_NODES) * sum(1000.0 / c * bits_worst(s) for (i, c, s) in cas_periodic) + len(FIX_NODES) * (
        sum(1000.0 / c * bits_worst(s) for (i, c, s) in fix_params)
        + sum(1000.0 / status_cycle_ms * bits_worst(dlc) for dlc in FIX_STATUS_TYPES.values()))
    table_actual = table_nominal + table_fps * (actual - nominal) / len(mix)
    load = {"window_s": round(span, 2), "frames": len(mix), "frames_per_s": round(fps, 1),
            "table_frames_per_s": round(table_fps, 1),
            "bits_per_frame": {"nominal": round(nominal / len(mix), 2), "actual_stuffed": round(actual / len(mix), 2),
                               "worst_case": round(worst_bits / len(mix), 2)},
            "bits_per_s": {"nominal": round(nominal / span), "actual_stuffed": round(actual / span),
                           "worst_case": round(worst_bits / span)}}
    load["percent"] = {str(r): {"nominal": round(100.0 * nominal / span / r, 1),
                                "actual_stuffed": round(100.0 * actual / span / r, 1),
                                "worst_case": round(100.0 * worst_bits / span / r, 1)} for r in BITRATES}
    load["percent_at_table_rates"] = {str(r): {"nominal": round(100.0 * table_nominal / r, 1),
                                               "actual_stuffed": round(100.0 * table_actual / r, 1),
                                               "worst_case": round(100.0 * table_worst / r, 1)} for r in BITRATES}
    results["bus_load"] = load
    print(f"bus load, {len(nodes)} nodes ({len(CAS_NODES)} CANaerospace, {len(FIX_NODES)} CAN-FIX), "
          f"{len(mix)} frames in {span:.1f} s = {fps:.0f} frames/s (tables: {table_fps:.0f}); bits per frame "
          f"nominal {nominal / len(mix):.2f}, actual stuffed {actual / len(mix):.2f}, worst case "
          f"{worst_bits / len(mix):.2f}")
    print(f"{'bit rate':>10} {'measured: nominal':>18} {'actual':>8} {'worst':>8}   {'at table rates: nominal':>24} "
          f"{'actual':>8} {'worst':>8}")
    for r in BITRATES:
        p, q = load["percent"][str(r)], load["percent_at_table_rates"][str(r)]
        print(f"{r // 1000:>7} k  {p['nominal']:>17.1f}% {p['actual_stuffed']:>7.1f}% {p['worst_case']:>7.1f}%   "
              f"{q['nominal']:>23.1f}% {q['actual_stuffed']:>7.1f}% {q['worst_case']:>7.1f}%")
    check(bool(starved) or abs(fps - table_fps) <= tol * table_fps,
          f"bus: {fps:.0f} frames/s on the bus = the nodes' tables' {table_fps:.0f} frames/s"
          + (f" (not judged: nodes {starved} starved of CPU)" if starved else ""))
    check(nominal < actual <= worst_bits, "bus: actual stuffed bits between the nominal and the worst case")
    check(max(load["percent"]["500000"]["worst_case"], load["percent_at_table_rates"]["500000"]["worst_case"]) < 80.0,
          f"bus: eight nodes take {load['percent']['500000']['worst_case']} % of 500 kbit/s (worst case; "
          f"{load['percent_at_table_rates']['500000']['worst_case']} % at the tables' rates) < 80 %")
    results["started_s"] = round(started_s, 2)


def main():
    import canmatrix.formats
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from can_bus_vcan import read_log, under_vm
    p = argparse.ArgumentParser()
    p.add_argument("--strapdown", required=True)
    p.add_argument("--dbc-dir", required=True)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    failures = []

    def check(ok, what):
        print(("ok   " if ok else "FAIL ") + what, flush=True)
        if not ok:
            failures.append(what)

    results = {}
    cas_db = canmatrix.formats.loadp_flat(f"{a.dbc_dir}/strapdown-canaerospace.dbc")
    fix_db = canmatrix.formats.loadp_flat(f"{a.dbc_dir}/strapdown-canfix.dbc")
    phase(a, check, results, read_log, cas_db, fix_db, under_vm())
    results["failures"] = failures
    with open(os.path.join(a.out, "many_nodes_vcan.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(f"{len(failures)} failed checks" if failures else "all many-node checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
