"""examples/generic: a closed loop of two FMUs that PythonFMU builds from the models kept in the
repository (no CE 150 in it), run as its comment says, against a loop FMPy drives by hand over
the same FMUs (FMU2Slave, the same Jacobi exchange and held reference): every row the same."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from test_master import hil_runner, read_results  # noqa: F401  (a fixture and a reader)

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "generic"


def build(tmp_path: Path) -> Path:
    """The example folder copied with its two FMUs built beside the experiment file."""
    work = tmp_path / "generic"
    shutil.copytree(EXAMPLE, work)
    for model in ("Lag.py", "PI.py"):
        r = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", model],
                           cwd=work, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    return work


class Slave:
    """One FMU of the hand-driven loop, its variables by name."""

    def __init__(self, path: Path, name: str, start: dict):
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if start:
            self.set(start)
        self.fmu.exitInitializationMode()

    def set(self, values: dict):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def get(self, name: str) -> float:
        return self.fmu.getReal([self.vr[name]])[0]


def fmpy_loop(work: Path, stop: float, h: float) -> np.ndarray:
    """The experiment's loop driven by hand: at each point both outputs are read, then every
    input is set (Jacobi), then both FMUs step; the reference is the table held."""
    lag = Slave(work / "Lag.fmu", "lag", {"T": 0.5})
    pi = Slave(work / "PI.fmu", "pi", {"kp": 2.0, "ki": 4.0})
    times, values = [0.0, 1.0, 3.0], [0.0, 1.0, 0.5]
    rows = []
    n = round(stop / h)
    for k in range(n + 1):
        t = k * h
        r = values[max(i for i, ti in enumerate(times) if ti <= t)]
        y, u = lag.get("y"), pi.get("u")
        rows.append((t, r, y, u))
        if k == n:
            break
        pi.set({"r": r, "y": y})
        lag.set({"u": u})
        lag.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        pi.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for s in (lag, pi):
        s.fmu.terminate()
        s.fmu.freeInstance()
    return np.array(rows)


def test_the_generic_example_runs_as_documented_and_equals_a_loop_fmpy_drives(hil_runner,
                                                                               tmp_path):
    work = build(tmp_path)
    out = tmp_path / "out"
    r = subprocess.run([str(hil_runner), "simulate", "--config", str(work / "system.toml"),
                        "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ours = read_results(out / "results.csv")
    assert list(ours) == ["time", "r", "lag.y", "pi.u"]
    ref = fmpy_loop(work, stop=5.0, h=0.01)
    assert len(ours["time"]) == len(ref) == 501
    for i, name in enumerate(["time", "r", "lag.y", "pi.u"]):
        np.testing.assert_allclose(ours[name], ref[:, i], rtol=0, atol=1e-12, err_msg=name)
    # The PI loop settles on each step: the last value holds the last reference.
    assert abs(ours["lag.y"][-1] - 0.5) < 1e-3
    # The terminal names no unit the axis does not have (the experiment declares none).
    assert "[deg]" not in r.stdout and "max|e|" in r.stdout, r.stdout
    for figure in ("axis_y.svg", "recorded.svg", "metrics.json"):
        assert (out / figure).is_file(), figure
