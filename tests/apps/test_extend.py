#!/usr/bin/python3
"""A restart that extends a run (a later time.t_end) equals one long run bit for bit.

Usage: test_extend.py VPUMP_LBM VPUMP_SPECTRAL TANK2D_INI LOOP3D_INI SCRATCH

For each case: a run to T1 with a checkpoint at its last step, restarted with
--set time.t_end=T2 and --restart RUN/checkpoint.h5, against an uninterrupted
run to T2. Asserted: every dataset and root attribute of series.h5 and
summary.json (timings aside, restart_compare.py), config.resolved.ini, and the
last checkpoint (every array and value but the timings) are the same. The
cases: tank2d on both solvers with T1 on the sample grid and off it (the short
run's last step then takes a sample and a guard check of its own, which the
long run does not), with loop windows that start before and after T1; loop3d
on the LBM, also off the sample grid (its volume figures come from the
samples). Then a second restart of the completed extended run at the same
t_end still equals the long run, and an earlier time.t_end is refused: exit 2,
one line naming time.t_end, nothing changed. An extension killed with SIGKILL
and restarted equals the long run. Early in a run (T2 = 1.5 T1, the long
run's last checkpoint also at T1's last step), the short run's checkpoint
records as "unforced." the rows and maxima the long run has there, which its
last step's own sample and check changed.
"""
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from restart_compare import compare  # noqa: E402

lbm, spectral, tank, loop, scratch = sys.argv[1:6]
TIMINGS = {"run.wall_seconds", "run.loop_seconds", "run.ib_seconds"}
# dt = 1/4096 s and 1/1024 s: the step counts of T1 and T2 are exact, so a checkpoint falls on T1's last step.
TANK = ["--set", "domain.cells=128 32", "--set", "pump.frequency=5", "--set", "time.dt=0.000244140625",
        "--set", "diagnostics.sections=8", "--set", "output.field_interval=0.5"]
LOOP = ["--set", "domain.cells=16 64 32", "--set", "pump.frequency=6", "--set", "time.dt=0.0009765625",
        "--set", "output.field_interval=0"]
OFF = 2 / 4096  # two steps past T1: 4098 steps, off the 4-step sample grid and the 10-step check grid


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900)


def fresh(name):
    path = os.path.join(scratch, name)
    shutil.rmtree(path, ignore_errors=True)
    return path


def checkpoint(path):
    """Every dataset and attribute of a checkpoint, the timings aside."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for k, v in obj.attrs.items():
                out[f"{name}@{k}"] = np.asarray(v).tobytes()
            if isinstance(obj, h5py.Dataset):
                out[name] = np.asarray(obj[()]).tobytes()
        for k, v in f.attrs.items():
            out[f"@{k}"] = np.asarray(v).tobytes()
        f.visititems(visit)
    return {k: v for k, v in out.items() if not any(t in k for t in TIMINGS)}


def checkpoint_step(path):
    with h5py.File(path, "r") as f:
        return int(f.attrs["step"])


def steps_of(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)["steps"]


def digest(folder):
    h = hashlib.sha256()
    for name in sorted(os.listdir(folder)):
        p = os.path.join(folder, name)
        if os.path.isfile(p):
            h.update(name.encode())
            with open(p, "rb") as f:
                h.update(f.read())
    return h.hexdigest()


def same_runs(name, ref, cut):
    problems, n = compare(ref, cut)
    assert not problems, (name, problems)
    with open(os.path.join(ref, "config.resolved.ini")) as a, open(os.path.join(cut, "config.resolved.ini")) as b:
        assert a.read() == b.read(), f"{name}: config.resolved.ini differs"
    fa, fb = os.path.join(ref, "fields"), os.path.join(cut, "fields")
    if os.path.isdir(fa) or os.path.isdir(fb):
        assert sorted(os.listdir(fa)) == sorted(os.listdir(fb)), f"{name}: the field dumps differ"
        for f in os.listdir(fa):
            with open(os.path.join(fa, f), "rb") as a, open(os.path.join(fb, f), "rb") as b:
                assert a.read() == b.read(), f"{name}: fields/{f} differs"
    ca, cb = checkpoint(os.path.join(ref, "checkpoint.h5")), checkpoint(os.path.join(cut, "checkpoint.h5"))
    differ = sorted(k for k in set(ca) | set(cb) if ca.get(k) != cb.get(k))
    assert not differ, (name, "checkpoint differs", differ[:10])
    return n


def case(name, exe, ini, sets, t1, t2, every):
    ref, cut = fresh(name + "_long"), fresh(name + "_cut")
    sets = [*sets, "--set", f"output.checkpoint_interval={every!r}"]
    long = [exe, ini, *sets, "--set", f"time.t_end={t2!r}", "--quiet"]
    r = run([*long, "--out", ref])
    assert r.returncode == 0, (name, r.stderr)
    r = run([exe, ini, *sets, "--set", f"time.t_end={t1!r}", "--quiet", "--out", cut])
    assert r.returncode == 0, (name, r.stderr)
    ckpt = os.path.join(cut, "checkpoint.h5")
    assert checkpoint_step(ckpt) == steps_of(cut), f"{name}: no checkpoint at the short run's last step"
    r = run([*long, "--restart", ckpt])
    assert r.returncode == 0, (name, "extended", r.stderr)
    n = same_runs(name, ref, cut)
    # The completed extended run restarted at its own t_end: still the long run.
    r = run([*long, "--restart", ckpt])
    assert r.returncode == 0, (name, "restarted again", r.stderr)
    same_runs(name, ref, cut)
    # An earlier t_end than the checkpoint's is refused, and the folder is left as it was.
    before = digest(cut)
    r = run([exe, ini, *sets, "--set", f"time.t_end={t1!r}", "--quiet", "--restart", ckpt])
    assert r.returncode == 2, (name, "earlier t_end", r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "time.t_end" in lines[0] and "or later" in lines[0], (name, r.stderr)
    assert digest(cut) == before, f"{name}: a refused restart changed the run folder"
    print(f"{name}: T1 = {t1:g} s extended to T2 = {t2:g} s, {n} datasets, the summary, config.resolved.ini "
          f"and the checkpoint bitwise equal; refused: {lines[0][:120]}")


def killed_extension(name, exe, ini, sets, t1, t2, every):
    """An extension killed (SIGKILL) after its first checkpoints, restarted at the new t_end, equals the long run."""
    ref, cut = os.path.join(scratch, name + "_long"), fresh(name + "_killed")
    sets = [*sets, "--set", f"output.checkpoint_interval={every!r}"]
    r = run([exe, ini, *sets, "--set", f"time.t_end={t1!r}", "--quiet", "--out", cut])
    assert r.returncode == 0, (name, r.stderr)
    ckpt = os.path.join(cut, "checkpoint.h5")
    long = [exe, ini, *sets, "--set", f"time.t_end={t2!r}", "--quiet", "--restart", ckpt]
    p = subprocess.Popen(long, stderr=subprocess.PIPE, text=True)
    since, written = os.path.getmtime(ckpt), 0
    while p.poll() is None and written < 2:  # the extension's own checkpoint at T1, then the next
        if os.path.getmtime(ckpt) > since:
            since, written = os.path.getmtime(ckpt), written + 1
        time.sleep(0.02)
    p.kill()
    p.communicate(timeout=600)
    assert p.returncode == -signal.SIGKILL, f"{name}: the extension ended before it could be killed"
    r = run(long)
    assert r.returncode == 0, (name, "restarted", r.stderr)
    n = same_runs(name, ref, cut)
    print(f"{name}: killed after {written} checkpoints of the extension and restarted: {n} datasets bitwise equal")


def scalars(path):
    with h5py.File(path, "r") as f:
        return {k: np.asarray(v).tobytes() for k, v in f.attrs.items() if k not in TIMINGS}


def unforced_case(name, exe, ini, sets, t1):
    """The short run's last-step checkpoint records as "unforced." what the long run has at that step.

    T2 = 1.5 T1 with checkpoints every T1: the long run's last checkpoint is at T1's last step too.
    """
    ref, cut = fresh(name + "_long"), fresh(name + "_cut")
    sets = [*sets, "--set", f"output.checkpoint_interval={t1!r}"]
    for out, t in ((ref, 1.5 * t1), (cut, t1)):
        r = run([exe, ini, *sets, "--set", f"time.t_end={t!r}", "--quiet", "--out", out])
        assert r.returncode == 0, (name, r.stderr)
    short, long = scalars(os.path.join(cut, "checkpoint.h5")), scalars(os.path.join(ref, "checkpoint.h5"))
    assert short["step"] == long["step"], f"{name}: the checkpoints are not of the same step"
    kept = [k[len("unforced."):] for k in short if k.startswith("unforced.")]
    assert "series.rows" in kept and len(kept) >= 3, (name, kept)
    for k in kept:
        assert short["unforced." + k] == long[k] == long["unforced." + k], (name, k)
    changed = [k for k in kept if short[k] != long[k]]
    assert "series.rows" in changed, (name, "the last step took no sample of its own", changed)
    r = run([exe, ini, *sets, "--set", f"time.t_end={1.5 * t1!r}", "--quiet", "--restart", os.path.join(cut, "checkpoint.h5")])
    assert r.returncode == 0, (name, "extended", r.stderr)
    n = same_runs(name, ref, cut)
    print(f"{name}: the last step's own sample and check changed {changed}; the long run has the unforced values; "
          f"extended, {n} datasets bitwise equal")
    return changed


t1_off = 1 + OFF
cases = [
    # T1 on the sample grid; the long run's window [1, 2) s starts at T1's last step
    ("lbm_tank2d", lbm, tank, TANK, 1.0, 2.0, 0.25),
    # T1 off the sample grid; the long run's window [0.6, 2) s holds samples of the short run
    ("lbm_tank2d_off", lbm, tank, TANK + ["--set", "diagnostics.loop_periods=7"], t1_off, 2 * t1_off, t1_off),
    ("spectral_tank2d", spectral, tank, TANK + ["--set", "diagnostics.loop_periods=7"], 1.0, 2.0, 0.25),
    ("spectral_tank2d_off", spectral, tank, TANK, t1_off, 2 * t1_off, t1_off),
    # loop3d: every step a sample on the grid, then samples every 4 steps with T1 off their grid
    ("lbm_loop3d", lbm, loop, LOOP, 0.5, 1.0, 0.125),
    ("lbm_loop3d_off", lbm, loop, LOOP + ["--set", "diagnostics.sample_interval=0.004"], 0.5 + 2 / 1024,
     2 * (0.5 + 2 / 1024), 0.5 + 2 / 1024),
]
for c in cases:
    case(*c)
killed_extension("lbm_tank2d", lbm, tank, TANK, 1.0, 2.0, 0.25)
# Early in the run the flow speeds up: the last step's own check raises the guards' maxima.
changed = unforced_case("lbm_tank2d_early", lbm, tank, TANK, 206 / 4096)
changed += unforced_case("spectral_tank2d_early", spectral, tank, TANK, 206 / 4096)
changed += unforced_case("lbm_loop3d_early", lbm, loop, LOOP + ["--set", "diagnostics.sample_interval=0.004"],
                         54 / 1024)
assert any(k.startswith("solver.") for k in changed), "no last-step check raised a guard's maximum"
assert any(k.startswith("model.") for k in changed), "no last-step sample changed the model's figures"
print("extend: ok")
