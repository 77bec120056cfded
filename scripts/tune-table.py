#!/usr/bin/python3
"""The robust tuning table of README.md (issue 12): PID, ADRC and dobapc tuned for the PLC setting.

The setting: the virtual rig under a PLC with Ts = 2 ms, one sample of computation delay and a
12-bit pressure ADC (scenarios/rig-plc.toml with control.sample_period_s = 2e-3 and
sensors.pressure_adc_bits = 12; the rest of its sensor set as it is). Each run is 5 s with CVODE
at 1e-5, as in scripts/mc-table.sh (eq. (28)'s rise and one whole period of its sine).

For each controller:
  1. `cats tune` over TUNE_DRAWS draws of the Monte Carlo set (scripts/mc-set.txt: ten rig values
     within ±20 %; sample seed 101), the worst case, with the budget below;
  2. `cats sweep` on EVAL_DRAWS other draws of the same set (sample seed 1, the draws of the
     README's Monte Carlo table), before (the scenario's gains: eq. (29), Table 2, ADRC's defaults)
     and after (`--overlay tuned.toml`).
The draws the gains are judged on are not the ones they were tuned on.

Usage: scripts/tune-table.py CATS OUT_DIR [--controllers pid,adrc,dobapc] [--tune-draws N]
       [--eval-draws N] [--budget-scale F] [--jobs J]
Writes OUT_DIR/<controller>/{tune,before,after}/ and OUT_DIR/tune-table.md (also printed).
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "scenarios", "rig-plc.toml")
SETTING = [
    "--set", "control.sample_period_s=2e-3",
    "--set", "sensors.pressure_adc_bits=12",
    "--set", "scenario.duration_s=5",
    "--set", "integrator.method=cvode",
    "--set", "integrator.rel_tol=1e-5",
    "--set", "integrator.abs_tol=1e-5",
]
# The searched boxes (ours): a decade or more on each side of the scenario's value.
GAINS = {
    "pid": ["kp_v_per_m=100:1e6:log", "ki_v_per_m_s=1:1e7:log", "kd_v_s_per_m=0:200"],
    "adrc": ["omega_c_rad_per_s=5:300:log", "omega_o_rad_per_s=50:3000:log", "b0_mps3_per_v=3:300:log",
             "model_spring_rad_per_s=0:300"],
    "dobapc": ["lambda=20:2000:log", "eta1=5:2000:log", "eta2=1:200:log", "alpha=100:2e4:log",
               "beta4=1e-4:1:log"],
}
BUDGET = {"pid": 100, "adrc": 120, "dobapc": 120}
METRIC = "max_abs_error_after_0p3s_m"


def samples():
    out = []
    with open(os.path.join(ROOT, "scripts", "mc-set.txt")) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                out += ["--sample", line]
    return out


def run(cmd):
    start = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - start
    if p.returncode not in (0, 4):  # 4: some runs fail the spec (cats sweep/tune still wrote them)
        sys.exit(f"tune-table: {' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return wall


def quantile(xs, q):
    xs = sorted(xs)
    if not xs:
        return math.nan
    h = (len(xs) - 1) * q
    lo = math.floor(h)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (h - lo) * (xs[hi] - xs[lo])


def summarise(sweep_csv):
    with open(sweep_csv) as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    passed = sum(1 for r in rows if r.get("spec_pass") == "true")
    errors = [float(r[METRIC]) for r in rows if r.get(METRIC) not in (None, "", "nan")]
    rms_u = [float(r["rms_u_v"]) for r in rows if r.get("rms_u_v") not in (None, "", "nan")]
    return {"runs": len(rows), "pass": passed, "p50": quantile(errors, 0.5), "p95": quantile(errors, 0.95),
            "max": max(errors) if errors else math.nan, "rms_u": quantile(rms_u, 0.5)}


def tuned_gains(path):
    out = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if "=" in line and not line.startswith("#"):
                k, v = (s.strip() for s in line.split("=", 1))
                out.append(f"{k} {float(v):.4g}")
    return ", ".join(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cats")
    ap.add_argument("out")
    ap.add_argument("--controllers", default="pid,adrc,dobapc")
    ap.add_argument("--tune-draws", type=int, default=8)
    ap.add_argument("--eval-draws", type=int, default=500)
    ap.add_argument("--budget-scale", type=float, default=1.0)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    a = ap.parse_args()
    mc = samples()
    lines = [
        "| controller | gains | before: pass | max \\|e\\| p50 / p95 / max (µm) | RMS u p50 (V) | after: pass "
        "| max \\|e\\| p50 / p95 / max (µm) | RMS u p50 (V) | tuning: evaluations × draws, wall | judging: wall |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in a.controllers.split(","):
        d = os.path.join(a.out, c)
        budget = max(10, int(BUDGET[c] * a.budget_scale))
        tune = [a.cats, "tune", SCENARIO, "--controller", c] + SETTING + mc + [
            "--runs", str(a.tune_draws), "--sample-seed", "101", "--budget", str(budget), "--seed", "1",
            "--jobs", str(a.jobs), "--out", os.path.join(d, "tune"), "--no-figures"]
        for g in GAINS[c]:
            tune += ["--gain", g]
        tune_wall = run(tune)
        sweep = [a.cats, "sweep", SCENARIO, "--controllers", c] + SETTING + mc + [
            "--runs", str(a.eval_draws), "--seed", "1", "--jobs", str(a.jobs), "--max-runs", "100000",
            "--allow-failures", "--no-figures"]
        before_wall = run(sweep + ["--out", os.path.join(d, "before")])
        overlay = os.path.join(d, "tune", "tuned.toml")
        after_wall = run(sweep + ["--overlay", overlay, "--out", os.path.join(d, "after")])
        b = summarise(os.path.join(d, "before", "sweep.csv"))
        t = summarise(os.path.join(d, "after", "sweep.csv"))
        um = lambda s: f"{s['p50'] * 1e6:.0f} / {s['p95'] * 1e6:.0f} / {s['max'] * 1e6:.0f}"
        lines.append(
            f"| {c} | {tuned_gains(overlay)} | {b['pass']} / {b['runs']} | {um(b)} | {b['rms_u']:.3f} "
            f"| {t['pass']} / {t['runs']} | {um(t)} | {t['rms_u']:.3f} "
            f"| {budget} × {a.tune_draws}, {tune_wall:.0f} s | {before_wall + after_wall:.0f} s |")
        print(lines[-1], flush=True)
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "tune-table.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
