#!/usr/bin/python3
"""The paper's test in Python: Fig 5a (tracking of the torque cylinder displacement, and the error)
and the comparison table of `cats compare scenarios/paper.toml`, from cats.compare.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/paper.py [SCENARIO] [--out DIR]

Writes DIR/fig5a_tracking.png and .svg (matplotlib, Debian python3-matplotlib) and prints the table
(DIR defaults to results/<scenario name>-python). The runs are the command's: the same library
calls, the same numbers (python/tests check it to the bit).
"""
import argparse
import math
import pathlib
import time
import tomllib

import cats

# The rows of `cats compare`'s table (app/cmd_compare.cpp): label, metric, display unit and its
# scale from SI (app/plots.cpp's display_unit), and what the paper's section 4 reports.
ROWS = [
    ("max |e|", "max_abs_error_m", "mm", 1e3, "0.13 (PID > 2x)"),
    ("max |e| after 0.3 s", "max_abs_error_after_0p3s_m", "mm", 1e3, "0.05"),
    ("RMS e", "rms_error_m", "mm", 1e3, ""),
    ("max |u|", "max_abs_u_v", "V", 1.0, ""),
    ("max |s|", "max_abs_s_mps", "m/s", 1.0, "0.04"),
    ("max |s| after 0.3 s", "max_abs_s_mps_after_0p3s", "m/s", 1.0, "0.01"),
    ("max |x3 - y3|", "max_abs_z3_pa", "bar", 1e-5, "10"),
    ("max |x3 - y3| after 0.3 s", "max_abs_z3_pa_after_0p3s", "bar", 1e-5, "5"),
    ("max |v - v_hat|", "max_abs_v_tilde_mps", "mm/s", 1e3, "3"),
]

COLOURS = {"pid": "#d62728", "adrc": "#2ca02c", "dobapc": "#1f77b4"}


def table(runs, paper):
    head = ["metric", *runs] + (["paper, dobapc (AMESim)"] if paper else [])
    body = []
    for label, metric, unit, scale, quoted in ROWS:
        cells = [f"{r.metrics[metric] * scale:.4g}" if metric in r.metrics else "-" for r in runs.values()]
        if all(c == "-" for c in cells):
            continue
        body.append([f"{label} ({unit})", *cells] + ([quoted or "-"] if paper else []))
    extra = ["-"] if paper else []
    body.append(["wall time (s)", *[f"{r.wall_time_s:.3f}" for r in runs.values()], *extra])
    body.append(["complete", *["yes" if r.complete else f"NO (t = {r.end_time_s:.4g} s)" for r in runs.values()], *extra])
    body.append(["spec (docs/spec.md)",
                 *["pass" if r.spec["pass"] else f"FAIL ({len(r.spec['violations'])})" for r in runs.values()], *extra])
    width = [max(len(line[c]) for line in [head, *body]) for c in range(len(head))]
    lines = ["".join(f"{cell:<{width[c]}}" if c == 0 else f"  {cell:>{width[c]}}" for c, cell in enumerate(line))
             for line in [head, *body]]
    for r in runs.values():
        if not r.spec["pass"]:
            keys = ", ".join(f"{v['key']} (t = {v['value']:.4g} s)" if math.isnan(v["limit"])
                             else f"{v['key']} {v['value']:.4g} > {v['limit']:.4g}" for v in r.spec["violations"])
            lines.append(f"\n{r.controller} fails the spec: {keys}")
    return "\n".join(lines)


def fig5a(runs, name, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_x, ax_e) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    first = next(iter(runs.values()))
    ax_x.plot(first["t_s"], first["xd_m"] * 1e3, color="black", lw=2.5, label="x_d")
    error_max = max(abs(r["error_m"]).max() for r in runs.values())
    prefix, scale = ("µm", 1e6) if error_max < 1e-3 else ("mm", 1e3)
    for c, r in runs.items():
        colour = COLOURS.get(c)
        ax_x.plot(r["t_s"], r["x_m"] * 1e3, color=colour, lw=1.5, label=c)
        ax_e.plot(r["t_s"], r["error_m"] * scale, color=colour, lw=1.5, label=c)
    ax_x.set_ylabel("x (mm)")
    ax_e.set_ylabel(f"e = x - x_d ({prefix})")
    ax_e.set_xlabel("t (s)")
    for ax in (ax_x, ax_e):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    fig.suptitle(f"{name}: Fig 5a, tracking of the torque cylinder displacement")
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(out / f"fig5a_tracking.{ext}", dpi=120)
    plt.close(fig)


def is_paper_test(path):
    """The paper's load (eq. 28) and x_d = 0, as `cats compare` decides whether to quote the paper
    (the defaults of [load] and [reference] are those)."""
    with open(path, "rb") as f:
        t = tomllib.load(f)
    load, ref = t.get("load", {}), t.get("reference", {})
    return load.get("type", "paper") == "paper" and ref.get("type", "constant") == "constant" and \
        ref.get("value_m", 0.0) == 0.0


def main():
    here = pathlib.Path(__file__).resolve().parents[2]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(here / "scenarios" / "paper.toml"))
    parser.add_argument("--controllers", default=None, help="comma-separated (default: cats compare's)")
    parser.add_argument("--out", default=None)
    parser.add_argument("--no-figures", action="store_true")
    args = parser.parse_args()

    started = time.perf_counter()
    sc = cats.load(args.scenario)
    runs = cats.compare(sc, args.controllers)
    ran = time.perf_counter() - started
    paper = is_paper_test(args.scenario)
    print(f"{sc.name}: {sc.plant_model} plant, {sc.mode} control, {sc.duration_s:g} s\n")
    print(table(runs, paper))
    out = pathlib.Path(args.out) if args.out else pathlib.Path("results") / f"{sc.name}-python"
    if not args.no_figures:
        fig5a(runs, sc.name, out)
        print(f"\nfigure (PNG, SVG) in {out}")
    print(f"runs {ran:.3f} s, in all {time.perf_counter() - started:.3f} s")


if __name__ == "__main__":
    main()
