#!/usr/bin/python3
"""SIGTERM and SIGINT stop a run cleanly, for both solvers.

Usage: test_signal.py VPUMP_LBM VPUMP_SPECTRAL INI SCRATCH

Asserted: the exit status is 128 + the signal; summary.json says
"interrupted", names the signal and the time reached; series.h5 is readable,
its /time increases strictly and ends within one sample interval of that
time; fields/ holds the interrupted state and a .pvd that lists it.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

lbm, spectral, ini, scratch = sys.argv[1:5]
common = ["--set", "domain.cells=128 32", "--set", "time.t_end=1000", "--set", "output.field_interval=0", "--quiet"]
for exe, sig in ((lbm, signal.SIGTERM), (spectral, signal.SIGINT)):
    out = os.path.join(scratch, os.path.basename(exe))
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.Popen([exe, ini, *common, "--out", out], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not os.path.exists(os.path.join(out, "series.h5")) and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)  # some steps beyond the start
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 128 + sig, (exe, p.returncode, err)
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    assert s["status"] == "interrupted" and s["signal"] == sig.name, s
    assert 0 < s["t_stopped"] < 1000 and s["steps"] > 0, s
    with h5py.File(os.path.join(out, "series.h5"), "r") as f:
        t = f["time"][:]
        q = f["flux"][:]
    assert len(t) == len(q) >= 2 and np.all(np.diff(t) > 0), (len(t), len(q))
    assert abs(t[-1] - s["t_stopped"]) <= 0.001 + 1e-9, (t[-1], s["t_stopped"])
    pvd = open(os.path.join(out, "fields", "tank2d.pvd")).read()
    assert "interrupted" in pvd, pvd
print("signals: ok")
