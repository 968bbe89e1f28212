//! The ranges `DOBController.xml` declares, against the derivation the FMU's documentation
//! gives for them and against the law they bound.

use super::xml::{REAL_RANGES, real_start};
use super::*;
use crate::observer::DisturbanceTorqueObserver;

fn declared(name: &str) -> (f64, f64) {
    REAL_RANGES
        .iter()
        .find(|(n, ..)| *n == name)
        .map(|&(_, lo, hi)| (lo, hi))
        .unwrap_or_else(|| panic!("no Real parameter {name}"))
}

/// The longest sample period the ranges are derived for, and the fastest pole it admits.
const TS_MAX: f64 = 1e-3;
const P_MAX: f64 = 0.1 / TS_MAX;
/// The slowest pole: a 10 s time constant, within one 15 s segment of the paper scenario.
const P_MIN: f64 = 0.1;

#[test]
fn the_ranges_are_the_documented_derivation() {
    assert_eq!(declared("Ts"), (f64::NEG_INFINITY, TS_MAX));
    for axis in ["psi", "phi"] {
        let n = |p: &str| format!("{p}_{axis}");
        // Error poles −k, −k1 and the prefilter's triple pole −w: at most 0.1/Ts.
        assert_eq!(declared(&n("k")), (P_MIN, P_MAX));
        assert_eq!(declared(&n("k1")), (P_MIN, P_MAX));
        assert_eq!(declared(&n("wref")), (0.0, P_MAX));
        // Observer poles p1, p2 in [P_MIN, P_MAX]: l1 = p1 p2, l2 = p1 + p2.
        let (l1, l2) = (declared(&n("l1")), declared(&n("l2")));
        let near = |x: f64, want: f64| (x - want).abs() <= 1e-12 * want;
        assert!(
            near(l1.0, P_MIN * P_MIN) && near(l1.1, P_MAX * P_MAX),
            "{l1:?}"
        );
        assert!(near(l2.0, 2.0 * P_MIN) && near(l2.1, 2.0 * P_MAX), "{l2:?}");
        // The lift-off ramp: at most full scale (1 MU) per sample.
        assert_eq!(declared(&n("dumax")), (0.0, 1.0 / TS_MAX));
        assert_eq!(declared(&n("Trest")), (0.0, 10.0));
        // PID: a s³ + Kd s² + Kp s + Ki = a (s + p)³ at p = P_MAX on the axis's nominal
        // inertia, rounded up to one significant digit.
        let a = real_start(&format!("aN_{axis}"));
        for (gain, exact) in [
            ("Kp", 3.0 * a * P_MAX * P_MAX),
            ("Ki", a * P_MAX.powi(3)),
            ("Kd", 3.0 * a * P_MAX),
        ] {
            let (lo, hi) = declared(&n(gain));
            let digit = 10f64.powf(exact.log10().floor());
            let rounded_up = (exact / digit - 1e-9).ceil() * digit;
            assert_eq!(lo, 0.0, "{gain}_{axis}");
            assert!(
                (hi - rounded_up).abs() <= 1e-9 * hi,
                "{gain}_{axis}: {hi} vs {exact} rounded up, {rounded_up}"
            );
        }
    }
}

#[test]
fn defaults_and_the_paper_preset_lie_inside_every_range() {
    for (which, p) in [
        ("default", ControllerParams::default()),
        ("paper", ControllerParams::paper()),
    ] {
        for (name, v) in p.named_values() {
            let (lo, hi) = declared(name);
            assert!(
                (lo..=hi).contains(&v),
                "{which}: {name} = {v} not in [{lo}, {hi}]"
            );
        }
    }
}

#[test]
fn every_bound_alone_is_accepted_and_a_step_beyond_it_refused_by_name() {
    // Only the limit pairs cannot each take their whole range: a lower limit must stay below
    // its upper one, and the main rotor must be allowed to push.
    let cross = ["u1_min", "u1_max", "u2_min", "u2_max"];
    let d = ControllerParams::default();
    for &(name, lo, hi) in &REAL_RANGES {
        for (bound, beyond) in [
            (lo, lo - 1e-6 * lo.abs().max(1.0)),
            (hi, hi * (1.0 + 1e-6) + 1e-9),
        ] {
            if !bound.is_finite() {
                continue;
            }
            let mut p = d;
            *p.real_mut(name).unwrap() = bound;
            match p.validate() {
                Ok(()) => {}
                Err(e) if cross.contains(&name) => {
                    assert!(e.name.starts_with(&name[..3]), "{name} = {bound}: {e}")
                }
                Err(e) => panic!("{name} = {bound} is inside its range: {e}"),
            }
            *p.real_mut(name).unwrap() = beyond;
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(e.reason.contains("outside its declared range"), "{e}");
        }
    }
}

/// At a constant speed v with the disturbance balanced (τ = τ_dis = d), the continuous
/// observer estimates d; the held measurement lags it by Ts/2, which biases the estimate by
/// −a_N l1 v Ts/2 to first order in p Ts. Relative to the torque a_N p v of a speed error v at
/// the observer's bandwidth p that is p Ts/2, at most 5 % within the range.
#[test]
fn the_observer_at_its_fastest_and_slowest_poles_is_the_continuous_one_up_to_the_hold() {
    let (a, d, v) = (real_start("aN_psi"), 0.03, 0.5);
    for p in [P_MIN, P_MAX] {
        let (l1, l2) = (p * p, 2.0 * p);
        let mut obs = DisturbanceTorqueObserver::new(l1, l2, a, TS_MAX);
        obs.initialize(0.0, 0.0);
        // 40 time constants of the double pole: the transient is gone to 1e-15.
        let n = (40.0 / p / TS_MAX) as usize;
        for k in 0..n {
            obs.update(v * k as f64 * TS_MAX, d);
        }
        let q = v * n as f64 * TS_MAX;
        let bias = a * l1 * v * TS_MAX / 2.0;
        let est = obs.estimate(q);
        // The remainder is of second order: below p Ts of the bias.
        assert!(
            (est - (d - bias)).abs() <= p * TS_MAX * bias + 1e-9 * d,
            "p = {p}: {est} vs {d} - {bias}"
        );
        assert!(bias / (a * p * v) <= 0.05 + 1e-12);
    }
    // Beyond any bound the coefficients overflow and the estimate is no number at all.
    let mut obs = DisturbanceTorqueObserver::new(1e300, 2e150, a, TS_MAX);
    obs.initialize(0.0, 0.0);
    obs.update(0.01, d);
    assert!(!obs.estimate(0.01).is_finite());
}
