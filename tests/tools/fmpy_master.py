"""The CE 150 closed loop stepped by a plain FMPy script: two FMU2Slave instances, fixed step,
Gauss-Seidel with the controller first (as hil-runner's built-in loop), piecewise-constant
sources from a scenario file. `hil-runner bench` times it against its own loop; like that
loop it makes one setReal, one doStep and one getReal call per unit and step.

    python fmpy_master.py --plant P.fmu --controller C.fmu --scenario S.json [--out R.csv]

Scenario file (what `hil_runner::bench::scenario_json` writes):
    {"start_time": 0, "stop_time": 60, "step": 0.001,
     "sources": [{"name": "psi_ref", "targets": ["controller.psi_ref"],
                  "times": [0, 15], "values": [-0.35, 0.17]}, ...]}

Prints {"wall_time_s", "steps", "rows"} as JSON on stdout. The wall time covers setup,
initialization, the steps, recording and termination (not unpacking or instantiating), as
hil-runner's does. `--out` writes time, plant.psi, plant.phi, controller.u1, controller.u2
every step in FMPy's CSV conventions (first column `time`, quoted names).
"""

import argparse
import bisect
import json
import shutil
import sys
import tempfile
import time as clock

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

COLUMNS = ["plant.psi", "plant.phi", "controller.u1", "controller.u2"]
# The loop's connections: (from, to).
CONNECTIONS = [
    ("controller.u1", "plant.u1"),
    ("controller.u2", "plant.u2"),
    ("plant.psi", "controller.psi"),
    ("plant.phi", "controller.phi"),
]
ORDER = ["controller", "plant"]


class Source:
    """Piecewise constant: the value of the last breakpoint at or before t."""

    def __init__(self, spec):
        self.times = [float(t) for t in spec["times"]]
        self.values = [float(v) for v in spec["values"]]
        self.targets = list(spec["targets"])

    def value(self, t):
        return self.values[max(bisect.bisect_right(self.times, t) - 1, 0)]


def steps_between(t0, stop, h):
    x = (stop - t0) / h
    n = round(x)
    return int(n) if abs(x - n) <= 1e-9 * max(x, 1.0) else int(x)


class Unit:
    """One FMU instance with its value references by variable name."""

    def __init__(self, name, path, workdir):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        unzipdir = extract(path, unzipdir=tempfile.mkdtemp(dir=workdir))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()


def run(plant_path, controller_path, scenario, out=None):
    t0 = float(scenario.get("start_time", 0.0))
    stop = float(scenario["stop_time"])
    h = float(scenario["step"])
    n = steps_between(t0, stop, h)
    sources = [Source(s) for s in scenario["sources"]]
    workdir = tempfile.mkdtemp(prefix="fmpy-master-")
    try:
        units = {"plant": Unit("plant", plant_path, workdir),
                 "controller": Unit("controller", controller_path, workdir)}

        # Per unit, one setReal per step: inputs fed by sources and by links. Inputs whose
        # link has no value yet (during initialization) are left alone.
        feeds = {u: [] for u in ORDER}  # (vr, source or None, link output name or None)
        for s in sources:
            for target in s.targets:
                inst, var = target.split(".", 1)
                feeds[inst].append((units[inst].vr[var], s, None))
        links = {}  # "inst.var" output -> latest value
        for frm, to in CONNECTIONS:
            inst, var = to.split(".", 1)
            feeds[inst].append((units[inst].vr[var], None, frm))
            links[frm] = None
        # Per unit, one getReal after its step: every link output and recorded column on it.
        reads = {u: [] for u in ORDER}
        for name in list(links) + COLUMNS:
            inst, var = name.split(".", 1)
            if name not in reads[inst]:
                reads[inst].append(name)
        read_vrs = {u: [units[u].vr[n.split(".", 1)[1]] for n in reads[u]] for u in ORDER}
        latest = {}  # "inst.var" -> value read after the unit's latest step

        def feed(u, t):
            vrs, values = [], []
            for vr, src, frm in feeds[u]:
                v = src.value(t) if src is not None else links[frm]
                if v is not None:
                    vrs.append(vr)
                    values.append(v)
            if vrs:
                units[u].fmu.setReal(vrs, values)

        def read(u, names, vrs):
            for name, v in zip(names, units[u].fmu.getReal(vrs)):
                latest[name] = v
                if name in links:
                    links[name] = v

        link_names = {u: [n for n in links if n.startswith(u + ".")] for u in ORDER}
        link_vrs = {u: [units[u].vr[n.split(".", 1)[1]] for n in link_names[u]] for u in ORDER}

        def row(t):
            return [t] + [latest[c] for c in COLUMNS]

        started = clock.perf_counter()
        for u in ORDER:
            units[u].fmu.setupExperiment(startTime=t0, stopTime=stop)
        for u in ORDER:
            units[u].fmu.enterInitializationMode()
        for _ in range(4):  # propagate outputs to inputs until nothing changes
            before = dict(links)
            for u in ORDER:
                feed(u, t0)
                read(u, link_names[u], link_vrs[u])
            if links == before:
                break
        for u in ORDER:
            units[u].fmu.exitInitializationMode()
        for u in ORDER:
            read(u, reads[u], read_vrs[u])
        rows = [row(t0)]
        for i in range(n):
            t = t0 + i * h
            for u in ORDER:  # Gauss-Seidel: each unit sees its predecessors' new outputs
                feed(u, t)
                units[u].fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                read(u, reads[u], read_vrs[u])
            rows.append(row(t0 + (i + 1) * h))
        for u in ORDER:
            units[u].fmu.terminate()
        wall = clock.perf_counter() - started
        for u in ORDER:
            units[u].fmu.freeInstance()
    finally:
        shutil.rmtree(workdir, ignore_errors=True)

    if out is not None:
        with open(out, "w") as f:
            f.write(",".join('"%s"' % c for c in ["time"] + COLUMNS) + "\n")
            for r in rows:
                f.write(",".join(repr(float(v)) for v in r) + "\n")
    return {"wall_time_s": wall, "steps": n, "rows": len(rows)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--plant", required=True)
    p.add_argument("--controller", required=True)
    p.add_argument("--scenario", required=True, help="scenario JSON file")
    p.add_argument("--out", help="results CSV")
    a = p.parse_args(argv)
    with open(a.scenario) as f:
        scenario = json.load(f)
    json.dump(run(a.plant, a.controller, scenario, a.out), sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
