//! Stability margins of the linearised loops: default tuning vs the paper's preset.

use dob_control::analysis::{LoopPlant, loop_margins};
use dob_control::{AxisParams, ControllerParams, Mode};

/// docs/design.md §4 prototype: PD part only on 1/(a s² + B s) with the motor lag and one sample
/// of delay, ideal derivative (plain difference): elevation (4, 6) ≈ 26°, azimuth (5, 20) ≈ −36°, elevation
/// (3, 4) ≈ 47°, azimuth (2, 3) ≈ 49°.
#[test]
fn pd_only_margins_match_the_design_prototype() {
    let d = ControllerParams::default();
    let ideal = |a: AxisParams, k: f64, k1: f64| AxisParams {
        k,
        k1,
        t_vel: 0.0,
        v_obs: 0.0,
        tc: 0.0,
        ..a
    };
    let cases = [
        (ideal(d.psi, 4.0, 6.0), LoopPlant::elevation(), 26.0),
        (ideal(d.phi, 5.0, 20.0), LoopPlant::azimuth(), -36.0),
        (ideal(d.psi, 3.0, 4.0), LoopPlant::elevation(), 47.0),
        (ideal(d.phi, 2.0, 3.0), LoopPlant::azimuth(), 49.0),
    ];
    for (axis, plant, want) in cases {
        let m = loop_margins(&axis, Mode::Pd, 1e-3, &plant);
        assert!(
            (m.phase_margin_deg - want).abs() < 1.5,
            "k={} k1={}: {} vs {want}",
            axis.k,
            axis.k1,
            m.phase_margin_deg
        );
        assert_eq!(
            m.spectral_radius < 1.0,
            want > 0.0,
            "stability must agree with the margin sign"
        );
    }
}

#[test]
fn default_tuning_has_at_least_40_degrees_in_every_mode() {
    let d = ControllerParams::default();
    for mode in [Mode::Dob, Mode::Pd, Mode::Pid] {
        for (axis, plant) in [
            (d.psi, LoopPlant::elevation()),
            (d.phi, LoopPlant::azimuth()),
        ] {
            let m = loop_margins(&axis, mode, d.ts, &plant);
            // PM and GM start at +∞ (crossover NaN) when no crossover is found: a loop whose
            // gain never crosses 1, or whose phase never crosses −180°, would pass the bounds.
            assert!(
                m.crossover_rad_s.is_finite() && m.crossover_rad_s > 0.0,
                "{mode:?}: no gain crossover {m:?}"
            );
            assert!(
                m.gain_margin_db.is_finite(),
                "{mode:?}: no phase crossover {m:?}"
            );
            assert!(
                m.phase_margin_deg >= 40.0,
                "{mode:?}: PM {}",
                m.phase_margin_deg
            );
            assert!(m.gain_margin_db >= 6.0, "{mode:?}: GM {}", m.gain_margin_db);
            assert!(m.spectral_radius < 1.0);
        }
    }
}

#[test]
fn default_dob_stays_stable_off_level_flight() {
    // Elevation at ±45°: gravity stiffness κ = −τ_g sin ψ0 (statically unstable above
    // level flight), matched by the gravity feed-forward's slope. The loop must stay stable
    // with a usable margin over the whole range.
    let d = ControllerParams::default();
    for psi0 in [-45f64.to_radians(), 45f64.to_radians()] {
        let kappa = -0.071 * psi0.sin();
        let with_ff = LoopPlant {
            stiffness: kappa,
            known_stiffness: kappa,
            ..LoopPlant::elevation()
        };
        let m = loop_margins(&d.psi, Mode::Dob, d.ts, &with_ff);
        assert!(
            m.spectral_radius < 1.0 && m.phase_margin_deg > 25.0,
            "psi0 {psi0}: {m:?}"
        );
        // The margins must come from real crossovers, not their +∞ start values. Above level
        // flight the plant is unstable and the loop only conditionally stable: its gain
        // margin is a reduction margin (< 0 dB), so only its distance from 0 dB is bounded.
        assert!(
            m.crossover_rad_s.is_finite() && m.crossover_rad_s > 0.0,
            "psi0 {psi0}: no gain crossover {m:?}"
        );
        assert!(
            m.gain_margin_db.is_finite() && m.gain_margin_db.abs() > 3.0,
            "psi0 {psi0}: {m:?}"
        );
    }
}

#[test]
fn paper_preset_is_lightly_damped_in_elevation_and_unstable_in_azimuth() {
    let p = ControllerParams::paper();
    let el = loop_margins(&p.psi, Mode::Dob, p.ts, &LoopPlant::elevation());
    let az = loop_margins(&p.phi, Mode::Dob, p.ts, &LoopPlant::azimuth());
    assert!(
        el.spectral_radius < 1.0 && el.phase_margin_deg < 30.0,
        "{el:?}"
    );
    assert!(
        az.spectral_radius > 1.0 && az.phase_margin_deg < 0.0,
        "{az:?}"
    );
}

#[test]
fn fast_observer_needs_the_motor_model() {
    // With a fast observer (double pole −20) fed prop(u_sat) (the paper's input) the loop is
    // unstable: the observer tries to cancel the motor lag as a disturbance.
    let d = ControllerParams::default();
    for (axis, plant) in [
        (d.psi, LoopPlant::elevation()),
        (d.phi, LoopPlant::azimuth()),
    ] {
        let m = loop_margins(
            &AxisParams {
                t_motor: 0.0,
                l1: 400.0,
                l2: 40.0,
                ..axis
            },
            Mode::Dob,
            d.ts,
            &plant,
        );
        assert!(m.spectral_radius > 1.0, "{m:?}");
    }
}
