//! The closed loop as plain Rust over `ce150_physics::Plant` and `dob_control::Controller`,
//! without FMI: the physical limit of this design, for the master benchmark and for the test
//! that the FMUs in the master reproduce it step for step. Shared by `benches/master.rs` and
//! `tests/generic.rs`, so the master's own dependencies need neither model crate.

use anyhow::{Result, anyhow, bail};
use ce150_physics::{Inputs, Outputs, Params, Plant};
use cosim::results::Trace;
use cosim::system::StepPlan;
use dob_control::{ControlOutput, Controller, ControllerParams, Measurements};
use experiment::scenario::{Scenario, Signal};
use hil_runner::bench::COLUMNS;
use std::time::Instant;

fn signal<'a>(sc: &'a Scenario, name: &str) -> Result<&'a Signal> {
    sc.sources
        .iter()
        .find(|s| s.name == name)
        .map(|s| &s.signal)
        .ok_or_else(|| anyhow!("the scenario has no source '{name}'"))
}

/// The closed loop as plain Rust, with the FMUs' timing: the controller samples at t_i
/// from ψ(t_i), φ(t_i) and the references at t_i, the plant then integrates
/// [t_i, t_i + h] with that command held and the disturbances of t_i. Returns the trace
/// and the wall time of construction, stepping and recording.
pub fn direct_loop(sc: &Scenario, stop: f64, h: f64) -> Result<(Trace, f64)> {
    let (psi_ref, phi_ref) = (signal(sc, "psi_ref")?, signal(sc, "phi_ref")?);
    let (d_psi, d_phi) = (signal(sc, "d_psi")?, signal(sc, "d_phi")?);
    let n = StepPlan::new(0.0, stop, h).whole;
    let names: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
    let started = Instant::now();
    let mut plant = Plant::new(Params::default());
    let mut ctrl = Controller::new(ControllerParams::default())
        .map_err(|e| anyhow!("controller parameters: {e}"))?;
    let samples = (h / ctrl.params().ts).round();
    if samples < 1.0 || (samples * ctrl.params().ts - h).abs() > 1e-9 * h {
        bail!(
            "step {h} s is not a whole multiple of the controller period {} s",
            ctrl.params().ts
        );
    }
    let measure = |t: f64, y: &Outputs| Measurements {
        psi_ref: psi_ref.value(t),
        phi_ref: phi_ref.value(t),
        psi: y.psi,
        phi: y.phi,
    };
    let mut trace = Trace::new(&names);
    let mut y = plant.outputs();
    // At t0 the controller FMU shows what its first sample will command.
    let first = ctrl.clone().sample(&measure(0.0, &y));
    trace.push(&[0.0, y.psi, y.phi, first.u1, first.u2])?;
    for i in 0..n {
        let t = i as f64 * h;
        let m = measure(t, &y);
        let mut c = ControlOutput::default();
        for _ in 0..samples as u64 {
            c = ctrl.sample(&m);
        }
        plant.inputs = Inputs {
            u1: c.u1,
            u2: c.u2,
            d_psi: d_psi.value(t),
            d_phi: d_phi.value(t),
        };
        plant
            .step(t, h)
            .map_err(|e| anyhow!("plant at t = {t} s: {e}"))?;
        y = plant.outputs();
        trace.push(&[(i + 1) as f64 * h, y.psi, y.phi, c.u1, c.u2])?;
    }
    Ok((trace, started.elapsed().as_secs_f64()))
}
