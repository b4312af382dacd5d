#!/usr/bin/python3
"""vpump_sweep on a tiny grid: parallel cases, a failed case recorded without
stopping the sweep, sweep.csv and sweep.h5, resuming (from the archive, and
an interrupted case from its checkpoint), and invalid input.
Usage: test_sweep.py VPUMP_SWEEP INI SCRATCH"""
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py

sweep, ini, scratch = sys.argv[1:4]
shutil.rmtree(scratch, ignore_errors=True)
common = ["--solver", "spectral", "--jobs", "2", "--set", "domain.cells=128 32", "--set", "time.t_end=0.2",
          "--set", "time.dt=0.001", "--set", "output.field_interval=0", "--set", "diagnostics.sections=20"]
args = [sweep, ini, "--param", "pump.frequency", "--values", "5:10:5", "--param", "spectral.cfl_limit",
        "--values", "1,1e-9", *common, "--out", scratch]
p = subprocess.run(args, stderr=subprocess.PIPE, text=True)
assert p.returncode == 3, (p.returncode, p.stderr)  # two cases fail numerically (the CFL guard)
assert "4/4 cases" in p.stderr, p.stderr
with open(os.path.join(scratch, "sweep.csv")) as f:
    rows = list(csv.DictReader(f))
assert len(rows) == 4, rows
status = {(r["pump.frequency"], r["spectral.cfl_limit"]): r["status"] for r in rows}
assert status == {("5", "1"): "completed", ("5", "1e-9"): "numerical_failure", ("10", "1"): "completed",
                  ("10", "1e-9"): "numerical_failure"}, status
for r in rows:
    if r["status"] == "completed":
        assert float(r["wall_seconds"]) > 0 and r["net_flow"] != "" and r["signed_area"] != "", r
    else:
        assert "CFL" in r["error"], r
with h5py.File(os.path.join(scratch, "sweep.h5"), "r") as f:
    assert list(f["pump.frequency"][:]) == [5.0, 5.0, 10.0, 10.0]
    assert f["net_flow"].shape == (4,)
    assert f.attrs["solver"] == "spectral"
# A rerun resumes: the completed cases are not run again, the failed ones are.
p2 = subprocess.run(args, stderr=subprocess.PIPE, text=True)
assert p2.returncode == 3, p2.stderr
assert p2.stderr.count("(already done)") == 2, p2.stderr
with open(os.path.join(scratch, "sweep.csv")) as f:
    again = {(r["pump.frequency"], r["spectral.cfl_limit"]): r["net_flow"] for r in csv.DictReader(f)}
assert again[("5", "1")] == {(r["pump.frequency"], r["spectral.cfl_limit"]): r["net_flow"] for r in rows}[("5", "1")]
# Invalid input: exit 2 before any case runs.
for bad in (["--param", "pump.frequency", "--values", "3:1:1"], ["--param", "pump.nope", "--values", "1"],
            ["--param", "pump.frequency", "--values", "-1"]):
    out = scratch + "_bad"
    shutil.rmtree(out, ignore_errors=True)
    p3 = subprocess.run([sweep, ini, *bad, *common, "--out", out], stderr=subprocess.PIPE, text=True)
    assert p3.returncode == 2, (bad, p3.returncode, p3.stderr)
    assert not os.path.exists(os.path.join(out, "cases")), bad
# --archive: the completed cases' summaries are kept apart from the run folders, and a sweep into a fresh
# folder with the same archive runs only the cases missing there (a sweep moved to another machine).
archive, moved = scratch + "_archive", scratch + "_moved"
for d in (archive, moved):
    shutil.rmtree(d, ignore_errors=True)
first = [a if a != scratch else scratch + "_first" for a in args] + ["--archive", archive,
                                                                     "--checkpoint-interval", "0.1"]
shutil.rmtree(scratch + "_first", ignore_errors=True)
p8 = subprocess.run(first, stderr=subprocess.PIPE, text=True)
assert p8.returncode == 3, p8.stderr
assert sorted(os.listdir(archive)) == ["pump-frequency=10_spectral-cfl_limit=1.json",
                                       "pump-frequency=5_spectral-cfl_limit=1.json"], os.listdir(archive)
p9 = subprocess.run([a if a != scratch else moved for a in args] + ["--archive", archive],
                    stderr=subprocess.PIPE, text=True)
assert p9.returncode == 3 and p9.stderr.count("(already done)") == 2, p9.stderr
assert sorted(os.listdir(os.path.join(moved, "cases"))) == ["pump-frequency=10_spectral-cfl_limit=1e-9",
                                                            "pump-frequency=5_spectral-cfl_limit=1e-9"]
with open(os.path.join(moved, "sweep.csv")) as f:
    moved_rows = {(r["pump.frequency"], r["spectral.cfl_limit"]): r["net_flow"] for r in csv.DictReader(f)}
assert moved_rows[("10", "1")] == {(r["pump.frequency"], r["spectral.cfl_limit"]): r["net_flow"]
                                   for r in rows}[("10", "1")], moved_rows
p10 = subprocess.run([sweep, ini, "--param", "pump.frequency", "--values", "5", *common, "--out", moved,
                      "--archive", os.path.join(moved, "sweep.csv")], stderr=subprocess.PIPE, text=True)
assert p10.returncode == 2 and "--archive" in p10.stderr, p10.stderr
# A sweep stopped by SIGTERM (its cases write their checkpoints) and run again continues each case from its
# checkpoint, to the same result as a sweep never stopped.
one = [sweep, ini, "--param", "pump.frequency", "--values", "5", "--solver", "spectral", "--set", "domain.cells=128 32",
       "--set", "time.t_end=4", "--set", "time.dt=0.001", "--set", "output.field_interval=0",
       "--set", "diagnostics.sections=20", "--checkpoint-interval", "1"]
stopped, whole = scratch + "_stopped", scratch + "_whole"
for d in (stopped, whole):
    shutil.rmtree(d, ignore_errors=True)
p11 = subprocess.Popen(one + ["--out", stopped], stderr=subprocess.PIPE, text=True, start_new_session=True)
series = os.path.join(stopped, "cases", "pump-frequency=5", "series.h5")
deadline = time.time() + 60
while not os.path.exists(series) and time.time() < deadline:
    time.sleep(0.05)
time.sleep(0.5)
os.killpg(p11.pid, signal.SIGTERM)
p11.communicate(timeout=60)
deadline = time.time() + 60
while time.time() < deadline:  # the sweep has ended; its case may still be writing its checkpoint
    try:
        os.killpg(p11.pid, 0)
        time.sleep(0.05)
    except ProcessLookupError:
        break
with open(os.path.join(stopped, "cases", "pump-frequency=5", "summary.json")) as f:
    assert json.load(f)["status"] == "interrupted"
p12 = subprocess.run(one + ["--out", stopped], stderr=subprocess.PIPE, text=True)
assert p12.returncode == 0 and "completed (resumed from its checkpoint)" in p12.stderr, p12.stderr
p13 = subprocess.run(one + ["--out", whole], stderr=subprocess.PIPE, text=True)
assert p13.returncode == 0 and "resumed" not in p13.stderr, p13.stderr
flows = []
for d in (stopped, whole):
    with open(os.path.join(d, "sweep.csv")) as f:
        flows.append([r["net_flow"] for r in csv.DictReader(f)])
assert flows[0] == flows[1] and flows[0][0] != "", flows
print("vpump_sweep: ok")

# vpump_plot on one of the sweep's runs and on the sweep itself.
plot = os.path.join(os.path.dirname(sweep), "vpump_plot")
case = os.path.join(scratch, "cases", "pump-frequency=10_spectral-cfl_limit=1")
p4 = subprocess.run([plot, case, "--out", scratch + "_plots"], stdout=subprocess.PIPE, text=True)
assert p4.returncode == 0, p4
for name in ("flowmeter.png", "loops.png"):
    assert os.path.getsize(os.path.join(scratch + "_plots", name)) > 10000, name
p5 = subprocess.run([plot, scratch], stdout=subprocess.PIPE, text=True)
assert p5.returncode == 0 and os.path.getsize(os.path.join(scratch, "net_flow_vs_frequency.png")) > 10000
assert subprocess.run([plot, scratch + "_nothing_here"], stderr=subprocess.DEVNULL).returncode == 2
# --with: a second sweep on the same axes (here the sweep itself); a --with that is no sweep is refused.
p6 = subprocess.run([plot, scratch, "--with", scratch, "--out", scratch + "_with"], stdout=subprocess.PIPE, text=True)
assert p6.returncode == 0 and os.path.getsize(os.path.join(scratch + "_with", "net_flow_vs_frequency.png")) > 10000
p7 = subprocess.run([plot, scratch, "--with", case], stderr=subprocess.PIPE, text=True)
assert p7.returncode == 2 and "--with" in p7.stderr, p7
print("vpump_plot: ok")
