"""The packed FMUs' debug logging as FMPy meets it: `loggingOn = True` at instantiation (FMPy's
`debug_logging`, libcosim's default) gives the events and every error but not the message per
FMI call (`logCalls`), which an importer turns on by naming it in `fmi2SetDebugLogging` /
`fmi3SetDebugLogging`, or with no category named (the standard: all categories). Counted by
the logger callbacks FMPy passes, for both FMUs and both FMI versions."""

import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmi3_session import Slave3
from fmu_session import Slave, simulate_logged

# The inputs and outputs one communication step exchanges, per FMU.
EXCHANGE = {
    "plant": ({"u1": 0.6, "u2": 0.1}, ("psi", "phi")),
    "controller": ({"psi_ref": -0.3, "phi_ref": 0.5, "psi": -0.78, "phi": 0.0}, ("u1", "u2")),
}
NAMES = {2: ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"),
         3: ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")}


def step_calls(which, version):
    """The calls of one `exchange`: a setter per input (as the session sets them), the step,
    one getter."""
    set_, step, get = NAMES[version]
    return [set_] * len(EXCHANGE[which][0]) + [step, get]


def traced(slave, version):
    """The functions the logCalls messages name, in order (FMI 3.0 puts the instance first)."""
    prefix = "test: " if version == 3 else ""
    return [m.removeprefix(prefix) for _, c, m in slave.messages if c == "logCalls"]


def exchange(slave, which, t, h=1e-3):
    inputs, outputs = EXCHANGE[which]
    slave.set(**inputs)
    slave.step(t, h)
    slave.get(*outputs)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("which", ["plant", "controller"])
def test_logging_on_gives_no_call_trace_until_it_is_named(which, version, request):
    suffix = "3" if version == 3 else ""
    md = request.getfixturevalue(f"{which}{suffix}_md")
    unzip = request.getfixturevalue(f"{which}{suffix}_dir")
    slave = (Slave3 if version == 3 else Slave)(md, unzip)
    slave.instantiate(logging_on=True)
    slave.initialize()
    for k in range(100):
        exchange(slave, which, k * 1e-3)
    assert traced(slave, version) == []
    assert not [m for m in slave.messages if m[1] == "logCalls"]

    calls = step_calls(which, version)
    n = len(calls)
    slave.fmu.setDebugLogging(True, ["logCalls"])
    exchange(slave, which, 0.100)
    exchange(slave, which, 0.101)
    assert traced(slave, version) == calls * 2

    slave.fmu.setDebugLogging(False, ["logCalls"])
    exchange(slave, which, 0.102)
    # the call that turned it off is the last one traced
    assert traced(slave, version)[2 * n:] == [f"fmi{version}SetDebugLogging"]

    # No category named: every category, the trace included (FMI 2.0 §2.1.5, FMI 3.0).
    slave.fmu.setDebugLogging(True, [])
    exchange(slave, which, 0.103)
    assert traced(slave, version)[2 * n + 1:] == calls

    # Everything off: still, an error reaches the logger, naming the function and the variable.
    slave.fmu.setDebugLogging(False, [])
    exchange(slave, which, 0.104)
    assert len(traced(slave, version)) == 3 * n + 2
    name = "u1" if which == "plant" else "psi_ref"
    with pytest.raises(FMICallException):
        slave.set(**{name: 1e6})
    errors = [m for s, _, m in slave.messages if s == 3]  # fmi2Error = fmi3Error = 3
    assert len(errors) == 1 and name in errors[0] and "range" in errors[0], slave.messages
    slave.free()


def test_debug_logging_in_fmpy_shows_the_events_and_not_the_calls(plant_fmu):
    """`simulate_fmu(debug_logging=True)` instantiates with loggingOn = True: the ME run's
    mode changes (lift-off, stick) are logged, no call is."""
    _, messages = simulate_logged(plant_fmu, fmi_type="ModelExchange", stop_time=5.0,
                                  start_values={"u1": 0.6}, output=["psi"], debug_logging=True)
    categories = {c for _, c, _ in messages}
    assert "logCalls" not in categories
    events = [m for _, c, m in messages if c == "logEvents"]
    assert events and all("states re-initialised" in m for m in events), messages[:5]


def test_fmpy_prints_what_the_next_fmu_logs_after_a_run_with_a_logger_of_its_own(
        plant_fmu, plant_md, plant_dir, capsys):
    """After a run with a logger of the test's own, an FMU that FMPy instantiates with its
    default callbacks logs through FMPy's printer again (fmu_session.simulate_logged): not
    through the freed callback of that run, which crashed the suite's next FMU that logged."""
    simulate_logged(plant_fmu, stop_time=0.01, output=["psi"])
    unit = FMU2Slave(guid=plant_md.guid, unzipDirectory=str(plant_dir),
                     modelIdentifier=plant_md.coSimulation.modelIdentifier, instanceName="after")
    unit.instantiate()
    u1 = next(v.valueReference for v in plant_md.modelVariables if v.name == "u1")
    with pytest.raises(FMICallException):
        unit.setReal([u1], [1e6])  # out of range: the FMU logs an error
    unit.freeInstance()
    printed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[ERROR]")]
    assert len(printed) == 1 and "u1" in printed[0] and "range" in printed[0], printed


@pytest.mark.parametrize("which", ["plant_fmu", "controller_fmu", "plant3_fmu", "controller3_fmu"])
def test_the_documentation_page_says_so(which, request):
    """Each archive's page lists every category of its description with its setting after
    loggingOn = true, the call trace off until named."""
    fmu = request.getfixturevalue(which)
    with zipfile.ZipFile(fmu) as z:
        page = z.read("documentation/index.html").decode()
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert "<h2>Logging</h2>" in page and "<!-- LOGGING -->" not in page
    for category in root.find("LogCategories"):
        assert f"<tr><td><code>{category.get('name')}</code></td>" in page, category.get("name")
    row = next(line for line in page.splitlines() if line.startswith("<tr><td><code>logCalls"))
    assert "<strong>off</strong>" in row
    events = next(line for line in page.splitlines() if line.startswith("<tr><td><code>logEvents"))
    assert events.endswith("<td>on</td></tr>")
