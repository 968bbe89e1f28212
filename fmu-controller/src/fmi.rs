//! FMI binding of the controller: maps the model description's variables onto
//! [`ControllerParams`], [`Measurements`] and [`ControlOutput`], and runs the sampled law at its
//! own period `Ts` whatever the communication step. No control law and no `unsafe` here.
//!
//! Timing: the law samples at t0 + k·Ts (t0 the start time) whatever the communication step.
//! `fmi2DoStep(t, h)` takes the samples that fall in [t, t + h) with the inputs set for time t
//! (inputs are held over a step), and the outputs then hold the last command (zero-order hold).
//! Any step size works (`canHandleVariableCommunicationStepSize`): a step shorter than Ts may
//! hold no sample. A master that steps the controller before the plant (Gauss–Seidel) at
//! h = Ts thus applies the command computed from the measurement at t over [t, t + h): a
//! digital controller with no computation delay.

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
    /// Start time: the sample grid is t0 + k·Ts.
    t0: f64,
    /// Index k of the next sample to take.
    next_sample: u64,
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

/// Whether the sample `k` of the grid t0 + k·Ts falls before `end`, compared in samples: one
/// within 1e-6 of a sample of `end` belongs to the next step, so steps of exactly Ts take one
/// sample each despite rounding, however late the run (an absolute tolerance in seconds would
/// be below the rounding of t after about 16 000 s at Ts = 1 ms).
fn sample_before(t0: f64, k: u64, ts: f64, end: f64) -> bool {
    (k as f64) < (end - t0) / ts - 1e-6
}

impl Model for DOBController {
    const DESCRIPTION: &'static ModelDescription = &md::DESCRIPTION;
    /// FMI 3.0 Scheduled Execution: a tick of the sample clock every `Ts` computes one sample
    /// (`do_step(t, Ts)`), as `cargo xtask fmus` declares it in `dist/fmi3/DOBControllerSE.fmu`.
    const SAMPLE_PERIOD: Option<u32> = Some(vr::TS);

    fn new() -> Self {
        let params = ControllerParams::default();
        DOBController {
            mode_code: params.mode.code(),
            params,
            inputs: Measurements::default(),
            out: ControlOutput::default(),
            law: None,
            before_first_step: true,
            t0: 0.0,
            next_sample: 0,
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
                let slot = self
                    .param(r)
                    .ok_or("not a settable variable of this model")?;
                let old = std::mem::replace(slot, v);
                // During the run only tunable parameters get here (the export layer refuses
                // the rest): checked with the others now, in effect from the next sample, the
                // law's state kept. Before, they are checked when initialization ends.
                if let Some(law) = self.law.as_mut()
                    && let Err(e) = law.retune(self.params)
                {
                    *self.param(r).expect("found above") = old;
                    return Err(e.to_string());
                }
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

    fn exit_initialization(&mut self, t0: f64) -> Result<(), String> {
        self.t0 = t0;
        self.next_sample = 0;
        self.params.mode =
            Mode::from_code(self.mode_code).map_err(|e| format!("parameter mode: {e}"))?;
        self.law = Some(Controller::new(self.params).map_err(|e| e.to_string())?);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let (ts, end) = (self.params.ts, t + h);
        while sample_before(self.t0, self.next_sample, ts, end) {
            self.sample();
            self.next_sample += 1;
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
        w.f64("t0", self.t0);
        w.i64("next_sample", self.next_sample as i64);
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
        let t0 = r.f64("t0")?;
        let next_sample = u64::try_from(r.i64("next_sample")?)
            .map_err(|_| StateError("next_sample is negative".into()))?;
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
            t0,
            next_sample,
        };
        Ok(())
    }
}

// The library exports one FMI version: FMI 2.0 by default (`dist/DOBController.fmu`), FMI 3.0 with
// the `fmi3` feature (`dist/fmi3/DOBController.fmu`), so each archive ships a binary of its own
// version and the FMI 2.0 one stays what it was.
#[cfg(not(feature = "fmi3"))]
fmu_export::export_fmu!(DOBController);
#[cfg(feature = "fmi3")]
fmu_export::export_fmu3!(DOBController);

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
                fmu_export::VarType::Integer | fmu_export::VarType::Enumeration => {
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

    /// A controller initialized at `t0` with references away from the measurements, so every
    /// sample changes its outputs.
    fn started(t0: f64) -> DOBController {
        let mut m = DOBController::new();
        m.set_real(vr::PSI_REF, 0.2).unwrap();
        m.set_real(vr::PHI_REF, -0.4).unwrap();
        m.set_real(vr::PSI, -0.7).unwrap();
        m.exit_initialization(t0).unwrap();
        m
    }

    #[test]
    fn any_step_size_takes_the_samples_of_the_ts_grid_it_spans() {
        let (t0, ts) = (0.25, DOBController::new().params.ts);
        // Reference: one sample per step of exactly Ts; `u1[k]` is the command after sample k.
        let mut fixed = started(t0);
        let mut u1 = Vec::new();
        for k in 0..40 {
            fixed.do_step(t0 + k as f64 * ts, ts).unwrap();
            u1.push(fixed.get_real(vr::U1));
        }
        assert!(u1.windows(2).all(|w| w[0] != w[1]), "each sample moves u1");
        // Irregular steps, some shorter than Ts, some spanning several samples.
        let mut varied = started(t0);
        let (mut t, mut taken) = (t0, 0usize);
        for h in [0.3, 0.7, 1.0, 2.5, 0.25, 0.25, 4.0, 0.1, 1.9, 3.0].map(|f| f * ts) {
            varied.do_step(t, h).unwrap();
            t += h;
            // Samples at t0 + k Ts < t (within rounding): k = 0 … ceil((t − t0)/Ts − ε) − 1.
            let n = ((t - t0) / ts - 1e-6).ceil() as usize;
            assert!(n > taken || h < ts, "a step of {h} s took no sample");
            taken = n;
            assert_eq!(
                varied.get_real(vr::U1),
                u1[n - 1],
                "after {n} samples at t = {t}"
            );
        }
        // Late in a long run the master's t + h and the grid t0 + k·Ts round differently:
        // still one sample per step of Ts (a tolerance in seconds would miss or double some).
        let mut late = started(0.0);
        let k0 = 29_000_000u64;
        late.next_sample = k0;
        for i in 0..20_000u64 {
            let t = (k0 + i) as f64 * ts;
            late.do_step(t, ts).unwrap();
            assert_eq!(late.next_sample, k0 + i + 1, "step {i} at t = {t}");
        }
        // A state saved mid-grid restores the grid position too.
        let mut w = StateWriter::new();
        varied.save(&mut w);
        let bytes = w.finish("{test}");
        let mut restored = DOBController::new();
        restored
            .restore(&mut StateReader::open(&bytes, "{test}").unwrap())
            .unwrap();
        restored.do_step(t, ts).unwrap();
        varied.do_step(t, ts).unwrap();
        assert_eq!(restored.get_real(vr::U1), varied.get_real(vr::U1));
        assert_eq!(restored.next_sample, varied.next_sample);
    }
}
