//! Cost of the plant: one derivative evaluation, and one 1 ms co-simulation step called
//! directly in Rust and through the FMI 2.0 C entry points (the code behind the exported
//! symbols, minus the dynamic-library call). The difference is what the FMI layer adds.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu_export::harness::Session;
use fmu_plant::fmi::{CE150Plant, md::vr};
use fmu_plant::{N_STATES, Params, Plant};

/// A climbing, turning flight: both axes slide, no stop is touched during the measurement.
fn flying(solver_step: f64) -> Plant {
    let mut p = Plant::new(Params {
        solver_step,
        ..Params::default()
    });
    p.inputs.u1 = 0.62;
    p.inputs.u2 = 0.25;
    for i in 0..2000 {
        p.step(i as f64 * 1e-3, 1e-3).unwrap();
    }
    p
}

fn bench(c: &mut Criterion) {
    let plant = flying(1e-3);
    let mut dx = [0.0; N_STATES];
    c.bench_function("plant/derivatives", |b| {
        b.iter(|| black_box(&plant).derivatives(black_box(&mut dx)))
    });
    // default internal step (1 RK4 step per 1 ms) and a 10× finer one
    for solver_step in [1e-3, 1e-4] {
        step_benches(c, solver_step);
    }
}

fn step_benches(c: &mut Criterion, solver_step: f64) {
    let tag = format!("solver_step={solver_step}");
    let mut direct = flying(solver_step);
    let mut t = 2.0;
    c.bench_function(&format!("plant/cs_step_1ms/{tag}/direct"), |b| {
        b.iter(|| {
            // the same work as a master's communication step: inputs in, step, outputs out
            direct.inputs.u1 = black_box(0.62);
            direct.inputs.u2 = black_box(0.25);
            direct.step(t, 1e-3).unwrap();
            let o = direct.outputs();
            black_box((o.psi, o.phi));
            t += 1e-3;
        })
    });

    let mut s = Session::<CE150Plant>::co_simulation(logger(), &[(vr::SOLVER_STEP, solver_step)]);
    let (vr_u, u, vr_y, mut y) = ([vr::U1, vr::U2], [0.62, 0.25], [vr::PSI, vr::PHI], [0.0; 2]);
    for _ in 0..2000 {
        s.exchange(&vr_u, &u, 1e-3, &vr_y, &mut y);
    }
    c.bench_function(&format!("plant/cs_step_1ms/{tag}/fmi_c_abi"), |b| {
        b.iter(|| s.exchange(&vr_u, &u, 1e-3, &vr_y, black_box(&mut y)))
    });
}

/// The variadic logger of the standard's C shim (from `fmi-sys`): stable Rust cannot define a
/// variadic function itself.
fn logger() -> fmu_export::abi::fmi2CallbackLogger {
    // SAFETY: the shim has the fmi2CallbackLogger signature; only the pointer type differs.
    Some(unsafe {
        std::mem::transmute::<*const (), fmu_export::abi::fmi2CallbackLoggerFn>(
            fmi_sys::fmi2::logger::callback_logger_handler as *const (),
        )
    })
}

criterion_group!(benches, bench);
criterion_main!(benches);
