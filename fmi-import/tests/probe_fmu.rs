//! The importer against the probe FMU (the workspace's `tests/fixtures/probe/`), whose model has
//! a closed-form solution: dx/dt = -k (x - u); x reset from `level` to `x_reset` (state event);
//! `ticked` at `t_event`.

mod common;

use std::fs;
use std::sync::{Mutex, OnceLock};

use common::{copy_dir, scratch, with_probe, zip_dir};
use fmi_import::{
    Causality, CoSimUnit, Fmu, ImportError, Interface, Status, StepEnd, UnitOptions, VarType,
    Variability,
};

// Value references from tests/fixtures/probe/modelDescription.xml.
const X: u32 = 0;
const U: u32 = 2;
const K: u32 = 3;
const LEVEL: u32 = 4;
const CROSSINGS: u32 = 0;
const FAIL: u32 = 1;
const TICKED: u32 = 0;

/// Instantiates and initialises with the given Real parameters and `fail` mode.
fn start(
    fmu: &Fmu,
    name: &str,
    interface: Interface,
    reals: &[(u32, f64)],
    fail: i32,
) -> Box<dyn CoSimUnit> {
    let opts = UnitOptions {
        tolerance: Some(1e-9),
        ..Default::default()
    };
    let mut u = fmu.instantiate(name, interface, &opts).unwrap();
    u.setup_experiment(0.0, None, None).unwrap();
    u.enter_initialization().unwrap();
    let (vrs, vals): (Vec<u32>, Vec<f64>) = reals.iter().copied().unzip();
    u.set_real(&vrs, &vals).unwrap();
    u.set_integer(&[FAIL], &[fail]).unwrap();
    u.exit_initialization().unwrap();
    u
}

fn real(u: &mut dyn CoSimUnit, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    u.get_real(&[vr], &mut v).unwrap();
    v[0]
}

/// Steps `[t, t + h]` with `t = i*h` (no accumulated drift) from step `from` to `to`.
fn run(u: &mut dyn CoSimUnit, h: f64, from: usize, to: usize) {
    for i in from..to {
        u.do_step(i as f64 * h, h).unwrap();
    }
}

#[test]
fn directory_and_archive_load_the_same_description() {
    with_probe(|dir| {
        let from_dir = Fmu::load(dir).unwrap();
        let archive = scratch("archive").join("probe.fmu");
        zip_dir(dir, &archive);
        let from_zip = Fmu::load(&archive).unwrap();
        assert_eq!(from_dir.info(), from_zip.info());
        assert_ne!(
            from_zip.directory(),
            dir,
            "an archive is unpacked to its own directory"
        );

        // Expectations transcribed from tests/fixtures/probe/modelDescription.xml.
        let i = from_zip.info();
        assert_eq!(
            (
                i.model_name.as_str(),
                i.guid.as_str(),
                i.fmi_version.as_str()
            ),
            ("Probe", "{probe-guid-1}", "2.0")
        );
        assert_eq!(i.cs_model_identifier.as_deref(), Some("probe"));
        assert_eq!(i.me_model_identifier.as_deref(), Some("probe"));
        assert_eq!(
            (i.n_states, i.n_event_indicators, i.variables.len()),
            (1, 1, 14)
        );
        let de = i.default_experiment.unwrap();
        assert_eq!(
            (de.start, de.stop, de.tolerance, de.step),
            (Some(0.0), Some(1.0), Some(1e-8), Some(0.01))
        );
        let x = i.variable("x").unwrap();
        assert_eq!(
            (x.vr, x.ty, x.causality, x.variability),
            (X, VarType::Real, Causality::Output, Variability::Continuous)
        );
        assert_eq!(x.start.as_deref(), Some("1"));
        let k = i.variable("k").unwrap();
        assert_eq!(
            (k.vr, k.causality, k.variability, k.unit.as_deref()),
            (K, Causality::Parameter, Variability::Tunable, Some("1/s"))
        );
        let c = i.variable("crossings").unwrap();
        assert_eq!(
            (c.vr, c.ty, c.variability),
            (CROSSINGS, VarType::Integer, Variability::Discrete)
        );
        assert_eq!(i.variable("ticked").unwrap().ty, VarType::Boolean);
        assert_eq!(i.variable("u").unwrap().causality, Causality::Input);
    });
}

#[test]
fn co_simulation_follows_the_exact_solution() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        // level = -1: x stays positive, no resets. x(t) = e^{-t} for u = 0.
        let mut u = start(&fmu, "cs", Interface::CoSimulation, &[(LEVEL, -1.0)], 0);
        let h = 0.01;
        run(&mut *u, h, 0, 20);
        let mut ticked = [true];
        u.get_boolean(&[TICKED], &mut ticked).unwrap();
        assert!(!ticked[0], "t_event = 0.25 not reached at t = 0.2");
        run(&mut *u, h, 20, 50);
        u.get_boolean(&[TICKED], &mut ticked).unwrap();
        assert!(ticked[0]);
        assert!((real(&mut *u, X) - (-0.5f64).exp()).abs() < 1e-12);
        // u = 2 from t = 0.5: x(t) = 2 + (x(0.5) - 2) e^{-(t - 0.5)}.
        u.set_real(&[U], &[2.0]).unwrap();
        run(&mut *u, h, 50, 100);
        let expected = 2.0 + ((-0.5f64).exp() - 2.0) * (-0.5f64).exp();
        assert!((real(&mut *u, X) - expected).abs() < 1e-12);
        u.terminate().unwrap();
    });
}

#[test]
fn model_exchange_handles_state_and_time_events() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let mut u = start(&fmu, "me", Interface::ModelExchange, &[], 0);
        let h = 0.01;
        let mut ticked = [true];
        run(&mut *u, h, 0, 24);
        u.get_boolean(&[TICKED], &mut ticked).unwrap();
        assert!(!ticked[0], "time event at 0.25 must not fire by t = 0.24");
        run(&mut *u, h, 24, 26);
        u.get_boolean(&[TICKED], &mut ticked).unwrap();
        assert!(ticked[0], "time event at 0.25 fired by t = 0.26");
        assert!((real(&mut *u, X) - (-0.26f64).exp()).abs() < 1e-7);
        // x reaches 0.5 at t = ln 2 and is reset to 1: at t = 1, x = e^{-(1 - ln 2)}.
        run(&mut *u, h, 26, 100);
        let mut n = [0];
        u.get_integer(&[CROSSINGS], &mut n).unwrap();
        assert_eq!(n[0], 1);
        let expected = (-(1.0 - 2f64.ln())).exp();
        assert!(
            (real(&mut *u, X) - expected).abs() < 1e-6,
            "x(1) = {} vs {expected}",
            real(&mut *u, X)
        );
        u.terminate().unwrap();
    });
}

#[test]
fn model_exchange_holds_inputs_over_the_step() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let mut u = start(
            &fmu,
            "me-input",
            Interface::ModelExchange,
            &[(LEVEL, -1.0), (K, 2.0)],
            0,
        );
        let h = 0.05;
        run(&mut *u, h, 0, 10);
        u.set_real(&[U], &[3.0]).unwrap();
        run(&mut *u, h, 10, 20);
        // x(0.5) = e^{-1}; then x(t) = 3 + (x(0.5) - 3) e^{-2 (t - 0.5)}.
        let expected = 3.0 + ((-1.0f64).exp() - 3.0) * (-1.0f64).exp();
        assert!((real(&mut *u, X) - expected).abs() < 1e-7);
    });
}

#[test]
fn fmi_statuses_become_errors_naming_instance_call_and_time() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let expect = |fail: i32, status: Status| {
            let mut u = start(
                &fmu,
                &format!("fail{fail}"),
                Interface::CoSimulation,
                &[],
                fail,
            );
            let e = u.do_step(0.0, 0.1).unwrap_err();
            assert_eq!(
                (e.status, e.call, e.time, e.instance.as_str()),
                (
                    status,
                    "fmi2DoStep",
                    Some(0.0),
                    format!("fail{fail}").as_str()
                )
            );
            (u, e)
        };
        let (mut u, _) = expect(1, Status::Pending);
        let e = u.do_step(0.0, 0.1).unwrap_err();
        assert!(e.message.contains("unusable"), "{e}");
        let (_, e) = expect(2, Status::Invalid(7));
        assert!(e.to_string().contains("invalid status code 7"), "{e}");
        // The FMU logs "step failed at t = %g" with a NULL category.
        let (mut u, e) = expect(3, Status::Error);
        assert_eq!(
            e.to_string(),
            "instance 'fail3': fmi2DoStep at t = 0 s returned fmi2Error: step failed at t = 0"
        );
        assert!(
            u.do_step(0.1, 0.1)
                .unwrap_err()
                .message
                .contains("unusable after fmi2DoStep returned fmi2Error")
        );
        u.terminate().unwrap();
        // Discard leaves the instance usable: the next call reaches the FMU again.
        let (mut u, e) = expect(4, Status::Discard);
        assert!(
            e.message.contains("the FMU did not ask to terminate"),
            "a discard that is no request to stop is an error that says so: {e}"
        );
        assert_eq!(u.do_step(0.0, 0.1).unwrap_err().status, Status::Discard);
        // The FMU logs its reason with status fmi2OK and then fails: the reason is the message.
        let (_, e) = expect(12, Status::Error);
        assert_eq!(e.message, "the reason: k = 1 is out of range");
        let (_, _) = expect(8, Status::Fatal);
        // A warning is not an error.
        let mut u = start(&fmu, "warn", Interface::CoSimulation, &[], 6);
        u.do_step(0.0, 0.1).unwrap();
    });
}

#[test]
fn model_exchange_reports_fmu_failures_and_termination() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let mut u = start(&fmu, "me-fail", Interface::ModelExchange, &[], 5);
        let h = 0.1;
        run(&mut *u, h, 0, 5);
        let e = u.do_step(0.5, h).unwrap_err();
        assert_eq!(
            (e.call, e.status, e.message.as_str()),
            ("fmi2GetDerivatives", Status::Error, "derivative blew up")
        );
        assert!(e.time.is_some_and(|t| t > 0.5 && t <= 0.6), "{e}");

        // fail = 7: terminateSimulation at the first reset, t = ln 2 (a state event inside
        // the step [0.6, 0.7]): a normal end at that time, with the reset state readable.
        let mut u = start(&fmu, "me-stop", Interface::ModelExchange, &[], 7);
        let (i, end) = (0..10)
            .map(|i| (i, u.do_step(i as f64 * h, h).unwrap()))
            .find(|(_, e)| *e != StepEnd::Completed)
            .expect("termination");
        assert_eq!(i, 6);
        let StepEnd::Terminated { time } = end else {
            unreachable!()
        };
        assert!((time - 2f64.ln()).abs() < 1e-6, "{time}");
        assert_eq!(real(&mut *u, X), 1.0, "x was reset at the event");
        assert_eq!(
            u.do_step(0.7, h).unwrap(),
            StepEnd::Terminated { time },
            "a stopped unit stays at its time"
        );
        u.terminate().unwrap();
    });
}

#[test]
fn a_request_to_terminate_is_a_normal_end_in_both_interfaces() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        // fail = 11: the simulation ends at t_event = 0.25, on a communication point with
        // h = 0.05 and inside the step [0.2, 0.3] with h = 0.1.
        for interface in [Interface::CoSimulation, Interface::ModelExchange] {
            for h in [0.05, 0.1] {
                let mut u = start(&fmu, "stair", interface, &[], 11);
                let mut ends = Vec::new();
                for i in 0..10 {
                    match u.do_step(i as f64 * h, h).unwrap() {
                        StepEnd::Completed => continue,
                        StepEnd::Terminated { time } => {
                            ends.push((i, time));
                            break;
                        }
                    }
                }
                let steps = if h == 0.05 { 4 } else { 2 };
                assert_eq!(ends.len(), 1, "{interface:?}, h = {h}: {ends:?}");
                let (i, time) = ends[0];
                assert_eq!(i, steps, "{interface:?}, h = {h}");
                assert!((time - 0.25).abs() < 1e-9, "{interface:?}, h = {h}: {time}");
                // The outputs are those of t = 0.25: x = e^{-0.25}.
                let x = real(&mut *u, X);
                assert!(
                    (x - (-0.25f64).exp()).abs() < 1e-7,
                    "{interface:?}: x = {x}"
                );
                let mut ticked = [false];
                u.get_boolean(&[TICKED], &mut ticked).unwrap();
                assert!(ticked[0]);
                u.terminate().unwrap();
            }
        }
    });
}

#[test]
fn bad_arguments_are_refused_without_calling_the_fmu() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let mut u = start(&fmu, "args", Interface::CoSimulation, &[], 0);
        let mut one = [0i32; 1];
        let e = u.get_integer(&[CROSSINGS, FAIL], &mut one).unwrap_err();
        assert_eq!(e.call, "fmi2GetInteger");
        assert!(e.message.contains("2 value references but 1 values"), "{e}");
        let mut b = [false; 3];
        assert!(u.get_boolean(&[TICKED], &mut b).is_err());
        assert!(u.set_boolean(&[TICKED, TICKED], &[true]).is_err());
        let e = u.get_real(&[99], &mut [0.0]).unwrap_err();
        assert!(e.message.contains("value reference 99"), "{e}");
        assert!(u.do_step(0.0, 0.0).is_err(), "h = 0 is refused");
        assert!(u.do_step(0.0, f64::NAN).is_err());
        // Still usable afterwards.
        u.do_step(0.0, 0.1).unwrap();
        let mut me = start(&fmu, "me-args", Interface::ModelExchange, &[], 0);
        let e = me.do_step(0.5, 0.1).unwrap_err();
        assert!(e.message.contains("unit is at t = 0"), "{e}");
    });
}

#[test]
fn units_can_run_on_another_thread() {
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let mut u = fmu
            .instantiate_send("thread", Interface::ModelExchange, &UnitOptions::default())
            .unwrap();
        let x = std::thread::spawn(move || {
            u.setup_experiment(0.0, None, None).unwrap();
            u.enter_initialization().unwrap();
            u.set_real(&[LEVEL], &[-1.0]).unwrap();
            u.exit_initialization().unwrap();
            run(&mut *u, 0.1, 0, 10);
            real(&mut *u, X)
        })
        .join()
        .unwrap();
        // Default experiment tolerance 1e-8.
        assert!((x - (-1.0f64).exp()).abs() < 1e-7);
    });
}

/// Records of target "fmu", captured by a process-wide test logger.
fn captured() -> &'static Mutex<Vec<(log::Level, String)>> {
    struct Capture(Mutex<Vec<(log::Level, String)>>);
    impl log::Log for Capture {
        fn enabled(&self, _: &log::Metadata) -> bool {
            true
        }
        fn log(&self, r: &log::Record) {
            if r.target() == "fmu" {
                self.0
                    .lock()
                    .unwrap()
                    .push((r.level(), r.args().to_string()));
            }
        }
        fn flush(&self) {}
    }
    static LOGGER: OnceLock<&'static Capture> = OnceLock::new();
    let logger = LOGGER.get_or_init(|| {
        let l: &'static Capture = Box::leak(Box::new(Capture(Mutex::new(Vec::new()))));
        let _ = log::set_logger(l);
        log::set_max_level(log::LevelFilter::Trace);
        l
    });
    &logger.0
}

#[test]
fn fmu_messages_reach_the_log_with_instance_and_category() {
    with_probe(|dir| {
        let log = captured();
        let fmu = Fmu::load(dir).unwrap();
        let mut u = start(&fmu, "logged", Interface::CoSimulation, &[], 6);
        u.do_step(0.0, 0.1).unwrap();
        let records = log.lock().unwrap();
        assert!(
            records.iter().any(|(l, m)| *l == log::Level::Warn
                && m == "[logged] [logStatusWarning] just a warning"),
            "{records:?}"
        );
    });
}

#[test]
fn import_errors_name_the_file_and_the_problem() {
    with_probe(|dir| {
        let root = scratch("errors");
        let text = |r: Result<Fmu, ImportError>| r.map(|_| ()).unwrap_err().to_string();

        let missing = root.join("nope.fmu");
        let e = text(Fmu::load(&missing));
        assert!(e.contains("nope.fmu"), "{e}");

        let corrupt = root.join("corrupt.fmu");
        fs::write(&corrupt, b"PK\x03\x04 this is not a zip archive").unwrap();
        let e = Fmu::load(&corrupt).unwrap_err();
        assert!(matches!(e, ImportError::CorruptArchive { .. }), "{e}");
        assert!(e.to_string().contains("corrupt.fmu"), "{e}");

        let no_md = root.join("no_md");
        copy_dir(dir, &no_md);
        fs::remove_file(no_md.join("modelDescription.xml")).unwrap();
        let e = Fmu::load(&no_md).unwrap_err();
        assert!(
            matches!(e, ImportError::MissingModelDescription { .. })
                && e.to_string().contains("no_md"),
            "{e}"
        );
        let zipped = root.join("no_md.fmu");
        zip_dir(&no_md, &zipped);
        let e = Fmu::load(&zipped).unwrap_err();
        assert!(
            matches!(e, ImportError::MissingModelDescription { .. })
                && e.to_string().contains("no_md.fmu"),
            "{e}"
        );

        let no_bin = root.join("no_bin");
        copy_dir(dir, &no_bin);
        fs::remove_file(no_bin.join("binaries/linux64/probe.so")).unwrap();
        let e = Fmu::load(&no_bin).unwrap_err();
        assert!(matches!(e, ImportError::MissingBinary { .. }), "{e}");
        let s = e.to_string();
        assert!(
            s.contains("no_bin") && s.contains("binaries/linux64/probe.so"),
            "{s}"
        );

        let libm = [
            "/lib/x86_64-linux-gnu/libm.so.6",
            "/usr/lib/x86_64-linux-gnu/libm.so.6",
            "/lib64/libm.so.6",
        ]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
        .expect("a libm.so.6 in /lib or /usr/lib (the C library's maths part)");
        {
            let other = root.join("other_lib");
            copy_dir(dir, &other);
            fs::copy(libm, other.join("binaries/linux64/probe.so")).unwrap();
            let e = Fmu::load(&other).unwrap_err();
            assert!(matches!(e, ImportError::MissingSymbols { .. }), "{e}");
            let s = e.to_string();
            assert!(
                s.contains("other_lib")
                    && s.contains("fmi2DoStep")
                    && s.contains("fmi2Instantiate"),
                "{s}"
            );
        }

        // An FMI 2.0 document that declares fmiVersion 3.0 is read as FMI 3.0, and refused
        // for the first FMI 2.0 element it holds.
        let fmi3 = root.join("fmi3");
        copy_dir(dir, &fmi3);
        let md = fmi3.join("modelDescription.xml");
        fs::write(
            &md,
            fs::read_to_string(&md)
                .unwrap()
                .replace(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#)
                .replace(r#"guid="{probe-guid-1}""#, r#"instantiationToken="{x}""#),
        )
        .unwrap();
        let e = text(Fmu::load(&fmi3));
        assert!(
            e.contains(
                "<ModelVariables> holds <ScalarVariable>, which is no FMI 3.0 variable type"
            ),
            "{e}"
        );

        let wrong_guid = root.join("wrong_guid");
        copy_dir(dir, &wrong_guid);
        let md = wrong_guid.join("modelDescription.xml");
        fs::write(
            &md,
            fs::read_to_string(&md)
                .unwrap()
                .replace("{probe-guid-1}", "{other-guid}"),
        )
        .unwrap();
        let fmu = Fmu::load(&wrong_guid).unwrap();
        let e = fmu
            .instantiate("g", Interface::CoSimulation, &UnitOptions::default())
            .map(|_| ())
            .unwrap_err();
        assert!(matches!(e, ImportError::Instantiation { .. }), "{e}");
        let s = e.to_string();
        assert!(
            s.contains("wrong_guid") && s.contains("wrong GUID {other-guid}"),
            "{s}"
        );

        let me_only = root.join("me_only");
        copy_dir(dir, &me_only);
        let md = me_only.join("modelDescription.xml");
        let xml = fs::read_to_string(&md).unwrap();
        let cs_line = xml
            .lines()
            .find(|l| l.contains("<CoSimulation"))
            .unwrap()
            .to_owned();
        fs::write(&md, xml.replace(&cs_line, "")).unwrap();
        let fmu = Fmu::load(&me_only).unwrap();
        assert_eq!(fmu.info().cs_model_identifier, None);
        let e = fmu
            .instantiate("cs", Interface::CoSimulation, &UnitOptions::default())
            .map(|_| ())
            .unwrap_err();
        assert!(matches!(e, ImportError::UnsupportedInterface { .. }), "{e}");
        assert!(
            e.to_string().contains("me_only") && e.to_string().contains("CoSimulation"),
            "{e}"
        );
        assert!(
            fmu.instantiate("me", Interface::ModelExchange, &UnitOptions::default())
                .is_ok()
        );

        let bad_xml = root.join("bad_xml");
        copy_dir(dir, &bad_xml);
        let md = bad_xml.join("modelDescription.xml");
        fs::write(
            &md,
            fs::read_to_string(&md)
                .unwrap()
                .replace(r#"valueReference="7""#, r#"valueReference="seven""#),
        )
        .unwrap();
        let s = text(Fmu::load(&bad_xml));
        assert!(
            s.contains("bad_xml") && s.contains("variable 'x0'") && s.contains("seven"),
            "{s}"
        );
    });
}

/// canBeInstantiatedOnlyOncePerProcess: one live instance per loaded copy of the library. A
/// directory is one copy however often it is loaded; each load of an archive unpacks its own.
#[test]
fn an_fmu_that_allows_one_instance_per_process_gets_one_per_loaded_copy() {
    with_probe(|dir| {
        let root = scratch("once-per-process");
        let once = root.join("once");
        copy_dir(dir, &once);
        let md = once.join("modelDescription.xml");
        let xml = fs::read_to_string(&md).unwrap();
        let marked = xml.replace(
            r#"<CoSimulation modelIdentifier="probe""#,
            r#"<CoSimulation modelIdentifier="probe" canBeInstantiatedOnlyOncePerProcess="true""#,
        );
        assert_ne!(marked, xml, "the fixture's <CoSimulation> element moved");
        fs::write(&md, marked).unwrap();
        let opts = UnitOptions::default();

        let fmu = Fmu::load(&once).unwrap();
        assert!(fmu.info().once_per_process);
        assert!(!Fmu::load(dir).unwrap().info().once_per_process);
        let first = fmu
            .instantiate("first", Interface::CoSimulation, &opts)
            .unwrap();
        refused_named(
            fmu.instantiate("second", Interface::CoSimulation, &opts),
            "first",
        );
        // The same directory loaded again is the same library.
        let again = Fmu::load(&once).unwrap();
        refused_named(
            again.instantiate("second", Interface::ModelExchange, &opts),
            "first",
        );
        drop(first);
        let mut second = again
            .instantiate("second", Interface::CoSimulation, &opts)
            .unwrap();
        second.setup_experiment(0.0, None, None).unwrap();

        // Two loads of the archive: two copies, an instance each at the same time.
        let archive = root.join("once.fmu");
        zip_dir(&once, &archive);
        let (a, b) = (Fmu::load(&archive).unwrap(), Fmu::load(&archive).unwrap());
        let mut units: Vec<Box<dyn CoSimUnit>> = [&a, &b]
            .iter()
            .map(|f| start(f, "copy", Interface::CoSimulation, &[(K, 2.0)], 0))
            .collect();
        refused_named(
            a.instantiate("third", Interface::CoSimulation, &opts),
            "copy",
        );
        for u in &mut units {
            run(u.as_mut(), 0.01, 0, 10);
        }
        // Both computed the same trajectory, each in its own copy.
        let x: Vec<f64> = units.iter_mut().map(|u| real(u.as_mut(), X)).collect();
        assert!(
            x[0].is_finite() && x[0].to_bits() == x[1].to_bits(),
            "{x:?}"
        );
    });
}

fn refused_named(r: Result<Box<dyn CoSimUnit>, ImportError>, live: &str) {
    let e = r
        .err()
        .expect("a second live instance must be refused")
        .to_string();
    assert!(
        e.contains("canBeInstantiatedOnlyOncePerProcess") && e.contains(&format!("'{live}'")),
        "{e}"
    );
}

/// x(t) of the probe with its events out of reach (`level` far below, `t_event` after the
/// run), integrated by `solver`
/// to t = 1 s in communication steps of `h`, the solver's own step at most `h` too.
fn decay_with(solver: fmi_import::MeSolver, h: f64, tolerance: f64) -> f64 {
    let mut x = f64::NAN;
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let opts = UnitOptions {
            tolerance: Some(tolerance),
            max_solver_step: Some(h),
            solver,
            ..Default::default()
        };
        let mut u = fmu
            .instantiate("dahlquist", Interface::ModelExchange, &opts)
            .unwrap();
        u.setup_experiment(0.0, None, None).unwrap();
        u.enter_initialization().unwrap();
        // t_event (vr 6) beyond the run: its time event would split a step.
        u.set_real(&[LEVEL, 6], &[-1e9, 10.0]).unwrap();
        u.exit_initialization().unwrap();
        let n = (1.0 / h).round() as usize;
        run(u.as_mut(), h, 0, n);
        x = real(u.as_mut(), X);
    });
    x
}

#[test]
fn rk4_and_dopri_integrate_the_decay_each_to_its_order() {
    use fmi_import::MeSolver;
    // dx/dt = -x, x(0) = 1: one classical RK4 step multiplies x by the degree-4 Taylor
    // polynomial of e^-h, so n steps give exactly R(-h)^n; its error is O(h^4).
    let stability = |h: f64| 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
    let mut errors = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let x = decay_with(MeSolver::Rk4, h, 1e-6);
        let n = (1.0 / h).round() as i32;
        let expected = stability(h).powi(n);
        assert!(
            (x - expected).abs() <= 1e-14,
            "rk4, h = {h}: x(1) = {x}, R(-h)^n = {expected}"
        );
        errors.push((x - (-1.0f64).exp()).abs());
    }
    // Halving h divides the error by 2^4 = 16 (fourth order).
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (14.0..18.0).contains(&ratio),
            "rk4 error ratio {ratio}: {errors:?}"
        );
    }
    // Dormand-Prince under its tolerance, whatever the step: far more exact than RK4 at
    // h = 0.1 (error ~3e-7), within 1e-8 of e^-1 at rtol 1e-10.
    let x = decay_with(MeSolver::Dopri, 0.1, 1e-10);
    assert!(
        (x - (-1.0f64).exp()).abs() < 1e-8 && errors[0] > 1e-7,
        "dopri x(1) = {x}, rk4 error at h = 0.1: {}",
        errors[0]
    );
    assert_eq!(MeSolver::from_name("rk4"), Some(MeSolver::Rk4));
    assert_eq!(MeSolver::default().name(), "dopri");
}

#[test]
fn every_call_is_logged_with_arguments_and_status_as_fmpy_prints_them() {
    #[derive(Clone, Default)]
    struct Buf(std::sync::Arc<Mutex<Vec<u8>>>);
    impl std::io::Write for Buf {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let buf = Buf::default();
    with_probe(|dir| {
        let fmu = Fmu::load(dir).unwrap();
        let opts = UnitOptions {
            call_log: Some(fmi_import::CallLog::new(buf.clone())),
            ..Default::default()
        };
        let mut u = fmu
            .instantiate("p", Interface::CoSimulation, &opts)
            .unwrap();
        u.setup_experiment(0.0, Some(0.2), None).unwrap();
        u.enter_initialization().unwrap();
        u.set_real(&[K], &[2.0]).unwrap();
        u.exit_initialization().unwrap();
        u.do_step(0.0, 0.1).unwrap();
        real(u.as_mut(), X);
        u.terminate().unwrap();
    });
    let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The component's address differs each run; everything else is fixed.
    let c = lines[1]
        .split_once("(c=")
        .and_then(|(_, r)| r.split_once(','))
        .map(|(c, _)| c)
        .expect("a component");
    assert!(
        lines[0].starts_with(
            "[p] fmi2Instantiate(instanceName=\"p\", fmuType=1, guid=\"{probe-guid-1}\""
        ) && lines[0].ends_with(&format!("-> {c}")),
        "{text}"
    );
    let x1 = (-0.2f64).exp(); // the probe's CS step is exact: x(0.1) = e^(-k 0.1), k = 2
    let mut got = vec![];
    for l in &lines[1..] {
        got.push(l.replace(c, "C"));
    }
    let expected = [
        "[p] fmi2SetupExperiment(c=C, toleranceDefined=0, tolerance=0.0, startTime=0.0, stopTimeDefined=1, stopTime=0.2) -> OK".to_string(),
        "[p] fmi2EnterInitializationMode(c=C) -> OK".into(),
        "[p] fmi2SetReal(c=C, vr=[3], nvr=1, value=[2.0]) -> OK".into(),
        "[p] fmi2ExitInitializationMode(c=C) -> OK".into(),
        "[p] fmi2DoStep(c=C, currentCommunicationPoint=0.0, communicationStepSize=0.1, noSetFMUStatePriorToCurrentPoint=1) -> OK".into(),
        format!("[p] fmi2GetReal(c=C, vr=[0], nvr=1, value=[{x1:?}]) -> OK"),
        "[p] fmi2Terminate(c=C) -> OK".into(),
        "[p] fmi2FreeInstance(c=C)".into(),
    ];
    assert_eq!(got.len(), expected.len(), "{text}");
    for (g, e) in got.iter().zip(&expected) {
        if e.contains("fmi2GetReal") {
            // The probe's step is exact to rounding: compare the value as a number.
            let v: f64 = g
                .rsplit_once("value=[")
                .unwrap()
                .1
                .split(']')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!((v - x1).abs() < 1e-12, "{g}");
        } else {
            assert_eq!(g, e);
        }
    }
}
