"""SSP packages written by `hil-runner export-ssp`, read by FMPy (fmpy.ssp): they validate
against the SSP 1.0 schemas FMPy ships, and FMPy's own SSP master runs them with the exported
parameter set and signal tables.

FMPy's `simulate_ssp` is a Jacobi master that starts every connector at 0 and hands a system
input to its components one step late (it copies connections after the step), at times it
accumulates step by step. So the plant is driven by steps between communication points (no
rounding decides which step sees them) and compared with our run of the same package whose
signals are delayed by one step: the two must then agree to rounding."""

import subprocess
import textwrap
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv
from fmpy.util import read_csv

from test_master import hil_runner, read_results  # noqa: F401 (fixture)


def unpack(package, into):
    with zipfile.ZipFile(package) as z:
        z.extractall(into)
    return into


def fmpy_inputs(signals):
    return {n: (lambda n: lambda t: np.interp(t, signals["time"], signals[n]))(n)
            for n in signals.dtype.names[1:]}


def test_an_exported_plant_runs_in_fmpy_as_it_runs_here(hil_runner, plant_fmu, tmp_path):
    stop, h = 3.0, 1e-3
    config = tmp_path / "plant.toml"
    config.write_text(textwrap.dedent(f"""
        scenario = "plant-steps"
        record = ["plant.psi", "plant.phi"]
        stop_time = {stop}
        step = {h}
        [fmus.plant]
        path = "{plant_fmu}"
        [start]
        "plant.a_psi" = 0.0065          # a parameter FMPy must read from the package
        [[signals]]
        name = "u1"
        to = ["plant.u1"]
        times = [0.0, 0.5005, 2.0005]
        values = [0.0, 0.66, 0.58]
        [[signals]]
        name = "u2"
        to = ["plant.u2"]
        times = [0.0, 1.0005]
        values = [0.0, 0.25]
    """))
    package = tmp_path / "plant.ssp"
    r = subprocess.run([str(hil_runner), "export-ssp", "--config", str(config), str(package)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr

    # The package as FMPy reads it: valid SSD and SSV, the parameter and the signals.
    ssd = read_ssd(str(package), validate=True)
    assert [c.name for c in ssd.system.connectors] == ["u1", "u2"]
    files = unpack(package, tmp_path / "unpacked")
    parameters = read_ssv(str(files / "resources" / "parameters.ssv"), validate=True)
    assert [(p.name, float(p.value)) for p in parameters.parameters] == [("plant.a_psi", 0.0065)]
    signals = read_csv(str(files / "resources" / "signals.csv"))

    theirs = simulate_ssp(str(package), stop_time=stop, step_size=h,
                          parameter_set=parameters, input=fmpy_inputs(signals))

    # Ours, from the same package, with the signals one step late as FMPy feeds them.
    late = tmp_path / "late.csv"
    late.write_text("time,u1,u2\n0,0,0\n" + "".join(
        f"{float(t) + h!r},{float(u1)!r},{float(u2)!r}\n"
        for t, u1, u2 in zip(signals["time"][1:], signals["u1"][1:], signals["u2"][1:])))
    out = tmp_path / "ours"
    r = subprocess.run([str(hil_runner), "simulate", "--ssp", str(package), "--order", "jacobi",
                        "--input", str(late), "--no-plot", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ours = read_results(out / "results.csv")

    # FMPy's row at t holds the values after the step from t: ours one row later.
    n = len(ours["time"]) - 1
    assert n == 3000 and len(theirs) >= n
    for var in ["plant.psi", "plant.phi"]:
        diff = np.max(np.abs(ours[var][1:] - theirs[var][:n]))
        assert diff <= 1e-9, f"{var}: FMPy and hil-runner differ by {diff}"
    assert np.ptp(ours["plant.psi"]) > 0.1 and np.ptp(ours["plant.phi"]) > 0.01, "it moved"


def test_the_exported_paper_loop_runs_in_fmpy(hil_runner, tmp_path):
    package = tmp_path / "paper.ssp"
    r = subprocess.run([str(hil_runner), "export-ssp", "--stop", "3", str(package)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ssd = read_ssd(str(package), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["controller", "plant"]
    assert len(ssd.system.connections) == 8  # 4 signals, 4 loop connections
    files = unpack(package, tmp_path / "unpacked")
    parameters = read_ssv(str(files / "resources" / "parameters.ssv"), validate=True)
    signals = read_csv(str(files / "resources" / "signals.csv"))
    assert signals["psi_ref"][0] == pytest.approx(np.radians(-20.0), abs=1e-15)

    theirs = simulate_ssp(str(package), stop_time=3.0, step_size=1e-3,
                          parameter_set=parameters, input=fmpy_inputs(signals))

    # Closed loop in FMPy's master: the helicopter leaves the lower stop (-45°) towards
    # the -20° reference and stays within the stops.
    psi = theirs["plant.psi"]
    assert np.all(np.isfinite(psi)) and psi[-1] > np.radians(-40.0)
    assert np.max(psi) < np.radians(45.0)
