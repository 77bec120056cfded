#!/usr/bin/env python3
"""Adds white Gaussian measurement noise to columns of a cats trajectory.csv, as a machine's
sensors would show them (cats logs the plant's true x and P1; sensor noise in sampled mode reaches
only the controller). For docs/fit.md. Python's random.Random(seed).gauss: the same seed gives
the same noise with every Python 3.

usage: scripts/add-noise.py IN.csv OUT.csv SEED COLUMN=SIGMA ..."""
import csv, random, sys


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    src, dst, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
    sigmas = {}
    for item in sys.argv[4:]:
        name, _, value = item.partition("=")
        sigmas[name] = float(value)
    rng = random.Random(seed)
    with open(src, newline="") as f, open(dst, "w", newline="") as g:
        rows = csv.reader(f)
        out = csv.writer(g, lineterminator="\n")
        header = next(rows)
        missing = [c for c in sigmas if c not in header]
        if missing:
            sys.exit(f"{src}: no column {', '.join(missing)} (columns: {', '.join(header)})")
        index = {c: header.index(c) for c in sigmas}
        out.writerow(header)
        for row in rows:
            if row and row[0].startswith("#"):
                continue
            for c, i in index.items():
                row[i] = repr(float(row[i]) + sigmas[c] * rng.gauss(0.0, 1.0))
            out.writerow(row)


main()
