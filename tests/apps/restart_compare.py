#!/usr/bin/python3
"""Compares two run folders for a restart: bitwise the same series and summary.

Usage: restart_compare.py RUN_A RUN_B

Every dataset of series.h5 (its shape and every bit of every value) and every
root attribute must be equal; summary.json must be equal except for the
timings of the processes (wall_seconds, steps_per_second, mlups, ib_fraction),
which no two runs share. Exit 0 if equal, 1 with the first differences if not.
"""
import json
import sys

import h5py
import numpy as np

TIMINGS = {"wall_seconds", "steps_per_second", "mlups", "ib_fraction"}


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
        attrs = {k: f.attrs[k] for k in f.attrs}
    return out, attrs


def compare(a, b):
    problems = []
    da, aa = datasets(a + "/series.h5")
    db, ab = datasets(b + "/series.h5")
    if set(da) != set(db):
        problems.append(f"datasets differ: {sorted(set(da) ^ set(db))}")
    for name in sorted(set(da) & set(db)):
        x, y = np.asarray(da[name]), np.asarray(db[name])
        if x.shape != y.shape:
            problems.append(f"/{name}: shape {x.shape} vs {y.shape}")
        elif x.tobytes() != y.tobytes():
            diff = np.flatnonzero(x.ravel().view(np.uint8) != y.ravel().view(np.uint8))
            problems.append(f"/{name}: {diff.size} differing bytes")
    if {k: np.asarray(v).tobytes() for k, v in aa.items()} != {k: np.asarray(v).tobytes() for k, v in ab.items()}:
        problems.append(f"root attributes differ: {aa} vs {ab}")
    with open(a + "/summary.json") as f:
        sa = json.load(f)
    with open(b + "/summary.json") as f:
        sb = json.load(f)
    for key in sorted(set(sa) | set(sb)):
        if key in TIMINGS:
            continue
        if sa.get(key) != sb.get(key):
            problems.append(f"summary {key}: {str(sa.get(key))[:80]} vs {str(sb.get(key))[:80]}")
    return problems, len(da)


if __name__ == "__main__":
    problems, n = compare(sys.argv[1], sys.argv[2])
    for p in problems:
        print(p)
    if not problems:
        print(f"identical: {n} datasets of series.h5 and summary.json (timings aside)")
    sys.exit(1 if problems else 0)
