#!/usr/bin/python3
"""Checkpoint and restart: killed and restarted runs equal uninterrupted ones bit for bit.

Usage: test_restart.py VPUMP_LBM VPUMP_SPECTRAL TANK2D_INI LOOP3D_INI SCRATCH

For each solver on tank2d, and the LBM on loop3d (and on tank2d with
single-precision populations): an uninterrupted run, and
the same run killed with SIGKILL (and once stopped with SIGTERM, which writes
a checkpoint itself) at random moments after a checkpoint exists, each time
restarted with --restart RUN/checkpoint.h5 until it completes. Asserted:
every dataset of series.h5 and summary.json (timings aside) are bitwise the
same (restart_compare.py), and no temporary checkpoint is left behind.

Then the refusals, each exit 2 with the file named and nothing changed: a
checkpoint of another solver, another grid, another model, another
configuration; a truncated, a corrupt, a foreign and a missing checkpoint; a
truncated series.h5 beside a good checkpoint (also given to vpump_plot and
vpump_compare --runs); --out naming another folder.
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from restart_compare import compare  # noqa: E402

lbm, spectral, tank, loop, scratch = sys.argv[1:6]
random.seed(12345)
TANK = ["--set", "domain.cells=128 32", "--set", "time.t_end=4", "--set", "pump.frequency=5",
        "--set", "output.checkpoint_interval=0.25", "--set", "output.field_interval=1"]
LOOP = ["--set", "domain.cells=16 64 32", "--set", "time.t_end=1", "--set", "output.checkpoint_interval=0.1",
        "--set", "output.field_interval=0", "--set", "pump.frequency=6"]


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)


def wait_for_checkpoint(p, path, since):
    """Until the process has replaced `path` after `since` (or exited)."""
    while p.poll() is None:
        if os.path.exists(path) and os.path.getmtime(path) > since:
            return True
        time.sleep(0.05)
    return False


def interrupted(exe, ini, sets, out, stops):
    """Runs to completion through the given stops (signals), restarting after each."""
    ckpt = os.path.join(out, "checkpoint.h5")
    cmd = [exe, ini, *sets, "--quiet", "--out", out]
    done = 0
    for sig in stops:
        since = os.path.getmtime(ckpt) if os.path.exists(ckpt) else 0.0
        p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
        if wait_for_checkpoint(p, ckpt, since):
            time.sleep(random.uniform(0.0, 0.4))
            p.send_signal(sig)
        _, err = p.communicate(timeout=600)
        if p.returncode == 0:
            break  # finished before the signal: nothing more to interrupt
        expected = -signal.SIGKILL if sig == signal.SIGKILL else 128 + sig
        assert p.returncode == expected, (exe, sig, p.returncode, err)
        done += 1
        cmd = [exe, ini, *sets, "--quiet", "--restart", ckpt]
    r = run(cmd)
    assert r.returncode == 0, (exe, r.returncode, r.stderr)
    assert not os.path.exists(ckpt + ".tmp"), "a temporary checkpoint was left behind"
    return done


def fresh(name):
    path = os.path.join(scratch, name)
    shutil.rmtree(path, ignore_errors=True)
    return path


cases = [
    ("lbm_tank2d", lbm, tank, TANK, [signal.SIGKILL, signal.SIGTERM, signal.SIGKILL]),
    ("spectral_tank2d", spectral, tank, TANK, [signal.SIGKILL, signal.SIGKILL]),
    ("lbm_loop3d", lbm, loop, LOOP, [signal.SIGKILL]),
    # single-precision populations: the checkpoint holds them widened to double, exactly
    ("lbm_tank2d_single", lbm, tank, TANK[:2] + ["--set", "time.t_end=2"] + TANK[4:] + ["--set", "lbm.precision=single"],
     [signal.SIGKILL]),
]
for name, exe, ini, sets, stops in cases:
    ref, cut = fresh(name + "_ref"), fresh(name + "_cut")
    r = run([exe, ini, *sets, "--quiet", "--out", ref])
    assert r.returncode == 0, (name, r.stderr)
    n = interrupted(exe, ini, sets, cut, stops)
    assert n >= 1, f"{name}: the run finished before it could be interrupted"
    problems, datasets = compare(ref, cut)
    assert not problems, (name, problems)
    print(f"{name}: {n} interruptions, {datasets} datasets and the summary bitwise equal")

# Refusals: exit 2, the file named, nothing written.
good = os.path.join(scratch, "lbm_tank2d_cut", "checkpoint.h5")
loop_ckpt = os.path.join(scratch, "lbm_loop3d_cut", "checkpoint.h5")


def refused(cmd, must_name, label):
    r = run(cmd)
    assert r.returncode == 2, (label, r.returncode, r.stderr)
    assert must_name in r.stderr, (label, must_name, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1, (label, r.stderr)
    print(f"refused ({label}): {r.stderr.strip()[:150]}")


def copy_run(name):
    dst = fresh(name)
    shutil.copytree(os.path.join(scratch, "lbm_tank2d_cut"), dst)
    return dst


refused([spectral, tank, *TANK, "--restart", good], "lbm solver", "another solver")
refused([lbm, tank, *TANK, "--set", "domain.cells=256 64", "--restart", good], "grid", "another grid")
refused([lbm, tank, *TANK, "--set", "pump.frequency=3", "--restart", good], "pump.frequency", "another configuration")
refused([lbm, tank, *TANK, "--restart", loop_ckpt], "model loop3d", "another model")
refused([lbm, tank, *TANK, "--restart", os.path.join(scratch, "nothing", "checkpoint.h5")], "no such file", "missing")
d = copy_run("truncated")
size = os.path.getsize(os.path.join(d, "checkpoint.h5"))
with open(os.path.join(d, "checkpoint.h5"), "r+b") as f:
    f.truncate(size // 2)
refused([lbm, tank, *TANK, "--restart", os.path.join(d, "checkpoint.h5")], "checkpoint.h5", "truncated checkpoint")
d = copy_run("corrupt")
with open(os.path.join(d, "checkpoint.h5"), "r+b") as f:
    f.seek(size // 2)
    block = bytearray(f.read(64))
    f.seek(size // 2)
    f.write(bytes(b ^ 0x5A for b in block))
refused([lbm, tank, *TANK, "--restart", os.path.join(d, "checkpoint.h5")], "checkpoint.h5", "corrupt checkpoint")
d = copy_run("foreign")
with open(os.path.join(d, "checkpoint.h5"), "wb") as f:
    f.write(b"not a checkpoint\n" * 100)
refused([lbm, tank, *TANK, "--restart", os.path.join(d, "checkpoint.h5")], "checkpoint.h5", "foreign file")
d = copy_run("bad_series")
before = open(os.path.join(d, "summary.json")).read()
with open(os.path.join(d, "series.h5"), "r+b") as f:
    f.truncate(os.path.getsize(os.path.join(d, "series.h5")) // 3)
refused([lbm, tank, *TANK, "--restart", os.path.join(d, "checkpoint.h5")], "series.h5", "truncated series")
assert open(os.path.join(d, "summary.json")).read() == before, "a refused restart changed the run folder"
# The Python tools refuse the same truncated series.h5 (exit 2), they do not crash.
tools = os.path.dirname(os.path.abspath(lbm))
refused(["/usr/bin/python3", os.path.join(tools, "vpump_plot"), d], "series.h5", "vpump_plot, truncated series")
refused(["/usr/bin/python3", os.path.join(tools, "vpump_compare"), "--runs", d, os.path.join(scratch, "spectral_tank2d_ref"),
         "--out", fresh("compare_bad")], "series.h5", "vpump_compare --runs, truncated series")
refused([lbm, tank, *TANK, "--out", os.path.join(scratch, "elsewhere"), "--restart", good], "--out", "another --out")
print("restart: ok")
