"""results.csv as FMPy writes and reads results files.

- an FMU with Real, Integer, Boolean and String outputs (built by PythonFMU from the class
  below at test time), run by `hil-runner simulate X.fmu`: its Integer and Boolean cells are
  written as `fmpy.util.write_csv` writes FMPy's own `simulate_fmu` result (`3`, `True`), its
  Reals equal FMPy's, its Strings (commas, quotes, line breaks) read back whole with Python's
  `csv` module, and `fmpy.util.read_csv` reads it exactly as far as it reads FMPy's own file:
  every Real and Integer column, no Boolean column (its `float()` takes no `True`, in FMPy's
  file as in ours) and no String column (FMPy records none);
- the hand-written probe FMU (`tests/fixtures/probe/`) in Model Exchange: a row just before
  and one just after each time and state event, the same rows FMPy's `simulate_fmu` records.
"""

import csv
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv, write_csv

from test_master import hil_runner, python_first_on_path  # noqa: F401 (a fixture)

ROOT = Path(__file__).resolve().parent.parent

COUNTER = '''
from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability,
                       Integer, Real, String)


class Counter(Fmi2Slave):
    """Counts its steps: y = t^2 / 2 + n / 3, n steps, even = n is even, label a text with a
    comma, quotes and (every third step) a line break."""

    author = "ce150-fmi tests"
    description = "outputs of every FMI 2.0 type"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.n = 0
        self.even = True
        self.label = ''
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(Integer("n", causality=Fmi2Causality.output,
                                            variability=Fmi2Variability.discrete))
        self.register_variable(Boolean("even", causality=Fmi2Causality.output,
                                            variability=Fmi2Variability.discrete))
        self.register_variable(String("label", causality=Fmi2Causality.output,
                                            variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        t = current_time + step_size
        self.n += 1
        self.y = t * t / 2 + self.n / 3
        self.even = self.n % 2 == 0
        self.label = label(self.n)
        return True


def label(n):
    return f'step {n}, "{n * n}"' + ("\\nthird" if n % 3 == 0 else "")
'''


def label(n: int) -> str:
    return f'step {n}, "{n * n}"' + ("\nthird" if n % 3 == 0 else "")


def rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        table = list(csv.reader(f))
    return table[0], table[1:]


@pytest.fixture(scope="module")
def counter_fmu(tmp_path_factory) -> Path:
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython: a PythonFMU FMU cannot load")
    d = tmp_path_factory.mktemp("counter")
    script = d / "Counter.py"
    script.write_text(COUNTER)
    r = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
                        str(d)], capture_output=True, text=True, cwd=d)
    assert r.returncode == 0, r.stderr
    return d / "Counter.fmu"


def run_ours(hil_runner, fmu: Path, out: Path, *extra: str) -> Path:
    r = subprocess.run([str(hil_runner), "simulate", str(fmu), "--no-plot", "--out", str(out),
                        *extra], capture_output=True, text=True, env=python_first_on_path(),
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return out / "results.csv"


def test_integer_boolean_and_string_columns_as_fmpy_writes_and_reads_them(hil_runner,
                                                                         counter_fmu, tmp_path):
    ours_csv = run_ours(hil_runner, counter_fmu, tmp_path / "out")
    theirs = simulate_fmu(str(counter_fmu), fmi_type="CoSimulation")
    fmpy_csv = tmp_path / "fmpy.csv"
    write_csv(str(fmpy_csv), theirs)

    header, ours = rows(ours_csv)
    fmpy_header, fmpy_rows = rows(fmpy_csv)
    # FMPy records no String variable; the master records every output.
    assert fmpy_header == ["time", "y", "n", "even"]
    assert header == ["time", "Counter.y", "Counter.n", "Counter.even", "Counter.label"]
    assert len(ours) == len(fmpy_rows) == 11
    for i, (mine, fmpys) in enumerate(zip(ours, fmpy_rows)):
        assert float(mine[0]) == float(fmpys[0])
        assert float(mine[1]) == float(fmpys[1]), f"y at row {i}"
        # The very cells FMPy writes: 3, True, False.
        assert mine[2:4] == fmpys[2:4], f"row {i}: {mine} vs {fmpys}"
        assert mine[4] == ("" if i == 0 else label(i)), f"label at row {i}"
    assert {r[3] for r in ours} == {"True", "False"}

    # fmpy.util.read_csv parses every cell with float(): FMPy's own Boolean cells defeat it as
    # ours do (and a String cell is no number).
    for path in [fmpy_csv, ours_csv]:
        with pytest.raises(ValueError, match="could not convert string to float: 'True'"):
            read_csv(str(path))
    # Without the Boolean and String columns, read_csv reads our file to FMPy's values.
    numbers = run_ours(hil_runner, counter_fmu, tmp_path / "numbers", "--record", "y,n")
    back = read_csv(str(numbers))
    assert back.dtype.names == ("time", "Counter.y", "Counter.n")
    assert np.array_equal(back["time"], theirs["time"])
    assert np.array_equal(back["Counter.y"], theirs["y"])
    assert np.array_equal(back["Counter.n"], theirs["n"])


# The FMI 2.0 functions the probe leaves out (the master never calls them), which FMPy looks up
# when it loads an FMU: each answers fmi2Error, fmi2SetDebugLogging fmi2OK.
STUBS = "".join(
    f'__attribute__((visibility("default"))) int fmi2{name}(void) {{ return {code}; }}\n'
    for name, code in [("SetDebugLogging", 0)] + [(n, 3) for n in [
        "Reset", "GetFMUstate", "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize",
        "SerializeFMUstate", "DeSerializeFMUstate", "GetDirectionalDerivative",
        "SetRealInputDerivatives", "GetRealOutputDerivatives", "CancelStep", "GetStatus",
        "GetIntegerStatus", "GetStringStatus"]])


def probe_fmu(tmp_path: Path) -> Path:
    """The probe FMU (ME and CS), compiled from its C source, with stubs for FMPy."""
    src = ROOT / "tests" / "fixtures" / "probe"
    lib = tmp_path / "probe.so"
    stubs = tmp_path / "stubs.c"
    stubs.write_text(STUBS)
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-shared", "-fPIC", "-O1", "-fvisibility=hidden", "-o", str(lib),
                    str(src / "probe.c"), str(stubs), "-lm"], check=True)
    fmu = tmp_path / "probe.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(src / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, "binaries/linux64/probe.so")
    return fmu


def test_model_exchange_rows_before_and_after_each_event_as_fmpy_records_them(hil_runner,
                                                                             tmp_path):
    # dx/dt = -x, x reset from 0.5 to 1 (at ln 2, 2 ln 2), ticked from the time event at 0.25 s.
    fmu = probe_fmu(tmp_path)
    stop, h, tol = 2.0, 0.01, 1e-10
    ours_csv = run_ours(hil_runner, fmu, tmp_path / "out", "--interface", "me", "--stop",
                        str(stop), "--step", str(h), "--relative-tolerance", str(tol))
    theirs = simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=stop, output_interval=h,
                          relative_tolerance=tol, output=["x", "crossings", "ticked"])
    header, ours = rows(ours_csv)
    col = {name: i for i, name in enumerate(header)}
    t = np.array([float(r[0]) for r in ours])
    x = np.array([float(r[col["Probe.x"]]) for r in ours])
    crossings = np.array([int(r[col["Probe.crossings"]]) for r in ours])
    ticked = np.array([r[col["Probe.ticked"]] == "True" for r in ours])

    # The same rows: every communication point, and each event's time twice.
    assert len(t) == len(theirs) == 201 + 1 + 2 * 2
    assert np.max(np.abs(t - theirs["time"])) < 1e-6
    twice = np.flatnonzero(np.diff(t) == 0)
    assert np.array_equal(twice, np.flatnonzero(np.diff(theirs["time"]) == 0))
    assert t[twice[0]] == 0.25
    assert np.allclose(t[twice[1:]], [np.log(2), 2 * np.log(2)], atol=1e-9, rtol=0)
    # Before and after: the same values as FMPy's (the reset from 0.5 to 1, the counter, the
    # flag).
    assert np.max(np.abs(x - theirs["x"])) < 1e-6
    assert np.array_equal(crossings, theirs["crossings"])
    assert np.array_equal(ticked, theirs["ticked"])
    assert np.allclose(x[twice[1:]], 0.5) and np.allclose(x[twice[1:] + 1], 1.0)
    assert list(ticked[twice[0]:twice[0] + 2]) == [False, True]
