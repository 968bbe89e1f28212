//! Plant parameters: the paper's Table II plus the stop, initial-state and solver settings.

/// Encoder resolution of the elevation axis, degrees per count (0.167° = 360°/2160).
pub const K_PSI_DEG: f64 = 0.167;
/// Encoder resolution of the azimuth axis, degrees per count (0.176° ≈ 360°/2048).
pub const K_PHI_DEG: f64 = 0.176;

/// The parameters' start values, generated from `modelDescription/CE150Plant.xml` (the plant
/// has no Integer parameter).
// Generated literals: angles are written out in radians as the XML gives them.
#[allow(dead_code, clippy::approx_constant)]
mod xml {
    include!(concat!(env!("OUT_DIR"), "/starts.rs"));
}

/// The one table of the real parameters: each field is the FMI variable of its name, and its
/// default is that variable's start in the model description.
macro_rules! params {
    ($($(#[doc = $doc:literal])* $f:ident,)*) => {
        /// CE 150 parameters. Names follow the paper and are the FMI variables' names; angles
        /// are in rad, motor speeds in machine units (MU, unit DC gain from the input), torques
        /// in N·m. Defaults: the model description's start values (Table II; stops
        /// ψ ∈ [−45°, 45°], φ ∈ [−130°, 130°]; at rest on the lower stop).
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, PartialEq)]
        pub struct Params {
            $($(#[doc = $doc])* pub $f: f64,)*
            /// Quantize the angle outputs to encoder counts.
            pub quantize: bool,
        }

        impl Default for Params {
            fn default() -> Self {
                Self {
                    $($f: xml::real_start(stringify!($f)),)*
                    quantize: xml::boolean_start("quantize"),
                }
            }
        }

        impl Params {
            /// The FMI names of the real parameters, in table order.
            pub const REAL_NAMES: [&'static str; N_REALS] = [$(stringify!($f)),*];

            /// All (name, value) pairs of the real-valued parameters, for uniform checks.
            fn reals(&self) -> [(&'static str, f64); N_REALS] {
                [$((stringify!($f), self.$f)),*]
            }

            /// The real parameter called `name` (its FMI variable's name).
            pub fn real(&self, name: &str) -> Option<f64> {
                match name {
                    $(stringify!($f) => Some(self.$f),)*
                    _ => None,
                }
            }

            /// The real parameter called `name`, to change it.
            pub fn real_mut(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $(stringify!($f) => Some(&mut self.$f),)*
                    _ => None,
                }
            }
        }

        const N_REALS: usize = [$(stringify!($f)),*].len();
    };
}

params! {
    /// Elevation moment of inertia a_ψ [kg·m²].
    a_psi,
    /// Elevation viscous friction B_ψ [N·m·s/rad].
    B_psi,
    /// Elevation Coulomb (and stiction) friction C_ψ [N·m].
    C_psi,
    /// Gravity torque amplitude τ_g = m g l [N·m]; the load is τ_g cos ψ.
    tau_g,
    /// Main propeller: τ1 = a1 ω1² + b1 ω1 [N·m/MU²].
    a1,
    /// Main propeller linear coefficient [N·m/MU].
    b1,
    /// Azimuth moment of inertia a_φ [kg·m²] (constant, see `physics`).
    a_phi,
    /// Azimuth viscous friction B_φ [N·m·s/rad].
    B_phi,
    /// Azimuth Coulomb (and stiction) friction C_φ [N·m].
    C_phi,
    /// Side propeller: τ2 = a2 ω2|ω2| + b2 ω2 [N·m/MU²].
    a2,
    /// Side propeller linear coefficient [N·m/MU].
    b2,
    /// Gyroscopic coefficient K_G [N·m·s/(rad·MU)].
    K_G,
    /// Centrifugal coefficient K_c [kg·m²].
    K_c,
    /// Main-motor reaction gain K [N·m/MU].
    K,
    /// Reaction filter zero time constant T_z \[s\].
    T_z,
    /// Reaction filter pole time constant T_p \[s\].
    T_p,
    /// Main motor time constant T1 \[s\] (double pole).
    T1,
    /// Side motor time constant T2 \[s\] (double pole).
    T2,
    /// Lower elevation stop \[rad\].
    psi_min,
    /// Upper elevation stop \[rad\].
    psi_max,
    /// Lower azimuth stop \[rad\].
    phi_min,
    /// Upper azimuth stop \[rad\].
    phi_max,
    /// Initial elevation \[rad\].
    psi0,
    /// Initial azimuth \[rad\].
    phi0,
    /// Elevation encoder resolution [rad per count] (Table II K_ψ = 0.167°).
    K_psi,
    /// Azimuth encoder resolution [rad per count] (Table II K_φ = 0.176°).
    K_phi,
    /// Internal fixed RK4 step of the co-simulation `step` \[s\].
    solver_step,
}

/// Default internal step (1 ms, the controller's default sample period, so a 1 ms communication
/// step is one RK4 step). Measured over the 30 s reference sequence of the accuracy test,
/// halving the step changes ψ and φ by at most 1.6e-10° (2 ms: 2.7e-9°, 10 ms: 1.7e-6°): events
/// are located exactly, so the error is the smooth RK4 error only.
pub const DEFAULT_SOLVER_STEP: f64 = 1e-3;

impl Params {
    /// Checks that the parameters describe a well-posed model; the message names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in self.reals() {
            if !v.is_finite() {
                return Err(format!("parameter {name} = {v} is not finite"));
            }
        }
        for (name, v) in [
            ("a_psi", self.a_psi),
            ("a_phi", self.a_phi),
            ("T1", self.T1),
            ("T2", self.T2),
            ("T_p", self.T_p),
            ("K_psi", self.K_psi),
            ("K_phi", self.K_phi),
            ("solver_step", self.solver_step),
        ] {
            if v <= 0.0 {
                return Err(format!("parameter {name} = {v} must be > 0"));
            }
        }
        for (name, v) in [
            ("B_psi", self.B_psi),
            ("C_psi", self.C_psi),
            ("B_phi", self.B_phi),
            ("C_phi", self.C_phi),
        ] {
            if v < 0.0 {
                return Err(format!("parameter {name} = {v} must be >= 0"));
            }
        }
        if self.psi_min >= self.psi_max {
            return Err(format!(
                "parameter psi_min = {} must be below psi_max = {}",
                self.psi_min, self.psi_max
            ));
        }
        if self.phi_min >= self.phi_max {
            return Err(format!(
                "parameter phi_min = {} must be below phi_max = {}",
                self.phi_min, self.phi_max
            ));
        }
        if !(self.psi_min..=self.psi_max).contains(&self.psi0) {
            return Err(format!(
                "parameter psi0 = {} must lie within [psi_min, psi_max] = [{}, {}]",
                self.psi0, self.psi_min, self.psi_max
            ));
        }
        if !(self.phi_min..=self.phi_max).contains(&self.phi0) {
            return Err(format!(
                "parameter phi0 = {} must lie within [phi_min, phi_max] = [{}, {}]",
                self.phi0, self.phi_min, self.phi_max
            ));
        }
        if self.solver_step > 0.1 {
            return Err(format!(
                "parameter solver_step = {} s is too coarse for the motor dynamics (max 0.1 s)",
                self.solver_step
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_model_descriptions_and_agrees_with_the_constants() {
        let names: Vec<&str> = xml::REAL_STARTS.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, Params::REAL_NAMES);
        let p = Params::default();
        assert_eq!(p.K_psi, K_PSI_DEG.to_radians());
        assert_eq!(p.K_phi, K_PHI_DEG.to_radians());
        assert_eq!(p.solver_step, DEFAULT_SOLVER_STEP);
        assert!(!p.quantize);
        let mut q = p.clone();
        *q.real_mut("C_phi").unwrap() = 0.5;
        assert_eq!(
            (q.real("C_phi"), q.C_phi, q.real("nope")),
            (Some(0.5), 0.5, None)
        );
    }

    #[test]
    fn defaults_are_valid_and_match_table_ii() {
        let p = Params::default();
        p.validate().unwrap();
        assert_eq!(
            (p.a_psi, p.tau_g, p.K_c, p.T_z, p.T_p),
            (0.005435, 0.071, 0.0032, 2.7, 0.75)
        );
        assert!((p.psi0.to_degrees() + 45.0).abs() < 1e-12);
        assert!((p.phi_max.to_degrees() - 130.0).abs() < 1e-12);
    }

    #[test]
    fn validate_names_the_offending_parameter() {
        let mut p = Params {
            a_phi: 0.0,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().contains("a_phi"));
        p = Params {
            C_psi: -1.0,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().contains("C_psi"));
        p = Params {
            T_z: f64::NAN,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().contains("T_z"));
        p = Params {
            psi0: 1.0,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().contains("psi0"));
        p = Params {
            phi_min: 3.0,
            ..Params::default()
        };
        assert!(p.validate().unwrap_err().contains("phi_min"));
    }
}
