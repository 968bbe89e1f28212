"""Plant and controller FMUs in a small FMPy-scripted loop (1 ms, Gauss-Seidel, controller
first): a sanity check that the two FMUs work together; the master has the scenario tests."""

import math

import numpy as np

import ce150_reference as ref
from fmu_session import Slave

H = 0.001
STOP = 4.0


def test_controller_lifts_the_plant_off_the_stop(plant_md, plant_dir, controller_md, controller_dir):
    plant = Slave(plant_md, plant_dir, instance_name="plant")
    ctrl = Slave(controller_md, controller_dir, instance_name="controller")
    plant.initialize(stop_time=STOP)
    psi_ref, phi_ref = math.radians(-10.0), 0.0
    ctrl.initialize(stop_time=STOP)
    n = round(STOP / H)
    log = np.empty((n, 4))
    for k in range(n):
        t = k * H
        psi, phi = plant.get("psi", "phi")
        ctrl.set(psi_ref=psi_ref, phi_ref=phi_ref, psi=psi, phi=phi)
        ctrl.step(t, H)
        u1, u2 = ctrl.get("u1", "u2")
        plant.set(u1=u1, u2=u2)
        plant.step(t, H)
        log[k] = (psi, phi, u1, u2)
    plant.free()
    ctrl.free()

    assert np.all(np.isfinite(log))
    assert log[:, 2].min() >= 0.0 and log[:, 2].max() <= 1.0
    assert log[:, 3].min() >= -1.0 and log[:, 3].max() <= 1.0
    assert abs(log[0, 0] - ref.PSI_MIN) < 1e-12  # started at rest on the lower stop
    # Off the stop and heading for the reference.
    assert log[-1, 0] > ref.PSI_MIN + math.radians(15.0), math.degrees(log[-1, 0])
