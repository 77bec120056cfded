#!/usr/bin/env python3
"""Runs every shipped scenario under each controller with an old and a new cats binary and
checks that trajectory.csv and metrics.json agree byte for byte, column by column, after the
renames of docs/columns.md (old name -> new name). Columns and metrics only the new binary has
are listed, not compared.

usage: scripts/compare-with-old.py OLD_CATS NEW_CATS [controllers, default pid,dobapc,adrc]"""
import csv, json, pathlib, subprocess, sys, tempfile

RENAMES = {"s": "s_mps", "b_hat": "b_hat_n_m_s"}


def metric_rename(key):
    for old, new in RENAMES.items():
        for suffix in ("", "_after_0p3s"):
            if key == f"max_abs_{old}{suffix}":
                return f"max_abs_{new}{suffix}"
    return key


def run(binary, scenario, controller, out):
    subprocess.run([binary, "run", str(scenario), "--controller", controller, "--out", str(out)],
                   check=False, capture_output=True)
    with open(out / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows, json.loads((out / "metrics.json").read_text())


def main():
    old_bin, new_bin = sys.argv[1], sys.argv[2]
    controllers = (sys.argv[3] if len(sys.argv) > 3 else "pid,dobapc,adrc").split(",")
    root = pathlib.Path(__file__).resolve().parent.parent
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        for scenario in sorted((root / "scenarios").glob("*.toml")):
            for c in controllers:
                o_rows, o_m = run(old_bin, scenario, c, tmp / f"old-{scenario.stem}-{c}")
                n_rows, n_m = run(new_bin, scenario, c, tmp / f"new-{scenario.stem}-{c}")
                o_head, n_head = o_rows[0], n_rows[0]
                problems = []
                if len(o_rows) != len(n_rows):
                    problems.append(f"{len(o_rows)} vs {len(n_rows)} lines")
                for i, name in enumerate(o_head):
                    new_name = RENAMES.get(name, name)
                    if new_name not in n_head:
                        problems.append(f"column {name} gone")
                        continue
                    j = n_head.index(new_name)
                    diff = sum(1 for a, b in zip(o_rows[1:], n_rows[1:])
                               if (a[i] if i < len(a) else a) != (b[j] if j < len(b) else b))
                    if diff:
                        problems.append(f"column {name}: {diff} rows differ")
                for key, value in o_m.items():
                    if key in ("wall_time_s", "scenario_file"):
                        continue
                    nk = metric_rename(key)
                    if nk not in n_m:
                        problems.append(f"metric {key} gone")
                    elif json.dumps(n_m[nk]) != json.dumps(value):
                        problems.append(f"metric {key}: {value} vs {n_m[nk]}")
                added = [h for h in n_head if h not in [RENAMES.get(x, x) for x in o_head]]
                status = "identical" if not problems else "DIFFERS: " + "; ".join(problems)
                print(f"{scenario.name:28s} {c:7s} {len(o_rows) - 1:6d} rows  {status}"
                      + (f"  (new columns: {', '.join(added)})" if added else ""))
                failures += bool(problems)
    sys.exit(1 if failures else 0)


main()
