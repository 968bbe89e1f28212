"""FMU state: saved at t1, serialized to bytes, restored in a different process, it must
continue exactly as the original instance does (bit-identical outputs)."""

import json
import subprocess
import sys
from pathlib import Path

from fmu_session import Slave

TOOLS = Path(__file__).resolve().parent / "tools"
OUTPUTS = ["psi", "phi", "psi_dot", "phi_dot", "omega1", "omega2", "tau1", "tau2", "tau_r"]
H = 0.01


def inputs_at(k):
    """A varied input after t1, so the continuation depends on the whole state."""
    return {"u1": 0.5 + 0.1 * ((k // 40) % 2), "u2": 0.15 if (k // 25) % 2 else -0.05}


def test_serialized_state_restores_bit_identically_in_another_process(plant_md, plant_dir, tmp_path):
    slave = Slave(plant_md, plant_dir)
    slave.initialize()
    t = 0.0
    n1, n2 = 300, 200  # t1 = 3 s (lifting off), t2 = 5 s
    for k in range(n1):
        slave.set(u1=0.58, u2=0.1)
        slave.step(t, H)
        t = (k + 1) * H
    state = slave.fmu.getFMUstate()
    blob = slave.fmu.serializeFMUstate(state)
    slave.fmu.freeFMUstate(state)
    (tmp_path / "state.bin").write_bytes(blob)
    assert len(blob) > 9 * 8  # at least the nine continuous states

    plan = {"t1": t, "h": H, "inputs": [inputs_at(k) for k in range(n2)], "outputs": OUTPUTS}
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    expected = []
    for k, inputs in enumerate(plan["inputs"]):
        slave.set(**inputs)
        slave.step(t, H)
        t = plan["t1"] + (k + 1) * H
        expected.append([v.hex() for v in slave.get(*OUTPUTS)])
    slave.free()

    child = subprocess.run(
        [sys.executable, str(TOOLS / "restore_state.py"), str(plant_dir),
         str(tmp_path / "state.bin"), str(tmp_path / "plan.json")],
        capture_output=True, text=True, timeout=120,
    )
    assert child.returncode == 0, child.stderr
    restored = json.loads(child.stdout)
    assert len(restored) == n2
    for k, (want, got) in enumerate(zip(expected, restored)):
        assert got == want, f"step {k} after restore: {dict(zip(OUTPUTS, zip(want, got)))}"
    # The continuation was not trivial: the body moved after t1.
    assert expected[0][0] != expected[-1][0]
