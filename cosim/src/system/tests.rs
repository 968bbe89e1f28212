//! The master against small in-crate units with known closed-loop solutions.

use super::*;
use crate::signal::{InterpolationRule, Signal};
use crate::steer::{Change, Steering};
use crate::testing::{Fake, gain, integrator, logs, var};
use crate::unit::OutputDependencies;

/// Runs `sys` from `t0` to `stop` at step `h` on the plan the system chooses.
fn run(
    sys: &mut System,
    t0: f64,
    stop: f64,
    h: f64,
    sink: &mut ResultSink,
) -> Result<RunStats, RunError> {
    let plan = sys.plan(t0, stop, h);
    sys.run(plan, sink, &mut |_| std::ops::ControlFlow::Continue(()))
}

fn loop_spec(order: Order, k: f64, x0: f64) -> SystemSpec {
    let mut plant = integrator("plant");
    plant.values[0] = x0; // y starts at x0 (as the FMU's start would)
    SystemSpec {
        units: vec![Box::new(plant), Box::new(gain("ctrl", k))],
        connections: vec![
            ("ctrl.u".into(), "plant.u".into()),
            ("plant.y".into(), "ctrl.y".into()),
        ],
        sources: vec![],
        start_values: vec![],
        order,
        sequence: vec!["ctrl".into(), "plant".into()],
        record: vec!["plant.y".into(), "ctrl.u".into()],
        tolerance: None,
        events: Default::default(),
    }
}

#[test]
fn gauss_seidel_closed_loop_matches_the_discrete_solution() {
    let (k, x0, h) = (2.0, 1.5, 0.01);
    let mut sys = System::new(loop_spec(Order::GaussSeidel, k, x0)).unwrap();
    assert_eq!(sys.sequence(), vec!["ctrl", "plant"]);
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, 0.0, 1.0, h, &mut sink).unwrap();
    assert_eq!(stats.steps, 100);
    assert_eq!(sink.trace.len(), 101);
    let y = sink.trace.column("plant.y").unwrap();
    let u = sink.trace.column("ctrl.u").unwrap();
    for (i, (&yi, &ui)) in y.iter().zip(u).enumerate() {
        // Controller first: u_i = −k y_i, y_{i+1} = y_i + h u_i = (1 − k h) y_i.
        let want = x0 * (1.0 - k * h).powi(i as i32);
        assert!((yi - want).abs() < 1e-12, "y[{i}] = {yi}, want {want}");
        // The recorded u at t_{i+1} is the one computed from y_i (sample and hold).
        let want_u = if i == 0 {
            -k * x0
        } else {
            -k * x0 * (1.0 - k * h).powi(i as i32 - 1)
        };
        assert!((ui - want_u).abs() < 1e-12, "u[{i}] = {ui}, want {want_u}");
    }
    // Close to the continuous solution x0 e^{−k t} (first-order method).
    assert!((y[100] - x0 * (-k * 1.0f64).exp()).abs() < 0.01);
}

#[test]
fn jacobi_closed_loop_has_one_step_delay() {
    let (k, x0, h) = (2.0, 1.5, 0.01);
    let mut sys = System::new(loop_spec(Order::Jacobi, k, x0)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.5, h, &mut sink).unwrap();
    let y = sink.trace.column("plant.y").unwrap();
    // Both read the outputs of t_i: the plant sees u = −k y_{i−1} (u from init at step 0).
    let mut want = vec![x0, x0 - k * h * x0];
    for i in 1..50 {
        let next = want[i] - k * h * want[i - 1];
        want.push(next);
    }
    for (i, (a, b)) in y.iter().zip(&want).enumerate() {
        assert!((a - b).abs() < 1e-12, "y[{i}] = {a}, want {b}");
    }
}

#[test]
fn communication_points_are_not_accumulated() {
    let (t0, h) = (0.3, 0.1);
    let mut sys = System::new(loop_spec(Order::GaussSeidel, 1.0, 1.0)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, t0, t0 + 1000.0 * h, h, &mut sink).unwrap();
    assert_eq!(stats.steps, 1000);
    for (i, &t) in sink.trace.time().iter().enumerate() {
        assert_eq!(
            t.to_bits(),
            (t0 + i as f64 * h).to_bits(),
            "time of row {i}"
        );
    }
    // Accumulating t += h would drift: 0.3 + 0.1 + … differs from 0.3 + 1000·0.1.
    let acc = (0..1000).fold(t0, |t, _| t + h);
    assert_ne!(acc.to_bits(), (t0 + 1000.0 * h).to_bits());
}

#[test]
fn start_values_sources_and_initialization_propagation() {
    // A source drives the integrator input; the parameter x0 is set twice (last one wins).
    let plant = integrator("plant");
    let spec = SystemSpec {
        units: vec![Box::new(plant)],
        connections: vec![],
        sources: vec![Source {
            name: "u_src".into(),
            signal: Signal::new(vec![0.0, 0.5], vec![1.0, -2.0]).unwrap(),
            targets: vec!["plant.u".into()],
            rule: InterpolationRule::Given,
        }],
        start_values: vec![
            ("plant.x0".into(), StartValue::Real(3.0)),
            ("plant.x0".into(), StartValue::Integer(4)),
        ],
        order: Order::GaussSeidel,
        sequence: vec![],
        record: vec!["u_src".into(), "plant.y".into(), "plant.x0".into()],
        tolerance: None,
        events: Default::default(),
    };
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap();
    // Last start value wins.
    assert_eq!(sink.trace.column("plant.x0").unwrap()[0], 4.0);
    // ∫u: 0.5·1 + 0.5·(−2) = −0.5 from y(0) = 0.
    let y = sink.trace.column("plant.y").unwrap();
    assert!((y[10] - (-0.5)).abs() < 1e-12, "{}", y[10]);
    assert_eq!(sink.trace.column("u_src").unwrap()[5], -2.0);
    assert_eq!(sink.trace.column("u_src").unwrap()[4], 1.0);
}

/// A unit whose Real, Integer and Boolean variables share value references (unique per type
/// only, FMI 2.0 §2.2.7): y = u + 10·n + 100·on after each step.
fn shared_vrs(name: &str) -> Fake {
    use Causality::*;
    let mut f = Fake::new(
        name,
        vec![
            var("u", 0, VarType::Real, Input, Some("0")),
            var("n", 0, VarType::Integer, Input, Some("0")),
            var("on", 0, VarType::Boolean, Parameter, Some("0")),
            var("y", 1, VarType::Real, Output, None),
            var("m", 1, VarType::Integer, Output, None),
            var("b", 1, VarType::Boolean, Output, None),
        ],
    );
    f.step = Box::new(|v, _, _| {
        v[3] = v[0] + 10.0 * v[1] + 100.0 * v[2];
        v[4] = v[1];
        v[5] = v[2];
        Ok(())
    });
    f
}

#[test]
fn start_values_of_different_types_with_one_value_reference_all_apply() {
    let sets = [
        ("s.on", StartValue::Boolean(true)),
        ("s.u", StartValue::Real(0.25)),
        ("s.n", StartValue::Integer(3)),
    ];
    // Every order of the three settings gives the same run.
    for order in [[0, 1, 2], [1, 0, 2], [2, 1, 0], [1, 2, 0]] {
        let spec = SystemSpec {
            units: vec![Box::new(shared_vrs("s"))],
            connections: vec![],
            sources: vec![],
            start_values: order
                .iter()
                .map(|&i| (sets[i].0.to_string(), sets[i].1.clone()))
                .collect(),
            order: Order::GaussSeidel,
            sequence: vec![],
            record: vec!["s.y".into(), "s.m".into(), "s.b".into()],
            tolerance: None,
            events: Default::default(),
        };
        let mut sys = System::new(spec).unwrap();
        let mut sink = ResultSink::in_memory(sys.column_names());
        run(&mut sys, 0.0, 0.1, 0.1, &mut sink).unwrap();
        let last = |c: &str| sink.trace.column(c).unwrap()[1];
        assert_eq!(
            (last("s.y"), last("s.m"), last("s.b")),
            (130.25, 3.0, 1.0),
            "settings in order {order:?}"
        );
    }
}

#[test]
fn connections_of_different_types_with_one_value_reference_are_distinct() {
    use Causality::*;
    // The source unit's outputs share vr 0 across the three types, and so do the inputs.
    let mut src = Fake::new(
        "src",
        vec![
            var("x", 0, VarType::Real, Output, Some("0.5")),
            var("k", 0, VarType::Integer, Output, Some("4")),
            var("ok", 0, VarType::Boolean, Output, Some("1")),
        ],
    );
    src.step = Box::new(|_, _, _| Ok(()));
    let spec = SystemSpec {
        units: vec![Box::new(src), Box::new(shared_vrs("s"))],
        connections: vec![
            ("src.x".into(), "s.u".into()),
            ("src.k".into(), "s.n".into()),
        ],
        sources: vec![],
        start_values: vec![("s.on".into(), StartValue::Boolean(true))],
        order: Order::GaussSeidel,
        sequence: vec!["src".into(), "s".into()],
        record: vec![
            "src.x".into(),
            "src.k".into(),
            "src.ok".into(),
            "s.y".into(),
        ],
        tolerance: None,
        events: Default::default(),
    };
    let mut sys = System::new(spec).expect("one driver per input, whatever the shared vr");
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.2, 0.1, &mut sink).unwrap();
    let at = |c: &str, i: usize| sink.trace.column(c).unwrap()[i];
    assert_eq!(
        (at("src.x", 0), at("src.k", 0), at("src.ok", 0)),
        (0.5, 4.0, 1.0)
    );
    assert_eq!(at("s.y", 2), 0.5 + 40.0 + 100.0);
}

#[test]
fn initialization_propagates_feedthrough_outputs() {
    // y(0) = 2 reaches the gain during initialization: the t0 row has u = −k·2.
    let mut sys = System::new(loop_spec(Order::GaussSeidel, 3.0, 2.0)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.1, 0.1, &mut sink).unwrap();
    assert_eq!(sink.trace.column("ctrl.u").unwrap()[0], -6.0);
}

#[test]
fn invalid_models_list_every_problem_by_name() {
    let spec = SystemSpec {
        units: vec![
            Box::new(integrator("plant")),
            Box::new(gain("ctrl", 1.0)),
            Box::new(integrator("other")),
        ],
        connections: vec![
            ("ctrl.u".into(), "plant.u".into()),
            ("other.y".into(), "plant.u".into()), // second driver of plant.u
            ("nobody.u".into(), "plant.u".into()), // unknown instance
            ("ctrl.zz".into(), "plant.u".into()), // unknown variable
            ("plant.u".into(), "ctrl.y".into()),  // input as source
            ("ctrl.n".into(), "other.u".into()),  // Integer -> Real
            ("ctrlu".into(), "other.u".into()),   // malformed
        ],
        sources: vec![],
        start_values: vec![
            ("plant.y".into(), StartValue::Real(1.0)),
            ("plant.x0".into(), StartValue::Boolean(true)),
        ],
        order: Order::GaussSeidel,
        sequence: vec!["ghost".into()],
        record: vec!["plant.nope".into(), "no_source".into()],
        tolerance: None,
        events: Default::default(),
    };
    let err = System::new(spec).err().expect("invalid");
    let text = err.to_string();
    let expect = [
        "input 'plant.u' has 2 drivers: ctrl.u, other.y",
        "'nobody.u': unknown instance 'nobody'",
        "instance 'ctrl' (ctrlModel) has no variable 'zz'",
        "'plant.u' is an input; the start of a connection must be an output",
        "connection ctrl.n -> other.u: Integer output cannot drive Real input",
        "'ctrlu' is not of the form instance.variable",
        "cannot set 'plant.y': it is an output",
        "'plant.x0' is Real; true does not fit",
        "sequence names unknown instance 'ghost'",
        "cannot record 'plant.nope'",
        "cannot record 'no_source'",
        "input 'ctrl.y' has no driver and no start value",
    ];
    for e in expect {
        assert!(text.contains(e), "missing «{e}» in:\n{text}");
    }
}

#[test]
fn unconnected_input_with_start_is_accepted() {
    // The integrator's u has a start value: a lone integrator is a valid model.
    let spec = SystemSpec {
        units: vec![Box::new(integrator("plant"))],
        connections: vec![],
        sources: vec![],
        start_values: vec![],
        order: Order::Jacobi,
        sequence: vec![],
        record: vec!["plant.y".into()],
        tolerance: None,
        events: Default::default(),
    };
    assert!(System::new(spec).is_ok());
    // The gain's y has none: an error.
    let spec = SystemSpec {
        units: vec![Box::new(gain("ctrl", 1.0))],
        connections: vec![],
        sources: vec![],
        start_values: vec![],
        order: Order::Jacobi,
        sequence: vec![],
        record: vec![],
        tolerance: None,
        events: Default::default(),
    };
    let err = System::new(spec).err().unwrap();
    assert_eq!(
        err.problems,
        vec!["input 'ctrl.y' has no driver and no start value".to_string()]
    );
    // A start value given by the user is enough, and it is what the input holds.
    let spec = SystemSpec {
        units: vec![Box::new(gain("ctrl", 2.0))],
        connections: vec![],
        sources: vec![],
        start_values: vec![("ctrl.y".into(), StartValue::Real(1.5))],
        order: Order::Jacobi,
        sequence: vec![],
        record: vec!["ctrl.u".into()],
        tolerance: None,
        events: Default::default(),
    };
    let mut sys = System::new(spec).expect("the user's start value drives the input");
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.1, 0.1, &mut sink).unwrap();
    assert_eq!(sink.trace.column("ctrl.u").unwrap()[1], -3.0);
}

#[test]
fn failing_unit_stops_the_run_naming_it_and_keeps_partial_results() {
    let mut plant = integrator("plant");
    plant.step = Box::new(|v, t, h| {
        if t >= 0.25 - 1e-12 {
            return Err("solver diverged".into());
        }
        v[0] += h * v[1];
        Ok(())
    });
    let mut spec = loop_spec(Order::GaussSeidel, 1.0, 1.0);
    spec.units[0] = Box::new(plant);
    let mut sys = System::new(spec).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.csv");
    let mut sink = ResultSink::with_csv(sys.column_names(), &path).unwrap();
    let err = run(&mut sys, 0.0, 1.0, 0.05, &mut sink).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("instance 'plant'")
            && text.contains("fmi2DoStep")
            && text.contains("t = 0.25"),
        "{text}"
    );
    assert!(text.contains("solver diverged"), "{text}");
    // Rows at 0, 0.05, …, 0.25 (the step from 0.25 failed), all on disk without closing.
    let csv = std::fs::read_to_string(&path).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    assert!(csv.lines().last().unwrap().starts_with("0.25,"));
}

#[test]
fn non_finite_output_is_named_with_its_time() {
    let mut plant = integrator("plant");
    plant.step = Box::new(|v, t, h| {
        v[0] = if t + h >= 0.3 - 1e-12 {
            f64::NAN
        } else {
            v[0] + h * v[1]
        };
        Ok(())
    });
    let mut spec = loop_spec(Order::GaussSeidel, 1.0, 1.0);
    spec.units[0] = Box::new(plant);
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let err = run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap_err();
    match &err {
        RunError::NonFinite {
            instance,
            variable,
            value,
            time,
        } => {
            assert_eq!((instance.as_str(), variable.as_str()), ("plant", "y"));
            assert!(value.is_nan());
            assert!((time - 0.3).abs() < 1e-12);
        }
        other => panic!("unexpected {other}"),
    }
    assert!(
        err.to_string()
            .contains("variable 'y' of instance 'plant' is NaN at t = 0.3"),
        "{err}"
    );
    assert_eq!(sink.trace.len(), 3, "rows at 0, 0.1, 0.2");
}

/// The loop of [`loop_spec`] whose plant output turns `bad` with the step that reaches 0.3 s.
fn loop_turning(bad: f64, order: Order, record: &[&str]) -> System {
    let mut plant = integrator("plant");
    plant.step = Box::new(move |v, t, h| {
        v[0] = if t + h >= 0.3 - 1e-12 {
            bad
        } else {
            v[0] + h * v[1]
        };
        Ok(())
    });
    let mut spec = loop_spec(order, 1.0, 1.0);
    spec.units[0] = Box::new(plant);
    spec.record = record.iter().map(|s| s.to_string()).collect();
    System::new(spec).unwrap()
}

#[test]
fn a_value_turning_infinite_ends_the_run_whether_recorded_or_only_passed_on() {
    for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        for order in [Order::GaussSeidel, Order::Jacobi] {
            // Recorded and connected; connected only (the controller's u is the one column).
            for record in [&["plant.y", "ctrl.u"][..], &["ctrl.u"]] {
                let mut sys = loop_turning(bad, order, record);
                let mut sink = ResultSink::in_memory(sys.column_names());
                let err = run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap_err();
                match &err {
                    RunError::NonFinite {
                        instance,
                        variable,
                        value,
                        time,
                    } => {
                        assert_eq!((instance.as_str(), variable.as_str()), ("plant", "y"));
                        assert_eq!(value.to_bits(), bad.to_bits(), "{value}");
                        assert!((time - 0.3).abs() < 1e-12, "{time}");
                    }
                    other => panic!("{order:?} {record:?}: unexpected {other}"),
                }
                // The rows of 0, 0.1 and 0.2, and none with the value.
                assert_eq!(sink.trace.len(), 3, "{order:?} {record:?}");
                assert!(sink.trace.time().last() < Some(&0.25));
            }
        }
    }
    // Recorded only: a lone unit, connected to nothing.
    let mut lone = integrator("plant");
    lone.step = Box::new(|v, t, _| {
        v[0] = if t >= 0.5 - 1e-12 { f64::INFINITY } else { t };
        Ok(())
    });
    let mut spec = spec_of(vec![Box::new(lone)], &[]);
    spec.record = vec!["plant.y".into()];
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let err = run(&mut sys, 0.0, 1.0, 0.25, &mut sink).unwrap_err();
    assert_eq!(
        err.to_string(),
        "variable 'y' of instance 'plant' is inf at t = 0.75 s"
    );
    assert_eq!(sink.trace.time(), [0.0, 0.25, 0.5]);
}

/// A linear table from 0 to −1.7e308 to 1.7e308: finite breakpoints whose interpolation
/// overflows from 0.5 s (at 0.5 itself inf · 0 is NaN, after it inf).
fn overflowing_source() -> Source {
    Source {
        name: "u_src".into(),
        signal: Signal::new(vec![0.0, 0.5, 1.0], vec![0.0, -1.7e308, 1.7e308])
            .unwrap()
            .interpolated(Interpolation::Linear),
        targets: vec!["plant.u".into()],
        rule: InterpolationRule::Given,
    }
}

#[test]
fn a_source_whose_interpolation_overflows_ends_the_run_naming_it_and_its_time() {
    // Recorded, the source fails on its row of 0.5 s; fed only, at the step from 0.5 s (whose
    // start row holds the plant's finite value).
    for (record, rows) in [(vec!["u_src", "plant.y"], 5), (vec!["plant.y"], 6)] {
        let mut spec = spec_of(vec![Box::new(integrator("plant"))], &[]);
        spec.sources = vec![overflowing_source()];
        spec.record = record.iter().map(|s| s.to_string()).collect();
        let mut sys = System::new(spec).unwrap();
        let mut sink = ResultSink::in_memory(sys.column_names());
        let err = run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap_err();
        assert_eq!(
            err.to_string(),
            "source 'u_src' (driving plant.u) is NaN at t = 0.5 s",
            "{record:?}"
        );
        assert_eq!(sink.trace.len(), rows, "{record:?}");
        // Every row kept is finite; y(0.4) = 1 + 0.1 (u(0) + … + u(0.3)), u(t) = −1.7e308 · 2t.
        for name in sink.trace.names() {
            let c = sink.trace.column(name).unwrap();
            assert!(c.iter().all(|x| x.is_finite()), "{record:?} {name}");
        }
        let y4 = sink.trace.column("plant.y").unwrap()[4];
        let want = 1.0 - 1.7e308 * 0.1 * 2.0 * (0.1 + 0.2 + 0.3);
        assert!((y4 - want).abs() <= 1e-12 * want.abs(), "{y4} vs {want}");
    }
}

#[test]
fn a_ramp_that_would_overflow_is_refused_and_the_run_goes_on() {
    let mut spec = spec_of(vec![Box::new(integrator("plant"))], &[]);
    spec.sources = vec![Source {
        name: "u_src".into(),
        signal: Signal::new(vec![0.0], vec![-1.7e308]).unwrap(),
        targets: vec!["plant.u".into()],
        rule: InterpolationRule::Given,
    }];
    spec.record = vec!["u_src".into()];
    let mut sys = System::new(spec).unwrap();
    let outcomes: Outcomes = std::rc::Rc::default();
    sys.set_steering(Box::new(Script {
        pending: vec![(0.5, source("u_src", 1.7e308, 1.0))],
        outcomes: std::rc::Rc::clone(&outcomes),
    }));
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.25, &mut sink).unwrap();
    let got = outcomes.borrow();
    assert_eq!(
        got[0].2,
        Err("u_src: a ramp from -1.7e308 to 1.7e308 overflows; step there (ramp 0)".into())
    );
    assert!(
        sink.trace
            .column("u_src")
            .unwrap()
            .iter()
            .all(|&u| u == -1.7e308)
    );
}

#[test]
fn a_value_a_display_unit_carries_beyond_any_number_is_refused() {
    use crate::unit::DisplayUnit;
    let mut v = var("x", 0, VarType::Real, Causality::Parameter, Some("1"));
    v.unit = Some("m".into());
    v.display_units = vec![DisplayUnit {
        name: "Mm".into(),
        factor: 1e-6,
        offset: 0.0,
    }];
    let text = |s: &str| StartValue::Text(s.into());
    assert_eq!(convert(&v, "a.x", &text("2 Mm")), Ok(Value::Real(2e6)));
    assert_eq!(
        convert(&v, "a.x", &text("1e305 Mm")),
        Err("'a.x' = 1e305 Mm is inf in m".into())
    );
}

#[test]
fn order_parses_and_steps_count() {
    assert_eq!("jacobi".parse::<Order>(), Ok(Order::Jacobi));
    assert_eq!("gauss-seidel".parse::<Order>(), Ok(Order::GaussSeidel));
    assert!("random".parse::<Order>().unwrap_err().contains("random"));
    let whole = |t0, stop, h| StepPlan::new(t0, stop, h).whole;
    assert_eq!(whole(0.0, 60.0, 1e-3), 60_000);
    assert_eq!(
        StepPlan::new(0.0, 60.0, 1e-3).last,
        None,
        "rounding is no partial step"
    );
    assert_eq!(whole(0.0, 1.0, 0.3), 3);
    assert_eq!(whole(0.0, 1.0, 0.0), 0);
    assert_eq!(whole(1.0, 0.0, 0.1), 0);
    let p = StepPlan::new(0.0, 1.0, 0.3);
    assert_eq!(p.steps(), 4);
    assert!((p.last.unwrap() - 0.1).abs() < 1e-15);
    assert_eq!(p.step(3).0, 0.8999999999999999, "t0 + 3 h, not accumulated");
    assert_eq!(
        (p.point(4), p.end()),
        (1.0, 1.0),
        "the last point is the stop time"
    );
}

#[test]
fn a_unit_asking_to_terminate_on_a_communication_point_ends_the_run_with_a_whole_row() {
    // The controller steps first and stops at 0.3; the plant still completes [0.2, 0.3].
    let (k, x0, h) = (2.0, 1.5, 0.1);
    let mut spec = loop_spec(Order::GaussSeidel, k, x0);
    let mut ctrl = gain("ctrl", k);
    ctrl.terminate_at = Some(0.3);
    spec.units[1] = Box::new(ctrl);
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, 0.0, 1.0, h, &mut sink).unwrap();
    assert_eq!(
        (stats.steps, stats.rows, stats.end_time),
        (3, 4, 0.30000000000000004)
    );
    let t = stats.terminated.expect("terminated");
    assert_eq!(
        (t.instance.as_str(), t.time, t.recorded),
        ("ctrl", 0.3, true)
    );
    assert!(
        t.to_string()
            .contains("instance 'ctrl' asked to end the simulation at t = 0.3 s")
    );
    let y = sink.trace.column("plant.y").unwrap();
    assert_eq!(y.len(), 4);
    assert!(
        (y[3] - x0 * (1.0 - k * h).powi(3)).abs() < 1e-12,
        "the plant stepped to 0.3"
    );
}

#[test]
fn a_stop_inside_a_step_records_the_lone_unit_at_its_time_only() {
    // A lone integrator (y' = 1) stopping at 0.25 in the step [0.2, 0.3]: its row is at 0.25.
    let spec = |units: Vec<Box<dyn CoSimUnit>>, record: Vec<String>| SystemSpec {
        units,
        connections: vec![],
        sources: vec![],
        start_values: vec![("plant.u".into(), StartValue::Real(1.0))],
        order: Order::GaussSeidel,
        sequence: vec![],
        record,
        tolerance: None,
        events: Default::default(),
    };
    let mut plant = integrator("plant");
    plant.terminate_at = Some(0.25);
    let mut sys = System::new(spec(vec![Box::new(plant)], vec!["plant.y".into()])).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap();
    assert_eq!(sink.trace.time().last(), Some(&0.25));
    assert!((sink.trace.column("plant.y").unwrap()[3] - 0.25).abs() < 1e-12);
    assert!(stats.terminated.unwrap().recorded);

    // A stop at the step's start (its row is already there) adds no second row of that time.
    let mut plant = integrator("plant");
    plant.terminate_at = Some(0.2);
    let mut sys = System::new(spec(vec![Box::new(plant)], vec!["plant.y".into()])).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, 0.0, 1.0, 0.2, &mut sink).unwrap();
    assert_eq!(
        sink.trace.time(),
        &[0.0, 0.2],
        "the step [0, 0.2] ends at 0.2"
    );
    let mut plant = integrator("plant");
    plant.terminate_at = Some(0.0);
    let mut sys = System::new(spec(vec![Box::new(plant)], vec!["plant.y".into()])).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats2 = run(&mut sys, 0.0, 1.0, 0.2, &mut sink).unwrap();
    assert_eq!(
        sink.trace.time(),
        &[0.0],
        "stopped at once: the row of 0 only, once"
    );
    assert_eq!((stats.rows, stats2.rows), (2, 1));
    assert!(stats2.terminated.unwrap().recorded);

    // With a second unit the row of 0.25 would mix times: the run ends at the step's start.
    let mut plant = integrator("plant");
    plant.terminate_at = Some(0.25);
    let units: Vec<Box<dyn CoSimUnit>> = vec![Box::new(plant), Box::new(integrator("other"))];
    let mut sys = System::new(spec(units, vec!["plant.y".into(), "other.y".into()])).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    let stats = run(&mut sys, 0.0, 1.0, 0.1, &mut sink).unwrap();
    assert_eq!(sink.trace.time().last(), Some(&0.2));
    let t = stats.terminated.unwrap();
    assert!(
        !t.recorded && t.to_string().contains("inside a communication step"),
        "{t}"
    );
}

#[test]
fn a_stop_time_between_steps_takes_a_shorter_last_step_when_every_unit_can() {
    // y' = u = 2 from 0 to 1 with h = 0.3: points 0, 0.3, 0.6, 0.9 and 1.0 (a 0.1 s step).
    let spec = |variable: bool| {
        let mut plant = integrator("plant");
        plant.info.cs_variable_step = variable;
        SystemSpec {
            units: vec![Box::new(plant)],
            connections: vec![],
            sources: vec![],
            start_values: vec![("plant.u".into(), StartValue::Real(2.0))],
            order: Order::GaussSeidel,
            sequence: vec![],
            record: vec!["plant.y".into()],
            tolerance: None,
            events: Default::default(),
        }
    };
    logs::start();
    let mut sys = System::new(spec(true)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.3, &mut sink).unwrap();
    assert_eq!(sink.trace.time(), &[0.0, 0.3, 0.6, 0.8999999999999999, 1.0]);
    assert!((sink.trace.column("plant.y").unwrap()[4] - 2.0).abs() < 1e-12);
    assert!(logs::at(log::Level::Warn).is_empty());

    // A unit with a fixed step: the run ends at 0.9, and says so once.
    let mut sys = System::new(spec(false)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.3, &mut sink).unwrap();
    assert_eq!(sink.trace.time().last(), Some(&0.8999999999999999));
    let warnings = logs::at(log::Level::Warn);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("'plant' cannot take a shorter last step")
            && warnings[0].contains("ends at 0.8999999999999999 s"),
        "{}",
        warnings[0]
    );
}

#[test]
fn initialization_that_does_not_converge_is_reported_with_the_variables() {
    // Two feedthrough gains in a loop, a.u = −2 a.y and b.u = −2 b.y with a.u → b.y and
    // b.u → a.y: an algebraic loop whose fixed-point iteration diverges (loop gain 4).
    let mut a = gain("a", 2.0);
    (a.values[0], a.values[1]) = (1.0, -2.0); // y = 1 and its output u = −2 before any input
    let spec = SystemSpec {
        units: vec![Box::new(a), Box::new(gain("b", 2.0))],
        connections: vec![("a.u".into(), "b.y".into()), ("b.u".into(), "a.y".into())],
        sources: vec![],
        start_values: vec![],
        order: Order::GaussSeidel,
        sequence: vec![],
        record: vec!["a.u".into()],
        tolerance: None,
        events: Default::default(),
    };
    logs::start();
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.1, 0.1, &mut sink).unwrap();
    let warnings = logs::at(log::Level::Warn);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    assert!(
        w.contains("did not converge in 4") && w.contains("a.u = ") && w.contains("b.u = "),
        "{w}"
    );
    // A loop that settles (the feedthrough chain of the closed loop) says nothing.
    logs::start();
    let mut sys = System::new(loop_spec(Order::GaussSeidel, 3.0, 2.0)).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 0.1, 0.1, &mut sink).unwrap();
    assert!(logs::at(log::Level::Warn).is_empty());
}

/// A Real parameter in rad with the display units deg (×180/π) and, to test the offset,
/// "grad" (×200/π + 1); its range is [−π/4, π/4] rad, shown in deg.
fn angle() -> VarInfo {
    use crate::unit::DisplayUnit;
    let mut v = var("psi0", 3, VarType::Real, Causality::Parameter, Some("0"));
    v.unit = Some("rad".into());
    v.display_unit = Some("deg".into());
    v.display_units = vec![
        DisplayUnit {
            name: "deg".into(),
            factor: 180.0 / std::f64::consts::PI,
            offset: 0.0,
        },
        DisplayUnit {
            name: "grad".into(),
            factor: 200.0 / std::f64::consts::PI,
            offset: 1.0,
        },
        DisplayUnit {
            name: "deg/s".into(),
            factor: 1.0,
            offset: 0.0,
        },
    ];
    v.min = Some(-std::f64::consts::FRAC_PI_4);
    v.max = Some(std::f64::consts::FRAC_PI_4);
    v
}

#[test]
fn a_real_given_with_a_display_unit_is_read_into_its_unit() {
    let v = angle();
    let read = |s: &str| convert(&v, "plant.psi0", &StartValue::Text(s.into()));
    let rad = -30f64.to_radians();
    assert_eq!(read("-30deg"), Ok(Value::Real(rad)));
    assert_eq!(read(" -30 deg "), Ok(Value::Real(rad)));
    assert_eq!(read("-0.5rad"), Ok(Value::Real(-0.5)));
    assert_eq!(read("-0.5"), Ok(Value::Real(-0.5)));
    // value = (shown − offset) / factor: 21 grad is (21 − 1)·π/200 rad
    let Ok(Value::Real(g)) = read("21grad") else {
        panic!("{:?}", read("21grad"))
    };
    assert!(
        (g - 20.0 * std::f64::consts::PI / 200.0).abs() < 1e-15,
        "{g}"
    );
    // "deg/s" is its own unit, not "deg" followed by junk
    assert_eq!(read("0.5deg/s"), Ok(Value::Real(0.5)));
    let err = read("-30degs").unwrap_err();
    assert_eq!(
        err,
        "'plant.psi0' is a Real in rad; '-30degs' is not a number, nor a number followed by \
         rad or deg or grad or deg/s"
    );
    // without a unit, only a number
    let plain = var("k", 4, VarType::Real, Causality::Parameter, Some("1"));
    let err = convert(&plain, "c.k", &StartValue::Text("2deg".into())).unwrap_err();
    assert_eq!(
        err,
        "'c.k' is a Real without a unit; '2deg' is not a number"
    );
}

#[test]
fn a_value_outside_min_max_is_refused_in_both_units() {
    let v = angle();
    let err = convert(&v, "plant.psi0", &StartValue::Text("-50deg".into())).unwrap_err();
    let rad = -50f64.to_radians();
    assert!(
        err.starts_with(&format!(
            "'plant.psi0' = {rad} rad is outside its range [{}, {}] rad (-50",
            -std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_4
        )),
        "{err}"
    );
    assert!(err.ends_with(" deg, outside [-45, 45] deg)"), "{err}");
    // the bounds themselves are inside
    for x in [-std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_4] {
        assert_eq!(
            convert(&v, "plant.psi0", &StartValue::Real(x)),
            Ok(Value::Real(x))
        );
    }
    // an Integer range, with only a max
    let mut n = var("mode", 7, VarType::Integer, Causality::Parameter, Some("1"));
    n.max = Some(3.0);
    assert_eq!(
        convert(&n, "c.mode", &StartValue::Integer(4)),
        Err("'c.mode' = 4 is outside its range [-inf, 3]".into())
    );
    assert_eq!(
        convert(&n, "c.mode", &StartValue::Integer(-7)),
        Ok(Value::Integer(-7))
    );
}

/// A unit whose output shows each input as it was at the start of the step:
/// y = u + 10 n + 100 b.
fn typed_inputs(name: &str) -> Fake {
    use Causality::*;
    let mut discrete = var("ud", 3, VarType::Real, Input, Some("0"));
    discrete.variability = Variability::Discrete;
    let mut f = Fake::new(
        name,
        vec![
            var("u", 0, VarType::Real, Input, Some("0")),
            var("n", 0, VarType::Integer, Input, Some("0")),
            var("b", 0, VarType::Boolean, Input, Some("0")),
            discrete,
            var("y", 1, VarType::Real, Output, None),
            var("yd", 2, VarType::Real, Output, None),
        ],
    );
    f.step = Box::new(|v, _, _| {
        v[4] = v[0] + 10.0 * v[1] + 100.0 * v[2];
        v[5] = v[3];
        Ok(())
    });
    f
}

fn by_target(name: &str, times: &[f64], values: &[f64], to: &str) -> Source {
    Source {
        name: name.into(),
        signal: Signal::with_jumps(times.to_vec(), values.to_vec()).unwrap(),
        targets: vec![to.into()],
        rule: InterpolationRule::ByTarget,
    }
}

#[test]
fn sources_by_target_interpolate_continuous_reals_and_hold_the_rest_in_their_types() {
    let mut spec = spec_of(vec![Box::new(typed_inputs("s"))], &[]);
    spec.sources = vec![
        // A ramp 0 → 1 over [0, 1], then a jump to 5 at t = 1.
        by_target("u", &[0.0, 1.0, 1.0], &[0.0, 1.0, 5.0], "s.u"),
        by_target("n", &[0.0, 0.5], &[0.0, 2.0], "s.n"),
        by_target("b", &[0.0, 0.75], &[0.0, 1.0], "s.b"),
        // Discrete Real: held, not interpolated.
        by_target("ud", &[0.0, 1.0], &[0.0, 1.0], "s.ud"),
    ];
    spec.record = vec!["u".into(), "s.y".into(), "s.yd".into()];
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.25, 0.25, &mut sink).unwrap();
    let col = |c: &str| sink.trace.column(c).unwrap().to_vec();
    // The recorded source is the value fed at that time.
    assert_eq!(col("u"), [0.0, 0.25, 0.5, 0.75, 5.0, 5.0]);
    // Row k+1 shows the inputs set at t_k: u(t) = t, n = 2 from 0.5, b = 1 from 0.75.
    assert_eq!(col("s.y"), [0.0, 0.0, 0.25, 20.5, 120.75, 125.0]);
    assert_eq!(col("s.yd"), [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn a_source_that_does_not_fit_its_input_type_is_refused_by_name() {
    let mut linear = by_target("lin", &[0.0, 1.0], &[0.0, 1.0], "s.n");
    linear.rule = InterpolationRule::Given;
    linear.signal = linear.signal.interpolated(Interpolation::Linear);
    let mut spec = spec_of(vec![Box::new(typed_inputs("s"))], &[]);
    spec.sources = vec![
        linear,
        by_target("half", &[0.0], &[0.5], "s.n"),
        by_target("two", &[0.0, 1.0], &[0.0, 2.0], "s.b"),
    ];
    let err = System::new(spec)
        .err()
        .expect("refused")
        .problems
        .join("\n");
    for want in [
        "source 'lin' cannot drive 's.n': an Integer input cannot be interpolated linearly",
        "source 'half' cannot drive 's.n': 0.5 is not a whole number in the Integer range",
        "source 'two' cannot drive 's.b': 2 is not 0 or 1 (false or true)",
    ] {
        assert!(err.contains(want), "{want}\nnot in\n{err}");
    }
}

/// y integrates the rate parameter r (tunable) and the mode m (tunable Integer): y' = r·m.
fn tunable_rate(name: &str) -> Fake {
    use Causality::*;
    let mut rate = var("r", 1, VarType::Real, Parameter, Some("1"));
    rate.variability = Variability::Tunable;
    rate.max = Some(10.0);
    let mut mode = var("m", 0, VarType::Integer, Parameter, Some("1"));
    mode.variability = Variability::Tunable;
    let mut f = Fake::new(
        name,
        vec![
            var("y", 0, VarType::Real, Output, None),
            rate,
            mode,
            var("fixed", 2, VarType::Real, Parameter, Some("0")),
            var("u", 3, VarType::Real, Input, Some("0")),
        ],
    );
    f.step = Box::new(|v, _, h| {
        v[0] += h * v[1] * v[2];
        Ok(())
    });
    f
}

fn timed(at: f64, name: &str, value: StartValue) -> TimedSet {
    TimedSet {
        at,
        name: name.into(),
        value,
    }
}

#[test]
fn tunable_parameters_change_at_their_communication_points() {
    let mut spec = spec_of(vec![Box::new(tunable_rate("s"))], &[]);
    spec.record = vec!["s.y".into()];
    // Out of time order on purpose.
    spec.events = vec![
        timed(0.75, "s.m", StartValue::Integer(-1)),
        timed(0.25, "s.r", StartValue::Real(4.0)),
    ]
    .into();
    let mut sys = System::new(spec).unwrap();
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.125, &mut sink).unwrap();
    let y = sink.trace.column("s.y").unwrap().to_vec();
    // Slope 1 up to 0.25, then 4, then -4 from 0.75.
    let want = [0.0, 0.125, 0.25, 0.75, 1.25, 1.75, 2.25, 1.75, 1.25];
    assert_eq!(y, want);
}

#[test]
fn an_event_on_anything_but_a_tunable_parameter_or_out_of_range_is_refused() {
    let mut spec = spec_of(vec![Box::new(tunable_rate("s"))], &[]);
    spec.events = vec![
        timed(0.5, "s.fixed", StartValue::Real(1.0)),
        timed(0.5, "s.u", StartValue::Real(1.0)),
        timed(0.5, "s.r", StartValue::Real(11.0)),
        timed(0.5, "s.nothing", StartValue::Real(1.0)),
    ]
    .into();
    let err = System::new(spec)
        .err()
        .expect("refused")
        .problems
        .join("\n");
    for want in [
        "the event at 0.5 s cannot set 's.fixed': it is a parameter (fixed); only a tunable \
         parameter may change during a run",
        "the event at 0.5 s cannot set 's.u': it is an input; only a tunable parameter",
        "the event at 0.5 s: 's.r' = 11 is outside its range",
        "the event at 0.5 s: 's.nothing': instance 's'",
    ] {
        assert!(err.contains(want), "{want}\nnot in\n{err}");
    }
}

fn spec_of(units: Vec<Box<dyn CoSimUnit>>, connections: &[(&str, &str)]) -> SystemSpec {
    SystemSpec {
        units,
        connections: connections
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        sources: vec![],
        start_values: vec![],
        order: Order::GaussSeidel,
        sequence: vec![],
        record: vec![],
        tolerance: None,
        events: Default::default(),
    }
}

#[test]
fn units_step_in_the_order_of_their_connections_and_loops_are_named() {
    // Declared c, b, a; connected a → b → c: stepped a, b, c.
    let mut a = integrator("a");
    a.values[0] = 1.0;
    let spec = spec_of(
        vec![
            Box::new(gain("c", 1.0)),
            Box::new(gain("b", 1.0)),
            Box::new(a),
        ],
        &[("a.y", "b.y"), ("b.u", "c.y")],
    );
    let sys = System::new(spec).unwrap();
    assert_eq!(sys.sequence(), ["a", "b", "c"]);
    assert!(sys.algebraic_loops().is_empty());

    // A feedback loop through the integrator (no feedthrough: y is its state) is no
    // algebraic loop; its units keep their declared order.
    let sys = System::new(loop_spec(Order::GaussSeidel, 1.0, 1.0)).unwrap();
    assert!(
        sys.algebraic_loops().is_empty(),
        "{:?}",
        sys.algebraic_loops()
    );

    // Two gains in a loop: each output depends on its input (no model structure says
    // otherwise): one algebraic loop through all four variables.
    let spec = spec_of(
        vec![Box::new(gain("g1", 0.5)), Box::new(gain("g2", 0.5))],
        &[("g1.u", "g2.y"), ("g2.u", "g1.y")],
    );
    let sys = System::new(spec).unwrap();
    let mut cycle = sys.algebraic_loops().to_vec();
    assert_eq!(cycle.len(), 1);
    cycle[0].sort();
    assert_eq!(cycle[0], ["g1.u", "g1.y", "g2.u", "g2.y"]);
    assert_eq!(sys.sequence(), ["g1", "g2"]);
}

#[test]
fn declared_independence_breaks_a_loop_and_an_explicit_sequence_wins() {
    let mut g2 = gain("g2", 0.5);
    // g2's output u (variable 1) declared independent of its input.
    g2.info.outputs = vec![OutputDependencies {
        variable: 1,
        depends_on: Some(vec![]),
    }];
    let mut spec = spec_of(
        vec![Box::new(gain("g1", 0.5)), Box::new(g2)],
        &[("g1.u", "g2.y"), ("g2.u", "g1.y")],
    );
    spec.sequence = vec!["g2".into()];
    let sys = System::new(spec).unwrap();
    assert!(sys.algebraic_loops().is_empty());
    assert_eq!(sys.sequence(), ["g2", "g1"]);
}

#[test]
fn an_enumeration_takes_its_items_names_or_values_and_nothing_else() {
    use crate::unit::EnumItem;
    let mut v = var(
        "mode",
        0,
        VarType::Enumeration,
        Causality::Parameter,
        Some("1"),
    );
    v.items = ["dob", "pd", "pid"]
        .iter()
        .zip(1..)
        .map(|(n, value)| EnumItem {
            name: n.to_string(),
            value,
            description: None,
        })
        .collect();
    let text = |s: &str| StartValue::Text(s.into());
    assert_eq!(convert(&v, "c.mode", &text("pd")), Ok(Value::Integer(2)));
    assert_eq!(convert(&v, "c.mode", &text(" pid ")), Ok(Value::Integer(3)));
    assert_eq!(convert(&v, "c.mode", &text("2")), Ok(Value::Integer(2)));
    assert_eq!(
        convert(&v, "c.mode", &StartValue::Integer(1)),
        Ok(Value::Integer(1))
    );
    let err = convert(&v, "c.mode", &text("lqr")).unwrap_err();
    assert_eq!(
        err,
        "'c.mode' is an Enumeration; 'lqr' is none of dob = 1, pd = 2, pid = 3"
    );
    let err = convert(&v, "c.mode", &StartValue::Integer(4)).unwrap_err();
    assert!(err.contains("4 is none of its items' values"), "{err}");
}

fn source(name: &str, to: f64, ramp_s: f64) -> Change {
    Change::Source {
        name: name.into(),
        to,
        ramp_s,
    }
}

/// Each outcome a [`Script`] was told: time, change, result.
type Outcomes = std::rc::Rc<std::cell::RefCell<Vec<(f64, String, Result<String, String>)>>>;

/// A scripted [`Steering`]: each change at its time; every outcome kept.
struct Script {
    pending: Vec<(f64, Change)>,
    outcomes: Outcomes,
}

impl Steering for Script {
    fn next(&mut self, t: f64) -> Option<Change> {
        let i = self.pending.iter().position(|(at, _)| *at <= t + 1e-12)?;
        Some(self.pending.remove(i).1)
    }
    fn outcome(&mut self, t: f64, change: &Change, result: &Result<String, String>) {
        self.outcomes
            .borrow_mut()
            .push((t, change.to_string(), result.clone()));
    }
}

#[test]
fn changes_during_a_run_apply_at_their_point_refusals_leave_it_going_and_each_is_logged() {
    let mut spec = spec_of(
        vec![Box::new(integrator("int")), Box::new(tunable_rate("s"))],
        &[],
    );
    // The table would jump to 100 at 3 s: a change takes the source over for the rest.
    spec.sources = vec![Source {
        name: "rate".into(),
        signal: Signal::new(vec![0.0, 3.0], vec![1.0, 100.0]).unwrap(),
        targets: vec!["int.u".into()],
        rule: InterpolationRule::Given,
    }];
    spec.record = vec!["int.y".into(), "s.y".into(), "rate".into()];
    let mut sys = System::new(spec).unwrap();
    let set = |v: &str, x: f64| Change::Set {
        variable: v.into(),
        value: x,
    };
    let outcomes: Outcomes = std::rc::Rc::default();
    sys.set_steering(Box::new(Script {
        pending: vec![
            (1.0, set("s.r", 2.0)),
            (1.0, set("s.fixed", 1.0)),
            (1.0, set("s.r", 11.0)),
            (1.0, set("s.y", 0.0)),
            (2.0, source("rate", 3.0, 1.0)),
            (2.0, source("nope", 1.0, 0.0)),
            (2.0, source("rate", f64::NAN, 0.0)),
            (2.0, source("rate", 1.0, -1.0)),
        ],
        outcomes: std::rc::Rc::clone(&outcomes),
    }));
    sys.add_change_column("change");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.csv");
    let mut sink =
        ResultSink::with_csv_columns(sys.column_names(), &path, None, sys.text_column_names())
            .unwrap();
    run(&mut sys, 0.0, 4.0, 0.25, &mut sink).unwrap();

    // y' = u with u held over each step: 1 to 2 s; from 2 s u ramps 1, 1.5, 2, 2.5 (at the
    // step starts), then 3 (not the table's 100): y(3) = 2 + 0.25·7 = 3.75, y(4) = 6.75.
    let int = sink.trace.column("int.y").unwrap();
    let at = |c: &[f64], t: f64| c[(t / 0.25).round() as usize];
    assert_eq!(
        (at(int, 2.0), at(int, 3.0), at(int, 4.0)),
        (2.0, 3.75, 6.75)
    );
    let rate = sink.trace.column("rate").unwrap();
    assert_eq!(
        [2.0, 2.25, 2.5, 2.75, 3.0, 4.0].map(|t| at(rate, t)),
        [1.0, 1.5, 2.0, 2.5, 3.0, 3.0]
    );
    // s.y' = r: 1 up to 1 s, then 2 (the refused 11 changed nothing): y(4) = 1 + 2·3 = 7.
    assert_eq!(at(sink.trace.column("s.y").unwrap(), 4.0), 7.0);

    let got = outcomes.borrow();
    let refusal = |i: usize| got[i].2.clone().err().unwrap_or_default();
    assert_eq!(got.len(), 8);
    assert_eq!(got[0].2, Ok("s.r = 2".into()));
    assert!(
        refusal(1).contains("cannot set 's.fixed': it is a parameter (fixed)"),
        "{}",
        refusal(1)
    );
    assert!(
        refusal(2).contains("'s.r' = 11 is outside its range"),
        "{}",
        refusal(2)
    );
    assert!(
        refusal(3).contains("cannot set 's.y': it is an output"),
        "{}",
        refusal(3)
    );
    assert_eq!(got[4].2, Ok("rate ramps to 3 over 1 s".into()));
    assert!(
        refusal(5).contains("no source 'nope' (sources: rate)"),
        "{}",
        refusal(5)
    );
    assert!(refusal(6).contains("not finite"), "{}", refusal(6));
    assert!(refusal(7).contains("ramp time -1 s"), "{}", refusal(7));

    // The change column: each applied change in the row after its point, the rest empty.
    let mut r = csv::Reader::from_path(&path).unwrap();
    let h = r.headers().unwrap().clone();
    assert_eq!(h.iter().next_back(), Some("change"));
    let rows: Vec<(f64, String)> = r
        .records()
        .map(|x| {
            let x = x.unwrap();
            (x[0].parse().unwrap(), x[x.len() - 1].to_string())
        })
        .collect();
    let logged: Vec<&(f64, String)> = rows.iter().filter(|(_, c)| !c.is_empty()).collect();
    assert_eq!(
        logged,
        [
            &(1.25, "t = 1 s: s.r = 2".to_string()),
            &(2.25, "t = 2 s: rate ramps to 3 over 1 s".to_string())
        ]
    );
}

#[test]
fn a_change_of_an_integer_or_boolean_source_is_a_step_and_fits_its_type() {
    let mut spec = spec_of(vec![Box::new(typed_inputs("t"))], &[]);
    spec.sources = vec![
        by_target("n", &[0.0], &[0.0], "t.n"),
        by_target("b", &[0.0], &[0.0], "t.b"),
    ];
    spec.record = vec!["t.y".into()];
    let mut sys = System::new(spec).unwrap();
    let outcomes: Outcomes = std::rc::Rc::default();
    sys.set_steering(Box::new(Script {
        pending: vec![
            (0.5, source("n", 3.0, 1.0)),
            (0.5, source("n", 2.5, 0.0)),
            (0.5, source("b", 2.0, 0.0)),
            (0.5, source("n", 3.0, 0.0)),
            (0.5, source("b", 1.0, 0.0)),
        ],
        outcomes: std::rc::Rc::clone(&outcomes),
    }));
    let mut sink = ResultSink::in_memory(sys.column_names());
    run(&mut sys, 0.0, 1.0, 0.25, &mut sink).unwrap();
    let got = outcomes.borrow();
    let refusal = |i: usize| got[i].2.clone().err().unwrap_or_default();
    assert!(
        refusal(0).contains("only a step (ramp 0)"),
        "{}",
        refusal(0)
    );
    assert!(refusal(1).contains("n cannot go to 2.5"), "{}", refusal(1));
    assert!(refusal(2).contains("b cannot go to 2"), "{}", refusal(2));
    assert!(got[3].2.is_ok() && got[4].2.is_ok(), "{got:?}");
    // y = u + 10 n + 100 b, from the step after the changes at 0.5 s: 130.
    let y = sink.trace.column("t.y").unwrap();
    assert_eq!((y[2], y[3], y[4]), (0.0, 130.0, 130.0));
}
