#!/usr/bin/env python3
"""Reads idtool's firmware files with the parsers users have and prints what they read as JSON.

- ArduPilot `.parm`: pymavlink's parameter-file reader, `pymavlink.mavparm.MAVParmDict.load`
  (the one MAVProxy's `param load` uses). Tested with pymavlink 2.4.50 (`pip install pymavlink==2.4.50`).
- PX4 QGC `.params`: the QGroundControl file format (`# Vehicle-Id Component-Id Name Value Type`,
  tab-separated, MAV_PARAM_TYPE 1..10), checked row by row as QGC's ParameterManager reads it:
  five tab-separated fields, integer vehicle and component ids, a name of at most 16
  characters, a number, a known type. mavparm does not read this format (it takes NAME VALUE).

Usage: firmware_files_check.py [--parm FILE] [--qgc FILE]. Exit 1 on any line either rejects.
"""
import contextlib
import io
import json
import sys


def read_parm(path):
    from pymavlink import mavparm

    d = mavparm.MAVParmDict()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        ok = d.load(path)
    text = out.getvalue()
    if not ok or "Invalid line" in text:
        raise SystemExit(f"mavparm rejected {path}: {text.strip()}")
    return {k: float(v) for k, v in d.items()}


def read_qgc(path):
    values = {}
    with open(path) as f:
        lines = f.read().splitlines()
    if not any(l.startswith("# Vehicle-Id Component-Id Name Value Type") for l in lines):
        raise SystemExit(f"{path}: no QGC header line")
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        fields = line.split("\t")
        if len(fields) != 5:
            raise SystemExit(f"{path}:{n}: expected 5 tab-separated fields, found {len(fields)}")
        vid, cid, name, value, ptype = fields
        int(vid), int(cid)
        if not (1 <= len(name) <= 16):
            raise SystemExit(f"{path}:{n}: name '{name}' longer than 16 characters")
        if int(ptype) not in range(1, 11):
            raise SystemExit(f"{path}:{n}: unknown MAV_PARAM_TYPE {ptype}")
        values[name] = float(value) if int(ptype) in (9, 10) else int(value)
    return values


def main(argv):
    out = {}
    args = iter(argv)
    for a in args:
        if a == "--parm":
            out["parm"] = read_parm(next(args))
        elif a == "--qgc":
            out["qgc"] = read_qgc(next(args))
        else:
            raise SystemExit(f"unknown argument {a}")
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
