//! How the CE 150 is wired to the card. No published source gives the wiring, so every
//! mapping is configuration; the defaults are documented guesses (±1 MU ↔ ±10 V, psi on
//! IRC0, phi on IRC1).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::regs::{DAC_CHANNELS, ENCODER_CHANNELS};

/// A helicopter axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// Elevation, from the horizontal.
    Psi,
    /// Azimuth.
    Phi,
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Axis::Psi => "psi",
            Axis::Phi => "phi",
        })
    }
}

/// A motor input of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Motor {
    /// Main (elevation) motor.
    U1,
    /// Side (azimuth) motor.
    U2,
}

/// Wiring and safety limits of one axis. In a configuration file an axis table must give
/// every field (the two axes have different defaults, so partial tables would be ambiguous).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisWiring {
    /// IRC input (0..4).
    pub encoder: u8,
    /// +1 or −1: flips the count direction (IRCCTRL has no direction bit).
    pub sign: i8,
    /// Encoder resolution in degrees per count.
    pub deg_per_count: f64,
    /// Angle at count 0, i.e. at power-up, in degrees.
    pub zero_deg: f64,
    /// Safe envelope in degrees; leaving it stops a hardware run.
    pub min_deg: f64,
    pub max_deg: f64,
}

/// The complete CE 150 ↔ MF624 wiring.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WiringConfig {
    /// DAC channel of the main motor (u1).
    pub dac_u1: u8,
    /// DAC channel of the side motor (u2).
    pub dac_u2: u8,
    /// Volts per machine unit.
    pub volts_per_mu: f64,
    pub psi: AxisWiring,
    pub phi: AxisWiring,
    /// Largest believable encoder change in one sample period, in counts; a larger change is
    /// taken as an encoder fault.
    pub max_jump_counts: u32,
}

impl Default for WiringConfig {
    fn default() -> Self {
        WiringConfig {
            dac_u1: 0,
            dac_u2: 1,
            volts_per_mu: 10.0,
            // The body rests on the lower stop (−45°) at power-up, when the counter is 0.
            psi: AxisWiring {
                encoder: 0,
                sign: 1,
                deg_per_count: 0.167,
                zero_deg: -45.0,
                min_deg: -50.0,
                max_deg: 50.0,
            },
            phi: AxisWiring {
                encoder: 1,
                sign: 1,
                deg_per_count: 0.176,
                zero_deg: 0.0,
                min_deg: -135.0,
                max_deg: 135.0,
            },
            // 50 counts ≈ 8.4° of elevation: at a 1 ms period that is 8400°/s, far beyond
            // what the body can do, yet a stuck-then-released line or a glitch exceeds it.
            max_jump_counts: 50,
        }
    }
}

/// An invalid configuration value; the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("wiring configuration: {0}")]
pub struct ConfigError(pub String);

/// A safety limit the plant crossed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafetyViolation {
    #[error("{axis} = {deg:.2}° left the safe envelope [{min}°, {max}°]")]
    Envelope {
        axis: Axis,
        deg: f64,
        min: f64,
        max: f64,
    },
    #[error("{axis} encoder jumped {counts} counts in one period (limit {limit})")]
    EncoderJump { axis: Axis, counts: i64, limit: u32 },
}

/// Largest DAC voltage magnitude.
const FULL_SCALE_VOLTS: f64 = 10.0;

impl WiringConfig {
    /// Checks ranges and consistency, naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |m: String| Err(ConfigError(m));
        for (name, ch) in [("dac_u1", self.dac_u1), ("dac_u2", self.dac_u2)] {
            if ch >= DAC_CHANNELS {
                return err(format!(
                    "{name} = {ch}: the card has DAC channels 0..{DAC_CHANNELS}"
                ));
            }
        }
        if self.dac_u1 == self.dac_u2 {
            return err(format!(
                "dac_u1 and dac_u2 are both channel {}",
                self.dac_u1
            ));
        }
        if !(self.volts_per_mu.is_finite() && self.volts_per_mu > 0.0) {
            return err(format!(
                "volts_per_mu = {} must be finite and > 0",
                self.volts_per_mu
            ));
        }
        for axis in [Axis::Psi, Axis::Phi] {
            let a = self.axis(axis);
            if a.encoder >= ENCODER_CHANNELS {
                return err(format!(
                    "{axis}.encoder = {}: the card has IRC inputs 0..{ENCODER_CHANNELS}",
                    a.encoder
                ));
            }
            if a.sign != 1 && a.sign != -1 {
                return err(format!("{axis}.sign = {} must be 1 or -1", a.sign));
            }
            if !(a.deg_per_count.is_finite() && a.deg_per_count > 0.0) {
                return err(format!(
                    "{axis}.deg_per_count = {} must be finite and > 0",
                    a.deg_per_count
                ));
            }
            if !a.zero_deg.is_finite() {
                return err(format!("{axis}.zero_deg = {} must be finite", a.zero_deg));
            }
            if !(a.min_deg.is_finite() && a.max_deg.is_finite() && a.min_deg < a.max_deg) {
                return err(format!(
                    "{axis}: envelope [{}, {}] must be finite with min < max",
                    a.min_deg, a.max_deg
                ));
            }
        }
        if self.psi.encoder == self.phi.encoder {
            return err(format!(
                "psi.encoder and phi.encoder are both IRC{}",
                self.psi.encoder
            ));
        }
        if self.max_jump_counts == 0 {
            return err("max_jump_counts must be > 0".into());
        }
        Ok(())
    }

    pub fn axis(&self, axis: Axis) -> &AxisWiring {
        match axis {
            Axis::Psi => &self.psi,
            Axis::Phi => &self.phi,
        }
    }

    pub fn dac_channel(&self, motor: Motor) -> u8 {
        match motor {
            Motor::U1 => self.dac_u1,
            Motor::U2 => self.dac_u2,
        }
    }

    /// Axis angle in radians for an (unwrapped) encoder count.
    pub fn counts_to_rad(&self, axis: Axis, counts: i64) -> f64 {
        let a = self.axis(axis);
        (a.zero_deg + f64::from(a.sign) * counts as f64 * a.deg_per_count).to_radians()
    }

    /// Encoder count nearest to an axis angle in radians (the inverse of
    /// [`WiringConfig::counts_to_rad`]; used by emulated worlds). NaN maps to 0.
    pub fn rad_to_counts(&self, axis: Axis, rad: f64) -> i64 {
        let a = self.axis(axis);
        ((rad.to_degrees() - a.zero_deg) / (f64::from(a.sign) * a.deg_per_count)).round() as i64
    }

    /// DAC voltage for a motor command in MU, clamped to ±10 V. NaN stays NaN so that the
    /// driver rejects it with the channel named.
    pub fn mu_to_volts(&self, mu: f64) -> f64 {
        (mu * self.volts_per_mu).clamp(-FULL_SCALE_VOLTS, FULL_SCALE_VOLTS)
    }

    /// Motor command in MU for a DAC voltage (used by emulated worlds).
    pub fn volts_to_mu(&self, volts: f64) -> f64 {
        volts / self.volts_per_mu
    }

    /// Checks both angles (radians) against the safe envelope.
    pub fn check_envelope(&self, psi_rad: f64, phi_rad: f64) -> Result<(), SafetyViolation> {
        for (axis, rad) in [(Axis::Psi, psi_rad), (Axis::Phi, phi_rad)] {
            let a = self.axis(axis);
            let deg = rad.to_degrees();
            // Written so that NaN counts as outside.
            if !(deg >= a.min_deg && deg <= a.max_deg) {
                return Err(SafetyViolation::Envelope {
                    axis,
                    deg,
                    min: a.min_deg,
                    max: a.max_deg,
                });
            }
        }
        Ok(())
    }

    /// Checks one period's encoder change against `max_jump_counts`.
    pub fn check_jump(&self, axis: Axis, delta_counts: i64) -> Result<(), SafetyViolation> {
        if delta_counts.unsigned_abs() > u64::from(self.max_jump_counts) {
            return Err(SafetyViolation::EncoderJump {
                axis,
                counts: delta_counts,
                limit: self.max_jump_counts,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_design() {
        let c = WiringConfig::default();
        c.validate().unwrap();
        assert_eq!((c.dac_channel(Motor::U1), c.dac_channel(Motor::U2)), (0, 1));
        assert_eq!((c.psi.encoder, c.phi.encoder), (0, 1));
        // Count 0 is the lower stop; 100 counts up is −45 + 16.7 = −28.3°.
        assert!((c.counts_to_rad(Axis::Psi, 0) - (-45f64).to_radians()).abs() < 1e-12);
        assert!((c.counts_to_rad(Axis::Psi, 100) - (-28.3f64).to_radians()).abs() < 1e-12);
        assert!((c.counts_to_rad(Axis::Phi, -500) - (-88f64).to_radians()).abs() < 1e-12);
        assert_eq!(c.rad_to_counts(Axis::Psi, (-28.3f64).to_radians()), 100);
        assert_eq!(c.rad_to_counts(Axis::Phi, (-88f64).to_radians()), -500);
    }

    #[test]
    fn sign_flips_direction() {
        let mut c = WiringConfig::default();
        c.phi.sign = -1;
        assert!((c.counts_to_rad(Axis::Phi, 10) - (-1.76f64).to_radians()).abs() < 1e-12);
        assert_eq!(c.rad_to_counts(Axis::Phi, (-1.76f64).to_radians()), 10);
    }

    #[test]
    fn mu_to_volts_scales_and_clamps() {
        let c = WiringConfig::default();
        assert_eq!(c.mu_to_volts(0.5), 5.0);
        assert_eq!(c.mu_to_volts(-0.25), -2.5);
        assert_eq!(c.mu_to_volts(1.5), 10.0);
        assert_eq!(c.mu_to_volts(-3.0), -10.0);
        assert!(c.mu_to_volts(f64::NAN).is_nan());
        assert_eq!(c.volts_to_mu(6.05), 0.605);
    }

    #[test]
    fn validation_names_the_field() {
        let mut c = WiringConfig {
            dac_u2: 0,
            ..Default::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("dac_u1 and dac_u2")
        );
        c = WiringConfig::default();
        c.phi.sign = 2;
        assert!(c.validate().unwrap_err().to_string().contains("phi.sign"));
        c = WiringConfig::default();
        c.psi.encoder = 4;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("psi.encoder")
        );
        c = WiringConfig::default();
        c.psi.min_deg = 60.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("psi: envelope")
        );
        c = WiringConfig {
            volts_per_mu: f64::INFINITY,
            ..Default::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("volts_per_mu")
        );
    }

    #[test]
    fn envelope_and_jump_checks() {
        let c = WiringConfig::default();
        assert!(c.check_envelope((-45f64).to_radians(), 0.0).is_ok());
        let e = c.check_envelope((51f64).to_radians(), 0.0).unwrap_err();
        assert!(
            matches!(
                e,
                SafetyViolation::Envelope {
                    axis: Axis::Psi,
                    ..
                }
            ),
            "{e}"
        );
        let e = c.check_envelope(0.0, (-136f64).to_radians()).unwrap_err();
        assert!(e.to_string().starts_with("phi"), "{e}");
        assert!(c.check_envelope(f64::NAN, 0.0).is_err());
        assert!(c.check_jump(Axis::Phi, -50).is_ok());
        assert!(matches!(
            c.check_jump(Axis::Phi, 51),
            Err(SafetyViolation::EncoderJump { counts: 51, .. })
        ));
        assert!(c.check_jump(Axis::Psi, i64::MIN).is_err());
    }
}
