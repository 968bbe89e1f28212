//! Behaviour of the exported C API on a test model: the call sequences of the standard, the
//! bad-input rules (each answered with fmi2Error/fmi2Fatal or NULL and a logged reason that
//! names the function and the variable), FMU state, and many instances in parallel.

mod common;
use common::*;
use fmu_export::abi::*;
use std::ffi::{CStr, CString, c_void};
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

fmu_export::export_fmu!(Decay);
use __fmi2_exports::*;

/// Log records captured through the standard's variadic logger (the C shim of `fmi-sys` formats
/// the message with vsnprintf, so it also proves that `%` arrives escaped).
static LOG: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());
struct Capture;
impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        LOG.lock()
            .unwrap()
            .push((r.target().to_string(), r.level(), r.args().to_string()));
    }
    fn flush(&self) {}
}

fn logs(instance: &str) -> Vec<String> {
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(t, _, _)| t == instance)
        .map(|(_, _, m)| m.clone())
        .collect()
}

/// Level of each record of `instance` containing `needle` (fmi-sys maps fmi2Error and
/// fmi2Fatal to `Error`, fmi2Warning to `Warn`, fmi2OK to `Info`).
fn levels(instance: &str, needle: &str) -> Vec<log::Level> {
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(t, _, m)| t == instance && m.contains(needle))
        .map(|(_, l, _)| *l)
        .collect()
}

fn callbacks() -> fmi2CallbackFunctions {
    static INIT: OnceLock<()> = OnceLock::new();
    INIT.get_or_init(|| {
        log::set_logger(&Capture).unwrap();
        log::set_max_level(log::LevelFilter::Trace);
    });
    fmi2CallbackFunctions {
        // SAFETY: the C shim has the fmi2CallbackLogger signature; only the pointer type differs.
        logger: Some(unsafe {
            std::mem::transmute::<
                *const c_void,
                unsafe extern "C" fn(*mut c_void, *const i8, u32, *const i8, *const i8, ...),
            >(fmi_sys::fmi2::logger::callback_logger_handler as *const c_void)
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

fn instantiate(name: &str, ty: fmi2Type, guid: &str) -> fmi2Component {
    instantiate_logging(name, ty, guid, false)
}

fn instantiate_logging(name: &str, ty: fmi2Type, guid: &str, logging_on: bool) -> fmi2Component {
    let n = CString::new(name).unwrap();
    let g = CString::new(guid).unwrap();
    let cb = callbacks();
    // SAFETY: valid strings and callbacks for the duration of the call.
    unsafe {
        fmi2Instantiate(
            n.as_ptr(),
            ty,
            g.as_ptr(),
            c"file:///tmp".as_ptr(),
            &cb,
            0,
            logging_on as fmi2Boolean,
        )
    }
}

/// Instantiated, initialised CS instance.
fn ready(name: &str) -> fmi2Component {
    let c = instantiate(name, fmi2CoSimulation, GUID);
    assert!(!c.is_null());
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 10.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
    }
    c
}

fn get(c: fmi2Component, vr: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: live instance, one value.
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut v) }, fmi2OK);
    v
}

fn set(c: fmi2Component, vr: u32, v: f64) -> fmi2Status {
    // SAFETY: live instance, one value.
    unsafe { fmi2SetReal(c, &vr, 1, &v) }
}

fn has(instance: &str, needles: &[&str]) {
    let l = logs(instance);
    assert!(
        l.iter().any(|m| needles.iter().all(|n| m.contains(n))),
        "no log of {instance} contains {needles:?}: {l:?}"
    );
}

#[test]
fn platform_and_version() {
    // SAFETY: static strings.
    unsafe {
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
    }
}

#[test]
fn cs_step_matches_the_exact_solution() {
    let c = ready("exact");
    assert_eq!(set(c, VR_U, 3.0), fmi2OK);
    let (h, k, u) = (0.01, 2.0, 3.0);
    // x' = −k x + u, x(0) = 1: x(t) = u/k + (1 − u/k) e^{−k t}, at every communication point.
    let exact = |t: f64| u / k + (1.0 - u / k) * (-k * t).exp();
    for i in 0..100 {
        // SAFETY: live instance.
        assert_eq!(unsafe { fmi2DoStep(c, i as f64 * h, h, 1) }, fmi2OK);
        let t = (i + 1) as f64 * h;
        let x = get(c, VR_X);
        assert!(
            (x - exact(t)).abs() < 1e-12,
            "t = {t}: x = {x}, exact {}",
            exact(t)
        );
    }
    let expect = exact(1.0);
    assert!((get(c, VR_X) - expect).abs() < 1e-12);
    let mut t = 0.0;
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t), fmi2OK);
        assert!((t - 1.0).abs() < 1e-12);
        fmi2FreeInstance(c);
    }
}

#[test]
fn wrong_guid_null_callbacks_and_null_component() {
    assert!(instantiate("guid", fmi2CoSimulation, "{not-it}").is_null());
    has("guid", &["fmi2Instantiate", "wrong GUID", "{not-it}", GUID]);
    assert!(instantiate("badtype", 7, GUID).is_null());
    has("badtype", &["fmi2Instantiate", "invalid fmuType 7"]);
    // SAFETY: NULL arguments are what is being tested.
    unsafe {
        assert!(
            fmi2Instantiate(
                c"x".as_ptr(),
                fmi2CoSimulation,
                c"g".as_ptr(),
                null(),
                null(),
                0,
                0
            )
            .is_null()
        );
        let cb = callbacks();
        assert!(
            fmi2Instantiate(null(), fmi2CoSimulation, c"g".as_ptr(), null(), &cb, 0, 0).is_null()
        );
        let mut v = 0.0;
        let vr = 0u32;
        assert_eq!(fmi2GetReal(null_mut(), &vr, 1, &mut v), fmi2Error);
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 1.0, 0), fmi2Error);
        fmi2FreeInstance(null_mut());
    }
}

#[test]
fn illegal_call_sequences_are_errors() {
    let c = instantiate("sequence", fmi2CoSimulation, GUID);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2Error);
        has("sequence", &["fmi2DoStep", "Illegal call sequence"]);
        assert_eq!(fmi2Reset(c), fmi2OK);
        let (mut v, vr) = (0.0, VR_X);
        assert_eq!(fmi2GetReal(c, &vr, 1, &mut v), fmi2Error);
        has(
            "sequence",
            &["fmi2GetReal", "Illegal call sequence", "Instantiated"],
        );
        // after an error only reset, free and diagnostics are allowed
        assert_eq!(fmi2EnterInitializationMode(c), fmi2Error);
        assert_eq!(fmi2Reset(c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2EnterEventMode(c), fmi2Error); // ME call on a CS instance
        has("sequence", &["fmi2EnterEventMode", "CoSimulation"]);
        fmi2FreeInstance(c);
    }
}

#[test]
fn unknown_reference_nan_and_fixed_parameter() {
    let c = ready("values");
    assert_eq!(set(c, 42, 1.0), fmi2Error);
    has("values", &["fmi2SetReal", "unknown value reference 42"]);
    // SAFETY: live instance.
    unsafe { assert_eq!(fmi2Reset(c), fmi2OK) };
    let c2 = ready("values2");
    assert_eq!(set(c2, VR_U, f64::NAN), fmi2Error);
    has("values2", &["fmi2SetReal", "non-finite", "'u'"]);
    let c3 = ready("values3");
    assert_eq!(set(c3, VR_K, 3.0), fmi2Error);
    has("values3", &["fmi2SetReal", "'k'", "fixed parameter"]);
    let c4 = ready("values4");
    assert_eq!(set(c4, VR_G, 3.0), fmi2OK, "tunable parameters may change");
    assert_eq!(set(c4, VR_X, 3.0), fmi2Error);
    has("values4", &["'x'", "Output"]);
    let c5 = instantiate("values5", fmi2CoSimulation, GUID);
    assert_eq!(set(c5, VR_K, -1.0), fmi2Error);
    has("values5", &["'k'", "k must be positive"]);
    // SAFETY: live instances; NULL arrays with length 0 are legal, with a length they are not.
    unsafe {
        // (c4 is in the error state now, so the NULL rules are checked on a fresh instance)
        let c6 = ready("values6");
        assert_eq!(fmi2SetReal(c6, null(), 0, null()), fmi2OK);
        assert_eq!(fmi2SetReal(c6, null(), 2, null()), fmi2Error);
        has("values6", &["fmi2SetReal", "vr is NULL"]);
        for c in [c, c2, c3, c4, c5, c6] {
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn step_size_communication_point_and_stop_time() {
    let c = ready("steps");
    // SAFETY: live instances.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.0, 0), fmi2Error);
        has("steps", &["fmi2DoStep", "communicationStepSize 0"]);
        let c = ready("steps2");
        assert_eq!(fmi2DoStep(c, 0.5, 0.1, 0), fmi2Error);
        has("steps2", &["currentCommunicationPoint 0.5", "FMU time 0"]);
        let c = ready("steps3");
        assert_eq!(
            fmi2DoStep(c, 1e-15, 0.1, 0),
            fmi2OK,
            "rounding-level offsets are tolerated"
        );
        assert_eq!(fmi2DoStep(c, 0.1, 10.0, 0), fmi2Error);
        has("steps3", &["past the stop time 10"]);
    }
}

#[test]
fn panic_in_the_model_is_fatal_not_an_abort() {
    let c = instantiate("panic", fmi2CoSimulation, GUID);
    assert_eq!(set(c, VR_PANIC_AT, 0.05), fmi2OK);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2Fatal);
        has(
            "panic",
            &["fmi2DoStep", "panic", "model failure injected at t = 0"],
        );
        // logged with fmi2Fatal (fmi-sys: Error), not as a debug or warning message
        assert_eq!(
            levels("panic", "model failure injected"),
            [log::Level::Error]
        );
        assert_eq!(fmi2Reset(c), fmi2Error, "nothing but free after fatal");
        fmi2FreeInstance(c);
    }
}

#[test]
fn percent_signs_reach_the_logger_unharmed() {
    // The refusal quotes the wrong GUID, so conversion specifications the importer passed in
    // are part of the text the logger formats: unescaped, vsnprintf would turn "%d" into a
    // number and "%%" into "%".
    let c = instantiate("pct", fmi2CoSimulation, "{50%d%%}");
    assert!(c.is_null(), "a wrong GUID is refused");
    has("pct", &["wrong GUID '{50%d%%}' for instance 'pct'"]);
}

#[test]
fn fmu_state_restores_bit_identically_and_rejects_garbage() {
    let c = ready("state");
    assert_eq!(set(c, VR_U, 1.5), fmi2OK);
    // SAFETY: live instance; state pointers from this instance.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.25, 0), fmi2OK);
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), fmi2OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut size), fmi2OK);
        let mut bytes = vec![0i8; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!(fmi2DoStep(c, 0.25, 0.5, 0), fmi2OK);
        let first = get(c, VR_X);
        assert_eq!(fmi2SetFMUstate(c, s), fmi2OK);
        assert_eq!(fmi2DoStep(c, 0.25, 0.5, 0), fmi2OK);
        assert_eq!(get(c, VR_X).to_bits(), first.to_bits());

        // a second instance restores the serialized bytes
        let d = instantiate("state2", fmi2CoSimulation, GUID);
        let mut s2: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(d, bytes.as_ptr(), size, &mut s2),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(d, s2), fmi2OK);
        assert_eq!(get(d, VR_U), 1.5);
        assert_eq!(fmi2DoStep(d, 0.25, 0.5, 0), fmi2OK);
        assert_eq!(get(d, VR_X).to_bits(), first.to_bits());

        let junk = [7i8; 64];
        let mut s3: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(d, junk.as_ptr(), junk.len(), &mut s3),
            fmi2Error
        );
        has("state2", &["fmi2DeSerializeFMUstate", "bad magic"]);
        assert!(s3.is_null());
        let e = instantiate("state3", fmi2CoSimulation, GUID);
        let mut bogus = 0x1234usize as fmi2FMUstate;
        assert_eq!(fmi2SetFMUstate(e, bogus), fmi2Error);
        has(
            "state3",
            &["fmi2SetFMUstate", "not created by this instance"],
        );
        let e = instantiate("state4", fmi2CoSimulation, GUID);
        assert_eq!(fmi2FreeFMUstate(e, &mut bogus), fmi2Error);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), fmi2OK);
        assert!(s.is_null());
        fmi2FreeInstance(c);
        fmi2FreeInstance(d); // frees s2 with it
    }
}

#[test]
fn model_exchange_sequence() {
    let c = instantiate("me", fmi2ModelExchange, GUID);
    // SAFETY: live instance, arrays of the model's sizes.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        let mut nom = [0.0];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(c, nom.as_mut_ptr(), 1),
            fmi2OK
        );
        assert_eq!(nom, [1.0], "the model's nominal (Model's default)");
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let events = || {
            let (mut n, vr) = (-1, VR_EVENTS);
            assert_eq!(fmi2GetInteger(c, &vr, 1, &mut n), fmi2OK);
            n
        };
        assert_eq!(events(), 0);
        let mut info = fmi2EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), fmi2OK);
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        // the model's update ran exactly once (the test model counts its event iterations)
        assert_eq!(events(), 1);
        assert_eq!(fmi2EnterContinuousTimeMode(c), fmi2OK);
        let x = [0.8];
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 1), fmi2OK);
        let mut dx = [0.0];
        assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 1), fmi2OK);
        assert_eq!(dx[0], -2.0 * 0.8);
        let mut z = [0.0];
        assert_eq!(fmi2GetEventIndicators(c, z.as_mut_ptr(), 1), fmi2OK);
        assert!((z[0] - (0.8 - X_TH)).abs() < 1e-15);
        assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 2), fmi2Error);
        has("me", &["fmi2GetDerivatives", "length 2", "model's 1"]);
    }
    let c = instantiate("me2", fmi2ModelExchange, GUID);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), fmi2Error);
        has("me2", &["fmi2DoStep", "ModelExchange"]);
        let x = [f64::INFINITY];
        assert_eq!(fmi2Reset(c), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmi2EnterContinuousTimeMode(c), fmi2OK);
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), 1), fmi2Error);
        has("me2", &["non-finite", "continuous state 0"]);
    }
}

#[test]
fn debug_logging_categories() {
    let c = instantiate("cats", fmi2CoSimulation, GUID);
    let cat = [c"logCalls".as_ptr()];
    let bad = [c"noSuchCategory".as_ptr()];
    let events = [c"logEvents".as_ptr()];
    // SAFETY: live instance, arrays of the given lengths.
    unsafe {
        // debug logging on for logEvents only: calls are not logged
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, events.as_ptr()), fmi2OK);
        assert_eq!(fmi2Reset(c), fmi2OK);
        let l = logs("cats");
        assert!(!l.iter().any(|m| m.contains("fmi2Reset")), "{l:?}");
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, cat.as_ptr()), fmi2OK);
        assert_eq!(fmi2Reset(c), fmi2OK);
        has("cats", &["fmi2Reset"]);
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, bad.as_ptr()), fmi2Error);
        has("cats", &["unknown log category 'noSuchCategory'"]);
        fmi2FreeInstance(c);
    }
}

/// The per-call trace of `instance`: its `fmi2OK` records (level Info) that are a bare function
/// name, as category logCalls writes them.
fn calls(instance: &str) -> Vec<String> {
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(t, l, m)| t == instance && *l == log::Level::Info && m.starts_with("fmi2"))
        .map(|(_, _, m)| m.clone())
        .collect()
}

/// One communication step as a master makes it: three FMI calls.
fn exchange(c: fmi2Component, t: f64) {
    assert_eq!(set(c, VR_U, 0.5), fmi2OK);
    // SAFETY: live instance.
    assert_eq!(unsafe { fmi2DoStep(c, t, 0.01, 1) }, fmi2OK);
    get(c, VR_X);
}

const STEP_CALLS: [&str; 3] = ["fmi2SetReal", "fmi2DoStep", "fmi2GetReal"];

#[test]
fn logging_on_leaves_the_call_trace_off_until_an_importer_names_it() {
    // loggingOn = true, as libcosim instantiates every FMU: debug logging is on, but not the
    // message per call, which costs more than the call.
    let c = instantiate_logging("trace", fmi2CoSimulation, GUID, true);
    let calls_cat = [c"logCalls".as_ptr()];
    // SAFETY: live instance, arrays of the given lengths.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        for k in 0..10 {
            exchange(c, k as f64 * 0.01);
        }
        assert_eq!(calls("trace"), [] as [&str; 0]);

        // named: every call from the next one on, once each
        assert_eq!(fmi2SetDebugLogging(c, 1, 1, calls_cat.as_ptr()), fmi2OK);
        exchange(c, 0.10);
        exchange(c, 0.11);
        assert_eq!(calls("trace"), [STEP_CALLS, STEP_CALLS].concat());

        // named off again: the call that turns it off is the last one traced
        assert_eq!(fmi2SetDebugLogging(c, 0, 1, calls_cat.as_ptr()), fmi2OK);
        exchange(c, 0.12);
        assert_eq!(calls("trace").len(), 7);
        assert_eq!(calls("trace")[6], "fmi2SetDebugLogging");

        // no category named: FMI 2.0 §2.1.5 "if nCategories = 0, loggingOn applies to all log
        // categories", so the trace too
        assert_eq!(fmi2SetDebugLogging(c, 1, 0, null()), fmi2OK);
        exchange(c, 0.13);
        assert_eq!(calls("trace")[7..], STEP_CALLS);

        // all off: no trace, but an error still reaches the logger
        assert_eq!(fmi2SetDebugLogging(c, 0, 0, null()), fmi2OK);
        exchange(c, 0.14);
        assert_eq!(calls("trace").len(), 11);
        let unknown = 999;
        assert_eq!(fmi2SetReal(c, &unknown, 1, &1.0), fmi2Error);
        assert_eq!(
            levels("trace", "fmi2SetReal: unknown value reference 999"),
            [log::Level::Error]
        );
        fmi2FreeInstance(c);
    }
    // With loggingOn = true and nothing changed, errors are passed on as well.
    let c = instantiate_logging("trace-err", fmi2CoSimulation, GUID, true);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 1), fmi2Error);
        fmi2FreeInstance(c);
    }
    assert_eq!(
        levels("trace-err", "fmi2DoStep: Illegal call sequence"),
        [log::Level::Error]
    );
    assert_eq!(calls("trace-err"), [] as [&str; 0]);
}

#[test]
fn parallel_instances_give_identical_results() {
    let run = |name: String| {
        let c = ready(&name);
        assert_eq!(set(c, VR_U, 0.7), fmi2OK);
        for i in 0..1000 {
            // SAFETY: the instance is used by this thread only.
            assert_eq!(unsafe { fmi2DoStep(c, i as f64 * 1e-3, 1e-3, 0) }, fmi2OK);
        }
        let x = get(c, VR_X);
        // SAFETY: live instance.
        unsafe { fmi2FreeInstance(c) };
        x.to_bits()
    };
    let handles: Vec<_> = (0..4)
        .map(|i| std::thread::spawn(move || run(format!("par{i}"))))
        .collect();
    let r: Vec<u64> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(r.windows(2).all(|w| w[0] == w[1]));
    // and right: x(1) = u/k + (1 − u/k) e^{−k} for u = 0.7, k = 2, x(0) = 1
    let (u, k) = (0.7, 2.0);
    let exact = u / k + (1.0 - u / k) * (-k * 1.0f64).exp();
    let x = f64::from_bits(r[0]);
    assert!((x - exact).abs() < 1e-12, "x(1) = {x}, exact {exact}");
}
