//! The plant as a stateful object: what the FMI binding drives.

use crate::io::{Inputs, Outputs, quantize};
use crate::modes::{AxisMode, Modes};
use crate::params::Params;
use crate::physics::{self, N_EVENT_INDICATORS, N_STATES, idx};
use hybrid_ode::{EventOutcome, FixedStepRk4, HybridSystem};

/// CE 150 helicopter: parameters, inputs, the 9 continuous states and the axis modes.
#[derive(Debug, Clone)]
pub struct Plant {
    /// Parameters (validated at a `step` whenever they differ from the last valid set).
    pub params: Params,
    /// Inputs, held over a `step`.
    pub inputs: Inputs,
    /// `[ψ, ψ̇, φ, φ̇, ω1, ω̇1, ω2, ω̇2, x_r]`, see [`idx`].
    pub x: [f64; N_STATES],
    modes: Modes,
    events: u64,
    solver: FixedStepRk4,
    /// The parameters last found valid: a step checks them again only when they changed, so
    /// a step does not pay a whole validation (about 600 instructions) for unchanged values.
    validated: Option<Params>,
}

impl Plant {
    /// At rest at (`psi0`, `phi0`), motors stopped, reaction filter at 0; modes resolved (with the
    /// defaults: elevation on the lower stop, azimuth stuck).
    pub fn new(params: Params) -> Plant {
        let mut x = [0.0; N_STATES];
        x[idx::PSI] = params.psi0;
        x[idx::PHI] = params.phi0;
        let solver = FixedStepRk4::new(params.solver_step);
        let mut plant = Plant {
            validated: None,
            params,
            inputs: Inputs::default(),
            x,
            modes: Modes {
                psi: AxisMode::Stuck,
                phi: AxisMode::Stuck,
            },
            events: 0,
            solver,
        };
        plant.reinit_modes();
        plant
    }

    /// Derivatives of `self.x` under `self.inputs` and the current modes.
    pub fn derivatives(&self, dx: &mut [f64; N_STATES]) {
        physics::derivatives(&self.params, &self.inputs, &self.modes, &self.x, dx);
    }

    /// Event indicators (see [`physics::event_indicators`]).
    pub fn event_indicators(&self, z: &mut [f64; N_EVENT_INDICATORS]) {
        physics::event_indicators(&self.params, &self.inputs, &self.modes, &self.x, z);
    }

    /// Event iteration at the current state and inputs: switches modes, re-initialises
    /// velocities to 0 on stick/stop and clamps positions to the stops. Returns whether a
    /// continuous state changed. Call it after inputs change discontinuously (ME: in event mode),
    /// since an input step can move an indicator across zero without any integration.
    pub fn update_modes(&mut self) -> bool {
        physics::settle_modes(&self.params, &self.inputs, &mut self.modes, &mut self.x)
    }

    /// Derives the modes from the state alone, forgetting the current ones: an axis with
    /// nonzero velocity slides that way, one at rest is stuck, on a stop, or breaks away. For
    /// states set from outside (initial values, a restored state without modes); during a
    /// simulation use [`Plant::update_modes`], which keeps the sliding direction.
    pub fn reinit_modes(&mut self) -> bool {
        self.modes = Modes {
            psi: AxisMode::Stuck,
            phi: AxisMode::Stuck,
        };
        self.update_modes()
    }

    /// Co-simulation step: integrates `[t, t + h]` with the inputs held, by RK4 at
    /// `params.solver_step` on a grid anchored at `t`, handling every event inside.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("communication step h = {h} must be finite and > 0"));
        }
        if !t.is_finite() {
            return Err(format!("step start time t = {t} is not finite"));
        }
        if self.validated.as_ref() != Some(&self.params) {
            self.params.validate()?;
            self.validated = Some(self.params.clone());
        }
        // Inputs may have jumped since the last step: that is an event at t.
        self.update_modes();
        self.solver.set_step_size(self.params.solver_step);
        let mut sys = Dynamics {
            params: &self.params,
            inputs: &self.inputs,
            modes: &mut self.modes,
            events: &mut self.events,
        };
        self.solver
            .integrate(&mut sys, t, t + h, &mut self.x)
            .map(|_| ())
            .map_err(|e| format!("plant step [{t}, {}]: {e}", t + h))
    }

    /// Outputs; angles quantized to encoder counts when `params.quantize` (ψ counted from the
    /// lower stop, where the incremental encoder is zeroed at power-up; φ from 0).
    pub fn outputs(&self) -> Outputs {
        let p = &self.params;
        let (mut psi, mut phi) = (self.x[idx::PSI], self.x[idx::PHI]);
        if p.quantize {
            psi = quantize(psi, p.psi_min, p.K_psi);
            phi = quantize(phi, 0.0, p.K_phi);
        }
        Outputs {
            psi,
            phi,
            psi_dot: self.x[idx::PSI_DOT],
            phi_dot: self.x[idx::PHI_DOT],
            omega1: self.x[idx::OMEGA1],
            omega2: self.x[idx::OMEGA2],
            tau1: physics::tau1(p, self.x[idx::OMEGA1]),
            tau2: physics::tau2(p, self.x[idx::OMEGA2]),
            tau_r: physics::tau_r(p, self.inputs.u1, self.x[idx::X_R]),
        }
    }

    /// Typical magnitudes of the states for solver scaling: angles and rates ~1 rad, motor
    /// speeds ~1 MU, motor accelerations ~1/T (10 MU/s main, 4 MU/s side), x_r ~1 MU.
    pub fn nominals() -> [f64; N_STATES] {
        [1.0, 1.0, 1.0, 1.0, 1.0, 10.0, 1.0, 4.0, 1.0]
    }

    /// Current modes.
    pub fn modes(&self) -> Modes {
        self.modes
    }

    /// Number of events handled inside `step` since construction (input-change event iterations
    /// at step starts are not counted).
    pub fn event_count(&self) -> u64 {
        self.events
    }

    /// Discrete state for serialization: `[ψ mode, φ mode, 0, 0]` with the codes of
    /// [`AxisMode::code`]; the last two entries are reserved and must be 0.
    pub fn modes_code(&self) -> [i32; 4] {
        [self.modes.psi.code(), self.modes.phi.code(), 0, 0]
    }

    /// Restores the discrete state written by [`Plant::modes_code`].
    pub fn set_modes_code(&mut self, code: [i32; 4]) -> Result<(), String> {
        let mode = |i: usize, name: &str| {
            AxisMode::from_code(code[i])
                .ok_or_else(|| format!("modes code [{i}] ({name} mode) = {} is unknown", code[i]))
        };
        let psi = mode(0, "psi")?;
        let phi = mode(1, "phi")?;
        for (i, &c) in code.iter().enumerate().skip(2) {
            if c != 0 {
                return Err(format!("modes code [{i}] = {c} is reserved and must be 0"));
            }
        }
        self.modes = Modes { psi, phi };
        Ok(())
    }
}

/// The plant as seen by the integrator during one `step` (borrows disjoint fields of [`Plant`]
/// so the solver's scratch and the state vector stay in place).
struct Dynamics<'a> {
    params: &'a Params,
    inputs: &'a Inputs,
    modes: &'a mut Modes,
    events: &'a mut u64,
}

/// The integrator hands out slices; the model works on fixed-size arrays.
fn as_state(x: &[f64]) -> Result<&[f64; N_STATES], String> {
    x.try_into()
        .map_err(|_| format!("state vector has length {}, expected {N_STATES}", x.len()))
}

impl HybridSystem for Dynamics<'_> {
    type Error = String;

    fn n_states(&self) -> usize {
        N_STATES
    }

    fn n_indicators(&self) -> usize {
        N_EVENT_INDICATORS
    }

    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        let dx: &mut [f64; N_STATES] =
            dx.try_into().map_err(|_| "derivative length".to_string())?;
        physics::derivatives(self.params, self.inputs, self.modes, as_state(x)?, dx);
        Ok(())
    }

    fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), String> {
        let z: &mut [f64; N_EVENT_INDICATORS] =
            z.try_into().map_err(|_| "indicator length".to_string())?;
        physics::event_indicators(self.params, self.inputs, self.modes, as_state(x)?, z);
        Ok(())
    }

    fn handle_event(&mut self, _t: f64, x: &mut [f64]) -> Result<EventOutcome, String> {
        let len = x.len();
        let x: &mut [f64; N_STATES] = x
            .try_into()
            .map_err(|_| format!("state vector has length {len}, expected {N_STATES}"))?;
        *self.events += 1;
        let states_changed = physics::settle_modes(self.params, self.inputs, self.modes, x);
        Ok(EventOutcome {
            states_changed,
            next_time_event: None,
            terminate: false,
        })
    }
}
