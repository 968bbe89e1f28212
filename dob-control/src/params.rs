//! Controller parameters, the documented default tuning, the paper's preset, validation.
//!
//! Every field maps to one FMI parameter, named in one table ([`ControllerParams::named_values`],
//! [`ControllerParams::real_mut`]); [`ParamError::name`] is that variable's name.
//! The default tuning and its margins are derived in the FMU's documentation
//! (`fmu-controller/doc/index.html`).

use std::fmt;

/// Control law selector (FMI integer parameter `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// PD outer loop + disturbance observer (the paper).
    Dob = 1,
    /// Same outer loop without disturbance compensation (τ̂_dis = 0).
    Pd = 2,
    /// Classical PID baseline.
    Pid = 3,
}

impl Mode {
    /// Mode from its FMI integer code.
    pub fn from_code(code: i32) -> Result<Mode, String> {
        match code {
            1 => Ok(Mode::Dob),
            2 => Ok(Mode::Pd),
            3 => Ok(Mode::Pid),
            _ => Err(format!("unknown mode {code} (1 = dob, 2 = pd, 3 = pid)")),
        }
    }

    /// FMI integer code.
    pub fn code(self) -> i32 {
        self as i32
    }

    /// Lower-case name used in result files ("dob", "pd", "pid").
    pub fn name(self) -> &'static str {
        match self {
            Mode::Dob => "dob",
            Mode::Pd => "pd",
            Mode::Pid => "pid",
        }
    }
}

/// Parameters of one axis (elevation ψ or azimuth φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisParams {
    /// Lyapunov convergence rate k of eq. 24 [1/s].
    pub k: f64,
    /// Sliding-surface slope k1 of eq. 15 [1/s].
    pub k1: f64,
    /// Observer coefficient l1 = product of the observer pole magnitudes [1/s²].
    pub l1: f64,
    /// Observer coefficient l2 = sum of the observer pole magnitudes [1/s].
    pub l2: f64,
    /// Nominal inertia a_N [kg·m²].
    pub a_n: f64,
    /// Prefilter bandwidth ω of ω³/(s + ω)³ [rad/s]; 0 = raw steps.
    pub w_ref: f64,
    /// Velocity filter time constant T_f \[s\]; 0 = plain difference.
    pub t_vel: f64,
    /// Motor time constant of the observer's motor model \[s\]; 0 = observer fed prop(u_sat).
    pub t_motor: f64,
    /// PID proportional gain [N·m/rad].
    pub kp: f64,
    /// PID integral gain [N·m/(rad·s)].
    pub ki: f64,
    /// PID derivative gain [N·m·s/rad].
    pub kd: f64,
    /// Lower end stop \[rad\].
    pub stop_min: f64,
    /// Upper end stop \[rad\].
    pub stop_max: f64,
    /// Observer hold band at the stops \[rad\]; 0 = never hold.
    pub stop_band: f64,
    /// Coulomb friction compensation [N·m]; 0 = off.
    pub c_ff: f64,
    /// Error band over which the friction compensation fades in \[rad\].
    pub fc_band: f64,
    /// Rest time after which an unchanged measurement holds the observer \[s\]; 0 = never.
    pub t_rest: f64,
    /// Slew-rate limit of the motor command [MU/s]; 0 = none.
    pub du_max: f64,
    /// Share of the observer's model-based velocity ẑ2 + l2 q in ė (the rest from the
    /// filtered difference) \[1\]; 0 = filtered difference only.
    pub v_obs: f64,
    /// Time constant of the first-order low-pass on the motor command \[s\]; 0 = none.
    pub t_u: f64,
    /// Settle band around a settled reference \[rad\]; 0 = none.
    pub db: f64,
    /// Target lag T_c of the motor-lag compensator on the command (dob and pd modes): the
    /// motor model's lag T_m is led to T_c \[s\]; 0 = none.
    pub tc: f64,
}

/// Parameters of the whole controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    /// Elevation axis.
    pub psi: AxisParams,
    /// Azimuth axis.
    pub phi: AxisParams,
    /// Sample period \[s\].
    pub ts: f64,
    /// Main motor command range \[MU\].
    pub u1_min: f64,
    pub u1_max: f64,
    /// Side motor command range \[MU\].
    pub u2_min: f64,
    pub u2_max: f64,
    /// Main propeller τ1 = a1 ω² + b1 ω [N·m/MU², N·m/MU].
    pub a1: f64,
    pub b1: f64,
    /// Side propeller τ2 = a2 ω|ω| + b2 ω [N·m/MU², N·m/MU].
    pub a2: f64,
    pub b2: f64,
    /// Control law.
    pub mode: Mode,
    /// Gravity feed-forward τ_g cos ψ on the elevation [N·m]; 0 = off.
    pub tau_g_ff: f64,
    /// Reaction feed-forward gain K on the azimuth [N·m/MU]; 0 = off.
    pub k_r_ff: f64,
    /// Reaction model zero T_z \[s\].
    pub tz_ff: f64,
    /// Reaction model pole T_p \[s\].
    pub tp_ff: f64,
    /// Target lag T_c of the reaction feed-forward's motor-lag compensator \[s\]; 0 = none.
    pub tc_ff: f64,
}

/// A parameter that cannot be used, named by its FMI variable.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// FMI variable name, e.g. "Ts", "l1_psi", "u1_max", "mode".
    pub name: &'static str,
    /// Why the value is rejected.
    pub reason: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter {}: {}", self.name, self.reason)
    }
}

impl std::error::Error for ParamError {}

/// FMI names of one axis' fields.
pub(crate) struct AxisNames {
    pub k: &'static str,
    pub k1: &'static str,
    pub l1: &'static str,
    pub l2: &'static str,
    pub a_n: &'static str,
    pub w_ref: &'static str,
    pub t_vel: &'static str,
    pub t_motor: &'static str,
    pub kp: &'static str,
    pub ki: &'static str,
    pub kd: &'static str,
    pub stop_min: &'static str,
    pub stop_max: &'static str,
    pub stop_band: &'static str,
    pub c_ff: &'static str,
    pub fc_band: &'static str,
    pub t_rest: &'static str,
    pub du_max: &'static str,
    pub v_obs: &'static str,
    pub t_u: &'static str,
    pub db: &'static str,
    pub tc: &'static str,
}

pub(crate) const PSI_NAMES: AxisNames = AxisNames {
    k: "k_psi",
    k1: "k1_psi",
    l1: "l1_psi",
    l2: "l2_psi",
    a_n: "aN_psi",
    w_ref: "wref_psi",
    t_vel: "Tv_psi",
    t_motor: "Tm_psi",
    kp: "Kp_psi",
    ki: "Ki_psi",
    kd: "Kd_psi",
    stop_min: "psi_stop_min",
    stop_max: "psi_stop_max",
    stop_band: "stop_band_psi",
    c_ff: "Cff_psi",
    fc_band: "fc_band_psi",
    t_rest: "Trest_psi",
    du_max: "dumax_psi",
    v_obs: "vobs_psi",
    t_u: "Tu_psi",
    db: "db_psi",
    tc: "Tc_psi",
};

pub(crate) const PHI_NAMES: AxisNames = AxisNames {
    k: "k_phi",
    k1: "k1_phi",
    l1: "l1_phi",
    l2: "l2_phi",
    a_n: "aN_phi",
    w_ref: "wref_phi",
    t_vel: "Tv_phi",
    t_motor: "Tm_phi",
    kp: "Kp_phi",
    ki: "Ki_phi",
    kd: "Kd_phi",
    stop_min: "phi_stop_min",
    stop_max: "phi_stop_max",
    stop_band: "stop_band_phi",
    c_ff: "Cff_phi",
    fc_band: "fc_band_phi",
    t_rest: "Trest_phi",
    du_max: "dumax_phi",
    v_obs: "vobs_phi",
    t_u: "Tu_phi",
    db: "db_phi",
    tc: "Tc_phi",
};

/// The per-axis half of the parameter table: every [`AxisParams`] field, whose FMI name is the
/// same field of [`AxisNames`].
macro_rules! axis_param_table {
    ($($f:ident),* $(,)?) => {
        impl AxisParams {
            fn named(&self, n: &AxisNames, out: &mut Vec<(&'static str, f64)>) {
                // No `..`: a field missing from the table is a compile error.
                let AxisParams { $($f: _),* } = self;
                let AxisNames { $($f: _),* } = n;
                $(out.push((n.$f, self.$f));)*
            }

            fn field_mut(&mut self, n: &AxisNames, name: &str) -> Option<&mut f64> {
                $(if name == n.$f {
                    return Some(&mut self.$f);
                })*
                None
            }
        }
    };
}

axis_param_table!(
    k, k1, l1, l2, a_n, w_ref, t_vel, t_motor, kp, ki, kd, stop_min, stop_max, stop_band, c_ff,
    fc_band, t_rest, du_max, v_obs, t_u, db, tc,
);

/// The whole-controller half of the parameter table: FMI name → field.
macro_rules! param_table {
    ($($n:literal => $f:ident),* $(,)?) => {
        impl ControllerParams {
            /// Every real parameter under its FMI variable name (`mode` is the one integer
            /// parameter): lets a master set a whole parameter set on the FMU by name.
            pub fn named_values(&self) -> Vec<(&'static str, f64)> {
                // No `..`: a field missing from the table is a compile error.
                let ControllerParams { $($f: _,)* psi: _, phi: _, mode: _ } = self;
                let mut out = vec![$(($n, self.$f)),*];
                self.psi.named(&PSI_NAMES, &mut out);
                self.phi.named(&PHI_NAMES, &mut out);
                out
            }

            /// The real parameter of FMI name `name`, if there is one.
            pub fn real_mut(&mut self, name: &str) -> Option<&mut f64> {
                $(if name == $n {
                    return Some(&mut self.$f);
                })*
                self.psi
                    .field_mut(&PSI_NAMES, name)
                    .or_else(|| self.phi.field_mut(&PHI_NAMES, name))
            }
        }
    };
}

param_table!(
    "Ts" => ts, "u1_min" => u1_min, "u1_max" => u1_max, "u2_min" => u2_min,
    "u2_max" => u2_max, "a1" => a1, "b1" => b1, "a2" => a2, "b2" => b2,
    "tau_g_ff" => tau_g_ff, "K_r_ff" => k_r_ff, "Tz_ff" => tz_ff, "Tp_ff" => tp_ff,
    "Tc_ff" => tc_ff,
);

const DEG: f64 = std::f64::consts::PI / 180.0;

impl Default for ControllerParams {
    /// The stable documented tuning (`fmu-controller/doc/index.html`): gains with ≥ 45° phase margin on the
    /// loop with motor lag and one-sample delay, fast observer fed by a motor model,
    /// gravity and reaction feed-forward, observer hold on the end stops.
    fn default() -> Self {
        let psi = AxisParams {
            k: 2.0,
            k1: 3.0,
            l1: 100.0,
            l2: 20.0,
            a_n: 0.005435,
            w_ref: 3.0,
            t_vel: 0.02,
            t_motor: 0.1,
            kp: 0.005435 * 3.0 * 4.0,
            ki: 0.005435 * 4.0,
            kd: 0.005435 * 4.0,
            stop_min: -45.0 * DEG,
            stop_max: 45.0 * DEG,
            stop_band: 0.5 * DEG,
            c_ff: 0.002,
            fc_band: 0.1 * DEG,
            t_rest: 0.0,
            du_max: 0.25,
            v_obs: 1.0,
            t_u: 0.02,
            db: 0.0,
            tc: 0.0,
        };
        let phi = AxisParams {
            k: 2.5,
            k1: 3.0,
            l1: 100.0,
            l2: 20.0,
            a_n: 0.002,
            w_ref: 2.0,
            t_vel: 0.01,
            t_motor: 0.25,
            kp: 0.002 * 6.0,
            ki: 0.002 * 3.0,
            kd: 0.002 * 4.0,
            stop_min: -130.0 * DEG,
            stop_max: 130.0 * DEG,
            stop_band: 0.5 * DEG,
            c_ff: 0.001,
            fc_band: 0.1 * DEG,
            t_rest: 0.2,
            du_max: 0.0,
            v_obs: 1.0,
            t_u: 0.02,
            db: 0.0,
            tc: 0.1,
        };
        Self {
            psi,
            phi,
            ts: 1e-3,
            u1_min: 0.0,
            u1_max: 1.0,
            u2_min: -1.0,
            u2_max: 1.0,
            a1: 0.047,
            b1: 0.089,
            a2: 0.268,
            b2: 0.0408,
            mode: Mode::Dob,
            tau_g_ff: 0.071,
            k_r_ff: 0.0352,
            tz_ff: 2.7,
            tp_ff: 0.75,
            tc_ff: 0.0,
        }
    }
}

impl ControllerParams {
    /// The paper's pure law: k_ψ = 4, k1_ψ = 6, k_φ = 5, k1_φ = 20, l1_ψ = 0.6, l2_ψ = 1.7,
    /// l1_φ = 1.2, l2_φ = 1.7, no feed-forward, no observer hold, observer fed prop(u_sat),
    /// raw reference steps. Only the velocity estimate and actuator limits are kept.
    pub fn paper() -> Self {
        let d = Self::default();
        let off = |a: AxisParams| AxisParams {
            w_ref: 0.0,
            t_motor: 0.0,
            stop_band: 0.0,
            c_ff: 0.0,
            t_rest: 0.0,
            du_max: 0.0,
            v_obs: 0.0,
            t_u: 0.0,
            db: 0.0,
            tc: 0.0,
            ..a
        };
        Self {
            psi: AxisParams {
                k: 4.0,
                k1: 6.0,
                l1: 0.6,
                l2: 1.7,
                ..off(d.psi)
            },
            phi: AxisParams {
                k: 5.0,
                k1: 20.0,
                l1: 1.2,
                l2: 1.7,
                ..off(d.phi)
            },
            tau_g_ff: 0.0,
            k_r_ff: 0.0,
            ..d
        }
    }

    /// Check every value; the first offending parameter is reported by its FMI name.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("Ts", self.ts)?;
        validate_axis(&self.psi, &PSI_NAMES)?;
        validate_axis(&self.phi, &PHI_NAMES)?;
        range("u1_min", "u1_max", self.u1_min, self.u1_max)?;
        range("u2_min", "u2_max", self.u2_min, self.u2_max)?;
        propeller("a1", "b1", self.a1, self.b1)?;
        propeller("a2", "b2", self.a2, self.b2)?;
        if self.u1_max <= 0.0 {
            return Err(err(
                "u1_max",
                format!("{} must be > 0: the main rotor only pushes", self.u1_max),
            ));
        }
        finite("tau_g_ff", self.tau_g_ff)?;
        finite("K_r_ff", self.k_r_ff)?;
        non_negative("Tz_ff", self.tz_ff)?;
        non_negative("Tp_ff", self.tp_ff)?;
        non_negative("Tc_ff", self.tc_ff)?;
        if self.tc_ff > 0.0 && self.phi.tc > 0.0 && self.phi.t_motor > 0.0 {
            return Err(err(
                "Tc_ff",
                format!(
                    "{} and Tc_phi = {} both lead the side motor's lag: the reaction \
                     feed-forward already passes the azimuth's compensator, set one to 0",
                    self.tc_ff, self.phi.tc
                ),
            ));
        }
        Ok(())
    }
}

fn validate_axis(a: &AxisParams, n: &AxisNames) -> Result<(), ParamError> {
    positive(n.k, a.k)?;
    positive(n.k1, a.k1)?;
    // s² + l2 s + l1 is Hurwitz iff l1 > 0 and l2 > 0 (complex poles are allowed).
    positive(n.l1, a.l1)?;
    positive(n.l2, a.l2)?;
    positive(n.a_n, a.a_n)?;
    non_negative(n.w_ref, a.w_ref)?;
    non_negative(n.t_vel, a.t_vel)?;
    non_negative(n.t_motor, a.t_motor)?;
    non_negative(n.kp, a.kp)?;
    non_negative(n.ki, a.ki)?;
    non_negative(n.kd, a.kd)?;
    range(n.stop_min, n.stop_max, a.stop_min, a.stop_max)?;
    non_negative(n.stop_band, a.stop_band)?;
    non_negative(n.c_ff, a.c_ff)?;
    non_negative(n.fc_band, a.fc_band)?;
    non_negative(n.t_rest, a.t_rest)?;
    non_negative(n.du_max, a.du_max)?;
    unit_interval(n.v_obs, a.v_obs)?;
    non_negative(n.t_u, a.t_u)?;
    non_negative(n.db, a.db)?;
    non_negative(n.tc, a.tc)?;
    Ok(())
}

fn err(name: &'static str, reason: String) -> ParamError {
    ParamError { name, reason }
}

fn finite(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(name, format!("{v} is not a finite number")))
    }
}

fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(err(name, format!("{v} must be > 0")))
    }
}

fn non_negative(name: &'static str, v: f64) -> Result<(), ParamError> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(err(name, format!("{v} must be >= 0")))
    }
}

fn unit_interval(name: &'static str, v: f64) -> Result<(), ParamError> {
    finite(name, v)?;
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(err(name, format!("{v} must lie in [0, 1]")))
    }
}

fn range(lo_name: &'static str, hi_name: &'static str, lo: f64, hi: f64) -> Result<(), ParamError> {
    finite(lo_name, lo)?;
    finite(hi_name, hi)?;
    if lo < hi {
        Ok(())
    } else {
        Err(err(hi_name, format!("{hi} must exceed {lo_name} = {lo}")))
    }
}

fn propeller(a_name: &'static str, b_name: &'static str, a: f64, b: f64) -> Result<(), ParamError> {
    non_negative(a_name, a)?;
    non_negative(b_name, b)?;
    if a + b > 0.0 {
        Ok(())
    } else {
        Err(err(
            b_name,
            format!("{a_name} and {b_name} are both 0: no thrust"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        ControllerParams::default().validate().unwrap();
        ControllerParams::paper().validate().unwrap();
    }

    #[test]
    fn both_side_motor_leads_at_once_are_rejected() {
        let p = ControllerParams {
            tc_ff: 0.15,
            ..ControllerParams::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "Tc_ff");
        assert!(e.reason.contains("Tc_phi"), "{e}");
        // Either one alone is fine.
        ControllerParams {
            phi: AxisParams { tc: 0.0, ..p.phi },
            ..p
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn each_name_of_the_table_reaches_its_own_field() {
        let d = ControllerParams::default();
        let names: Vec<_> = d.named_values().into_iter().map(|(n, _)| n).collect();
        assert_eq!(names.len(), 14 + 2 * 22);
        for (i, name) in names.iter().enumerate() {
            let mut p = d;
            *p.real_mut(name).expect(name) = 1e6 + i as f64;
            // Exactly this entry changed: names are unique and map to distinct fields.
            for ((n, v), (_, v0)) in p.named_values().into_iter().zip(d.named_values()) {
                if n == *name {
                    assert_eq!(v, 1e6 + i as f64, "{n}");
                } else {
                    assert_eq!(v.to_bits(), v0.to_bits(), "{n} changed with {name}");
                }
            }
        }
        let mut p = d;
        assert!(p.real_mut("mode").is_none() && p.real_mut("k_theta").is_none());
    }

    #[test]
    fn paper_preset_holds_published_values() {
        let p = ControllerParams::paper();
        assert_eq!(
            (p.psi.k, p.psi.k1, p.psi.l1, p.psi.l2),
            (4.0, 6.0, 0.6, 1.7)
        );
        assert_eq!(
            (p.phi.k, p.phi.k1, p.phi.l1, p.phi.l2),
            (5.0, 20.0, 1.2, 1.7)
        );
        assert_eq!((p.psi.a_n, p.phi.a_n), (0.005435, 0.002));
        assert_eq!(
            (
                p.tau_g_ff,
                p.k_r_ff,
                p.psi.t_motor,
                p.psi.stop_band,
                p.psi.w_ref
            ),
            (0.0, 0.0, 0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn mode_codes() {
        assert_eq!(Mode::from_code(1), Ok(Mode::Dob));
        assert_eq!(Mode::from_code(3).map(Mode::code), Ok(3));
        assert!(Mode::from_code(0).unwrap_err().contains("unknown mode 0"));
    }

    #[test]
    fn errors_name_the_fmi_variable() {
        let d = ControllerParams::default();
        let cases: Vec<(ControllerParams, &str)> = vec![
            (ControllerParams { ts: 0.0, ..d }, "Ts"),
            (ControllerParams { ts: f64::NAN, ..d }, "Ts"),
            (
                ControllerParams {
                    psi: AxisParams { l1: 0.0, ..d.psi },
                    ..d
                },
                "l1_psi",
            ),
            (
                ControllerParams {
                    phi: AxisParams { l2: -1.0, ..d.phi },
                    ..d
                },
                "l2_phi",
            ),
            (
                ControllerParams {
                    phi: AxisParams { a_n: 0.0, ..d.phi },
                    ..d
                },
                "aN_phi",
            ),
            (
                ControllerParams {
                    psi: AxisParams {
                        k1: f64::INFINITY,
                        ..d.psi
                    },
                    ..d
                },
                "k1_psi",
            ),
            (
                ControllerParams {
                    u1_min: 0.8,
                    u1_max: 0.2,
                    ..d
                },
                "u1_max",
            ),
            (
                ControllerParams {
                    u2_min: 0.0,
                    u2_max: 0.0,
                    ..d
                },
                "u2_max",
            ),
            (
                ControllerParams {
                    a2: 0.0,
                    b2: 0.0,
                    ..d
                },
                "b2",
            ),
            (
                ControllerParams {
                    psi: AxisParams {
                        stop_min: 1.0,
                        ..d.psi
                    },
                    ..d
                },
                "psi_stop_max",
            ),
            (ControllerParams { tp_ff: -0.1, ..d }, "Tp_ff"),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(!e.reason.is_empty());
        }
    }
}
