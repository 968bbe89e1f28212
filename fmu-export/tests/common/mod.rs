//! A small test model served by the layer: dx/dt = −k·x + u, y = x, one event indicator x − x_th.
//! Its exact solution gives the CS step an independent expectation.
#![allow(dead_code)]

use fmu_export::{
    Causality as C, EventUpdate, Initial as I, Model, ModelDescription, StateError, StateReader,
    StateWriter, VarType as T, Variability as V, Variable,
};

pub const GUID: &str = "{decay-test-guid}";
pub const VR_X: u32 = 0;
pub const VR_U: u32 = 1;
pub const VR_K: u32 = 2;
pub const VR_G: u32 = 3;
pub const VR_PANIC_AT: u32 = 4;
pub const VR_DER_X: u32 = 5;
pub const VR_EVENTS: u32 = 0; // Integer
pub const VR_FLAG: u32 = 0; // Boolean

const fn var(name: &'static str, vr: u32, ty: T, c: C, v: V, i: I) -> Variable {
    Variable {
        name,
        vr,
        ty,
        causality: c,
        variability: v,
        initial: i,
        start: None,
        min: None,
        max: None,
    }
}

pub static VARS: [Variable; 8] = [
    var("x", VR_X, T::Real, C::Output, V::Continuous, I::Exact),
    var("u", VR_U, T::Real, C::Input, V::Continuous, I::Exact),
    var("k", VR_K, T::Real, C::Parameter, V::Fixed, I::Exact),
    var("g", VR_G, T::Real, C::Parameter, V::Tunable, I::Exact),
    var(
        "panic_at",
        VR_PANIC_AT,
        T::Real,
        C::Parameter,
        V::Fixed,
        I::Exact,
    ),
    var(
        "der(x)",
        VR_DER_X,
        T::Real,
        C::Local,
        V::Continuous,
        I::Calculated,
    ),
    var(
        "events",
        VR_EVENTS,
        T::Integer,
        C::Output,
        V::Discrete,
        I::Calculated,
    ),
    var(
        "flag",
        VR_FLAG,
        T::Boolean,
        C::Parameter,
        V::Tunable,
        I::Exact,
    ),
];

pub static MD: ModelDescription = ModelDescription {
    model_name: "Decay",
    model_identifier: "Decay",
    guid: GUID,
    co_simulation: true,
    model_exchange: true,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    number_of_continuous_states: 1,
    number_of_event_indicators: 1,
    log_categories: &[
        "logEvents",
        "logCalls",
        "logStatusWarning",
        "logStatusError",
        "logStatusFatal",
    ],
    variables: &VARS,
};

/// Threshold of the event indicator.
pub const X_TH: f64 = 0.5;

#[derive(Clone, Debug)]
pub struct Decay {
    pub x: f64,
    pub u: f64,
    pub k: f64,
    pub g: f64,
    pub panic_at: f64,
    pub events: i32,
    pub flag: bool,
    pub t: f64,
}

impl Model for Decay {
    const DESCRIPTION: &'static ModelDescription = &MD;

    fn new() -> Self {
        Decay {
            x: 1.0,
            u: 0.0,
            k: 2.0,
            g: 1.0,
            panic_at: f64::INFINITY,
            events: 0,
            flag: false,
            t: 0.0,
        }
    }

    fn get_real(&mut self, vr: u32) -> f64 {
        match vr {
            VR_X => self.x,
            VR_U => self.u,
            VR_K => self.k,
            VR_G => self.g,
            VR_PANIC_AT => self.panic_at,
            VR_DER_X => -self.k * self.x + self.u,
            _ => unreachable!("the layer checked the value reference"),
        }
    }

    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        match vr {
            VR_X => self.x = v,
            VR_U => self.u = v,
            VR_K if v <= 0.0 => return Err("k must be positive".into()),
            VR_K => self.k = v,
            VR_G => self.g = v,
            VR_PANIC_AT => self.panic_at = v,
            _ => return Err("not settable".into()),
        }
        Ok(())
    }

    fn get_integer(&mut self, _vr: u32) -> i32 {
        self.events
    }

    fn get_boolean(&mut self, _vr: u32) -> bool {
        self.flag
    }

    fn set_boolean(&mut self, _vr: u32, v: bool) -> Result<(), String> {
        self.flag = v;
        Ok(())
    }

    fn exit_initialization(&mut self, t0: f64) -> Result<(), String> {
        self.t = t0;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if t + h > self.panic_at {
            panic!("model failure injected at t = {t}");
        }
        let e = (-self.k * h).exp();
        self.x = self.x * e + self.u / self.k * (1.0 - e);
        self.t = t + h;
        Ok(())
    }

    fn set_time(&mut self, t: f64) {
        self.t = t;
    }
    fn get_states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x = x[0];
    }
    fn derivatives(&mut self, dx: &mut [f64]) {
        dx[0] = -self.k * self.x + self.u;
    }
    fn event_indicators(&mut self, z: &mut [f64]) {
        z[0] = self.x - X_TH;
    }
    fn update_discrete(&mut self) -> EventUpdate {
        self.events += 1;
        EventUpdate::default()
    }

    fn save(&self, w: &mut StateWriter) {
        w.f64s("x_u_k_g", &[self.x, self.u, self.k, self.g]);
        w.f64("panic_at", self.panic_at);
        w.i64("events", self.events as i64);
        w.bool("flag", self.flag);
        w.f64("t", self.t);
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut a = [0.0; 4];
        r.f64s_into("x_u_k_g", &mut a)?;
        [self.x, self.u, self.k, self.g] = a;
        self.panic_at = r.f64("panic_at")?;
        self.events = r.i64("events")? as i32;
        self.flag = r.bool("flag")?;
        self.t = r.f64("t")?;
        Ok(())
    }
}
