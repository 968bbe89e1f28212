//! Integrators against closed-form solutions.

mod common;

use common::{Ball, Cycle, Ode, Oscillator, RateSwitch};
use hybrid_ode::{DormandPrince45, FixedStepRk4, SolverError};
use std::f64::consts::PI;

fn decay() -> Ode<impl FnMut(f64, &[f64], &mut [f64])> {
    Ode::new(1, |_, x, dx| dx[0] = -x[0])
}

#[test]
fn rk4_exponential_decay() {
    let mut x = [1.0];
    FixedStepRk4::new(0.01)
        .integrate(&mut decay(), 0.0, 2.0, &mut x)
        .unwrap();
    // Global RK4 error ≈ t e^-t h^4 / 120 ≈ 2e-11 here.
    assert!((x[0] - (-2.0_f64).exp()).abs() < 1e-10, "x = {}", x[0]);
}

#[test]
fn dopri_exponential_decay_tracks_tolerance() {
    for (rtol, bound) in [(1e-6, 1e-5), (1e-10, 1e-9)] {
        let mut x = [1.0];
        let mut s = DormandPrince45::new(rtol, rtol * 1e-3);
        s.integrate(&mut decay(), 0.0, 5.0, &mut x).unwrap();
        let err = (x[0] - (-5.0_f64).exp()).abs() / (-5.0_f64).exp();
        assert!(err < bound, "rtol {rtol}: relative error {err}");
        assert!(s.stats().accepted_steps > 0);
    }
}

fn oscillator(w: f64) -> Ode<impl FnMut(f64, &[f64], &mut [f64])> {
    Ode::new(2, move |_, x, dx| {
        dx[0] = x[1];
        dx[1] = -w * w * x[0];
    })
}

#[test]
fn harmonic_oscillator_phase_and_energy_after_100_periods() {
    let w = 2.0 * PI;
    let mut x = [1.0, 0.0];
    FixedStepRk4::new(1e-3)
        .integrate(&mut oscillator(w), 0.0, 100.0, &mut x)
        .unwrap();
    // Back at the start after 100 periods; energy ½v² + ½w²x² = ½w².
    assert!(
        (x[0] - 1.0).abs() < 1e-8 && x[1].abs() < 1e-6,
        "rk4 x = {x:?}"
    );
    let e = 0.5 * x[1] * x[1] + 0.5 * w * w * x[0] * x[0];
    assert!(
        (e / (0.5 * w * w) - 1.0).abs() < 1e-9,
        "rk4 energy ratio {}",
        e / (0.5 * w * w)
    );

    let mut x = [1.0, 0.0];
    let mut s = DormandPrince45::new(1e-11, 1e-13);
    s.integrate(&mut oscillator(w), 0.0, 100.0, &mut x).unwrap();
    assert!(
        (x[0] - 1.0).abs() < 1e-7 && x[1].abs() < 1e-6,
        "dopri x = {x:?}"
    );
}

#[test]
fn rk4_convergence_order_is_four() {
    // x' = -x², x(0) = 1  =>  x = 1 / (1 + t).
    let err = |h: f64| {
        let mut x = [1.0];
        let mut sys = Ode::new(1, |_, x, dx| dx[0] = -x[0] * x[0]);
        FixedStepRk4::new(h)
            .integrate(&mut sys, 0.0, 2.0, &mut x)
            .unwrap();
        (x[0] - 1.0 / 3.0).abs()
    };
    for h in [0.1, 0.05] {
        let ratio = err(h) / err(h / 2.0);
        assert!(
            (13.0..19.0).contains(&ratio),
            "h = {h}: error ratio {ratio}"
        );
    }
}

#[test]
fn rk4_grid_is_anchored_without_drift() {
    let (t0, h) = (0.1, 1e-3);
    let t1 = t0 + 10.0005; // 10000 full steps and a half step
    let mut sys = Ode::new(1, |_, _, dx| dx[0] = 1.0);
    sys.record = true;
    let mut x = [0.0];
    FixedStepRk4::new(h)
        .integrate(&mut sys, t0, t1, &mut x)
        .unwrap();
    // Four evaluations per step; the first of each is at the step start.
    let starts: Vec<f64> = sys.calls.iter().step_by(4).copied().collect();
    assert_eq!(starts.len(), 10001);
    for (n, &t) in starts.iter().enumerate() {
        assert_eq!(t, t0 + n as f64 * h, "step {n}");
    }
    // The last step is shortened to end exactly at t1 (its k4 is evaluated there).
    assert_eq!(*sys.calls.last().unwrap(), t1);
    assert!((x[0] - (t1 - t0)).abs() < 1e-12);
}

#[test]
fn bouncing_ball_event_times_match_analytic() {
    let h0 = 1.0;
    for use_rk4 in [true, false] {
        let mut ball = Ball::new(0.8);
        let expected = ball.analytic_times(h0, 12);
        let mut x = [h0, 0.0];
        let t_end = expected[11] + 0.01;
        if use_rk4 {
            FixedStepRk4::new(1e-2)
                .integrate(&mut ball, 0.0, t_end, &mut x)
                .unwrap();
        } else {
            DormandPrince45::new(1e-8, 1e-10)
                .integrate(&mut ball, 0.0, t_end, &mut x)
                .unwrap();
        }
        assert_eq!(ball.bounces.len(), 12, "rk4 = {use_rk4}");
        for (k, (t, te)) in ball.bounces.iter().zip(&expected).enumerate() {
            // Both methods are exact on a parabola; what remains is the location tolerance
            // (1e-12 of the step; the adaptive steps here are ~0.5 s), compounding over bounces.
            let tol = if use_rk4 { 1e-11 } else { 1e-10 };
            assert!(
                (t - te).abs() < tol,
                "rk4 = {use_rk4}, bounce {k}: {t} vs {te}"
            );
        }
    }
}

#[test]
fn rk4_grid_survives_events() {
    let mut ball = Ball::new(0.8);
    let h = 1e-2;
    let mut x = [1.0, 0.0];
    FixedStepRk4::new(h)
        .integrate(&mut ball, 0.0, 2.0, &mut x)
        .unwrap();
    assert!(ball.bounces.len() >= 3);
    // Every grid point n*h, also after the events, is a step boundary where the model is
    // evaluated bit-exactly.
    for n in 0..=200 {
        let t = n as f64 * h;
        assert!(
            ball.deriv_times.contains(&t),
            "grid point {t} was not a step boundary"
        );
    }
}

#[test]
fn terminate_stops_at_the_event() {
    let mut ball = Ball::new(0.5);
    ball.stop_after = 3;
    let expected = ball.analytic_times(1.0, 3);
    let mut x = [1.0, 0.0];
    let out = FixedStepRk4::new(1e-2)
        .integrate(&mut ball, 0.0, 10.0, &mut x)
        .unwrap();
    assert!(out.terminated);
    assert!((out.t - expected[2]).abs() < 1e-11);
}

#[test]
fn time_event_is_hit_exactly() {
    let te = 0.37;
    let mut s = FixedStepRk4::new(0.1);
    s.set_time_event(Some(te));
    let mut sys = RateSwitch {
        rate: 1.0,
        switch_at: te,
        handled_at: Vec::new(),
    };
    let mut x = [0.0];
    s.integrate(&mut sys, 0.0, 1.0, &mut x).unwrap();
    assert_eq!(sys.handled_at, vec![te]);
    assert!(
        (x[0] - (te - 2.0 * (1.0 - te))).abs() < 1e-14,
        "x = {}",
        x[0]
    );
    assert_eq!(s.stats().time_events, 1);

    let mut d = DormandPrince45::new(1e-8, 1e-10);
    d.set_time_event(Some(te));
    let mut sys = RateSwitch {
        rate: 1.0,
        switch_at: te,
        handled_at: Vec::new(),
    };
    let mut x = [0.0];
    d.integrate(&mut sys, 0.0, 1.0, &mut x).unwrap();
    assert_eq!(sys.handled_at, vec![sys.switch_at]);
    assert!(
        (x[0] - (te - 2.0 * (1.0 - te))).abs() < 1e-12,
        "x = {}",
        x[0]
    );
}

#[test]
fn dopri_dense_output_locates_oscillator_zeros() {
    // x = cos(2πt) crosses zero at t = 0.25 + 0.5 k.
    let mut sys = Oscillator {
        w: 2.0 * PI,
        crossings: Vec::new(),
    };
    let mut x = [1.0, 0.0];
    let mut s = DormandPrince45::new(1e-10, 1e-12);
    s.integrate(&mut sys, 0.0, 10.1, &mut x).unwrap();
    assert_eq!(sys.crossings.len(), 20);
    for (k, t) in sys.crossings.iter().enumerate() {
        let te = 0.25 + 0.5 * k as f64;
        assert!((t - te).abs() < 1e-8, "crossing {k}: {t} vs {te}");
    }
    assert_eq!(s.stats().state_events, 20);
}

#[test]
fn dopri_loose_tolerance_still_locates_events_accurately_for_smooth_indicators() {
    // Dense output is 4th order: with rtol 1e-6 steps are long, event error stays ~1e-6.
    let mut sys = Oscillator {
        w: 2.0 * PI,
        crossings: Vec::new(),
    };
    let mut x = [1.0, 0.0];
    DormandPrince45::new(1e-6, 1e-9)
        .integrate(&mut sys, 0.0, 2.1, &mut x)
        .unwrap();
    assert_eq!(sys.crossings.len(), 4);
    for (k, t) in sys.crossings.iter().enumerate() {
        assert!(
            (t - (0.25 + 0.5 * k as f64)).abs() < 1e-5,
            "crossing {k}: {t}"
        );
    }
}

#[test]
fn mode_cycle_is_reported_not_looped() {
    for use_rk4 in [true, false] {
        let mut x = [0.0];
        let r = if use_rk4 {
            FixedStepRk4::new(0.1).integrate(&mut Cycle, 0.0, 2.0, &mut x)
        } else {
            DormandPrince45::new(1e-8, 1e-10).integrate(&mut Cycle, 0.0, 2.0, &mut x)
        };
        match r {
            Err(SolverError::TooManyEvents { t, count }) => {
                assert!((t - 1.0).abs() < 1e-9 && count > 100, "rk4 = {use_rk4}")
            }
            other => panic!("rk4 = {use_rk4}: expected TooManyEvents, got {other:?}"),
        }
    }
}

#[test]
fn bad_arguments_are_errors() {
    let mut x = [1.0, 2.0];
    let r = FixedStepRk4::new(0.1).integrate(&mut decay(), 0.0, 1.0, &mut x);
    assert!(matches!(
        r,
        Err(SolverError::DimensionMismatch {
            expected: 1,
            got: 2,
            ..
        })
    ));
    let mut x = [1.0];
    let r = FixedStepRk4::new(-0.1).integrate(&mut decay(), 0.0, 1.0, &mut x);
    assert!(matches!(r, Err(SolverError::InvalidArgument(m)) if m.contains("step size")));
    let r = DormandPrince45::new(-1.0, 0.0).integrate(&mut decay(), 0.0, 1.0, &mut x);
    assert!(matches!(r, Err(SolverError::InvalidArgument(m)) if m.contains("rtol")));
    let r = FixedStepRk4::new(0.1).integrate(&mut decay(), 1.0, 0.0, &mut x);
    assert!(matches!(r, Err(SolverError::InvalidArgument(_))));
}

#[test]
fn blow_up_is_an_error_not_a_hang() {
    // x' = x², x(0) = 1 explodes at t = 1.
    let mut x = [1.0];
    let mut sys = Ode::new(1, |_, x, dx| dx[0] = x[0] * x[0]);
    let r = DormandPrince45::new(1e-8, 1e-10).integrate(&mut sys, 0.0, 2.0, &mut x);
    match r {
        Err(SolverError::StepSizeTooSmall { t, .. }) | Err(SolverError::NonFinite { t, .. }) => {
            assert!((t - 1.0).abs() < 1e-3, "t = {t}")
        }
        other => panic!("expected a step-size or non-finite error, got {other:?}"),
    }
    let mut x = [1.0];
    let mut sys = Ode::new(1, |_, x, dx| dx[0] = x[0] * x[0]);
    let r = FixedStepRk4::new(0.01).integrate(&mut sys, 0.0, 2.0, &mut x);
    // RK4 tracks 1/(1 − t) to 1 % up to t = 0.99; past the pole each step raises x to the 16th
    // power, so the overflow comes within a few steps after t = 1 (t = 1.03), never before.
    match r {
        Err(SolverError::NonFinite { t, .. }) => assert!(t > 1.0 && t <= 1.05, "t = {t}"),
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}
