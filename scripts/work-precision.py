#!/usr/bin/env python3
"""Work-precision of cats' integrators on one scenario and controller.

Error: max |e - e_ref| on the scenario's output grid (trajectory.csv's error_m column), the
reference being a dopri5 run at rel_tol = abs_tol = 1e-12. Time: the smallest in-process
wall_time_s (metrics.json) of --repeat runs. Usage:
  scripts/work-precision.py build/cats scenarios/paper.toml dobapc [--repeat 5]
"""
import argparse, csv, json, os, subprocess, tempfile

def run(cats, scenario, controller, sets, out):
    cmd = [cats, "run", scenario, "--controller", controller, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    line = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines()[0]
    with open(os.path.join(out, "metrics.json")) as f:
        m = json.load(f)
    with open(os.path.join(out, "trajectory.csv")) as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    col = rows[0].index("error_m")
    m["rhs_calls"] = int(line.split(" rhs calls")[0].split()[-1])  # the CLI's summary line
    return m, [float(r[col]) for r in rows[1:]]

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cats"); ap.add_argument("scenario"); ap.add_argument("controller")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ref-method", default="dopri5", help="the 1e-12 reference run's method")
    ap.add_argument("--methods", default="dopri5,cvode")
    ap.add_argument("--ref-tol", default="1e-12")
    ap.add_argument("--tols", default="1e-6,1e-7,1e-8,1e-9,1e-10")
    ap.add_argument("--max-steps", default="1e-3,1e-2", help="max_step_s values tried for cvode")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="cats-wp-")
    ref_m, ref = run(a.cats, a.scenario, a.controller,
                     [f"integrator.method={a.ref_method}", f"integrator.rel_tol={a.ref_tol}", f"integrator.abs_tol={a.ref_tol}"], tmp + "/ref")
    print(f"| method | tol | max_step_s | max abs e diff (m) | steps | rhs calls | time (ms) |")
    print(f"|---|---|---|---:|---:|---:|---:|")
    for method in a.methods.split(","):
        for ms in (a.max_steps.split(",") if method == "cvode" else ["1e-3"]):
            for tol in a.tols.split(","):
                sets = [f"integrator.method={method}", f"integrator.rel_tol={tol}", f"integrator.abs_tol={tol}",
                        f"integrator.max_step_s={ms}"]
                best = None
                for i in range(a.repeat):
                    m, e = run(a.cats, a.scenario, a.controller, sets, tmp + "/run")
                    best = m["wall_time_s"] if best is None else min(best, m["wall_time_s"])
                err = max(abs(x - y) for x, y in zip(e, ref))
                calls = m.get("rhs_calls", "")
                print(f"| {method} | {tol} | {ms} | {err:.3g} | {m['integrator_steps']} | {calls} | {best*1e3:.2f} |")

main()
