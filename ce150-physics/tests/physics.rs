//! CE 150 physics against analytic expectations.

use ce150_physics::{AxisMode, Inputs, N_STATES, Params, Plant, idx};

const DEG: f64 = std::f64::consts::PI / 180.0;
const COMM: f64 = 0.01;

/// Runs `plant` for `duration` in communication steps of `COMM` from time `t`; returns the end
/// time. Times are t0 + k·COMM (no accumulation).
fn run(plant: &mut Plant, t: f64, duration: f64) -> f64 {
    let n = (duration / COMM).round() as u64;
    for k in 0..n {
        plant.step(t + k as f64 * COMM, COMM).unwrap();
    }
    t + n as f64 * COMM
}

fn plant_with(u1: f64, u2: f64) -> Plant {
    let mut p = Plant::new(Params::default());
    p.inputs = Inputs {
        u1,
        u2,
        ..Inputs::default()
    };
    p
}

#[test]
fn motor_step_response_is_the_critically_damped_lag() {
    // ω(t) = u [1 − (1 + t/T) e^{−t/T}] for 1/(T s + 1)², both motors.
    let mut plant = plant_with(0.3, -0.2);
    let (t1, t2) = (plant.params.T1, plant.params.T2);
    for k in 1..=100 {
        plant.step((k - 1) as f64 * COMM, COMM).unwrap();
        let t = k as f64 * COMM;
        let w1 = 0.3 * (1.0 - (1.0 + t / t1) * (-t / t1).exp());
        let w2 = -0.2 * (1.0 - (1.0 + t / t2) * (-t / t2).exp());
        let out = plant.outputs();
        assert!(
            (out.omega1 - w1).abs() < 1e-10,
            "t = {t}: ω1 {} vs {w1}",
            out.omega1
        );
        assert!(
            (out.omega2 - w2).abs() < 1e-10,
            "t = {t}: ω2 {} vs {w2}",
            out.omega2
        );
    }
}

#[test]
fn reaction_torque_is_the_lead_lag_step_response() {
    // τ_r = K u [1 − (1 − Tz/Tp) e^{−t/Tp}]; at t = 0+ the direct feedthrough K u Tz/Tp.
    let u = 0.5;
    let mut plant = plant_with(u, 0.0);
    let p = plant.params.clone();
    let at = |t: f64| p.K * u * (1.0 - (1.0 - p.T_z / p.T_p) * (-t / p.T_p).exp());
    assert!((plant.outputs().tau_r - p.K * u * p.T_z / p.T_p).abs() < 1e-15);
    for k in 1..=300 {
        plant.step((k - 1) as f64 * COMM, COMM).unwrap();
        let t = k as f64 * COMM;
        assert!((plant.outputs().tau_r - at(t)).abs() < 1e-12, "t = {t}");
    }
}

#[test]
fn propeller_torques_follow_the_characteristics() {
    let mut plant = Plant::new(Params::default());
    plant.x[idx::OMEGA1] = 0.6;
    plant.x[idx::OMEGA2] = -0.3;
    let out = plant.outputs();
    assert!((out.tau1 - (0.047 * 0.36 + 0.089 * 0.6)).abs() < 1e-15);
    // Odd extension: τ2(−0.3) = −τ2(0.3).
    assert!((out.tau2 + (0.268 * 0.09 + 0.0408 * 0.3)).abs() < 1e-15);
}

#[test]
fn elevation_acceleration_matches_the_design_equation_by_hand() {
    // ψ = 10°, ψ̇ = 0.5, φ̇ = −1.2, ω1 = 0.55 (sliding up), d_ψ = 0.001:
    // a_ψ ψ̈ = τ1 − τ_g cos ψ − K_c φ̇² sin ψ cos ψ − K_G ω1 φ̇ sin ψ − B ψ̇ − C + d.
    let mut plant = Plant::new(Params {
        psi0: 10.0 * DEG,
        ..Params::default()
    });
    plant.x[idx::PSI_DOT] = 0.5;
    plant.x[idx::PHI_DOT] = -1.2;
    plant.x[idx::OMEGA1] = 0.55;
    plant.inputs.d_psi = 0.001;
    plant.reinit_modes();
    assert_eq!(plant.modes().psi, AxisMode::SlidingPos);
    let (s, c) = (10.0 * DEG).sin_cos();
    let torque = 0.047 * 0.55 * 0.55 + 0.089 * 0.55
        - 0.071 * c
        - 0.0032 * 1.44 * s * c
        - 0.0368 * 0.55 * (-1.2) * s
        - 0.016 * 0.5
        - 0.002
        + 0.001;
    let mut dx = [0.0; N_STATES];
    plant.derivatives(&mut dx);
    assert!((dx[idx::PSI_DOT] - torque / 0.005435).abs() < 1e-12);
}

fn energy_psi(p: &Params, x: &[f64; N_STATES]) -> f64 {
    // ½ a ψ̇² + V(ψ) with V' = τ_g cos ψ (gravity torque −τ_g cos ψ).
    0.5 * p.a_psi * x[idx::PSI_DOT].powi(2) + p.tau_g * x[idx::PSI].sin()
}

fn energy_phi(p: &Params, x: &[f64; N_STATES]) -> f64 {
    0.5 * p.a_phi * x[idx::PHI_DOT].powi(2)
}

#[test]
fn zero_input_keeps_the_body_exactly_at_rest_on_the_stop() {
    let mut plant = plant_with(0.0, 0.0);
    let x0 = plant.x;
    run(&mut plant, 0.0, 10.0);
    assert_eq!(plant.x, x0);
    assert_eq!(plant.modes().psi, AxisMode::AtLowerStop);
    assert_eq!(plant.modes().phi, AxisMode::Stuck);
    assert_eq!(plant.event_count(), 0);
}

#[test]
fn u1_0455_just_holds_the_body_at_minus_45_deg() {
    // τ1(0.455) − τ_g cos 45° = 0.050225 − 0.050205 ≈ 2e-5 N·m: balanced (and far below C_ψ).
    let p = Params::default();
    let tau1 = p.a1 * 0.455 * 0.455 + p.b1 * 0.455;
    assert!((tau1 - p.tau_g * (45.0 * DEG).cos()).abs() < 1e-4);
    let mut plant = plant_with(0.455, 0.0);
    run(&mut plant, 0.0, 5.0);
    assert_eq!(plant.x[idx::PSI], -45.0 * DEG);
    assert_eq!(plant.x[idx::PSI_DOT], 0.0);
    assert_eq!(plant.modes().psi, AxisMode::AtLowerStop);
    // The only event: the azimuth breaking away under the main motor's reaction torque.
    assert_eq!(plant.event_count(), 1);
    assert_ne!(plant.x[idx::PHI], 0.0);

    // The balance on the plant itself: without friction and without the azimuth coupling
    // (K = 0 keeps φ at rest), the 2e-5 N·m surplus lifts the body just off the stop, to
    // cos ψ = τ1(0.455)/τ_g = 0.050225175/0.071, ψ = −44.97649°.
    let mut plant = Plant::new(Params {
        C_psi: 0.0,
        K: 0.0,
        ..Params::default()
    });
    plant.inputs.u1 = 0.455;
    run(&mut plant, 0.0, 20.0);
    let psi = plant.x[idx::PSI].to_degrees();
    assert!((psi + 44.97649).abs() < 1e-4, "ψ = {psi}°");
}

/// u at which τ1(u) = τ_g cos 45° + C (body on the lower stop starts to rise).
fn lift_off_threshold(p: &Params) -> f64 {
    let need = p.tau_g * (45.0 * DEG).cos() + p.C_psi;
    (-p.b1 + (p.b1 * p.b1 + 4.0 * p.a1 * need).sqrt()) / (2.0 * p.a1)
}

fn lifts_off(params: Params, u1: f64) -> bool {
    let mut plant = Plant::new(params);
    plant.inputs.u1 = u1;
    run(&mut plant, 0.0, 3.0);
    plant.x[idx::PSI] > -45.0 * DEG
}

/// The lift-off input of the plant itself, bisected to 5e-8 inside [lo, hi].
fn plant_lift_off(params: &Params, mut lo: f64, mut hi: f64) -> f64 {
    assert!(!lifts_off(params.clone(), lo) && lifts_off(params.clone(), hi));
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if lifts_off(params.clone(), mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn lift_off_threshold_accounts_for_stiction() {
    let p = Params::default();
    let u_star = lift_off_threshold(&p);
    // With C_ψ = 0.002 N·m the threshold is 0.470; without friction it is 0.4549.
    assert!((u_star - 0.46995).abs() < 1e-4, "u* = {u_star}");
    assert!(!lifts_off(p.clone(), u_star - 0.002));
    assert!(lifts_off(p.clone(), u_star + 0.002));
    // The plant's own threshold is the closed form (measured within 3e-8): a stiction level
    // off by 1 % (2e-5 N·m) would move it by 1.5e-4.
    let u_plant = plant_lift_off(&p, 0.45, 0.5);
    assert!(
        (u_plant - u_star).abs() < 1e-6,
        "plant lifts off at {u_plant}, u* = {u_star}"
    );
    let frictionless = Params { C_psi: 0.0, ..p };
    let u0 = lift_off_threshold(&frictionless);
    assert!((0.45..0.46).contains(&u0), "u0 = {u0}");
    let u0_plant = plant_lift_off(&frictionless, 0.45, 0.46);
    assert!(
        (u0_plant - u0).abs() < 1e-6,
        "plant lifts off at {u0_plant}, u0 = {u0}"
    );
    assert!(!lifts_off(frictionless.clone(), 0.45));
    assert!(lifts_off(frictionless, 0.46));
}

#[test]
fn hover_without_friction_settles_at_the_analytic_equilibrium() {
    // a1 u² + b1 u = τ_g cos ψ; u1 = 0.6 gives cos ψ = 0.99042, stable branch ψ = −7.94°.
    let params = Params {
        C_psi: 0.0,
        ..Params::default()
    };
    let u1 = 0.6;
    let psi_eq = -((params.a1 * u1 * u1 + params.b1 * u1) / params.tau_g).acos();
    let mut plant = Plant::new(params);
    plant.inputs.u1 = u1;
    run(&mut plant, 0.0, 30.0);
    assert!(
        (plant.x[idx::PSI] - psi_eq).abs() < 1e-6,
        "ψ = {}°, expected {}°",
        plant.x[idx::PSI].to_degrees(),
        psi_eq.to_degrees()
    );
}

#[test]
fn hover_with_stiction_sticks_inside_the_analytic_band() {
    // u1 = 0.605: τ1 ≈ τ_g, so the body rises towards level flight and sticks where
    // |τ1 − τ_g cos ψ| < C_ψ, i.e. |ψ| < acos((τ1 − C)/τ_g) = 13.5°.
    let p = Params::default();
    let tau1 = p.a1 * 0.605 * 0.605 + p.b1 * 0.605;
    let edge = ((tau1 - p.C_psi) / p.tau_g).acos();
    let mut plant = plant_with(0.605, 0.0);
    run(&mut plant, 0.0, 20.0);
    let psi = plant.x[idx::PSI];
    assert_eq!(plant.modes().psi, AxisMode::Stuck);
    assert!(psi.abs() < edge && psi < 0.0, "ψ = {}°", psi.to_degrees());

    // Placed level with the motor at speed, 0.605 holds ψ = 0 exactly.
    let mut plant = Plant::new(Params {
        psi0: 0.0,
        ..Params::default()
    });
    plant.inputs.u1 = 0.605;
    plant.x[idx::OMEGA1] = 0.605;
    plant.x[idx::X_R] = 0.605;
    run(&mut plant, 0.0, 5.0);
    assert_eq!(plant.x[idx::PSI], 0.0);
}

#[test]
fn energy_is_conserved_without_damping_friction_and_stops() {
    let params = Params {
        B_psi: 0.0,
        C_psi: 0.0,
        psi_min: -3.0,
        psi_max: 3.0,
        ..Params::default()
    };
    let mut plant = Plant::new(params.clone());
    let e0 = energy_psi(&params, &plant.x);
    let mut t = 0.0;
    let mut lowest = 0.0_f64;
    for _ in 0..200 {
        t = run(&mut plant, t, 0.1);
        let e = energy_psi(&params, &plant.x);
        assert!(
            (e - e0).abs() < 1e-10 * params.tau_g,
            "t = {t}: ΔE = {}",
            e - e0
        );
        lowest = lowest.min(plant.x[idx::PSI]);
    }
    // A pendulum released at −45° swings to the mirror point −135°.
    assert!(
        (lowest + 135.0 * DEG).abs() < 1e-3,
        "lowest ψ = {}°",
        lowest.to_degrees()
    );
}

#[test]
fn energy_never_increases_with_damping_friction_and_stops() {
    // Elevation released at +40° falls onto the lower stop; azimuth spun at 10 rad/s runs into
    // its stop. Energy ½aψ̇² + τ_g sin ψ + ½a_φφ̇² must be non-increasing at every step.
    let params = Params {
        psi0: 40.0 * DEG,
        ..Params::default()
    };
    let mut plant = Plant::new(params.clone());
    plant.x[idx::PHI_DOT] = 10.0;
    // Centrifugal coupling with constant a_φ is not conservative: keep it out of this balance.
    plant.params.K_c = 0.0;
    plant.reinit_modes();
    let energy = |x: &[f64; N_STATES]| energy_psi(&params, x) + energy_phi(&params, x);
    let mut e_prev = energy(&plant.x);
    let mut t = 0.0;
    for _ in 0..1000 {
        t = run(&mut plant, t, COMM);
        let e = energy(&plant.x);
        assert!(
            e <= e_prev + 1e-15,
            "t = {t}: energy rose by {}",
            e - e_prev
        );
        e_prev = e;
    }
    assert_eq!(plant.modes().psi, AxisMode::AtLowerStop);
    assert_eq!(plant.modes().phi, AxisMode::AtUpperStop);
    assert_eq!(plant.x[idx::PHI], params.phi_max);
    assert!((e_prev - params.tau_g * (-45.0 * DEG).sin()).abs() < 1e-15);
}

#[test]
fn stiction_holds_exactly_below_c_and_breaks_away_above() {
    let p = Params::default();
    let (a, b, c) = (p.a_phi, p.B_phi, p.C_phi);
    let mut plant = Plant::new(p.clone());
    plant.inputs.d_phi = 0.9 * c;
    run(&mut plant, 0.0, 10.0);
    assert_eq!((plant.x[idx::PHI], plant.x[idx::PHI_DOT]), (0.0, 0.0));
    assert_eq!(plant.event_count(), 0);

    // Above C: a φ̈ = d − C − B φ̇ from rest, φ = (d−C)/B [t − a/B (1 − e^{−Bt/a})].
    let d = 2.0 * c;
    let mut plant = Plant::new(p);
    plant.inputs.d_phi = d;
    let mut t = 0.0;
    for _ in 0..20 {
        t = run(&mut plant, t, 0.1);
        let phi = (d - c) / b * (t - a / b * (1.0 - (-b * t / a).exp()));
        assert!((plant.x[idx::PHI] - phi).abs() < 1e-10, "t = {t}");
    }
    assert_eq!(plant.modes().phi, AxisMode::SlidingPos);
}

#[test]
fn coasting_axis_sticks_once_without_chatter() {
    // Spun at 1 rad/s with no drive, the azimuth decelerates under B and C and sticks: exactly
    // one event, then exact rest. Velocity from rest-free decel: v(t) = (v0 + C/B) e^{−Bt/a} − C/B.
    let p = Params::default();
    let (a, b, c) = (p.a_phi, p.B_phi, p.C_phi);
    let mut plant = Plant::new(p);
    plant.x[idx::PHI_DOT] = 1.0;
    plant.reinit_modes();
    run(&mut plant, 0.0, 5.0);
    assert_eq!(plant.event_count(), 1);
    assert_eq!(plant.modes().phi, AxisMode::Stuck);
    // Travel until v = 0: t* = a/B ln(1 + v0 B/C); φ* = a/B (v0 + C/B)(1 − e^{−Bt*/a}) − C/B t*.
    let ts = a / b * (1.0 + b / c).ln();
    let phi = a / b * (1.0 + c / b) * (1.0 - (-b * ts / a).exp()) - c / b * ts;
    assert!(
        (plant.x[idx::PHI] - phi).abs() < 1e-10,
        "φ = {}, expected {phi}",
        plant.x[idx::PHI]
    );
}

#[test]
fn outputs_are_quantized_to_encoder_counts() {
    let mut plant = Plant::new(Params {
        quantize: true,
        ..Params::default()
    });
    plant.x[idx::PSI] = (-45.0 + 10.4 * 0.167) * DEG;
    plant.x[idx::PHI] = -3.3 * 0.176 * DEG;
    plant.x[idx::PSI_DOT] = 0.123;
    let out = plant.outputs();
    assert!((out.psi - (-45.0 + 10.0 * 0.167) * DEG).abs() < 1e-14);
    assert!((out.phi - (-3.0 * 0.176) * DEG).abs() < 1e-14);
    assert_eq!(out.psi_dot, 0.123);
    plant.params.quantize = false;
    assert_eq!(plant.outputs().psi, plant.x[idx::PSI]);
}

#[test]
fn bad_steps_and_parameters_are_errors() {
    let mut plant = Plant::new(Params::default());
    assert!(plant.step(0.0, 0.0).unwrap_err().contains("h = 0"));
    assert!(plant.step(0.0, f64::NAN).is_err());
    plant.params.T1 = -1.0;
    assert!(plant.step(0.0, 0.01).unwrap_err().contains("T1"));
}

#[test]
fn modes_code_round_trips_and_rejects_garbage() {
    let mut plant = Plant::new(Params::default());
    assert_eq!(plant.modes_code(), [2, 0, 0, 0]);
    plant.set_modes_code([1, -1, 0, 0]).unwrap();
    assert_eq!(plant.modes().psi, AxisMode::SlidingPos);
    assert_eq!(plant.modes().phi, AxisMode::SlidingNeg);
    assert_eq!(plant.modes_code(), [1, -1, 0, 0]);
    assert!(
        plant
            .set_modes_code([7, 0, 0, 0])
            .unwrap_err()
            .contains("psi")
    );
    assert!(
        plant
            .set_modes_code([0, 0, 0, 5])
            .unwrap_err()
            .contains("[3]")
    );
}

#[test]
fn parameters_changed_between_steps_are_checked_again() {
    let mut p = plant_with(0.6, 0.0);
    p.step(0.0, 1e-3).unwrap();
    // Valid parameters are not checked again each step, but a change always is.
    p.params.a_psi = -1.0;
    let e = p.step(1e-3, 1e-3).unwrap_err();
    assert!(e.contains("a_psi"), "{e}");
    p.params.a_psi = f64::NAN;
    assert!(p.step(1e-3, 1e-3).unwrap_err().contains("a_psi"));
    assert!(
        p.step(1e-3, 1e-3).is_err(),
        "still refused on the next step"
    );
    p.params.a_psi = Params::default().a_psi;
    p.step(1e-3, 1e-3).unwrap();
}
