"""The Python module against the command: the same numbers, the same messages (ctest python_pytest;
PYTHONPATH=build/python, CATS_BIN=build/cats, CATS_SOURCE_DIR=the source tree)."""
import concurrent.futures
import csv
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time
import tomllib

import numpy as np
import pytest

import cats

SRC = pathlib.Path(os.environ.get("CATS_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CATS = os.environ.get("CATS_BIN", str(SRC / "build" / "cats"))
PAPER = SRC / "scenarios" / "paper.toml"
PLC = SRC / "scenarios" / "paper-plc.toml"
SHORT = "scenario.duration_s=1.0"  # a second of the paper's test: every column moves, the test stays fast


def cli(*args, cwd=None):
    """Runs the command with an argument vector; (exit status, stdout, stderr)."""
    env = dict(os.environ, CATS_PROGRESS_INTERVAL_S="0")
    p = subprocess.run([CATS, *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env, timeout=300)
    return p.returncode, p.stdout, p.stderr


def read_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    return rows[0], rows[1:]


def cli_error(*args):
    """The message of `cats … ` refusing its input: exit 2, "cats: error: MESSAGE" on stderr."""
    status, _, err = cli(*args)
    assert status == 2, err
    lines = [l for l in err.splitlines() if l.startswith("cats: error: ")]
    assert len(lines) == 1, err
    return lines[0][len("cats: error: "):]


# --- The same numbers as the command's files --------------------------------------------------------

@pytest.mark.parametrize("scenario,controller", [(PAPER, "dobapc"), (PAPER, "pid"), (PLC, "dobapc"), (PLC, "adrc")])
def test_run_arrays_equal_the_cli_csv_to_the_last_digit(tmp_path, scenario, controller):
    status, _, err = cli("run", scenario, "--controller", controller, "--set", SHORT, "--out", tmp_path / "r")
    assert status == 0, err
    header, rows = read_csv(tmp_path / "r" / "trajectory.csv")
    run = cats.run(scenario, controller, set=[SHORT])
    assert run.complete and run.column_names == header and len(run) == len(rows)
    for j, name in enumerate(header):
        # The CSV holds the shortest text that reads back to the same double: equal to the bit.
        printed = np.array([float(r[j]) for r in rows])
        assert np.array_equal(run[name], printed, equal_nan=True), name
    with open(tmp_path / "r" / "metrics.json") as f:
        metrics = json.load(f)
    flat = metrics["metrics"] if "metrics" in metrics else metrics
    for k, v in run.metrics.items():
        want = flat[k]
        assert (want is None and math.isnan(v)) or want == v, k


def test_frame_has_every_column():
    pandas = pytest.importorskip("pandas")
    run = cats.run(PAPER, "pid", set=[SHORT])
    frame = run.frame
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == run.column_names
    assert np.array_equal(frame["x_m"].to_numpy(), run["x_m"])


def test_compare_runs_each_controller_as_run_does():
    runs = cats.compare(PAPER, "pid,dobapc", set=[SHORT])
    assert list(runs) == ["pid", "dobapc"]
    for name, r in runs.items():
        alone = cats.run(PAPER, name, set=[SHORT])
        for c in r.column_names:
            assert np.array_equal(r[c], alone[c]), (name, c)
        assert r.metrics == alone.metrics or all(
            (math.isnan(a) and math.isnan(b)) or a == b for a, b in zip(r.metrics.values(), alone.metrics.values()))


def test_linearize_eigenvalues_are_the_cli_printed_ones():
    _, out, _ = cli("linearize", PAPER, "--controller", "dobapc")
    printed = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4:
            try:
                printed.append(complex(float(parts[0]), float(parts[1])))
            except ValueError:
                pass
    lin = cats.linearize(PAPER, "dobapc")
    assert lin.eigenvalues.dtype == np.complex128
    assert len(printed) == len(lin.eigenvalues) > 0
    for p, v in zip(printed, lin.eigenvalues):
        # {:.6g}: six significant digits of each part.
        assert abs(p.real - v.real) <= 5e-6 * abs(v.real) + 1e-300
        assert abs(p.imag - v.imag) <= 5e-6 * abs(v.imag) + 1e-300
    # A real Jacobian's eigenvalues come in conjugate pairs.
    assert np.allclose(np.sort_complex(lin.eigenvalues), np.sort_complex(np.conj(lin.eigenvalues)))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(lin.jacobian)), np.sort_complex(lin.eigenvalues),
                       rtol=1e-8, atol=1e-8 * np.max(np.abs(lin.eigenvalues)))


def test_linearize_sampled_gives_multipliers():
    lin = cats.linearize(PLC, "pid", sampled=True)
    assert lin.multipliers.dtype == np.complex128
    assert np.allclose(np.abs(lin.multipliers), lin.magnitude)
    assert lin.delay_samples == 1 and lin.period_s == 1e-3


def sweep_columns(path):
    header, rows = read_csv(path)
    return header, [dict(zip(header, r)) for r in rows]


def test_sweep_equals_the_cli_sweep_csv(tmp_path):
    args = ["--set", "pid.kp_v_per_m=1000,2000", "--set", "scenario.duration_s=0.5", "--controllers", "pid,dobapc"]
    status, _, err = cli("sweep", PAPER, *args, "--out", tmp_path / "s", "--no-figures", "--jobs", "2")
    assert status == 0, err
    header, rows = sweep_columns(tmp_path / "s" / "sweep.csv")
    sw = cats.sweep(PAPER, set=["pid.kp_v_per_m=1000,2000", "scenario.duration_s=0.5"], controllers="pid,dobapc", jobs=2)
    assert sw.column_names == header and len(sw) == len(rows)
    py_header, py_rows = sweep_columns_from_text(sw.csv)
    for a, b in zip(rows, py_rows):
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b
    assert sw["integrator_steps"].dtype == np.int64 and sw["seed"].dtype == np.int64
    assert np.array_equal(sw["integrator_steps"], [int(r["integrator_steps"]) for r in rows])


def sweep_columns_from_text(text):
    rows = [r for r in csv.reader(text.splitlines()) if r and not r[0].startswith("#")]
    return rows[0], [dict(zip(rows[0], r)) for r in rows[1:]]


def test_montecarlo_equals_the_cli(tmp_path):
    sample = "plant.bulk_modulus_pa=uniform(8e8, 1.2e9)"
    status, _, err = cli("sweep", PAPER, "--sample", sample, "--runs", "3", "--set", "scenario.duration_s=0.5",
                         "--controllers", "pid", "--out", tmp_path / "m", "--no-figures")
    assert status == 0, err
    _, rows = sweep_columns(tmp_path / "m" / "sweep.csv")
    mc = cats.montecarlo(PAPER, [sample], 3, set=["scenario.duration_s=0.5"], controllers=["pid"])
    assert len(mc) == 3
    drawn = mc["plant.bulk_modulus_pa"]
    assert np.array_equal(drawn, [float(r["plant.bulk_modulus_pa"]) for r in rows])
    assert np.all((drawn >= 8e8) & (drawn <= 1.2e9))


# --- The same messages ----------------------------------------------------------------------------

def bad_file(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


ERROR_CASES = [
    ("bad value", lambda t: (["run", PAPER, "--set", "plant.bulk_modulus_pa=-1"],
                             lambda: cats.run(PAPER, set=["plant.bulk_modulus_pa=-1"]))),
    ("unknown key", lambda t: (["run", PAPER, "--set", "plant.bulk_modulus=1e9"],
                               lambda: cats.run(PAPER, set=["plant.bulk_modulus=1e9"]))),
    ("unknown controller", lambda t: (["run", PAPER, "--controller", "lqr"], lambda: cats.run(PAPER, "lqr"))),
    ("missing file", lambda t: (["run", t / "none.toml"], lambda: cats.run(t / "none.toml"))),
    ("syntax error", lambda t: (["run", bad_file(t, "syntax.toml", "[plant]\nbulk_modulus_pa = = 1\n")],
                                lambda: cats.run(t / "syntax.toml"))),
    ("bad value in a file", lambda t: (["run", bad_file(t, "range.toml", "[control]\ncommand_limit_v = -3\n")],
                                       lambda: cats.load(t / "range.toml"))),
    ("unknown section", lambda t: (["run", bad_file(t, "section.toml", "[plnat]\nx = 1\n")],
                                   lambda: cats.run(t / "section.toml"))),
    ("bad overlay", lambda t: (["run", PAPER, "--overlay", bad_file(t, "ov.toml", "[pid]\nkp_v_per_m = -5\n")],
                               lambda: cats.run(PAPER, overlay=[t / "ov.toml"]))),
    ("bad perturbation", lambda t: (["run", PAPER, "--perturb", "plant.inertia_kg_m2=0"],
                                    lambda: cats.run(PAPER, perturb=["plant.inertia_kg_m2=0"]))),
    ("compare unknown", lambda t: (["compare", PAPER, "--controllers", "pid,nope"],
                                   lambda: cats.compare(PAPER, "pid,nope"))),
    ("compare twice", lambda t: (["compare", PAPER, "--controllers", "pid,pid"], lambda: cats.compare(PAPER, "pid,pid"))),
    ("linearize at", lambda t: (["linearize", PAPER, "--at", "99"], lambda: cats.linearize(PAPER, at=99))),
    ("sweep no key", lambda t: (["sweep", PAPER], lambda: cats.sweep(PAPER))),
    ("sweep axis", lambda t: (["sweep", PAPER, "--set", "pid.kp_v_per_m"], lambda: cats.sweep(PAPER, set=["pid.kp_v_per_m"]))),
    ("sweep unknown key", lambda t: (["sweep", PAPER, "--set", "pid.kp=1,2"], lambda: cats.sweep(PAPER, set=["pid.kp=1,2"]))),
    ("sample dist", lambda t: (["sweep", PAPER, "--sample", "plant.bulk_modulus_pa=gauss(1,2)", "--runs", "2"],
                               lambda: cats.sweep(PAPER, sample=["plant.bulk_modulus_pa=gauss(1,2)"], runs=2))),
    ("runs without sample", lambda t: (["sweep", PAPER, "--set", "pid.kp_v_per_m=1,2", "--runs", "3"],
                                       lambda: cats.sweep(PAPER, set=["pid.kp_v_per_m=1,2"], runs=3))),
]


@pytest.mark.parametrize("case", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_every_input_error_raises_value_error_with_the_cli_message(tmp_path, case):
    args, call = case[1](tmp_path)
    message = cli_error(*args)
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == message
    assert isinstance(e.value, cats.ScenarioError)


def test_text_and_dict_scenarios_load_as_the_file_does():
    text = PAPER.read_text()
    from_text = cats.run(cats.loads(text, file="paper.toml"), "pid", set=[SHORT])
    from_file = cats.run(PAPER, "pid", set=[SHORT])
    table = tomllib.loads(text)
    from_dict = cats.run(cats.from_dict(table), "pid", set=[SHORT])
    for c in from_file.column_names:
        assert np.array_equal(from_text[c], from_file[c])
        assert np.array_equal(from_dict[c], from_file[c])
    assert from_dict.scenario == "paper"  # [scenario] name, not the dict's label


def test_text_errors_name_the_line_of_the_text():
    with pytest.raises(ValueError, match=r"^mine\.toml:3: control\.command_limit_v: "):
        cats.loads("[scenario]\n[control]\ncommand_limit_v = -3\n", file="mine.toml")
    with pytest.raises(ValueError, match=r"^<dict>:\d+: unknown section or key 'simulation'"):
        cats.from_dict({"simulation": {"duration_s": 1.0}})


def test_sweep_of_a_text_scenario():
    sc = cats.loads(PAPER.read_text(), file="paper.toml")
    sw = cats.sweep(sc, set=["pid.kp_v_per_m=1000,2000", "scenario.duration_s=0.2"], controllers="pid", jobs=1)
    assert len(sw) == 2 and list(sw["complete"]) == [True, True]


# --- Threads ---------------------------------------------------------------------------------------

def test_threads_give_the_same_rows_as_one_thread():
    jobs = [(PAPER, "pid"), (PAPER, "dobapc"), (PLC, "dobapc"), (PLC, "pid")]
    one = [cats.run(s, c, set=[SHORT]) for s, c in jobs]
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        many = list(pool.map(lambda j: cats.run(j[0], j[1], set=[SHORT]), jobs))
    for a, b in zip(one, many):
        for c in a.column_names:
            assert np.array_equal(a[c], b[c], equal_nan=True), c


def test_the_gil_is_released_during_a_run():
    """While a run goes in a thread, this thread keeps running Python: with the GIL held for the
    run, it could not until the run returned."""
    window = {}

    def long_run():
        window["start"] = time.perf_counter()
        cats.run(PAPER, "dobapc", set=["scenario.duration_s=200", "scenario.output_period_s=1e-2"])
        window["end"] = time.perf_counter()

    t = threading.Thread(target=long_run)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    span = window["end"] - window["start"]
    middle = [x for x in ticks if window["start"] + 0.25 * span < x < window["start"] + 0.75 * span]
    assert span > 0.01 and len(middle) >= 3, (span, len(middle))


# --- Ctrl-C ------------------------------------------------------------------------------------------

def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    code = (
        "import sys, cats\n"
        "print('started', flush=True)\n"
        "try:\n"
        f"    cats.run({str(PAPER)!r}, 'dobapc', set=['scenario.duration_s=100000', 'scenario.output_period_s=1'])\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    r = cats.run({!r}, 'pid', set=['scenario.duration_s=0.1'])\n".format(str(PAPER)) +
        "    print('after', r.complete, flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert time.perf_counter() - sent < 10
    # The run stopped, the next one is not stopped by the old request.
    assert out.split() == ["interrupted", "after", "True"], (out, err)


def test_ctrl_c_stops_a_sweep():
    code = (
        "import cats\n"
        "print('started', flush=True)\n"
        "try:\n"
        f"    cats.sweep({str(PAPER)!r}, set=['scenario.duration_s=100000', 'scenario.output_period_s=1', "
        "'pid.kp_v_per_m=1000,2000,3000'], controllers='pid', jobs=2)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert out.split() == ["interrupted"], (out, err)


# --- A controller written in Python --------------------------------------------------------------

class PythonPid:
    """eq. (29) as src/control/pid.cpp computes it in sampled mode (measured velocity, no
    anti-windup): the same operations in the same order."""
    name = "python_pid"
    state_names = ["integral_error_m_s"]

    def __init__(self, kp, ki, kd, discretisation):
        self.kp, self.ki, self.kd = kp, ki, kd
        self.c = {"euler": 0.0, "backward_euler": 1.0, "tustin": 0.5}[discretisation]

    def initial_state(self):
        return [0.0]

    def sampled_command(self, xc, y, r, period_s):
        e = r.x_m - y.x_m
        de = r.v_mps - y.v_mps
        integral = xc[0] + self.c * period_s * e
        return self.kp * e + self.ki * integral + self.kd * de

    def advance(self, xc, y, r, u_applied_v, period_s):
        return [xc[0] + period_s * (r.x_m - y.x_m)]


def test_a_python_pid_reproduces_the_cpp_pid_sampled_run():
    pid = tomllib.loads(PLC.read_text())["pid"]
    mine = PythonPid(pid["kp_v_per_m"], pid["ki_v_per_m_s"], pid["kd_v_s_per_m"], pid["discretisation"])
    theirs = cats.run(PLC, "pid", set=[SHORT])
    ours = cats.run(PLC, mine, set=[SHORT])
    assert ours.controller == "python_pid" and ours.complete
    assert ours.column_names == theirs.column_names
    for c in theirs.column_names:  # sensors' noise and quantisers, delay, DAC: the same to the bit
        assert np.array_equal(ours[c], theirs[c]), c
    assert ours.metrics == theirs.metrics


def test_python_controllers_in_threads_give_the_same_rows():
    """Each sample takes the GIL back for the Python call: runs in threads interleave, and each
    still gets its own rows."""
    pid = tomllib.loads(PLC.read_text())["pid"]
    make = lambda: PythonPid(pid["kp_v_per_m"], pid["ki_v_per_m_s"], pid["kd_v_s_per_m"], pid["discretisation"])
    seeds = ["scenario.seed=1", "scenario.seed=2", "scenario.seed=3"]
    one = [cats.run(PLC, make(), set=[SHORT, s]) for s in seeds]
    with concurrent.futures.ThreadPoolExecutor(max_workers=3) as pool:
        many = list(pool.map(lambda s: cats.run(PLC, make(), set=[SHORT, s]), seeds))
    for a, b in zip(one, many):
        for c in a.column_names:
            assert np.array_equal(a[c], b[c]), c
    assert not np.array_equal(one[0]["x_m"], one[1]["x_m"])  # the seeds' noise differs


def test_a_python_controller_in_continuous_mode_is_refused():
    with pytest.raises(ValueError, match=r"control\.mode"):
        cats.run(PAPER, PythonPid(1, 0, 0, "euler"))


def test_a_python_controllers_exception_reaches_the_caller():
    class Broken(PythonPid):
        def sampled_command(self, xc, y, r, period_s):
            if y.t_s > 0.01:
                raise ZeroDivisionError("at 10 ms")
            return 0.0

    with pytest.raises(ZeroDivisionError, match="at 10 ms"):
        cats.run(PLC, Broken(1, 0, 0, "euler"), set=[SHORT])


def test_a_python_controllers_signals_are_columns():
    class WithSignal(PythonPid):
        signal_names = ["e_m"]

        def signals(self, xc, y, r):
            return [r.x_m - y.x_m]

    run = cats.run(PLC, WithSignal(2000.0, 500.0, 100.0, "tustin"), set=[SHORT])
    assert run.column_names[-1] == "e_m"
    # The controller sees the sensors (1 µm steps, 0.2 µm noise); error_m is the true x − x_d.
    assert np.all(np.isfinite(run["e_m"])) and np.allclose(run["e_m"], -run["error_m"], rtol=0, atol=3e-6)


# --- The example and the install ---------------------------------------------------------------------

def test_the_example_prints_the_cli_comparison_table(tmp_path):
    """examples/python/paper.py's table is `cats compare`'s but for the wall times."""
    status, out, err = cli("compare", PAPER, "--out", tmp_path / "c", "--no-figures")
    assert status == 0, err
    p = subprocess.run([sys.executable, SRC / "examples" / "python" / "paper.py", PAPER, "--no-figures"],
                       capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    keep = lambda text: [l for l in text.splitlines()
                         if not l.startswith(("wall time", "results in", "runs ", "figure"))]
    assert keep(p.stdout) == keep(out)


def test_the_sweep_walkthrough_runs():
    p = subprocess.run([sys.executable, SRC / "examples" / "python" / "sweep_walkthrough.py", "--quick"],
                       capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    assert "12 runs" in p.stdout and "spec holds on every seed" in p.stdout


def test_cmake_install_gives_an_importable_package(tmp_path):
    build, cmake = os.environ.get("CATS_BUILD_DIR"), os.environ.get("CMAKE_COMMAND")
    if not build or not cmake:
        pytest.skip("needs CATS_BUILD_DIR and CMAKE_COMMAND (ctest sets them)")
    prefix = tmp_path / "prefix"
    p = subprocess.run([cmake, "--install", build, "--prefix", prefix], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    site = prefix / os.environ["CATS_PYTHON_INSTALL_DIR"]
    code = "import cats; print(cats.__file__); print(cats.run(%r, 'pid', set=['scenario.duration_s=0.1']).complete)" % str(PAPER)
    env = dict(os.environ, PYTHONPATH=str(site))
    q = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert q.returncode == 0, q.stderr
    where, complete = q.stdout.split()
    assert pathlib.Path(where).resolve().is_relative_to(site.resolve()) and complete == "True"


# --- tune ------------------------------------------------------------------------------------------

TUNE_GAINS = ["kp_v_per_m=100:1e5:log", "kd_v_s_per_m=0:1000"]


def test_tune_finds_what_the_cli_finds(tmp_path):
    """The search is a function of (problem, seed) only: the same evaluations, the same best gains."""
    args = ["--controller", "pid", *sum((["--gain", g] for g in TUNE_GAINS), []), "--set", "scenario.duration_s=0.5",
            "--budget", "12", "--jobs", "2"]
    status, _, err = cli("tune", PLC, *args, "--out", tmp_path / "t", "--no-figures")
    assert status == 0, err
    tuned = tomllib.loads((tmp_path / "t" / "tuned.toml").read_text())["pid"]
    header, rows = read_csv(tmp_path / "t" / "history.csv")
    t = cats.tune(PLC, "pid", TUNE_GAINS, set=["scenario.duration_s=0.5"], budget=12, jobs=1)
    assert t.best == {"pid.kp_v_per_m": tuned["kp_v_per_m"], "pid.kd_v_s_per_m": tuned["kd_v_s_per_m"]}
    assert list(t.history) == header
    for j, name in enumerate(header):
        if name == "stage":
            assert list(t.history[name]) == [r[j] for r in rows]
        else:
            assert np.array_equal(t.history[name], [float(r[j]) for r in rows]), name
    assert tomllib.loads(t.overlay)["pid"] == tuned
    assert t.best_objective == min(t.history["objective"])


@pytest.mark.parametrize("gains", [[], ["kp_v_per_m=1:2", "pid.kp_v_per_m=3:4"], ["kp=1:2"], ["kp_v_per_m=5:1"]],
                         ids=["no gain", "twice", "unknown key", "lo above hi"])
def test_tune_input_errors_are_the_clis(gains):
    args = sum((["--gain", g] for g in gains), [])
    status, _, err = cli("tune", PLC, "--controller", "pid", *args)
    if not gains:  # CLI11 refuses a missing required option itself
        assert status != 0
        with pytest.raises(ValueError, match="--gain KEY=LO:HI is required"):
            cats.tune(PLC, "pid", gains)
        return
    message = cli_error("tune", PLC, "--controller", "pid", *args)
    with pytest.raises(ValueError) as e:
        cats.tune(PLC, "pid", gains)
    assert str(e.value) == message


# --- fit -------------------------------------------------------------------------------------------

def test_fit_estimates_what_the_cli_estimates(tmp_path):
    """A log of paper-plc with βe = 8e8 Pa: the fit from 1e9 finds it, as `cats fit` does, to the bit."""
    status, _, err = cli("run", PLC, "--controller", "dobapc", "--set", "plant.bulk_modulus_pa=8e8",
                         "--set", SHORT, "--out", tmp_path / "log")
    assert status == 0, err
    log = tmp_path / "log" / "trajectory.csv"
    status, _, err = cli("fit", log, "--scenario", PLC, "--param", "plant.bulk_modulus_pa=5e8:2e9",
                         "--out", tmp_path / "fit", "--no-figures")
    assert status == 0, err
    want = tomllib.loads((tmp_path / "fit" / "fit.toml").read_text())["plant"]["bulk_modulus_pa"]
    f = cats.fit(log, PLC, ["plant.bulk_modulus_pa=5e8:2e9"])
    assert f.status == "converged" and f.estimates == {"plant.bulk_modulus_pa": want}
    assert abs(want - 8e8) < 3 * f.parameters[0]["sigma"] + 1e-6 * 8e8
    assert set(f.fitted) <= set(f.measured) and len(f.fitted["x_m"]) == len(f.t_s)


@pytest.mark.parametrize("extra", [["--param", "plant.bulk_modulus_pa=5e8"], ["--param", "plant.nope=1:2"],
                                   ["--param", "plant.bulk_modulus_pa=5e8:2e9", "--scale", "x_m=abc"]],
                         ids=["bounds", "unknown key", "scale"])
def test_fit_input_errors_are_the_clis(tmp_path, extra):
    status, _, err = cli("run", PAPER, "--set", "scenario.duration_s=0.1", "--out", tmp_path / "log")
    assert status == 0, err
    log = tmp_path / "log" / "trajectory.csv"
    message = cli_error("fit", log, "--scenario", PAPER, *extra)
    params = [extra[i + 1] for i in range(0, len(extra), 2) if extra[i] == "--param"]
    scales = [extra[i + 1] for i in range(0, len(extra), 2) if extra[i] == "--scale"]
    with pytest.raises(ValueError) as e:
        cats.fit(log, PAPER, params, scale=scales)
    assert str(e.value) == message
