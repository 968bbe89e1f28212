"""SSP packages written by `hil-runner export-ssp`, read by FMPy (fmpy.ssp): they validate
against the SSP 1.0 schemas FMPy ships, and FMPy's own SSP master runs them with the
components' parameter sets and the signal tables.

FMPy's `simulate_ssp` is a Jacobi master that starts every connector at 0 and hands a system
input to its components one step late (it copies connections after the step), at times it
accumulates step by step. So the inputs change between communication points (no rounding
decides which step sees them), and FMPy is compared with our Jacobi run of the same package
whose signals are 0 for the first step and one step late after it (`fmpy_late_input`): the two
must then agree to rounding, unless a connector between components starts FMPy's run at 0
where ours starts it at the FMU's initial output (the paper loop's controller)."""

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

import ssp_engines as engines
from test_master import hil_runner  # noqa: F401 (fixture)


def test_an_exported_plant_runs_in_fmpy_as_it_runs_here(hil_runner, plant_fmu, tmp_path):
    stop, h = 3.0, 1e-3
    config = tmp_path / "plant.toml"
    config.write_text(f"""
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
""")
    package = engines.export(hil_runner, ["--config", config], tmp_path / "plant.ssp")

    # The package as FMPy reads it: valid SSD and SSV, the parameter bound to its component.
    ssd = read_ssd(str(package), validate=True)
    assert [c.name for c in ssd.system.connectors] == ["u1", "u2"]
    files = engines.unpack(package, tmp_path / "unpacked")
    [plant] = ssd.system.elements
    assert [b.source for b in plant.parameterBindings] == ["resources/plant.ssv"]
    own = read_ssv(str(files / "resources" / "plant.ssv"), validate=True)
    assert [(p.name, float(p.value)) for p in own.parameters] == [("a_psi", 0.0065)]
    parameters = engines.fmpy_parameters(package, files)
    assert [(p.name, p.value) for p in parameters.parameters] == [("plant.a_psi", 0.0065)]

    sig = engines.signals(package)
    theirs = simulate_ssp(str(package), stop_time=stop, step_size=h,
                          parameter_set=parameters, input=engines.fmpy_inputs(sig))
    late = engines.fmpy_late_input(sig, h, tmp_path / "late.csv")
    ours = engines.ours(hil_runner, package, tmp_path / "ours", "--input", late)

    # FMPy's row at t holds the values after the step from t: ours one row later.
    n = len(ours["time"]) - 1
    assert n == 3000 and len(theirs) >= n
    for var in ["plant.psi", "plant.phi"]:
        diff = np.max(np.abs(ours[var][1:] - theirs[var][:n]))
        assert diff <= 1e-9, f"{var}: FMPy and hil-runner differ by {diff}"
    assert np.ptp(ours["plant.psi"]) > 0.1 and np.ptp(ours["plant.phi"]) > 0.01, "it moved"


def test_integer_boolean_and_string_inputs_travel_typed_and_run_in_fmpy(hil_runner, tmp_path):
    """The issue's case: input-file columns `ft.x`, `ft.n`, `ft.on` become system connectors of
    their inputs' types, under names FMPy can tell from the component's connectors."""
    fmu = engines.build_typed(tmp_path)
    config, table = engines.typed_experiment(tmp_path, fmu)
    package = engines.export(hil_runner, ["--config", config, "--input", table],
                             tmp_path / "typed.ssp")
    ssd = read_ssd(str(package), validate=True)
    files = engines.unpack(package, tmp_path / "unpacked")
    text = (files / "SystemStructure.ssd").read_text()
    for line in ['<ssd:Connector name="ft_x" kind="input"><ssc:Real/>',
                 '<ssd:Connector name="ft_n" kind="input"><ssc:Integer/>',
                 '<ssd:Connector name="ft_on" kind="input"><ssc:Boolean/>',
                 '<ssd:Connector name="count" kind="output"><ssc:Integer/>',
                 '<ssd:Connector name="flag" kind="output"><ssc:Boolean/>']:
        assert line in text, text
    assert [c.name for c in ssd.system.connectors] == ["ft_x", "ft_n", "ft_on"]

    stop, h = 1.0, 0.01
    parameters = engines.fmpy_parameters(package, files)
    assert {p.name: p.value for p in parameters.parameters} == {
        "ft.gain": 2.5, "ft.offset": 3, "ft.invert": True, "ft.label": "hello SSP"}
    sig = engines.signals(package)
    # FMPy's master has no setter for Strings, neither for connectors nor for parameters.
    with pytest.raises(Exception, match="Unsupported type: String"):
        simulate_ssp(str(package), stop_time=stop, step_size=h, parameter_set=parameters,
                     input=engines.fmpy_inputs(sig))
    numbers = engines.fmpy_parameters(package, files, strings=False)
    theirs = simulate_ssp(str(package), stop_time=stop, step_size=h, parameter_set=numbers,
                          input=engines.fmpy_inputs(sig))

    late = engines.fmpy_late_input(sig, h, tmp_path / "late.csv")
    ours = engines.ours(hil_runner, package, tmp_path / "ours", "--input", late)
    n = len(ours["time"]) - 1
    assert n == 100 and len(theirs) >= n
    for var in ["ft.s", "ft.count", "ft.flag"]:
        diff = np.max(np.abs(ours[var][1:] - theirs[var][:n].astype(float)))
        assert diff <= 1e-12, f"{var}: FMPy and hil-runner differ by {diff}"
    # Every parameter took effect in ours: count = n + offset, flag = on xor invert, the
    # String's 9 characters; in FMPy the numbers (its label is the model's "none").
    assert ours["ft.count"][-1] == -2 + 3 and ours["ft.flag"][-1] == 0
    assert ours["ft.length"][-1] == 9 and theirs["ft.length"][-1] == 4
    # s: h * gain * (x n + on) summed over the steps, each with the inputs of the step before
    # (0 in the first): 31 steps of x n = 0.5, 10 of -1.25, 30 of -5, 28 of 2.5; 48 with on.
    assert ours["ft.s"][-1] == pytest.approx(
        h * 2.5 * (31 * 0.5 + 10 * -1.25 + 30 * -5 + 28 * 2.5 + 48), abs=1e-12)


def test_the_exported_paper_loop_runs_in_fmpy_with_its_parameters(hil_runner, plant_fmu,
                                                                  controller_fmu, tmp_path):
    """The paper loop from ψ = φ = 0 with a 20 % plant mismatch: FMPy's run follows ours to
    a few hundredths of a degree, the controller's first output (0 in FMPy's connector, the
    FMU's initial output in ours) the only difference; without the mismatch parameters the
    runs would be tens of degrees apart."""
    stop, h = 3.0, 1e-3
    base = ["--plant", plant_fmu, "--controller", controller_fmu, "--stop", stop,
            "--set", "plant.psi0=0", "--set", "plant.phi0=0"]
    package = engines.export(hil_runner, [*base, "--mismatch", "0.2"], tmp_path / "paper.ssp")
    ssd = read_ssd(str(package), validate=True)
    assert sorted(c.name for c in ssd.system.elements) == ["controller", "plant"]
    assert len(ssd.system.connections) == 8  # 4 signals, 4 loop connections
    files = engines.unpack(package, tmp_path / "unpacked")
    parameters = engines.fmpy_parameters(package, files)
    assert len(parameters.parameters) == 9  # psi0, phi0 and the 7 mismatched ones
    sig = engines.signals(package)
    assert sig["psi_ref"][1][0] == pytest.approx(np.radians(-20.0), abs=1e-15)

    theirs = simulate_ssp(str(package), stop_time=stop, step_size=h,
                          parameter_set=parameters, input=engines.fmpy_inputs(sig))
    late = engines.fmpy_late_input(sig, h, tmp_path / "late.csv")
    ours = engines.ours(hil_runner, package, tmp_path / "ours", "--input", late)
    nominal = engines.export(hil_runner, base, tmp_path / "nominal.ssp")
    other = engines.ours(hil_runner, nominal, tmp_path / "nominal", "--input", late)
    n = len(ours["time"]) - 1
    for var in ["plant.psi", "plant.phi"]:
        diff = np.degrees(np.max(np.abs(ours[var][1:] - theirs[var][:n])))
        assert diff < 0.05, f"{var}: FMPy and hil-runner differ by {diff} deg"
        apart = np.degrees(np.max(np.abs(ours[var] - other[var])))
        assert apart > 100 * diff, f"{var}: the mismatch moves it by {apart} deg only"
