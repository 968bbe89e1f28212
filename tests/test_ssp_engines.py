"""Exported packages in the other engines users have: libcosim (`libcosimpy`), Ecos (`ecospy`)
and fmu-manipulation-toolbox's `fmucontainer` (its container run in FMPy), each against this
program's Jacobi run of the same package, on the paper loop and on a system whose inputs are of
every type. libcosim and Ecos read only component-level connectors and parameter sets: their
packages are exported with `--profile no-system-connectors` and the signals played through
their APIs (tests/ssp_engines.py)."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.ssp.ssd import read_ssd
from fmpy.util import read_csv

import ssp_engines as engines
from test_master import hil_runner  # noqa: F401 (fixture)

PAPER = ["plant.psi", "plant.phi", "controller.u1", "controller.u2"]


@pytest.fixture(scope="module")
def paper_packages(hil_runner, plant_fmu, controller_fmu, tmp_path_factory):
    """The paper loop for 3 s with a 10 % plant mismatch (parameters every engine must apply),
    for each profile, and our Jacobi run of it."""
    d = tmp_path_factory.mktemp("paper")
    loop = ["--plant", plant_fmu, "--controller", controller_fmu, "--stop", "3",
            "--set", "plant.psi0=-40deg"]
    args = [*loop, "--mismatch", "0.1"]
    standard = engines.export(hil_runner, args, d / "paper.ssp")
    bare = engines.export(hil_runner, [*args, "--profile", "no-system-connectors"],
                          d / "paper-bare.ssp")
    read_ssd(str(bare), validate=True)  # still SSP 1.0, without system connectors
    ours = engines.ours(hil_runner, bare, d / "ours")
    # Without the mismatch the loop moves by degrees (tens in φ): an engine that agrees with
    # ours to 1e-8° has applied the mismatch parameters.
    nominal = engines.export(hil_runner, [*loop, "--profile", "no-system-connectors"],
                             d / "nominal.ssp")
    other = engines.ours(hil_runner, nominal, d / "nominal")
    for name in PAPER[:2]:
        assert np.max(np.abs(ours[name] - other[name])) > np.radians(5), name
    return standard, bare, ours


@pytest.fixture(scope="module")
def typed_packages(hil_runner, tmp_path_factory):
    d = tmp_path_factory.mktemp("typed")
    config, table = engines.typed_experiment(d, engines.build_typed(d))
    bare = engines.export(hil_runner, ["--config", config, "--input", table,
                                       "--profile", "no-system-connectors"], d / "typed.ssp")
    # Valid with no connection at all (the schema wants none rather than an empty list).
    assert read_ssd(str(bare), validate=True).system.connections == []
    return bare, engines.ours(hil_runner, bare, d / "ours")


def agree(ours: dict, theirs: dict, names: list, bound: float) -> dict:
    """The largest difference per name between our rows h … stop and theirs."""
    n = len(ours["time"]) - 1
    diffs = {}
    for name in names:
        assert len(theirs[name]) == n, name
        diffs[name] = float(np.max(np.abs(ours[name][1:] - theirs[name])))
        assert diffs[name] <= bound, f"{name}: differs by {diffs[name]}"
    return diffs


def test_libcosim_refuses_system_connectors_and_runs_the_profile_without_them(paper_packages):
    standard, bare, ours = paper_packages
    with pytest.raises(AssertionError, match="libcosim refused"):
        engines.run_libcosim(standard, 3.0, 1e-3, PAPER)
    theirs = engines.run_libcosim(bare, 3.0, 1e-3, PAPER)
    agree(ours, theirs, PAPER[:2], np.radians(1e-8))
    agree(ours, theirs, PAPER[2:], 1e-9)
    # From -40° (a parameter of the package), lifting towards -20° within 3 s.
    assert ours["plant.psi"][0] == pytest.approx(np.radians(-40), abs=1e-15)
    assert ours["plant.psi"][-1] > np.radians(-38)


def test_libcosim_applies_parameters_and_inputs_of_every_type(typed_packages):
    package, ours = typed_packages
    theirs = engines.run_libcosim(package, 1.0, 0.01, engines.TYPED_RECORD)
    agree(ours, theirs, engines.TYPED_RECORD, 1e-12)
    assert theirs["ft.length"][-1] == 9 and theirs["ft.count"][-1] == 1  # label, offset


def test_ecos_runs_the_paper_loop_without_system_connectors(paper_packages):
    standard, bare, ours = paper_packages
    with pytest.raises(Exception, match="No element named"):
        engines.run_ecos(standard, 3.0, 1e-3, PAPER)
    theirs = engines.run_ecos(bare, 3.0, 1e-3, PAPER)
    agree(ours, theirs, PAPER[:2], np.radians(1e-8))
    agree(ours, theirs, PAPER[2:], 1e-9)


def test_ecos_applies_parameters_and_inputs_of_every_type(typed_packages):
    package, ours = typed_packages
    theirs = engines.run_ecos(package, 1.0, 0.01, engines.TYPED_RECORD)
    agree(ours, theirs, engines.TYPED_RECORD, 1e-12)
    assert theirs["ft.length"][-1] == 9 and theirs["ft.count"][-1] == 1


def test_fmucontainer_makes_the_export_one_fmu_that_runs_in_fmpy_as_ours(
        hil_runner, plant_fmu, controller_fmu, tmp_path):
    """fmucontainer reads the system connectors as the container's inputs and applies no
    parameter binding: the paper loop without parameters, its container fed signals.csv."""
    import subprocess
    import sys
    from pathlib import Path

    package = engines.export(hil_runner, ["--plant", plant_fmu, "--controller", controller_fmu,
                                          "--stop", "3"], tmp_path / "paper.ssp")
    tool = Path(sys.executable).parent / "fmucontainer"
    r = subprocess.run([str(tool), "-container", f"{package.name}:0.001",
                        "-fmu-directory", str(tmp_path)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    container = tmp_path / "paper.fmu"
    files = engines.unpack(package, tmp_path / "unpacked")
    theirs = simulate_fmu(str(container), stop_time=3.0, output_interval=1e-3,
                          input=read_csv(str(files / "resources" / "signals.csv")),
                          output=PAPER)
    ours = engines.ours(hil_runner, package, tmp_path / "ours")
    assert len(theirs) == len(ours["time"]) == 3001
    for name in PAPER:
        diff = np.max(np.abs(ours[name] - theirs[name]))
        assert diff <= np.radians(2e-10), f"{name}: differs by {diff}"
