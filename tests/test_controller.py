"""The controller FMU alone, driven by prescribed signals in FMPy (no plant: the measured
angles are inputs the test chooses)."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import ce150_reference as ref
from fmu_session import FMICallException, Slave

DOB, PD, PID = 1, 2, 3
TS = 0.001


def table(**columns):
    """Structured input array from equal-length columns (time first)."""
    names = ["time"] + [n for n in columns if n != "time"]
    return np.array(list(zip(*(columns[n] for n in names))), dtype=[(n, np.float64) for n in names])


def run_held(md, unzip_dir, mode, psi, steps):
    """Steps the controller with psi = psi_ref and phi = phi_ref = 0 held; returns the outputs
    after each sample."""
    slave = Slave(md, unzip_dir)
    slave.initialize({"mode": mode, "psi_ref": psi, "psi": psi, "phi_ref": 0.0, "phi": 0.0})
    names = ["u1", "u2", "tau_psi", "tau_phi", "e_psi", "e_phi", "tau_dis_hat_psi"]
    rows = []
    for k in range(steps):
        slave.step(k * TS, TS)
        rows.append(slave.get(*names))
    slave.free()
    return dict(zip(names, np.array(rows).T))


@pytest.mark.parametrize("mode", [PD, PID])
def test_baselines_with_zero_error_settle_to_the_reference_feed_forward(controller_md, controller_dir, mode):
    """PD: tau = a_N (y_ref'' - (k + k1) e' - k k1 e) (eq. 24 without the observer); with the
    measurement on a constant reference every term is 0, so the command is the feed-forward
    a_N y_ref'' = 0 and the motors get u = 0 (PID: all of P, I, D act on e = 0). Both rate
    estimates come from the observers (vobs = 1). The elevation's start-up transient (it learns
    the unopposed gravity) decays with its double pole; the azimuth's observer is told the
    modelled reaction torque of that brief u1, K (Tz s + 1)/(Tp s + 1) u1, whose tail decays as
    exp(-t/Tp): after 12 s the commands are zero to 1e-8, and u2's tail follows that pole."""
    out = run_held(controller_md, controller_dir, mode, math.radians(-12.0), steps=12000)
    assert np.all(out["e_psi"] == 0.0) and np.all(out["e_phi"] == 0.0)
    for name in ("u1", "u2", "tau_psi", "tau_phi"):
        assert abs(out[name][-1]) < 1e-8, (name, out[name][-1])
        assert abs(out[name][-1]) <= abs(out[name][6000]) + 1e-15, (name, "must decay")
    if mode == PD:
        # A start-up transient happened (a controller that outputs 0 would pass the above).
        assert np.abs(out["u1"][:2000]).max() > 1e-3
        tp = next(float(v.start) for v in controller_md.modelVariables if v.name == "Tp_ff")
        ratio = out["u2"][8999] / out["u2"][7999]
        assert ratio == pytest.approx(math.exp(-1.0 / tp), rel=0.02)
    else:
        # PID acts on e alone: with e = 0 throughout, not even a transient.
        assert np.all(out["u1"] == 0.0) and np.all(out["u2"] == 0.0)


def held_error(md, unzip_dir, mode, seconds):
    """u1 each second with the elevation held 5 deg below a constant reference."""
    slave = Slave(md, unzip_dir)
    slave.initialize({"mode": mode, "psi_ref": 0.0, "psi": math.radians(-5.0),
                      "phi_ref": 0.0, "phi": 0.0})
    u1 = []
    for k in range(int(seconds / TS)):
        slave.step(k * TS, TS)
        if (k + 1) % 1000 == 0:
            u1.append(slave.get("u1")[0])
    slave.free()
    return np.array(u1)


def test_pid_integrates_a_held_error_and_pd_does_not(controller_md, controller_dir):
    pid = held_error(controller_md, controller_dir, PID, 4.0)
    pd = held_error(controller_md, controller_dir, PD, 4.0)
    # Below the reference both push up; the integral keeps raising PID's command each second,
    # while PD's settles to its proportional share.
    assert np.all(pid > 0.0) and np.all(pd > 0.0)
    assert np.all(np.diff(pid) > 0.01), pid
    assert abs(pd[-1] - pd[-2]) < 1e-3 * pd[-1], pd


def test_dob_starts_from_the_gravity_feed_forward(controller_md, controller_dir):
    """In dob mode the disturbance estimate starts at the modelled gravity tau_g cos psi (the
    observer's residual is still 0), so the demanded command is the hover thrust at psi; the
    command low-pass 1/(Tu s + 1) (exact at Ts, starting from stopped motors) passes the share
    1 - exp(-Ts/Tu) of it in the first sample."""
    psi = math.radians(-12.0)
    out = run_held(controller_md, controller_dir, DOB, psi, steps=1)
    assert out["tau_dis_hat_psi"][0] == pytest.approx(ref.gravity(psi), rel=1e-9)
    start = {v.name: float(v.start) for v in controller_md.modelVariables if v.name in ("Tu_psi", "Ts")}
    share = 1.0 - math.exp(-start["Ts"] / start["Tu_psi"])
    assert out["u1"][0] == pytest.approx(share * ref.hover_u1(psi), rel=1e-9)


def ramp_signals(offset_deg):
    t = np.linspace(0.0, 10.0, 101)
    psi_ref = np.radians(-20.0 + 3.0 * t)        # -20 deg .. +10 deg
    phi_ref = np.radians(-60.0 + 15.0 * t)       # -60 deg .. +90 deg
    return table(
        time=t, psi_ref=psi_ref, psi=psi_ref + math.radians(offset_deg),
        phi_ref=phi_ref, phi=phi_ref + math.radians(5.0),
    )


@pytest.mark.parametrize("mode", [DOB, PD, PID])
def test_ramps_give_finite_outputs_within_actuator_limits(controller_fmu, mode):
    outputs = ["u1", "u2", "tau_psi", "tau_phi", "tau_dis_hat_psi", "tau_dis_hat_phi", "e_psi", "e_phi"]
    result = simulate_fmu(
        str(controller_fmu), stop_time=10.0, output_interval=TS, input=ramp_signals(-3.0),
        start_values={"mode": mode}, output=outputs,
    )
    for name in outputs:
        assert np.all(np.isfinite(result[name])), name
    assert result["u1"].min() >= 0.0 and result["u1"].max() <= 1.0
    assert result["u2"].min() >= -1.0 and result["u2"].max() <= 1.0
    # and they command something (the azimuth is held 5 deg off its ramp)
    assert np.ptp(result["u2"]) > 0.01, np.ptp(result["u2"])


@pytest.mark.parametrize("offset_deg", [-8.0, 8.0])
def test_pd_pushes_against_the_error(controller_fmu, offset_deg):
    """On a steady ramp e' = 0 and y_ref'' = 0, so the PD torque is -a_N k k1 e: thrust when the
    body is below the shaped reference, none (u1 at its lower limit 0) when above."""
    result = simulate_fmu(
        str(controller_fmu), stop_time=10.0, output_interval=TS, input=ramp_signals(offset_deg),
        start_values={"mode": PD}, output=["u1", "e_psi"],
    )
    late = result["time"] >= 8.0
    e, u1 = result["e_psi"][late], result["u1"][late]
    assert np.all(np.sign(e) == math.copysign(1.0, offset_deg)), "e kept the sign of the offset"
    if offset_deg < 0:
        assert np.all(u1 > 0.0)
    else:
        assert np.all(u1 == 0.0)


def tuned_run(md, unzip_dir, mode, at, **change):
    """u1 and u2 after each sample with the body held below its references (psi 5 deg below,
    phi 2 deg off), the parameters `change` set between steps at `at` s."""
    slave = Slave(md, unzip_dir)
    slave.initialize({"mode": mode, "psi_ref": 0.0, "psi": math.radians(-5.0),
                      "phi_ref": math.radians(2.0), "phi": 0.0})
    rows = []
    for k in range(int(2 * at / TS)):
        if k == int(at / TS) and change:
            slave.set(**change)
        slave.step(k * TS, TS)
        rows.append(slave.get("u1", "u2"))
    log = slave.log_text()
    slave.free()
    return np.array(rows), log


def tunable(md):
    return {v.name for v in md.modelVariables if v.variability == "tunable"}


def test_gains_and_limits_retune_mid_run_and_the_rest_stays_fixed(controller_md, controller_dir):
    """Online tuning: a tunable parameter set between steps acts from the next sample with the
    law's state kept; a fixed one is refused by name after initialization."""
    names = tunable(controller_md)
    for axis in ("psi", "phi"):
        for gain in ("k", "k1", "l1", "l2", "Kp", "Ki", "Kd", "Trest", "dumax", "wref"):
            assert f"{gain}_{axis}" in names
    assert {"u1_min", "u1_max", "u2_min", "u2_max"} <= names
    assert not {"Ts", "mode", "a1", "b1", "aN_psi", "Tm_phi"} & names
    at = 1.0
    n = int(at / TS)
    for mode, gain in ((DOB, "k_phi"), (PD, "k_phi"), (PID, "Kp_phi")):
        plain, _ = tuned_run(controller_md, controller_dir, mode, at)
        start = next(float(v.start) for v in controller_md.modelVariables if v.name == gain)
        tuned, log = tuned_run(controller_md, controller_dir, mode, at, **{gain: 3.0 * start})
        assert "Error" not in log, log
        # Identical before, the azimuth command different from the first sample after.
        assert np.array_equal(plain[:n], tuned[:n])
        assert abs(tuned[n, 1] - plain[n, 1]) > 1e-4, (mode, tuned[n, 1], plain[n, 1])
    # The same value again changes nothing (the state is carried over exactly).
    plain, _ = tuned_run(controller_md, controller_dir, PD, at)
    same, _ = tuned_run(controller_md, controller_dir, PD, at, u1_max=1.0)
    assert np.array_equal(plain, same)
    # A lower limit binds at the next sample (PD: no command low-pass).
    assert plain[n, 0] > 0.03
    limited, _ = tuned_run(controller_md, controller_dir, PD, at, u1_max=0.02)
    assert limited[n:, 0].max() <= 0.02 and np.array_equal(plain[:n], limited[:n])
    # Fixed parameters and invalid values are refused with fmi2Error naming the variable.
    # Out of the declared ranges: a gain that destabilises the error dynamics, observer
    # coefficients that overflow the discretisation (NaN) or give a finite, absurd estimate.
    for bad, why in (({"Ts": 0.002}, "Ts"), ({"aN_psi": 0.1}, "aN_psi"),
                     ({"k_psi": -1.0}, "k_psi"), ({"u1_max": -0.5}, "u1_max"),
                     ({"k_psi": -5.0}, "outside its range [0.1, 100]"),
                     ({"l1_psi": 1e300}, "l1_psi"), ({"l1_psi": 1e308}, "outside its range")):
        slave = Slave(controller_md, controller_dir)
        slave.initialize({"mode": PD})
        slave.step(0.0, TS)
        with pytest.raises(FMICallException):
            slave.set(**bad)
        assert why in slave.log_text(), (bad, slave.log_text())
        slave.free()
