"""Running a package that `hil-runner export-ssp` wrote in other engines, each through its own
Python API as its users do: FMPy (`fmpy.ssp.simulation.simulate_ssp`), libcosim (`libcosimpy`)
and Ecos (`ecospy`).

FMPy applies no parameter binding itself (its caller passes a parameter set): `fmpy_parameters`
gathers the components' bindings with FMPy's own readers. libcosim and Ecos read the
components' bindings (Ecos applies the sets of the name given to `init`: every exported set is
named `initialValues`) but take no system-level connectors: their packages are exported with
`--profile no-system-connectors`, whose annotation names each signal's targets, and the
signals are played from `resources/signals.csv` through each engine's setters, the value at
the start of each step, as this program's master applies its signals."""

import io
import os
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

ANNOTATION_NS = "urn:org.ce150-fmi.experiment"
SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
PARAMETER_SET = "initialValues"


def export(hil_runner: Path, args: list, package: Path) -> Path:
    r = subprocess.run([str(hil_runner), "export-ssp", *map(str, args), str(package)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return package


def unpack(package: Path, into: Path) -> Path:
    with zipfile.ZipFile(package) as z:
        z.extractall(into)
    return into


def signals(package: Path) -> dict:
    """{signal: (times, values, [component.variable targets])} of a package: its annotation's
    signals (no system connectors) or its system input connectors, tables from signals.csv."""
    with zipfile.ZipFile(package) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        names = z.namelist()
        table = (np.genfromtxt(io.StringIO(z.read("resources/signals.csv").decode()),
                               delimiter=",", names=True, deletechars="")
                 if "resources/signals.csv" in names else None)
    targets = {}
    for s in root.iter(f"{{{ANNOTATION_NS}}}Signal"):
        targets[s.get("name")] = [t.get("name") for t in s.iter(f"{{{ANNOTATION_NS}}}Target")]
    for c in root.iter(f"{{{SSD_NS}}}Connection"):
        if "startElement" not in c.attrib:
            targets.setdefault(c.get("startConnector"), []).append(
                f"{c.get('endElement')}.{c.get('endConnector')}")
    return {n: (table["time"], table[n], t) for n, t in targets.items()}


def value_at(times, values, t):
    """A table of signals.csv at t: a repeated time is a jump (the later row holds from it),
    between rows linear (a held signal's rows repeat its value)."""
    i = int(np.searchsorted(times, t, side="right")) - 1
    if i < 0:
        return float(values[0])
    if i >= len(times) - 1 or times[i + 1] == times[i]:
        return float(values[i])
    return float(values[i] + (values[i + 1] - values[i]) * (t - times[i]) / (times[i + 1] - times[i]))


def fmpy_value(p):
    """An FMPy parameter's text as the Python value FMPy's setters expect (FMPy would pass
    'false' on as text, which it then sets as true)."""
    if p.type == "Real":
        return float(p.value)
    if p.type in ("Integer", "Enumeration"):
        return int(p.value)
    if p.type == "Boolean":
        return p.value.strip() in ("true", "1")
    return p.value


def fmpy_parameters(package: Path, unpacked: Path, strings=True):
    """One FMPy parameter set of every component binding (names component.variable, as FMPy's
    `simulate_ssp` matches them); without Strings when `strings` is false (FMPy's master has no
    setter for them)."""
    from fmpy.ssp.ssd import ParameterSet, read_ssd, read_ssv

    ssd = read_ssd(str(package), validate=True)
    out = ParameterSet()
    out.parameters = []
    for component in ssd.system.elements:
        for binding in component.parameterBindings:
            assert binding.prefix in (None, ""), binding
            for p in read_ssv(str(unpacked / binding.source), validate=True).parameters:
                if p.type == "String" and not strings:
                    continue
                p.name = f"{component.name}.{p.name}"
                p.value = fmpy_value(p)
                out.parameters.append(p)
    return out


def steps(stop: float, h: float) -> int:
    return int(round(stop / h))


def run_libcosim(package: Path, stop: float, h: float, record: list) -> dict:
    """libcosim's run of `package` (fixed step h, its Jacobi master), the signals played by an
    override manipulator: {name: values at h, 2h, … stop}."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message

    log_output_level(CosimLogLevel.ERROR)
    h_ns = int(round(h * 1e9))
    try:
        ex = CosimExecution.from_ssp_file(str(package), step_size=h_ns)
    except AssertionError:
        raise AssertionError(f"libcosim refused {package}: {get_last_error_message()}")
    T = CosimVariableType
    var = {}
    for inst in {n.split(".", 1)[0] for n in record} | {
            t.split(".", 1)[0] for *_, ts in signals(package).values() for t in ts}:
        i = ex.slave_index_from_instance_name(inst)
        for v in ex.slave_variables(i):
            var[f"{inst}.{v.name.decode()}"] = (i, v.reference, T(v.type))
    manipulator = CosimManipulator.create_override()
    ex.add_manipulator(manipulator)
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    setters = {T.REAL: (manipulator.slave_real_values, float, ex.real_initial_value),
               T.INTEGER: (manipulator.slave_integer_values, lambda x: int(round(x)),
                           ex.integer_initial_value),
               T.BOOLEAN: (manipulator.slave_boolean_values, lambda x: x != 0.0,
                           ex.boolean_initial_value)}
    getters = {T.REAL: observer.last_real_values, T.INTEGER: observer.last_integer_values,
               T.BOOLEAN: observer.last_boolean_values}
    played = [(times, values, var[t]) for times, values, ts in signals(package).values()
              for t in ts]
    for times, values, (i, vr, ty) in played:
        setters[ty][2](i, vr, setters[ty][1](value_at(times, values, 0.0)))
    rows = {n: [] for n in record}
    for k in range(steps(stop, h)):
        t = k * h
        for times, values, (i, vr, ty) in played:
            setters[ty][0](i, [vr], [setters[ty][1](value_at(times, values, t))])
        assert ex.step(1), get_last_error_message()
        for n in record:
            i, vr, ty = var[n]
            rows[n].append(getters[ty](i, [vr])[0])
    return {n: np.array(v, dtype=float) for n, v in rows.items()}


def run_ecos(package: Path, stop: float, h: float, record: list) -> dict:
    """Ecos's run of `package` (fixed step h), its parameter sets `initialValues` applied and the
    signals set before each step: {name: values at h, 2h, … stop}."""
    from ecospy.EcosSimulation import EcosSimulation

    sim = EcosSimulation(step_size=h, ssp_path=str(package))
    kinds = {}
    with zipfile.ZipFile(package) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    for comp in root.iter(f"{{{SSD_NS}}}Component"):
        for c in comp.iter(f"{{{SSD_NS}}}Connector"):
            kind = next(iter(c)).tag.split("}")[1] if len(c) else "Real"
            kinds[f"{comp.get('name')}.{c.get('name')}"] = kind
    ident = lambda n: n.replace(".", "::", 1)  # noqa: E731 (Ecos names instance::variable)
    setters = {"Real": (sim.set_real, float), "Integer": (sim.set_integer, lambda x: int(round(x))),
               "Boolean": (sim.set_bool, lambda x: x != 0.0)}
    getters = {"Real": sim.get_real, "Integer": sim.get_integer, "Boolean": sim.get_bool}
    played = [(times, values, t) for times, values, ts in signals(package).values() for t in ts]

    def play(t):
        for times, values, target in played:
            setter, cast = setters[kinds[target]]
            assert setter(ident(target), cast(value_at(times, values, t))) is not False, target

    play(0.0)
    sim.init(0.0, PARAMETER_SET)
    rows = {n: [] for n in record}
    try:
        for k in range(steps(stop, h)):
            play(k * h)
            sim.step()
            for n in record:
                rows[n].append(getters[kinds.get(n, "Real")](ident(n)))
    finally:
        sim.terminate()
    return {n: np.array(v, dtype=float) for n, v in rows.items()}


def ours(hil_runner: Path, package: Path, out: Path, *extra) -> dict:
    """This program's run of `package` (Jacobi, as the other engines step): {name: column}."""
    from test_master import read_results

    r = subprocess.run([str(hil_runner), "simulate", "--ssp", str(package), "--order", "jacobi",
                        "--no-plot", "--out", str(out), *map(str, extra)],
                       capture_output=True, text=True, timeout=300, env=python_env())
    assert r.returncode == 0, r.stderr
    return read_results(out / "results.csv")


def python_env() -> dict:
    """This interpreter first on PATH: hil-runner gives a PythonFMU its libpython."""
    import sys

    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


ROOT = Path(__file__).resolve().parent.parent
TYPED_MODEL = ROOT / "tests" / "fixtures" / "Typed.py"
TYPED_RECORD = ["ft.s", "ft.count", "ft.flag", "ft.length"]


def build_typed(into: Path) -> Path:
    """tests/fixtures/Typed.py as an FMU, built by PythonFMU."""
    import sys

    r = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(TYPED_MODEL),
                        "-d", str(into)], capture_output=True, text=True, cwd=into)
    assert r.returncode == 0, r.stderr
    return into / "Typed.fmu"


def typed_experiment(dir: Path, fmu: Path):
    """An experiment of one Typed instance `ft`: a parameter of each type, the String input
    set as a start value, the Real, Integer and Boolean inputs driven by an input file whose
    columns name them `ft.x`, `ft.n`, `ft.on` (held, changing between communication points)."""
    config = dir / "typed.toml"
    config.write_text(f"""
scenario = "typed"
stop_time = 1.0
step = 0.01
record = {TYPED_RECORD!r}
[fmus.ft]
path = "{fmu}"
[start]
"ft.gain" = 2.5
"ft.offset" = 3
"ft.invert" = true
"ft.label" = "hello SSP"
""".replace("'", '"'))
    table = dir / "typed.csv"
    # Held values: each change is a time given twice (the input would be linear otherwise).
    changes = [(0.305, "x", -1.25), (0.405, "n", 4), (0.505, "on", 1), (0.705, "n", -2)]
    now = {"x": 0.5, "n": 1, "on": 0}
    rows = ["time,ft.x,ft.n,ft.on", f"0,{now['x']},{now['n']},{now['on']}"]
    for t, name, v in changes:
        rows.append(f"{t},{now['x']},{now['n']},{now['on']}")
        now[name] = v
        rows.append(f"{t},{now['x']},{now['n']},{now['on']}")
    rows.append(f"1,{now['x']},{now['n']},{now['on']}")
    table.write_text("\n".join(rows) + "\n")
    return config, table


def fmpy_late_input(sig: dict, h: float, path: Path) -> Path:
    """The signals as FMPy's `simulate_ssp` hands them to components: 0 for the first step
    (its connectors start at 0), then each value one step late (it copies system inputs to the
    components after each step). As an input file for this program, held between rows."""
    names = list(sig)
    times = sig[names[0]][0]
    zeros = ",".join("0.0" for _ in names)
    rows = ["time," + ",".join(names), f"0,{zeros}", f"{h!r},{zeros}"]
    for k in range(len(times)):
        rows.append(repr(float(times[k]) + h) + ","
                    + ",".join(repr(float(sig[n][1][k])) for n in names))
    path.write_text("\n".join(rows) + "\n")
    return path


def fmpy_inputs(sig: dict) -> dict:
    """FMPy's `input` argument of `simulate_ssp`: each system input's table as a function."""
    return {n: (lambda tv: lambda t: value_at(tv[0], tv[1], t))(v) for n, v in sig.items()}
