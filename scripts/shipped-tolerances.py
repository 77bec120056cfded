#!/usr/bin/env python3
"""For tests/test_shipped_metrics.cpp: per shipped run, d_rec = the largest relative difference of
any metric between tests/data/shipped_metrics.json and a run at rel_tol = abs_tol = 1e-11, and
d_new = the same for the current run. Usage: scripts/shipped-tolerances.py build/cats"""
import json, os, subprocess, sys, tempfile

cats = sys.argv[1]
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
rec = json.load(open(os.path.join(root, "tests", "data", "shipped_metrics.json")))
tmp = tempfile.mkdtemp(prefix="cats-tol-")

def run(scenario, controller, sets, out):
    cmd = [cats, "run", os.path.join(root, "scenarios", scenario), "--controller", controller, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, capture_output=True)
    return json.load(open(os.path.join(out, "metrics.json")))

for id in sorted(k for k in rec if not k.startswith("_")):
    scenario, controller = id.split("/")
    new = run(scenario, controller, [], tmp + "/new")
    ref = run(scenario, controller, ["integrator.rel_tol=1e-11", "integrator.abs_tol=1e-11"], tmp + "/ref")
    d_rec = d_new = 0.0
    for k, w in rec[id].items():
        if k in ("complete", "integrator_steps", "end_time_s") or not isinstance(w, float) or w != w:
            continue
        r, n = ref.get(k), new.get(k)
        if not isinstance(r, float) or not isinstance(n, float):
            continue
        scale = max(abs(r), 1e-300)
        d_rec, d_new = max(d_rec, abs(w - r) / scale), max(d_new, abs(n - r) / scale)
    print(f"{id:28s} d_rec {d_rec:.2g}  d_new {d_new:.2g}  bound 3(d_rec+d_new) {3 * (d_rec + d_new):.2g}  "
          f"steps {rec[id]['integrator_steps']} -> {new['integrator_steps']}")
