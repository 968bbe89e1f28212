//! The two-axis controller: one independent DOB loop per axis, sampled at Ts.
//!
//! Per axis and sample: shaped reference → error and its rate → desired acceleration
//! (eq. 24) → torque τ = a_N q̈_des + τ̂_dis (eq. 13) or the PD / PID baselines → inverse
//! propeller map → saturation → motor-lag compensation (optional) → command low-pass. The
//! observer is then fed the torque the saturated command really produces (through the motor
//! model), so saturation cannot wind it up.

use crate::actuator::{Propeller, saturate};
use crate::feedforward::{LagCompensator, ReactionModel, coulomb, gravity};
use crate::motor::MotorModel;
use crate::observer::DisturbanceTorqueObserver;
use crate::outer_loop::desired_acceleration;
use crate::params::{AxisParams, ControllerParams, Mode, ParamError};
use crate::pid::{Pid, PidGains};
use crate::prefilter::Prefilter;
use crate::velocity::VelocityFilter;

/// Inputs of one sample \[rad\].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurements {
    pub psi_ref: f64,
    pub phi_ref: f64,
    pub psi: f64,
    pub phi: f64,
}

/// Outputs of one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControlOutput {
    /// Main motor command after saturation \[MU\].
    pub u1: f64,
    /// Side motor command after saturation \[MU\].
    pub u2: f64,
    /// Static torque of the saturated command, prop(u_sat) [N·m].
    pub tau_psi: f64,
    pub tau_phi: f64,
    /// Disturbance estimate: model feed-forward + observer residual [N·m] (reported in
    /// every mode; only `dob` uses it).
    pub tau_dis_hat_psi: f64,
    pub tau_dis_hat_phi: f64,
    /// Tracking error q − y_ref against the shaped reference \[rad\].
    pub e_psi: f64,
    pub e_phi: f64,
    /// Shaped reference y_ref \[rad\].
    pub y_ref_psi: f64,
    pub y_ref_phi: f64,
}

/// Dynamic state of one axis.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    p: AxisParams,
    prop: Propeller,
    u_min: f64,
    u_max: f64,
    prefilter: Prefilter,
    velocity: VelocityFilter,
    observer: DisturbanceTorqueObserver,
    motor: MotorModel,
    pid: Pid,
    q_prev: f64,
    /// Samples the measurement must stay unchanged before the axis counts as at rest.
    rest_samples: u64,
    /// Samples since the measurement last changed.
    still: u64,
    /// Observer state at the last change of the measurement (before any rest).
    snapshot: [f64; 2],
    /// Command of the previous sample (rate limit, command low-pass state) \[MU\].
    u_prev: f64,
    /// Pole e^{−Ts/T_u} of the command low-pass (0 = none).
    cmd_alpha: f64,
    /// Lead (T_m s + 1)²/(T_c s + 1)² on the motor speed command (pass-through for T_c = 0).
    lead: LagCompensator,
}

/// Values one axis produces in a sample.
pub(crate) struct AxisOut {
    pub u: f64,
    pub tau: f64,
    pub tau_dis_hat: f64,
    pub e: f64,
    pub y_ref: f64,
}

/// Number of values per axis in the state vector.
pub(crate) const AXIS_LEN: usize = 16;
/// Version tag leading the state vector (bumped when the layout changes).
const STATE_VERSION: f64 = 3.0;
/// Version, started flag, two axes, reaction model and its lead.
const STATE_LEN: usize = 2 + 2 * AXIS_LEN + 3;

impl Axis {
    pub(crate) fn new(p: AxisParams, prop: Propeller, u_min: f64, u_max: f64, ts: f64) -> Self {
        Self {
            p,
            prop,
            u_min,
            u_max,
            prefilter: Prefilter::new(p.w_ref, ts),
            velocity: VelocityFilter::new(p.t_vel, ts),
            observer: DisturbanceTorqueObserver::new(p.l1, p.l2, p.a_n, ts),
            motor: MotorModel::new(p.t_motor, ts),
            pid: Pid::default(),
            q_prev: 0.0,
            rest_samples: if p.t_rest > 0.0 {
                ((p.t_rest / ts).round() as u64).max(1)
            } else {
                0
            },
            still: 0,
            snapshot: [0.0; 2],
            u_prev: 0.0,
            cmd_alpha: if p.t_u > 0.0 {
                (-ts / p.t_u).exp()
            } else {
                0.0
            },
            lead: LagCompensator::new(p.t_motor, p.tc, ts),
        }
    }

    /// Bumpless start at rest at the measured position, motors stopped.
    pub(crate) fn initialize(&mut self, q: f64) {
        self.prefilter.initialize(q);
        self.velocity.initialize(q);
        self.observer.initialize(q, 0.0);
        self.motor.initialize(0.0);
        self.lead.initialize(0.0);
        self.pid.reset();
        self.q_prev = q;
        self.still = 0;
        self.snapshot = self.observer.state();
        self.u_prev = 0.0;
    }

    /// Rest detection: the measurement unchanged for `rest_samples` samples (stiction holds
    /// the axis, or it moves by less than one encoder count in that time).
    ///
    /// What the observer learns at rest is the stiction's holding torque, which vanishes at
    /// breakaway (sliding friction is the Coulomb term's job). So when the measurement
    /// changes after a rest, the observer returns to its state at the last change before the
    /// rest, shifted to the new position: without that, the push built up at rest adds to
    /// the Coulomb term after breakaway and the axis overshoots into the next stick.
    fn at_rest(&mut self, q: f64) -> bool {
        if q != self.q_prev {
            if self.rest_samples > 0 && self.still >= self.rest_samples {
                self.observer.set_state(self.snapshot);
                self.observer.hold(self.q_prev, q);
            }
            self.still = 0;
            self.snapshot = self.observer.state();
            return false;
        }
        self.still = self.still.saturating_add(1);
        self.rest_samples > 0 && self.still >= self.rest_samples
    }

    fn on_stop(&self, q: f64) -> bool {
        self.p.stop_band > 0.0
            && (q <= self.p.stop_min + self.p.stop_band || q >= self.p.stop_max - self.p.stop_band)
    }

    /// One sample with measured `q`, raw reference `r` and the nominal disturbance
    /// `tau_known` compensated by model (gravity or reaction). `tau_ff` is an extra
    /// feed-forward demand (dob mode only) that the body does not feel at once (the
    /// lag-compensated part of the reaction feed-forward).
    pub(crate) fn sample(
        &mut self,
        mode: Mode,
        ts: f64,
        q: f64,
        r: f64,
        tau_known: f64,
        tau_ff: f64,
    ) -> AxisOut {
        let resting = self.at_rest(q);
        let hold = self.on_stop(q);
        let reference = self.prefilter.output(r);
        // Settled: at rest (when rest detection is on) within ±db of a settled reference.
        // The loop then stops pushing, so it does not hunt between two encoder counts
        // neither of which is the target: observer held, no Coulomb push.
        let settled = self.p.db > 0.0
            && (self.rest_samples == 0 || resting)
            && (q - r).abs() <= self.p.db
            && (reference.y - r).abs() <= self.p.db;
        if hold || settled {
            self.observer.hold(self.q_prev, q);
        }
        // The observer's velocity follows the torque model between encoder counts, so its
        // noise gain on a count step is l2 instead of 1/T_f of the filtered difference.
        let v_diff = self.velocity.estimate(q);
        let v = (1.0 - self.p.v_obs) * v_diff + self.p.v_obs * self.observer.velocity(q);
        let e = q - reference.y;
        let e_dot = v - reference.yd;
        let qdd_des = desired_acceleration(self.p.k, self.p.k1, e, e_dot, reference.ydd);
        // Friction is a nominal model term like gravity: compensated and hidden from the
        // observer, which then estimates only the residual.
        let v_des = reference.yd - self.p.k1 * e;
        let tau_c = if settled {
            0.0
        } else {
            coulomb(self.p.c_ff, v_des, self.p.k1, self.p.fc_band)
        };
        let tau_dis_hat = tau_known + tau_c + self.observer.estimate(q);
        let gains = PidGains {
            kp: self.p.kp,
            ki: self.p.ki,
            kd: self.p.kd,
        };
        let demand = match mode {
            Mode::Dob => self.p.a_n * qdd_des + tau_dis_hat + tau_ff,
            Mode::Pd => self.p.a_n * qdd_des,
            // The classical baseline keeps its derivative on the filtered measurement.
            Mode::Pid => self.pid.output(&gains, e, v_diff),
        };
        let mut u = saturate(self.prop.inverse(demand), self.u_min, self.u_max);
        if mode != Mode::Pid {
            // Motor-lag compensation: the speed command is led through (T_m s + 1)²/(T_c s + 1)²
            // so that the motor, 1/(T_m s + 1)², delivers it with the faster lag
            // 1/(T_c s + 1)²; the loop gains can then be those of a fast actuator. It acts on
            // the speed (the propeller map is static), and the observer still sees the torque
            // of the motor model driven by the final command.
            u = saturate(self.lead.step(u), self.u_min, self.u_max);
        }
        if self.cmd_alpha > 0.0 && mode == Mode::Dob {
            // Command low-pass: the count steps that still reach u are smoothed before the
            // motor (and, for u1, before the reaction's lead kicks the azimuth). The
            // baselines keep their bare law.
            u = self.cmd_alpha * self.u_prev + (1.0 - self.cmd_alpha) * u;
        }
        if hold && self.p.du_max > 0.0 {
            // Lift-off ramp: on a stop the command may rise only at du_max (the motors
            // start at rest), so the main rotor's reaction, K T_z/T_p ≈ 3.6× its static
            // value on a u1 step, grows slowly enough for the side motor to follow it.
            let step = self.p.du_max * ts;
            u = u.clamp(self.u_prev - step, self.u_prev + step);
        }
        // The limits have the last word: one lowered by a retune binds at once, not at the
        // ramp's rate or through the low-pass (with fixed limits u and u_prev are inside them
        // already and this changes nothing).
        u = saturate(u, self.u_min, self.u_max);
        let tau = self.prop.torque(u);
        let tau_observed = self.prop.torque(self.motor.step(u));
        if !(hold || settled) {
            // Held by stiction, a DOB converges to the torque it applies and so only
            // integrates a·q̈_des, creeping out of the stiction band C/(a k k1) at the rate
            // a k k1 |e| / (2 T_m + 2/l2). At rest the Coulomb term is therefore not told to
            // the observer: it is integrated too, and the push towards the target grows by
            // about C every 2 T_m + 2/l2 until the axis breaks away.
            let known = if resting {
                tau_known
            } else {
                tau_known + tau_c
            };
            self.observer.update(q, tau_observed - known);
        }
        if mode == Mode::Pid {
            self.pid.integrate(&gains, e, ts, demand - tau);
        }
        self.prefilter.update(r);
        self.q_prev = q;
        self.u_prev = u;
        AxisOut {
            u,
            tau,
            tau_dis_hat,
            e,
            y_ref: reference.y,
        }
    }

    pub(crate) fn write_state(&self, out: &mut Vec<f64>) {
        out.push(self.q_prev);
        out.extend_from_slice(&self.prefilter.state());
        out.push(self.velocity.state());
        out.extend_from_slice(&self.observer.state());
        out.extend_from_slice(&self.motor.state());
        out.push(self.pid.state());
        out.push(self.still as f64);
        out.extend_from_slice(&self.snapshot);
        out.push(self.u_prev);
        out.extend_from_slice(&self.lead.state());
    }

    pub(crate) fn read_state(&mut self, s: &[f64]) {
        self.q_prev = s[0];
        self.prefilter.set_state([s[1], s[2], s[3]]);
        self.velocity.set_state(s[4]);
        self.observer.set_state([s[5], s[6]]);
        self.motor.set_state([s[7], s[8]]);
        self.pid.set_state(s[9]);
        self.still = s[10] as u64;
        self.snapshot = [s[11], s[12]];
        self.u_prev = s[13];
        self.lead.set_state([s[14], s[15]]);
    }
}

/// DOB controller of the CE 150 with PD and PID baselines.
#[derive(Debug, Clone)]
pub struct Controller {
    params: ControllerParams,
    psi: Axis,
    phi: Axis,
    reaction: ReactionModel,
    reaction_lead: LagCompensator,
    started: bool,
}

impl Controller {
    /// Controller with validated `params`, in its initial state.
    pub fn new(params: ControllerParams) -> Result<Controller, ParamError> {
        params.validate()?;
        let p = &params;
        Ok(Controller {
            psi: Axis::new(p.psi, Propeller::main(p.a1, p.b1), p.u1_min, p.u1_max, p.ts),
            phi: Axis::new(p.phi, Propeller::side(p.a2, p.b2), p.u2_min, p.u2_max, p.ts),
            reaction: ReactionModel::new(p.k_r_ff, p.tz_ff, p.tp_ff, p.ts),
            reaction_lead: LagCompensator::new(p.phi.t_motor, p.tc_ff, p.ts),
            started: false,
            params,
        })
    }

    /// Changes the parameters during a run (online tuning, as Simulink External Mode does):
    /// every filter, observer and integrator keeps its state and the new values act from the
    /// next sample. The sample period and the mode cannot change (they define the state).
    pub fn retune(&mut self, params: ControllerParams) -> Result<(), ParamError> {
        let fixed = |name: &'static str, what: &str| ParamError {
            name,
            reason: format!("{what} cannot change during a run"),
        };
        if params.ts != self.params.ts {
            return Err(fixed("Ts", "the sample period"));
        }
        if params.mode != self.params.mode {
            return Err(fixed("mode", "the control law"));
        }
        let mut next = Controller::new(params)?;
        next.set_state_vector(&self.state_vector())
            .expect("controllers of one sample period share the state layout");
        *self = next;
        Ok(())
    }

    /// The parameters in use.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// One sample period: measurements and references at t_k → commands held to t_{k+1}.
    /// The first sample after construction or [`Self::reset`] initialises every filter at
    /// the measured angles (bumpless start).
    pub fn sample(&mut self, m: &Measurements) -> ControlOutput {
        if !self.started {
            self.psi.initialize(m.psi);
            self.phi.initialize(m.phi);
            self.reaction.initialize(0.0);
            self.reaction_lead.initialize(0.0);
            self.started = true;
        }
        let p = self.params;
        let psi = self.psi.sample(
            p.mode,
            p.ts,
            m.psi,
            m.psi_ref,
            gravity(p.tau_g_ff, m.psi),
            0.0,
        );
        // The reaction acts on the body at once; its compensation must pass the side motor's
        // lag. The observer is told the reaction itself, the demand gets its lead-filtered
        // version minus the reaction (added back inside as a known torque).
        let tau_r = self.reaction.step(psi.u);
        let lead = self.reaction_lead.step(tau_r) - tau_r;
        let phi = self.phi.sample(p.mode, p.ts, m.phi, m.phi_ref, tau_r, lead);
        ControlOutput {
            u1: psi.u,
            u2: phi.u,
            tau_psi: psi.tau,
            tau_phi: phi.tau,
            tau_dis_hat_psi: psi.tau_dis_hat,
            tau_dis_hat_phi: phi.tau_dis_hat,
            e_psi: psi.e,
            e_phi: phi.e,
            y_ref_psi: psi.y_ref,
            y_ref_phi: phi.y_ref,
        }
    }

    /// Back to the state right after construction.
    pub fn reset(&mut self) {
        self.started = false;
        self.psi.initialize(0.0);
        self.phi.initialize(0.0);
        self.reaction.initialize(0.0);
        self.reaction_lead.initialize(0.0);
    }

    /// The complete internal state, for FMU state save and serialisation. Layout:
    /// version, started flag, ψ axis, φ axis (q_prev, prefilter y ẏ ÿ, velocity filter,
    /// observer z1 z2, motor ω̂ ω̂̇, PID integral, samples at rest, observer
    /// state before the rest z1 z2, previous command, motor-lag lead (2)), reaction filter,
    /// reaction lead (2).
    pub fn state_vector(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(STATE_LEN);
        v.push(STATE_VERSION);
        v.push(if self.started { 1.0 } else { 0.0 });
        self.psi.write_state(&mut v);
        self.phi.write_state(&mut v);
        v.push(self.reaction.state());
        v.extend_from_slice(&self.reaction_lead.state());
        v
    }

    /// Restore a state from [`Self::state_vector`] of a controller with the same layout.
    pub fn set_state_vector(&mut self, v: &[f64]) -> Result<(), String> {
        if v.len() != STATE_LEN {
            return Err(format!(
                "controller state has {} values, expected {STATE_LEN}",
                v.len()
            ));
        }
        if v[0] != STATE_VERSION {
            return Err(format!(
                "controller state version {} is not {STATE_VERSION}",
                v[0]
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("controller state value {i} is {}", v[i]));
        }
        if v[1] != 0.0 && v[1] != 1.0 {
            return Err(format!(
                "controller state flag 'started' is {}, expected 0 or 1",
                v[1]
            ));
        }
        self.started = v[1] == 1.0;
        self.psi.read_state(&v[2..2 + AXIS_LEN]);
        self.phi.read_state(&v[2 + AXIS_LEN..2 + 2 * AXIS_LEN]);
        self.reaction.set_state(v[STATE_LEN - 3]);
        self.reaction_lead
            .set_state([v[STATE_LEN - 2], v[STATE_LEN - 1]]);
        Ok(())
    }
}
