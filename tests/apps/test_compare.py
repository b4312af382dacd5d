#!/usr/bin/python3
"""vpump_compare on a short coarse case: both run folders, compare.json, compare.png.
Usage: test_compare.py VPUMP_COMPARE INI SCRATCH"""
import json
import os
import shutil
import subprocess
import sys

compare, ini, scratch = sys.argv[1:4]
shutil.rmtree(scratch, ignore_errors=True)
common = ["--set", "domain.cells=256 64", "--set", "time.t_end=0.3", "--set", "pump.frequency=5",
          "--set", "output.field_interval=0"]
rc = subprocess.call([compare, ini, *common, "--window", "0.2", "--out", scratch])
assert rc == 0, f"exit status {rc}"
with open(os.path.join(scratch, "compare.json")) as f:
    c = json.load(f)
for key in ["net_flow_lbm", "net_flow_spectral", "net_flow_rel_diff", "flux_rms_diff", "flux_correlation",
            "pressure_rms_diff", "pressure_correlation", "wall_seconds_lbm", "wall_seconds_spectral"]:
    assert key in c, key
# The same structures and drive: Q(t) must agree closely even on this coarse grid.
assert c["flux_correlation"] > 0.99, c
assert abs(c["net_flow_rel_diff"]) < 0.05, c
assert c["net_flow_lbm"] > 0.1 and c["net_flow_spectral"] > 0.1, c
assert os.path.getsize(os.path.join(scratch, "compare.png")) > 10000
for solver in ["lbm", "spectral"]:
    with open(os.path.join(scratch, solver, "summary.json")) as f:
        assert json.load(f)["solver"] == solver
# The windows cover whole periods (5 Hz: 0.2 s here) and carry both means.
assert len(c["windows"]) == 1 and abs(c["windows"][0]["end"] - 0.2) < 1e-9, c["windows"]
# --runs compares the finished folders again, running nothing, with the same numbers.
again = scratch + "_runs"
shutil.rmtree(again, ignore_errors=True)
rc = subprocess.call([compare, "--runs", os.path.join(scratch, "lbm"), os.path.join(scratch, "spectral"),
                      "--window", "0.15", "--out", again])
assert rc == 0, rc
with open(os.path.join(again, "compare.json")) as f:
    c2 = json.load(f)
for key in ["net_flow_lbm", "net_flow_spectral", "flux_correlation", "pressure_rms_diff"]:
    assert c2[key] == c[key], (key, c2[key], c[key])
assert c2["windows"] == c["windows"], c2["windows"]  # 0.15 s rounds to one whole period
# Finished runs given the wrong way round, or a missing folder, are refused with exit status 2.
for runs in [[os.path.join(scratch, "spectral"), os.path.join(scratch, "lbm")],
             [os.path.join(scratch, "nope"), os.path.join(scratch, "spectral")]]:
    rc = subprocess.call([compare, "--runs", *runs, "--out", again + "_bad"], stderr=subprocess.DEVNULL)
    assert rc == 2, (runs, rc)
# Invalid input is passed through as exit status 2, with nothing compared.
bad = scratch + "_bad"
shutil.rmtree(bad, ignore_errors=True)
rc = subprocess.call([compare, ini, "--set", "pump.nope=1", "--out", bad], stderr=subprocess.DEVNULL)
assert rc == 2, rc
assert not os.path.exists(os.path.join(bad, "compare.json"))
print("vpump_compare:", json.dumps(c))
