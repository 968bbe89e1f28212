"""Misuse through FMPy's ctypes binding must give FMI error statuses and log messages that say
what was wrong, never a crash of the importing process."""

import math

import pytest

from fmu_session import FMICallException, Slave

FMI2_ERROR = 3
WRONG_GUID = "{00000000-0000-0000-0000-000000000000}"


@pytest.fixture(params=["plant", "controller"])
def fmu(request):
    md = request.getfixturevalue(f"{request.param}_md")
    unzip_dir = request.getfixturevalue(f"{request.param}_dir")
    return md, unzip_dir


def test_wrong_guid_fails_to_instantiate(fmu):
    md, unzip_dir = fmu
    assert md.guid != WRONG_GUID
    slave = Slave(md, unzip_dir, guid=WRONG_GUID)
    with pytest.raises(Exception, match="instantiate"):
        slave.instantiate()
    assert "guid" in slave.log_text().lower()
    slave.free()


def test_do_step_before_initialization_is_an_error(fmu):
    md, unzip_dir = fmu
    slave = Slave(md, unzip_dir)
    slave.instantiate()
    with pytest.raises(FMICallException) as raised:
        slave.step(0.0, 0.001)
    assert raised.value.status == FMI2_ERROR
    errors = [m for status, _, m in slave.messages if status >= FMI2_ERROR]
    assert any("fmi2DoStep" in m and "Illegal call sequence" in m for m in errors), slave.messages
    slave.free()


def first_input(md):
    return next(v for v in md.modelVariables if v.causality == "input" and v.type == "Real")


def test_nan_input_is_rejected_naming_the_variable(fmu):
    md, unzip_dir = fmu
    slave = Slave(md, unzip_dir)
    slave.initialize()
    name = first_input(md).name
    with pytest.raises(FMICallException) as raised:
        slave.fmu.setReal([slave.vr(name)], [math.nan])
    assert raised.value.status == FMI2_ERROR
    errors = [text for status, _, text in slave.messages if status >= FMI2_ERROR]
    assert any(name in text for text in errors), slave.messages
    slave.free()


def test_unknown_value_reference_is_an_error(fmu):
    md, unzip_dir = fmu
    slave = Slave(md, unzip_dir)
    slave.initialize()
    unknown = max(v.valueReference for v in md.modelVariables) + 1000
    with pytest.raises(FMICallException) as raised:
        slave.fmu.setReal([unknown], [0.0])
    assert raised.value.status == FMI2_ERROR
    with pytest.raises(FMICallException):
        slave.fmu.getReal([unknown])
    assert str(unknown) in slave.log_text()
    slave.free()


@pytest.mark.parametrize("which,name,value", [
    ("plant", "u1", 1.2), ("plant", "u1", -1.1), ("plant", "u2", -1.5),
    ("controller", "psi_ref", math.radians(50.0)), ("controller", "u1_max", 1.5),
])
def test_a_value_outside_the_declared_range_is_an_error_naming_it(request, which, name, value):
    """The FMUs answer fmi2Error for a value outside min/max, with the range in the message
    (not clamped: a silent clamp would hide the importer's mistake); the instance stays
    usable only as the standard allows (fmi2Error), and the value is not taken."""
    md = request.getfixturevalue(f"{which}_md")
    slave = Slave(md, request.getfixturevalue(f"{which}_dir"))
    slave.initialize()
    var = slave.variables[name]
    with pytest.raises(FMICallException) as raised:
        slave.set(**{name: value})
    assert raised.value.status == FMI2_ERROR
    text = slave.log_text()
    assert f"'{name}'" in text and "outside its range" in text, text
    shown = lambda x: repr(float(x)).removesuffix(".0")  # as Rust prints an f64
    assert f"[{shown(var.min)}, {shown(var.max)}]" in text, text
    slave.free()
