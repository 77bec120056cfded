#!/usr/bin/env python3
"""The fault table of README.md and docs/faults.md (issue 11).

Each fault kind, one at a time, on the paper's test on the virtual rig (scenarios/paper-rig.toml,
continuous control) and on the PLC setting on the rig (scenarios/rig-plc.toml: Ts = 1 ms, one
sample of delay, the PLC sensor set), with PID, ADRC and dobapc; in the PLC setting also with the
safety net ([safety] enabled = true, docs/safety.md) when the build has it. Every fault is active
from ONSET_S to ONSET_S + DURATION_S of a 10 s run. For each run: max |e| from the onset to the end
(fault0_max_abs_error_m), the time from the onset until |e| is back within the spec's
max_abs_error_after_settle_m to the end (fault0_recovery_s; "never" when it is outside at the
end), and the spec verdict over the whole run (metrics.json "spec").

Usage: scripts/fault-table.py CATS OUT_DIR [--jobs N] [--only SUBSTRING]
Writes OUT_DIR/faults.csv and OUT_DIR/faults.md and prints the table and the wall time. Every
scenario file it runs is kept in OUT_DIR/scenarios (the base file plus one [[fault]] table), so a
row can be rerun alone with the command in faults.csv.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ONSET_S = 3.0
DURATION_S = 2.0

# (label, TOML body of the [[fault]] table without start/end, settings it applies to)
# Sizes are our choice: about what a real failure of that part does (docs/faults.md).
BOTH = ("rig", "plc")
PLC = ("plc",)
FAULTS = [
    ("stuck x", 'kind = "stuck"\ntarget = "x"', BOTH),
    ("stuck p1", 'kind = "stuck"\ntarget = "p1"', BOTH),
    ("stuck p2", 'kind = "stuck"\ntarget = "p2"', BOTH),
    ("bias x +0.1 mm", 'kind = "bias"\ntarget = "x"\noffset_m = 1e-4', BOTH),
    ("bias p1 +10 bar", 'kind = "bias"\ntarget = "p1"\noffset_pa = 1e6', BOTH),
    ("drift x 0.1 mm/s", 'kind = "drift"\ntarget = "x"\nrate_m_per_s = 1e-4', BOTH),
    ("gain v ×0.5", 'kind = "gain"\ntarget = "v"\nfactor = 0.5', BOTH),
    ("dropout x 20 % hold", 'kind = "dropout"\ntarget = "x"\nprobability = 0.2\nhold = "last"', PLC),
    ("dropout p1 20 % zero", 'kind = "dropout"\ntarget = "p1"\nprobability = 0.2\nhold = "zero"', PLC),
    ("noise burst p1 σ 5 bar", 'kind = "noise_burst"\ntarget = "p1"\nsigma_pa = 5e5', PLC),
    ("spikes x 1 mm at 5 Hz", 'kind = "spikes"\ntarget = "x"\namplitude_m = 1e-3\nrate_hz = 5.0', PLC),
    ("stuck spool", 'kind = "stuck_spool"', BOTH),
    ("null shift 0.5 V", 'kind = "null_shift"\noffset_v = 0.5', BOTH),
    ("dead zone ±0.5 V", 'kind = "dead_zone"\nband_v = 0.5', BOTH),
    ("valve gain ×0.5", 'kind = "gain_loss"\nfactor = 0.5', BOTH),
    ("broken wire → 0 V", 'kind = "broken_wire"\nfail_safe_v = 0.0', BOTH),
]
# The plant-side kinds, where the build has them (cats list shows the fault kinds).
PLANT_FAULTS = [
    ("spool bandwidth ×0.2", 'kind = "spool_bandwidth"\nfactor = 0.2', BOTH),
    ("supply sag → 150 bar in 0.5 s", 'kind = "supply_sag"\nsupply_pressure_pa = 1.5e7\nramp_s = 0.5', BOTH),
    ("supply sag → 30 bar in 0.5 s", 'kind = "supply_sag"\nsupply_pressure_pa = 3e6\nramp_s = 0.5', BOTH),
    ("internal leakage ×100", 'kind = "leakage"\nfactor = 100.0', BOTH),
    ("entrained air 2 %", 'kind = "air"\nair_fraction = 0.02', BOTH),
    ("relief stuck open", 'kind = "relief_stuck"\nstate = "open"', BOTH),
    ("relief stuck closed", 'kind = "relief_stuck"\nstate = "closed"', BOTH),
    ("load step +50 % design torque", 'kind = "load_step"\ntorque_nm = LOAD_STEP', BOTH),
    ("impacts 2 Hz, 20–50 % design", 'kind = "impacts"\nrate_hz = 2.0\nwidth_s = 0.05\namplitude_min_nm = LOAD_IMPACT_MIN\namplitude_max_nm = LOAD_IMPACT_MAX', BOTH),
]
SETTINGS = {"rig": "paper-rig.toml", "plc": "rig-plc.toml"}
CONTROLLERS = ["pid", "adrc", "dobapc"]


def run(cats, job):
    """One run; returns the row (a dict)."""
    out = job["out"]
    cmd = [cats, "run", job["scenario"], "--controller", job["controller"], "--out", out]
    started = time.monotonic()
    p = subprocess.run(cmd + job["sets"], capture_output=True, text=True)
    wall = time.monotonic() - started
    row = dict(setting=job["setting"], fault=job["fault"], controller=job["controller"], net=job["net"],
               wall_s=f"{wall:.2f}", command=" ".join(cmd + job["sets"]))
    try:
        m = json.load(open(os.path.join(out, "metrics.json")))
    except (OSError, ValueError):
        row.update(max_abs_error_after_onset_m="", recovery_s="", spec="error", complete="no",
                   error=(p.stderr.strip().splitlines() or ["?"])[-1])
        return row
    err = m.get("fault0_max_abs_error_m")
    rec = m.get("fault0_recovery_s")
    spec = m.get("spec", {})
    row.update(max_abs_error_after_onset_m="" if err is None else f"{err:.4g}",
               recovery_s="never" if rec is None else f"{rec:.3f}",
               spec="pass" if spec.get("pass") else "fail",
               complete="yes" if m.get("complete", True) else "no", error=m.get("error", ""))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cats")
    ap.add_argument("out")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--only", default="", help="run only the faults whose label contains this")
    a = ap.parse_args()
    cats = os.path.abspath(a.cats)
    os.makedirs(os.path.join(a.out, "scenarios"), exist_ok=True)

    listing = subprocess.run([cats, "list"], capture_output=True, text=True).stdout
    has_safety = "[safety]" in listing
    faults = FAULTS + PLANT_FAULTS
    # The design load: the peak of eq. (28), (7 + 3)·1e5 N on the 5 m load lever arm.
    design_nm = 10e5 * 5.0

    jobs = []
    for setting, base in SETTINGS.items():
        text = open(os.path.join(ROOT, "scenarios", base)).read()
        for label, body, where in faults:
            if setting not in where:
                continue
            body = (body.replace("LOAD_STEP", repr(0.5 * design_nm))
                    .replace("LOAD_IMPACT_MIN", repr(0.2 * design_nm)).replace("LOAD_IMPACT_MAX", repr(0.5 * design_nm)))
            slug = "".join(ch if ch.isalnum() else "_" for ch in label)
            file = os.path.join(a.out, "scenarios", f"{setting}-{slug}.toml")
            with open(file, "w") as f:
                f.write(text + f"\n[[fault]]\n{body}\nstart_s = {ONSET_S}\nduration_s = {DURATION_S}\n")
            for c in CONTROLLERS:
                nets = [False, True] if (setting == "plc" and has_safety) else [False]
                for net in nets:
                    jobs.append(dict(setting=setting, fault=label, controller=c, net="on" if net else "off",
                                     scenario=file, sets=["--set", "safety.enabled=true"] if net else [],
                                     out=os.path.join(a.out, "runs", f"{setting}-{slug}-{c}-{'net' if net else 'nonet'}")))
    jobs = [j for j in jobs if a.only in j["fault"]]
    started = time.monotonic()
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        rows = list(ex.map(lambda j: run(cats, j), jobs))
    wall = time.monotonic() - started

    keys = ["setting", "fault", "controller", "net", "max_abs_error_after_onset_m", "recovery_s", "spec", "complete",
            "wall_s", "error", "command"]
    with open(os.path.join(a.out, "faults.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)

    # One markdown row per (setting, fault, net): each controller's max |e| (mm), recovery, verdict.
    lines = [f"Faults from {ONSET_S:g} s for {DURATION_S:g} s of a 10 s run; max |e| after onset in mm / "
             "time to recover into ±0.05 mm (s) / spec verdict of the whole run. "
             f"{len(rows)} runs, {wall:.0f} s wall with {a.jobs} jobs.", "",
             "| setting | fault | net | " + " | ".join(CONTROLLERS) + " |",
             "|---|---|---|" + "---|" * len(CONTROLLERS)]
    seen = []
    for r in rows:
        k = (r["setting"], r["fault"], r["net"])
        if k not in seen:
            seen.append(k)
    for k in seen:
        cells = []
        for c in CONTROLLERS:
            r = next((r for r in rows if (r["setting"], r["fault"], r["net"]) == k and r["controller"] == c), None)
            if r is None:
                cells.append("")
            elif r["complete"] != "yes" or r["spec"] == "error":
                cells.append("diverged" if r["complete"] == "no" and r["spec"] != "error" else "error")
            else:
                e = r["max_abs_error_after_onset_m"]
                cells.append(f"{float(e) * 1e3:.3f} / {r['recovery_s']} / {r['spec']}" if e else "")
        setting = "paper-rig (continuous)" if k[0] == "rig" else "rig-plc (1 ms)"
        lines.append(f"| {setting} | {k[1]} | {k[2]} | " + " | ".join(cells) + " |")
    table = "\n".join(lines) + "\n"
    open(os.path.join(a.out, "faults.md"), "w").write(table)
    sys.stdout.write(table)
    return 0 if all(r["spec"] != "error" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
