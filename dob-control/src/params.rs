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

/// The parameters' start values, generated from `modelDescription/DOBController.xml`.
// Generated literals: angles are written out in radians as the XML gives them.
#[allow(dead_code, clippy::approx_constant)]
mod xml {
    include!(concat!(env!("OUT_DIR"), "/starts.rs"));
}

/// The one table of the per-axis parameters: each field once, with its FMI name as the text
/// around the axis name (`k` is `k_psi` and `k_phi`, `stop_min` is `psi_stop_min`). It makes
/// the struct, the names of both axes, the by-name access and the defaults (from the XML).
macro_rules! axis_params {
    ($($(#[doc = $doc:literal])* $f:ident: $pre:literal $post:literal,)*) => {
        /// Parameters of one axis (elevation ψ or azimuth φ).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct AxisParams {
            $($(#[doc = $doc])* pub $f: f64,)*
        }

        /// The FMI names of one axis' fields.
        pub(crate) struct AxisNames {
            $(pub $f: &'static str,)*
        }

        pub(crate) const PSI_NAMES: AxisNames = AxisNames { $($f: concat!($pre, "psi", $post),)* };
        pub(crate) const PHI_NAMES: AxisNames = AxisNames { $($f: concat!($pre, "phi", $post),)* };

        impl AxisParams {
            fn named(&self, n: &AxisNames, out: &mut Vec<(&'static str, f64)>) {
                $(out.push((n.$f, self.$f));)*
            }

            fn field_mut(&mut self, n: &AxisNames, name: &str) -> Option<&mut f64> {
                $(if name == n.$f {
                    return Some(&mut self.$f);
                })*
                None
            }

            /// The model description's start values of the axis named by `n`.
            fn from_xml(n: &AxisNames) -> AxisParams {
                AxisParams { $($f: xml::real_start(n.$f),)* }
            }
        }
    };
}

axis_params! {
    /// Lyapunov convergence rate k of eq. 24 [1/s].
    k: "k_" "",
    /// Sliding-surface slope k1 of eq. 15 [1/s].
    k1: "k1_" "",
    /// Observer coefficient l1 = product of the observer pole magnitudes [1/s²].
    l1: "l1_" "",
    /// Observer coefficient l2 = sum of the observer pole magnitudes [1/s].
    l2: "l2_" "",
    /// Nominal inertia a_N [kg·m²].
    a_n: "aN_" "",
    /// Prefilter bandwidth ω of ω³/(s + ω)³ [rad/s]; 0 = raw steps.
    w_ref: "wref_" "",
    /// Velocity filter time constant T_f \[s\]; 0 = plain difference.
    t_vel: "Tv_" "",
    /// Motor time constant of the observer's motor model \[s\]; 0 = observer fed prop(u_sat).
    t_motor: "Tm_" "",
    /// PID proportional gain [N·m/rad].
    kp: "Kp_" "",
    /// PID integral gain [N·m/(rad·s)].
    ki: "Ki_" "",
    /// PID derivative gain [N·m·s/rad].
    kd: "Kd_" "",
    /// Lower end stop \[rad\].
    stop_min: "" "_stop_min",
    /// Upper end stop \[rad\].
    stop_max: "" "_stop_max",
    /// Observer hold band at the stops \[rad\]; 0 = never hold.
    stop_band: "stop_band_" "",
    /// Coulomb friction compensation [N·m]; 0 = off.
    c_ff: "Cff_" "",
    /// Error band over which the friction compensation fades in \[rad\].
    fc_band: "fc_band_" "",
    /// Rest time after which an unchanged measurement holds the observer \[s\]; 0 = never.
    t_rest: "Trest_" "",
    /// Slew-rate limit of the motor command [MU/s]; 0 = none.
    du_max: "dumax_" "",
    /// Share of the observer's model-based velocity ẑ2 + l2 q in ė (the rest from the
    /// filtered difference) \[1\]; 0 = filtered difference only.
    v_obs: "vobs_" "",
    /// Time constant of the first-order low-pass on the motor command \[s\]; 0 = none.
    t_u: "Tu_" "",
    /// Settle band around a settled reference \[rad\]; 0 = none.
    db: "db_" "",
    /// Target lag T_c of the motor-lag compensator on the command (dob and pd modes): the
    /// motor model's lag T_m is led to T_c \[s\]; 0 = none.
    tc: "Tc_" "",
}

/// The one table of the whole-controller parameters: field and FMI name, once.
macro_rules! controller_params {
    ($($(#[doc = $doc:literal])* $f:ident: $n:literal,)*) => {
        /// Parameters of the whole controller. Defaults: the model description's start values
        /// (the documented tuning: gains with ≥ 45° phase margin on the loop with motor lag and
        /// one-sample delay, an observer fed by a motor model, gravity and reaction
        /// feed-forward, observer hold on the end stops).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct ControllerParams {
            /// Elevation axis.
            pub psi: AxisParams,
            /// Azimuth axis.
            pub phi: AxisParams,
            /// Control law.
            pub mode: Mode,
            $($(#[doc = $doc])* pub $f: f64,)*
        }

        impl ControllerParams {
            /// Every real parameter under its FMI variable name (`mode` is the one integer
            /// parameter): lets a master set a whole parameter set on the FMU by name.
            pub fn named_values(&self) -> Vec<(&'static str, f64)> {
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

        impl Default for ControllerParams {
            fn default() -> Self {
                let mode = Mode::from_code(xml::integer_start("mode"))
                    .expect("DOBController.xml gives mode a known start");
                Self {
                    psi: AxisParams::from_xml(&PSI_NAMES),
                    phi: AxisParams::from_xml(&PHI_NAMES),
                    mode,
                    $($f: xml::real_start($n),)*
                }
            }
        }
    };
}

controller_params! {
    /// Sample period \[s\].
    ts: "Ts",
    /// Main motor command range \[MU\].
    u1_min: "u1_min",
    u1_max: "u1_max",
    /// Side motor command range \[MU\].
    u2_min: "u2_min",
    u2_max: "u2_max",
    /// Main propeller τ1 = a1 ω² + b1 ω [N·m/MU², N·m/MU].
    a1: "a1",
    b1: "b1",
    /// Side propeller τ2 = a2 ω|ω| + b2 ω [N·m/MU², N·m/MU].
    a2: "a2",
    b2: "b2",
    /// Gravity feed-forward τ_g cos ψ on the elevation [N·m]; 0 = off.
    tau_g_ff: "tau_g_ff",
    /// Reaction feed-forward gain K on the azimuth [N·m/MU]; 0 = off.
    k_r_ff: "K_r_ff",
    /// Reaction model zero T_z \[s\].
    tz_ff: "Tz_ff",
    /// Reaction model pole T_p \[s\].
    tp_ff: "Tp_ff",
    /// Target lag T_c of the reaction feed-forward's motor-lag compensator \[s\]; 0 = none.
    tc_ff: "Tc_ff",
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

    /// Check every value; the first offending parameter is reported by its FMI name. Each
    /// value must be finite and within the range the model description declares for it (the
    /// ranges and why they are what they are: the FMU's documentation); what a range cannot
    /// say is checked here: strictly positive periods and inertias, ordered limits and stops.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, v) in self.named_values() {
            finite(name, v)?;
            if let Some(reason) = xml::outside_range(name, v) {
                return Err(err(name, reason));
            }
        }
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
    positive(n.a_n, a.a_n)?;
    range(n.stop_min, n.stop_max, a.stop_min, a.stop_max)?;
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
mod ranges;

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
            // Finite but outside the declared ranges: a gain that destabilises the error
            // dynamics, an observer coefficient that overflows the discretisation.
            (
                ControllerParams {
                    psi: AxisParams { k: -5.0, ..d.psi },
                    ..d
                },
                "k_psi",
            ),
            (
                ControllerParams {
                    psi: AxisParams { l1: 1e308, ..d.psi },
                    ..d
                },
                "l1_psi",
            ),
            (ControllerParams { ts: 0.01, ..d }, "Ts"),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(!e.reason.is_empty());
        }
    }
}
