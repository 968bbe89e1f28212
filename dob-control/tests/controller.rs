//! Behaviour of the complete controller on simple plants with known answers.

use dob_control::actuator::Propeller;
use dob_control::{AxisParams, Controller, ControllerParams, Measurements, Mode};

const DEG: f64 = std::f64::consts::PI / 180.0;

#[test]
fn bumpless_start_on_the_stop_commands_the_gravity_hover_value() {
    // At rest on the stop with the reference there: e = 0, q̈_des = 0, observer residual 0,
    // so τ = τ_g cos(−45°) and u1 is the propeller inverse of it (≈ 0.455, docs/design.md §3).
    // Without the lift-off ramp it is commanded at once; with it u1 rises from the stopped
    // motor at du_max: du_max·Ts after the first sample.
    let ramped = Controller::new(ControllerParams::default())
        .unwrap()
        .sample(&Measurements {
            psi_ref: -45.0 * DEG,
            phi_ref: 0.0,
            psi: -45.0 * DEG,
            phi: 0.0,
        });
    assert!((ramped.u1 - 0.25 * 1e-3).abs() < 1e-15, "{}", ramped.u1);
    let d = ControllerParams::default();
    let first = |t_u: f64| {
        Controller::new(ControllerParams {
            psi: AxisParams {
                du_max: 0.0,
                t_u,
                ..d.psi
            },
            ..d
        })
        .unwrap()
        .sample(&Measurements {
            psi_ref: -45.0 * DEG,
            phi_ref: 0.0,
            psi: -45.0 * DEG,
            phi: 0.0,
        })
    };
    let out = first(0.0);
    let want = Propeller::main(0.047, 0.089).inverse(0.071 * (45.0 * DEG).cos());
    assert!((out.u1 - want).abs() < 1e-12 && (out.u1 - 0.455).abs() < 0.002);
    // With the command low-pass the stopped motor's command moves (1 − e^{−Ts/T_u}) of
    // the way in the first sample.
    let filtered = first(d.psi.t_u).u1;
    let share = 1.0 - (-d.ts / d.psi.t_u).exp();
    assert!((filtered - share * want).abs() < 1e-12, "{filtered}");
    assert_eq!(out.e_psi, 0.0);
}

/// Ideal double integrator a q̈ = τ − d per axis, exact ZOH over one period.
fn integrate(q: &mut f64, v: &mut f64, acc: f64, ts: f64) {
    *q += *v * ts + 0.5 * acc * ts * ts;
    *v += acc * ts;
}

#[test]
fn observer_is_not_wound_up_by_long_saturation() {
    // Azimuth as an ideal inertia with a constant load d and a side motor limited to
    // ±0.15 MU, no motor lag: a 90° raw step keeps u2 saturated for seconds. Fed with the
    // applied torque, τ̂_dis must still converge to d while saturated, and the approach must
    // not overshoot by more than the linear loop's own response.
    let d = ControllerParams::default();
    let p = ControllerParams {
        phi: AxisParams {
            t_motor: 0.0,
            t_u: 0.0,
            w_ref: 0.0,
            c_ff: 0.0,
            l1: 25.0,
            l2: 10.0,
            ..d.phi
        },
        u2_min: -0.15,
        u2_max: 0.15,
        k_r_ff: 0.0,
        ..d
    };
    let (a, load) = (0.002, 0.0115);
    let mut c = Controller::new(p).unwrap();
    let (mut q, mut v) = (0.0, 0.0);
    let (mut saturated_for, mut checked, mut peak) = (0usize, 0usize, 0.0_f64);
    for k in 0..30_000 {
        let out = c.sample(&Measurements {
            psi_ref: 0.0,
            phi_ref: 90.0 * DEG,
            psi: 0.0,
            phi: q,
        });
        if out.u2.abs() >= 0.15 {
            saturated_for += 1;
            // Double observer pole −5 (l1 = 25, l2 = 10): the estimate's residual
            // (1 + 5t)e^{−5t} is 1.7 % of d at 1.2 s.
            if k > 1200 {
                checked += 1;
                assert!(
                    (out.tau_dis_hat_phi - load).abs() < 0.05 * load,
                    "t={}: {}",
                    k as f64 * 1e-3,
                    out.tau_dis_hat_phi
                );
            }
        }
        peak = peak.max(q);
        integrate(&mut q, &mut v, (out.tau_phi - load) / a, p.ts);
    }
    assert!(
        saturated_for > 2000,
        "the test must actually saturate ({saturated_for} samples)"
    );
    // Saturated for ≈ 2.4 s: the convergence check must have seen a good part of it.
    assert!(
        checked > 500,
        "only {checked} saturated samples after 1.2 s were checked"
    );
    assert!(
        peak < 95.0 * DEG,
        "overshoot after saturation: {}°",
        peak / DEG
    );
    assert!((q - 90.0 * DEG).abs() < 0.01 * DEG);
}

#[test]
fn dob_rejects_a_constant_load_that_pd_leaves_as_offset() {
    // Same inertia, small step within the actuator range: dob reaches zero error, pd stops
    // at the offset d / (a k k1) predicted by its stiffness.
    let d = ControllerParams::default();
    let base = ControllerParams {
        phi: AxisParams {
            t_motor: 0.0,
            c_ff: 0.0,
            ..d.phi
        },
        k_r_ff: 0.0,
        ..d
    };
    let (a, load) = (0.002, 0.003);
    for mode in [Mode::Dob, Mode::Pd] {
        let p = ControllerParams { mode, ..base };
        let mut c = Controller::new(p).unwrap();
        let (mut q, mut v) = (0.0, 0.0);
        for _ in 0..20_000 {
            let out = c.sample(&Measurements {
                psi_ref: 0.0,
                phi_ref: 10.0 * DEG,
                psi: 0.0,
                phi: q,
            });
            integrate(&mut q, &mut v, (out.tau_phi - load) / a, p.ts);
        }
        let err = q - 10.0 * DEG;
        match mode {
            Mode::Dob => assert!(err.abs() < 1e-5, "dob error {err}"),
            _ => {
                let want = -load / (a * p.phi.k * p.phi.k1);
                assert!(
                    (err - want).abs() < 1e-3 * want.abs(),
                    "pd error {err} vs {want}"
                );
            }
        }
    }
}

#[test]
fn state_round_trip_is_bit_identical_and_reset_restarts() {
    let mut c = Controller::new(ControllerParams::default()).unwrap();
    let m = |k: usize| Measurements {
        psi_ref: -20.0 * DEG,
        phi_ref: 45.0 * DEG,
        psi: -45.0 * DEG + 1e-4 * k as f64,
        phi: 2e-4 * k as f64,
    };
    let first: Vec<_> = (0..50).map(|k| c.sample(&m(k))).collect();
    let saved = c.state_vector();
    let a: Vec<_> = (50..300).map(|k| c.sample(&m(k))).collect();
    c.set_state_vector(&saved).unwrap();
    let b: Vec<_> = (50..300).map(|k| c.sample(&m(k))).collect();
    assert_eq!(a, b);
    c.reset();
    let again: Vec<_> = (0..50).map(|k| c.sample(&m(k))).collect();
    assert_eq!(first, again);
}

/// Runs `m(k)` for k in 0..`until` on a controller with `p`, saves its state at `save_at` and
/// restores it into a fresh controller, which must then produce the same outputs bit for bit.
/// The fresh controller holds default values in every entry `set_state_vector` might skip.
#[track_caller]
fn assert_round_trip(
    p: ControllerParams,
    m: impl Fn(usize) -> Measurements,
    save_at: usize,
    until: usize,
) {
    let mut c = Controller::new(p).unwrap();
    for k in 0..save_at {
        c.sample(&m(k));
    }
    let saved = c.state_vector();
    let a: Vec<_> = (save_at..until).map(|k| c.sample(&m(k))).collect();
    let mut restored = Controller::new(p).unwrap();
    restored.set_state_vector(&saved).unwrap();
    let b: Vec<_> = (save_at..until).map(|k| restored.sample(&m(k))).collect();
    assert_eq!(a, b);
    assert_eq!(restored.state_vector(), c.state_vector());
}

#[test]
fn state_round_trip_mid_rest_and_with_a_pid_integral() {
    // Azimuth held 0.5° short of its reference (t_rest = 0.2 s) for 0.4 s, saved at 0.3 s
    // while at rest, then moving: the rest counter decides whether the Coulomb term is
    // integrated, and the breakaway restores the observer snapshot taken before the rest.
    let d = ControllerParams::default();
    assert_round_trip(
        d,
        |k| Measurements {
            psi_ref: 0.0,
            phi_ref: 0.0,
            psi: 0.0,
            phi: -0.5 * DEG
                + if k < 400 {
                    0.0
                } else {
                    1e-4 * (k - 399) as f64
                },
        },
        300,
        600,
    );
    // PID with a tracking error on both axes: the integral drives the output.
    assert_round_trip(
        ControllerParams {
            mode: Mode::Pid,
            ..d
        },
        |k| Measurements {
            psi_ref: -20.0 * DEG,
            phi_ref: 45.0 * DEG,
            psi: -40.0 * DEG + 1e-4 * k as f64,
            phi: 2e-4 * k as f64,
        },
        200,
        400,
    );
}

#[test]
fn bad_state_and_params_are_rejected_with_names() {
    let mut c = Controller::new(ControllerParams::default()).unwrap();
    let mut s = c.state_vector();
    assert!(
        c.set_state_vector(&s[1..])
            .unwrap_err()
            .contains("expected")
    );
    s[5] = f64::NAN;
    assert!(c.set_state_vector(&s).unwrap_err().contains("value 5"));
    s[5] = 0.0;
    s[0] = 99.0;
    assert!(c.set_state_vector(&s).unwrap_err().contains("version"));
    let bad = ControllerParams {
        ts: -1e-3,
        ..ControllerParams::default()
    };
    assert_eq!(Controller::new(bad).unwrap_err().name, "Ts");
}

#[test]
fn stiction_escape_grows_the_push_at_rest_and_releases_it_at_breakaway() {
    // Azimuth held by stiction 0.5° short of its reference (measurement constant), no
    // reaction. At rest a DOB integrates what does not move the body through the lag its
    // motor model shows, 2 T + 2/l2 with T = T_c once the command is lag-compensated: alone
    // it integrates a k k1 e (here 1.3e-4 N·m per 0.3 s); with rest detection the Coulomb
    // term C is integrated too, so the push grows by several C within 1.5 s.
    let d = ControllerParams::default();
    let q = -0.5 * DEG;
    let push_after = |t_rest: f64| {
        let p = ControllerParams {
            phi: AxisParams { t_rest, ..d.phi },
            k_r_ff: 0.0,
            ..d
        };
        let mut c = Controller::new(p).unwrap();
        let m = Measurements {
            psi_ref: 0.0,
            phi_ref: 0.0,
            psi: 0.0,
            phi: q,
        };
        let first = c.sample(&m).tau_dis_hat_phi;
        let mut last = first;
        for _ in 0..1500 {
            last = c.sample(&m).tau_dis_hat_phi;
        }
        (last - first, c)
    };
    let a = d.phi;
    let lag = 2.0 * a.tc + 2.0 / a.l2;
    let pd_rate = a.a_n * a.k * a.k1 * q.abs() / lag;
    let (without, _) = push_after(0.0);
    let (with, mut c) = push_after(0.2);
    assert!(
        (without / (pd_rate * 1.5) - 1.0).abs() < 0.3,
        "without rest detection: {without} vs {}",
        pd_rate * 1.5
    );
    assert!(with - without > 2.0 * a.c_ff, "with rest detection: {with}");
    // Breakaway (the measurement changes): the estimate falls back to its value before the
    // rest, the built-up push is released.
    let moved = c.sample(&Measurements {
        psi_ref: 0.0,
        phi_ref: 0.0,
        psi: 0.0,
        phi: q + 0.1 * DEG,
    });
    let coulomb = moved.tau_dis_hat_phi;
    assert!(coulomb.abs() <= 0.001 + 1e-9, "after breakaway: {coulomb}");
}

/// Open loop: the body held on the lower stop (ψ = −45°, φ = 0) while the references ask for
/// ψ = +10° (u1 climbs to its limit) and φ = +2° (u2 answers the small error in proportion).
/// `change` is applied before sample `at`.
fn held_run(
    mode: Mode,
    at: usize,
    change: impl Fn(&mut Controller) -> Result<(), dob_control::ParamError>,
) -> Vec<(f64, f64)> {
    let d = ControllerParams::default();
    let mut c = Controller::new(ControllerParams { mode, ..d }).unwrap();
    let m = Measurements {
        psi_ref: 10.0 * DEG,
        phi_ref: 2.0 * DEG,
        psi: -45.0 * DEG,
        phi: 0.0,
    };
    (0..2 * at)
        .map(|k| {
            if k == at {
                change(&mut c).unwrap();
            }
            let out = c.sample(&m);
            (out.u1, out.u2)
        })
        .collect()
}

#[test]
fn retuning_keeps_the_state_and_acts_from_the_next_sample() {
    let d = ControllerParams::default();
    let at = 1500;
    for mode in [Mode::Dob, Mode::Pd, Mode::Pid] {
        let plain = held_run(mode, at, |_| Ok(()));
        // The same values again: nothing may move (the state is carried over exactly).
        let same = held_run(mode, at, |c| {
            let p = *c.params();
            c.retune(p)
        });
        assert_eq!(
            plain, same,
            "{mode:?}: retuning to the same values moved the commands"
        );
        // A lower limit binds from the very next sample, through the ramp and the low-pass.
        {
            assert!(
                plain[at].0 > 0.25,
                "{mode:?}: u1 {} does not climb",
                plain[at].0
            );
            let limited = held_run(mode, at, |c| {
                c.retune(ControllerParams {
                    u1_max: 0.2,
                    mode,
                    ..*c.params()
                })
            });
            assert_eq!(
                plain[..at],
                limited[..at],
                "{mode:?}: changed before the retune"
            );
            assert!(
                limited[at..].iter().all(|&(u1, _)| u1 <= 0.2),
                "{mode:?}: u1 above the new limit after the retune"
            );
        }
        // A new azimuth gain: the same up to the change, a different u2 after it.
        let gained = held_run(mode, at, |c| {
            let p = *c.params();
            c.retune(ControllerParams {
                phi: AxisParams {
                    k: 2.0 * p.phi.k,
                    kp: 2.0 * p.phi.kp,
                    ..p.phi
                },
                ..p
            })
        });
        assert_eq!(plain[..at], gained[..at]);
        let moved = (plain[at + 1].1 - gained[at + 1].1).abs();
        assert!(moved > 1e-3, "{mode:?}: the gain moved u2 by {moved} only");
    }
    // What defines the state cannot change, and a bad value leaves the controller as it was.
    let mut c = Controller::new(d).unwrap();
    let e = c.retune(ControllerParams { ts: 2e-3, ..d }).unwrap_err();
    assert_eq!(e.name, "Ts");
    let e = c
        .retune(ControllerParams {
            mode: Mode::Pd,
            ..d
        })
        .unwrap_err();
    assert_eq!(e.name, "mode");
    let bad = held_run(Mode::Dob, at, |c| {
        let p = *c.params();
        let e = c
            .retune(ControllerParams {
                psi: AxisParams { k: -1.0, ..p.psi },
                ..p
            })
            .unwrap_err();
        assert_eq!(e.name, "k_psi");
        Ok(())
    });
    assert_eq!(bad, held_run(Mode::Dob, at, |_| Ok(())));
}
