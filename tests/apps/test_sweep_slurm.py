#!/usr/bin/python3
"""vpump_sweep --scheduler slurm against a real single-node Slurm (slurm_cluster.py): the same sweep.csv as the
local mode bit for bit, a case stopped by SIGTERM that resumes from its checkpoint to the same series.h5 as an
uninterrupted run (one process and two MPI ranks under srun), a cancelled case continued by --resubmit, failed
cases reported by --status and rerun alone by --resubmit, --ranks 2, --dry-run, no sbatch and bad input.
Usage: test_sweep_slurm.py VPUMP_SWEEP INI SCRATCH

If the daemons cannot start, the test fails with their logs."""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slurm_cluster import SlurmCluster  # noqa: E402

sweep, ini, scratch = (os.path.abspath(x) for x in sys.argv[1:4])
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)
COMMON = ["--set", "domain.cells=128 32", "--set", "time.t_end=0.3", "--set", "output.field_interval=0",
          "--set", "diagnostics.sections=20"]
# Two frequencies, and a Mach limit that two cases exceed at once (exit 3, numerical failure).
PARAMS = ["--param", "pump.frequency", "--values", "5,10", "--param", "lbm.mach_limit", "--values", "0.2,1e-6"]
FAILING = {"pump-frequency=5_lbm-mach_limit=1e-6", "pump-frequency=10_lbm-mach_limit=1e-6"}


def status_of(summary_path):
    """A run's status from its summary.json; None while it does not exist."""
    try:
        with open(summary_path) as f:
            return json.load(f)["status"]
    except (OSError, ValueError, KeyError):
        return None


def run(cmd, env=None, ok=(0,)):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert p.returncode in ok, (cmd, p.returncode, p.stdout, p.stderr)
    return p


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def same_series(a, b):
    with h5py.File(a, "r") as x, h5py.File(b, "r") as y:
        na, nb = [], []
        x.visit(na.append)
        y.visit(nb.append)
        assert sorted(na) == sorted(nb), (a, b, set(na) ^ set(nb))
        for k in na:
            if isinstance(x[k], h5py.Dataset):
                assert np.asarray(x[k][()]).tobytes() == np.asarray(y[k][()]).tobytes(), (a, b, k)
            for at in x[k].attrs:
                assert np.asarray(x[k].attrs[at]).tobytes() == np.asarray(y[k].attrs[at]).tobytes(), (a, b, k, at)


def status(out, env):
    text = run([sweep, "--status", out], env=env).stdout
    counts = {}
    for line in text.splitlines():
        if not line.startswith(" ") and ":" in line:
            state, n = line.rsplit(":", 1)
            counts[state] = int(n)
    return counts, text


t0 = time.time()
# The local sweep: the reference.
local = os.path.join(scratch, "local")
p = run([sweep, ini, *PARAMS, *COMMON, "--jobs", "2", "--out", local], ok=(3,))
print(f"local sweep: {time.time() - t0:.1f} s", flush=True)

# No sbatch on the PATH: exit 2, naming --dry-run, nothing planned.
empty = os.path.join(scratch, "empty_path")
os.makedirs(empty)
nosb = os.path.join(scratch, "no_sbatch")
p = run([sweep, ini, *PARAMS, *COMMON, "--scheduler", "slurm", "--out", nosb], env=dict(os.environ, PATH=empty),
        ok=(2,))
assert "sbatch" in p.stderr and "--dry-run" in p.stderr, p.stderr
assert not os.path.exists(nosb), nosb

# The cluster's folder is short (the munge socket's path must fit a sockaddr_un) and removed when the test passes.
cluster_dir = tempfile.mkdtemp(prefix="vpump-slurm-")
with SlurmCluster(cluster_dir) as cluster:
    env = cluster.env
    print(f"Slurm up: {time.time() - t0:.1f} s", flush=True)
    # Bad input: exit 2, nothing planned or submitted.
    for bad in (["--param", "pump.frequency", "--values", "-1"], ["--param", "pump.nope", "--values", "1"]):
        out = os.path.join(scratch, "bad")
        run([sweep, ini, *bad, *COMMON, "--scheduler", "slurm", "--out", out], env=env, ok=(2,))
        assert not os.path.exists(out), bad
    run([sweep, ini, *PARAMS, *COMMON, "--scheduler", "slurm", "--threads", "0", "--out", out], env=env, ok=(2,))
    assert cluster.run("squeue", "-h").stdout.strip() == ""

    # --dry-run: the script and the case folders, nothing submitted.
    dry = os.path.join(scratch, "dry")
    run([sweep, ini, *PARAMS, *COMMON, "--scheduler", "slurm", "--dry-run", "--max-running", "2",
         "--sbatch-option=--time=00:10:00", "--out", dry], env=env)
    script = open(os.path.join(dry, "slurm", "sweep.sbatch")).read()
    for line in ("#SBATCH --array=0-3%2", "#SBATCH --cpus-per-task=1", "#SBATCH --signal=B:TERM@120",
                 "#SBATCH --requeue", "#SBATCH --time=00:10:00"):
        assert line + "\n" in script, (line, script)
    assert sorted(os.listdir(os.path.join(dry, "cases"))) == sorted(os.listdir(os.path.join(local, "cases")))
    assert cluster.run("squeue", "-h").stdout.strip() == ""

    # The sweep through Slurm: the same sweep.csv as the local mode, but the wall times.
    out = os.path.join(scratch, "slurm")
    p = run([sweep, ini, *PARAMS, *COMMON, "--scheduler", "slurm", "--out", out], env=env)
    job = p.stdout.strip()
    assert job.isdigit(), p.stdout
    cluster.wait_jobs_done(600)
    print(f"Slurm sweep: {time.time() - t0:.1f} s", flush=True)
    assert os.path.exists(os.path.join(out, "sweep.csv")), (os.listdir(out), open(os.path.join(
        out, "slurm", "logs", os.listdir(os.path.join(out, "slurm", "logs"))[0])).read())
    ref, got = read_csv(os.path.join(local, "sweep.csv")), read_csv(os.path.join(out, "sweep.csv"))
    assert len(ref) == len(got) == 4
    for r, g in zip(ref, got):
        assert r.keys() == g.keys()
        for k in r:
            if k != "wall_seconds":
                assert r[k] == g[k], (k, r[k], g[k])
    assert {r["case"] for r in got if r["status"] == "numerical_failure"} == FAILING, got
    with h5py.File(os.path.join(local, "sweep.h5"), "r") as a, h5py.File(os.path.join(out, "sweep.h5"), "r") as b:
        assert sorted(a) == sorted(b) and dict(a.attrs) == dict(b.attrs)
        for k in a:
            x, y = a[k][()], b[k][()]
            if x.dtype.kind == "O":  # strings: their values (the bytes of an object array are pointers)
                assert x.tolist() == y.tolist(), k
            elif k != "wall_seconds":
                assert x.tobytes() == y.tobytes(), k
    for name in os.listdir(os.path.join(local, "cases")):
        if name not in FAILING:
            same_series(os.path.join(local, "cases", name, "series.h5"), os.path.join(out, "cases", name, "series.h5"))
    # --collect by hand writes the same file.
    first = open(os.path.join(out, "sweep.csv")).read()
    run([sweep, "--collect", out], env=env, ok=(3,))
    assert open(os.path.join(out, "sweep.csv")).read() == first

    # --status: two done, two failed with the Mach guard's reason.
    counts, text = status(out, env)
    assert counts == {"done": 2, "running": 0, "queued": 0, "interrupted": 0, "failed": 2, "not started": 0}, text
    assert text.count("Mach") >= 2, text
    # --resubmit reruns only the failed cases: the completed ones are left as they are.
    done_mtimes = {n: os.path.getmtime(os.path.join(out, "cases", n, "summary.json"))
                   for n in os.listdir(os.path.join(out, "cases")) if n not in FAILING}
    p = run([sweep, "--resubmit", out], env=env)
    job2 = p.stdout.strip()
    assert job2.isdigit() and job2 != job, p.stdout
    assert sorted(open(os.path.join(out, "slurm", "resubmit-1.txt")).read().split()) == sorted(FAILING)
    cluster.wait_jobs_done(600)
    for n in FAILING:
        record = json.load(open(os.path.join(out, "slurm", "tasks", n + ".json")))
        assert record["job"].startswith(job2 + "_") and record["returncode"] == 3, record
    for n, m in done_mtimes.items():
        assert os.path.getmtime(os.path.join(out, "cases", n, "summary.json")) == m, n
    counts, text = status(out, env)
    assert counts["done"] == 2 and counts["failed"] == 2, text
    print(f"status and resubmit: {time.time() - t0:.1f} s", flush=True)

    # --ranks 2: the completing cases as two MPI ranks under srun, the same rows and series as the local mode.
    ranks = os.path.join(scratch, "ranks")
    two = ["--param", "pump.frequency", "--values", "5,10", "--param", "lbm.mach_limit", "--values", "0.2"]
    run([sweep, ini, *two, *COMMON, "--scheduler", "slurm", "--ranks", "2", "--out", ranks], env=env)
    cluster.wait_jobs_done(600)
    assert "#SBATCH --ntasks=2\n" in open(os.path.join(ranks, "slurm", "sweep.sbatch")).read()
    by_name = {r["case"]: r for r in ref}
    got = read_csv(os.path.join(ranks, "sweep.csv"))
    assert len(got) == 2, got
    for g in got:
        r = by_name[g["case"]]
        assert all(g[k] == r[k] for k in g if k != "wall_seconds"), (g, r)
        assert json.load(open(os.path.join(ranks, "cases", g["case"], "summary.json")))["ranks"] == 2
        same_series(os.path.join(local, "cases", g["case"], "series.h5"),
                    os.path.join(ranks, "cases", g["case"], "series.h5"))
    print(f"--ranks 2: {time.time() - t0:.1f} s", flush=True)

    # A case stopped by SIGTERM (as the time limit's warning sends it) writes its checkpoint, requeues itself and
    # resumes to the same series.h5 as the uninterrupted local run: one process, and two ranks under srun.
    name = "pump-frequency=5_lbm-mach_limit=0.2"
    one = ["--param", "pump.frequency", "--values", "5", "--param", "lbm.mach_limit", "--values", "0.2"]
    longer = [*COMMON, "--set", "time.t_end=15"]  # about 4 s: time to stop it halfway
    reference = os.path.join(scratch, "local_longer")
    run([sweep, ini, *one, *longer, "--out", reference])
    for label, extra in (("stopped", []), ("stopped_ranks", ["--ranks", "2"])):
        stop = os.path.join(scratch, label)
        p = run([sweep, ini, *one, *longer, "--scheduler", "slurm", *extra, "--out", stop], env=env)
        job3 = p.stdout.strip()
        series = os.path.join(stop, "cases", name, "series.h5")
        deadline = time.time() + 120
        while not os.path.exists(os.path.join(stop, "slurm", "tasks", name + ".running")):
            assert time.time() < deadline, cluster.run("squeue").stdout
            time.sleep(0.1)
        time.sleep(1.5)  # into the run
        cluster.run("scancel", "--signal=TERM", "--batch", f"{job3}_0")
        # A requeued job waits a while (its BeginTime) before Slurm starts it again; start it once it is back.
        # Done is the case's completed summary with its job gone: on a loaded machine the job passes through
        # states (and squeue through time-outs) in which it is briefly not listed.
        summary_path = os.path.join(stop, "cases", name, "summary.json")
        deadline = time.time() + 600
        while True:
            assert time.time() < deadline, cluster.run("squeue").stdout
            q = cluster.run("squeue", "-h", "-j", job3, "-o", "%T", check=False)
            state = q.stdout.strip() if q.returncode == 0 else "unknown"
            if state == "PENDING":
                cluster.run("scontrol", "update", f"JobId={job3}_0", "StartTime=now", check=False)
            if state == "" and status_of(summary_path) == "completed":
                break
            time.sleep(0.2)
        cluster.wait_jobs_done(600)
        log = open(os.path.join(stop, "slurm", "logs", f"{job3}_0.out")).read()
        assert "interrupted, checkpoint written; requeued" in log, log
        assert "resuming from its checkpoint" in log, log
        summary = json.load(open(os.path.join(stop, "cases", name, "summary.json")))
        assert summary["status"] == "completed", summary
        same_series(os.path.join(reference, "cases", name, "series.h5"), series)
        row = read_csv(os.path.join(stop, "sweep.csv"))[0]
        ref_row = read_csv(os.path.join(reference, "sweep.csv"))[0]
        assert all(row[k] == ref_row[k] for k in row if k != "wall_seconds"), (row, ref_row)
        print(f"{label} and resumed: {time.time() - t0:.1f} s", flush=True)
    # A cancelled task (scancel: SIGTERM to the task, then the job ends) writes its checkpoint and is not
    # requeued: --status counts it interrupted, and --resubmit continues it to the same series.h5.
    cancel = os.path.join(scratch, "cancelled")
    job4 = run([sweep, ini, *one, *longer, "--scheduler", "slurm", "--out", cancel], env=env).stdout.strip()
    deadline = time.time() + 120
    while not os.path.exists(os.path.join(cancel, "slurm", "tasks", name + ".running")):
        assert time.time() < deadline, cluster.run("squeue").stdout
        time.sleep(0.1)
    counts, text = status(cancel, env)
    assert counts["running"] == 1 and f"{job4}_0" in text, text
    time.sleep(1.5)
    cluster.run("scancel", job4)
    cluster.wait_jobs_done(120)
    log = open(os.path.join(cancel, "slurm", "logs", f"{job4}_0.out")).read()
    assert "not requeued" in log, log
    counts, text = status(cancel, env)
    assert counts["interrupted"] == 1 and counts["done"] == 0, text
    job5 = run([sweep, "--resubmit", cancel], env=env).stdout.strip()
    cluster.wait_jobs_done(600)
    log = open(os.path.join(cancel, "slurm", "logs", f"{job5}_0.out")).read()
    assert "resuming from its checkpoint" in log, log
    same_series(os.path.join(reference, "cases", name, "series.h5"), os.path.join(cancel, "cases", name, "series.h5"))
    counts, text = status(cancel, env)
    assert counts["done"] == 1, text
    print(f"cancelled and resubmitted: {time.time() - t0:.1f} s", flush=True)
shutil.rmtree(cluster_dir, ignore_errors=True)
print("vpump_sweep --scheduler slurm: ok")
