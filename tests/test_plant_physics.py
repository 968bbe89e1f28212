"""The plant FMU against statics solved by hand from docs/design.md section 3 (ce150_reference):
where the body lifts off the lower stop, where it comes to rest, that it does not move without
thrust, and which way the main rotor's reaction turns it."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import ce150_reference as ref

OUTPUTS = ["psi", "psi_dot", "phi", "phi_dot", "omega1"]
FRICTIONLESS = {"C_psi": 0.0, "C_phi": 0.0}


def simulate(fmu, u1, stop_time=15.0, **start_values):
    return simulate_fmu(
        str(fmu), fmi_type="CoSimulation", stop_time=stop_time, output_interval=0.01,
        start_values={"u1": u1, **start_values}, output=OUTPUTS,
    )


def start_value(md, name):
    return float(next(v.start for v in md.modelVariables if v.name == name))


def deg(x):
    return f"{math.degrees(x):.3f} deg"


def test_reference_statics_match_the_published_sanity_points():
    # docs/design.md: u1 ~ 0.455 holds -45 deg, u1 ~ 0.605 holds level flight.
    assert ref.lift_off_u1(with_stiction=False) == pytest.approx(0.455, abs=5e-4)
    assert ref.hover_u1(0.0) == pytest.approx(0.605, abs=5e-4)


def test_without_thrust_nothing_moves(plant_fmu, plant_md):
    result = simulate(plant_fmu, 0.0, stop_time=10.0)
    assert np.all(result["psi"] == start_value(plant_md, "psi0"))
    assert np.all(result["phi"] == start_value(plant_md, "phi0"))
    assert np.all(result["psi_dot"] == 0.0) and np.all(result["phi_dot"] == 0.0)


@pytest.mark.parametrize(
    "u1, extra",
    [(0.4625, {}), (0.45, FRICTIONLESS)],
    ids=["stiction-0.4625", "frictionless-0.45"],
)
def test_below_the_lift_off_threshold_the_body_stays_exactly_on_the_stop(plant_fmu, plant_md, u1, extra):
    # With friction the thrust beats gravity (u1 above the frictionless threshold 0.455) and
    # only the stiction C_psi holds the body; without it, u1 is below that threshold.
    threshold = ref.lift_off_u1(with_stiction=not extra)
    assert u1 < threshold
    if not extra:
        assert u1 > ref.lift_off_u1(with_stiction=False)
    result = simulate(plant_fmu, u1, stop_time=10.0, **extra)
    assert np.all(result["psi"] == start_value(plant_md, "psi_min"))
    assert np.all(result["psi_dot"] == 0.0)


def test_main_rotor_reaction_turns_the_body_to_the_negative_azimuth_stop(plant_fmu, plant_md):
    # Steady reaction K u1 = 0.0155 N.m exceeds C_phi = 0.001 N.m; with u2 = 0 nothing opposes
    # it, and it enters the azimuth equation with a minus sign.
    u1 = 0.44
    assert ref.P["K"] * u1 > ref.P["C_phi"]
    result = simulate(plant_fmu, u1, stop_time=10.0)
    assert result["phi"][-1] == start_value(plant_md, "phi_min")
    assert np.all(np.diff(result["phi"]) <= 0.0)


@pytest.mark.parametrize(
    "u1, extra",
    [(0.48, {}), (0.52, {}), (0.46, FRICTIONLESS)],
    ids=["stiction-0.48", "stiction-0.52", "frictionless-0.46"],
)
def test_above_the_threshold_the_body_lifts_and_rests_where_thrust_balances_gravity(plant_fmu, u1, extra):
    with_stiction = not extra
    assert u1 > ref.lift_off_u1(with_stiction)
    result = simulate(plant_fmu, u1, stop_time=20.0, **extra)
    final = result["psi"][-1]
    if with_stiction:
        lowest, highest = ref.stick_band(u1)
        tol = math.radians(0.05)
        assert lowest - tol <= final <= highest + tol, f"{deg(final)} outside [{deg(lowest)}, {deg(highest)}]"
    else:
        equilibrium = -math.acos(ref.tau1(u1) / ref.P["tau_g"])
        assert final == pytest.approx(equilibrium, abs=math.radians(0.05)), deg(final)
    assert final > ref.PSI_MIN + math.radians(0.5)  # off the stop (0.78 deg at 0.46 frictionless)
    assert abs(result["psi_dot"][-1]) < 1e-3
    assert result["omega1"][-1] == pytest.approx(u1, rel=1e-6)  # unit DC gain of the motor


@pytest.mark.parametrize("target_deg", [-20.0, -2.0])
def test_frictionless_equilibrium_is_where_thrust_balances_gravity(plant_fmu, target_deg):
    """a1 w^2 + b1 w = tau_g cos psi solved for u1 at the target; without friction the body
    settles exactly there (below level flight the equilibrium is stable)."""
    target = math.radians(target_deg)
    final = simulate(plant_fmu, ref.hover_u1(target), stop_time=30.0, **FRICTIONLESS)["psi"][-1]
    assert final == pytest.approx(target, abs=math.radians(0.05)), deg(final)


def test_hover_input_rests_near_level_flight_within_the_stiction_band(plant_fmu):
    """u1 = 0.605 balances gravity at psi = 0; with Coulomb friction the rising body stops where
    the residual torque first falls below C_psi, which is within acos((tau1 - C)/tau_g) of
    level flight (13.5 deg), not necessarily at 0."""
    u1 = 0.605
    assert u1 == pytest.approx(ref.hover_u1(0.0), abs=5e-4)
    result = simulate(plant_fmu, u1, stop_time=20.0)
    lowest, highest = ref.stick_band(u1)
    assert highest == 0.0
    final = result["psi"][-1]
    assert lowest - math.radians(0.05) <= final <= -lowest, deg(final)
    assert np.all(result["psi_dot"][result["time"] >= 15.0] == 0.0)


def test_quantized_angles_are_whole_encoder_counts_from_the_lower_stop(plant_fmu, plant_md):
    assert start_value(plant_md, "K_psi") == pytest.approx(ref.K_PSI, rel=1e-12)
    assert start_value(plant_md, "K_phi") == pytest.approx(ref.K_PHI, rel=1e-12)
    result = simulate(plant_fmu, 0.52, stop_time=5.0, quantize=True)
    counts_psi = (result["psi"] - ref.PSI_MIN) / ref.K_PSI
    counts_phi = result["phi"] / ref.K_PHI
    assert np.allclose(counts_psi, np.round(counts_psi), atol=1e-6)
    assert np.allclose(counts_phi, np.round(counts_phi), atol=1e-6)
    assert np.ptp(np.round(counts_psi)) > 20  # the body did move
