#!/usr/bin/python3
"""vpump_bench --quick --json: the interface keys are present and physically sensible.

Asserted: every key of docs/guide.md is there and finite and positive; the
in-place bound is the update bandwidth over 2 Q 8 B (twice that for single
precision populations); every kernel (double, single, in cache), IB (the structure forces
included, as the runs make them and by the plain loops) and spectral figure is measured, and the step on each core (finite, positive); the IB cases use the models'
own structures. No speed is asserted: speeds belong in docs/performance.md.
--quick is a smoke test of the tool, not a measurement.
"""
import json
import math
import subprocess
import sys

exe = sys.argv[1]
out = subprocess.run([exe, "--quick", "--json"], capture_output=True, text=True, timeout=600)
assert out.returncode == 0, out.stderr
j = json.loads(out.stdout)
for path in ["stream_triad_gbs", "d2q9.mlups", "d2q9.bound_mlups", "d3q19.mlups", "d3q19.bound_mlups",
             "ib.ns_per_marker"]:
    v = j
    for part in path.split("."):
        v = v[part]
    assert isinstance(v, (int, float)) and math.isfinite(v) and v > 0, (path, v)
for lat, q in (("d2q9", 9), ("d3q19", 19)):
    b = j[lat]
    assert abs(b["bound_mlups"] - b["update_gbs"] * 1e3 / (2 * q * 8)) < 1e-9 * b["bound_mlups"], b
    for key in ("mlups", "mlups_1thread", "plain_mlups", "model_mlups", "model_mlups_1thread", "sweep_mlups",
                "in_cache_sweep_mlups", "in_cache_sweep_mlups_1thread"):
        assert math.isfinite(b[key]) and b[key] > 0, (lat, key, b)
    # the models' partial step: the moments at their IB stencils' nodes, a fraction of the grid
    assert math.isfinite(b["model_needed_mlups"]) and b["model_needed_mlups"] > 0, b
    assert 0.05 < b["model_needed_fraction"] < 0.5, b
    # single-precision populations: half the bytes, so twice the double bound
    s = b["single"]
    assert abs(s["bound_mlups"] - 2 * b["bound_mlups"]) < 1e-9 * s["bound_mlups"], s
    for key in ("mlups", "mlups_1thread", "sweep_mlups", "model_mlups"):
        assert math.isfinite(s[key]) and s[key] > 0, (lat, "single", key, s)
for model in ("tank2d", "loop3d"):
    for key in ("step_ms", "ffts_ms", "step_over_ffts", "step_ms_1thread", "ffts_ms_1thread", "step_over_ffts_1thread",
                "step_over_ffts_interleaved", "step_over_ffts_interleaved_1thread"):
        v = j["spectral"][model][key]
        assert math.isfinite(v) and v > 0, (model, key, v)
    assert j["ib"][model]["markers"] == {"tank2d": 6070, "loop3d": 45192}[model]
    ib = j["ib"][model]
    assert math.isfinite(ib["ns_per_marker_1thread"]) and ib["ns_per_marker_1thread"] > 0, ib
    assert abs(ib["ns_per_marker"] - sum(ib[p + "_ns_per_marker"] for p in ("stencils", "spread", "interpolate"))) \
        < 1e-9 * ib["ns_per_marker"], ib
    for key in ("forces_ns_per_marker", "forces_ns_per_marker_1thread", "forces_reference_ns_per_marker"):
        assert math.isfinite(ib[key]) and ib[key] > 0, (model, key, ib)
# the cores one by one: a step time per CPU this process may run on, and their spread
c = j["cores"]
assert len(c["cpus"]) >= 1 and len(c["d2q9_512x128_step_ms"]) == len(c["cpus"]), c
assert all(math.isfinite(v) and v > 0 for v in c["d2q9_512x128_step_ms"]), c
assert abs(c["slowest_over_fastest"] - max(c["d2q9_512x128_step_ms"]) / min(c["d2q9_512x128_step_ms"])) < 1e-9, c
print("vpump_bench --quick --json: all keys present and consistent")
