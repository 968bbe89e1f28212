//! Register offsets, bit masks and data formats of the MF624 (sources: Humusoft hudaqlib
//! `MF624.c`, Linux comedi `mf6x4.c` and `uio_mf624.c`; see `reference/mf624.md`).
//!
//! Several addresses are two registers: one read, one written (ADDATA/ADCTRL, DIN/DOUT,
//! ADSTART/DA0, IRCSTATUS/IRCCTRL). Both names are given.

/// BAR0: the PLX PCI9030 bridge, 32-bit registers.
pub mod bar0 {
    /// Interrupt control/status.
    pub const INTCSR: u32 = 0x4C;
    /// GPIO control: EOLC, LDAC and DACEN live here.
    pub const GPIOC: u32 = 0x54;
}

/// Bits of GPIOC.
pub mod gpioc {
    /// End of last conversion (read-only input): 1 while a conversion runs, 0 when done.
    pub const EOLC: u32 = 1 << 17;
    /// DAC load control: 1 = hold (outputs keep their value), 0 = transparent.
    pub const LDAC: u32 = 1 << 23;
    /// DAC output enable: 1 = outputs driven, 0 = outputs off (0 V).
    pub const DACEN: u32 = 1 << 26;
    /// hudaqlib's base value: GPIO7/8 as outputs and GPIO2/3 configuration. Every write is
    /// `BASE | flags`, so the configuration bits can never be lost.
    pub const BASE: u32 = 0x0240_06C0;
}

/// Bits of INTCSR (PLX PCI9030, as used by `uio_mf624`).
pub mod intcsr {
    /// A/D interrupt enable (LINTi1).
    pub const ADINT_ENABLE: u32 = 1 << 0;
    /// A/D interrupt status (read-only).
    pub const ADINT_STATUS: u32 = 1 << 2;
    /// Counter-4 interrupt enable (LINTi2).
    pub const CTR4INT_ENABLE: u32 = 1 << 3;
    /// Counter-4 interrupt status (read-only).
    pub const CTR4INT_STATUS: u32 = 1 << 5;
    /// PCI interrupt master enable.
    pub const PCI_INT_ENABLE: u32 = 1 << 6;
    /// Status bits software cannot write.
    pub const READ_ONLY: u32 = ADINT_STATUS | CTR4INT_STATUS;
}

/// BAR2: ADC, DAC and digital I/O, 16-bit registers.
pub mod bar2 {
    /// Read: ADC result FIFO (a 32-bit read pops two results).
    pub const ADDATA: u32 = 0x00;
    /// Write: ADC channel mask (bit n selects channel n).
    pub const ADCTRL: u32 = 0x00;
    /// Read: 8 digital inputs in bits 7:0.
    pub const DIN: u32 = 0x10;
    /// Write: 8 digital outputs in bits 7:0 (write-only; keep a shadow).
    pub const DOUT: u32 = 0x10;
    /// Read: starts a conversion of the selected channels; the value is meaningless.
    pub const ADSTART: u32 = 0x20;
    /// Write: DAC channel 0 data.
    pub const DA0: u32 = 0x20;

    /// Offset of DAC channel `n` (0..8): `0x20 + 2n`. A 32-bit write at `0x20 + 4k` loads
    /// DA(2k) from the low half and DA(2k+1) from the high half.
    pub const fn da(n: u8) -> u32 {
        DA0 + 2 * n as u32
    }
}

/// BAR4: counter/timers and IRC encoder counters, 32-bit registers.
pub mod bar4 {
    /// Read: index-input status, one byte per encoder.
    pub const IRCSTATUS: u32 = 0x6C;
    /// Write: encoder configuration, one byte per encoder (write-only; keep a shadow).
    pub const IRCCTRL: u32 = 0x6C;
    /// Read: encoder 0 position as signed 32-bit.
    pub const IRC0: u32 = 0x70;
    /// Write: global counter commands (START/STOP/LOAD/RESET per counter).
    pub const CTRXCTRL: u32 = 0x60;

    /// Offset of encoder counter `n` (0..4): `0x70 + 4n`.
    pub const fn irc(n: u8) -> u32 {
        IRC0 + 4 * n as u32
    }
    /// CTRnSTATUS (read) / CTRnMODE (write) of counter `n` (0..5).
    pub const fn ctr_mode(n: u8) -> u32 {
        0x10 * n as u32
    }
    /// Current count (read) / reload value A (write) of counter `n`.
    pub const fn ctr_a(n: u8) -> u32 {
        0x10 * n as u32 + 4
    }
    /// Reload value B (write) of counter `n`.
    pub const fn ctr_b(n: u8) -> u32 {
        0x10 * n as u32 + 8
    }
}

/// Fields of one encoder's byte in IRCCTRL (channel n occupies bits `8n+7..8n`).
pub mod ircctrl {
    /// MODE bits 1:0: 00 quadrature, 01 rising edges, 10 falling edges, 11 both edges.
    pub const MODE_MASK: u8 = 0b0000_0011;
    /// BLOCK bits 3:2: 00 enabled, 01 disabled, 10 count while I = 0, 11 count while I = 1.
    pub const BLOCK_SHIFT: u32 = 2;
    pub const BLOCK_MASK: u8 = 0b0000_1100;
    /// RESET bits 6:4: 000 none, 001 held in reset, 010 while I = 0, 011 while I = 1,
    /// 100 on rising I, 101 on falling I, 110 on either edge, 111 reserved.
    pub const RESET_SHIFT: u32 = 4;
    pub const RESET_MASK: u8 = 0b0111_0000;
    /// RESET value "held in reset" (count forced to 0).
    pub const RESET_HOLD: u8 = 0b001;
    /// FILTER bit 7: digital input filter.
    pub const FILTER: u8 = 0b1000_0000;
    /// All four encoders held in reset: the first write of the init sequence.
    pub const ALL_HELD_IN_RESET: u32 = 0x1010_1010;

    /// The byte of channel `ch` (0..4) in an IRCCTRL word.
    pub const fn channel_byte(word: u32, ch: u8) -> u8 {
        (word >> (8 * ch as u32)) as u8
    }
    /// `word` with the byte of channel `ch` replaced by `byte`.
    pub const fn with_channel_byte(word: u32, ch: u8, byte: u8) -> u32 {
        let shift = 8 * ch as u32;
        (word & !(0xFF << shift)) | ((byte as u32) << shift)
    }
}

/// Number of DAC channels.
pub const DAC_CHANNELS: u8 = 8;
/// Number of ADC channels.
pub const ADC_CHANNELS: u8 = 8;
/// Number of IRC encoder inputs.
pub const ENCODER_CHANNELS: u8 = 4;

/// DAC code of 0 V (offset binary mid-scale).
pub const DAC_ZERO: u16 = 0x2000;
/// Largest DAC code (+9.9988 V).
pub const DAC_MAX: u16 = 0x3FFF;
/// Volts per DAC/ADC LSB: 20 V span over 2^14 codes.
pub const VOLTS_PER_LSB: f64 = 20.0 / 16384.0;

/// DAC code for `volts`: offset binary, `code = 16384 (V + 10) / 20` rounded, clamped to
/// 0..=0x3FFF. A NaN yields the 0 V code, because an undefined command must not move a motor.
pub fn volts_to_dac_code(volts: f64) -> u16 {
    if volts.is_nan() {
        return DAC_ZERO;
    }
    let code = ((volts + 10.0) / VOLTS_PER_LSB).round();
    code.clamp(0.0, f64::from(DAC_MAX)) as u16
}

/// Output voltage of DAC `code` (only bits 13:0 are significant): 0x0000 = −10 V,
/// 0x2000 = 0 V, 0x3FFF = +9.9988 V.
pub fn dac_code_to_volts(code: u16) -> f64 {
    f64::from(code & DAC_MAX) * VOLTS_PER_LSB - 10.0
}

/// Volts of an ADC result: 14-bit two's complement in bits 13:0 (bits 15:14 ignored, their
/// state on hardware is undocumented), −8192 → −10 V, +8191 → +9.9988 V.
pub fn adc_raw_to_volts(raw: u16) -> f64 {
    // Shift the 14-bit field to the top of an i16 and back to sign-extend it.
    let value = ((raw << 2) as i16) >> 2;
    f64::from(value) * VOLTS_PER_LSB
}

/// ADC result the card returns for an input of `volts`: rounded to the nearest LSB, clamped to
/// −8192..=8191, sign-extended to 16 bits (as the QEMU model of the card does). NaN reads 0.
pub fn volts_to_adc_raw(volts: f64) -> u16 {
    if volts.is_nan() {
        return 0;
    }
    let value = (volts / VOLTS_PER_LSB).round().clamp(-8192.0, 8191.0) as i16;
    value as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dac_format_matches_offset_binary() {
        assert_eq!(dac_code_to_volts(0x2000), 0.0);
        assert_eq!(dac_code_to_volts(0x0000), -10.0);
        // 0x3FFF = 10 − 20/16384 = 9.998779296875 V.
        assert!((dac_code_to_volts(0x3FFF) - 9.998_779_296_875).abs() < 1e-12);
        assert!((dac_code_to_volts(0x3FFF) - 9.9988).abs() < 1e-4);
        assert_eq!(volts_to_dac_code(0.0), 0x2000);
        assert_eq!(volts_to_dac_code(-10.0), 0x0000);
        assert_eq!(volts_to_dac_code(10.0), 0x3FFF); // clamped
        assert_eq!(volts_to_dac_code(-25.0), 0x0000);
        assert_eq!(volts_to_dac_code(1e9), 0x3FFF);
        assert_eq!(volts_to_dac_code(f64::NAN), 0x2000);
        // +5 V = 0x2000 + 5/20*16384 = 0x3000.
        assert_eq!(volts_to_dac_code(5.0), 0x3000);
        // Half an LSB above 0 V rounds up, a third rounds down.
        assert_eq!(volts_to_dac_code(0.6 * VOLTS_PER_LSB), 0x2001);
        assert_eq!(volts_to_dac_code(0.3 * VOLTS_PER_LSB), 0x2000);
        // Bits above 13 are ignored.
        assert_eq!(dac_code_to_volts(0xE000), 0.0);
    }

    #[test]
    fn adc_format_is_14_bit_twos_complement() {
        // -8192 is 0x2000 in 14 bits; sign-extended 0xE000.
        assert_eq!(adc_raw_to_volts(0x2000), -10.0);
        assert_eq!(adc_raw_to_volts(0xE000), -10.0);
        assert!((adc_raw_to_volts(0x1FFF) - 9.998_779_296_875).abs() < 1e-12);
        assert_eq!(adc_raw_to_volts(0x0000), 0.0);
        assert_eq!(adc_raw_to_volts(0x3FFF), -VOLTS_PER_LSB); // -1
        assert_eq!(adc_raw_to_volts(0x1000), 5.0); // 4096 LSB
        assert_eq!(volts_to_adc_raw(-10.0), 0xE000);
        assert_eq!(volts_to_adc_raw(9.9988), 0x1FFF);
        assert_eq!(volts_to_adc_raw(12.0), 0x1FFF);
        assert_eq!(volts_to_adc_raw(-5.0), 0xF000);
        assert_eq!(volts_to_adc_raw(f64::NAN), 0);
    }

    #[test]
    fn offsets_follow_the_register_map() {
        assert_eq!(bar2::da(0), 0x20);
        assert_eq!(bar2::da(7), 0x2E);
        assert_eq!(bar4::irc(0), 0x70);
        assert_eq!(bar4::irc(3), 0x7C);
        assert_eq!(bar4::ctr_mode(4), 0x40);
        assert_eq!(gpioc::BASE & (gpioc::LDAC | gpioc::DACEN | gpioc::EOLC), 0);
        assert_eq!(ircctrl::channel_byte(0x1122_3344, 2), 0x22);
        assert_eq!(
            ircctrl::with_channel_byte(0x1122_3344, 1, 0x10),
            0x1122_1044
        );
    }
}
