//! Closed loop with the plant physics on the master's real scenario (see `scenario`): the
//! first steps start at t = 0 from rest on the lower stop, disturbance torques act from 37 s
//! (ψ) and 52 s (φ), figures follow the master's metric definitions.

mod scenario;

use ce150_physics::Params;
use dob_control::actuator::Propeller;
use dob_control::{ControllerParams, Mode};
use scenario::{Figures, figures, liftoff_phi_excursion_deg, simulate, summary};

fn run(name: &str, c: ControllerParams, plant: Params) -> (Figures, f64) {
    let tr = simulate(c, plant);
    let f = figures(&tr);
    let lift = liftoff_phi_excursion_deg(&f);
    println!(
        "{}\n{name}: azimuth swing against its first step {lift:.1}°",
        summary(name, &f)
    );
    (f, lift)
}

fn with_mode(mode: Mode) -> ControllerParams {
    ControllerParams {
        mode,
        ..ControllerParams::default()
    }
}

/// Plant a_ψ, a_φ, τ_g, B_ψ, B_φ, C_ψ, C_φ scaled by `s`; the controller keeps its nominal model.
fn mismatched(s: f64) -> Params {
    let p = Params::default();
    Params {
        a_psi: p.a_psi * s,
        a_phi: p.a_phi * s,
        tau_g: p.tau_g * s,
        B_psi: p.B_psi * s,
        B_phi: p.B_phi * s,
        C_psi: p.C_psi * s,
        C_phi: p.C_phi * s,
        ..p
    }
}

#[test]
fn default_dob_meets_the_steady_state_target_in_every_segment() {
    let (f, lift) = run("dob", ControllerParams::default(), Params::default());
    assert_eq!(f.psi.segments.len(), 4);
    assert_eq!(f.phi.segments.len(), 4);
    // First segment measured from the output at t = 0 (rest on the stop, φ = 0).
    assert!((f.psi.segments[0].from - (-45f64).to_radians()).abs() < 1e-12);
    for (axis, a) in [("psi", &f.psi), ("phi", &f.phi)] {
        for (j, s) in a.segments.iter().enumerate() {
            assert!(
                s.steady_state_error_pct <= 0.5,
                "{axis} segment {}: {:.2} %",
                j + 1,
                s.steady_state_error_pct
            );
        }
    }
    // Lift-off: no violent overshoot, no crash into the upper stop; the azimuth, kicked by
    // the main rotor's reaction, swings 4.9° against its step with the side motor's lag
    // compensated (51° without, to the −130° stop before the lift-off ramp).
    assert!(f.psi.segments[0].overshoot_pct < 20.0, "{f:?}");
    assert!(f.psi.max < 40f64.to_radians(), "{f:?}");
    assert!(lift < 10.0, "azimuth swing {lift:.1}°");
}

/// Motor strain ∫|du/dt| dt of a recorded command: the total variation Σ|u_k − u_{k−1}|.
fn strain(u: &[f64]) -> f64 {
    u.windows(2).map(|w| (w[1] - w[0]).abs()).sum()
}

#[test]
fn quantized_encoders_keep_the_targets_and_the_motor_strain_bounded() {
    let plant = Params {
        quantize: true,
        ..Params::default()
    };
    let smooth = simulate(ControllerParams::default(), Params::default());
    let counts = simulate(ControllerParams::default(), plant);
    let f = figures(&counts);
    println!("{}", summary("dob/quantized", &f));
    for (j, s) in f.psi.segments.iter().enumerate() {
        assert!(
            s.steady_state_error_pct < 1.5,
            "psi segment {}: {:.2} %",
            j + 1,
            s.steady_state_error_pct
        );
    }
    for (j, s) in f.phi.segments.iter().take(3).enumerate() {
        assert!(
            s.steady_state_error_pct < 1.5,
            "phi segment {}: {:.2} %",
            j + 1,
            s.steady_state_error_pct
        );
    }
    // Encoder counts must not turn into motor hunting: each motor's strain stays within
    // about 3× the run with exact angles (measured 2.5× and 2.3×; before the velocity and
    // command remedies 40× and 70×).
    for (name, q, e) in [
        ("u1", &counts.u1, &smooth.u1),
        ("u2", &counts.u2, &smooth.u2),
    ] {
        let (q, e) = (strain(q), strain(e));
        println!("strain {name}: quantized {q:.2}, exact {e:.2}");
        assert!(
            q < 3.5 * e,
            "{name}: strain {q:.2} vs {e:.2} with exact angles"
        );
    }
    // No overshoot blow-up in the last segment (elevation step at 45 s, d_φ at 52 s):
    // before the remedies the azimuth swung 80 % of its step.
    assert!(f.phi.segments[3].overshoot_pct < 40.0, "{f:?}");
    let lift = liftoff_phi_excursion_deg(&f);
    assert!(lift < 10.0, "azimuth swing {lift:.1}°");
    assert!(f.phi.min > -100f64.to_radians() && f.phi.max < 100f64.to_radians());
}

/// The full quantized target on the azimuth, last segment included (elevation step at 45 s,
/// d_φ at 52 s): it settles within one encoder count.
#[test]
fn quantized_azimuth_meets_the_target_in_every_segment() {
    let plant = Params {
        quantize: true,
        ..Params::default()
    };
    let (f, _) = run("dob/quantized", ControllerParams::default(), plant);
    for (j, s) in f.phi.segments.iter().enumerate() {
        assert!(
            s.steady_state_error_pct < 1.5,
            "phi segment {}: {:.2} %",
            j + 1,
            s.steady_state_error_pct
        );
    }
}

#[test]
fn pd_shows_the_gravity_offset_and_pid_runs() {
    let (dob, _) = run("dob", ControllerParams::default(), Params::default());
    let c = with_mode(Mode::Pd);
    let tr = simulate(c, Params::default());
    let pd = figures(&tr);
    println!("{}", summary("pd", &pd));
    // End of segment 1 (t = 14.999 s): the body rests on the stop (observer held, v̂ = 0) and
    // the prefiltered reference has settled at −20° (ẏ_ref = ÿ_ref = 0). The pd law is then
    // τ = a_N q̈_des = a_N k k1 (y_ref − ψ), no gravity or observer term, and u1 its
    // propeller inverse (no command low-pass outside dob; ramp long done; T_c = 0 on ψ).
    let i = 14_999;
    let p = c.psi;
    let want =
        Propeller::main(c.a1, c.b1).inverse(p.a_n * p.k * p.k1 * (-20f64.to_radians() - tr.psi[i]));
    assert!(
        (tr.psi[i] - (-45f64).to_radians()).abs() < 1e-9,
        "psi {}",
        tr.psi[i]
    );
    assert!((tr.u1[i] - want).abs() < 1e-9, "u1 {} vs {want}", tr.u1[i]);
    // PD leaves gravity τ_g cos ψ to its stiffness a k k1 = 0.0326 N·m/rad: at the first
    // target (−20°) that alone is an offset of 0.067/0.0326 rad ≫ the 25° step, so the
    // body never lifts off (error = 100 % of the step) — far above the DOB's figure.
    assert!(pd.psi.segments[0].steady_state_error_pct > 90.0, "{pd:?}");
    assert!(pd.psi.worst_sse() > 20.0 * dob.psi.worst_sse().max(0.05));
    let (pid, _) = run("pid", with_mode(Mode::Pid), Params::default());
    // Integral action removes gravity eventually: settled later segments.
    assert!(
        pid.psi.segments[1..]
            .iter()
            .all(|s| s.steady_state_error_pct < 10.0),
        "{pid:?}"
    );
    assert!(pid.phi.iae.is_finite() && pid.psi.iae.is_finite());
}

#[test]
fn dob_has_the_lowest_iae_under_plant_mismatch() {
    let plant = mismatched(1.3);
    let (dob, _) = run("dob/mismatch", ControllerParams::default(), plant.clone());
    let (pd, _) = run("pd/mismatch", with_mode(Mode::Pd), plant.clone());
    let (pid, _) = run("pid/mismatch", with_mode(Mode::Pid), plant);
    for (name, other) in [("pd", &pd), ("pid", &pid)] {
        assert!(
            dob.psi.iae < other.psi.iae,
            "psi IAE dob {} vs {name} {}",
            dob.psi.iae,
            other.psi.iae
        );
        assert!(
            dob.phi.iae < other.phi.iae,
            "phi IAE dob {} vs {name} {}",
            dob.phi.iae,
            other.phi.iae
        );
    }
}

#[test]
fn paper_preset_runs_and_its_azimuth_does_not_settle() {
    let tr = simulate(ControllerParams::paper(), Params::default());
    let paper = figures(&tr);
    println!("{}", summary("paper", &paper));
    // The paper's azimuth gains are unstable with the side motor's lag (margins test).
    assert!(paper.phi.worst_sse() > 20.0, "{paper:?}");
    // Not settling must mean a swing, not a body that never moved: the azimuth oscillates
    // about each reference (measured: stop to stop, ≈ 22 error sign changes per segment).
    assert!(
        paper.phi.max - paper.phi.min > 180f64.to_radians(),
        "{paper:?}"
    );
    for seg in 0..4 {
        let rows = seg * 15_000..(seg + 1) * 15_000;
        let e: Vec<f64> = rows.map(|i| tr.phi[i] - tr.phi_ref[i]).collect();
        let changes = e.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
        assert!(changes >= 10, "segment {}: {changes} sign changes", seg + 1);
    }
}
