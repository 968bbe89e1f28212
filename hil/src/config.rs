//! The HIL configuration file (TOML): the CE 150 ↔ MF624 wiring (`[wiring]`, the fields of
//! [`mf624::WiringConfig`]), the run-time safety checks (`[safety]`) and driver settings
//! (`[card]`). Every table and field is optional; defaults are documented on the fields.
//!
//! ```toml
//! [wiring]
//! volts_per_mu = 10.0
//! max_jump_counts = 50
//! [wiring.psi]            # an axis table must give every field
//! encoder = 0
//! sign = 1
//! deg_per_count = 0.167
//! zero_deg = -45.0
//! min_deg = -50.0
//! max_deg = 50.0
//! [safety]
//! stall_time_s = 1.0
//! loopback_adc = [0, 1]   # ADC inputs wired to the u1 and u2 DAC outputs
//! [card]
//! adc_timeout_us = 200   # longest wait for an ADC conversion
//! ```

use mf624::WiringConfig;
use serde::Deserialize;
use std::path::Path;

/// Run-time plausibility checks beyond the wiring's envelope and jump limits.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyConfig {
    /// A motor held at ≥ `stall_fraction` of the DAC full scale for this long while its
    /// axis's encoder moves by at most one count is taken as a stuck encoder (or a blocked
    /// axis): full thrust always moves the CE 150 within a fraction of a second.
    pub stall_time_s: f64,
    /// The share of the DAC full scale from which a motor command counts as full thrust for
    /// the stall check, in (0, 1].
    pub stall_fraction: f64,
    /// ADC inputs that read back the u1 and u2 DAC outputs. When given, every period checks
    /// the read-back voltage against the one written, which catches a dead DAC or amplifier
    /// input. Default: none on a real card (the wiring is site-specific); the emulated card
    /// wires ADC n to DAC n, so there the check uses the motors' DAC channels.
    pub loopback_adc: Option<[u8; 2]>,
    /// Largest accepted |read-back − written| \[V\].
    pub loopback_tolerance_v: f64,
    /// Main-motor commands \[MU\] between which the body can hold still at some elevation
    /// (outside them it must move: a still encoder for `hold_time_s` is a stuck encoder). From
    /// Table II, a1 u² + b1 u within τ_g cos ψ ± C_ψ over ψ ∈ [−45°, 45°] gives 0.44..0.62 MU;
    /// the default is widened to what a plant 30 % lighter or heavier needs (0.33..0.73),
    /// with the paper's disturbance torque (d_ψ = 0.01 N·m: down to 0.24) and the gyroscopic
    /// torque of a turning azimuth.
    pub hold_u1: [f64; 2],
    /// How long a main-motor command outside `hold_u1` may leave the elevation encoder
    /// still before it is taken as stuck \[s\].
    pub hold_time_s: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            stall_time_s: 1.0,
            stall_fraction: 0.95,
            loopback_adc: None,
            loopback_tolerance_v: 0.2,
            hold_u1: [0.2, 0.9],
            hold_time_s: 1.0,
        }
    }
}

/// Driver settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CardConfig {
    /// How long an ADC conversion may take before it counts as timed out \[µs\] (the card's
    /// conversion time is not published; 200 µs is a fifth of a 1 ms period). Bounded in time,
    /// not in polls, so a control loop knows how long it can stall (at most
    /// [`MAX_ADC_TIMEOUT_US`]).
    pub adc_timeout_us: u64,
}

/// The longest ADC wait accepted \[µs\]: a tenth of a second is already many missed periods.
pub const MAX_ADC_TIMEOUT_US: u64 = 100_000;

impl Default for CardConfig {
    fn default() -> Self {
        CardConfig {
            adc_timeout_us: 200,
        }
    }
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HilConfig {
    /// `[wiring]`: channels, signs, scales, zero offsets and the envelope of each axis.
    pub wiring: WiringConfig,
    /// `[safety]`: the run-time plausibility checks.
    pub safety: SafetyConfig,
    /// `[card]`: driver settings.
    pub card: CardConfig,
}

impl HilConfig {
    /// Parses and validates a TOML text; `origin` names it in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<HilConfig, String> {
        let cfg: HilConfig = toml::from_str(text).map_err(|e| format!("{origin}: {e}"))?;
        cfg.validate().map_err(|e| format!("{origin}: {e}"))?;
        Ok(cfg)
    }

    /// Reads a file.
    pub fn load(path: &Path) -> Result<HilConfig, String> {
        let text = cosim::file::read_text(path, cosim::file::SETTINGS_LIMIT)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        self.wiring.validate().map_err(|e| e.to_string())?;
        let s = &self.safety;
        if !(s.stall_time_s.is_finite() && s.stall_time_s > 0.0) {
            return Err(format!(
                "safety.stall_time_s = {} must be finite and > 0",
                s.stall_time_s
            ));
        }
        if !(s.stall_fraction > 0.0 && s.stall_fraction <= 1.0) {
            return Err(format!(
                "safety.stall_fraction = {} must be in (0, 1]",
                s.stall_fraction
            ));
        }
        let [lo, hi] = s.hold_u1;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "safety.hold_u1 = [{lo}, {hi}] must be finite and increasing"
            ));
        }
        if !(s.hold_time_s.is_finite() && s.hold_time_s > 0.0) {
            return Err(format!(
                "safety.hold_time_s = {} must be finite and > 0",
                s.hold_time_s
            ));
        }
        if !(s.loopback_tolerance_v.is_finite() && s.loopback_tolerance_v > 0.0) {
            return Err(format!(
                "safety.loopback_tolerance_v = {} must be finite and > 0",
                s.loopback_tolerance_v
            ));
        }
        if let Some([a, b]) = s.loopback_adc {
            if a >= 8 || b >= 8 {
                return Err(format!(
                    "safety.loopback_adc = [{a}, {b}]: the card has ADC inputs 0..8"
                ));
            }
            if a == b {
                return Err(format!(
                    "safety.loopback_adc = [{a}, {b}]: the two motors need two inputs"
                ));
            }
        }
        let us = self.card.adc_timeout_us;
        if us == 0 || us > MAX_ADC_TIMEOUT_US {
            return Err(format!(
                "card.adc_timeout_us = {us}: must be between 1 and {MAX_ADC_TIMEOUT_US} µs"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_gives_the_documented_defaults() {
        let c = HilConfig::from_toml("", "x.toml").unwrap();
        assert_eq!(c.wiring, WiringConfig::default());
        assert_eq!(
            (c.wiring.dac_u1, c.wiring.dac_u2, c.wiring.volts_per_mu),
            (0, 1, 10.0)
        );
        assert_eq!(c.wiring.psi.deg_per_count, 0.167);
        assert_eq!(c.wiring.phi.deg_per_count, 0.176);
        assert_eq!(c.wiring.psi.zero_deg, -45.0);
        assert_eq!(c.safety.loopback_adc, None);
        assert_eq!(c.card.adc_timeout_us, 200);
    }

    #[test]
    fn fields_override_and_errors_name_the_field() {
        let c = HilConfig::from_toml(
            "[wiring]\ndac_u1 = 3\n[safety]\nloopback_adc = [4, 5]\n",
            "x",
        )
        .unwrap();
        assert_eq!(c.wiring.dac_u1, 3);
        assert_eq!(c.safety.loopback_adc, Some([4, 5]));
        let e = HilConfig::from_toml("[safety]\nstall_time_s = -1.0\n", "h.toml").unwrap_err();
        assert!(
            e.contains("h.toml") && e.contains("safety.stall_time_s"),
            "{e}"
        );
        let e = HilConfig::from_toml("[safety]\nloopback_adc = [2, 9]\n", "h").unwrap_err();
        assert!(e.contains("loopback_adc"), "{e}");
        for us in ["0", "4294967295"] {
            let e =
                HilConfig::from_toml(&format!("[card]\nadc_timeout_us = {us}\n"), "h").unwrap_err();
            assert!(
                e.contains("card.adc_timeout_us") && e.contains("between 1 and"),
                "{e}"
            );
        }
        // The bound in polls is gone: a configuration that still gives one is told so.
        let e = HilConfig::from_toml("[card]\nadc_poll_limit = 2000\n", "h").unwrap_err();
        assert!(e.contains("adc_poll_limit"), "{e}");
        let e = HilConfig::from_toml("[wiring]\ndac_u1 = 1\n", "h").unwrap_err();
        assert!(e.contains("dac_u1 and dac_u2"), "{e}");
        let e = HilConfig::from_toml("[card]\nspeed = 1\n", "h").unwrap_err();
        assert!(e.contains("speed"), "{e}");
    }
}
