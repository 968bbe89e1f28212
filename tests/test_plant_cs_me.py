"""Co-Simulation (the FMU's own fixed-step solver) and Model Exchange (FMPy's CVode with the
FMU's event indicators) are two independent integrations of one model: on the same input
table they must give the same angles."""

import math

import numpy as np
from fmpy import simulate_fmu

STEP_TIMES = [0.0, 7.5, 15.0, 22.5]
U1 = [0.0, 0.5, 0.62, 0.55]
U2 = [0.0, 0.2, -0.1, 0.15]
STOP_TIME = 30.0


def step_table():
    """Piecewise-constant inputs: each change is a repeated time point, which FMPy treats as a
    discontinuity (a time event in ME, the value after the event from that instant in CS)."""
    rows = []
    for i, t in enumerate(STEP_TIMES):
        if i > 0:
            rows.append((t, U1[i - 1], U2[i - 1], 0.0, 0.0))
        rows.append((t, U1[i], U2[i], 0.0, 0.0))
    rows.append((STOP_TIME, U1[-1], U2[-1], 0.0, 0.0))
    names = ["time", "u1", "u2", "d_psi", "d_phi"]
    return np.array(rows, dtype=[(n, np.float64) for n in names])


def test_cs_and_me_agree_within_a_hundredth_of_a_degree(plant_fmu):
    common = dict(stop_time=STOP_TIME, output_interval=0.01, input=step_table(), output=["psi", "phi"])
    cs = simulate_fmu(str(plant_fmu), fmi_type="CoSimulation", **common)
    me = simulate_fmu(
        str(plant_fmu), fmi_type="ModelExchange", solver="CVode",
        relative_tolerance=1e-8, record_events=False, **common,
    )
    np.testing.assert_allclose(cs["time"], me["time"], rtol=0, atol=1e-9)
    tol = math.radians(0.01)
    for name in ("psi", "phi"):
        diff = np.abs(cs[name] - me[name])
        worst = int(np.argmax(diff))
        assert diff[worst] < tol, (
            f"{name}: CS and ME differ by {math.degrees(diff[worst]):.4f} deg at t = {cs['time'][worst]} s"
        )
    # The inputs did act: the body left the stop and turned.
    assert cs["psi"].max() > math.radians(-30.0)
    assert np.ptp(cs["phi"]) > math.radians(5.0)
