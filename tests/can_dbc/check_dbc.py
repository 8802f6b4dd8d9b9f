#!/usr/bin/python3
"""The DBC files as Debian's python3-canmatrix reads them, against the node's C++ tables.

Checks: both DBC files parse; every value signal's unit is the only one of its kind in its frame
(multiplexed frames: among the signals present together);
CANaerospace data frames document their data types and non-zero service codes (VAL_); the C++
tables (generated from the DBC by tools/dbc_codegen, dumped by can_table_dump) equal the DBC message by message and signal by signal;
canmatrix decodes the frames our codec encoded to the values we meant; the example frames of the
reference decode as stated. Usage: check_dbc.py DUMP_PROGRAM DBC_DIR
"""
import json
import subprocess
import sys

import canmatrix
import canmatrix.formats

failures = []


def check(condition, what):
    if not condition:
        failures.append(what)


def load(path):
    db = canmatrix.formats.loadp_flat(path)
    check(db is not None and len(db.frames) > 0, f"{path}: canmatrix read no frames")
    return db


def canmatrix_start(sig):
    # canmatrix keeps Motorola start bits in its own numbering; this is its mapping from DBC's.
    s = sig["start_bit"]
    return s if sig["order"] == "little" else 8 * (s // 8) + (7 - s % 8)


def main():
    dump, dbc_dir = sys.argv[1], sys.argv[2]
    tables = json.loads(subprocess.run([dump], check=True, capture_output=True, text=True).stdout)
    files = {"canaerospace": f"{dbc_dir}/strapdown-canaerospace.dbc", "canfix": f"{dbc_dir}/strapdown-canfix.dbc"}
    for profile, path in files.items():
        db = load(path)
        frames = {f.arbitration_id.id: f for f in db.frames}
        check(sorted(frames) == sorted(m["id"] for m in tables[profile]),
              f"{profile}: DBC IDs {sorted(frames)} != table IDs {sorted(m['id'] for m in tables[profile])}")
        for f in db.frames:
            # Signals seen together: the plain ones, plus those of one multiplexor value at a time.
            muxes = {s.multiplex for s in f.signals if isinstance(s.multiplex, int)} or {None}
            for mux in muxes:
                units = [s.unit for s in f.signals if s.unit and s.multiplex in (None, "Multiplexor", mux)]
                for u in set(units):
                    check(units.count(u) == 1, f"{path} {f.name}: unit '{u}' on {units.count(u)} signals")
        for m in tables[profile]:
            f = frames.get(m["id"])
            if f is None:
                continue
            where = f"{profile} {m['id']} {m['name']}"
            check(f.name == m["name"], f"{where}: DBC name {f.name}")
            check(f.size == m["dlc"], f"{where}: DBC DLC {f.size} != {m['dlc']}")
            check(int(f.cycle_time or 0) == m["cycle_ms"], f"{where}: GenMsgCycleTime {f.cycle_time} != {m['cycle_ms']}")
            check([s.name for s in f.signals] == [s["name"] for s in m["signals"]],
                  f"{where}: signals {[s.name for s in f.signals]} != {[s['name'] for s in m['signals']]}")
            for want in m["signals"]:
                s = f.signal_by_name(want["name"])
                if s is None:
                    continue
                w = f"{where}.{want['name']}"
                check(s.start_bit == canmatrix_start(want), f"{w}: start bit {s.start_bit} != {canmatrix_start(want)}")
                check(s.size == want["length"], f"{w}: length {s.size}")
                check(s.is_little_endian == (want["order"] == "little"), f"{w}: byte order")
                check(bool(s.is_float) == (want["type"] == "float32"), f"{w}: float")
                check(bool(s.is_signed) == (want["type"] in ("signed", "float32")), f"{w}: signedness")
                for k in ("factor", "offset", "min", "max"):
                    check(abs(float(getattr(s, k)) - want[k]) < 1e-9, f"{w}: {k} {getattr(s, k)} != {want[k]}")
                check(s.unit == want["unit"], f"{w}: unit '{s.unit}' != '{want['unit']}'")
                mux = None if want["mux"] == -1 else "Multiplexor" if want["mux"] == -2 else want["mux"]
                check(s.multiplex == mux, f"{w}: multiplex {s.multiplex} != {mux}")
            # canmatrix decodes our encoding to what we meant.
            decoded = f.decode(bytes.fromhex(m["frame"]))
            for want in m["signals"]:
                if not want["present"]:
                    continue
                got = decoded.get(want["name"])
                check(got is not None, f"{where}: canmatrix did not decode {want['name']}")
                if got is not None:
                    value = float(got.phys_value)
                    tol = abs(want["value"]) * 1e-6 + 1e-9
                    check(abs(value - want["value"]) <= tol, f"{where}.{want['name']}: canmatrix {value} != ours {want['value']}")
            if profile == "canaerospace" and m["cycle_ms"] and f.signal_by_name("DataType"):
                codes = f.signal_by_name("ServiceCode").values
                check(0 in codes, f"{where}: ServiceCode 0 undocumented")
                if any(s["unit"] in ("deg", "deg/s", "g") for s in m["signals"]):
                    check(all(c in codes for c in range(1, 10)), f"{where}: non-zero service codes undocumented")
                check(2 in f.signal_by_name("DataType").values, f"{where}: DataType VAL_ missing")
    # The reference's example frames.
    cas = load(files["canaerospace"]).frame_by_id(canmatrix.ArbitrationId(311))
    d = cas.decode(bytes.fromhex("0102000740B00000"))
    got = {k: float(v.phys_value) for k, v in d.items()}
    check(got == {"NodeId": 1, "DataType": 2, "ServiceCode": 0, "MessageCode": 7, "BodyPitchAngle": 5.5},
          f"CANaerospace example decodes as {got}")
    fix = load(files["canfix"]).frame_by_id(canmatrix.ArbitrationId(384))
    d = fix.decode(bytes.fromhex("8100022EFB"))
    check(float(d["NodeId"].phys_value) == 129 and float(d["Quality"].phys_value) == 1
          and abs(float(d["PitchAngle"].phys_value) + 12.34) < 1e-9, "CAN-FIX example decodes wrongly")
    # CAN-FIX true airspeed (received, 0x18D): node 48, index 0, status good, 146.8 kn (UINT 0.1 kn,
    # little-endian), as tests/can_airspeed_input encodes it; and its Max (meta 2).
    tas = load(files["canfix"]).frame_by_id(canmatrix.ArbitrationId(397))
    d = tas.decode(bytes.fromhex("300000BC05"))
    got = {k: round(float(v.phys_value), 6) for k, v in d.items()}
    check(got == {"NodeId": 48, "Index": 0, "Annunciate": 0, "Quality": 0, "Failure": 0, "Meta": 0, "TrueAirspeed": 146.8},
          f"CAN-FIX true airspeed decodes as {got}")
    d = tas.decode(bytes.fromhex("300020BC05"))
    check(float(d["Meta"].phys_value) == 2, "CAN-FIX true airspeed: Meta")
    # Calibration over CAN: the status word of a calibration response (state committing, 30 %,
    # 120 samples, 0.3 mG, as the node sent it), and the service codes and states documented.
    resp = load(files["canaerospace"]).frame_by_id(canmatrix.ArbitrationId(129))
    d = resp.decode(bytes.fromhex("0164650063C3C003"))
    got = {k: round(float(v.phys_value), 6) for k, v in d.items()}
    check(got == {"NodeId": 1, "DataType": 100, "ServiceCode": 101, "MessageCode": 0, "CalState": 6,
                  "CalCoverage": 30, "CalSampleCount": 120, "CalResidual": 0.3},
          f"calibration status response decodes as {got}")
    req = load(files["canaerospace"]).frame_by_id(canmatrix.ArbitrationId(128))
    d = req.decode(bytes.fromhex("010A640002000000"))  # canmatrix wants the DBC length
    check(float(d["CalMethod"].phys_value) == 2, "calibration start request: CalMethod")
    # The compass swing: a swing point request (270.00 deg, 5.0 s averaged) and the swing word of
    # its response (state 9 swing, 5 points, the last at 123.45 deg, spread 0.35 deg).
    d = req.decode(bytes.fromhex("010D690069780032"))
    check(abs(float(d["SwingHeading"].phys_value) - 270.0) < 1e-9 and abs(float(d["SwingAverageTime"].phys_value) - 5.0) < 1e-9,
          f"swing point request decodes as {({k: float(v.phys_value) for k, v in d.items()})}")
    d = resp.decode(bytes.fromhex("01656900914C0E47"))
    got = {k: round(float(v.phys_value), 6) for k, v in d.items()}
    check(got == {"NodeId": 1, "DataType": 101, "ServiceCode": 105, "MessageCode": 0, "SwingState": 9,
                  "SwingPointCount": 5, "SwingIndicated": 123.45, "SwingSpread": 0.35},
          f"swing status response decodes as {got}")
    for frame in (req, resp):
        codes = frame.signal_by_name("ServiceCode").values
        check(all(c in codes for c in (0, 5, 100, 101, 102, 103, 104, 105, 106)), f"{frame.name}: service codes undocumented")
    for name in ("CalState", "SwingState"):
        states = resp.signal_by_name(name).values
        check(sorted(states) == list(range(11)), f"{name} VAL_ {sorted(states)}")
    check(sorted(req.signal_by_name("CalMethod").values) == [1, 2, 3, 5, 6], "CalMethod VAL_")
    check(101 in resp.signal_by_name("DataType").values, "SWINGSTATUS data type undocumented")
    if failures:
        print("\n".join(["FAIL " + f for f in failures]))
        return 1
    n = sum(len(m["signals"]) for p in tables.values() for m in p)
    print(f"DBC files and C++ tables agree: {sum(len(p) for p in tables.values())} messages, {n} signals; "
          "units unique per frame; example frames decode")
    return 0


if __name__ == "__main__":
    sys.exit(main())
