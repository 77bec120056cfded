#!/usr/bin/python3
"""A sweep in pandas, cell by cell (each "# %%" is a notebook cell: Jupyter, VS Code and Spyder run
them one at a time; as a script it runs them all):

    PYTHONPATH=build/python /usr/bin/python3 examples/python/sweep_walkthrough.py [--quick]

How does the PLC's sample period change the paper's controller, and which discretisation of it
holds the spec? The same sweep as the header of scenarios/paper-plc.toml, from Python.
"""
# %% The sweep: every sample period × both discretisations of dobapc × 3 noise seeds
import pathlib
import sys

import cats

here = pathlib.Path(__file__).resolve().parents[2]
scenario = cats.load(here / "scenarios" / "paper-plc.toml")
quick = "--quick" in sys.argv  # a 1 s run and fewer points, for the test
periods = "1e-4,1e-3,5e-3" if quick else "1e-4,2e-4,5e-4,1e-3,2e-3,5e-3"
sweep = cats.sweep(scenario,
                   set=[f"control.sample_period_s={periods}", "dobapc.discretisation=euler,zoh"]
                       + (["scenario.duration_s=1"] if quick else []),
                   controllers="dobapc", seeds=2 if quick else 3)
df = sweep.frame
print(f"{len(df)} runs; columns: {', '.join(df.columns[:8])}, …")

# %% One row per run: the swept values are text (the --set syntax), the metrics numbers
df["sample_period_ms"] = df["control.sample_period_s"].astype(float) * 1e3
df["discretisation"] = df["dobapc.discretisation"]
print(df[["sample_period_ms", "discretisation", "seed", "max_abs_error_after_0p3s_m", "spec_pass"]].head())

# %% The settled error against the period, worst over the seeds, in µm
worst = (df.groupby(["sample_period_ms", "discretisation"])["max_abs_error_after_0p3s_m"].max() * 1e6).unstack()
print("\nmax |e| after 0.3 s (µm), worst of the seeds:")
print(worst.round(3).to_string())

# %% Which points hold the spec (docs/spec.md) on every seed
holds = df.groupby(["sample_period_ms", "discretisation"])["spec_pass"].all().unstack()
print("\nspec holds on every seed:")
print(holds.to_string())

# %% What the failing runs violate
failing = df.loc[~df["spec_pass"], ["sample_period_ms", "discretisation", "seed", "spec_violations"]]
print("\nfailing runs:" if len(failing) else "\nno run fails the spec")
if len(failing):
    print(failing.to_string(index=False))
