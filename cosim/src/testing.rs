//! Scriptable in-crate units with known behaviour, for testing the master.

use crate::system::{Kind, kind_of};
use crate::unit::{
    Causality, CoSimUnit, FmuError, ModelInfo, OutputDependencies, Status, StepEnd, VarInfo,
    VarType, Variability,
};

pub fn var(name: &str, vr: u32, ty: VarType, causality: Causality, start: Option<&str>) -> VarInfo {
    VarInfo {
        name: name.into(),
        vr,
        ty,
        causality,
        variability: if causality == Causality::Parameter {
            Variability::Fixed
        } else {
            Variability::Continuous
        },
        initial: None,
        start: start.map(String::from),
        unit: None,
        display_unit: None,
        display_units: Vec::new(),
        min: None,
        max: None,
        description: None,
        items: Vec::new(),
        derivative: None,
    }
}

/// A scriptable unit: `values[i]` holds the value of variable `i` (in declaration order, which
/// the fakes below keep equal to the value reference); `step` updates them.
/// do_step behaviour: (values, t, h) → Ok or a failure message.
pub type StepFn = Box<dyn FnMut(&mut [f64], f64, f64) -> Result<(), String>>;
/// Output update after inputs change (direct feedthrough).
pub type FeedFn = Box<dyn Fn(&mut [f64])>;

pub struct Fake {
    pub name: String,
    pub info: ModelInfo,
    pub values: Vec<f64>,
    /// Called in do_step with (values, t, h); may fail.
    pub step: StepFn,
    /// Recomputes outputs after inputs change (direct feedthrough).
    pub feedthrough: FeedFn,
    pub steps_seen: Vec<f64>,
    pub calls: Vec<&'static str>,
    /// Ends the simulation (as FMI `terminateSimulation`) at this time, inside or at the end
    /// of the step that reaches it.
    pub terminate_at: Option<f64>,
}

impl Fake {
    pub fn new(name: &str, vars: Vec<VarInfo>) -> Fake {
        let values = vars
            .iter()
            .map(|v| {
                v.start
                    .as_deref()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(0.0)
            })
            .collect();
        Fake {
            name: name.into(),
            info: ModelInfo {
                model_name: format!("{name}Model"),
                guid: "{fake}".into(),
                fmi_version: "2.0".into(),
                description: None,
                generation_tool: None,
                cs_model_identifier: Some(format!("{name}Model")),
                cs_variable_step: true,
                once_per_process: false,
                me_model_identifier: None,
                variables: vars,
                default_experiment: None,
                n_states: 0,
                n_event_indicators: 0,
                // No model structure: every output may depend on every input.
                outputs: Vec::new(),
            },
            values,
            step: Box::new(|_, _, _| Ok(())),
            feedthrough: Box::new(|_| ()),
            steps_seen: Vec::new(),
            calls: Vec::new(),
            terminate_at: None,
        }
    }

    /// Position in `values` of the variable of type `kind` with reference `vr`: value
    /// references are unique per type only, as in FMI 2.0.
    fn index(&self, kind: Kind, call: &'static str, vr: u32) -> Result<usize, FmuError> {
        self.info
            .variables
            .iter()
            .position(|v| v.vr == vr && kind_of(v.ty) == Some(kind))
            .ok_or_else(|| self.err(call, None, format!("no {kind:?} variable has vr {vr}")))
    }

    fn set_as(
        &mut self,
        kind: Kind,
        call: &'static str,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values) {
            let i = self.index(kind, call, *vr)?;
            self.values[i] = *v;
        }
        (self.feedthrough)(&mut self.values);
        Ok(())
    }

    fn err(&self, call: &'static str, t: Option<f64>, message: String) -> FmuError {
        FmuError {
            instance: self.name.clone(),
            call,
            time: t,
            status: Status::Error,
            message,
        }
    }
}

impl CoSimUnit for Fake {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn setup_experiment(&mut self, _: f64, _: Option<f64>, _: Option<f64>) -> Result<(), FmuError> {
        self.calls.push("setup");
        Ok(())
    }
    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.calls.push("enter");
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.calls.push("exit");
        Ok(())
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.set_as(Kind::Real, "fmi2SetReal", vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = self.values[self.index(Kind::Real, "fmi2GetReal", *vr)?];
        }
        Ok(())
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        let v: Vec<f64> = values.iter().map(|&x| x.into()).collect();
        self.set_as(Kind::Integer, "fmi2SetInteger", vrs, &v)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = self.values[self.index(Kind::Integer, "fmi2GetInteger", *vr)?] as i32;
        }
        Ok(())
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        let v: Vec<f64> = values.iter().map(|&x| f64::from(u8::from(x))).collect();
        self.set_as(Kind::Boolean, "fmi2SetBoolean", vrs, &v)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        for (vr, v) in vrs.iter().zip(values.iter_mut()) {
            *v = self.values[self.index(Kind::Boolean, "fmi2GetBoolean", *vr)?] != 0.0;
        }
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        self.steps_seen.push(t);
        let end = match self.terminate_at {
            Some(stop) if stop <= t + h => StepEnd::Terminated { time: stop },
            _ => StepEnd::Completed,
        };
        let h = match end {
            StepEnd::Terminated { time } => time - t,
            StepEnd::Completed => h,
        };
        (self.step)(&mut self.values, t, h).map_err(|m| self.err("fmi2DoStep", Some(t), m))?;
        Ok(end)
    }
    fn can_vary_step(&self) -> bool {
        self.info.cs_variable_step
    }
    fn terminate(&mut self) -> Result<(), FmuError> {
        self.calls.push("terminate");
        Ok(())
    }
}

/// ẋ = u with u held over each step (exact: x += h·u); y = x; x0 parameter.
pub fn integrator(name: &str) -> Fake {
    let mut f = Fake::new(
        name,
        vec![
            var("y", 0, VarType::Real, Causality::Output, None),
            var("u", 1, VarType::Real, Causality::Input, Some("0")),
            var("x0", 2, VarType::Real, Causality::Parameter, Some("1")),
        ],
    );
    f.step = Box::new(|v, _, h| {
        v[0] += h * v[1];
        Ok(())
    });
    // y is the state: no direct feedthrough from u.
    f.info.outputs = vec![OutputDependencies {
        variable: 0,
        depends_on: Some(vec![]),
    }];
    f
}

/// u = −k·y with direct feedthrough.
pub fn gain(name: &str, k: f64) -> Fake {
    let mut f = Fake::new(
        name,
        vec![
            var("y", 0, VarType::Real, Causality::Input, None),
            var("u", 1, VarType::Real, Causality::Output, None),
            var("n", 2, VarType::Integer, Causality::Output, None),
        ],
    );
    f.feedthrough = Box::new(move |v| v[1] = -k * v[0]);
    f
}

/// A CE 150 stand-in: each angle integrates its input, ψ̇ = u1, φ̇ = u2 (inputs held
/// over a step), plus the parameters the mismatch option scales.
pub fn fake_plant(name: &str) -> Fake {
    use Causality::*;
    let mut f = Fake::new(
        name,
        vec![
            var("psi", 0, VarType::Real, Output, Some("-0.7853981633974483")),
            var("phi", 1, VarType::Real, Output, Some("0")),
            var("u1", 2, VarType::Real, Input, Some("0")),
            var("u2", 3, VarType::Real, Input, Some("0")),
            var("d_psi", 4, VarType::Real, Input, Some("0")),
            var("d_phi", 5, VarType::Real, Input, Some("0")),
            var("a_psi", 6, VarType::Real, Parameter, Some("0.005435")),
            var("tau_g", 7, VarType::Real, Parameter, Some("0.071")),
        ],
    );
    f.step = Box::new(|v, _, h| {
        v[0] += h * v[2];
        v[1] += h * v[3];
        Ok(())
    });
    f
}

/// A proportional controller stand-in: u = k (ref − y) per axis, with an Integer `mode`.
pub fn fake_controller(name: &str) -> Fake {
    use Causality::*;
    let mut f = Fake::new(
        name,
        vec![
            var("psi", 0, VarType::Real, Input, Some("0")),
            var("phi", 1, VarType::Real, Input, Some("0")),
            var("psi_ref", 2, VarType::Real, Input, Some("0")),
            var("phi_ref", 3, VarType::Real, Input, Some("0")),
            var("u1", 4, VarType::Real, Output, None),
            var("u2", 5, VarType::Real, Output, None),
            var("k", 6, VarType::Real, Parameter, Some("2")),
            var("mode", 7, VarType::Integer, Parameter, Some("1")),
        ],
    );
    // Sample and hold: the outputs are computed from the inputs at the start of a step.
    f.step = Box::new(|v, _, _| {
        v[4] = v[6] * (v[2] - v[0]);
        v[5] = v[6] * (v[3] - v[1]);
        Ok(())
    });
    f
}

/// Log records captured for the tests: each test reads those its own thread logged, so tests
/// running in parallel do not see each other's messages.
pub mod logs {
    use std::sync::Mutex;
    use std::thread::ThreadId;

    struct Capture;

    static RECORDS: Mutex<Vec<(ThreadId, log::Level, String)>> = Mutex::new(Vec::new());
    static LOGGER: Capture = Capture;

    impl log::Log for Capture {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Info
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata())
                && let Ok(mut v) = RECORDS.lock()
            {
                v.push((std::thread::current().id(), r.level(), r.args().to_string()));
            }
        }
        fn flush(&self) {}
    }

    /// Installs the capturing logger (once per test binary) and forgets this thread's records.
    pub fn start() {
        if log::set_logger(&LOGGER).is_ok() {
            log::set_max_level(log::LevelFilter::Info);
        }
        let me = std::thread::current().id();
        if let Ok(mut v) = RECORDS.lock() {
            v.retain(|(t, _, _)| *t != me);
        }
    }

    /// The messages this thread logged at `level` since [`start`].
    pub fn at(level: log::Level) -> Vec<String> {
        let me = std::thread::current().id();
        RECORDS
            .lock()
            .map(|v| {
                v.iter()
                    .filter(|(t, l, _)| *t == me && *l == level)
                    .map(|(_, _, m)| m.clone())
                    .collect()
            })
            .unwrap_or_default()
    }
}
