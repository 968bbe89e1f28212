"""hil-runner against FMPy: the same FMU, the same input table and step give the same results.

- the plant FMU alone, driven by u1/u2 step tables (`simulate --config plant_only.toml`),
  against FMPy's `simulate_fmu` (Co-Simulation, same step);
- an FMU built by a third-party exporter (PythonFMU, from a Python class at test time),
  against FMPy and against its closed-form solution;
- the built-in CE 150 loop against the FMPy-scripted master `tools/fmpy_master.py`, which
  `hil-runner bench` uses as its FMPy baseline.
"""

import json
import math
import os
import subprocess
import sys
import sysconfig
import textwrap
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parent.parent
TOOLS = Path(__file__).resolve().parent / "tools"


@pytest.fixture(scope="session")
def hil_runner() -> Path:
    """The hil-runner executable: $HIL_RUNNER, else built (or found up to date) by cargo."""
    if os.environ.get("HIL_RUNNER"):
        return Path(os.environ["HIL_RUNNER"])
    r = subprocess.run(
        ["cargo", "build", "--quiet", "-p", "hil-runner", "--message-format=json"],
        cwd=ROOT, capture_output=True, text=True,
    )
    if r.returncode != 0:
        pytest.fail(f"cargo build -p hil-runner failed:\n{r.stderr}")
    for line in r.stdout.splitlines():
        msg = json.loads(line)
        target = msg.get("target", {})
        if (msg.get("reason") == "compiler-artifact" and target.get("name") == "hil-runner"
                and "bin" in target.get("kind", []) and msg.get("executable")):
            return Path(msg["executable"])
    pytest.fail("cargo reported no hil-runner executable")


def read_results(path: Path) -> dict:
    """A results CSV (quoted header, first column time) as {name: array}: numbers and
    Booleans (`True`/`False`, as fmpy.util.write_csv writes them) as floats, a String column
    (quoted) as an array of str."""
    import csv
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = rows[0], rows[1:]
    flags = {"True": 1.0, "False": 0.0}

    def column(i):
        cells = [r[i] for r in body]
        try:
            return np.array([flags[c] if c in flags else float(c) for c in cells])
        except ValueError:
            return np.array(cells, dtype=object)
    return {n: column(i) for i, n in enumerate(names)}


def grid_rows(results: dict, h: float) -> dict:
    """The rows of a Model Exchange run on its communication grid (multiples of h), the one
    after an event where the run recorded both sides of it (as FMPy records events)."""
    t = results["time"]
    keep = [i for i in range(len(t))
            if abs(t[i] / h - round(t[i] / h)) < 1e-6 and (i + 1 == len(t) or t[i + 1] - t[i] > 1e-9)]
    return {k: v[keep] for k, v in results.items()}


def simulate(exe: Path, config: Path, out_dir: Path, env=None) -> dict:
    r = subprocess.run(
        [str(exe), "simulate", "--config", str(config), "--no-plot", "--out", str(out_dir)],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert r.returncode == 0, f"hil-runner simulate failed ({r.returncode}):\n{r.stderr}"
    return read_results(out_dir / "results.csv")


def step_table(signals: dict, stop: float) -> np.ndarray:
    """FMPy input for piecewise-constant signals {name: [(t, value), ...]} (value held from t):
    every breakpoint appears twice, the value before and after, as FMPy expects steps."""
    def value(points, t, after):
        v = points[0][1]
        for ti, vi in points:
            if ti < t or (after and ti == t):
                v = vi
        return v

    events = sorted({t for points in signals.values() for t, _ in points if 0.0 < t < stop})
    rows = [(0.0, False)] + [(t, a) for t in events for a in (False, True)] + [(stop, True)]
    dtype = [("time", np.float64)] + [(n, np.float64) for n in signals]
    return np.array([(t,) + tuple(value(p, t, a) for p in signals.values()) for t, a in rows],
                    dtype=dtype)


def toml_signals(signals: dict, targets: dict) -> str:
    out = []
    for name, points in signals.items():
        out.append(textwrap.dedent(f"""
            [[signals]]
            name = "{name}_src"
            to = ["{targets[name]}"]
            times = {[t for t, _ in points]}
            values = {[v for _, v in points]}
        """))
    return "".join(out)


def test_plant_alone_matches_fmpy(hil_runner, plant_fmu, tmp_path):
    stop, h = 4.0, 1e-3
    # Off the lower stop (0.62 MU exceeds the ~0.605 MU of level flight), then less thrust;
    # the side motor turns the body one way, then the other.
    signals = {
        "u1": [(0.0, 0.0), (1.0, 0.62), (2.5, 0.55)],
        "u2": [(0.0, 0.0), (0.5, 0.3), (2.0, -0.2)],
    }
    config = tmp_path / "plant_only.toml"
    config.write_text(textwrap.dedent(f"""
        scenario = "plant-only"
        stop_time = {stop}
        step = {h}
        record = ["plant.psi", "plant.phi"]
        [fmus.plant]
        path = "{plant_fmu}"
    """) + toml_signals(signals, {"u1": "plant.u1", "u2": "plant.u2"}))
    ours = simulate(hil_runner, config, tmp_path / "out")

    theirs = simulate_fmu(str(plant_fmu), fmi_type="CoSimulation", stop_time=stop,
                          output_interval=h, input=step_table(signals, stop),
                          output=["psi", "phi"])

    assert len(ours["time"]) == len(theirs) == 4001
    assert np.max(np.abs(ours["time"] - theirs["time"])) < 1e-12
    for var in ["psi", "phi"]:
        diff = np.max(np.abs(ours[f"plant.{var}"] - theirs[var]))
        assert diff <= 1e-6, f"{var}: hil-runner and FMPy differ by {diff} rad"
    # Not a trivial agreement: the body left the stop and turned.
    assert ours["plant.psi"][-1] > ours["plant.psi"][0] + 0.1
    assert np.ptp(ours["plant.phi"]) > 1e-3


def test_an_input_file_drives_the_plant_as_fmpy_reads_the_same_file(hil_runner, plant_fmu,
                                                                     tmp_path):
    """`simulate --input FILE` reads an FMPy input file as FMPy does: continuous inputs
    interpolated linearly between rows, a repeated time a jump (the later value from then)."""
    from fmpy.util import read_csv, write_csv

    stop, h = 4.0, 1e-3
    rows = np.array([(0.0, 0.0, 0.0), (1.0, 0.65, 0.3), (2.5, 0.65, 0.3), (2.5, 0.55, -0.2),
                     (3.0, 0.58, 0.0)], dtype=[("time", float), ("u1", float), ("u2", float)])
    input_file = tmp_path / "input.csv"
    write_csv(str(input_file), rows)
    config = tmp_path / "plant_only.toml"
    config.write_text(textwrap.dedent(f"""
        stop_time = {stop}
        step = {h}
        record = ["plant.u1", "plant.u2", "plant.psi", "plant.phi"]
        [fmus.plant]
        path = "{plant_fmu}"
    """))
    out = tmp_path / "out"
    r = subprocess.run([str(hil_runner), "simulate", "--config", str(config), "--input",
                        str(input_file), "--no-plot", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ours = read_results(out / "results.csv")

    theirs = simulate_fmu(str(plant_fmu), fmi_type="CoSimulation", stop_time=stop,
                          output_interval=h, input=read_csv(str(input_file)),
                          output=["u1", "u2", "psi", "phi"])

    assert len(ours["time"]) == len(theirs) == 4001
    # The inputs as the FMU holds them after each step, i.e. as set at the step's start
    # (one row earlier), by hand: the ramp, the jump, the ramp after it, the held last row.
    t = ours["time"]
    at = lambda name, time: ours[f"plant.{name}"][np.argmin(np.abs(t - time - h))]
    assert at("u1", 0.5) == pytest.approx(0.325, abs=1e-12)
    assert at("u2", 2.499) == pytest.approx(0.3, abs=1e-12)
    assert at("u2", 2.5) == pytest.approx(-0.2, abs=1e-12)
    assert at("u1", 2.75) == pytest.approx(0.565, abs=1e-12)
    assert at("u1", 3.5) == pytest.approx(0.58, abs=1e-12)
    for var in ["u1", "u2", "psi", "phi"]:
        diff = np.max(np.abs(ours[f"plant.{var}"] - theirs[var]))
        assert diff <= 1e-9, f"{var}: hil-runner and FMPy differ by {diff}"
    assert ours["plant.psi"][-1] > ours["plant.psi"][0] + 0.1, "the body lifted off"


OSCILLATOR = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Oscillator(Fmi2Slave):
    """Undamped oscillator x'' = -w^2 x + f, RK4 with 10 substeps per communication step."""

    author = "ce150-fmi tests"
    description = "harmonic oscillator with a force input"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.w = 3.0
        self.f = 0.0
        self.x = 1.0
        self.v = 0.0
        self.register_variable(Real("w", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("f", causality=Fmi2Causality.input))
        self.register_variable(Real("x", causality=Fmi2Causality.output))
        self.register_variable(Real("v", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        n = 10
        dt = step_size / n
        w2, f = self.w * self.w, self.f

        def d(x, v):
            return v, -w2 * x + f

        x, v = self.x, self.v
        for _ in range(n):
            k1 = d(x, v)
            k2 = d(x + dt / 2 * k1[0], v + dt / 2 * k1[1])
            k3 = d(x + dt / 2 * k2[0], v + dt / 2 * k2[1])
            k4 = d(x + dt * k3[0], v + dt * k3[1])
            x += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        self.x, self.v = x, v
        return True
'''


def python_first_on_path() -> dict:
    """The environment of a user working in this venv: its python3 comes first on PATH. The
    FMU's binary embeds CPython but is not linked against libpython; hil-runner loads the
    libpython of that python3 itself (no LD_PRELOAD, no PYTHONHOME)."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def test_third_party_pythonfmu_fmu_matches_fmpy_and_its_exact_solution(hil_runner, tmp_path):
    script = tmp_path / "Oscillator.py"
    script.write_text(OSCILLATOR)
    r = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script),
                        "-d", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    fmu = tmp_path / "Oscillator.fmu"
    assert fmu.is_file()

    stop, h, t1, force = 2.0, 0.01, 0.5, 4.5
    signals = {"f": [(0.0, 0.0), (t1, force)]}
    config = tmp_path / "oscillator.toml"
    config.write_text(textwrap.dedent(f"""
        stop_time = {stop}
        step = {h}
        record = ["osc.x", "osc.v"]
        [fmus.osc]
        path = "{fmu}"
    """) + toml_signals(signals, {"f": "osc.f"}))
    env = python_first_on_path()
    shared = sysconfig.get_config_var("Py_ENABLE_SHARED")
    r = subprocess.run(
        [str(hil_runner), "simulate", "--config", str(config), "--no-plot", "--out",
         str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=300)
    if not shared:
        # Without a shared libpython the FMU cannot load in a non-Python host: a clear error.
        assert r.returncode == 1 and "has no shared libpython" in r.stderr, r.stderr
        return
    assert r.returncode == 0, r.stderr
    lib = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    assert f"loaded {lib.resolve()}" in r.stderr or f"loaded {lib}" in r.stderr, r.stderr
    assert "the FMU's binary embeds Python" in r.stderr
    ours = read_results(tmp_path / "out" / "results.csv")

    theirs = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop, output_interval=h,
                          input=step_table(signals, stop), output=["x", "v"])

    assert len(ours["time"]) == len(theirs) == 201
    for var in ["x", "v"]:
        diff = np.max(np.abs(ours[f"osc.{var}"] - theirs[var]))
        assert diff <= 1e-12, f"{var}: hil-runner and FMPy differ by {diff}"

    # x(0) = 1, v(0) = 0, w = 3; force F from t1: x = F/w^2 + A cos w(t - t1) + B sin w(t - t1).
    w = 3.0
    t = ours["time"]
    x1, v1 = math.cos(w * t1), -w * math.sin(w * t1)
    a, b = x1 - force / w**2, v1 / w
    exact = np.where(t <= t1, np.cos(w * t),
                     force / w**2 + a * np.cos(w * (t - t1)) + b * np.sin(w * (t - t1)))
    assert np.max(np.abs(ours["osc.x"] - exact)) < 1e-8


def test_built_in_loop_matches_the_fmpy_scripted_master(hil_runner, plant_fmu, controller_fmu,
                                                        tmp_path):
    stop = 3.0
    out = tmp_path / "hil"
    r = subprocess.run([str(hil_runner), "simulate", "--plant", str(plant_fmu), "--controller",
                        str(controller_fmu), "--stop", str(stop), "--no-plot", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ours = read_results(out / "results.csv")

    # The paper scenario as the issue states it (only its first segment matters here).
    deg = math.radians
    scenario = {"start_time": 0.0, "stop_time": stop, "step": 1e-3, "sources": [
        {"name": "psi_ref", "targets": ["controller.psi_ref"], "times": [0, 15, 30, 45],
         "values": [deg(-20), deg(10), deg(-30), deg(0)]},
        {"name": "phi_ref", "targets": ["controller.phi_ref"], "times": [0, 15, 30, 45],
         "values": [deg(45), deg(-45), deg(20), deg(0)]},
        {"name": "d_psi", "targets": ["plant.d_psi"], "times": [0, 37], "values": [0, 0.01]},
        {"name": "d_phi", "targets": ["plant.d_phi"], "times": [0, 52], "values": [0, 0.005]},
    ]}
    scenario_file = tmp_path / "scenario.json"
    scenario_file.write_text(json.dumps(scenario))
    csv = tmp_path / "fmpy.csv"
    r = subprocess.run([sys.executable, str(TOOLS / "fmpy_master.py"), "--plant", str(plant_fmu),
                        "--controller", str(controller_fmu), "--scenario", str(scenario_file),
                        "--out", str(csv)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["steps"] == 3000 and report["wall_time_s"] > 0
    theirs = read_results(csv)

    assert len(ours["time"]) == len(theirs["time"]) == 3001
    for col in ["plant.psi", "plant.phi", "controller.u1", "controller.u2"]:
        diff = np.max(np.abs(ours[col] - theirs[col]))
        assert diff <= 1e-9, f"{col}: hil-runner and the FMPy script differ by {diff}"
    assert np.ptp(ours["controller.u1"]) > 1e-3  # the loop did something
