"""cats in Python: the cutterhead anti-torque system's scenarios, runs, comparisons, linearisations
and sweeps, with the names and options of the ``cats`` command (docs/python.md).

    import cats
    run = cats.run("scenarios/paper.toml", controller="dobapc")
    run["error_m"]            # a NumPy array per column (run.columns: all of them, by name)
    run.metrics["rms_error_m"]
    run.frame                 # a pandas DataFrame (when pandas is installed)

A scenario is a file path, a ``cats.Scenario`` (``cats.load``, ``cats.loads`` for TOML text,
``cats.from_dict``) or a dict. Input errors raise ``cats.ScenarioError``, a ``ValueError``, with
the command's message (file:line: section.key: ...). The C++ runs release the GIL, so runs in
threads go in parallel; Ctrl-C stops a run at its next step and raises ``KeyboardInterrupt``.
"""
import csv
import io
import math
import os
import pathlib
import tempfile

import numpy as np

from . import _cats
from ._cats import Measurement, Reference, ScenarioError, controller_names, default_compare_controllers, plant_names

ScenarioError.__module__ = "cats"  # raised as cats.ScenarioError, a ValueError

__all__ = [
    "Scenario", "Run", "Linearization", "Sweep", "ScenarioError", "Measurement", "Reference",
    "Tune", "load", "loads", "from_dict", "run", "compare", "linearize", "sweep", "montecarlo", "tune", "fit", "Fit",
    "controller_names", "default_compare_controllers", "plant_names", "to_toml",
]


def _strings(value, what):
    """A list of str from None, one str or a sequence of them (--set, --overlay, … are repeatable)."""
    if value is None:
        return []
    if isinstance(value, (str, os.PathLike)):
        return [os.fspath(value)]
    out = [os.fspath(v) for v in value]
    for v in out:
        if not isinstance(v, str):
            raise TypeError(f"{what}: expected str, got {type(v).__name__}")
    return out


class Scenario:
    """A scenario: where it comes from (a file or TOML text) and the --set, --perturb and
    --overlay options it was loaded with. Loading validates it; each call that runs it loads it
    again with that call's options added."""

    def __init__(self, source, set=(), perturb=(), overlay=()):
        self._source = source
        self.set = _strings(set, "set")
        self.perturb = _strings(perturb, "perturb")
        self.overlay = _strings(overlay, "overlay")
        info = _cats.load(source, self.set, self.perturb, self.overlay)
        self.name = info["name"]
        self.file = info["file"]
        self.description = info["description"]
        self.plant_model = info["plant_model"]
        self.controller = info["controller"]
        self.mode = info["mode"]
        self.duration_s = info["duration_s"]
        self.output_period_s = info["output_period_s"]
        self.sample_period_s = info["sample_period_s"]
        self.seed = info["seed"]
        self.warnings = info["warnings"]
        self._text = None

    @property
    def path(self):
        """The scenario file, or None for a scenario from text or a dict."""
        return self._source.path

    def _file_for_sweep(self, keep):
        """A file the sweep can reload per grid point: the scenario's own, or its text written to a
        temporary folder (named after the scenario, so that its default name is kept)."""
        if self._source.path is not None:
            return self._source.path
        folder = tempfile.TemporaryDirectory(prefix="cats-")
        keep.append(folder)
        stem = pathlib.Path(self.file).stem or "scenario"
        if stem.startswith("<") and stem.endswith(">"):
            stem = stem[1:-1] or "scenario"
        path = pathlib.Path(folder.name) / f"{stem}.toml"
        path.write_text(self._text, encoding="utf-8")
        return str(path)

    def __repr__(self):
        return f"cats.Scenario({self.name!r}, file={self.file!r}, plant={self.plant_model!r}, mode={self.mode!r})"


def load(path, set=(), perturb=(), overlay=()):
    """A scenario file, as ``cats run PATH --set … --perturb … --overlay …`` reads it."""
    return Scenario(_cats.Source(os.fspath(path), "", ""), set, perturb, overlay)


def loads(text, file="<string>", set=(), perturb=(), overlay=()):
    """A scenario from TOML text. ``file`` names it in error messages, gives it its default name
    (the stem) and is where relative paths in it (a CSV load) start from."""
    sc = Scenario(_cats.Source(None, text, os.fspath(file)), set, perturb, overlay)
    sc._text = text
    return sc


def from_dict(table, file="<dict>", set=(), perturb=(), overlay=()):
    """A scenario from a dict of sections ({"plant": {"bulk_modulus_pa": 8e8}, "fault": [{…}]}),
    written as TOML (to_toml) and read as loads() reads it: error lines are the TOML's."""
    return loads(to_toml(table), file, set, perturb, overlay)


def _scenario(scenario):
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return from_dict(scenario)
    if isinstance(scenario, (str, os.PathLike)):
        return load(scenario)
    raise TypeError(f"scenario: expected a path, a cats.Scenario or a dict, got {type(scenario).__name__}")


# --- dict -> TOML ---------------------------------------------------------------------------------

def _toml_key(key):
    key = str(key)
    if key and all(c.isalnum() or c in "_-" for c in key) and key.isascii():
        return key
    return _toml_string(key)


def _toml_string(s):
    out = ['"']
    for c in s:
        if c == '"' or c == "\\":
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04X}")
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def _toml_value(v, where):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # the shortest text that reads back to the same double
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x, where) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x, where)}" for k, x in v.items()) + "}"
    raise TypeError(f"{where}: a {type(v).__name__} has no TOML form")


def _is_table_array(v):
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def to_toml(table):
    """The TOML text of a dict of sections: values first, then [tables] (nested ones as
    [a.b]), then [[arrays of tables]] such as [[fault]]."""
    lines = []

    def emit(d, prefix):
        plain = [(k, v) for k, v in d.items() if not isinstance(v, dict) and not _is_table_array(v)]
        for k, v in plain:
            lines.append(f"{_toml_key(k)} = {_toml_value(v, '.'.join(prefix + [str(k)]))}")
        for k, v in d.items():
            if isinstance(v, dict):
                name = prefix + [_toml_key(k)]
                lines.append("")
                lines.append("[" + ".".join(name) + "]")
                emit(v, name)
        for k, v in d.items():
            if _is_table_array(v):
                name = prefix + [_toml_key(k)]
                for item in v:
                    lines.append("")
                    lines.append("[[" + ".".join(name) + "]]")
                    emit(item, name)

    if not isinstance(table, dict):
        raise TypeError(f"from_dict: expected a dict of sections, got {type(table).__name__}")
    emit(table, [])
    return "\n".join(lines).lstrip("\n") + "\n"


# --- Results --------------------------------------------------------------------------------------

def _frame(columns):
    try:
        import pandas
    except ImportError as e:
        raise ImportError("cats: a DataFrame needs pandas (Debian python3-pandas); .columns has the arrays") from e
    return pandas.DataFrame(columns, copy=False)


class Run:
    """One run: its columns (docs/columns.md) as NumPy arrays, its metrics (metrics.json's) as a
    dict, and how it ended. ``run["x_m"]`` is one column; ``run.frame`` all of them in pandas."""

    def __init__(self, d):
        data = d.pop("data")
        self.column_names = list(d.pop("column_names"))
        self.columns = {name: data[i] for i, name in enumerate(self.column_names)}
        self.__dict__.update(d)

    def __getitem__(self, column):
        return self.columns[column]

    def __contains__(self, column):
        return column in self.columns

    def __len__(self):
        return len(self.columns["t_s"]) if self.columns else 0

    @property
    def frame(self):
        return _frame(self.columns)

    def __repr__(self):
        how = "complete" if self.complete else ("INTERRUPTED" if self.interrupted else "INCOMPLETE")
        return (f"<cats.Run {self.scenario} / {self.controller}: {how}, {len(self)} rows, "
                f"{self.wall_time_s:.3f} s wall>")


class Linearization:
    """``cats linearize``'s result: eigenvalues (or, sampled, multipliers) as complex arrays, the
    state, the Jacobian, and whether the loop is unstable or marginal."""

    def __init__(self, d):
        self.__dict__.update(d)

    def __repr__(self):
        what = "multipliers" if self.sampled else "eigenvalues"
        return f"<cats.Linearization {self.scenario} / {self.controller} at t = {self.at_s} s: {what} {getattr(self, what)}>"


def _number(text):
    try:
        return float(text)
    except ValueError:
        return None


def _is_integer(text):
    t = text[1:] if text[:1] in "+-" else text
    return t.isdigit() and t.isascii()


class Sweep:
    """``cats sweep``'s sweep.csv as columns: an int64 array for a column of integers (seed, draw,
    integrator_steps), a float array for a column of numbers (NaN where empty), bool for complete
    and spec_pass, an object array of str otherwise (controller, error, the swept values)."""

    def __init__(self, csv_text):
        self.csv = csv_text
        reader = csv.reader(io.StringIO(csv_text))
        header = next(reader)
        rows = [r for r in reader if r and not r[0].startswith("#")]
        self.column_names = header
        self.columns = {}
        for i, name in enumerate(header):
            cells = [r[i] if i < len(r) else "" for r in rows]
            numbers = [math.nan if c == "" else _number(c) for c in cells]
            if name in ("complete", "spec_pass"):
                self.columns[name] = np.array([c == "true" for c in cells], dtype=bool)
            elif name in ("seed", "draw", "integrator_steps") and all(_is_integer(c) for c in cells):
                self.columns[name] = np.array([int(c) for c in cells], dtype=np.int64)  # seed, draw, steps
            elif name != "controller" and all(n is not None for n in numbers) and any(c != "" for c in cells):
                self.columns[name] = np.array(numbers, dtype=float)
            else:
                self.columns[name] = np.array(cells, dtype=object)

    def __getitem__(self, column):
        return self.columns[column]

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def frame(self):
        return _frame(self.columns)

    def __repr__(self):
        return f"<cats.Sweep {len(self)} runs, columns {self.column_names}>"


# --- The commands ---------------------------------------------------------------------------------

def _controllers(value):
    """--controllers: "a,b" or a list; the command's messages for an empty or repeated name."""
    if value is None:
        return default_compare_controllers()
    text = value if isinstance(value, str) else ",".join(value)
    names = text.split(",")
    seen = []
    for n in names:
        if n == "":
            raise ScenarioError(f"--controllers '{text}': expected comma-separated names, got an empty one")
        if n in seen:
            raise ScenarioError(f"--controllers '{text}': '{n}' is named twice")
        seen.append(n)
    return seen


def run(scenario, controller=None, *, set=(), perturb=(), overlay=()):
    """``cats run``: one controller on the scenario; a Run. controller: a registered name
    (cats.controller_names(); None: the scenario's [control] controller) or a Python object with
    the controller's methods (sampled mode only; docs/python.md)."""
    sc = _scenario(scenario)
    d = _cats.run(sc._source, controller, sc.set + _strings(set, "set"), sc.perturb + _strings(perturb, "perturb"),
                  sc.overlay + _strings(overlay, "overlay"))
    return Run(d)


def compare(scenario, controllers=None, *, set=(), overlay=()):
    """``cats compare``: each controller (default: cats.default_compare_controllers()) on the
    scenario, in order; a dict controller -> Run."""
    sc = _scenario(scenario)
    runs = _cats.compare(sc._source, _controllers(controllers), sc.set + _strings(set, "set"),
                         sc.overlay + _strings(overlay, "overlay"))
    return {r["controller"]: Run(r) for r in runs}


def linearize(scenario, controller=None, *, at=5.0, sampled=False, set=(), overlay=()):
    """``cats linearize``: the closed loop linearised about the state a continuous-control run
    reaches at ``at`` seconds (sampled=True: the sampled loop's map over one period)."""
    sc = _scenario(scenario)
    return Linearization(_cats.linearize(sc._source, controller, float(at), bool(sampled),
                                         sc.set + _strings(set, "set"), sc.overlay + _strings(overlay, "overlay")))


def sweep(scenario, *, set=(), sample=(), runs=0, seed=1, lhs=False, controllers=None, seeds=1, jobs=0,
          max_runs=_cats.default_max_runs, overlay=()):
    """``cats sweep``: the grid of every ``set`` ("KEY=V1,V2,…") × seeds × controllers, and with
    ``sample`` ("KEY=DIST", e.g. "plant.bulk_modulus_pa=normal(1e9, 1e8)") ``runs`` Monte Carlo
    draws per grid point; a Sweep (sweep.csv's columns). jobs: threads (0: one per hardware
    thread). A scenario's own --set options are not applied (as the command, a sweep starts from
    the file and its overlays); one from text is written to a temporary file first."""
    sc = _scenario(scenario)
    sets, samples = _strings(set, "set"), _strings(sample, "sample")
    if not sets and not samples:
        raise ScenarioError("--set KEY=V1,V2,… or --sample KEY=DIST is required (at least one swept or sampled key)")
    if not samples and (runs != 0 or lhs):
        raise ScenarioError("--runs and --lhs need --sample KEY=DIST")
    if sc.set or sc.perturb:
        raise ScenarioError("sweep: the scenario was loaded with set/perturb options; sweep a scenario without "
                            "them (pass the swept keys as set=[\"KEY=V1,V2\"])")
    keep = []
    try:
        path = sc._file_for_sweep(keep)
        text = _cats.sweep(path, sets, samples, int(runs), int(seed), bool(lhs), _controllers(controllers),
                           int(seeds), int(jobs), int(max_runs), sc.overlay + _strings(overlay, "overlay"))
    finally:
        for folder in keep:
            folder.cleanup()
    return Sweep(text)


def montecarlo(scenario, sample, runs, *, seed=1, lhs=False, controllers=None, set=(), **options):
    """``cats sweep --sample … --runs N``: Monte Carlo of the sampled keys (docs/montecarlo.md)."""
    return sweep(scenario, set=set, sample=sample, runs=runs, seed=seed, lhs=lhs, controllers=controllers, **options)


class Tune:
    """``cats tune``'s result: ``best`` (gain key -> value), ``best_objective``, ``history`` (one
    column per field of history.csv, ``history_frame`` in pandas), ``before`` and ``after`` (each
    case's run at the scenario's gains and at the best ones) and ``overlay``, tuned.toml's text."""

    def __init__(self, d):
        self.__dict__.update(d)

    @property
    def history_frame(self):
        return _frame(self.history)

    def __repr__(self):
        return f"<cats.Tune {self.controller}: best {self.best}, objective {self.best_objective:.6g}>"


def tune(scenarios, controller, gain, *, set=(), sample=(), runs=0, sample_seed=1, lhs=False, budget=200,
         global_fraction=0.6, seed=1, jobs=0, quantile=1.0, local="sbplx", weight_error=1.0, weight_effort=0.01):
    """``cats tune SCENARIO… --controller NAME --gain KEY=LO:HI[:log] …`` (docs/tune.md): the
    controller's keys tuned to the scenarios' [spec], robustly over scenarios × ``set`` grid ×
    ``sample`` draws; a Tune. Writes no files (``result.overlay`` is tuned.toml's text)."""
    if isinstance(scenarios, (str, os.PathLike, Scenario)):
        scenarios = [scenarios]
    keep, files = [], []
    try:
        for s in scenarios:
            sc = s if isinstance(s, Scenario) else None
            if sc is not None and (sc.set or sc.perturb or sc.overlay):
                raise ScenarioError("tune: a scenario loaded with set/perturb/overlay options; tune its file "
                                    "(pass grid keys as set=[\"KEY=V1,V2\"])")
            files.append(sc._file_for_sweep(keep) if sc is not None else os.fspath(s))
        d = _cats.tune(files, controller, _strings(gain, "gain"), _strings(set, "set"), _strings(sample, "sample"),
                       int(runs), int(sample_seed), bool(lhs), int(budget), float(global_fraction), int(seed),
                       int(jobs), float(quantile), str(local), float(weight_error), float(weight_effort))
    finally:
        for folder in keep:
            folder.cleanup()
    return Tune(d)


class Fit:
    """``cats fit``'s result: ``estimates`` (key -> value), ``parameters`` (each with its σ, bounds,
    identifiability), ``correlation`` (n × n), ``singular_values``, ``cost``, ``status``;
    ``t_s``, ``measured`` and ``fitted`` (per output, per log row) for a plot; ``overrides``, the
    --set options that give the estimates."""

    def __init__(self, d):
        self.__dict__.update(d)

    def __repr__(self):
        return f"<cats.Fit {self.status}: {self.estimates}, cost {self.cost:.6g}>"


def fit(log, scenario, param, *, set=(), outputs=None, scale=(), load="log", initial="log", max_simulations=2000):
    """``cats fit LOG --scenario S --param KEY=LO:HI …`` (docs/fit.md): plant parameters estimated
    from a logged run (a cats trajectory.csv is one); a Fit. Writes no files."""
    if isinstance(scenario, Scenario):
        if scenario.path is None or scenario.set or scenario.perturb or scenario.overlay:
            raise ScenarioError("fit: the scenario must be a file loaded without options (pass set=[…])")
        scenario = scenario.path
    outs = [] if outputs is None else (outputs.split(",") if isinstance(outputs, str) else list(outputs))
    return Fit(_cats.fit(os.fspath(log), os.fspath(scenario), _strings(set, "set"), _strings(param, "param"), outs,
                         _strings(scale, "scale"), str(load), str(initial), int(max_simulations)))
