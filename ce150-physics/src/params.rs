//! Plant parameters: the paper's Table II plus the stop, initial-state and solver settings.

use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// Encoder resolution of the elevation axis, degrees per count (0.167° = 360°/2160).
pub const K_PSI_DEG: f64 = 0.167;
/// Encoder resolution of the azimuth axis, degrees per count (0.176° ≈ 360°/2048).
pub const K_PHI_DEG: f64 = 0.176;

/// CE 150 parameters. Names follow the paper; angles are in rad, motor speeds in machine units
/// (MU, unit DC gain from the input), torques in N·m.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Elevation moment of inertia a_ψ [kg·m²].
    pub a_psi: f64,
    /// Elevation viscous friction B_ψ [N·m·s/rad].
    pub B_psi: f64,
    /// Elevation Coulomb (and stiction) friction C_ψ [N·m].
    pub C_psi: f64,
    /// Gravity torque amplitude τ_g = m g l [N·m]; the load is τ_g cos ψ.
    pub tau_g: f64,
    /// Main propeller: τ1 = a1 ω1² + b1 ω1 [N·m/MU²].
    pub a1: f64,
    /// Main propeller linear coefficient [N·m/MU].
    pub b1: f64,
    /// Azimuth moment of inertia a_φ [kg·m²] (constant, see `physics`).
    pub a_phi: f64,
    /// Azimuth viscous friction B_φ [N·m·s/rad].
    pub B_phi: f64,
    /// Azimuth Coulomb (and stiction) friction C_φ [N·m].
    pub C_phi: f64,
    /// Side propeller: τ2 = a2 ω2|ω2| + b2 ω2 [N·m/MU²].
    pub a2: f64,
    /// Side propeller linear coefficient [N·m/MU].
    pub b2: f64,
    /// Gyroscopic coefficient K_G [N·m·s/(rad·MU)].
    pub K_G: f64,
    /// Centrifugal coefficient K_c [kg·m²].
    pub K_c: f64,
    /// Main-motor reaction gain K [N·m/MU].
    pub K: f64,
    /// Reaction filter zero time constant T_z \[s\].
    pub T_z: f64,
    /// Reaction filter pole time constant T_p \[s\].
    pub T_p: f64,
    /// Main motor time constant T1 \[s\] (double pole).
    pub T1: f64,
    /// Side motor time constant T2 \[s\] (double pole).
    pub T2: f64,
    /// Lower elevation stop \[rad\].
    pub psi_min: f64,
    /// Upper elevation stop \[rad\].
    pub psi_max: f64,
    /// Lower azimuth stop \[rad\].
    pub phi_min: f64,
    /// Upper azimuth stop \[rad\].
    pub phi_max: f64,
    /// Initial elevation \[rad\].
    pub psi0: f64,
    /// Initial azimuth \[rad\].
    pub phi0: f64,
    /// Elevation encoder resolution [rad per count] (Table II K_ψ = 0.167°).
    pub K_psi: f64,
    /// Azimuth encoder resolution [rad per count] (Table II K_φ = 0.176°).
    pub K_phi: f64,
    /// Internal fixed RK4 step of the co-simulation `step` \[s\].
    pub solver_step: f64,
    /// Quantize the angle outputs to encoder counts.
    pub quantize: bool,
}

impl Default for Params {
    /// Table II values; stops ψ ∈ [−45°, 45°], φ ∈ [−130°, 130°]; at rest on the lower stop.
    fn default() -> Self {
        Self {
            a_psi: 0.005435,
            B_psi: 0.016,
            C_psi: 0.002,
            tau_g: 0.071,
            a1: 0.047,
            b1: 0.089,
            a_phi: 0.002,
            B_phi: 0.006,
            C_phi: 0.001,
            a2: 0.268,
            b2: 0.0408,
            K_G: 0.0368,
            K_c: 0.0032,
            K: 0.0352,
            T_z: 2.7,
            T_p: 0.75,
            T1: 0.1,
            T2: 0.25,
            psi_min: -45.0 * DEG,
            psi_max: 45.0 * DEG,
            phi_min: -130.0 * DEG,
            phi_max: 130.0 * DEG,
            psi0: -45.0 * DEG,
            phi0: 0.0,
            K_psi: K_PSI_DEG * DEG,
            K_phi: K_PHI_DEG * DEG,
            solver_step: DEFAULT_SOLVER_STEP,
            quantize: false,
        }
    }
}

/// Default internal step (1 ms, the controller's default sample period, so a 1 ms communication
/// step is one RK4 step). Measured over the 30 s reference sequence of the accuracy test,
/// halving the step changes ψ and φ by at most 1.6e-10° (2 ms: 2.7e-9°, 10 ms: 1.7e-6°): events
/// are located exactly, so the error is the smooth RK4 error only.
pub const DEFAULT_SOLVER_STEP: f64 = 1e-3;

impl Params {
    /// All (name, value) pairs of the real-valued parameters, for uniform checks.
    fn reals(&self) -> [(&'static str, f64); 27] {
        [
            ("a_psi", self.a_psi),
            ("B_psi", self.B_psi),
            ("C_psi", self.C_psi),
            ("tau_g", self.tau_g),
            ("a1", self.a1),
            ("b1", self.b1),
            ("a_phi", self.a_phi),
            ("B_phi", self.B_phi),
            ("C_phi", self.C_phi),
            ("a2", self.a2),
            ("b2", self.b2),
            ("K_G", self.K_G),
            ("K_c", self.K_c),
            ("K", self.K),
            ("T_z", self.T_z),
            ("T_p", self.T_p),
            ("T1", self.T1),
            ("T2", self.T2),
            ("psi_min", self.psi_min),
            ("psi_max", self.psi_max),
            ("phi_min", self.phi_min),
            ("phi_max", self.phi_max),
            ("psi0", self.psi0),
            ("phi0", self.phi0),
            ("K_psi", self.K_psi),
            ("K_phi", self.K_phi),
            ("solver_step", self.solver_step),
        ]
    }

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
