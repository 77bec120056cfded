#!/usr/bin/env python3
"""Work-precision table of cats' integrators, per controller, on one scenario.

For each controller and each method (rk4 at fixed steps, dopri5 and cvode at rel_tol = abs_tol =
tol for each max_step_s), one row: the grid error = max |e - e_ref| over the output grid (the
error_m column of cats_time --dump), the reference being a dopri5 run at 1e-12; the integrator's
accepted steps; the right-hand-side calls; the in-process time of run_scenario() (cats_time's
best of --repeat). Usage:
  bench/work-precision.py build/bench/cats_time scenarios/paper.toml [--controllers pid,dobapc,adrc]
"""
import argparse, csv, json, os, subprocess, tempfile


def run(cats_time, scenario, controller, sets, repeat, dump):
    cmd = [cats_time, scenario, "--controller", controller, "--repeat", str(repeat), "--dump", dump]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr}")
    out = json.loads(p.stdout)
    with open(dump) as f:
        rows = list(csv.DictReader(f))
    return out, [float(r["error_m"]) for r in rows]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cats_time"); ap.add_argument("scenario")
    ap.add_argument("--controllers", default="pid,dobapc,adrc")
    ap.add_argument("--tols", default="1e-6,1e-7,1e-8,1e-9,1e-10,1e-11")
    ap.add_argument("--rk4-steps", default="1e-4,5e-5,2e-5,1e-5")
    ap.add_argument("--max-steps", default="1e-3,0.1", help="max_step_s values tried for dopri5 and cvode")
    ap.add_argument("--methods", default="rk4,dopri5,cvode")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    dump = os.path.join(tempfile.mkdtemp(prefix="cats-wp-"), "rows.csv")
    print("| controller | method | tol or step_s | max_step_s | grid error (m) | steps | rhs calls | time (ms) |")
    print("|---|---|---|---|---:|---:|---:|---:|")
    for c in a.controllers.split(","):
        _, ref = run(a.cats_time, a.scenario, c, ["integrator.method=dopri5", "integrator.rel_tol=1e-12",
                                                    "integrator.abs_tol=1e-12"], 1, dump)
        for method in a.methods.split(","):
            if method == "rk4":
                cases = [(h, "", [f"integrator.method=rk4", f"integrator.step_s={h}"]) for h in a.rk4_steps.split(",")]
            else:
                cases = [(tol, ms, [f"integrator.method={method}", f"integrator.rel_tol={tol}", f"integrator.abs_tol={tol}",
                                    f"integrator.max_step_s={ms}"])
                         for ms in a.max_steps.split(",") for tol in a.tols.split(",")]
            for knob, ms, sets in cases:
                out, e = run(a.cats_time, a.scenario, c, sets, a.repeat, dump)
                if not out["complete"] or len(e) != len(ref):
                    print(f"| {c} | {method} | {knob} | {ms} | incomplete | {out['steps']} | {out['rhs_calls']} | |")
                    continue
                err = max(abs(x - y) for x, y in zip(e, ref))
                print(f"| {c} | {method} | {knob} | {ms} | {err:.2g} | {out['steps']} | {out['rhs_calls']} | "
                      f"{out['best_s'] * 1e3:.2f} |", flush=True)


main()
