"""The direct dependencies each FMU declares in <ModelStructure><Outputs> are true, read by
FMPy: an output declared independent of the inputs does not move when the inputs change
between steps, and one declared to depend on an input moves with it. (A master orders units and
finds algebraic loops from these declarations; a false one hides a loop or invents one.)"""

import pytest

from fmu_session import Slave

# Mid-flight inputs, and a second set that differs in every input.
INPUTS = {
    "plant": ({"u1": 0.62, "u2": 0.2, "d_psi": 0.0, "d_phi": 0.0},
              {"u1": 0.1, "u2": -0.5, "d_psi": 0.02, "d_phi": -0.01}),
    "controller": ({"psi_ref": 0.2, "phi_ref": -0.4, "psi": -0.5, "phi": 0.1},
                   {"psi_ref": -0.3, "phi_ref": 0.6, "psi": 0.1, "phi": -0.2}),
}


@pytest.mark.parametrize("kind", ["plant", "controller"])
def test_declared_output_dependencies_hold_between_steps(request, kind):
    md = request.getfixturevalue(f"{kind}_md")
    s = Slave(md, request.getfixturevalue(f"{kind}_dir"))
    first, second = INPUTS[kind]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert sorted(inputs) == sorted(first), "every input is exercised"
    outputs = {u.variable.name: u.dependencies for u in md.outputs}
    assert outputs and all(d is not None for d in outputs.values()), \
        "every output declares its dependencies"
    try:
        s.initialize()
        t = 0.0
        for _ in range(200):  # 0.2 s: motors spinning, body moving, observers running
            s.set(**first)
            s.step(t, 1e-3)
            t += 1e-3
        before = dict(zip(outputs, s.get(*outputs)))
        s.set(**second)
        after = dict(zip(outputs, s.get(*outputs)))
    finally:
        s.free()
    for name, deps in outputs.items():
        if deps:
            assert after[name] != before[name], \
                f"{kind}.{name} is declared to depend on {[d.name for d in deps]} but did not move"
        else:
            assert after[name] == before[name], \
                f"{kind}.{name} is declared independent of the inputs but moved"
    # The one direct feedthrough of the two models: the rotor's reaction torque on u1.
    feedthrough = {n: [d.name for d in deps] for n, deps in outputs.items() if deps}
    assert feedthrough == ({"tau_r": ["u1"]} if kind == "plant" else {})
