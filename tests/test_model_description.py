"""The packed FMUs against the FMI 2.0 standard (FMPy's validator) and against the variable
interface the project publishes (names, causality, units, Table II start values)."""

import math
import subprocess
import sys
import zipfile

import pytest
from fmpy.validation import validate_fmu

from ce150_reference import TABLE_II

PLANT_INPUTS = {"u1": "MU", "u2": "MU", "d_psi": "N.m", "d_phi": "N.m"}
PLANT_OUTPUTS = {
    "psi": "rad", "phi": "rad", "psi_dot": "rad/s", "phi_dot": "rad/s",
    "omega1": "MU", "omega2": "MU", "tau1": "N.m", "tau2": "N.m", "tau_r": "N.m",
}
PLANT_PARAMETERS = set(TABLE_II) | {
    "psi_min", "psi_max", "phi_min", "phi_max", "psi0", "phi0", "solver_step", "quantize",
    "K_psi", "K_phi",  # encoder resolutions, used by quantize
}
CONTROLLER_INPUTS = {"psi_ref": "rad", "phi_ref": "rad", "psi": "rad", "phi": "rad"}
CONTROLLER_OUTPUTS = {
    "u1": "MU", "u2": "MU", "tau_psi": "N.m", "tau_phi": "N.m",
    "tau_dis_hat_psi": "N.m", "tau_dis_hat_phi": "N.m", "e_psi": "rad", "e_phi": "rad",
    "y_ref_psi": "rad", "y_ref_phi": "rad",  # the shaped references, for plots
}


def unit_of(variable):
    if variable.unit:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def display_unit_of(variable):
    if variable.displayUnit:
        return variable.displayUnit
    return variable.declaredType.displayUnit if variable.declaredType is not None else None


def by_causality(md, causality):
    return {v.name: v for v in md.modelVariables if v.causality == causality}


@pytest.mark.parametrize("which", ["plant_fmu", "controller_fmu"])
def test_fmpy_validator_finds_no_problem(which, request):
    fmu = request.getfixturevalue(which)
    assert validate_fmu(str(fmu)) == []
    cli = subprocess.run(
        [sys.executable, "-m", "fmpy", "validate", str(fmu)],
        capture_output=True, text=True, timeout=120,
    )
    assert cli.returncode == 0, cli.stdout + cli.stderr
    assert "No problems found" in cli.stdout


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_archive_layout(which, request):
    md = request.getfixturevalue(f"{which}_md")
    fmu = request.getfixturevalue(f"{which}_fmu")
    names = set(zipfile.ZipFile(fmu).namelist())
    identifiers = {i.modelIdentifier for i in (md.coSimulation, md.modelExchange) if i}
    for identifier in identifiers:
        assert f"binaries/linux64/{identifier}.so" in names
    assert {"modelDescription.xml", "documentation/index.html"} <= names
    assert not any(n.startswith("sources/") for n in names)
    assert md.fmiVersion == "2.0" and md.guid


def test_plant_interfaces(plant_md):
    assert plant_md.coSimulation is not None and plant_md.modelExchange is not None
    assert plant_md.coSimulation.canGetAndSetFMUstate
    assert plant_md.coSimulation.canSerializeFMUstate
    # Nine continuous states (docs/design.md section 3): psi, psi_dot, phi, phi_dot, two per motor, x_r.
    assert len(plant_md.derivatives) == 9


def test_plant_variables(plant_md):
    inputs = by_causality(plant_md, "input")
    outputs = by_causality(plant_md, "output")
    parameters = by_causality(plant_md, "parameter")
    assert {n: unit_of(v) for n, v in inputs.items()} == PLANT_INPUTS
    assert {n: unit_of(v) for n, v in outputs.items()} == PLANT_OUTPUTS
    assert set(parameters) == PLANT_PARAMETERS
    for name in ("psi", "phi"):
        assert display_unit_of(outputs[name]) == "deg", name
    for name in ("d_psi", "d_phi"):
        assert float(inputs[name].start) == 0.0, name


def test_plant_parameters_start_at_table_ii(plant_md):
    parameters = by_causality(plant_md, "parameter")
    for name, value in TABLE_II.items():
        assert float(parameters[name].start) == pytest.approx(value, rel=1e-12), name
    limits = {"psi_min": -45, "psi_max": 45, "phi_min": -130, "phi_max": 130, "psi0": -45, "phi0": 0}
    for name, degrees in limits.items():
        assert float(parameters[name].start) == pytest.approx(math.radians(degrees), abs=1e-12), name


def test_controller_variables(controller_md):
    assert controller_md.coSimulation is not None
    inputs = by_causality(controller_md, "input")
    outputs = by_causality(controller_md, "output")
    parameters = by_causality(controller_md, "parameter")
    assert {n: unit_of(v) for n, v in inputs.items()} == CONTROLLER_INPUTS
    assert {n: unit_of(v) for n, v in outputs.items()} == CONTROLLER_OUTPUTS
    assert {"mode", "Ts"} <= set(parameters)
    assert int(parameters["mode"].start) == 1  # dob, the paper's controller
    assert float(parameters["Ts"].start) == 0.001
    assert unit_of(parameters["Ts"]) == "s"


def test_mode_is_an_enumeration_with_the_integer_values_kept(controller_md):
    mode = next(v for v in controller_md.modelVariables if v.name == "mode")
    assert mode.type == "Enumeration" and mode.declaredType.name == "ControlMode"
    assert {i.name: int(i.value) for i in mode.declaredType.items} == {"dob": 1, "pd": 2, "pid": 3}
    assert int(mode.start) == 1


def test_units_ranges_and_display_units_as_a_user_reads_them(plant_md, controller_md):
    """Propeller maps are N.m per MU^2 and per MU; motor inputs and limits are ranged to the
    motors' full scale; the references to the stops; every angle shows in degrees."""
    for md in (plant_md, controller_md):
        v = {x.name: x for x in md.modelVariables}
        assert (unit_of(v["a1"]), unit_of(v["a2"])) == ("N.m/MU2", "N.m/MU2")
        assert (unit_of(v["b1"]), unit_of(v["b2"])) == ("N.m/MU", "N.m/MU")
        for x in md.modelVariables:
            if unit_of(x) == "rad":
                assert display_unit_of(x) == "deg", x.name
    p = {x.name: x for x in plant_md.modelVariables}
    assert (float(p["u1"].min), float(p["u1"].max)) == (-1.0, 1.0)  # the card's full scale
    assert (float(p["u2"].min), float(p["u2"].max)) == (-1.0, 1.0)
    c = {x.name: x for x in controller_md.modelVariables}
    for n in ("u1_min", "u1_max", "u1"):
        assert (float(c[n].min), float(c[n].max)) == (0.0, 1.0), n
    for n in ("u2_min", "u2_max", "u2"):
        assert (float(c[n].min), float(c[n].max)) == (-1.0, 1.0), n
    # The references span the stops the plant declares.
    assert float(c["psi_ref"].min) == float(p["psi_min"].start)
    assert float(c["psi_ref"].max) == float(p["psi_max"].start)
    assert float(c["phi_ref"].min) == float(p["phi_min"].start)
    assert float(c["phi_ref"].max) == float(p["phi_max"].start)


def test_every_tunable_parameter_declares_a_range_holding_its_start_and_the_paper_preset(
        plant_md, controller_md):
    """Online tuning cannot leave the range the law is meant to work in: every tunable
    parameter declares min and max; every declared range holds its start and the paper preset's
    value; the rates are bounded by 0.1/Ts for Ts at most 1 ms (docs of the FMU)."""
    import tomllib
    from pathlib import Path

    for md in (plant_md, controller_md):
        for v in md.modelVariables:
            if v.causality == "parameter" and v.variability == "tunable":
                assert v.min is not None and v.max is not None, v.name
            lo = float(v.min) if v.min is not None else -math.inf
            hi = float(v.max) if v.max is not None else math.inf
            assert lo <= hi, v.name
            if v.start is not None and v.type == "Real":
                assert lo <= float(v.start) <= hi, v.name
    c = {x.name: x for x in controller_md.modelVariables}
    preset = Path(__file__).resolve().parent.parent / "examples" / "preset-paper.toml"
    for full, value in tomllib.loads(preset.read_text())["start"].items():
        v = c[full.removeprefix("controller.")]
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        assert lo <= value <= hi, (full, value)
    ts_max = float(c["Ts"].max)
    assert ts_max == 0.001 and c["Ts"].min is None
    p_max = 0.1 / ts_max
    for axis in ("psi", "phi"):
        def rng(name):
            v = c[f"{name}_{axis}"]
            return float(v.min), float(v.max)
        assert rng("k") == rng("k1") == (0.1, p_max)
        assert rng("l1") == pytest.approx((0.1 ** 2, p_max ** 2))
        assert rng("l2") == pytest.approx((2 * 0.1, 2 * p_max))
        assert rng("wref") == (0.0, p_max)
        assert rng("dumax") == (0.0, 1.0 / ts_max)  # full scale per sample
        assert rng("Trest") == (0.0, 10.0)
        # PID: three poles at p_max on the nominal inertia, a s^3 + Kd s^2 + Kp s + Ki.
        a = float(c[f"aN_{axis}"].start)
        for gain, exact in (("Kp", 3 * a * p_max ** 2), ("Ki", a * p_max ** 3), ("Kd", 3 * a * p_max)):
            lo, hi = rng(gain)
            assert lo == 0.0 and exact <= hi + 1e-9 < 2 * exact, (gain, axis, hi, exact)
    p = {x.name: x for x in plant_md.modelVariables}
    assert float(p["solver_step"].max) == 0.1


def test_metadata_names_the_project_its_version_and_the_paper(plant_fmu, controller_fmu):
    """author, version (the workspace's), copyright, license, generationTool, a
    generationDateAndTime that is the commit time of the sources (reproducible packing), and the
    paper cited in the description."""
    import tomllib
    from pathlib import Path
    from fmpy import read_model_description

    root = Path(__file__).resolve().parent.parent
    cargo = tomllib.loads((root / "Cargo.toml").read_text())["workspace"]["package"]
    git = subprocess.run(
        ["git", "log", "-1", "--format=%cd", "--date=format-local:%Y-%m-%dT%H:%M:%SZ"],
        cwd=root, env={"TZ": "UTC", "PATH": "/usr/bin:/bin"}, capture_output=True, text=True)
    for fmu in (plant_fmu, controller_fmu):
        md = read_model_description(str(fmu))
        assert md.author and md.copyright, fmu
        assert md.version == cargo["version"]
        assert md.license == cargo["license"]
        assert md.generationTool == f"ce150-fmi {cargo['version']}"
        if git.returncode == 0:
            assert md.generationDateAndTime == git.stdout.strip(), fmu
        assert "Salihbegović" in md.description and "2DOF Helicopter" in md.description
