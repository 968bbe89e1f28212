//! The CE 150 equations (docs/design.md §3) on a plain state array.
//!
//! Interpretation choices (the paper's formulas are ambiguous here):
//! - Elevation ψ is measured from the horizontal (rest −45°, nose up positive). The paper's
//!   eqs. (1)–(5) hold for α, the angle from the downward vertical, ψ = α − 90°; rewritten with
//!   sin α = cos ψ and cos α = −sin ψ they give gravity τ_g cos ψ, centrifugal
//!   −K_c φ̇² sin ψ cos ψ and gyroscopic −K_G ω1 φ̇ sin ψ. This is the only reading under which
//!   u1 ≈ 0.455 holds the body at −45° and u1 ≈ 0.605 at 0°.
//! - K_c is the centrifugal coefficient (m l² lumped, kg·m²); the table's unit is not usable.
//! - a_φ is constant (Table II): eq. (8) a_φ = a_ψ sin ψ is singular at level flight.
//! - Motor speeds are in MU (unit DC gain, motors 1/(T s + 1)²), so a, b, K_G carry MU units.
//! - The side propeller is extended oddly, τ2 = a2 ω2|ω2| + b2 ω2, so reversing u2 reverses τ2
//!   (the paper's a2 ω2² + b2 ω2 changes sign twice for ω2 < 0).
//! - The reaction torque K (T_z s + 1)/(T_p s + 1) u1 is realised as T_p ẋ_r = u1 − x_r,
//!   τ_r = K[(T_z/T_p) u1 + (1 − T_z/T_p) x_r]: a direct feedthrough of u1 plus one state. It is
//!   subtracted on the azimuth axis; positive τ2 opposes it.
//! - Coulomb friction with stiction and inelastic end stops are discrete modes ([`AxisMode`]).
//!   "Drive" below means every torque on the axis except Coulomb friction (viscous included,
//!   zero at rest). An axis at rest stays at rest while |drive| < C (on a stop: while the drive
//!   pulls away from it by less than C) and starts sliding once it reaches C; a sliding axis
//!   sticks or reverses when its velocity reaches zero; hitting a stop sets the velocity to zero
//!   (perfectly inelastic impact, energy only lost).

use crate::io::Inputs;
use crate::modes::{AxisMode, Modes};
use crate::params::Params;

/// Number of continuous states.
pub const N_STATES: usize = 9;
/// Event indicators: per axis (ψ, then φ) one friction indicator and one stop indicator.
pub const N_EVENT_INDICATORS: usize = 4;

/// Indices into the state vector `[ψ, ψ̇, φ, φ̇, ω1, ω̇1, ω2, ω̇2, x_r]`.
pub mod idx {
    /// Elevation \[rad\].
    pub const PSI: usize = 0;
    /// Elevation rate [rad/s].
    pub const PSI_DOT: usize = 1;
    /// Azimuth \[rad\].
    pub const PHI: usize = 2;
    /// Azimuth rate [rad/s].
    pub const PHI_DOT: usize = 3;
    /// Main motor speed \[MU\].
    pub const OMEGA1: usize = 4;
    /// Main motor acceleration [MU/s].
    pub const OMEGA1_DOT: usize = 5;
    /// Side motor speed \[MU\].
    pub const OMEGA2: usize = 6;
    /// Side motor acceleration [MU/s].
    pub const OMEGA2_DOT: usize = 7;
    /// Reaction filter state \[MU\].
    pub const X_R: usize = 8;
}

/// Main propeller torque.
pub fn tau1(p: &Params, omega1: f64) -> f64 {
    p.a1 * omega1 * omega1 + p.b1 * omega1
}

/// Side propeller torque (odd extension).
pub fn tau2(p: &Params, omega2: f64) -> f64 {
    p.a2 * omega2 * omega2.abs() + p.b2 * omega2
}

/// Main-motor reaction torque with the direct feedthrough of u1.
pub fn tau_r(p: &Params, u1: f64, x_r: f64) -> f64 {
    let lead = p.T_z / p.T_p;
    p.K * (lead * u1 + (1.0 - lead) * x_r)
}

/// Elevation torques except Coulomb friction.
pub fn psi_drive(p: &Params, u: &Inputs, x: &[f64; N_STATES]) -> f64 {
    let (s, c) = x[idx::PSI].sin_cos();
    let phi_dot = x[idx::PHI_DOT];
    tau1(p, x[idx::OMEGA1])
        - p.tau_g * c
        - p.K_c * phi_dot * phi_dot * s * c
        - p.K_G * x[idx::OMEGA1] * phi_dot * s
        - p.B_psi * x[idx::PSI_DOT]
        + u.d_psi
}

/// Azimuth torques except Coulomb friction.
pub fn phi_drive(p: &Params, u: &Inputs, x: &[f64; N_STATES]) -> f64 {
    tau2(p, x[idx::OMEGA2]) - tau_r(p, u.u1, x[idx::X_R]) - p.B_phi * x[idx::PHI_DOT] + u.d_phi
}

/// One mechanical axis viewed generically.
struct Axis {
    pos: usize,
    vel: usize,
    inertia: f64,
    friction: f64,
    min: f64,
    max: f64,
}

fn psi_axis(p: &Params) -> Axis {
    Axis {
        pos: idx::PSI,
        vel: idx::PSI_DOT,
        inertia: p.a_psi,
        friction: p.C_psi,
        min: p.psi_min,
        max: p.psi_max,
    }
}

fn phi_axis(p: &Params) -> Axis {
    Axis {
        pos: idx::PHI,
        vel: idx::PHI_DOT,
        inertia: p.a_phi,
        friction: p.C_phi,
        min: p.phi_min,
        max: p.phi_max,
    }
}

/// Derivatives in the current modes.
pub fn derivatives(
    p: &Params,
    u: &Inputs,
    m: &Modes,
    x: &[f64; N_STATES],
    dx: &mut [f64; N_STATES],
) {
    let axes = [
        (psi_axis(p), m.psi, psi_drive(p, u, x)),
        (phi_axis(p), m.phi, phi_drive(p, u, x)),
    ];
    for (axis, mode, drive) in axes {
        match mode.sliding_sign() {
            Some(s) => {
                dx[axis.pos] = x[axis.vel];
                dx[axis.vel] = (drive - axis.friction * s) / axis.inertia;
            }
            // Held: position and (zero) velocity stay exactly constant.
            None => {
                dx[axis.pos] = 0.0;
                dx[axis.vel] = 0.0;
            }
        }
    }
    // T² ω̈ + 2T ω̇ + ω = u.
    dx[idx::OMEGA1] = x[idx::OMEGA1_DOT];
    dx[idx::OMEGA1_DOT] = (u.u1 - x[idx::OMEGA1] - 2.0 * p.T1 * x[idx::OMEGA1_DOT]) / (p.T1 * p.T1);
    dx[idx::OMEGA2] = x[idx::OMEGA2_DOT];
    dx[idx::OMEGA2_DOT] = (u.u2 - x[idx::OMEGA2] - 2.0 * p.T2 * x[idx::OMEGA2_DOT]) / (p.T2 * p.T2);
    dx[idx::X_R] = (u.u1 - x[idx::X_R]) / p.T_p;
}

/// Added to a sliding axis's friction indicator `s·v` \[rad/s\]: an axis that starts sliding from
/// rest has v = 0, and an indicator that is exactly 0 right after an event hides its next
/// crossing from importers that detect events as `z·z_prev < 0` (a zero is neither sign). The
/// velocity-zero event is then located at s·v = −1e-10 rad/s: under the smallest deceleration
/// of a sliding axis (friction alone, C/a ≥ 0.37 rad/s² with Table II) that is at most
/// 3e-10 s early, far inside any integrator tolerance, and the event sets v to 0 anyway.
pub const SLIDING_INDICATOR_OFFSET: f64 = 1e-10;

/// Event indicators, each continuous in the state while the modes are fixed, positive while the
/// mode remains valid, and never exactly 0 right after an event:
/// - friction indicator: sliding `s·v + ε` (velocity reaches zero; ε =
///   [`SLIDING_INDICATOR_OFFSET`]), stuck `C − |drive|`, on the lower stop `C − drive`, on the
///   upper stop `C + drive` (breakaway);
/// - stop indicator: sliding, the distance to the stop ahead (`max − pos` or `pos − min`);
///   held, the constant 1 (the position cannot change).
pub fn event_indicators(
    p: &Params,
    u: &Inputs,
    m: &Modes,
    x: &[f64; N_STATES],
    z: &mut [f64; N_EVENT_INDICATORS],
) {
    let axes = [
        (psi_axis(p), m.psi, psi_drive(p, u, x)),
        (phi_axis(p), m.phi, phi_drive(p, u, x)),
    ];
    for (k, (axis, mode, drive)) in axes.into_iter().enumerate() {
        let c = axis.friction;
        let (friction, stop) = match mode {
            AxisMode::SlidingPos => (
                x[axis.vel] + SLIDING_INDICATOR_OFFSET,
                axis.max - x[axis.pos],
            ),
            AxisMode::SlidingNeg => (
                -x[axis.vel] + SLIDING_INDICATOR_OFFSET,
                x[axis.pos] - axis.min,
            ),
            AxisMode::Stuck => (c - drive.abs(), 1.0),
            AxisMode::AtLowerStop => (c - drive, 1.0),
            AxisMode::AtUpperStop => (c + drive, 1.0),
        };
        z[2 * k] = friction;
        z[2 * k + 1] = stop;
    }
}

/// The mode of an axis at rest at `pos` under `drive`. Breakaway at `|drive| >= C` (not `>`)
/// so that a located breakaway event, whose indicator evaluates to ≤ 0, always switches.
fn rest_mode(axis: &Axis, pos: f64, drive: f64) -> AxisMode {
    let c = axis.friction;
    if pos <= axis.min {
        if drive >= c {
            AxisMode::SlidingPos
        } else {
            AxisMode::AtLowerStop
        }
    } else if pos >= axis.max {
        if drive <= -c {
            AxisMode::SlidingNeg
        } else {
            AxisMode::AtUpperStop
        }
    } else if drive.abs() >= c {
        if drive >= 0.0 {
            AxisMode::SlidingPos
        } else {
            AxisMode::SlidingNeg
        }
    } else {
        AxisMode::Stuck
    }
}

/// Brings one axis's mode in line with the state; may re-initialise its position/velocity.
/// A held axis given a nonzero velocity (states set from outside) is sliding in that direction.
/// Returns (mode changed, state changed).
fn settle_axis(
    axis: &Axis,
    mode: &mut AxisMode,
    x: &mut [f64; N_STATES],
    drive: impl Fn(&[f64; N_STATES]) -> f64,
) -> (bool, bool) {
    let before_mode = *mode;
    let before = (x[axis.pos], x[axis.vel]);
    let v = x[axis.vel];
    if mode.sliding_sign().is_none() && v != 0.0 {
        *mode = if v > 0.0 {
            AxisMode::SlidingPos
        } else {
            AxisMode::SlidingNeg
        };
    }
    let pos = x[axis.pos];
    let at_rest = match mode.sliding_sign() {
        // Inelastic impact (or a position past the stop): clamp and stop.
        Some(s) if s > 0.0 && pos >= axis.max => true,
        Some(s) if s < 0.0 && pos <= axis.min => true,
        // The velocity reached zero (or crossed it by the location tolerance).
        Some(s) => s * v <= 0.0,
        None => true,
    };
    if at_rest {
        x[axis.vel] = 0.0;
        x[axis.pos] = pos.clamp(axis.min, axis.max);
        *mode = rest_mode(axis, x[axis.pos], drive(x));
    }
    (*mode != before_mode, (x[axis.pos], x[axis.vel]) != before)
}

/// Event iteration at the current state: settles both axes until nothing changes (the elevation
/// drive depends on φ̇, which an azimuth stop or stick re-initialises). Returns whether a
/// continuous state changed.
pub fn settle_modes(p: &Params, u: &Inputs, m: &mut Modes, x: &mut [f64; N_STATES]) -> bool {
    let (psi, phi) = (psi_axis(p), phi_axis(p));
    let mut states_changed = false;
    // Each pass can only move an axis towards rest or start it sliding; four passes cover every
    // chain, the bound only guards against a parameter set that would make it cycle.
    for _ in 0..4 {
        let (m1, s1) = settle_axis(&phi, &mut m.phi, x, |x| phi_drive(p, u, x));
        let (m2, s2) = settle_axis(&psi, &mut m.psi, x, |x| psi_drive(p, u, x));
        states_changed |= s1 || s2;
        if !(m1 || m2 || s1 || s2) {
            break;
        }
    }
    states_changed
}
