"""The CE 150 model written out independently of the FMUs' code, for test expectations.

Values are Table II of the paper (docs/design.md section 3); formulas are the static parts of the
equations there, solved by hand. Elevation psi is measured from the horizontal (rest -45 deg),
so gravity is tau_g cos(psi); omega is in machine units and equals u at steady state.
"""

import math

TABLE_II = {
    "a_psi": 0.005435, "B_psi": 0.016, "C_psi": 0.002, "tau_g": 0.071,
    "a1": 0.047, "b1": 0.089,
    "a_phi": 0.002, "B_phi": 0.006, "C_phi": 0.001,
    "a2": 0.268, "b2": 0.0408,
    "K_G": 0.0368, "K_c": 0.0032, "K": 0.0352, "T_z": 2.7, "T_p": 0.75, "T1": 0.1, "T2": 0.25,
}

PSI_MIN = math.radians(-45.0)
PSI_MAX = math.radians(45.0)
PHI_MIN = math.radians(-130.0)
PHI_MAX = math.radians(130.0)
K_PSI = math.radians(0.167)  # encoder resolution, rad per count
K_PHI = math.radians(0.176)

P = TABLE_II


def tau1(omega1: float) -> float:
    """Main propeller torque a1 w^2 + b1 w [N.m] (w >= 0)."""
    return P["a1"] * omega1**2 + P["b1"] * omega1


def tau2(omega2: float) -> float:
    """Side propeller torque a2 w|w| + b2 w [N.m] (odd extension for w < 0)."""
    return P["a2"] * omega2 * abs(omega2) + P["b2"] * omega2


def u1_for_torque(tau: float) -> float:
    """Steady main-motor input that produces torque tau >= 0: the positive root of
    a1 u^2 + b1 u - tau = 0."""
    a, b = P["a1"], P["b1"]
    return (-b + math.sqrt(b * b + 4.0 * a * tau)) / (2.0 * a)


def u2_for_torque(tau: float) -> float:
    """Steady side-motor input that produces torque tau (either sign)."""
    a, b = P["a2"], P["b2"]
    magnitude = (-b + math.sqrt(b * b + 4.0 * a * abs(tau))) / (2.0 * a)
    return math.copysign(magnitude, tau)


def gravity(psi: float) -> float:
    """Gravity torque on the elevation axis [N.m]."""
    return P["tau_g"] * math.cos(psi)


def hover_u1(psi: float) -> float:
    """u1 whose steady thrust balances gravity at psi (friction-free equilibrium)."""
    return u1_for_torque(gravity(psi))


def lift_off_u1(with_stiction: bool) -> float:
    """Smallest constant u1 that lifts the body off the lower stop: thrust must exceed gravity
    at -45 deg, plus the static friction C_psi if stiction is modelled."""
    extra = P["C_psi"] if with_stiction else 0.0
    return u1_for_torque(gravity(PSI_MIN) + extra)


def stick_band(u1: float) -> tuple[float, float]:
    """Elevations at or below level flight where the body can rest at constant u1 with Coulomb
    friction C_psi: |tau1 - tau_g cos psi| <= C_psi, i.e. cos psi in
    [(tau1 - C)/tau_g, (tau1 + C)/tau_g]. Returns (lowest, highest) psi in rad, clipped to
    [PSI_MIN, 0]; a body rising from the lower stop comes to rest in this interval."""
    t = tau1(u1)
    c_low = (t - P["C_psi"]) / P["tau_g"]
    c_high = (t + P["C_psi"]) / P["tau_g"]
    lowest = -math.acos(min(1.0, max(-1.0, c_low)))  # cos grows with psi below level flight
    highest = -math.acos(min(1.0, max(-1.0, c_high)))
    return max(PSI_MIN, lowest), min(0.0, highest)
