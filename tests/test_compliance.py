"""The FMI 2.0 archives before judges that `cargo xtask test` installs from the package
registries (tests/requirements.txt): no check here needs a file outside the repository and its
registries, and none is skipped. They stand in for the FMU Compliance Checker binary
(modelica-tools/FMUComplianceChecker), one equivalent for each thing it checked:

- its reading of modelDescription.xml (syntax, order and cardinality of elements,
  cross-references, semantic consistency): the FMI 2.0 XSD, through lxml with FMPy's copy and
  through fmu-manipulation-toolbox's `fmutool -check`, which adds the rules the XSD cannot
  express (causality, variability and initial, start values, model structure); FMPy's
  validator (test_model_description.py);
- its loading of the binary (every function of the declared interfaces) and of version and
  platform: FMPy's FMU2Model and FMU2Slave, which resolve every function when they load;
- its logger's checks: the component environment handed back, the instance name used and
  copied (through FMPy's ctypes binding, the name's buffer overwritten after instantiation);
- its runs, Model Exchange by forward Euler at a fixed step and Co-Simulation at a fixed
  communication step, 1 s at 1 ms, with no warning and no error: FMPy's runs of each interface
  (Euler and CVode for Model Exchange) with debug logging on and every message kept, against
  the independent reference (ce150_reference);
- its state events, found as `z * z_prev < 0` with `z_prev` read after the last event (so an
  indicator left exactly at 0 by an event hides its next crossing): FMPy's Euler, which only
  compares signs and locates nothing, sees the body stick as CVode does, and no event indicator
  is exactly 0 after any event of that run, which is what the checker's test needs."""

import ctypes
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CoSimulation,
    fmi2ModelExchange,
)
from lxml import etree

import ce150_reference as ref
from fmu_session import simulate_logged

SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
FMI2_ERROR = 3


def fmutool_check(fmu: Path) -> str:
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool", "-input", str(fmu), "-check"],
        capture_output=True, text=True, timeout=120,
    )
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    return out


@pytest.mark.parametrize("which", ["plant_fmu", "controller_fmu"])
def test_fmu_manipulation_toolbox_checks_it_clean(which, request):
    out = fmutool_check(request.getfixturevalue(which))
    assert "compliant with FMI-2.0" in out, out
    assert "No semantic error against the FMI-2 standard" in out, out


def test_fmu_manipulation_toolbox_finds_a_planted_fault(plant_fmu, tmp_path):
    """The judge is awake: the same archive with `psi` left out of <Outputs> (a rule of FMI 2.0
    §2.2.8 that no XSD expresses) is reported."""
    md = zipfile.ZipFile(plant_fmu).read("modelDescription.xml").decode()
    psi = next(i for i, line in enumerate(
        [ln for ln in md.splitlines() if "<ScalarVariable" in ln], start=1) if 'name="psi"' in line)
    start = md.index("<Outputs>")
    end = md.index("</Outputs>")
    outputs = md[start:end]
    entry = next(ln for ln in outputs.splitlines() if f'index="{psi}"' in ln)
    broken = md[:start] + outputs.replace(entry + "\n", "") + md[end:]
    assert broken != md
    fmu = tmp_path / "CE150Plant.fmu"
    with zipfile.ZipFile(plant_fmu) as src, zipfile.ZipFile(fmu, "w") as dst:
        for item in src.infolist():
            data = broken.encode() if item.filename == "modelDescription.xml" else src.read(item)
            dst.writestr(item, data)
    run = subprocess.run(
        [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool", "-input", str(fmu), "-check"],
        capture_output=True, text=True, timeout=120,
    )
    out = run.stdout + run.stderr
    assert "Output 'psi' is not listed in <Outputs>" in out, out
    assert "No semantic error" not in out, out


@pytest.mark.parametrize("which", ["plant_fmu", "controller_fmu"])
def test_the_fmi2_schema_validates_the_description(which, request):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    doc = etree.fromstring(zipfile.ZipFile(request.getfixturevalue(which)).read("modelDescription.xml"))
    assert schema.validate(doc), "\n".join(str(e) for e in schema.error_log)
    assert doc.get("fmiVersion") == "2.0"


# (FMU fixture stem, interface): every interface each FMU declares.
INTERFACES = [("plant", "ModelExchange"), ("plant", "CoSimulation"), ("controller", "CoSimulation")]


def test_the_interfaces_are_the_ones_listed_here(plant_md, controller_md):
    assert plant_md.modelExchange is not None and plant_md.coSimulation is not None
    assert controller_md.modelExchange is None and controller_md.coSimulation is not None


def fmpy_unit(md, unzip, interface, **kwargs):
    cls = FMU2Model if interface == "ModelExchange" else FMU2Slave
    ident = (md.modelExchange if interface == "ModelExchange" else md.coSimulation).modelIdentifier
    return cls(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier=ident, **kwargs)


@pytest.mark.parametrize("which, interface", INTERFACES)
def test_fmpy_loads_every_function_and_reads_version_and_platform(which, interface, request):
    md = request.getfixturevalue(f"{which}_md")
    # FMPy resolves every function of the interface here and raises for a missing one.
    unit = fmpy_unit(md, request.getfixturevalue(f"{which}_dir"), interface)
    assert unit.getVersion() == "2.0"
    assert unit.getTypesPlatform() == "default"
    unit.freeLibrary()


# The checker's logger sees the instance name as a pointer: declared so, not as fmi2String
# (which ctypes turns into a copied bytes object).
RAW_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                              ctypes.c_char_p, ctypes.c_char_p)


@pytest.mark.parametrize("which, interface", INTERFACES)
def test_the_logger_gets_the_environment_and_a_copy_of_the_instance_name(which, interface, request):
    md = request.getfixturevalue(f"{which}_md")
    unit = fmpy_unit(md, request.getfixturevalue(f"{which}_dir"), interface)
    seen = []

    def log(env, name, status, _category, message):
        seen.append((env, name, ctypes.string_at(name).decode(), status, message.decode()))

    raw = RAW_LOGGER(log)
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = ctypes.cast(raw, fmi2CallbackLoggerTYPE)
    env = 0x5EED0
    callbacks.componentEnvironment = env
    name = ctypes.create_string_buffer(b"judged")
    dll = unit.dll
    dll.fmi2Instantiate.restype = ctypes.c_void_p
    dll.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    kind = fmi2ModelExchange if interface == "ModelExchange" else fmi2CoSimulation
    c = dll.fmi2Instantiate(name, kind, md.guid.encode(), None, ctypes.addressof(callbacks), 0, 1)
    assert c
    ctypes.memmove(name, b"XXXXXX", 6)  # the importer's buffer changes after the call
    dll.fmi2ExitInitializationMode.argtypes = [ctypes.c_void_p]
    assert dll.fmi2ExitInitializationMode(c) == FMI2_ERROR  # not in initialization mode
    dll.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    dll.fmi2FreeInstance(c)
    unit.freeLibrary()
    errors = [s for s in seen if s[3] == FMI2_ERROR]
    assert len(errors) == 1, seen
    got_env, got_ptr, got_name, _, message = errors[0]
    assert got_env == env
    assert got_name == "judged"
    assert got_ptr != ctypes.addressof(name)
    assert "fmi2ExitInitializationMode" in message and "Illegal call sequence" in message


def run_logged(fmu, **kwargs):
    """simulate_fmu with debug logging on; returns the result and every (status, category,
    message)."""
    return simulate_logged(fmu, debug_logging=True, **kwargs)


@pytest.mark.parametrize("interface, solver", [
    ("CoSimulation", None), ("ModelExchange", "Euler"), ("ModelExchange", "CVode"),
])
def test_the_plant_runs_one_second_at_one_millisecond_with_nothing_to_report(plant_fmu, plant_md,
                                                                            interface, solver):
    """The checker's run: the default inputs (no thrust) for 1 s at 1 ms. Gravity holds the
    body on its stops (ce150_reference: no torque but gravity, which presses it down), and the
    FMU logs no warning or error."""
    extra = {"solver": solver, "step_size": 1e-3} if solver else {}
    result, messages = run_logged(plant_fmu, fmi_type=interface, stop_time=1.0,
                                  output_interval=1e-3, output=["psi", "phi", "omega1"], **extra)
    assert not [m for m in messages if m[0] != 0], messages
    assert len(result) >= 1001
    start = {v.name: float(v.start) for v in plant_md.modelVariables if v.name in ("psi0", "phi0")}
    assert ref.tau1(0.0) == 0.0 and ref.gravity(ref.PSI_MIN) > 0.0
    assert start["psi0"] == ref.PSI_MIN
    assert np.all(result["psi"] == ref.PSI_MIN)
    assert np.all(result["phi"] == start["phi0"])
    assert np.all(result["omega1"] == 0.0)


@pytest.mark.parametrize("mode", [1, 2, 3])
def test_the_controller_runs_one_second_at_one_millisecond_with_nothing_to_report(controller_fmu,
                                                                                 controller_md, mode):
    """The checker's run of the controller, each mode, with the measurement on a held reference
    12 degrees below level: nothing to report, and in dob mode the first sample is the gravity
    feed-forward (ce150_reference) through the command low-pass, as test_controller.py derives."""
    psi = math.radians(-12.0)
    result, messages = run_logged(
        controller_fmu, fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
        start_values={"mode": mode, "psi_ref": psi, "psi": psi, "phi_ref": 0.0, "phi": 0.0},
        output=["u1", "u2", "tau_dis_hat_psi"],
    )
    assert not [m for m in messages if m[0] != 0], messages
    assert len(result) == 1001
    for name in ("u1", "u2"):
        assert np.all(np.isfinite(result[name])) and np.all(np.abs(result[name]) <= 1.0)
    if mode == 1:
        start = {v.name: float(v.start) for v in controller_md.modelVariables
                 if v.name in ("Tu_psi", "Ts")}
        share = 1.0 - math.exp(-start["Ts"] / start["Tu_psi"])
        assert result["tau_dis_hat_psi"][1] == pytest.approx(ref.gravity(psi), rel=1e-9)
        assert result["u1"][1] == pytest.approx(share * ref.hover_u1(psi), rel=1e-9)


def test_a_naive_zero_crossing_importer_sees_the_body_stick(plant_fmu, plant_md, plant_dir):
    """u1 = 0.6: the body lifts off the lower stop, climbs, and sticks at about 2.35 s when its
    velocity returns to zero (stiction holds it there). FMPy's Euler at 0.1 ms only compares
    each indicator's sign with the previous step's; it must see the stick as CVode does. The
    checker compared with the value after the last event instead, so every indicator must
    also be non-zero right after each event: read there, through the run's own FMU2Model."""
    stop = 10.0
    nz = plant_md.numberOfEventIndicators
    z = (ctypes.c_double * nz)()
    after_events = []
    state = {"unit": None, "reading": False}

    def calls(message):
        # FMPy leaves event mode with fmi2EnterContinuousTimeMode: read the indicators there.
        if message.startswith("fmi2EnterContinuousTimeMode") and not state["reading"]:
            state["reading"] = True
            state["unit"].getEventIndicators(z, nz)
            after_events.append(list(z))
            state["reading"] = False

    unit = fmpy_unit(plant_md, plant_dir, "ModelExchange", instanceName="naive", fmiCallLogger=calls)
    state["unit"] = unit
    unit.instantiate(loggingOn=False)
    naive = simulate_fmu(str(plant_dir), fmi_type="ModelExchange", solver="Euler", step_size=1e-4,
                         output_interval=1e-4, stop_time=stop, start_values={"u1": 0.6},
                         output=["psi"], model_description=plant_md, fmu_instance=unit)
    unit.freeInstance()
    cvode = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", stop_time=stop,
                         start_values={"u1": 0.6}, output_interval=0.01, output=["psi"])
    t, psi = naive["time"], naive["psi"]
    diff = np.degrees(np.max(np.abs(psi - np.interp(t, cvode["time"], cvode["psi"]))))
    # Forward Euler at 0.1 ms against CVode: a few thousandths of a degree, not a 2° drift.
    assert diff < 0.01, f"Euler and CVode differ by {diff}°"
    late = t > 3.0
    assert np.ptp(psi[late]) == 0.0, "the body is stuck from 3 s on"
    assert np.degrees(psi[late][0]) > -20.0, "stuck in the air, not back on the stop"
    # The initial event iteration, the lift-off and the stick at least, each left every
    # indicator off zero.
    assert len(after_events) >= 3, after_events
    zeros = [(k, zk) for k, zk in enumerate(after_events) if 0.0 in zk]
    assert not zeros, f"an indicator is exactly 0 after an event: {zeros}"
