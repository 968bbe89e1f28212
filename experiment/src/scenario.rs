//! The experiments' timing and sources, and the paper's scenario as the built-in default.

pub use cosim::signal::{Interpolation, InterpolationRule, Signal, SignalError, Source};

/// Stop time, communication step and sources of one experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The scenario's name (metrics.json's `scenario`).
    pub name: String,
    /// \[s\]
    pub stop_time: f64,
    /// The communication step \[s\].
    pub step: f64,
    /// The references and disturbances the master computes.
    pub sources: Vec<Source>,
}

/// Length of one reference step in the paper scenario \[s\].
pub const PAPER_SEGMENT_S: f64 = 15.0;

fn deg(values: &[f64]) -> Vec<f64> {
    values.iter().map(|v| v.to_radians()).collect()
}

fn table(times: &[f64], values: Vec<f64>) -> Signal {
    Signal::new(times.to_vec(), values).expect("built-in table is well formed")
}

/// The paper-style experiment: from rest on the lower stop (ψ = −45°, φ = 0) the
/// references step simultaneously every 15 s, ψ_ref −20° → 10° → −30° → 0° and
/// φ_ref 45° → −45° → 20° → 0°, with step disturbance torques d_ψ = 0.01 N·m from
/// 37 s and d_φ = 0.005 N·m from 52 s; 60 s at a 1 ms communication step.
pub fn paper() -> Scenario {
    let steps = [0.0, 15.0, 30.0, 45.0];
    Scenario {
        name: "paper".into(),
        stop_time: 60.0,
        step: 1e-3,
        sources: vec![
            Source {
                name: "psi_ref".into(),
                signal: table(&steps, deg(&[-20.0, 10.0, -30.0, 0.0])),
                targets: vec!["controller.psi_ref".into()],
                rule: InterpolationRule::Given,
            },
            Source {
                name: "phi_ref".into(),
                signal: table(&steps, deg(&[45.0, -45.0, 20.0, 0.0])),
                targets: vec!["controller.phi_ref".into()],
                rule: InterpolationRule::Given,
            },
            Source {
                name: "d_psi".into(),
                signal: table(&[0.0, 37.0], vec![0.0, 0.01]),
                targets: vec!["plant.d_psi".into()],
                rule: InterpolationRule::Given,
            },
            Source {
                name: "d_phi".into(),
                signal: table(&[0.0, 52.0], vec![0.0, 0.005]),
                targets: vec!["plant.d_phi".into()],
                rule: InterpolationRule::Given,
            },
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_scenario_matches_the_issue() {
        let s = paper();
        assert_eq!(s.stop_time, 60.0);
        assert_eq!(s.step, 1e-3);
        let get = |n: &str| s.sources.iter().find(|x| x.name == n).unwrap();
        let psi = &get("psi_ref").signal;
        let phi = &get("phi_ref").signal;
        let d = std::f64::consts::PI / 180.0;
        for (t, want_psi, want_phi) in [
            (0.0, -20.0, 45.0),
            (14.9, -20.0, 45.0),
            (15.0, 10.0, -45.0),
            (31.0, -30.0, 20.0),
            (59.9, 0.0, 0.0),
        ] {
            assert!(
                (psi.value(t) - want_psi * d).abs() < 1e-15,
                "psi_ref at {t}"
            );
            assert!(
                (phi.value(t) - want_phi * d).abs() < 1e-15,
                "phi_ref at {t}"
            );
        }
        assert_eq!(get("d_psi").signal.value(36.999), 0.0);
        assert_eq!(get("d_psi").signal.value(37.0), 0.01);
        assert_eq!(get("d_phi").signal.value(51.999), 0.0);
        assert_eq!(get("d_phi").signal.value(52.0), 0.005);
        assert_eq!(get("d_phi").targets, vec!["plant.d_phi".to_string()]);
    }
}
