#!/usr/bin/python3
"""Grid convergence of the coupled tank2d flow where the problem is well posed
(a = 0.25 cm: the tube stays open, its narrowest opening about 11 h at
512x128), on 128x32, 256x64 and 512x128 over [0, 0.5] s at 2.15 Hz: both
solvers (the LBM in acoustic scaling, the spectral solver at dt ~ h) converge
in Q(t) at an observed order near 1, and the LBM-spectral gap shrinks under
refinement. A coupling that loses its convergence (a marker velocity at the
wrong time, a spreading error, a unit slip) fails here. Also: diffusive
scaling keeps tau across grids with dt ~ h^2.
Usage: test_convergence.py VPUMP_LBM VPUMP_SPECTRAL INI SCRATCH"""
import json
import math
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

lbm, spectral, ini, scratch = sys.argv[1:5]
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)
GRIDS = (128, 256, 512)
T = np.linspace(0.0, 0.5, 501)
common = ["--set", "pump.frequency=2.15", "--set", "pump.amplitude=0.25", "--set", "time.t_end=0.5",
          "--set", "diagnostics.sections=0", "--threads", "1", "--quiet"]


def run(solver, n):
    out = os.path.join(scratch, f"{solver}_{n}")
    cmd = [lbm if solver == "lbm" else spectral, ini, "--set", f"domain.cells={n} {n // 4}", *common, "--out", out]
    if solver == "spectral":
        cmd += ["--set", f"time.dt={0.0005 * 512 / n:.10g}"]
    p = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, (cmd, p.stderr)
    with h5py.File(os.path.join(out, "series.h5"), "r") as f:
        return np.interp(T, f["time"][:], f["flux"][:])


def rms(v):
    return float(np.sqrt(np.mean(v ** 2)))


cases = [(s, n) for n in reversed(GRIDS) for s in ("lbm", "spectral")]
with ThreadPoolExecutor(max_workers=2) as pool:
    q = dict(zip(cases, pool.map(lambda c: run(*c), cases)))

for solver in ("lbm", "spectral"):
    scale = rms(q[(solver, GRIDS[-1])])
    d = [rms(q[(solver, GRIDS[k + 1])] - q[(solver, GRIDS[k])]) / scale for k in range(2)]
    order = math.log2(d[0] / d[1])
    print(f"{solver}: RMS change of Q(t) per halving of h {d[0]:.3f}, {d[1]:.3f}; observed order {order:.2f}")
    # measured: LBM 1.04, spectral 1.08 (2026-12-21)
    assert 0.7 < order < 1.6, (solver, d, order)
gap = [rms(q[("lbm", n)] - q[("spectral", n)]) / rms(q[("spectral", n)]) for n in GRIDS]
print("LBM - spectral, RMS relative: " + ", ".join(f"{n}x{n // 4} {g:.3f}" for n, g in zip(GRIDS, gap)))
# measured: 0.155, 0.074, 0.048
assert gap[2] < gap[1] < gap[0] and math.log2(gap[0] / gap[1]) > 0.7, gap

# Diffusive scaling: the reference grid's tau on every grid, dt ~ h^2, so Ma ~ h.
summaries = {}
for n in (256, 512):
    out = os.path.join(scratch, f"diffusive_{n}")
    p = subprocess.run([lbm, ini, "--set", f"domain.cells={n} {n // 4}", "--set", "lbm.scaling=diffusive",
                        "--set", "time.t_end=0.002", "--set", "diagnostics.sections=0", "--quiet", "--out", out],
                       stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, p.stderr
    with open(os.path.join(out, "summary.json")) as f:
        summaries[n] = json.load(f)
assert abs(summaries[256]["tau"] - summaries[512]["tau"]) < 1e-14, summaries
assert abs(summaries[256]["dt"] / summaries[512]["dt"] - 4.0) < 1e-12, summaries
assert summaries[512]["scaling"] == "diffusive"
print(f"diffusive scaling: tau {summaries[512]['tau']:.6f} on both grids, dt ratio "
      f"{summaries[256]['dt'] / summaries[512]['dt']:.12g}")
print("convergence: ok")
