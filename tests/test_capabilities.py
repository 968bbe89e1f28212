"""Every capability flag an FMU declares true is exercised here, read from its
modelDescription.xml: a flag without an exercise, or one whose exercise fails, fails a test.
(The declared flags are promises to importers; a false promise gives wrong results silently.)"""

import ctypes
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE

from fmu_session import Slave

# Capability attributes of FMI 2.0 (§3.3.1, §4.3.1) with no behaviour to exercise when true
# that the standard asks of an FMU: none here is declared true (checked below).
NOT_DECLARED = {"needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess",
                "canInterpolateInputs", "canRunAsynchronuously", "providesDirectionalDerivative"}


def declared(fmu, interface: str) -> set[str]:
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    element = root.find(interface)
    assert element is not None, f"{fmu.name} has no <{interface}>"
    return {k for k, v in element.attrib.items() if v == "true"}


# ---- the exercises, each on a ready instance factory ----

def plant_inputs(s):
    s.set(u1=0.6, u2=0.2)


def controller_inputs(s):
    s.set(psi_ref=0.2, phi_ref=-0.4, psi=-0.7, phi=0.1)


CASES = {
    "CE150Plant": ("plant", plant_inputs, ["psi", "phi"], 1e-3),
    "DOBController": ("controller", controller_inputs, ["u1", "u2"], 1e-3),
}


def slave(request, name, **kwargs):
    kind = CASES[name][0]
    s = Slave(request.getfixturevalue(f"{kind}_md"), request.getfixturevalue(f"{kind}_dir"),
              **kwargs)
    s.t = 0.0
    return s


def run(s, name, steps):
    """Steps through `steps` (lengths) from the instance's time with the case's inputs;
    outputs after each."""
    _, inputs, outputs, _ = CASES[name]
    rows = []
    for h in steps:
        inputs(s)
        try:
            s.step(s.t, h)
        except Exception as e:
            raise AssertionError(f"step [{s.t}, +{h}]: {e}\n{s.log_text()}") from e
        s.t += h
        rows.append(s.get(*outputs))
    return np.array(rows)


def variable_step(request, name):
    # Irregular steps that meet the fixed 1 ms grid every 3 ms; the results there agree.
    fixed = slave(request, name, instance_name="fixed")
    fixed.initialize()
    a = run(fixed, name, [1e-3] * 600)[2::3]
    varied = slave(request, name, instance_name="varied")
    varied.initialize()
    pattern = [0.4e-3, 0.6e-3, 1.3e-3, 0.2e-3, 0.5e-3]  # 3 ms, cut in five
    b = run(varied, name, pattern * 200)[4::5]
    assert np.ptp(a, axis=0).min() > 1e-3, "the outputs move: not a trivial agreement"
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    fixed.free()
    varied.free()


def get_and_set_state(request, name):
    s = slave(request, name)
    s.initialize()
    run(s, name, [1e-3] * 100)
    state, t = s.fmu.getFMUState(), s.t
    first = run(s, name, [1e-3] * 200)
    s.fmu.setFMUState(state)
    s.t = t
    again = run(s, name, [1e-3] * 200)
    assert np.array_equal(first, again), "set state, step again: bit-identical"
    s.fmu.freeFMUState(state)
    s.free()


def serialize_state(request, name):
    s = slave(request, name)
    s.initialize()
    run(s, name, [1e-3] * 100)
    state = s.fmu.getFMUState()
    blob, t = s.fmu.serializeFMUState(state), s.t
    s.fmu.freeFMUState(state)
    first = run(s, name, [1e-3] * 200)
    restored = s.fmu.deserializeFMUState(blob)
    s.fmu.setFMUState(restored)
    s.t = t
    again = run(s, name, [1e-3] * 200)
    assert np.array_equal(first, again), "serialize, deserialize, step again: bit-identical"
    s.free()


def without_memory_functions(request, name):
    # The importer passes no allocateMemory/freeMemory (NULL): the FMU must not need them.
    s = slave(request, name)
    s._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE()
    s._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE()
    s.initialize()
    rows = run(s, name, [1e-3] * 300)
    reference = slave(request, name, instance_name="with-memory-functions")
    reference.initialize()
    assert np.array_equal(rows, run(reference, name, [1e-3] * 300))
    s.free()
    reference.free()


EXERCISES = {
    "canHandleVariableCommunicationStepSize": variable_step,
    "canGetAndSetFMUstate": get_and_set_state,
    "canSerializeFMUstate": serialize_state,
    "canNotUseMemoryManagementFunctions": without_memory_functions,
}


@pytest.mark.parametrize("name", ["CE150Plant", "DOBController"])
def test_every_co_simulation_capability_declared_is_true(name, request):
    fmu = request.getfixturevalue(f"{CASES[name][0]}_fmu")
    flags = declared(fmu, "CoSimulation")
    assert not flags & NOT_DECLARED, flags & NOT_DECLARED
    assert flags <= set(EXERCISES) | {"modelIdentifier"}, f"no exercise for {flags - set(EXERCISES)}"
    assert "canHandleVariableCommunicationStepSize" in flags
    for flag in sorted(flags & set(EXERCISES)):
        EXERCISES[flag](request, name)


def me_run(md, unzip_dir, call_completed: bool, callbacks_null=False, t_end=1.0, h=1e-4):
    """Forward Euler over the plant's ME interface with event handling (sign changes of the
    indicators); u1 = 0.6 lifts the body off the stop. Returns psi at every step."""
    m = FMU2Model(guid=md.guid, unzipDirectory=str(unzip_dir),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    m.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setReal([vr["u1"]], [0.6])
    m.exitInitializationMode()

    def event_iteration():
        while m.newDiscreteStates()[0]:
            pass

    event_iteration()
    m.enterContinuousTimeMode()
    nx, nz = md.numberOfContinuousStates, md.numberOfEventIndicators
    x, dx = np.zeros(nx), np.zeros(nx)
    z, z_prev = np.zeros(nz), np.zeros(nz)
    px = x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    pdx = dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    pz = z.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    m.getContinuousStates(px, nx)
    m.getEventIndicators(pz, nz)
    psi = []
    for i in range(int(round(t_end / h))):
        z_prev[:] = z
        m.getDerivatives(pdx, nx)
        x += h * dx
        m.setTime((i + 1) * h)
        m.setContinuousStates(px, nx)
        m.getEventIndicators(pz, nz)
        if call_completed:
            m.completedIntegratorStep()
        if np.any(np.sign(z) != np.sign(z_prev)):
            m.enterEventMode()
            event_iteration()
            m.enterContinuousTimeMode()
            m.getContinuousStates(px, nx)
            m.getEventIndicators(pz, nz)
        psi.append(m.getReal([vr["psi"]])[0])
    m.terminate()
    m.freeInstance()
    return np.array(psi)


def test_every_model_exchange_capability_declared_is_true(plant_fmu, plant_md, plant_dir,
                                                           request):
    flags = declared(plant_fmu, "ModelExchange")
    assert not flags & NOT_DECLARED, flags & NOT_DECLARED
    me_flags = {"canGetAndSetFMUstate", "canSerializeFMUstate",
                "canNotUseMemoryManagementFunctions", "completedIntegratorStepNotNeeded"}
    assert flags <= me_flags | {"modelIdentifier"}, f"no exercise for {flags - me_flags}"
    # completedIntegratorStepNotNeeded: a solver that never calls fmi2CompletedIntegratorStep
    # gets exactly the trajectory of one that calls it after every step.
    assert "completedIntegratorStepNotNeeded" in flags
    with_calls = me_run(plant_md, plant_dir, call_completed=True)
    without = me_run(plant_md, plant_dir, call_completed=False)
    assert with_calls[-1] > with_calls[0] + 0.1, "the body lifted off"
    assert np.array_equal(with_calls, without)
    # The state and memory flags are the same code path as in Co-Simulation (one instance
    # type serves both interfaces); exercised there on this FMU.
    for flag in sorted(flags & set(EXERCISES)):
        EXERCISES[flag](request, "CE150Plant")
