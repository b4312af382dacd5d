#!/usr/bin/python3
"""scripts/validation-runs on one convergence case (lbm-acoustic_a0.25_512, 1 s at 512x128): an unknown
--case is refused (exit 2); a case stopped by SIGTERM continues from its checkpoint when run again (the
solver accepts the restart: nothing in the case's log), and what it archives is the committed archive's
Q(t) to 1e-7 of its largest |Q| (rounding apart, the same run).
Usage: test_validation_runs.py VALIDATION_RUNS BUILD_DIR DOCS_DATA SCRATCH"""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

runner, build, committed, scratch = sys.argv[1:5]
case = "lbm-acoustic_a0.25_512"
shutil.rmtree(scratch, ignore_errors=True)
runs, data = os.path.join(scratch, "runs"), os.path.join(scratch, "data")
base = [sys.executable, runner, "convergence", "--runs", runs, "--data", data, "--build", build]

p = subprocess.run(base + ["--case", "no_such_case"], capture_output=True, text=True)
assert p.returncode == 2 and "no case no_such_case" in p.stderr, (p.returncode, p.stderr)

# Started in its own process group, stopped by SIGTERM to the group once the run has written its series.
run = os.path.join(runs, "convergence", case)
first = subprocess.Popen(base + ["--case", case], stdout=subprocess.PIPE, text=True, start_new_session=True)
deadline = time.time() + 120
while not os.path.exists(os.path.join(run, "series.h5")) and time.time() < deadline and first.poll() is None:
    time.sleep(0.1)
time.sleep(1.0)
os.killpg(first.pid, signal.SIGTERM)
first.communicate(timeout=120)


def status():
    try:
        return json.load(open(os.path.join(run, "summary.json")))
    except (OSError, ValueError):
        return None


# The runner dies at once; the solver, in the same group, writes its checkpoint and summary first.
deadline = time.time() + 120
while status() is None and time.time() < deadline:
    time.sleep(0.2)
summary = status()
assert summary is not None, "the stopped solver wrote no summary"
assert summary["status"] == "interrupted", f"the case ran to its end before the signal: {summary['status']}"
assert os.path.exists(os.path.join(run, "checkpoint.h5"))
assert not os.path.exists(os.path.join(data, "convergence", case)), "an interrupted case was archived"
t_stopped = summary["t_stopped"]

log = run + ".log"
size = os.path.getsize(log) if os.path.exists(log) else 0
p = subprocess.run(base + ["--case", case], capture_output=True, text=True, timeout=600)
assert p.returncode == 0 and "archived (completed)" in p.stdout, (p.returncode, p.stdout, p.stderr)
with open(log) as f:
    f.seek(size)
    rerun_log = f.read()
assert rerun_log == "", f"the solver refused the restart or ran afresh: {rerun_log!r}"


def flux(path):
    with open(path) as f:
        return [(float(r["time"]), float(r["flux"])) for r in csv.DictReader(f)]


new = flux(os.path.join(data, "convergence", case, "series.csv"))
old = flux(os.path.join(committed, "convergence", case, "series.csv"))
assert [t for t, _ in new] == [t for t, _ in old], "different sample times"
scale = max(abs(q) for _, q in old)
worst = max(abs(a - b) for (_, a), (_, b) in zip(new, old))
print(f"stopped at t = {t_stopped:.3f} s, resumed; max |Q - Q_committed| = {worst:.3g} of max |Q| {scale:.3g}")
assert worst <= 1e-7 * scale, worst
