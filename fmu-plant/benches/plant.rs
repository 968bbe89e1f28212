//! Cost of the plant: one derivative evaluation, and one 1 ms co-simulation step called
//! directly in Rust and through the exported FMI 2.0 C functions (the same code an importer
//! runs, minus the dynamic-library call). The difference is what the FMI layer adds.

use std::ffi::c_void;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fmu_export::abi::*;
use fmu_plant::fmi::__fmi2_exports as fmi;
use fmu_plant::fmi::md;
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
    let plant = flying(solver_step);
    let tag = format!("solver_step={solver_step}");
    let mut direct = plant.clone();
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
    let (vr_u, u) = ([md::vr::U1, md::vr::U2], [0.62, 0.25]);
    let vr_y = [md::vr::PSI, md::vr::PHI];
    let mut y = [0.0; 2];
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
        let vr_h = md::vr::SOLVER_STEP;
        assert_eq!(fmi::fmi2SetReal(inst, &vr_h, 1, &solver_step), fmi2OK);
        assert_eq!(fmi::fmi2EnterInitializationMode(inst), fmi2OK);
        assert_eq!(fmi::fmi2ExitInitializationMode(inst), fmi2OK);
        let mut t = 0.0;
        let mut step = || {
            // one communication step as a master does it: inputs in, step, outputs out
            assert_eq!(fmi::fmi2SetReal(inst, vr_u.as_ptr(), 2, u.as_ptr()), fmi2OK);
            assert_eq!(fmi::fmi2DoStep(inst, t, 1e-3, 1), fmi2OK);
            assert_eq!(
                fmi::fmi2GetReal(inst, vr_y.as_ptr(), 2, y.as_mut_ptr()),
                fmi2OK
            );
            t += 1e-3;
        };
        for _ in 0..2000 {
            step();
        }
        c.bench_function(&format!("plant/cs_step_1ms/{tag}/fmi_c_abi"), |b| {
            b.iter(&mut step)
        });
        fmi::fmi2FreeInstance(inst);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
