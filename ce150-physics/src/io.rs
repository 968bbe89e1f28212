//! Plant inputs and outputs.

/// Inputs, held constant over a co-simulation step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Main motor command \[MU\].
    pub u1: f64,
    /// Side motor command \[MU\].
    pub u2: f64,
    /// External disturbance torque on the elevation axis [N·m].
    pub d_psi: f64,
    /// External disturbance torque on the azimuth axis [N·m].
    pub d_phi: f64,
}

/// Measured and internal signals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    /// Elevation from the horizontal \[rad\] (encoder-quantized if enabled).
    pub psi: f64,
    /// Azimuth \[rad\] (encoder-quantized if enabled).
    pub phi: f64,
    /// Elevation rate [rad/s].
    pub psi_dot: f64,
    /// Azimuth rate [rad/s].
    pub phi_dot: f64,
    /// Main motor speed \[MU\].
    pub omega1: f64,
    /// Side motor speed \[MU\].
    pub omega2: f64,
    /// Main propeller torque [N·m].
    pub tau1: f64,
    /// Side propeller torque [N·m].
    pub tau2: f64,
    /// Main-motor reaction torque on the azimuth axis [N·m].
    pub tau_r: f64,
}

/// Rounds `value` to the nearest multiple of `resolution` counted from `zero`, as an incremental
/// encoder reset at `zero` reports it.
pub(crate) fn quantize(value: f64, zero: f64, resolution: f64) -> f64 {
    zero + resolution * ((value - zero) / resolution).round()
}
