#!/usr/bin/env python3
"""Writes scenarios/shadow/observe-load.csv, the cutting force of the shadow-mode walk-through (docs/observe.md).

Not a measurement: a synthetic force, our assumption. The paper's eq. (28) shape (a 1 s rise, then
7e5 - 3e5 sin(0.5 pi t) N), plus a 3.3 Hz cutting ripple of 3 %, and a boulder: +1.5e5 N from 6 s to
7.5 s with 0.2 s ramps. 10 ms rows; the csv signal interpolates linearly between them.
"""
import math
import pathlib

rows = ["t_s,force_n"]
for k in range(0, 1001):
    t = k * 0.01
    base = (2 - 2 * math.cos(math.pi * t)) * 1e5 if t < 1 else (7 - 3 * math.sin(0.5 * math.pi * t)) * 1e5
    ripple = 0.03 * base * math.sin(2 * math.pi * 3.3 * t)
    boulder = 1.5e5 * min(1.0, max(0.0, min((t - 6.0) / 0.2, (7.5 - t) / 0.2)))
    rows.append(f"{t:.2f},{base + ripple + boulder:.1f}")
out = pathlib.Path(__file__).resolve().parent.parent / "scenarios" / "shadow" / "observe-load.csv"
out.write_text("\n".join(rows) + "\n")
