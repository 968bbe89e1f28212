"""Restores a serialized FMU state in a fresh process and continues the simulation.

usage: restore_state.py FMU_DIR STATE_FILE PLAN_JSON
PLAN_JSON holds {"t1", "h", "inputs": [{name: value}, ...], "outputs": [names]}: one input set
per step from t1. Prints the outputs after each step as JSON lists of float.hex() strings, so
the parent compares bit patterns, not rounded decimals.
"""

import json
import sys
from pathlib import Path

from fmpy import read_model_description

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fmu_session import Slave  # noqa: E402


def main(fmu_dir: str, state_file: str, plan_file: str) -> None:
    plan = json.loads(Path(plan_file).read_text())
    md = read_model_description(fmu_dir)
    slave = Slave(md, fmu_dir, instance_name="restored")
    slave.initialize()
    state = slave.fmu.deSerializeFMUstate(Path(state_file).read_bytes())
    slave.fmu.setFMUstate(state)
    slave.fmu.freeFMUstate(state)
    t, h = plan["t1"], plan["h"]
    rows = []
    for inputs in plan["inputs"]:
        slave.set(**inputs)
        slave.step(t, h)
        t = plan["t1"] + (len(rows) + 1) * h
        rows.append([v.hex() for v in slave.get(*plan["outputs"])])
    slave.free()
    json.dump(rows, sys.stdout)


if __name__ == "__main__":
    main(*sys.argv[1:])
