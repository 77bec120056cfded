#!/usr/bin/python3
"""Search the rig's assumed values for a set that reproduces the paper's own dobapc figures (issue 12).

The paper's AMESim rig (section 4, Figs 5-7) shows for dobapc: max |e| 0.13 mm, 0.05 mm after
0.3 s, |s| <= 0.04 m/s (0.01 after), |x3 - y3| < 10 bar (5 bar after), |v - v_hat| within 3 mm/s,
B_hat settling near -1100. On eq. (7) and on our rig (scenarios/paper-rig.toml) every one of them
is 25-1000x smaller. The rig's values that neither the paper nor Table 1 gives (ours: marked in
paper-rig.toml) are searched within physically plausible ranges for a set whose run gives the
paper's figures:

  D(p) = sum_i w_i * ln(m_i(p) / target_i)^2          (a figure off by 2x costs 0.48)

over the eight figures above (w = 1 each; B_hat's by its magnitude, and its sign reported).
Global stage: a Latin hypercube of N_LHS points in the box (normalised, log where the range spans
decades). Local stage: scipy's bounded Nelder-Mead from the best point. Each point is one
`cats run scenarios/paper-rig.toml --controller dobapc` in sampled mode (the paper co-simulated
MATLAB, sampled, with AMESim), 10 s, CVODE at 1e-5.

Why not `cats fit`: it replays a logged command open loop and fits the outputs of a log; the paper
gives no log, only the closed loop's maxima, which depend on the controller in the loop. The
objective is the distance of those maxima; the search is a script around `cats run`.

Usage (Debian's python3, which has scipy): scripts/paper-numbers.py CATS OUT_DIR [--lhs N] [--local N] [--jobs J] [--seed S]
Writes OUT_DIR/points.csv (every evaluation), OUT_DIR/best.toml (the best set as an overlay) and
OUT_DIR/paper-numbers.md (also printed).
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "scenarios", "paper-rig.toml")
BASE = ["--controller", "dobapc", "--set", "control.mode=sampled", "--set", "integrator.method=cvode",
        "--set", "integrator.rel_tol=1e-5", "--set", "integrator.abs_tol=1e-5"]

# The scenario as it is: continuous control, every assumed value nominal (the reference column).
BASE_CONTINUOUS = ["--controller", "dobapc"]
# (key, lo, hi, log, nominal in paper-rig.toml or the scenario's control). The ranges are ours:
# what a machine of this kind could plausibly have.
#  - servo valve: 4WRPH6 proportional valves have -90 deg at about 40-120 Hz depending on the
#    signal amplitude; 10 Hz is a slow valve, 200 Hz a fast servo valve. Overlap up to 10 % of the
#    input range (a zero-lap "C4" spool has none; wear or a null offset acts alike).
#  - friction: the seals' static, Coulomb and viscous values scaled together, 0.3-10x ours; the
#    bearing's Coulomb torque 1e3-1e6 N m and viscous 1e3-1e7 N m s.
#  - entrained air 0.01-5 % (5 % is a badly aerated oil).
#  - an initial offset of the cylinders from x_d (the paper's first 0.3 s), 0-0.5 mm;
#  - the displacement sensor's resolution 0.1-100 um, the sample period 0.1-5 ms and a computation
#    delay of 0-2 samples (a co-simulation's exchange adds one).
SPACE = [
    ("rig.servo_valve.natural_frequency_hz", 10.0, 200.0, True, 100.0),
    ("rig.servo_valve.damping_ratio", 0.4, 1.2, False, 0.7),
    ("rig.servo_valve.overlap_v", 0.0, 1.0, False, 0.0),
    ("seal_friction_scale", 0.3, 10.0, True, 1.0),
    ("rig.bearing.coulomb_nm", 1e3, 1e6, True, 5e4),
    ("rig.bearing.viscous_n_m_s", 1e3, 1e7, True, 1e5),
    ("rig.oil.air_fraction", 1e-4, 0.05, True, 0.002),
    ("rig.sensors.displacement_resolution_m", 1e-7, 1e-4, True, 1e-6),
    ("control.sample_period_s", 1e-4, 5e-3, True, 1e-3),
    ("control.delay_samples", 0.0, 2.0, False, 1.0),
    # The start: the paper's dobapc "cannot follow the desired trajectory smoothly due to the
    # difference between the initial and desired system states" in the first 0.3 s; ours start on
    # the reference. An initial offset of the cylinders of 0-0.5 mm.
    ("initial.x_m", 0.0, 5e-4, False, 0.0),
    # dobapc's sampled law: below 0.5 forward Euler (the paper's laws run as written), above zoh
    # (docs/sampling.md); the paper does not say how its MATLAB side discretised them.
    ("dobapc.discretisation", 0.0, 1.0, False, 0.25),
]
SEALS = {"rig.seals.static_n": 1.5e4, "rig.seals.coulomb_n": 1.0e4, "rig.seals.viscous_n_s_per_m": 1.0e5}
# (metric, target, what the paper says)
TARGETS = [
    ("max_abs_error_m", 1.3e-4, "max \\|e\\| 0.13 mm (Fig 5a)"),
    ("max_abs_error_after_0p3s_m", 5e-5, "0.05 mm after 0.3 s"),
    ("max_abs_s_mps", 0.04, "\\|s\\| <= 0.04 m/s (Fig 6a)"),
    ("max_abs_s_mps_after_0p3s", 0.01, "0.01 m/s after"),
    ("max_abs_z3_pa", 1e6, "\\|x3 - y3\\| < 10 bar (Fig 6b)"),
    ("max_abs_z3_pa_after_0p3s", 5e5, "5 bar after"),
    ("max_abs_v_tilde_mps", 3e-3, "\\|v - v_hat\\| <= 3 mm/s (Fig 7a)"),
    ("b_hat_final_abs", 1100.0, "B_hat about -1100 (Fig 7b)"),
]


def value(spec, z):
    _, lo, hi, log, _ = spec
    z = min(max(z, 0.0), 1.0)
    return lo * (hi / lo) ** z if log else lo + z * (hi - lo)


def normalised(spec, v):
    _, lo, hi, log, _ = spec
    return math.log(v / lo) / math.log(hi / lo) if log else (v - lo) / (hi - lo)


def overrides(values):
    out = []
    for spec, v in zip(SPACE, values):
        if spec[0] == "seal_friction_scale":
            out += [f"{k}={n * v!r}" for k, n in SEALS.items()]
        elif spec[0] == "dobapc.discretisation":
            out.append(f"dobapc.discretisation={'zoh' if v >= 0.5 else 'euler'}")
        else:
            out.append(f"{spec[0]}={v!r}")
    return out


def overlay_toml(values, d):
    """The set as an overlay of paper-rig.toml: cats run scenarios/paper-rig.toml --overlay best.toml."""
    sections = {"control": [("mode", '"sampled"')],
                "integrator": [("method", '"cvode"'), ("rel_tol", "1e-5"), ("abs_tol", "1e-5")]}
    for o in overrides(values):
        key, v = o.split("=", 1)
        section, name = key.rsplit(".", 1)
        sections.setdefault(section, []).append((name, v if v[:1].isdigit() or v[:1] == "-" else f'"{v}"'))
    out = [f"# scripts/paper-numbers.py: the closest set found, D = {d:.4g}; "
           "cats run scenarios/paper-rig.toml --controller dobapc --overlay best.toml"]
    for section, keys in sections.items():
        out.append(f"\n[{section}]")
        out += [f"{k} = {v}" for k, v in keys]
    return "\n".join(out) + "\n"


def evaluate(cats, values, work, continuous=False):
    d = tempfile.mkdtemp(dir=work)
    cmd = [cats, "run", SCENARIO] + (BASE_CONTINUOUS if continuous else BASE)
    for o in ([] if continuous else overrides(values)):
        cmd += ["--set", o]
    out = os.path.join(d, "run")
    p = subprocess.run(cmd + ["--out", out], capture_output=True, text=True)
    result = {"ok": False, "error": p.stderr.strip().splitlines()[-1:] or [""]}
    if p.returncode in (0, 4):
        with open(os.path.join(out, "metrics.json")) as f:
            m = json.load(f)
        if m.get("complete"):
            with open(os.path.join(out, "trajectory.csv")) as f:
                rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
            b = float(rows[-1][rows[0].index("b_hat_n_m_s")])
            m["b_hat_final_abs"] = abs(b)
            m["b_hat_final"] = b
            result = {"ok": True, "metrics": m}
    shutil.rmtree(d, ignore_errors=True)
    return result


def distance(r):
    if not r["ok"]:
        return 1e3
    d = 0.0
    for key, target, _ in TARGETS:
        v = max(r["metrics"][key], 1e-30)
        d += math.log(v / target) ** 2
    return d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cats")
    ap.add_argument("out")
    ap.add_argument("--lhs", type=int, default=160)
    ap.add_argument("--local", type=int, default=120)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    work = tempfile.mkdtemp(dir=a.out)
    rng = random.Random(a.seed)
    n = len(SPACE)
    start = time.monotonic()
    points = []  # (stage, values, result, D)

    def record(stage, values, r):
        points.append((stage, values, r, distance(r)))
        return points[-1][3]

    nominal = [s[4] for s in SPACE]
    continuous = evaluate(a.cats, nominal, work, continuous=True)
    record("nominal", nominal, evaluate(a.cats, nominal, work))
    # Latin hypercube: one point in each of N strata of every coordinate, strata shuffled per axis.
    perms = [rng.sample(range(a.lhs), a.lhs) for _ in range(n)]
    zs = [[(perms[j][i] + rng.random()) / a.lhs for j in range(n)] for i in range(a.lhs)]
    cand = [[value(SPACE[j], z[j]) for j in range(n)] for z in zs]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        for vals, r in zip(cand, ex.map(lambda v: evaluate(a.cats, v, work), cand)):
            record("lhs", vals, r)
    best = min(points, key=lambda p: p[3])
    print(f"paper-numbers: LHS best D = {best[3]:.3f} after {len(points)} runs, "
          f"{time.monotonic() - start:.0f} s", flush=True)

    if a.local > 0:
        from scipy.optimize import minimize  # Debian's python3-scipy

        def f(z):
            vals = [value(SPACE[j], z[j]) for j in range(n)]
            return record("local", vals, evaluate(a.cats, vals, work))

        z0 = [normalised(SPACE[j], best[1][j]) for j in range(n)]
        minimize(f, z0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                 options={"maxfev": a.local, "xatol": 1e-3, "fatol": 1e-4})
    shutil.rmtree(work, ignore_errors=True)
    wall = time.monotonic() - start
    best = min(points, key=lambda p: p[3])

    with open(os.path.join(a.out, "points.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["stage", "D"] + [s[0] for s in SPACE] + [t[0] for t in TARGETS] + ["b_hat_final"])
        for stage, vals, r, d in points:
            ms = [r["metrics"][t[0]] for t in TARGETS] + [r["metrics"]["b_hat_final"]] if r["ok"] else \
                [math.nan] * (len(TARGETS) + 1)
            w.writerow([stage, f"{d:.6g}"] + [f"{v:.6g}" for v in vals] + [f"{m:.6g}" for m in ms])
    with open(os.path.join(a.out, "best.toml"), "w") as f:
        f.write(overlay_toml(best[1], best[3]))
    nom = points[0]
    cont = ("continuous", nominal, continuous, distance(continuous))
    lines = ["| figure | paper | rig, continuous | rig, 1 ms, 1 sample delay, euler | closest set found |",
             "|---|---|---|---|---|"]

    def show(p, key):
        return f"{p[2]['metrics'][key]:.3g}" if p[2]["ok"] else "failed"
    for key, target, text in TARGETS:
        lines.append(f"| {text} | {target:g} | {show(cont, key)} | {show(nom, key)} | {show(best, key)} |")
    lines.append(f"| B_hat final (sign) | -1100 | {show(cont, 'b_hat_final')} | {show(nom, 'b_hat_final')} "
                 f"| {show(best, 'b_hat_final')} |")
    lines.append(f"| D | 0 | {cont[3]:.3g} | {nom[3]:.3g} | {best[3]:.3g} |")
    lines += ["", "| value | nominal (ours) | closest set | range searched |", "|---|---|---|---|"]
    for spec, v in zip(SPACE, best[1]):
        if spec[0] == "dobapc.discretisation":
            lines.append(f"| dobapc.discretisation | euler | {'zoh' if v >= 0.5 else 'euler'} | euler, zoh |")
            continue
        lines.append(f"| {spec[0]} | {spec[4]:g} | {v:.4g} | {spec[1]:g} – {spec[2]:g}{' (log)' if spec[3] else ''} |")
    lines.append("")
    lines.append(f"{len(points)} runs ({a.lhs} LHS, seed {a.seed}; {len(points) - a.lhs - 1} Nelder–Mead), "
                 f"{wall:.0f} s wall, --jobs {a.jobs}.")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "paper-numbers.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
