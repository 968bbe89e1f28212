//! Closed loop with the plant physics: the paper's simultaneous reference steps.
//!
//! Plant at rest on the lower stop; ψ_ref −45° → −20° → 10° → −30° → 0° and φ_ref 0° → 45°
//! → −45° → 20° → 0°, 15 s each, 1 ms sampling. Per segment (one reference change to the
//! next, DESIGN §5): steady-state error = mean |q − r| over its last second as % of the step,
//! overshoot = largest excursion beyond the new reference as % of the step.

use fmu_controller::{Controller, ControllerParams, Measurements, Mode};
use fmu_plant::{Params, Plant};

const PSI_REF: [f64; 5] = [-45.0, -20.0, 10.0, -30.0, 0.0];
const PHI_REF: [f64; 5] = [0.0, 45.0, -45.0, 20.0, 0.0];
const SEGMENT: usize = 15_000;
const TS: f64 = 1e-3;

/// Per-axis figures of the four step segments.
#[derive(Debug)]
struct Run {
    sse_psi: [f64; 4],
    sse_phi: [f64; 4],
    os_psi: [f64; 4],
    os_phi: [f64; 4],
    psi_range: (f64, f64),
}

impl Run {
    fn worst_sse(&self) -> (f64, f64) {
        let max = |a: &[f64; 4]| a.iter().copied().fold(0.0, f64::max);
        (max(&self.sse_psi), max(&self.sse_phi))
    }
}

fn run(p: ControllerParams) -> Run {
    let mut c = Controller::new(p).unwrap();
    let mut plant = Plant::new(Params::default());
    let mut r = Run {
        sse_psi: [0.0; 4],
        sse_phi: [0.0; 4],
        os_psi: [0.0; 4],
        os_phi: [0.0; 4],
        psi_range: (f64::MAX, f64::MIN),
    };
    let mut t = 0.0;
    for seg in 0..5 {
        let (rs, rf) = (PSI_REF[seg].to_radians(), PHI_REF[seg].to_radians());
        let (mut es, mut ef) = (0.0, 0.0);
        for i in 0..SEGMENT {
            let y = plant.outputs();
            r.psi_range = (r.psi_range.0.min(y.psi), r.psi_range.1.max(y.psi));
            let out = c.sample(&Measurements {
                psi_ref: rs,
                phi_ref: rf,
                psi: y.psi,
                phi: y.phi,
            });
            assert!(out.u1.is_finite() && out.u2.is_finite());
            if seg > 0 {
                let j = seg - 1;
                let ds = rs - PSI_REF[j].to_radians();
                let df = rf - PHI_REF[j].to_radians();
                r.os_psi[j] = r.os_psi[j].max((y.psi - rs) * ds.signum() / ds.abs() * 100.0);
                r.os_phi[j] = r.os_phi[j].max((y.phi - rf) * df.signum() / df.abs() * 100.0);
                if i >= SEGMENT - 1000 {
                    es += (y.psi - rs).abs() / ds.abs();
                    ef += (y.phi - rf).abs() / df.abs();
                }
            }
            plant.inputs.u1 = out.u1;
            plant.inputs.u2 = out.u2;
            plant.step(t, TS).unwrap();
            t = (seg * SEGMENT + i + 1) as f64 * TS;
        }
        if seg > 0 {
            r.sse_psi[seg - 1] = es / 1000.0 * 100.0;
            r.sse_phi[seg - 1] = ef / 1000.0 * 100.0;
        }
    }
    println!("{r:?}");
    r
}

#[test]
fn default_dob_settles_every_segment_and_pd_shows_gravity_offset() {
    let dob = run(ControllerParams::default());
    for j in 0..4 {
        assert!(
            dob.sse_psi[j] <= 1.5 && dob.sse_phi[j] <= 1.5,
            "segment {}: {dob:?}",
            j + 1
        );
        assert!(
            dob.os_psi[j] <= 15.0 && dob.os_phi[j] <= 25.0,
            "segment {}: {dob:?}",
            j + 1
        );
    }
    // No violent lift-off: the first elevation step stays well below the upper stop.
    assert!(
        dob.os_psi[0] < 10.0 && dob.psi_range.1 < 10f64.to_radians() + 0.1,
        "{dob:?}"
    );

    let pd = run(ControllerParams {
        mode: Mode::Pd,
        ..ControllerParams::default()
    });
    // PD alone leaves the gravity torque τ_g cos ψ to its stiffness a k k1: an offset of
    // tens of percent (it does not even lift off in the first segment).
    let (pd_psi, _) = pd.worst_sse();
    assert!(
        pd_psi > 20.0 && pd_psi > 10.0 * dob.worst_sse().0,
        "pd {pd:?}"
    );
}

#[test]
fn pid_baseline_and_paper_preset() {
    let pid = run(ControllerParams {
        mode: Mode::Pid,
        ..ControllerParams::default()
    });
    // Integral action removes gravity eventually, but lift-off takes most of a segment.
    assert!(pid.sse_psi[1..].iter().all(|&e| e < 3.0), "{pid:?}");
    let paper = run(ControllerParams::paper());
    // The paper's azimuth gains are unstable with the motor lag: the azimuth never settles.
    let (_, paper_phi) = paper.worst_sse();
    assert!(paper_phi > 20.0, "{paper:?}");
}
