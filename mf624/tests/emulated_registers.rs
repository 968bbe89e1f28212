//! Register-level behaviour of the emulated card, checked against the documented formats
//! and semantics (`reference/mf624.md` §2), without the driver.

use mf624::bus::{AccessKind, Bar, BusError, RegisterBus};
use mf624::emulated::EmulatedCard;
use mf624::regs::{bar0, bar2, bar4, gpioc};

const ENABLED: u32 = gpioc::BASE | gpioc::DACEN;
const HELD: u32 = gpioc::BASE | gpioc::DACEN | gpioc::LDAC;

fn enabled_card() -> EmulatedCard {
    let mut c = EmulatedCard::new();
    c.write32(Bar::Bar0, bar0::GPIOC, ENABLED).unwrap();
    c
}

#[test]
fn dac_codes_reach_the_output_in_offset_binary() {
    let mut c = enabled_card();
    for (code, volts) in [
        (0x2000u16, 0.0),
        (0x0000, -10.0),
        (0x3FFF, 9.998_779_296_875),
        (0x3000, 5.0),
    ] {
        c.write16(Bar::Bar2, bar2::da(3), code).unwrap();
        assert_eq!(c.dac_output_volts(3), volts, "code {code:#06x}");
    }
    assert!(c.dac_output_volts(8).is_nan());
}

#[test]
fn paired_32_bit_write_loads_low_half_into_even_channel() {
    let mut c = enabled_card();
    for ch in 0..8 {
        c.write16(Bar::Bar2, bar2::da(ch), 0x2000).unwrap();
    }
    // DA2 = 0x1000 (−5 V) from the low half, DA3 = 0x3000 (+5 V) from the high half.
    c.write32(Bar::Bar2, 0x24, 0x3000_1000).unwrap();
    let out = c.dac_outputs();
    assert_eq!(out, [0.0, 0.0, -5.0, 5.0, 0.0, 0.0, 0.0, 0.0]);
    // Only the pair addresses accept 32-bit writes.
    assert!(matches!(
        c.write32(Bar::Bar2, 0x10, 0),
        Err(BusError::UnsupportedAccess {
            bar: Bar::Bar2,
            off: 0x10,
            width: 32,
            kind: AccessKind::Write
        })
    ));
    assert!(matches!(
        c.write32(Bar::Bar2, 0x22, 0),
        Err(BusError::Misaligned { off: 0x22, .. })
    ));
}

#[test]
fn ldac_hold_keeps_outputs_until_released() {
    let mut c = enabled_card();
    c.write16(Bar::Bar2, bar2::da(0), 0x2000).unwrap();
    c.write32(Bar::Bar0, bar0::GPIOC, HELD).unwrap();
    c.write16(Bar::Bar2, bar2::da(0), 0x3000).unwrap();
    c.write16(Bar::Bar2, bar2::da(1), 0x1000).unwrap();
    assert_eq!(
        c.dac_output_volts(0),
        0.0,
        "held output must not follow the data register"
    );
    assert_eq!(c.dac_data_register(0), Some(0x3000));
    c.write32(Bar::Bar0, bar0::GPIOC, ENABLED).unwrap();
    assert_eq!((c.dac_output_volts(0), c.dac_output_volts(1)), (5.0, -5.0));
}

#[test]
fn dacen_clear_gives_zero_volts() {
    let mut c = EmulatedCard::new();
    // Power-up: data registers at full scale, DACEN = 0.
    assert_eq!(c.dac_data_register(0), Some(0x3FFF));
    assert_eq!(c.dac_outputs(), [0.0; 8]);
    c.write32(Bar::Bar0, bar0::GPIOC, ENABLED).unwrap();
    assert!((c.dac_output_volts(0) - 9.9988).abs() < 1e-4);
    c.write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE).unwrap();
    assert_eq!(c.dac_outputs(), [0.0; 8]);
}

#[test]
fn eolc_is_read_only_and_follows_conversions() {
    let mut c = EmulatedCard::new();
    c.write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::EOLC)
        .unwrap();
    assert_eq!(c.read32(Bar::Bar0, bar0::GPIOC).unwrap(), gpioc::BASE);
    c.faults_mut().eolc_delay_polls = 3;
    c.write16(Bar::Bar2, bar2::ADCTRL, 0x01).unwrap();
    c.read16(Bar::Bar2, bar2::ADSTART).unwrap();
    let polls: Vec<bool> = (0..5)
        .map(|_| c.read32(Bar::Bar0, bar0::GPIOC).unwrap() & gpioc::EOLC != 0)
        .collect();
    assert_eq!(polls, [true, true, true, false, false]);
}

#[test]
fn adc_fifo_pops_selected_channels_in_ascending_order() {
    let mut c = EmulatedCard::new();
    for ch in 0..8u8 {
        c.set_adc_input(ch, f64::from(ch) - 4.0).unwrap();
    }
    // Channels 0, 2, 5, 7 → −4, −2, +1, +3 V = −3277, −1638, 819, 2458 LSB (rounded).
    c.write16(Bar::Bar2, bar2::ADCTRL, 0b1010_0101).unwrap();
    c.read16(Bar::Bar2, bar2::ADSTART).unwrap();
    let first = c.read16(Bar::Bar2, bar2::ADDATA).unwrap();
    assert_eq!(first, (-3277i16) as u16);
    let pair = c.read32(Bar::Bar2, bar2::ADDATA).unwrap();
    assert_eq!(pair, u32::from((-1638i16) as u16) | (819 << 16));
    assert_eq!(c.read16(Bar::Bar2, bar2::ADDATA).unwrap(), 2458);
    assert_eq!(c.diagnostics().fifo_underflows, 0);
    c.read16(Bar::Bar2, bar2::ADDATA).unwrap();
    assert_eq!(c.diagnostics().fifo_underflows, 1);
    // Inputs are sampled at ADSTART: a change afterwards is not seen until the next start.
    c.read16(Bar::Bar2, bar2::ADSTART).unwrap();
    c.set_adc_input(0, 9.0).unwrap();
    assert_eq!(
        c.read16(Bar::Bar2, bar2::ADDATA).unwrap(),
        (-3277i16) as u16
    );
}

#[test]
fn adc_data_before_end_of_conversion_is_garbage() {
    let mut c = EmulatedCard::new();
    c.set_adc_input(0, 5.0).unwrap();
    c.faults_mut().eolc_delay_polls = 2;
    c.write16(Bar::Bar2, bar2::ADCTRL, 1).unwrap();
    c.read16(Bar::Bar2, bar2::ADSTART).unwrap();
    assert_eq!(c.read16(Bar::Bar2, bar2::ADDATA).unwrap(), 0);
    assert_eq!(c.diagnostics().early_adc_reads, 1);
}

#[test]
fn ircctrl_reset_semantics_and_shadow() {
    let mut c = EmulatedCard::new();
    c.write32(Bar::Bar4, bar4::IRCCTRL, 0x1010_1010).unwrap();
    c.set_encoder_position(0, 500).unwrap();
    c.set_encoder_position(1, -20).unwrap();
    assert_eq!(
        c.read32(Bar::Bar4, bar4::irc(0)).unwrap(),
        0,
        "held in reset reads 0"
    );
    // Release channel 0 only; channel 1 stays held.
    c.write32(Bar::Bar4, bar4::IRCCTRL, 0x1010_1000).unwrap();
    c.set_encoder_position(0, 530).unwrap();
    c.set_encoder_position(1, -40).unwrap();
    assert_eq!(
        c.read32(Bar::Bar4, bar4::irc(0)).unwrap(),
        30,
        "moves during reset are lost"
    );
    assert_eq!(c.read32(Bar::Bar4, bar4::irc(1)).unwrap(), 0);
    // The address of IRCCTRL reads IRCSTATUS (index inputs), not the control value.
    assert_eq!(c.read32(Bar::Bar4, bar4::IRCSTATUS).unwrap(), 0);
    c.set_index_input(2, true).unwrap();
    assert_eq!(c.read32(Bar::Bar4, bar4::IRCSTATUS).unwrap(), 0x0001_0000);
    assert_eq!(c.ircctrl(), 0x1010_1000);
}

#[test]
fn ircctrl_block_and_index_modes() {
    let mut c = EmulatedCard::new();
    // Channel 0: BLOCK = 01 (disabled). Channel 1: RESET = 100 (on rising I).
    // Channel 2: BLOCK = 11 (count only while I = 1).
    c.write32(Bar::Bar4, bar4::IRCCTRL, 0x000C_4004).unwrap();
    for ch in 0..3 {
        c.set_encoder_position(ch, 10).unwrap();
    }
    let counts = |c: &mut EmulatedCard| -> Vec<i32> {
        (0..3)
            .map(|ch| c.read32(Bar::Bar4, bar4::irc(ch)).unwrap() as i32)
            .collect()
    };
    assert_eq!(counts(&mut c), [0, 10, 0]);
    c.set_index_input(1, true).unwrap();
    c.set_index_input(2, true).unwrap();
    c.set_encoder_position(1, 13).unwrap();
    c.set_encoder_position(2, 17).unwrap();
    assert_eq!(counts(&mut c), [0, 3, 7]);
}

#[test]
fn encoder_counter_wraps_at_32_bits() {
    let mut c = EmulatedCard::new();
    c.set_encoder_position(0, (1i64 << 31) + 5).unwrap();
    assert_eq!(
        c.read32(Bar::Bar4, bar4::irc(0)).unwrap() as i32,
        i32::MIN + 5
    );
    c.set_encoder_position(0, -(1i64 << 32) - 7).unwrap();
    assert_eq!(c.read32(Bar::Bar4, bar4::irc(0)).unwrap() as i32, -7);
}

#[test]
fn access_widths_and_bounds_are_enforced() {
    let mut c = EmulatedCard::new();
    assert!(matches!(
        c.read16(Bar::Bar0, bar0::GPIOC),
        Err(BusError::UnsupportedAccess {
            bar: Bar::Bar0,
            width: 16,
            kind: AccessKind::Read,
            ..
        })
    ));
    assert!(matches!(
        c.write16(Bar::Bar4, bar4::IRCCTRL, 0),
        Err(BusError::UnsupportedAccess { .. })
    ));
    assert!(matches!(
        c.read32(Bar::Bar2, bar2::DIN),
        Err(BusError::UnsupportedAccess { .. })
    ));
    assert!(matches!(
        c.read32(Bar::Bar4, 0x80),
        Err(BusError::OutOfBounds { off: 0x80, .. })
    ));
    assert!(matches!(
        c.read16(Bar::Bar2, 0x21),
        Err(BusError::Misaligned { off: 0x21, .. })
    ));
}

#[test]
fn digital_io_and_intcsr_status_bits() {
    let mut c = EmulatedCard::new();
    c.set_digital_inputs(0xA5);
    assert_eq!(c.read16(Bar::Bar2, bar2::DIN).unwrap(), 0xA5);
    c.write16(Bar::Bar2, bar2::DOUT, 0x3C).unwrap();
    assert_eq!(c.digital_outputs(), 0x3C);
    // Status bits 2 and 5 are read-only.
    c.write32(Bar::Bar0, bar0::INTCSR, 0x7F).unwrap();
    assert_eq!(c.read32(Bar::Bar0, bar0::INTCSR).unwrap(), 0x7F & !0x24);
}
