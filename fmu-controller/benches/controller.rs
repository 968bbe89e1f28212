//! Cost of one controller sample (Ts = 1 ms), called directly in Rust and through the FMI 2.0
//! C entry points as a master does it (inputs in, one step, outputs out).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu_controller::fmi::{DOBController, md::vr};
use fmu_controller::{Controller, ControllerParams, Measurements};
use fmu_export::harness::Session;

fn bench(c: &mut Criterion) {
    let mut law = Controller::new(ControllerParams::default()).unwrap();
    let mut k = 0u64;
    let mut m = Measurements {
        psi_ref: -0.35,
        phi_ref: 0.8,
        psi: -0.7,
        phi: 0.0,
    };
    c.bench_function("controller/sample/direct", |b| {
        b.iter(|| {
            m.psi = -0.7 + 1e-6 * (k % 1000) as f64;
            k += 1;
            let o = law.sample(black_box(&m));
            black_box((o.u1, o.u2));
        })
    });

    let mut s = Session::<DOBController>::co_simulation(logger(), &[]);
    let vr_in = [vr::PSI_REF, vr::PHI_REF, vr::PSI, vr::PHI];
    let (vr_out, mut out, mut k) = ([vr::U1, vr::U2], [0.0; 2], 0u64);
    c.bench_function("controller/sample/fmi_c_abi", |b| {
        b.iter(|| {
            let inputs = [-0.35, 0.8, -0.7 + 1e-6 * (k % 1000) as f64, 0.0];
            k += 1;
            s.exchange(&vr_in, &inputs, 1e-3, &vr_out, black_box(&mut out));
        })
    });
}

/// The variadic logger of the standard's C shim (from `fmi-sys`).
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
