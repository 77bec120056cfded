#!/usr/bin/python3
"""cats run, compare and sweep with --format mat and h5 against the CSV of the same run
(docs/formats.md): scipy.io.loadmat reads trajectory.mat and sweep.mat, h5py trajectory.h5 and
sweep.h5, with the same values (exactly: both are doubles, the CSV is shortest round-trip text),
the same columns in the same order, their units, the metrics of metrics.json, and the incomplete
mark of a run that diverged.

usage: check_formats.py CATS SCENARIOS_DIR WORK_DIR [--long DURATION_S]
--long: also a run of DURATION_S at 1 ms output written as MAT under /usr/bin/time -v, whose peak
RSS must stay below half of the table's size (the writer keeps one column, not the table).
"""
import csv
import json
import math
import os
import struct
import subprocess
import sys

import h5py
import numpy as np
import scipy.io

CATS, SCENARIOS, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
PAPER = os.path.join(SCENARIOS, "paper.toml")
failures = []

# The SI units of dobapc's columns (docs/columns.md), written out here independently of cats.
UNITS = {"t_s": "s", "xd_m": "m", "x_m": "m", "v_mps": "m/s", "p1_pa": "Pa", "p2_pa": "Pa", "u_v": "V",
         "load_torque_nm": "N*m", "error_m": "m", "v_hat_mps": "m/s", "t_hat_nm": "N*m", "b_hat_n_m_s": "N*m*s",
         "s_mps": "m/s", "y3_pa": "Pa", "z3_pa": "Pa", "v_tilde_mps": "m/s",
         "integral_error_m_s": "m*s"}


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def cats(*args, expect=0):
    r = subprocess.run([CATS, *args], capture_output=True, text=True)
    check(r.returncode == expect, f"cats {' '.join(args)}: exit {r.returncode}, expected {expect}\n{r.stderr}")
    return r


def read_csv(path):
    """Header, columns as float arrays (the text read back exactly), and the incomplete line."""
    with open(path, newline="") as f:
        lines = f.read().splitlines()
    incomplete = None
    if lines and lines[-1].startswith("# incomplete:"):
        incomplete = lines.pop()[len("# incomplete: "):]
    rows = list(csv.reader(lines))
    header = rows[0]
    cols = {h: np.array([float(r[i]) for r in rows[1:]], dtype=np.float64) for i, h in enumerate(header)}
    return header, cols, incomplete


def bits_equal(a, b):
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def numeric_metrics(path):
    with open(path) as f:
        j = json.load(f)
    skip = {"complete", "interrupted", "integrator_steps", "end_time_s", "duration_s", "wall_time_s"}
    return {k: float(v) for k, v in j.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in skip}


def check_mat(mat_path, header, cols, incomplete, metrics_json=None):
    m = scipy.io.loadmat(mat_path)
    names = [str(c[0]) for c in m["columns"].ravel()]
    check(names == header, f"{mat_path}: columns {names} != CSV header {header}")
    units = m["units"]
    for h in header:
        check(bits_equal(m[h], cols[h]), f"{mat_path}: {h} differs from the CSV")
        check(m[h].shape == (len(cols[h]), 1), f"{mat_path}: {h} has shape {m[h].shape}")
        if h in UNITS:
            u = units[h][0, 0]
            got = str(u[0]) if u.size else ""
            check(got == UNITS[h], f"{mat_path}: unit of {h} is {got!r}, expected {UNITS[h]!r}")
    if incomplete is None:
        check("incomplete" not in m, f"{mat_path}: marked incomplete but the CSV is not")
    else:
        check("incomplete" in m and str(m["incomplete"][0]) == incomplete,
              f"{mat_path}: incomplete {m.get('incomplete')} != CSV's {incomplete!r}")
    if metrics_json is not None:
        s = m["metrics"]
        for k, v in numeric_metrics(metrics_json).items():
            check(k in s.dtype.names, f"{mat_path}: metric {k} missing")
            if k in s.dtype.names:
                got = float(s[k][0, 0].ravel()[0])
                check(got == v or (math.isnan(got) and math.isnan(v)), f"{mat_path}: metric {k} {got} != {v}")


def check_h5(h5_path, header, cols, incomplete, metrics_json=None):
    with h5py.File(h5_path, "r") as f:
        names = [str(c) for c in f.attrs["columns"]]
        check(names == header, f"{h5_path}: columns {names} != CSV header {header}")
        # h5py 3.7 lists a group's members by name; the order is the attribute's (and the file's
        # creation order, for tools that read it).
        datasets = sorted(k for k in f.keys() if isinstance(f[k], h5py.Dataset))
        check(datasets == sorted(header), f"{h5_path}: datasets {datasets}")
        order = []
        f.id.links.iterate(lambda name: order.append(name.decode()), idx_type=h5py.h5.INDEX_CRT_ORDER)
        check([n for n in order if n in header] == header, f"{h5_path}: creation order {order}")
        for h in header:
            d = f[h]
            check(bits_equal(d[()], cols[h]), f"{h5_path}: {h} differs from the CSV")
            if h in UNITS:
                check(d.attrs["unit"] == UNITS[h], f"{h5_path}: unit of {h} is {d.attrs['unit']!r}")
            if metrics_json is not None:  # a trajectory: chunked and compressed
                check(d.chunks == (4096,) and d.compression == "gzip", f"{h5_path}: {h} {d.chunks} {d.compression}")
        if incomplete is None:
            check("incomplete" not in f.attrs, f"{h5_path}: marked incomplete but the CSV is not")
        else:
            check(f.attrs.get("incomplete") == incomplete,
                  f"{h5_path}: incomplete {f.attrs.get('incomplete')!r} != CSV's {incomplete!r}")
        if metrics_json is not None:
            g = f["metrics"].attrs
            for k, v in numeric_metrics(metrics_json).items():
                got = float(g[k]) if k in g else None
                check(got is not None and (got == v or (math.isnan(got) and math.isnan(v))),
                      f"{h5_path}: metric {k} {got} != {v}")


def run_three(tag, args, expect=0):
    for fmt in ("csv", "mat", "h5"):
        cats("run", PAPER, *args, "--format", fmt, "--out", os.path.join(WORK, tag, fmt), expect=expect)
    header, cols, incomplete = read_csv(os.path.join(WORK, tag, "csv", "trajectory.csv"))
    for fmt in ("mat", "h5"):
        d = os.path.join(WORK, tag, fmt)
        check(not os.path.exists(os.path.join(d, "trajectory.csv")), f"{d}: a trajectory.csv beside the {fmt}")
        check(os.path.exists(os.path.join(d, "metrics.json")), f"{d}: no metrics.json")
        with open(os.path.join(d, "metrics.json")) as a, open(os.path.join(WORK, tag, "csv", "metrics.json")) as b:
            ja, jb = json.load(a), json.load(b)
            ja.pop("wall_time_s"), jb.pop("wall_time_s")
            check(ja == jb, f"{d}/metrics.json differs from the CSV run's")
    check_mat(os.path.join(WORK, tag, "mat", "trajectory.mat"), header, cols, incomplete,
              os.path.join(WORK, tag, "mat", "metrics.json"))
    check_h5(os.path.join(WORK, tag, "h5", "trajectory.h5"), header, cols, incomplete,
             os.path.join(WORK, tag, "h5", "metrics.json"))
    return len(cols["t_s"]), incomplete


# 1. A run of dobapc (its states and signals too), 3 s at 1 ms: 3001 rows, a partial last chunk.
rows, incomplete = run_three("run", ["--controller", "dobapc", "--set", "scenario.duration_s=3"])
check(rows == 3001 and incomplete is None, f"run: {rows} rows, incomplete {incomplete!r}")

# 2. A run that diverges (rk4 at 50 ms, tests/test_cli.cpp): exit 3, every file marked incomplete.
rows, incomplete = run_three("diverged", ["--set", "integrator.method=rk4", "--set", "integrator.step_s=0.05",
                                          "--set", "scenario.output_period_s=0.1"], expect=3)
check(incomplete is not None and incomplete.startswith("diverged at t = "), f"diverged: {incomplete!r}")

# 3. compare: one file per controller, as the CSVs are laid out.
for fmt in ("csv", "h5", "mat"):
    cats("compare", PAPER, "--controllers", "pid,dobapc", "--no-figures", "--set", "scenario.duration_s=0.5",
         "--format", fmt, "--out", os.path.join(WORK, "compare", fmt))
for c in ("pid", "dobapc"):
    header, cols, incomplete = read_csv(os.path.join(WORK, "compare", "csv", c, "trajectory.csv"))
    check_h5(os.path.join(WORK, "compare", "h5", c, "trajectory.h5"), header, cols, incomplete,
             os.path.join(WORK, "compare", "h5", c, "metrics.json"))
    check_mat(os.path.join(WORK, "compare", "mat", c, "trajectory.mat"), header, cols, incomplete,
              os.path.join(WORK, "compare", "mat", c, "metrics.json"))

# 4. sweep: sweep.csv's table as sweep.mat and sweep.h5 (wall_time_s aside, which differs per run).
sweep_args = ["--set", "pid.kp_v_per_m=1000,2000", "--set", "scenario.duration_s=0.3", "--controllers", "pid,dobapc",
              "--no-figures", "--jobs", "1"]
for fmt in ("csv", "mat", "h5"):
    cats("sweep", PAPER, *sweep_args, "--format", fmt, "--out", os.path.join(WORK, "sweep", fmt))
with open(os.path.join(WORK, "sweep", "csv", "sweep.csv"), newline="") as f:
    table = list(csv.reader(f))
header, body = table[0], table[1:]
TEXT = {"pid.kp_v_per_m", "controller", "error", "spec_violations"}
m = scipy.io.loadmat(os.path.join(WORK, "sweep", "mat", "sweep.mat"))
with h5py.File(os.path.join(WORK, "sweep", "h5", "sweep.h5"), "r") as h:
    check([str(c) for c in h.attrs["columns"]] == header, "sweep.h5: columns")
    check([str(c[0]) for c in m["columns"].ravel()] == header, "sweep.mat: columns")
    for i, name in enumerate(header):
        if name == "wall_time_s":
            continue
        cells = [r[i] for r in body]
        var = "".join(ch if ch.isalnum() else "_" for ch in name)
        if name in TEXT:
            want = cells
            got_mat = [str(c[0]) if c.size else "" for c in m[var].ravel()]
            got_h5 = [s.decode() if isinstance(s, bytes) else str(s) for s in h[name][()]]
            check(got_mat == want, f"sweep.mat: {name} {got_mat} != {want}")
            check(got_h5 == want, f"sweep.h5: {name} {got_h5} != {want}")
        else:
            want = [1.0 if c == "true" else 0.0 if c == "false" else float(c) if c else float("nan") for c in cells]
            check(bits_equal(m[var], want), f"sweep.mat: {name} {m[var].ravel()} != {want}")
            check(bits_equal(h[name][()], want), f"sweep.h5: {name} {h[name][()]} != {want}")
    check(h["max_abs_error_m"].attrs["unit"] == "m", "sweep.h5: unit of max_abs_error_m")
    check(str(m["units"]["max_abs_error_m"][0, 0][0]) == "m", "sweep.mat: unit of max_abs_error_m")

# 5. A bad --format is invalid input (exit 2), and nothing is written.
r = cats("run", PAPER, "--format", "xlsx", "--out", os.path.join(WORK, "bad"), expect=2)
check("xlsx" in r.stderr and not os.path.exists(os.path.join(WORK, "bad")), f"--format xlsx: {r.stderr}")

# 6. --long: a long run as MAT in bounded memory.
if "--long" in sys.argv:
    duration = float(sys.argv[sys.argv.index("--long") + 1])
    out = os.path.join(WORK, "long")
    r = subprocess.run(["/usr/bin/time", "-v", CATS, "run", PAPER, "--controller", "dobapc", "--format", "mat",
                        "--set", f"scenario.duration_s={duration:g}", "--out", out], capture_output=True, text=True)
    check(r.returncode == 0, f"long run: exit {r.returncode}\n{r.stderr}")
    rss_kib = int(next(l for l in r.stderr.splitlines() if "Maximum resident set size" in l).split()[-1])
    m = scipy.io.loadmat(os.path.join(out, "trajectory.mat"), variable_names=["t_s", "columns"])
    rows, ncols = m["t_s"].shape[0], m["columns"].size
    table_kib = rows * ncols * 8 / 1024
    print(f"long run: {rows} rows x {ncols} columns = {table_kib / 1024:.1f} MiB of doubles; "
          f"peak RSS {rss_kib / 1024:.1f} MiB; trajectory.mat {os.path.getsize(os.path.join(out, 'trajectory.mat'))} B")
    check(rows == round(duration * 1000) + 1, f"long run: {rows} rows")
    check(rss_kib < table_kib / 2, f"long run: peak RSS {rss_kib} KiB, the table is {table_kib:.0f} KiB")
    check(m["t_s"][-1, 0] == duration, f"long run: last t_s {m['t_s'][-1, 0]}")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all format checks passed")
