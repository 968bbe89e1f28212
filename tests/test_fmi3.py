"""The FMI 3.0 archives (dist/fmi3/): valid to FMPy, to the FMI 3.0 XSD and to
fmu-manipulation-toolbox, described as the FMI 2.0 ones are (one source of truth), and
numerically the same FMUs: FMPy's CS runs of the FMI 3.0 plant and controller give the FMI 2.0
archives' values to 1e-12, its ME run the same angles within the solver's tolerance, and the
closed loop of the two FMI 3.0 FMUs in FMPy is the FMI 2.0 loop's, as it is in an FMI 3.0
container that fmucontainer builds (a second, independent FMI 3.0 importer in C). The
bad-input rules of the FMI 2.0 layer hold for FMI 3.0 too, as FMPy sees them."""

import ctypes
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3ScheduledExecution, fmi3ValueReference
from fmpy.validation import validate_fmu
from lxml import etree

import ce150_reference as ref
from fmi3_session import Model3, Slave3
from fmu_session import Slave
from test_plant_cs_me import STOP_TIME, step_table

SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi3" / "fmi3ModelDescription.xsd"
PLANT_OUTPUTS = ["psi", "phi", "psi_dot", "phi_dot", "omega1", "omega2", "tau1", "tau2", "tau_r"]
CONTROLLER_OUTPUTS = ["u1", "u2", "tau_psi", "tau_phi", "tau_dis_hat_psi", "tau_dis_hat_phi",
                      "e_psi", "e_phi", "y_ref_psi", "y_ref_phi"]

# The FMI 3.0 value references: the FMI 2.0 number in a block per type (fmu-export's fmi3::vr).
TYPE_BLOCK = {"Real": 0, "Integer": 10000, "Enumeration": 10000, "Boolean": 20000, "String": 30000}
TYPE_NAME = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Enumeration",
             "Boolean": "Boolean", "String": "String"}
TIME_VR = 40000
FIRST_INDICATOR_VR = 40001


def description_xml(fmu) -> bytes:
    with zipfile.ZipFile(fmu) as z:
        return z.read("modelDescription.xml")


ALL3 = ["plant3_fmu", "controller3_fmu", "controller_se_fmu"]


@pytest.mark.parametrize("which", ALL3)
def test_fmpy_validator_finds_no_problem(which, request):
    fmu = request.getfixturevalue(which)
    assert validate_fmu(str(fmu)) == []
    cli = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu)],
                         capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0, cli.stdout + cli.stderr
    assert "No problems found" in cli.stdout


@pytest.mark.parametrize("which", ALL3)
def test_the_fmi3_schema_validates_the_description(which, request):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    doc = etree.fromstring(description_xml(request.getfixturevalue(which)))
    assert schema.validate(doc), "\n".join(str(e) for e in schema.error_log)
    assert doc.get("fmiVersion") == "3.0"


@pytest.mark.parametrize("which", ALL3)
def test_fmu_manipulation_toolbox_checks_it_clean(which, request):
    fmu = request.getfixturevalue(which)
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool", "-input", str(fmu), "-check"],
        capture_output=True, text=True, timeout=120,
    )
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert "compliant with FMI-3.0" in out, out
    assert "No semantic error against the FMI-3 standard" in out, out


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_archive_layout_and_exports(which, request):
    md = request.getfixturevalue(f"{which}3_md")
    fmu = request.getfixturevalue(f"{which}3_fmu")
    names = set(zipfile.ZipFile(fmu).namelist())
    identifiers = {i.modelIdentifier for i in (md.coSimulation, md.modelExchange) if i}
    assert {"modelDescription.xml", "documentation/index.html"} <= names
    assert {f"binaries/x86_64-linux/{i}.so" for i in identifiers} <= names
    assert not any(n.startswith("binaries/linux64/") for n in names)
    # The FMI 2.0 archive holds the same files but its binary, in its own place.
    fmi2 = set(zipfile.ZipFile(request.getfixturevalue(f"{which}_fmu")).namelist())
    assert {n.replace("binaries/linux64/", "binaries/x86_64-linux/") for n in fmi2} == names
    page = zipfile.ZipFile(fmu).read("documentation/index.html").decode()
    assert "FMI 3.0 archive." in page and "<table>" in page
    # Each binary exports its own version's functions only.
    lib = request.getfixturevalue(f"{which}3_dir") / "binaries" / "x86_64-linux" / f"{identifiers.pop()}.so"
    nm = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True)
    if nm.returncode == 0:
        symbols = {line.split()[-1] for line in nm.stdout.splitlines() if line.strip()}
        assert "fmi3DoStep" in symbols and "fmi3InstantiateCoSimulation" in symbols
        assert not any(s.startswith("fmi2") for s in symbols)


def _flags(fmu, element):
    root = ET.fromstring(description_xml(fmu))
    return root.find(element).attrib


def test_capabilities_say_what_the_binding_does(plant3_fmu, controller3_fmu):
    for fmu in (plant3_fmu, controller3_fmu):
        cs = _flags(fmu, "CoSimulation")
        assert cs["hasEventMode"] == "false"
        assert cs["mightReturnEarlyFromDoStep"] == "false"
        assert cs["providesIntermediateUpdate"] == "false"
        assert cs["providesDirectionalDerivatives"] == "false"
        assert cs["canGetAndSetFMUState"] == "true" and cs["canSerializeFMUState"] == "true"
        assert cs["canHandleVariableCommunicationStepSize"] == "true"
    me = _flags(plant3_fmu, "ModelExchange")
    assert me["providesDirectionalDerivatives"] == "false"
    assert me["needsCompletedIntegratorStep"] == "false"
    assert ET.fromstring(description_xml(controller3_fmu)).find("ModelExchange") is None


def _names(variables):
    return [v.name for v in variables]


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_the_description_is_the_fmi2_one(which, request):
    """Every FMI 2.0 variable with the same attributes, renumbered by the rule; the units, the
    enumeration, the experiment and the structure the same; time and the event indicators
    added."""
    md2 = request.getfixturevalue(f"{which}_md")
    md3 = request.getfixturevalue(f"{which}3_md")
    assert md3.fmiVersion == "3.0"
    assert md3.instantiationToken == md2.guid
    for attr in ("modelName", "description", "author", "version", "copyright", "license",
                 "generationTool", "generationDateAndTime", "variableNamingConvention"):
        assert getattr(md3, attr) == getattr(md2, attr), attr
    d2, d3 = md2.defaultExperiment, md3.defaultExperiment
    assert (d3.startTime, d3.stopTime, d3.tolerance, d3.stepSize) == (
        d2.startTime, d2.stopTime, d2.tolerance, d2.stepSize)
    units2 = {u.name: [(d.name, d.factor, d.offset) for d in u.displayUnits] for u in md2.unitDefinitions}
    units3 = {u.name: [(d.name, d.factor, d.offset) for d in u.displayUnits] for u in md3.unitDefinitions}
    assert units3 == units2
    types2 = {t.name: [(i.name, i.value, i.description) for i in t.items] for t in md2.typeDefinitions}
    types3 = {t.name: [(i.name, i.value, i.description) for i in t.items] for t in md3.typeDefinitions}
    assert types3 == types2

    by_name = {v.name: v for v in md3.modelVariables}
    for v2 in md2.modelVariables:
        v3 = by_name[v2.name]
        assert v3.type == TYPE_NAME[v2.type], v2.name
        assert v3.valueReference == TYPE_BLOCK[v2.type] + v2.valueReference, v2.name
        for attr in ("causality", "variability", "initial", "start", "unit", "displayUnit",
                     "min", "max", "description"):
            assert getattr(v3, attr) == getattr(v2, attr), (v2.name, attr)
        assert (v3.declaredType.name if v3.declaredType else None) == (
            v2.declaredType.name if v2.declaredType else None)
        assert (v3.derivative.name if v3.derivative else None) == (
            v2.derivative.name if v2.derivative else None), v2.name
    time = by_name["time"]
    assert (time.causality, time.valueReference) == ("independent", TIME_VR)
    extra = sorted(set(by_name) - {v.name for v in md2.modelVariables} - {"time"})
    assert extra == [f"event_indicator_{k + 1}" for k in range(md2.numberOfEventIndicators)]

    assert [(u.variable.name, _names(u.dependencies or [])) for u in md3.outputs] == [
        (u.variable.name, _names(u.dependencies or [])) for u in md2.outputs]
    assert _names(u.variable for u in md3.derivatives) == _names(u.variable for u in md2.derivatives)
    assert _names(u.variable for u in md3.initialUnknowns) == _names(u.variable for u in md2.initialUnknowns)
    assert [u.variable.valueReference for u in md3.eventIndicators] == [
        FIRST_INDICATOR_VR + k for k in range(md2.numberOfEventIndicators)]


def test_plant_cs_gives_the_fmi2_values(plant_fmu, plant3_fmu):
    common = dict(fmi_type="CoSimulation", stop_time=STOP_TIME, output_interval=0.01,
                  input=step_table(), output=PLANT_OUTPUTS)
    two = simulate_fmu(str(plant_fmu), **common)
    three = simulate_fmu(str(plant3_fmu), **common)
    assert len(two) == len(three) == round(STOP_TIME / 0.01) + 1
    np.testing.assert_array_equal(three["time"], two["time"])
    for name in PLANT_OUTPUTS:
        np.testing.assert_allclose(three[name], two[name], rtol=0, atol=1e-12, err_msg=name)
    assert three["psi"].max() > math.radians(-30.0)  # the inputs moved the body


def test_plant_me_gives_the_fmi2_angles_within_the_solvers_tolerance(plant_fmu, plant3_fmu):
    common = dict(fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                  record_events=False, stop_time=STOP_TIME, output_interval=0.01,
                  input=step_table(), output=["psi", "phi"])
    two = simulate_fmu(str(plant_fmu), **common)
    three = simulate_fmu(str(plant3_fmu), **common)
    cs = simulate_fmu(str(plant3_fmu), fmi_type="CoSimulation", stop_time=STOP_TIME,
                      output_interval=0.01, input=step_table(), output=["psi", "phi"])
    for name in ("psi", "phi"):
        # The same model through the same solver: equal to far below the solver's tolerance.
        np.testing.assert_allclose(three[name], two[name], rtol=0, atol=1e-9, err_msg=name)
        # And the independent CS integration agrees as the FMI 2.0 archive's does.
        assert np.abs(three[name] - cs[name]).max() < math.radians(0.01), name


def controller_inputs():
    """References stepping, measurements ramping: the controller's inputs, as FMPy applies
    them in both versions."""
    t = np.array([0.0, 1.0, 1.0, 2.5, 2.5, 4.0])
    psi_ref = np.radians([-20.0, -20.0, 10.0, 10.0, -5.0, -5.0])
    phi_ref = np.radians([0.0, 0.0, 30.0, 30.0, -20.0, -20.0])
    psi = np.radians([-45.0, -40.0, -40.0, -10.0, -10.0, 0.0])
    phi = np.radians([0.0, 2.0, 2.0, 10.0, 10.0, 5.0])
    names = ["time", "psi_ref", "phi_ref", "psi", "phi"]
    return np.array(list(zip(t, psi_ref, phi_ref, psi, phi)), dtype=[(n, np.float64) for n in names])


@pytest.mark.parametrize("mode", [1, 2, 3])
def test_controller_cs_gives_the_fmi2_values_in_every_mode(controller_fmu, controller3_fmu, mode):
    common = dict(fmi_type="CoSimulation", stop_time=4.0, output_interval=0.001,
                  input=controller_inputs(), output=CONTROLLER_OUTPUTS, start_values={"mode": mode})
    two = simulate_fmu(str(controller_fmu), **common)
    three = simulate_fmu(str(controller3_fmu), **common)
    np.testing.assert_array_equal(three["time"], two["time"])
    for name in CONTROLLER_OUTPUTS:
        np.testing.assert_allclose(three[name], two[name], rtol=0, atol=1e-12, err_msg=name)
    assert np.ptp(three["u1"]) > 0.1  # the law acted


H = 0.001
LOOP_STOP = 4.0


def closed_loop(plant, ctrl):
    """The FMPy-scripted loop of test_closed_loop.py (1 ms, Gauss-Seidel, controller first)."""
    plant.initialize(stop_time=LOOP_STOP)
    ctrl.initialize(stop_time=LOOP_STOP)
    psi_ref, phi_ref = math.radians(-10.0), math.radians(20.0)
    n = round(LOOP_STOP / H)
    log = np.empty((n, 4))
    for k in range(n):
        t = k * H
        psi, phi = plant.get("psi", "phi")
        ctrl.set(psi_ref=psi_ref, phi_ref=phi_ref, psi=psi, phi=phi)
        ctrl.step(t, H)
        u1, u2 = ctrl.get("u1", "u2")
        plant.set(u1=u1, u2=u2)
        plant.step(t, H)
        log[k] = (psi, phi, u1, u2)
    plant.free()
    ctrl.free()
    return log


def test_closed_loop_of_the_fmi3_fmus_is_the_fmi2_loop(plant_md, plant_dir, controller_md, controller_dir,
                                                       plant3_md, plant3_dir, controller3_md, controller3_dir):
    two = closed_loop(Slave(plant_md, plant_dir, instance_name="plant"),
                      Slave(controller_md, controller_dir, instance_name="controller"))
    three = closed_loop(Slave3(plant3_md, plant3_dir, instance_name="plant"),
                        Slave3(controller3_md, controller3_dir, instance_name="controller"))
    # One model, one law, one call sequence: the same bits.
    np.testing.assert_array_equal(three, two)
    assert abs(three[0, 0] - ref.PSI_MIN) < 1e-12
    assert three[-1, 0] > ref.PSI_MIN + math.radians(15.0)  # lifted off


def test_do_step_answers_no_event_no_early_return_and_the_reached_time(plant3_md, plant3_dir):
    s = Slave3(plant3_md, plant3_dir)
    s.initialize(stop_time=1.0)
    s.set(u1=0.6)
    for k in range(10):
        event, terminate, early, last = s.step(k * 0.1, 0.1)
        assert (event, terminate, early) == (False, False, False)
        assert abs(last - (k + 1) * 0.1) < 1e-12
    assert s.fmu.getFloat64([TIME_VR]) == pytest.approx([1.0], abs=1e-12)
    s.free()


def test_fmu_state_restores_and_deserializes_bit_identically(plant3_md, plant3_dir, plant_md, plant_dir):
    s = Slave3(plant3_md, plant3_dir)
    s.initialize()
    t = 0.0
    for k in range(300):
        s.set(u1=0.58, u2=0.1)
        s.step(t, 0.01)
        t = (k + 1) * 0.01
    state = s.fmu.getFMUState()
    blob = s.fmu.serializeFMUState(state)

    def run(n):
        out, tt = [], t
        for k in range(n):
            s.set(u1=0.5 + 0.1 * ((k // 40) % 2), u2=0.15 if (k // 25) % 2 else -0.05)
            s.step(tt, 0.01)
            tt = t + (k + 1) * 0.01
            out.append(s.get(*PLANT_OUTPUTS))
        return out

    first = run(200)
    s.fmu.setFMUState(state)
    assert run(200) == first
    copy = s.fmu.deserializeFMUState(blob)
    s.fmu.setFMUState(copy)
    assert run(200) == first
    assert first[0][0] != first[-1][0]
    s.fmu.freeFMUState(state)
    s.fmu.freeFMUState(copy)

    # An FMI 2.0 state of the same model is refused by name, not reinterpreted.
    two = Slave(plant_md, plant_dir)
    two.initialize()
    fmi2_state = two.fmu.getFMUstate()
    fmi2_blob = two.fmu.serializeFMUstate(fmi2_state)
    two.fmu.freeFMUstate(fmi2_state)
    two.free()
    with pytest.raises(FMICallException):
        s.fmu.deserializeFMUState(fmi2_blob)
    assert "'phase' where 'fmi3_phase' was expected" in s.log_text()
    s.free()


def test_event_indicator_variables_are_the_event_indicators(plant3_md, plant3_dir):
    m = Model3(plant3_md, plant3_dir)
    m.instantiate()
    m.fmu.enterInitializationMode(startTime=0.0)
    m.fmu.exitInitializationMode()
    m.fmu.updateDiscreteStates()
    m.fmu.enterContinuousTimeMode()
    m.set(u1=0.6)
    n = len(plant3_md.eventIndicators)
    assert n == 4
    z = (ctypes.c_double * n)()
    m.fmu.getEventIndicators(z, n)
    assert m.fmu.getFloat64([FIRST_INDICATOR_VR + k for k in range(n)]) == list(z)
    assert any(v != 0.0 for v in z)
    assert m.fmu.getNumberOfEventIndicators() == n
    assert m.fmu.getNumberOfContinuousStates() == len(plant3_md.derivatives)
    m.free()


def test_bad_calls_are_refused_with_a_reason(plant3_md, plant3_dir, controller3_md, controller3_dir):
    wrong = Slave3(plant3_md, plant3_dir, token="{not-it}", instance_name="wrong")
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.instantiate()
    assert "wrong instantiationToken '{not-it}'" in wrong.log_text()
    wrong.free()

    event_mode = Slave3(plant3_md, plant3_dir)
    with pytest.raises(Exception, match="Failed to instantiate"):
        event_mode.instantiate(event_mode_used=True)
    assert "hasEventMode" in event_mode.log_text()
    event_mode.free()

    def fresh():
        s = Slave3(plant3_md, plant3_dir)
        s.initialize()
        return s

    cases = [
        (lambda s: s.fmu.setFloat64([s.vr("u1")], [float("nan")]), "non-finite value NaN for variable 'u1'"),
        (lambda s: s.fmu.setFloat64([12345], [1.0]), "unknown value reference 12345"),
        (lambda s: s.fmu.getFloat64([s.vr("quantize")]), "'quantize' is a Boolean variable, not Float64"),
        (lambda s: s.fmu.setFloat64([s.vr("a_psi")], [0.01]), "fixed parameter"),
        (lambda s: s.fmu.setFloat64([s.vr("u1")], [1.5]), "outside its range"),
        (lambda s: s.fmu.exitInitializationMode(), "Illegal call sequence"),
        (lambda s: s.fmu.enterEventMode(), "no event mode"),
        (lambda s: s.step(0.5, 0.1), "does not match the FMU time"),
        (lambda s: s.fmu.setFloat64([TIME_VR], [1.0]), "independent variable"),
    ]
    for call, reason in cases:
        s = fresh()
        with pytest.raises(FMICallException):
            call(s)
        assert reason in s.log_text(), (reason, s.log_text())
        s.free()

    # The controller's enumeration through fmi3SetInt64, its range checked.
    c = Slave3(controller3_md, controller3_dir)
    c.instantiate()
    c.fmu.enterInitializationMode(startTime=0.0)
    c.fmu.setInt64([c.vr("mode")], [2])
    assert c.fmu.getInt64([c.vr("mode")]) == [2]
    with pytest.raises(FMICallException):
        c.fmu.setInt32([c.vr("mode")], [2])
    assert "'mode' is an Enumeration variable, not Int32" in c.log_text()
    c.free()


LOOP_CSV = """rule;from_fmu;from_port;to_fmu;to_port
FMU;DOBController.fmu;;;
FMU;CE150Plant.fmu;;;
LINK;CE150Plant.fmu;psi;DOBController.fmu;psi
LINK;CE150Plant.fmu;phi;DOBController.fmu;phi
LINK;DOBController.fmu;u1;CE150Plant.fmu;u1
LINK;DOBController.fmu;u2;CE150Plant.fmu;u2
INPUT;;psi_ref;DOBController.fmu;psi_ref
INPUT;;phi_ref;DOBController.fmu;phi_ref
OUTPUT;CE150Plant.fmu;psi;;psi
OUTPUT;CE150Plant.fmu;phi;;phi
"""


def container(tmp_path, name, plant, controller):
    """fmucontainer's FMI 3.0 container of the loop (its own C runtime imports the two FMUs,
    steps them in the listed order, controller first, at 1 ms); returns the archive."""
    work = tmp_path / name
    work.mkdir()
    (work / "CE150Plant.fmu").write_bytes(Path(plant).read_bytes())
    (work / "DOBController.fmu").write_bytes(Path(controller).read_bytes())
    (work / "loop.csv").write_text(LOOP_CSV)
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmucontainer", "-container", "loop.csv:0.001",
         "-fmi", "3", "-sequential", "-no-auto-input", "-no-auto-output", "-no-auto-link"],
        cwd=work, capture_output=True, text=True, timeout=300,
    )
    assert run.returncode == 0 and (work / "loop.fmu").is_file(), run.stdout + run.stderr
    return work / "loop.fmu"


def test_fmucontainer_runs_the_fmi3_loop_as_the_fmi2_one_and_as_fmpy(
        tmp_path, plant_fmu, controller_fmu, plant3_fmu, controller3_fmu,
        plant3_md, plant3_dir, controller3_md, controller3_dir):
    starts = {"psi_ref": math.radians(-10.0), "phi_ref": math.radians(20.0)}
    runs = {}
    for version, plant, ctrl in (("fmi2", plant_fmu, controller_fmu), ("fmi3", plant3_fmu, controller3_fmu)):
        loop = container(tmp_path, version, plant, ctrl)
        inside = set(zipfile.ZipFile(loop).namelist())
        platform = "x86_64-linux" if version == "fmi3" else "linux64"
        assert any(n.endswith(f"binaries/{platform}/CE150Plant.so") for n in inside), inside
        runs[version] = simulate_fmu(str(loop), stop_time=LOOP_STOP, output_interval=H,
                                     start_values=starts, output=["psi", "phi"])
    for name in ("psi", "phi"):
        np.testing.assert_array_equal(runs["fmi3"][name], runs["fmi2"][name], err_msg=name)
    # The container's sequential order is the scripted loop's Gauss-Seidel, controller first.
    log = closed_loop(Slave3(plant3_md, plant3_dir, instance_name="plant"),
                      Slave3(controller3_md, controller3_dir, instance_name="controller"))
    np.testing.assert_array_equal(runs["fmi3"]["psi"][:-1], log[:, 0])
    np.testing.assert_array_equal(runs["fmi3"]["phi"][:-1], log[:, 1])
    assert runs["fmi3"]["psi"][-1] > ref.PSI_MIN + math.radians(15.0)


def test_scheduled_execution_ticks_compute_the_cs_samples(controller_se_fmu, controller3_md, controller3_dir,
                                                          tmp_path):
    """DOBControllerSE.fmu: one input clock of period Ts; each fmi3ActivateModelPartition at a
    tick gives the outputs a CS step of Ts gives, bit for bit, in every mode."""
    md = read_model_description(str(controller_se_fmu))
    assert md.coSimulation is None and md.modelExchange is None
    assert md.scheduledExecution.modelIdentifier == "DOBController"
    (clock,) = [v for v in md.modelVariables if v.type == "Clock"]
    assert (clock.causality, clock.intervalVariability) == ("input", "fixed")
    by_name = {v.name: v for v in md.modelVariables}
    for name in ["psi_ref", "phi_ref", "psi", "phi", *CONTROLLER_OUTPUTS]:
        assert by_name[name].clocks == [clock], name
    unzip = extract(str(controller_se_fmu), str(tmp_path / "se"))
    ts = 0.001
    for mode in (1, 2, 3):
        messages = []
        se = FMU3ScheduledExecution(guid=md.instantiationToken, unzipDirectory=unzip,
                                    modelIdentifier="DOBController", instanceName="se")
        se.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
        se.enterInitializationMode(startTime=0.0)
        se.setInt64([by_name["mode"].valueReference], [mode])
        se.exitInitializationMode()
        vrs = (fmi3ValueReference * 1)(clock.valueReference)
        interval, qualifier = (ctypes.c_double * 1)(), (ctypes.c_int * 1)()
        se.getIntervalDecimal(vrs, interval, qualifier)
        assert (interval[0], qualifier[0]) == (ts, 2)  # the period Ts, "changed" at first

        cs = Slave3(controller3_md, controller3_dir)
        cs.initialize(start_values={"mode": mode})
        ins = controller_inputs()
        out_vrs = [by_name[n].valueReference for n in CONTROLLER_OUTPUTS]
        in_names = ["psi_ref", "phi_ref", "psi", "phi"]
        in_vrs = [by_name[n].valueReference for n in in_names]
        u1 = []
        for k in range(3000):
            t = k * ts
            values = [float(np.interp(t, ins["time"], ins[n])) for n in in_names]
            se.setFloat64(in_vrs, values)
            se.activateModelPartition(clock.valueReference, t)
            cs.set(**dict(zip(in_names, values)))
            cs.step(t, ts)
            outputs = se.getFloat64(out_vrs)
            assert outputs == cs.fmu.getFloat64(out_vrs), (mode, t)
            u1.append(outputs[0])
        assert np.ptp(u1) > 0.1, mode  # the law acted
        # A tick off the clock's grid is refused with the reason.
        with pytest.raises(FMICallException):
            se.activateModelPartition(clock.valueReference, 10.0)
        assert any("is not the sample clock's next tick" in m for m in messages), messages
        se.freeInstance()
        cs.free()
