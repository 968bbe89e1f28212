//! Cost of one controller sample (Ts = 1 ms), called directly in Rust and through the exported
//! FMI 2.0 C functions as a master does it (inputs in, one step, outputs out).

use std::ffi::c_void;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu_controller::fmi::__fmi2_exports as fmi;
use fmu_controller::fmi::md;
use fmu_controller::{Controller, ControllerParams, Measurements};
use fmu_export::abi::*;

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

    let cb = fmi2CallbackFunctions {
        // SAFETY: the C shim has the fmi2CallbackLogger signature; only the pointer type differs.
        logger: Some(unsafe {
            std::mem::transmute::<
                *const c_void,
                unsafe extern "C" fn(
                    *mut c_void,
                    fmi2String,
                    fmi2Status,
                    fmi2String,
                    fmi2String,
                    ...
                ),
            >(fmi_sys::fmi2::logger::callback_logger_handler as *const c_void)
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(md::GUID).unwrap();
    let vr_in = [md::vr::PSI_REF, md::vr::PHI_REF, md::vr::PSI, md::vr::PHI];
    let vr_out = [md::vr::U1, md::vr::U2];
    let mut out = [0.0; 2];
    // SAFETY: valid arguments throughout; the instance is freed at the end.
    unsafe {
        let inst = fmi::fmi2Instantiate(
            c"bench".as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!inst.is_null());
        assert_eq!(fmi::fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi::fmi2EnterInitializationMode(inst), fmi2OK);
        assert_eq!(fmi::fmi2ExitInitializationMode(inst), fmi2OK);
        let (mut t, mut k) = (0.0, 0u64);
        c.bench_function("controller/sample/fmi_c_abi", |b| {
            b.iter(|| {
                let inputs = [-0.35, 0.8, -0.7 + 1e-6 * (k % 1000) as f64, 0.0];
                k += 1;
                assert_eq!(
                    fmi::fmi2SetReal(inst, vr_in.as_ptr(), 4, inputs.as_ptr()),
                    fmi2OK
                );
                assert_eq!(fmi::fmi2DoStep(inst, t, 1e-3, 1), fmi2OK);
                assert_eq!(
                    fmi::fmi2GetReal(inst, vr_out.as_ptr(), 2, out.as_mut_ptr()),
                    fmi2OK
                );
                black_box(out);
                t += 1e-3;
            })
        });
        fmi::fmi2FreeInstance(inst);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
