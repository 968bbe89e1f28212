//! A Co-Simulation FMU as a [`CoSimUnit`]: a thin, checked pass-through.

use std::sync::Arc;

use crate::error::{FmuError, ImportError, Status};
use crate::instance::RawInstance;
use crate::loaded::Shared;
use crate::model_info::ModelInfo;
use crate::unit::{CoSimUnit, Interface, StepEnd, UnitOptions};

pub(crate) struct CsUnit {
    raw: RawInstance,
    /// Used by `setup_experiment` when the master passes no tolerance.
    tolerance: Option<f64>,
}

impl CsUnit {
    pub fn new(fmu: Arc<Shared>, name: &str, opts: &UnitOptions) -> Result<CsUnit, ImportError> {
        let tolerance = opts.tolerance;
        let raw = RawInstance::new(fmu, name, Interface::CoSimulation, opts)?;
        Ok(CsUnit { raw, tolerance })
    }
}

impl CsUnit {
    /// A discarded step: a normal end when the slave asks to terminate, else the error.
    fn after_discard(&mut self, discard: FmuError, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        match self.raw.terminated_status() {
            Ok(true) => {}
            Ok(false) => {
                return Err(FmuError {
                    message: format!(
                        "{} (the step was not completed and the FMU did not ask to terminate)",
                        discard.message
                    ),
                    ..discard
                });
            }
            Err(e) => {
                return Err(FmuError {
                    message: format!(
                        "{}; asking whether it terminated failed: {}",
                        discard.message, e.message
                    ),
                    ..discard
                });
            }
        }
        let time = self.raw.last_successful_time().map_err(|e| FmuError {
            message: format!(
                "the FMU asked to terminate, but its last successful time is unknown: {}",
                e.message
            ),
            ..e
        })?;
        if !(time.is_finite() && time >= t - 1e-9 * h && time <= t + h * (1.0 + 1e-9)) {
            return Err(self.raw.refuse(
                "fmi2GetRealStatus",
                format!(
                    "the FMU asked to terminate at fmi2LastSuccessfulTime = {time} s, outside its \
                     step [{t}, {}] s",
                    t + h
                ),
            ));
        }
        Ok(StepEnd::Terminated { time })
    }
}

impl CoSimUnit for CsUnit {
    fn instance_name(&self) -> &str {
        self.raw.name()
    }

    fn info(&self) -> &ModelInfo {
        &self.raw.fmu.desc.info
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), FmuError> {
        self.raw
            .setup_experiment(tolerance.or(self.tolerance), start, stop)
    }

    fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.raw.enter_initialization_mode()
    }

    fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.raw.exit_initialization_mode()
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.raw.set_real(vrs, values)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.raw.get_real(vrs, values)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.raw.set_integer(vrs, values)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.raw.get_integer(vrs, values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        self.raw.set_string(vrs, values)
    }

    fn get_string(&mut self, vrs: &[u32], values: &mut [String]) -> Result<(), FmuError> {
        self.raw.get_string(vrs, values)
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.raw.set_boolean(vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.raw.get_boolean(vrs, values)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, FmuError> {
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(self.raw.refuse(
                "fmi2DoStep",
                format!("step [{t}, {t} + {h}] is not a finite step with h > 0"),
            ));
        }
        match self.raw.do_step(t, h) {
            Ok(()) => Ok(StepEnd::Completed),
            // FMI 2.0 §4.2.3: after fmi2Discard the master asks whether the slave wants to
            // stop (fmi2Terminated) and up to when it computed (fmi2LastSuccessfulTime).
            Err(e) if e.status == Status::Discard => self.after_discard(e, t, h),
            Err(e) => Err(e),
        }
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.raw.terminate()
    }

    fn can_vary_step(&self) -> bool {
        self.raw.fmu.desc.info.cs_variable_step
    }
}
