"""The FMUs in the FMU Compliance Checker (modelica-tools/FMUComplianceChecker), an importer
that detects state events naively, by a sign change `z * z_prev < 0`: its Model Exchange
simulation of the plant must see the same events as FMPy's (CVode with root finding).

The checker is a third-party binary: $FMU_CHECK, else ../shared/tools/fmuCheck.linux64 beside
the repository."""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def fmu_check() -> Path:
    path = Path(os.environ.get("FMU_CHECK", ROOT.parent / "shared" / "tools" / "fmuCheck.linux64"))
    if not path.is_file():
        pytest.skip(f"FMU Compliance Checker not found at {path}: set FMU_CHECK to run these tests")
    return path


def run_checker(fmu_check: Path, fmu: Path, tmp: Path, *args: str) -> tuple[str, Path]:
    log, out = tmp / "log.txt", tmp / "out.csv"
    r = subprocess.run([str(fmu_check), *args, "-e", str(log), "-o", str(out), str(fmu)],
                       capture_output=True, text=True, timeout=300)
    text = log.read_text()
    assert r.returncode == 0, text[-2000:]
    return text, out


def verdict(log: str) -> str:
    return log[log.rindex("Checker reported:"):]


@pytest.mark.parametrize("name", ["CE150Plant", "DOBController"])
def test_the_checker_finds_nothing(fmu_check, name, tmp_path):
    fmu = ROOT / "dist" / f"{name}.fmu"
    log, _ = run_checker(fmu_check, fmu, tmp_path, "-s", "1", "-h", "0.001")
    assert "0 Warning(s)" in verdict(log) and "0 Error(s)" in verdict(log), verdict(log)


def test_a_naive_zero_crossing_importer_sees_the_body_stick(fmu_check, plant_fmu, tmp_path):
    # u1 = 0.6: the body lifts off the lower stop, climbs, and sticks at about 2.35 s when
    # its velocity returns to zero (stiction holds it there). The velocity indicator of the
    # climb starts at the lift-off re-initialisation; were it exactly 0 there, a checker that
    # needs z * z_prev < 0 would never see the stick and let the body drift down.
    stop = 10.0
    inputs = tmp_path / "in.csv"
    inputs.write_text("time,u1\n0,0.6\n10,0.6\n")
    log, out = run_checker(fmu_check, plant_fmu, tmp_path, "-k", "me", "-s", str(stop),
                           "-h", "1e-4", "-n", "1000", "-i", str(inputs))
    assert "0 Error(s)" in verdict(log), verdict(log)
    with open(out) as f:
        rows = list(csv.reader(f))
    names = [h.strip('"') for h in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    t, psi = data[:, 0], data[:, names.index("psi")]

    theirs = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", stop_time=stop,
                          start_values={"u1": 0.6}, output_interval=0.01, output=["psi"])
    psi_fmpy = np.interp(t, theirs["time"], theirs["psi"])
    diff = np.degrees(np.max(np.abs(psi - psi_fmpy)))
    # Forward Euler at 0.1 ms against CVode: a few thousandths of a degree, not the 2° drift.
    assert diff < 0.01, f"checker and FMPy differ by {diff}°"
    late = t > 3.0
    assert np.ptp(psi[late]) == 0.0, "the checker's body is stuck from 3 s on"
    assert np.degrees(psi[late][0]) > -20.0, "stuck in the air, not back on the stop"
