#!/usr/bin/python3
"""scripts/claim-count on made-up cases with known answers: sign agreement over
the run and over the last periods, undetermined signs, Spearman's rank
correlation (perfect, reversed, with ties), skipped cases, bad input.
Usage: test_claim.py CLAIM_COUNT SCRATCH"""
import csv
import json
import os
import shutil
import subprocess
import sys

claim, scratch = sys.argv[1:3]
shutil.rmtree(scratch, ignore_errors=True)
sweep = os.path.join(scratch, "sweep")
os.makedirs(os.path.join(sweep, "cases"))
columns = ["case", "pump.frequency", "status", "net_flow", "net_flow_last_periods",
           "net_flow_last_periods_uncertainty", "signed_area", "error"]
# (net flow, last periods, uncertainty, signed area): |area| grows with |flow| except the last two rows.
rows = [("a", 1, "completed", 1.0, 1.1, 0.1, 10.0),
        ("b", 2, "completed", -2.0, -2.2, 0.1, -20.0),
        ("c", 3, "completed", 3.0, 0.05, 0.1, -30.0),   # exception over the run; last periods undetermined
        ("d", 4, "completed", -4.0, -4.0, 0.1, 40.0),   # exception both ways
        ("e", 5, "numerical_failure", "", "", "", ""),
        ("f", 6, "completed", 5.0, 5.0, 0.1, "")]      # no loops
with open(os.path.join(sweep, "sweep.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(columns)
    for r in rows:
        w.writerow([*r, ""])
run = os.path.join(scratch, "run")
os.makedirs(run)
with open(os.path.join(run, "summary.json"), "w") as f:
    json.dump({"solver": "lbm", "model": "tank2d", "frequency": 2.95, "status": "completed", "net_flow": 6.0,
               "net_flow_last_periods": 6.0, "net_flow_last_periods_uncertainty": 0.5,
               "loops": {"sections": 500, "space_average": {"signed_area": 60.0}}}, f)

p = subprocess.run([claim, sweep, run, "--json"], capture_output=True, text=True)
assert p.returncode == 0, p.stderr
r = json.loads(p.stdout)
assert r["cases"] == 7 and r["used"] == 5, r
assert sorted(s["case"] for s in r["skipped"]) == ["sweep/e", "sweep/f"], r["skipped"]
whole = r["net_flow"]
assert whole["cases"] == 5 and whole["agree"] == 3, whole
assert sorted(whole["exceptions"]) == ["sweep/c", "sweep/d"], whole
assert abs(whole["spearman_abs"] - 1.0) < 1e-12, whole  # |flow| 1..4, 6 and |area| 10..40, 60: same order
last = r["net_flow_last_periods"]
assert last["agree"] == 3 and last["exceptions"] == ["sweep/c", "sweep/d"], last
assert last["sign_determined"] == 4 and last["agree_determined"] == 3, last  # c is within 2 sigma of 0
# |last| order a(1.1) < b(2.2) < d(4) < run(6), c(0.05) first; |area| order a < b < c < d < run:
# ranks of flow (2,3,1,4,5) against area (1,2,3,4,5): rho = 1 - 6*(1+1+4+0+0)/(5*24) = 0.7
assert abs(last["spearman_abs"] - 0.7) < 1e-12, last

# Ties get their mean rank; a reversed order gives -1.
rev = os.path.join(scratch, "rev")
os.makedirs(rev)
with open(os.path.join(rev, "sweep.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(columns)
    for name, q, a in (("x", 1.0, 30.0), ("y", 2.0, 20.0), ("z", 3.0, 10.0), ("t", 3.0, 10.0)):
        w.writerow([name, 1, "completed", q, q, 0.01, a, ""])
r = json.loads(subprocess.run([claim, rev, "--json"], capture_output=True, text=True, check=True).stdout)
assert abs(r["net_flow"]["spearman_abs"] + 1.0) < 1e-12, r

text = subprocess.run([claim, sweep, run, "--table"], capture_output=True, text=True, check=True).stdout
assert "signs agree in 3 of 5 cases" in text and "**no**" in text and "skipped 2" in text, text

# A folder of archived summaries (vpump_sweep --archive) and a folder of run folders count as their cases.
archive, runs = os.path.join(scratch, "archive"), os.path.join(scratch, "runs")
os.makedirs(archive)
os.makedirs(os.path.join(runs, "one"))
shutil.copy(os.path.join(run, "summary.json"), os.path.join(archive, "pump-frequency=2.95.json"))
shutil.copy(os.path.join(run, "summary.json"), os.path.join(runs, "one", "summary.json"))
r = json.loads(subprocess.run([claim, archive, runs, "--json"], capture_output=True, text=True, check=True).stdout)
assert r["cases"] == 2 and r["net_flow"]["agree"] == 2, r
os.makedirs(os.path.join(scratch, "empty"))

for bad in ([os.path.join(scratch, "missing")], [sweep, "--sigma", "-1"], [os.path.join(scratch, "empty")]):
    p = subprocess.run([claim, *bad], capture_output=True, text=True)
    assert p.returncode == 2 and "claim-count:" in p.stderr, (bad, p.returncode, p.stderr)
print("claim-count: all checks passed")
