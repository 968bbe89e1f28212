//! A Co-Simulation FMU as a [`CoSimUnit`]: a thin, checked pass-through.

use std::sync::Arc;

use crate::error::{FmuError, ImportError};
use crate::fmu::Shared;
use crate::instance::RawInstance;
use crate::model_info::ModelInfo;
use crate::unit::{CoSimUnit, Interface, UnitOptions};

pub(crate) struct CsUnit {
    raw: RawInstance,
    /// Used by `setup_experiment` when the master passes no tolerance.
    tolerance: Option<f64>,
}

impl CsUnit {
    pub fn new(fmu: Arc<Shared>, name: &str, opts: &UnitOptions) -> Result<CsUnit, ImportError> {
        let tolerance = opts.tolerance;
        let raw = RawInstance::new(fmu, name, Interface::CoSimulation, opts.logging_on)?;
        Ok(CsUnit { raw, tolerance })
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

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), FmuError> {
        self.raw.set_boolean(vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), FmuError> {
        self.raw.get_boolean(vrs, values)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(self.raw.refuse(
                "fmi2DoStep",
                format!("step [{t}, {t} + {h}] is not a finite step with h > 0"),
            ));
        }
        self.raw.do_step(t, h)
    }

    fn terminate(&mut self) -> Result<(), FmuError> {
        self.raw.terminate()
    }
}
