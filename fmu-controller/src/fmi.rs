//! FMI binding of the controller: maps the model description's variables onto
//! [`ControllerParams`], [`Measurements`] and [`ControlOutput`], and runs the sampled law at its
//! own period `Ts` whatever the communication step. No control law and no `unsafe` here.
//!
//! Timing: `fmi2DoStep(t, h)` takes the samples at t, t + Ts, …, t + h − Ts with the inputs set
//! for time t, and the outputs then hold the last command (zero-order hold) until the next
//! step. A master that steps the controller before the plant (Gauss–Seidel) thus applies the
//! command computed from the measurement at t over [t, t + h): a digital controller with no
//! computation delay.

use fmu_export::{Model, ModelDescription, StateError, StateReader, StateWriter};

use crate::{ControlOutput, Controller, ControllerParams, Measurements, Mode};

/// The generated table: `DESCRIPTION`, `VARIABLES`, `vr::*`.
#[allow(clippy::all)]
pub mod md {
    include!(concat!(env!("OUT_DIR"), "/model_description.rs"));
}
use md::vr;

/// The DOB controller as served through FMI.
#[derive(Clone)]
pub struct DOBController {
    params: ControllerParams,
    mode_code: i32,
    inputs: Measurements,
    out: ControlOutput,
    /// Built from `params` when initialization ends.
    law: Option<Controller>,
    /// No step taken yet: the outputs show what the first sample would command with the
    /// current inputs (so a master records a consistent row at the start time).
    before_first_step: bool,
}

impl DOBController {
    /// The real parameter of value reference `r`, found by its variable name in the law's one
    /// parameter table (only parameters get here: inputs and outputs are matched first).
    fn param(&mut self, r: u32) -> Option<&mut f64> {
        let name = md::VARIABLES
            .iter()
            .find(|v| {
                v.vr == r
                    && v.ty == fmu_export::VarType::Real
                    && v.causality == fmu_export::Causality::Parameter
            })?
            .name;
        self.params.real_mut(name)
    }

    fn sample(&mut self) {
        if let Some(law) = self.law.as_mut() {
            self.out = law.sample(&self.inputs);
        }
    }

    /// Outputs as seen by the importer: before the first step, a preview of the first sample
    /// on a copy of the law, which leaves the controller's state untouched.
    fn outputs(&self) -> ControlOutput {
        match (&self.law, self.before_first_step) {
            (Some(law), true) => law.clone().sample(&self.inputs),
            _ => self.out,
        }
    }
}

/// Number of samples of period `ts` in a step `h`, if `h` is a whole multiple of it.
fn samples_in(h: f64, ts: f64) -> Option<u64> {
    let n = (h / ts).round();
    (n >= 1.0 && (n * ts - h).abs() <= 1e-9 * h.max(ts)).then_some(n as u64)
}

impl Model for DOBController {
    const DESCRIPTION: &'static ModelDescription = &md::DESCRIPTION;

    fn new() -> Self {
        let params = ControllerParams::default();
        DOBController {
            mode_code: params.mode.code(),
            params,
            inputs: Measurements::default(),
            out: ControlOutput::default(),
            law: None,
            before_first_step: true,
        }
    }

    fn get_real(&mut self, r: u32) -> f64 {
        let o = &self.outputs();
        let m = &self.inputs;
        match r {
            vr::PSI_REF => m.psi_ref,
            vr::PHI_REF => m.phi_ref,
            vr::PSI => m.psi,
            vr::PHI => m.phi,
            vr::U1 => o.u1,
            vr::U2 => o.u2,
            vr::TAU_PSI => o.tau_psi,
            vr::TAU_PHI => o.tau_phi,
            vr::TAU_DIS_HAT_PSI => o.tau_dis_hat_psi,
            vr::TAU_DIS_HAT_PHI => o.tau_dis_hat_phi,
            vr::E_PSI => o.e_psi,
            vr::E_PHI => o.e_phi,
            vr::Y_REF_PSI => o.y_ref_psi,
            vr::Y_REF_PHI => o.y_ref_phi,
            _ => self.param(r).map_or(f64::NAN, |v| *v),
        }
    }

    fn set_real(&mut self, r: u32, v: f64) -> Result<(), String> {
        let m = &mut self.inputs;
        match r {
            vr::PSI_REF => m.psi_ref = v,
            vr::PHI_REF => m.phi_ref = v,
            vr::PSI => m.psi = v,
            vr::PHI => m.phi = v,
            _ => {
                *self
                    .param(r)
                    .ok_or("not a settable variable of this model")? = v
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, _r: u32) -> i32 {
        self.mode_code
    }

    fn set_integer(&mut self, _r: u32, v: i32) -> Result<(), String> {
        // checked when initialization ends, with the other parameters
        self.mode_code = v;
        Ok(())
    }

    fn exit_initialization(&mut self, _t0: f64) -> Result<(), String> {
        self.params.mode =
            Mode::from_code(self.mode_code).map_err(|e| format!("parameter mode: {e}"))?;
        self.law = Some(Controller::new(self.params).map_err(|e| e.to_string())?);
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), String> {
        let ts = self.params.ts;
        let n = samples_in(h, ts).ok_or_else(|| {
            format!(
                "communication step {h} s is not a whole multiple of the sample period Ts = {ts} s"
            )
        })?;
        for _ in 0..n {
            self.sample();
        }
        self.before_first_step = false;
        Ok(())
    }

    fn save(&self, w: &mut StateWriter) {
        for (name, v) in self.params.named_values() {
            w.f64(name, v);
        }
        w.i64("mode", self.mode_code as i64);
        let (m, o) = (&self.inputs, &self.out);
        w.f64s("inputs", &[m.psi_ref, m.phi_ref, m.psi, m.phi]);
        w.f64s(
            "outputs",
            &[
                o.u1,
                o.u2,
                o.tau_psi,
                o.tau_phi,
                o.tau_dis_hat_psi,
                o.tau_dis_hat_phi,
                o.e_psi,
                o.e_phi,
                o.y_ref_psi,
                o.y_ref_phi,
            ],
        );
        w.bool("initialized", self.law.is_some());
        w.bool("before_first_step", self.before_first_step);
        w.f64s(
            "law",
            &self
                .law
                .as_ref()
                .map(Controller::state_vector)
                .unwrap_or_default(),
        );
    }

    fn restore(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        let mut p = ControllerParams::default();
        for (name, _) in ControllerParams::default().named_values() {
            let value = r.f64(name)?;
            *p.real_mut(name)
                .ok_or_else(|| StateError(format!("no parameter {name}")))? = value;
        }
        let mode_code = r.i64("mode")? as i32;
        let mut i = [0.0; 4];
        r.f64s_into("inputs", &mut i)?;
        let mut o = [0.0; 10];
        r.f64s_into("outputs", &mut o)?;
        let initialized = r.bool("initialized")?;
        let before_first_step = r.bool("before_first_step")?;
        let law_state = r.f64s("law")?;
        let law = if initialized {
            p.mode = Mode::from_code(mode_code).map_err(StateError)?;
            let mut law = Controller::new(p).map_err(|e| StateError(e.to_string()))?;
            law.set_state_vector(&law_state).map_err(StateError)?;
            Some(law)
        } else {
            None
        };
        *self = DOBController {
            params: p,
            mode_code,
            inputs: Measurements {
                psi_ref: i[0],
                phi_ref: i[1],
                psi: i[2],
                phi: i[3],
            },
            out: ControlOutput {
                u1: o[0],
                u2: o[1],
                tau_psi: o[2],
                tau_phi: o[3],
                tau_dis_hat_psi: o[4],
                tau_dis_hat_phi: o[5],
                e_psi: o[6],
                e_phi: o[7],
                y_ref_psi: o[8],
                y_ref_phi: o[9],
            },
            law,
            before_first_step,
        };
        Ok(())
    }
}

fmu_export::export_fmu!(DOBController);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_start_values_are_the_default_tuning() {
        let mut m = DOBController::new();
        for v in md::VARIABLES.iter() {
            let Some(s) = v.start else { continue };
            match v.ty {
                fmu_export::VarType::Real => {
                    let start: f64 = s.parse().unwrap();
                    let got = m.get_real(v.vr);
                    assert!(
                        (got - start).abs() <= 1e-12 * start.abs().max(1.0),
                        "{}: XML start {start}, Rust default {got}",
                        v.name
                    );
                }
                fmu_export::VarType::Integer => {
                    assert_eq!(m.get_integer(v.vr), s.parse::<i32>().unwrap(), "{}", v.name)
                }
                t => panic!("unexpected type {t:?} of {}", v.name),
            }
        }
    }

    #[test]
    fn the_parameter_table_names_every_real_parameter_of_the_xml() {
        let values = ControllerParams::default().named_values();
        let mut m = DOBController::new();
        let xml_params: Vec<_> = md::VARIABLES
            .iter()
            .filter(|v| {
                v.causality == fmu_export::Causality::Parameter && v.ty == fmu_export::VarType::Real
            })
            .collect();
        assert_eq!(values.len(), xml_params.len());
        for v in xml_params {
            let (_, x) = values.iter().find(|(n, _)| *n == v.name).expect(v.name);
            assert_eq!(*x, m.get_real(v.vr), "{}", v.name);
        }
        let paper = ControllerParams::paper().named_values();
        assert!(paper.contains(&("k1_phi", 20.0)) && paper.contains(&("l1_psi", 0.6)));
    }

    #[test]
    fn steps_must_be_whole_multiples_of_ts() {
        assert_eq!(samples_in(1e-3, 1e-3), Some(1));
        assert_eq!(samples_in(0.01, 1e-3), Some(10));
        assert_eq!(samples_in(0.0015, 1e-3), None);
        assert_eq!(samples_in(1e-4, 1e-3), None);
        assert_eq!(
            samples_in(0.1 + 0.2, 0.1),
            Some(3),
            "rounding of 0.1 + 0.2 is tolerated"
        );
    }
}
