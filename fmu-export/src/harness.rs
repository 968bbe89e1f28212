//! Drives one instance through the C entry points in-process, for benchmarks and tests of the
//! models: the same checked code path an importer reaches through the exported symbols.

use std::ffi::CString;

use crate::fmi2::abi::*;
use crate::fmi2::entry;
use crate::model::Model;

/// A Co-Simulation instance of `M`, initialised, freed on drop. Every call asserts `fmi2OK`.
pub struct Session<M: Model> {
    c: fmi2Component,
    t: f64,
    _model: std::marker::PhantomData<M>,
}

impl<M: Model> Session<M> {
    /// Instantiates with `logger`, sets `params` (value reference, value) before
    /// initialization, and initialises at t = 0.
    pub fn co_simulation(logger: fmi2CallbackLogger, params: &[(u32, f64)]) -> Self {
        let cb = fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = CString::new(M::DESCRIPTION.guid).expect("GUID without NUL");
        // SAFETY: valid strings and callbacks for the duration of each call; the component is
        // used by this session only and freed in `drop`.
        unsafe {
            let c = entry::instantiate::<M>(
                c"session".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0,
            );
            assert!(!c.is_null(), "instantiation failed");
            assert_eq!(entry::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            for &(vr, v) in params {
                assert_eq!(
                    entry::set_real::<M>(c, &vr, 1, &v),
                    fmi2OK,
                    "parameter {vr}"
                );
            }
            assert_eq!(entry::enter_initialization_mode::<M>(c), fmi2OK);
            assert_eq!(entry::exit_initialization_mode::<M>(c), fmi2OK);
            Session {
                c,
                t: 0.0,
                _model: std::marker::PhantomData,
            }
        }
    }

    /// One communication step as a master does it: inputs in, step of `h`, outputs out.
    pub fn exchange(
        &mut self,
        vr_in: &[u32],
        inputs: &[f64],
        h: f64,
        vr_out: &[u32],
        out: &mut [f64],
    ) {
        assert_eq!((vr_in.len(), vr_out.len()), (inputs.len(), out.len()));
        // SAFETY: live component; arrays of the lengths passed.
        unsafe {
            assert_eq!(
                entry::set_real::<M>(self.c, vr_in.as_ptr(), vr_in.len(), inputs.as_ptr()),
                fmi2OK
            );
            assert_eq!(entry::do_step::<M>(self.c, self.t, h, 1), fmi2OK);
            assert_eq!(
                entry::get_real::<M>(self.c, vr_out.as_ptr(), vr_out.len(), out.as_mut_ptr()),
                fmi2OK
            );
        }
        self.t += h;
    }
}

impl<M: Model> Drop for Session<M> {
    fn drop(&mut self) {
        // SAFETY: the component came from `instantiate` and is freed once.
        unsafe { entry::free_instance::<M>(self.c) }
    }
}
