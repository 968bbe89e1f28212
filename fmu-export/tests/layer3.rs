//! The FMI 3.0 binding on the test model: the state machines of Co-Simulation and Model
//! Exchange (each illegal call answered fmi3Error with a logged reason naming the function and
//! the state), NULL pointers, NaN and infinite values, unknown and mistyped value references,
//! a panic contained as fmi3Fatal, and FMU state. Expectations are the standard's rules and the
//! model's exact solution.

mod common;
use common::*;
use fmu_export::fmi3::abi::*;
use fmu_export::fmi3::vr;
use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

fmu_export::export_fmu3!(Decay);
use __fmi3_exports::*;

/// Every message any instance logged: (status, category, text). Instances are told apart by
/// the name the layer puts before each message.
static LOG: Mutex<Vec<(fmi3Status, String, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn capture(
    _env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the layer passes valid NUL-terminated strings.
    let text = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    LOG.lock()
        .unwrap()
        .push((status, text(category), text(message)));
}

fn logs(instance: &str) -> Vec<String> {
    let prefix = format!("{instance}: ");
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(_, _, m)| m.starts_with(&prefix))
        .map(|(_, _, m)| m.clone())
        .collect()
}

fn has(instance: &str, needles: &[&str]) {
    let l = logs(instance);
    assert!(
        l.iter().any(|m| needles.iter().all(|n| m.contains(n))),
        "no log of {instance} contains {needles:?}: {l:?}"
    );
}

const F: fmi3Boolean = fmi3False;
const T: fmi3Boolean = fmi3True;

fn cs(name: &str, token: &str) -> fmi3Instance {
    cs_logging(name, token, F)
}

fn cs_logging(name: &str, token: &str, logging_on: fmi3Boolean) -> fmi3Instance {
    let n = CString::new(name).unwrap();
    let g = CString::new(token).unwrap();
    // SAFETY: valid strings and callback for the duration of the call.
    unsafe {
        fmi3InstantiateCoSimulation(
            n.as_ptr(),
            g.as_ptr(),
            c"/tmp/resources/".as_ptr(),
            F,
            logging_on,
            F,
            F,
            null(),
            0,
            null_mut(),
            Some(capture),
            None,
        )
    }
}

fn me(name: &str) -> fmi3Instance {
    let n = CString::new(name).unwrap();
    let g = CString::new(GUID).unwrap();
    // SAFETY: valid strings and callback for the duration of the call.
    unsafe {
        fmi3InstantiateModelExchange(
            n.as_ptr(),
            g.as_ptr(),
            null(),
            F,
            F,
            null_mut(),
            Some(capture),
        )
    }
}

/// A CS instance in step mode at t = 0, stop time 10.
fn ready(name: &str) -> fmi3Instance {
    let c = cs(name, GUID);
    assert!(!c.is_null());
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(c, F, 0.0, 0.0, T, 10.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
    }
    c
}

fn get(c: fmi3Instance, r: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: live instance, one value.
    assert_eq!(unsafe { fmi3GetFloat64(c, &r, 1, &mut v, 1) }, fmi3OK);
    v
}

fn set(c: fmi3Instance, r: u32, v: f64) -> fmi3Status {
    // SAFETY: live instance, one value.
    unsafe { fmi3SetFloat64(c, &r, 1, &v, 1) }
}

struct Step {
    status: fmi3Status,
    event: fmi3Boolean,
    terminate: fmi3Boolean,
    early: fmi3Boolean,
    last: f64,
}

fn step(c: fmi3Instance, t: f64, h: f64) -> Step {
    let (mut event, mut terminate, mut early, mut last) = (9u8, 9u8, 9u8, f64::NAN);
    // SAFETY: live instance, valid output pointers.
    let status = unsafe {
        fmi3DoStep(
            c,
            t,
            h,
            T,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    Step {
        status,
        event,
        terminate,
        early,
        last,
    }
}

fn free(c: fmi3Instance) {
    // SAFETY: the instance came from an instantiate function and is freed once.
    unsafe { fmi3FreeInstance(c) }
}

#[test]
fn version_and_value_references_by_type_block() {
    // SAFETY: a static string.
    let v = unsafe { CStr::from_ptr(fmi3GetVersion()) };
    assert_eq!(v.to_str().unwrap(), "3.0");
    // The test model's Integer and Boolean share the Real x's FMI 2.0 number 0; in FMI 3.0
    // each has its own.
    assert_eq!(vr::of(fmu_export::VarType::Real, VR_X), Some(0));
    assert_eq!(
        vr::of(fmu_export::VarType::Integer, VR_EVENTS),
        Some(10_000)
    );
    assert_eq!(vr::of(fmu_export::VarType::Boolean, VR_FLAG), Some(20_000));
    let c = ready("numbers");
    let mut events = -1i32;
    let mut flag = 9u8;
    // SAFETY: live instance, one value each.
    unsafe {
        assert_eq!(fmi3GetInt32(c, &10_000, 1, &mut events, 1), fmi3OK);
        assert_eq!(fmi3GetBoolean(c, &20_000, 1, &mut flag, 1), fmi3OK);
    }
    assert_eq!((events, flag), (0, F));
    assert_eq!(get(c, vr::TIME), 0.0);
    free(c);
}

#[test]
fn cs_step_matches_the_exact_solution_and_answers_no_event() {
    let c = ready("exact3");
    assert_eq!(set(c, VR_U, 3.0), fmi3OK);
    let (h, k, u) = (0.01, 2.0, 3.0);
    // x' = −k x + u, x(0) = 1: x(t) = u/k + (1 − u/k) e^{−k t}.
    let exact = |t: f64| u / k + (1.0 - u / k) * (-k * t).exp();
    for i in 0..100 {
        let s = step(c, i as f64 * h, h);
        assert_eq!(s.status, fmi3OK);
        assert_eq!((s.event, s.terminate, s.early), (F, F, F));
        let t = (i + 1) as f64 * h;
        assert!((s.last - t).abs() < 1e-12, "lastSuccessfulTime {}", s.last);
        assert!((get(c, VR_X) - exact(t)).abs() < 1e-12);
        assert!((get(c, vr::TIME) - t).abs() < 1e-12);
    }
    free(c);
}

#[test]
fn instantiation_checks_token_name_event_mode_and_tolerates_no_logger() {
    assert!(cs("token", "{not-it}").is_null());
    has(
        "token",
        &[
            "fmi3InstantiateCoSimulation",
            "wrong instantiationToken '{not-it}'",
            GUID,
        ],
    );
    // SAFETY: NULL arguments are what is tested; the callback outlives the calls.
    unsafe {
        assert!(
            fmi3InstantiateCoSimulation(
                null(),
                c"{decay-test-guid}".as_ptr(),
                null(),
                F,
                F,
                F,
                F,
                null(),
                0,
                null_mut(),
                Some(capture),
                None,
            )
            .is_null()
        );
        assert!(
            fmi3InstantiateCoSimulation(
                c"notoken".as_ptr(),
                null(),
                null(),
                F,
                F,
                F,
                F,
                null(),
                0,
                null_mut(),
                Some(capture),
                None,
            )
            .is_null()
        );
        has("notoken", &["instantiationToken is NULL"]);
        assert!(
            fmi3InstantiateCoSimulation(
                c"eventmode".as_ptr(),
                c"{decay-test-guid}".as_ptr(),
                null(),
                F,
                F,
                T,
                F,
                null(),
                0,
                null_mut(),
                Some(capture),
                None,
            )
            .is_null()
        );
        has("eventmode", &["eventModeUsed is true", "hasEventMode"]);
        // Required intermediate variables are never read (providesIntermediateUpdate="false"),
        // and FMI 3.0 allows a NULL logger: such an instance works and logs nothing.
        let vrs = [VR_X];
        let quiet = fmi3InstantiateCoSimulation(
            c"quiet".as_ptr(),
            c"{decay-test-guid}".as_ptr(),
            null(),
            F,
            T,
            F,
            T,
            vrs.as_ptr(),
            1,
            null_mut(),
            None,
            None,
        );
        assert!(!quiet.is_null());
        assert_eq!(fmi3ExitInitializationMode(quiet), fmi3Error);
        fmi3FreeInstance(quiet);
        assert!(
            fmi3InstantiateScheduledExecution(
                c"se".as_ptr(),
                c"{decay-test-guid}".as_ptr(),
                null(),
                F,
                F,
                null_mut(),
                Some(capture),
                None,
                None,
                None,
            )
            .is_null()
        );
        has("se", &["Decay does not implement ScheduledExecution"]);
    }
}

#[test]
fn illegal_call_sequences_are_errors_naming_the_state() {
    let c = cs("order", GUID);
    // SAFETY: live instances.
    unsafe {
        assert_eq!(step(c, 0.0, 0.1).status, fmi3Error);
        has(
            "order",
            &["fmi3DoStep", "Illegal call sequence", "Instantiated"],
        );
        // After an error only reset (or free) brings the instance back.
        assert_eq!(
            fmi3EnterInitializationMode(c, F, 0.0, 0.0, F, 0.0),
            fmi3Error
        );
        has("order", &["fmi3EnterInitializationMode", "state Error"]);
        assert_eq!(fmi3Reset(c), fmi3OK);
        assert_eq!(fmi3EnterInitializationMode(c, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(
            fmi3EnterInitializationMode(c, F, 0.0, 0.0, F, 0.0),
            fmi3Error
        );
        has(
            "order",
            &["fmi3EnterInitializationMode", "InitializationMode"],
        );
        free(c);

        // Model Exchange functions on a Co-Simulation instance, and event mode.
        let c = ready("cs-only");
        let mut x = [0.0];
        assert_eq!(fmi3GetContinuousStates(c, x.as_mut_ptr(), 1), fmi3Error);
        has(
            "cs-only",
            &["fmi3GetContinuousStates", "created for CoSimulation"],
        );
        free(c);
        let c = ready("no-event-mode");
        assert_eq!(fmi3EnterEventMode(c), fmi3Error);
        has(
            "no-event-mode",
            &["fmi3EnterEventMode", "hasEventMode=\"false\""],
        );
        free(c);
        let c = ready("step-mode");
        assert_eq!(fmi3EnterStepMode(c), fmi3Error);
        has("step-mode", &["fmi3EnterStepMode", "never leaves it"]);
        free(c);

        // DoStep on a Model Exchange instance; ME calls out of their modes.
        let m = me("me-order");
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        assert_eq!(step(m, 0.0, 0.1).status, fmi3Error);
        has("me-order", &["fmi3DoStep", "created for ModelExchange"]);
        free(m);
        let m = me("me-modes");
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        let x = [0.5];
        assert_eq!(fmi3SetContinuousStates(m, x.as_ptr(), 1), fmi3Error);
        has("me-modes", &["fmi3SetContinuousStates", "state EventMode"]);
        free(m);
        let m = me("me-modes2");
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        assert_eq!(fmi3EnterContinuousTimeMode(m), fmi3OK);
        let (mut a, mut b, mut cc, mut d, mut e, mut t) = (0, 0, 0, 0, 0, 0.0);
        assert_eq!(
            fmi3UpdateDiscreteStates(m, &mut a, &mut b, &mut cc, &mut d, &mut e, &mut t),
            fmi3Error
        );
        has(
            "me-modes2",
            &["fmi3UpdateDiscreteStates", "ContinuousTimeMode"],
        );
        free(m);
    }
}

#[test]
fn null_pointers_are_errors_and_empty_arrays_may_be_null() {
    // SAFETY: NULL arguments are what is tested.
    unsafe {
        let mut v = 0.0;
        assert_eq!(fmi3GetFloat64(null_mut(), &0, 1, &mut v, 1), fmi3Error);
        assert_eq!(step(null_mut(), 0.0, 1.0).status, fmi3Error);
        fmi3FreeInstance(null_mut());
        let c = ready("nulls");
        assert_eq!(fmi3GetFloat64(c, null(), 0, null_mut(), 0), fmi3OK);
        assert_eq!(fmi3GetFloat32(c, null(), 0, null_mut(), 0), fmi3OK);
        assert_eq!(fmi3GetFloat64(c, null(), 1, &mut v, 1), fmi3Error);
        has(
            "nulls",
            &[
                "fmi3GetFloat64",
                "valueReferences is NULL but its length is 1",
            ],
        );
        free(c);
        let c = ready("nulls2");
        let (mut a, mut b, mut l) = (0u8, 0u8, 0.0);
        assert_eq!(
            fmi3DoStep(c, 0.0, 0.1, T, null_mut(), &mut a, &mut b, &mut l),
            fmi3Error
        );
        has("nulls2", &["fmi3DoStep", "eventHandlingNeeded is NULL"]);
        free(c);
        let c = ready("nulls3");
        assert_eq!(fmi3GetFMUState(c, null_mut()), fmi3Error);
        has("nulls3", &["fmi3GetFMUState", "FMUState is NULL"]);
        free(c);
        let c = ready("nulls4");
        assert_eq!(fmi3SetFMUState(c, null_mut()), fmi3Error);
        has("nulls4", &["fmi3SetFMUState", "FMUState is NULL"]);
        free(c);
    }
}

#[test]
fn non_finite_values_are_refused_naming_the_variable() {
    let c = ready("nan");
    assert_eq!(set(c, VR_U, f64::NAN), fmi3Error);
    has("nan", &["fmi3SetFloat64", "non-finite value NaN", "'u'"]);
    free(c);
    let c = ready("inf");
    assert_eq!(set(c, VR_U, f64::INFINITY), fmi3Error);
    has("inf", &["non-finite value inf", "'u'"]);
    free(c);
    let c = ready("nan-step");
    assert_eq!(step(c, 0.0, f64::NAN).status, fmi3Error);
    has("nan-step", &["fmi3DoStep", "communicationStepSize NaN"]);
    free(c);
    let c = cs("nan-start", GUID);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(c, F, 0.0, f64::NAN, F, 0.0),
            fmi3Error
        );
    }
    has("nan-start", &["startTime NaN is not finite"]);
    free(c);
    let m = me("nan-states");
    // SAFETY: live instance, arrays of the lengths passed.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        assert_eq!(fmi3EnterContinuousTimeMode(m), fmi3OK);
        let x = [f64::INFINITY];
        assert_eq!(fmi3SetContinuousStates(m, x.as_ptr(), 1), fmi3Error);
        assert_eq!(fmi3SetTime(m, f64::NAN), fmi3Error);
    }
    has(
        "nan-states",
        &["fmi3SetContinuousStates", "non-finite value inf"],
    );
    free(m);
}

#[test]
fn unknown_and_mistyped_value_references_are_refused() {
    let c = ready("unknown");
    assert_eq!(set(c, 12_345, 1.0), fmi3Error);
    has(
        "unknown",
        &["fmi3SetFloat64", "unknown value reference 12345"],
    );
    free(c);
    let c = ready("mistyped");
    let mut i = 0i32;
    // SAFETY: live instance, one value.
    unsafe {
        // vr 0 is the Float64 x; Int32 functions do not read it.
        assert_eq!(fmi3GetInt32(c, &0, 1, &mut i, 1), fmi3Error);
    }
    has(
        "mistyped",
        &["fmi3GetInt32", "'x' is a Float64 variable, not Int32"],
    );
    free(c);
    let c = ready("absent");
    let mut f = 0f32;
    // SAFETY: live instance, one value.
    unsafe {
        assert_eq!(fmi3GetFloat32(c, &VR_K, 1, &mut f, 1), fmi3Error);
    }
    has(
        "absent",
        &["fmi3GetFloat32", "'k' is a Float64 variable, not Float32"],
    );
    free(c);
    let c = ready("counts");
    let r = [VR_X, VR_U];
    let mut out = [0.0; 3];
    // SAFETY: live instance, arrays of the lengths passed.
    unsafe {
        assert_eq!(
            fmi3GetFloat64(c, r.as_ptr(), 2, out.as_mut_ptr(), 3),
            fmi3Error
        );
    }
    has("counts", &["nValues 3 differs from nValueReferences 2"]);
    free(c);
    let c = ready("indicator");
    assert_eq!(set(c, vr::EVENT_INDICATOR_BASE, 1.0), fmi3Error);
    has("indicator", &["cannot set event indicator 1"]);
    free(c);
    let c = ready("fixed");
    assert_eq!(set(c, VR_K, 3.0), fmi3Error);
    has(
        "fixed",
        &["cannot set variable 'k' (vr 2)", "fixed parameter"],
    );
    free(c);
    // A tunable parameter may change between steps; an output never.
    let c = ready("tunable");
    assert_eq!(set(c, VR_G, 3.0), fmi3OK);
    assert_eq!(set(c, VR_X, 3.0), fmi3Error);
    has("tunable", &["cannot set variable 'x' (vr 0)", "Output"]);
    free(c);
}

#[test]
fn a_panic_is_fatal_and_contained() {
    let c = cs("panic3", GUID);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(c, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(set(c, VR_PANIC_AT, 0.05), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        assert_eq!(step(c, 0.0, 0.1).status, fmi3Fatal);
        has(
            "panic3",
            &[
                "fmi3DoStep",
                "internal error (panic)",
                "model failure injected",
            ],
        );
        // Fatal: nothing but free any more, not even reset.
        assert_eq!(fmi3Reset(c), fmi3Error);
        let mut v = 0.0;
        assert_eq!(fmi3GetFloat64(c, &VR_X, 1, &mut v, 1), fmi3Error);
    }
    free(c);
}

#[test]
fn model_exchange_follows_the_equations_and_the_event_iteration() {
    let m = me("me3");
    assert!(!m.is_null());
    // SAFETY: live instance, arrays of the lengths passed.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(set(m, VR_U, 1.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        let (mut need, mut term, mut nom, mut val, mut def, mut next) = (9, 9, 9, 9, 9, 1.0);
        assert_eq!(
            fmi3UpdateDiscreteStates(
                m, &mut need, &mut term, &mut nom, &mut val, &mut def, &mut next
            ),
            fmi3OK
        );
        assert_eq!((need, term, nom, val, def), (F, F, F, F, F));
        assert_eq!(fmi3EnterContinuousTimeMode(m), fmi3OK);
        let (mut n, mut z) = (0usize, [0.0]);
        assert_eq!(fmi3GetNumberOfContinuousStates(m, &mut n), fmi3OK);
        assert_eq!(n, 1);
        assert_eq!(fmi3GetNumberOfEventIndicators(m, &mut n), fmi3OK);
        assert_eq!(n, 1);
        assert_eq!(fmi3SetTime(m, 0.25), fmi3OK);
        let x = [0.8];
        assert_eq!(fmi3SetContinuousStates(m, x.as_ptr(), 1), fmi3OK);
        let mut dx = [0.0];
        assert_eq!(
            fmi3GetContinuousStateDerivatives(m, dx.as_mut_ptr(), 1),
            fmi3OK
        );
        assert_eq!(dx[0], -2.0 * 0.8 + 1.0);
        assert_eq!(get(m, VR_DER_X), dx[0]);
        assert_eq!(fmi3GetEventIndicators(m, z.as_mut_ptr(), 1), fmi3OK);
        assert_eq!(z[0], 0.8 - X_TH);
        assert_eq!(get(m, vr::EVENT_INDICATOR_BASE), z[0]);
        assert_eq!(get(m, vr::TIME), 0.25);
        // A wrong array length is refused, naming both.
        let mut two = [0.0; 2];
        assert_eq!(
            fmi3GetContinuousStateDerivatives(m, two.as_mut_ptr(), 2),
            fmi3Error
        );
    }
    has(
        "me3",
        &["derivatives: array length 2 does not match the model's 1"],
    );
    free(m);

    let m = me("me3-events");
    // SAFETY: live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(m, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(m), fmi3OK);
        assert_eq!(fmi3EnterContinuousTimeMode(m), fmi3OK);
        let (mut enter, mut term) = (9u8, 9u8);
        assert_eq!(
            fmi3CompletedIntegratorStep(m, T, &mut enter, &mut term),
            fmi3OK
        );
        assert_eq!((enter, term), (F, F));
        assert_eq!(fmi3EnterEventMode(m), fmi3OK);
        let (mut a, mut b, mut c, mut d, mut e, mut t) = (0, 0, 0, 0, 0, 0.0);
        assert_eq!(
            fmi3UpdateDiscreteStates(m, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t),
            fmi3OK
        );
        let mut events = 0i32;
        assert_eq!(fmi3GetInt32(m, &10_000, 1, &mut events, 1), fmi3OK);
        assert_eq!(events, 1, "one event iteration counted by the model");
        assert_eq!(fmi3EnterContinuousTimeMode(m), fmi3OK);
        assert_eq!(fmi3Terminate(m), fmi3OK);
    }
    free(m);
}

#[test]
fn fmu_state_round_trips_and_refuses_foreign_states() {
    let c = ready("state3");
    assert_eq!(set(c, VR_U, 2.5), fmi3OK);
    assert_eq!(step(c, 0.0, 0.1).status, fmi3OK);
    let mut s: fmi3FMUState = null_mut();
    // SAFETY: live instance; the state pointers are the layer's.
    unsafe {
        assert_eq!(fmi3GetFMUState(c, &mut s), fmi3OK);
        assert_eq!(step(c, 0.1, 0.1).status, fmi3OK);
        let after = get(c, VR_X);
        assert_eq!(fmi3SetFMUState(c, s), fmi3OK);
        assert_eq!(step(c, 0.1, 0.1).status, fmi3OK);
        assert_eq!(get(c, VR_X).to_bits(), after.to_bits());

        let mut size = 0usize;
        assert_eq!(fmi3SerializedFMUStateSize(c, s, &mut size), fmi3OK);
        let mut buf = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(c, s, buf.as_mut_ptr(), size), fmi3OK);
        let mut copy: fmi3FMUState = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, buf.as_ptr(), size, &mut copy),
            fmi3OK
        );
        assert_eq!(fmi3SetFMUState(c, copy), fmi3OK);
        assert_eq!(step(c, 0.1, 0.1).status, fmi3OK);
        assert_eq!(get(c, VR_X).to_bits(), after.to_bits());
        assert_eq!(fmi3FreeFMUState(c, &mut copy), fmi3OK);
        assert!(copy.is_null());
        // A freed state is no state.
        assert_eq!(fmi3SetFMUState(c, s), fmi3OK);
        let stale = s;
        assert_eq!(fmi3FreeFMUState(c, &mut s), fmi3OK);
        assert_eq!(fmi3SetFMUState(c, stale), fmi3Error);
        has("state3", &["fmi3SetFMUState", "was already freed"]);
        free(c);

        // The FMI 2.0 binding's bytes (the same format, another phase field) are refused.
        let c = ready("state3-foreign");
        let mut w = fmu_export::StateWriter::new();
        w.i64("phase", 4);
        let bytes = w.finish(GUID);
        let mut t: fmi3FMUState = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, bytes.as_ptr(), bytes.len(), &mut t),
            fmi3Error
        );
        has(
            "state3-foreign",
            &["'phase' where 'fmi3_phase' was expected"],
        );
        free(c);
    }
}

#[test]
fn features_not_offered_answer_error_with_the_reason() {
    let c = ready("dd");
    let (u, k, seed) = ([VR_X], [VR_U], [1.0]);
    let mut out = [0.0];
    // SAFETY: live instance, arrays of the lengths passed.
    unsafe {
        assert_eq!(
            fmi3GetDirectionalDerivative(
                c,
                u.as_ptr(),
                1,
                k.as_ptr(),
                1,
                seed.as_ptr(),
                1,
                out.as_mut_ptr(),
                1
            ),
            fmi3Error
        );
    }
    has(
        "dd",
        &[
            "fmi3GetDirectionalDerivative",
            "providesDirectionalDerivatives is false",
        ],
    );
    free(c);
    let c = ready("config");
    // SAFETY: live instance.
    unsafe { assert_eq!(fmi3EnterConfigurationMode(c), fmi3Error) };
    has("config", &["no structural parameters"]);
    free(c);
    let c = ready("clock");
    let mut tick = 0u8;
    // SAFETY: live instance, one value.
    unsafe { assert_eq!(fmi3GetClock(c, &VR_X, 1, &mut tick), fmi3Error) };
    has(
        "clock",
        &["fmi3GetClock", "'x' is a Float64 variable, not Clock"],
    );
    free(c);
}

/// (status, category) of each record of `instance`, in order.
fn records(instance: &str) -> Vec<(fmi3Status, String)> {
    let prefix = format!("{instance}: ");
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(_, _, m)| m.starts_with(&prefix))
        .map(|(s, c, _)| (*s, c.clone()))
        .collect()
}

/// The per-call trace of `instance`: the function each logCalls record names.
fn calls(instance: &str) -> Vec<String> {
    let prefix = format!("{instance}: ");
    LOG.lock()
        .unwrap()
        .iter()
        .filter(|(_, c, m)| c == "logCalls" && m.starts_with(&prefix))
        .map(|(_, _, m)| m[prefix.len()..].to_string())
        .collect()
}

/// One communication step as a master makes it: three FMI calls.
fn exchange(c: fmi3Instance, t: f64) {
    assert_eq!(set(c, VR_U, 0.5), fmi3OK);
    assert_eq!(step(c, t, 0.01).status, fmi3OK);
    get(c, VR_X);
}

const STEP_CALLS: [&str; 3] = ["fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64"];

#[test]
fn logging_on_leaves_the_call_trace_off_until_an_importer_names_it() {
    let c = cs_logging("trace", GUID, T);
    assert!(!c.is_null());
    let calls_cat = [c"logCalls".as_ptr()];
    // SAFETY: live instance, arrays of the given lengths.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(c, F, 0.0, 0.0, F, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        for k in 0..10 {
            exchange(c, k as f64 * 0.01);
        }
        assert!(records("trace").is_empty(), "{:?}", records("trace"));

        assert_eq!(fmi3SetDebugLogging(c, T, 1, calls_cat.as_ptr()), fmi3OK);
        exchange(c, 0.10);
        exchange(c, 0.11);
        assert_eq!(calls("trace"), [STEP_CALLS, STEP_CALLS].concat());

        assert_eq!(fmi3SetDebugLogging(c, F, 1, calls_cat.as_ptr()), fmi3OK);
        exchange(c, 0.12);
        assert_eq!(calls("trace").len(), 7);

        // FMI 3.0: "if nCategories = 0, loggingOn applies to all log categories" (categories NULL)
        assert_eq!(fmi3SetDebugLogging(c, T, 0, null()), fmi3OK);
        exchange(c, 0.13);
        assert_eq!(calls("trace")[7..], STEP_CALLS);

        assert_eq!(fmi3SetDebugLogging(c, F, 0, null()), fmi3OK);
        exchange(c, 0.14);
        assert_eq!(calls("trace").len(), 11);
        // errors reach the logger whatever the settings
        assert_eq!(set(c, 999_999, 1.0), fmi3Error);
        assert_eq!(
            records("trace").last().unwrap(),
            &(fmi3Error, "logStatusError".to_string())
        );
        has("trace", &["fmi3SetFloat64", "999999"]);
    }
    free(c);
    // With loggingOn = true and nothing changed, errors are passed on as well.
    let c = cs_logging("trace-err", GUID, T);
    assert_eq!(step(c, 0.0, 0.01).status, fmi3Error);
    free(c);
    assert_eq!(
        records("trace-err"),
        [(fmi3Error, "logStatusError".to_string())]
    );
    has("trace-err", &["fmi3DoStep", "Illegal call sequence"]);
}

#[test]
fn instances_in_parallel_threads_agree() {
    let run = || {
        let c = ready(&format!("thread-{:?}", std::thread::current().id()));
        assert_eq!(set(c, VR_U, 0.7), fmi3OK);
        let mut xs = Vec::new();
        for i in 0..200 {
            assert_eq!(step(c, i as f64 * 0.01, 0.01).status, fmi3OK);
            xs.push(get(c, VR_X).to_bits());
        }
        free(c);
        xs
    };
    let handles: Vec<_> = (0..4).map(|_| std::thread::spawn(run)).collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(results.windows(2).all(|w| w[0] == w[1]));
}

/// A model whose FMI 2.0 value reference is beyond the FMI 3.0 numbering's block.
#[derive(Clone)]
struct BigVr;

static BIG_VARS: [fmu_export::Variable; 1] = [fmu_export::Variable {
    name: "far",
    vr: vr::BLOCK,
    ty: fmu_export::VarType::Real,
    causality: fmu_export::Causality::Output,
    variability: fmu_export::Variability::Continuous,
    initial: fmu_export::Initial::Calculated,
    start: None,
    min: None,
    max: None,
}];

static BIG_MD: fmu_export::ModelDescription = fmu_export::ModelDescription {
    model_name: "Big",
    model_identifier: "Big",
    guid: "{big}",
    co_simulation: true,
    model_exchange: false,
    can_get_and_set_fmu_state: false,
    can_serialize_fmu_state: false,
    number_of_continuous_states: 0,
    number_of_event_indicators: 0,
    log_categories: &[],
    variables: &BIG_VARS,
};

impl fmu_export::Model for BigVr {
    const DESCRIPTION: &'static fmu_export::ModelDescription = &BIG_MD;
    fn new() -> Self {
        BigVr
    }
    fn get_real(&mut self, _vr: u32) -> f64 {
        0.0
    }
    fn set_real(&mut self, _vr: u32, _value: f64) -> Result<(), String> {
        Err("no".into())
    }
    fn exit_initialization(&mut self, _t0: f64) -> Result<(), String> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), String> {
        Ok(())
    }
    fn save(&self, _w: &mut fmu_export::StateWriter) {}
    fn restore(
        &mut self,
        _r: &mut fmu_export::StateReader<'_>,
    ) -> Result<(), fmu_export::StateError> {
        Ok(())
    }
}

#[test]
fn a_value_reference_beyond_the_numbering_fails_instantiation() {
    // SAFETY: valid strings and callback for the duration of the call.
    let c = unsafe {
        fmu_export::fmi3::entry::instantiate_co_simulation::<BigVr>(
            c"big".as_ptr(),
            c"{big}".as_ptr(),
            null(),
            F,
            F,
            F,
            F,
            null_mut(),
            Some(capture),
        )
    };
    assert!(c.is_null());
    has(
        "big",
        &[
            "variable 'far' has value reference 10000",
            "FMI 3.0 numbering",
        ],
    );
}

/// The test model with Scheduled Execution: its tunable `g` is the sample period.
#[derive(Clone)]
struct Sampled(Decay);

impl fmu_export::Model for Sampled {
    const DESCRIPTION: &'static fmu_export::ModelDescription = &MD;
    const SAMPLE_PERIOD: Option<u32> = Some(VR_G);
    fn new() -> Self {
        Sampled(Decay::new())
    }
    fn get_real(&mut self, vr: u32) -> f64 {
        self.0.get_real(vr)
    }
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.0.set_real(vr, value)
    }
    fn exit_initialization(&mut self, t0: f64) -> Result<(), String> {
        self.0.exit_initialization(t0)
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.0.do_step(t, h)
    }
    fn save(&self, w: &mut fmu_export::StateWriter) {
        self.0.save(w)
    }
    fn restore(
        &mut self,
        r: &mut fmu_export::StateReader<'_>,
    ) -> Result<(), fmu_export::StateError> {
        self.0.restore(r)
    }
}

#[test]
fn scheduled_execution_activates_one_period_per_tick() {
    use fmu_export::fmi3::entry as e;
    // SAFETY: valid strings, callback and arrays for the duration of each call; the instance
    // is freed once.
    unsafe {
        let c = e::instantiate_scheduled_execution::<Sampled>(
            c"sampled".as_ptr(),
            c"{decay-test-guid}".as_ptr(),
            null(),
            F,
            null_mut(),
            Some(capture),
        );
        assert!(!c.is_null());
        let (g, u) = (0.1, 3.0);
        assert_eq!(
            e::enter_initialization_mode::<Sampled>(c, F, 0.0, 0.0, F, 0.0),
            fmi3OK
        );
        assert_eq!(e::set_float64::<Sampled>(c, &VR_G, 1, &g, 1), fmi3OK);
        assert_eq!(e::set_float64::<Sampled>(c, &VR_U, 1, &u, 1), fmi3OK);
        // No partition before initialization is over.
        assert_eq!(
            e::activate_model_partition::<Sampled>(c, vr::SAMPLE_CLOCK, 0.0),
            fmi3Error
        );
        has(
            "sampled",
            &["fmi3ActivateModelPartition", "InitializationMode"],
        );
        free_sampled(c);

        let c = e::instantiate_scheduled_execution::<Sampled>(
            c"sampled2".as_ptr(),
            c"{decay-test-guid}".as_ptr(),
            null(),
            F,
            null_mut(),
            Some(capture),
        );
        assert_eq!(
            e::enter_initialization_mode::<Sampled>(c, F, 0.0, 0.0, F, 0.0),
            fmi3OK
        );
        assert_eq!(e::set_float64::<Sampled>(c, &VR_G, 1, &g, 1), fmi3OK);
        assert_eq!(e::exit_initialization_mode::<Sampled>(c), fmi3OK);
        // The interval: the period parameter, "changed" (2) first, "unchanged" (1) after.
        let (mut interval, mut q) = (0.0, 0u32);
        assert_eq!(
            e::get_interval_decimal::<Sampled>(c, &vr::SAMPLE_CLOCK, 1, &mut interval, &mut q),
            fmi3OK
        );
        assert_eq!((interval, q), (g, 2));
        assert_eq!(
            e::get_interval_decimal::<Sampled>(c, &vr::SAMPLE_CLOCK, 1, &mut interval, &mut q),
            fmi3OK
        );
        assert_eq!(q, 1);
        // Inputs set between ticks; each tick integrates one period exactly as a CS step does.
        assert_eq!(e::set_float64::<Sampled>(c, &VR_U, 1, &u, 1), fmi3OK);
        let (k, x0) = (2.0, 1.0);
        for n in 0..20 {
            let t = n as f64 * g;
            assert_eq!(
                e::activate_model_partition::<Sampled>(c, vr::SAMPLE_CLOCK, t),
                fmi3OK
            );
            let mut x = 0.0;
            assert_eq!(e::get_float64::<Sampled>(c, &VR_X, 1, &mut x, 1), fmi3OK);
            let tt = t + g;
            let exact = u / k + (x0 - u / k) * (-k * tt).exp();
            assert!((x - exact).abs() < 1e-12, "t = {tt}: {x} vs {exact}");
        }
        // A tick off the grid, or of another clock, is refused with the reason.
        assert_eq!(
            e::activate_model_partition::<Sampled>(c, vr::SAMPLE_CLOCK, 5.0),
            fmi3Error
        );
        has(
            "sampled2",
            &["activationTime 5 is not the sample clock's next tick 2"],
        );
        free_sampled(c);

        let c = e::instantiate_scheduled_execution::<Sampled>(
            c"sampled3".as_ptr(),
            c"{decay-test-guid}".as_ptr(),
            null(),
            F,
            null_mut(),
            Some(capture),
        );
        assert_eq!(
            e::enter_initialization_mode::<Sampled>(c, F, 0.0, 0.0, F, 0.0),
            fmi3OK
        );
        assert_eq!(e::exit_initialization_mode::<Sampled>(c), fmi3OK);
        assert_eq!(
            e::activate_model_partition::<Sampled>(c, VR_X, 0.0),
            fmi3Error
        );
        has(
            "sampled3",
            &["value reference 0: 'x' is a Float64 variable, not Clock"],
        );
        free_sampled(c);
    }
}

fn free_sampled(c: fmi3Instance) {
    // SAFETY: the instance came from `instantiate_scheduled_execution::<Sampled>`.
    unsafe { fmu_export::fmi3::entry::free_instance::<Sampled>(c) }
}
