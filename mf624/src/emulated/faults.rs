//! Faults the emulated card can inject, switchable at run time through
//! [`super::EmulatedCard::faults_mut`].

/// Active faults. `Default` is a healthy card.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faults {
    /// Encoder n stops counting: axis moves are lost while set.
    pub encoder_stuck: [bool; 4],
    /// Spurious counts added once to encoder n at its next position update, then cleared.
    pub encoder_jump: [i64; 4],
    /// DAC channel n outputs 0 V whatever is written.
    pub dac_dead: [bool; 8],
    /// EOLC never clears: every conversion times out.
    pub adc_timeout: bool,
    /// EOLC stays set for this many GPIOC reads after ADSTART (0 = done at once).
    pub eolc_delay_polls: u32,
}
