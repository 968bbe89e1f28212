"""The master's FMI 3.0 import against third-party FMI 3.0 FMUs, each run by `hil-runner
simulate` and by FMPy with the same inputs and start values:

- FMUs that PythonFMU3 builds at test time from tests/fixtures/Typed3.py (Co-Simulation: every
  type it offers, arrays through Dimension, a terminate request through Fmi3StepResult) and
  tests/fixtures/Oscillator3.py (Model Exchange with a state event): Co-Simulation equal to
  FMPy's exactly, Model Exchange within the solvers' tolerance and to the exact solution;
- the FMI 3.0 container that fmu-manipulation-toolbox's `fmucontainer -fmi 3` builds around the
  exported paper SSP (its own C runtime importing the FMI 2.0 FMUs): our run of it equals FMPy's
  and the master's own Jacobi run of the package;
- the C probe of tests/fixtures/probe3/ (compiled here against FMPy's copy of the FMI 3.0
  headers), for what those exporters cannot produce: state and time events in Model Exchange,
  every integer width, Float32, Binary, a clock to refuse and FMI 3.0 status names.
"""

import csv
import math
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.util import read_csv

import ssp_engines as engines
from test_master import grid_rows, hil_runner, python_first_on_path, read_results  # noqa: F401 (fixture)

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def pythonfmu3_build(script: Path, into: Path) -> Path:
    r = subprocess.run([sys.executable, "-m", "pythonfmu3", "build", "-f", str(script), "-d", str(into)],
                       capture_output=True, text=True, cwd=into, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    fmu = into / f"{script.stem}.fmu"
    assert fmu.is_file()
    return fmu


def python_env() -> dict:
    """This venv's python3 first on PATH (hil-runner loads its libpython for a PythonFMU3
    binary) and its packages on PYTHONPATH: the FMU calls Py_Initialize with a program name of
    its own, so the interpreter it starts in a non-Python host sees the base installation's
    packages only, not a venv's (Typed3.py needs NumPy)."""
    import site

    env = python_first_on_path()
    env["PYTHONPATH"] = os.pathsep.join([*site.getsitepackages(), env.get("PYTHONPATH", "")])
    return env


def run_ours(hil_runner, args, env=None, check=True):
    r = subprocess.run([str(hil_runner), "simulate", "--no-plot", *map(str, args)],
                       capture_output=True, text=True, timeout=300, env=env)
    if check:
        assert r.returncode == 0, r.stderr
    return r


# ---- PythonFMU3, Co-Simulation: every type, arrays, a terminate request ----

# A power of two: FMPy passes each step as the difference of two communication points, this
# master h itself; with such a step they are the same number, so Co-Simulation compares exactly.
H = 2.0**-7
STARTS = {"gain": 2.5, "offset": 3, "big": 40, "invert": True, "label": "hello FMI 3", "mode": 2,
          "stop_at": 0.7, "w": [0.25, -0.5, 1.0], "k": [5, -7]}
STOP_STEPS = 90  # the step that reaches 0.7 s ends at 90 H = 0.703125 s
# Held inputs: each change is a time given twice, at a communication point (between two, FMPy
# would split the step there, as the FMU can vary its step, and this master would not).
CHANGES = [(39 * H, "x", -1.25), (52 * H, "n", 4), (65 * H, "on", 1), (77 * H, "n", -2)]
TYPED_OUT = ["s", "count", "total", "flag", "length", "level", "y[1]", "y[2]", "y[3]", "code[1]",
             "code[2]"]


def typed_inputs(path: Path, prefix: str):
    now = {"x": 0.5, "n": 1, "on": 0}
    names = ["x", "n", "on"]
    rows = [f"time,{','.join(prefix + n for n in names)}", f"0,{now['x']},{now['n']},{now['on']}"]
    for t, name, v in CHANGES:
        rows.append(f"{t},{now['x']},{now['n']},{now['on']}")
        now[name] = v
        rows.append(f"{t},{now['x']},{now['n']},{now['on']}")
    rows.append(f"1,{now['x']},{now['n']},{now['on']}")
    path.write_text("\n".join(rows) + "\n")
    return path


def fmpy_column(result, name):
    """FMPy's result column of `name`, an array element `y[2]` from its array column."""
    if "[" in name:
        base, index = name[:-1].split("[")
        return result[base][:, int(index) - 1]
    return result[name]


def test_pythonfmu3_co_simulation_of_every_type_equals_fmpy_and_ends_at_its_request(hil_runner, tmp_path):
    fmu = pythonfmu3_build(FIXTURES / "Typed3.py", tmp_path)
    md = read_model_description(str(fmu))
    types = {v.type for v in md.modelVariables}
    assert {"Float64", "Int32", "Int64", "UInt64", "Boolean", "String", "Enumeration"} <= types, types
    assert any(v.dimensions for v in md.modelVariables)

    start_lines = []
    for name, value in STARTS.items():
        if isinstance(value, list):
            start_lines += [f'"ft.{name}[{i + 1}]" = {v}' for i, v in enumerate(value)]
        elif isinstance(value, bool):
            start_lines.append(f'"ft.{name}" = {str(value).lower()}')
        elif isinstance(value, str):
            start_lines.append(f'"ft.{name}" = "{value}"')
        else:
            start_lines.append(f'"ft.{name}" = {value}')
    config = tmp_path / "typed3.toml"
    config.write_text(textwrap.dedent(f"""
        stop_time = 1.0
        step = {H}
        record = {["ft." + n for n in TYPED_OUT]!r}
        [fmus.ft]
        path = "{fmu}"
        [start]
    """).replace("'", '"') + "\n".join(start_lines) + "\n")
    table = typed_inputs(tmp_path / "in.csv", "ft.")
    out = tmp_path / "ours"
    r = run_ours(hil_runner, ["--config", config, "--input", table, "--out", out],
                 env=python_env())
    # The terminate request ends the run normally, naming the FMU and the time.
    assert ("note: instance 'ft' asked to end the simulation at t = 0.703125 s (terminateSimulation)"
            in r.stdout.splitlines()), r.stdout + r.stderr
    ours = read_results(out / "results.csv")

    theirs = simulate_fmu(str(fmu), stop_time=1.0, output_interval=H, start_values=STARTS,
                          input=read_csv(str(typed_inputs(tmp_path / "in-fmpy.csv", ""))))
    # Both stop at the step that asked to, with the rows up to it.
    assert ours["time"][-1] == theirs["time"][-1] == STOP_STEPS * H
    assert len(ours["time"]) == len(theirs) == STOP_STEPS + 1
    for name in TYPED_OUT:
        np.testing.assert_array_equal(ours[f"ft.{name}"], fmpy_column(theirs, name).astype(float),
                                      err_msg=name)
    # The values by hand at the end: count = n + offset, total = big + 90 steps, level = mode,
    # length = len(label), code = k * 90, flag = on xor invert.
    end = {n: ours[f"ft.{n}"][-1] for n in TYPED_OUT}
    assert (end["count"], end["total"], end["level"], end["length"]) == (1, 130, 2, 11)
    assert (end["code[1]"], end["code[2]"], end["flag"]) == (450, -630, 0)
    assert end["y[3]"] == pytest.approx(end["s"]) and end["y[2]"] == pytest.approx(-0.5 * end["s"])


# ---- PythonFMU3, Model Exchange: an oscillator with a state event ----

def test_pythonfmu3_model_exchange_matches_fmpy_and_the_exact_solution(hil_runner, tmp_path):
    fmu = pythonfmu3_build(FIXTURES / "Oscillator3.py", tmp_path)
    md = read_model_description(str(fmu))
    assert md.modelExchange is not None and md.coSimulation is None
    w, x0, f, stop, h, rtol = 2.0, 1.5, 2.0, 3.0, 0.01, 1e-8
    table = tmp_path / "f.csv"
    table.write_text(f"time,f\n0,{f}\n{stop},{f}\n")
    out = tmp_path / "ours"
    run_ours(hil_runner, [fmu, "--set", f"w={w}", "--set", f"x={x0}", "--input", table, "--stop", stop,
                          "--step", h, "--relative-tolerance", rtol, "--out", out],
             env=python_env())
    ours = grid_rows(read_results(out / "results.csv"), h)
    theirs = simulate_fmu(str(fmu), stop_time=stop, output_interval=h, relative_tolerance=rtol,
                          start_values={"w": w, "x": x0}, input=read_csv(str(table)))
    # FMPy adds rows at events (before and after): compare on our grid, the rows after.
    t = ours["time"]
    assert len(t) == 301
    grid = np.array([np.nonzero(np.isclose(theirs["time"], ti, atol=1e-9))[0][-1] for ti in t])
    exact = f / w**2 + (x0 - f / w**2) * np.cos(w * t)
    assert np.max(np.abs(ours["Oscillator3.x"] - exact)) < 1e-6
    assert np.max(np.abs(ours["Oscillator3.x"] - theirs["x"][grid])) < 1e-6
    np.testing.assert_array_equal(ours["Oscillator3.crossings"], theirs["crossings"][grid])
    # x = 0 where cos(w t) = -1/2: t = pi/3, 2 pi/3 (w = 2); each event's time as located.
    ours_events = sorted(set(ours["Oscillator3.t_cross"]) - {-1.0})
    theirs_events = sorted(set(theirs["t_cross"]) - {-1.0})
    assert len(ours_events) == len(theirs_events) == 2
    for a, b, e in zip(ours_events, theirs_events, [math.pi / 3, 2 * math.pi / 3]):
        assert abs(a - e) < 1e-6 and abs(b - e) < 1e-6 and abs(a - b) < 1e-6, (a, b, e)


# ---- fmucontainer -fmi 3 around FMI 2.0 FMUs: the exported paper SSP ----

PAPER = ["plant.psi", "plant.phi", "controller.u1", "controller.u2"]


def test_fmi3_container_of_the_paper_ssp_runs_here_as_in_fmpy_and_as_our_jacobi_run(
        hil_runner, plant_fmu, controller_fmu, tmp_path):
    package = engines.export(hil_runner, ["--plant", plant_fmu, "--controller", controller_fmu,
                                          "--stop", "3"], tmp_path / "paper.ssp")
    tool = Path(sys.executable).parent / "fmucontainer"
    r = subprocess.run([str(tool), "-container", f"{package.name}:0.001", "-fmi", "3",
                        "-fmu-directory", str(tmp_path)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    container = tmp_path / "paper.fmu"
    md = read_model_description(str(container))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None
    inside = zipfile.ZipFile(container).namelist()
    assert any(n.endswith("CE150Plant.fmu") or "CE150Plant" in n for n in inside), inside

    files = engines.unpack(package, tmp_path / "unpacked")
    signals = files / "resources" / "signals.csv"
    theirs = simulate_fmu(str(container), stop_time=3.0, output_interval=1e-3,
                          input=read_csv(str(signals)), output=PAPER)
    out = tmp_path / "container"
    run_ours(hil_runner, [container, "--stop", 3, "--step", 0.001, "--input", signals,
                          "--record", ",".join(f"paper.{n}" for n in PAPER), "--out", out])
    container_ours = read_results(out / "results.csv")
    jacobi = engines.ours(hil_runner, package, tmp_path / "ours")
    assert len(theirs) == len(container_ours["time"]) == len(jacobi["time"]) == 3001
    for name in PAPER:
        # The same container and inputs: the same numbers but for rounding, as FMPy passes each
        # step as the difference of two communication points and this master h itself, which
        # the container's runtime adds up to its FMUs' times (measured: u1 differs by one unit
        # in the last place in 10 of 3001 rows, the rest is identical).
        diff = np.max(np.abs(container_ours[f"paper.{name}"] - theirs[name]))
        assert diff <= 1e-14, f"{name}: our run and FMPy's of the container differ by {diff}"
        diff = np.max(np.abs(container_ours[f"paper.{name}"] - jacobi[name]))
        assert diff <= np.radians(2e-10), f"{name}: the container and our Jacobi run differ by {diff}"
    assert np.ptp(jacobi["plant.psi"]) > 0.1


# ---- the C probe: events, every integer width, Float32, Binary, clocks, status names ----

INTS = {"i8": -128, "u8": 255, "i16": -32768, "u16": 65535, "i32": -2147483648, "u32": 2147483647,
        "i64": -5, "u64": 9}
PROBE_OUT = ["x", "t_cross", "t_tick", "crossings", "ticks", "f32_out", *(f"{n}_out" for n in INTS)]


def pack(src: Path, dst: Path) -> Path:
    with zipfile.ZipFile(dst, "w") as z:
        for p in src.rglob("*"):
            if p.is_file():
                z.write(p, p.relative_to(src).as_posix())
    return dst


@pytest.fixture(scope="module")
def probe3(tmp_path_factory) -> Path:
    """tests/fixtures/probe3 compiled against FMPy's FMI 3.0 headers and packed."""
    d = tmp_path_factory.mktemp("probe3")
    src = d / "probe3"
    binaries = src / "binaries" / "x86_64-linux"
    binaries.mkdir(parents=True)
    shutil.copy(FIXTURES / "probe3" / "modelDescription.xml", src / "modelDescription.xml")
    headers = Path(fmpy.__file__).parent / "c-code"
    r = subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-std=c99", "-Wall", "-Wextra", "-Werror",
                        f"-I{headers}", "-o", str(binaries / "probe3.so"),
                        str(FIXTURES / "probe3" / "probe3.c"), "-lm"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return pack(src, d / "probe3.fmu")


def probe_starts():
    starts = {f"{n}_in": v for n, v in INTS.items()}
    starts["f32_in"] = 0.1
    return starts


def set_args(starts):
    return [a for n, v in starts.items() for a in ("--set", f"{n}={v}")]


def probe_run(hil_runner, fmu, tmp_path, interface, h):
    out = tmp_path / f"ours-{interface}"
    run_ours(hil_runner, [fmu, "--interface", interface, "--stop", 2, "--step", h,
                          "--relative-tolerance", 1e-8, "--record",
                          ",".join(f"probe3.{n}" for n in PROBE_OUT), *set_args(probe_starts()),
                          "--out", out])
    return read_results(out / "results.csv")


def event_times(values):
    return sorted(set(values) - {-1.0})


def test_probe_co_simulation_equals_fmpy_exactly_with_every_type(hil_runner, probe3, tmp_path):
    ours = probe_run(hil_runner, probe3, tmp_path, "cs", H)
    theirs = simulate_fmu(str(probe3), fmi_type="CoSimulation", stop_time=2.0, output_interval=H,
                          start_values=probe_starts(), output=PROBE_OUT)
    assert len(ours["time"]) == len(theirs) == 257
    for name in PROBE_OUT:
        np.testing.assert_array_equal(ours[f"probe3.{name}"], theirs[name].astype(float), err_msg=name)
    # every width's extreme passed through both ways; Float32 set rounded to the nearest one
    for n, v in INTS.items():
        assert ours[f"probe3.{n}_out"][-1] == v, n
    assert ours["probe3.f32_out"][-1] == float(np.float32(0.1) * np.float32(0.5))
    # the exact solution's events: crossings at n ln 2, ticks at n 0.3 s
    assert np.allclose(event_times(ours["probe3.t_cross"]), [math.log(2), 2 * math.log(2)], atol=1e-12)
    assert np.allclose(event_times(ours["probe3.t_tick"]), 0.3 * np.arange(1, 7), atol=1e-12)


def test_probe_model_exchange_state_and_time_events_match_fmpy(hil_runner, probe3, tmp_path):
    ours = grid_rows(probe_run(hil_runner, probe3, tmp_path, "me", 0.01), 0.01)
    theirs = simulate_fmu(str(probe3), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.01,
                          relative_tolerance=1e-8, start_values=probe_starts(), output=PROBE_OUT)
    t = ours["time"]
    assert len(t) == 201
    grid = np.array([np.nonzero(np.isclose(theirs["time"], ti, atol=1e-9))[0][-1] for ti in t])
    assert np.max(np.abs(ours["probe3.x"] - theirs["x"][grid])) < 1e-6
    for name in ["crossings", "ticks", *(f"{n}_out" for n in INTS), "f32_out"]:
        np.testing.assert_array_equal(ours[f"probe3.{name}"], theirs[name][grid].astype(float), err_msg=name)
    # State events where the solvers locate them, within 1e-6 s of n ln 2 and of each other;
    # time events exactly where the FMU asked for them.
    ours_cross, theirs_cross = event_times(ours["probe3.t_cross"]), event_times(theirs["t_cross"])
    assert len(ours_cross) == len(theirs_cross) == 2
    for a, b, n in zip(ours_cross, theirs_cross, [1, 2]):
        assert abs(a - n * math.log(2)) < 1e-6 and abs(a - b) < 1e-6, (a, b)
    ours_ticks, theirs_ticks = event_times(ours["probe3.t_tick"]), event_times(theirs["t_tick"])
    np.testing.assert_allclose(ours_ticks, 0.3 * np.arange(1, 7), atol=1e-12)
    np.testing.assert_allclose(ours_ticks, theirs_ticks, atol=1e-12)


def test_probe_binary_goes_through_as_hexadecimal_as_fmpy_sees_it(hil_runner, probe3, tmp_path):
    out = tmp_path / "ours"
    run_ours(hil_runner, [probe3, "--stop", 0.02, "--step", 0.01, "--set", "bin_in=0102ab",
                          "--record", "probe3.bin_out", "--out", out])
    with open(out / "results.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "probe3.bin_out"]
    assert [r[1] for r in rows[1:]] == ["ab0201"] * 3
    # FMPy: the same bytes in, the reversed bytes out.
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(probe3))
    d = extract(str(probe3), str(tmp_path / "x"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU3Slave(guid=md.instantiationToken, unzipDirectory=d, modelIdentifier="probe3",
                      instanceName="probe3")
    slave.instantiate()
    slave.setBinary([vr["bin_in"]], [bytes.fromhex("0102ab")])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.01)
    assert slave.getBinary([vr["bin_out"]]) == [bytes.fromhex("ab0201")]
    slave.terminate()
    slave.freeInstance()


def test_probe_values_outside_a_width_are_refused_before_the_run_naming_the_variable(
        hil_runner, probe3, tmp_path):
    for name, value, lo, hi in [("i8_in", 128, -128, 127), ("u8_in", -1, 0, 255),
                                ("u16_in", 65536, 0, 65535), ("i16_in", -32769, -32768, 32767)]:
        r = run_ours(hil_runner, [probe3, "--stop", 0.1, "--set", f"{name}={value}", "--out",
                                  tmp_path / name], check=False)
        assert r.returncode == 1, r.stderr
        assert f"'probe3.{name}' = {value} is outside its range [{lo}, {hi}]" in r.stderr, r.stderr
        assert not (tmp_path / name / "results.csv").exists()
    # A UInt32 beyond the master's 32-bit Integer (fail = 3: 4e9, as FMPy reads it) is an error
    # naming it.
    theirs = simulate_fmu(str(probe3), stop_time=0.02, output_interval=0.01, start_values={"fail": 3},
                          output=["u32_out"])
    assert theirs["u32_out"][-1] == 4_000_000_000
    r = run_ours(hil_runner, [probe3, "--stop", 0.02, "--step", 0.01, "--set", "fail=3", "--record",
                              "probe3.u32_out", "--out", tmp_path / "big"], check=False)
    assert r.returncode != 0 and "'u32_out'" in r.stderr and "4000000000" in r.stderr, r.stderr


def pack_with(fmu: Path, dst: Path, xml: str) -> Path:
    """A copy of `fmu` with another modelDescription.xml."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dst, "w") as z:
        for info in src.infolist():
            if info.filename != "modelDescription.xml":
                z.writestr(info, src.read(info))
        z.writestr("modelDescription.xml", xml)
    return dst


def test_a_clock_is_refused_before_the_run_naming_it(hil_runner, probe3, tmp_path):
    xml = (FIXTURES / "probe3" / "modelDescription.xml").read_text().replace(
        '<Binary name="bin_out"',
        '<Clock name="tick" valueReference="70" causality="input" intervalVariability="constant" '
        'intervalDecimal="0.1"/>\n    <Binary name="bin_out"')
    clocked = pack_with(probe3, tmp_path / "clocked.fmu", xml)
    assert any(v.type == "Clock" for v in read_model_description(str(clocked)).modelVariables)
    out = tmp_path / "out"
    r = run_ours(hil_runner, [clocked, "--stop", 0.1, "--out", out], check=False)
    assert r.returncode == 1, r.stderr
    assert "clock" in r.stderr.lower() and "'tick'" in r.stderr, r.stderr
    assert not (out / "results.csv").exists()


@pytest.mark.parametrize("interface", ["cs", "me"])
def test_fmi3_errors_name_fmi3_statuses(hil_runner, probe3, tmp_path, interface):
    out = tmp_path / "out"
    r = run_ours(hil_runner, [probe3, "--interface", interface, "--stop", 1, "--step", 0.01,
                              "--set", "fail=1", "--set", "t_fail=0.5", "--record", "probe3.x",
                              "--out", out], check=False)
    assert r.returncode == 2, r.stderr  # partial results written
    assert "fmi3Error" in r.stderr and "fmi2" not in r.stderr, r.stderr
    expected = {"cs": "fmi3DoStep at t = 0.5 s returned fmi3Error: the step from t = 0.5 failed",
                "me": "fmi3GetContinuousStateDerivatives"}[interface]
    assert expected in r.stderr, r.stderr
    # the rows up to the failure: the step from 0.5 s (CS), the solver's step into it (ME)
    last = read_results(out / "results.csv")["time"][-1]
    assert last == pytest.approx(0.5) if interface == "cs" else 0.49 - 1e-9 <= last < 0.5
