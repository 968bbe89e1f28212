//! The driver against the emulated card: register sequences, formats, safety.

use mf624::bus::{AccessKind, Bar, BusError, RegisterBus};
use mf624::emulated::{Access, EmulatedCard, IntegratorWorld};
use mf624::regs::{bar0, bar2, bar4, gpioc};
use mf624::{CardError, CardOptions, Mf624, WiringConfig};

fn writes(trace: &[Access]) -> Vec<(Bar, u32, u32, u32)> {
    trace
        .iter()
        .filter(|a| a.kind == AccessKind::Write)
        .map(|a| (a.bar, a.off, a.width, a.value))
        .collect()
}

fn active(card: &mut EmulatedCard) -> Mf624<&mut EmulatedCard> {
    let mut dev = Mf624::new(card);
    dev.init().unwrap();
    dev
}

#[test]
fn init_writes_zero_volts_before_enabling_and_never_glitches() {
    let mut card = EmulatedCard::new();
    card.set_recording(true);
    let mut dev = Mf624::new(&mut card);
    dev.init().unwrap();
    let card = dev.bus_mut();
    // No output ever left 0 V although the data registers powered up at full scale.
    assert!(
        card.dac_history().iter().all(|c| c.volts == 0.0),
        "{:?}",
        card.dac_history()
    );
    let w = writes(card.trace());
    let zero_pair = 0x2000_2000;
    let expected_prefix = [
        (Bar::Bar2, 0x20, 32, zero_pair),
        (Bar::Bar2, 0x24, 32, zero_pair),
        (Bar::Bar2, 0x28, 32, zero_pair),
        (Bar::Bar2, 0x2C, 32, zero_pair),
        (Bar::Bar0, bar0::GPIOC, 32, 0x0640_06C0), // base | DACEN, LDAC = 0
        (Bar::Bar4, bar4::IRCCTRL, 32, 0x1010_1010),
        (Bar::Bar4, bar4::IRCCTRL, 32, 0x0000_0000),
    ];
    assert_eq!(w[..7], expected_prefix[..]);
    assert_eq!(
        card.read32(Bar::Bar0, bar0::GPIOC).unwrap() & gpioc::DACEN,
        gpioc::DACEN
    );
}

#[test]
fn the_emulator_does_detect_a_wrong_init_order() {
    // Control experiment for the test above: enabling first exposes the power-up codes.
    let mut card = EmulatedCard::new();
    card.set_recording(true);
    card.write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::DACEN)
        .unwrap();
    assert!(card.dac_history().iter().any(|c| c.volts > 9.99));
}

#[test]
fn synchronous_write_uses_ldac_and_paired_writes() {
    let mut card = EmulatedCard::new();
    let mut dev = active(&mut card);
    dev.bus_mut().set_recording(true);
    dev.write_dacs_synchronous(&[(1, -5.0), (0, 5.0), (3, 2.5)])
        .unwrap();
    let card = dev.bus();
    let w = writes(card.trace());
    assert_eq!(
        w,
        vec![
            (Bar::Bar0, bar0::GPIOC, 32, 0x06C0_06C0), // LDAC hold
            (Bar::Bar2, 0x20, 32, 0x1000_3000),        // DA0 = +5 V low, DA1 = −5 V high
            (Bar::Bar2, 0x26, 16, 0x2800),             // DA3 alone: 0x2000 + 2.5/20·16384
            (Bar::Bar0, bar0::GPIOC, 32, 0x0640_06C0), // release
        ]
    );
    // All three outputs changed on the same (release) access.
    let h = card.dac_history();
    assert_eq!(h.len(), 3);
    assert!(h.iter().all(|c| c.access == h[0].access));
    assert_eq!(card.dac_outputs()[..4], [5.0, -5.0, 0.0, 2.5]);
}

#[test]
fn bad_dac_requests_are_rejected_before_any_access() {
    let mut card = EmulatedCard::new();
    let mut dev = Mf624::new(&mut card);
    assert_eq!(
        dev.write_dacs_synchronous(&[(0, 1.0)]),
        Err(CardError::NotInitialized("write_dacs_synchronous"))
    );
    dev.init().unwrap();
    dev.bus_mut().set_recording(true);
    let e = dev
        .write_dacs_synchronous(&[(0, 1.0), (8, 1.0)])
        .unwrap_err();
    assert_eq!(
        e,
        CardError::InvalidChannel {
            what: "DAC",
            channel: 8,
            count: 8
        }
    );
    let e = dev.write_dacs_synchronous(&[(2, f64::NAN)]).unwrap_err();
    assert!(e.to_string().contains("DAC channel 2"), "{e}");
    assert_eq!(
        dev.write_dacs_synchronous(&[(4, 1.0), (4, 2.0)]),
        Err(CardError::DuplicateChannel { channel: 4 })
    );
    assert!(dev.bus().trace().is_empty());
    // Out-of-range voltages clamp to full scale.
    dev.write_dacs_synchronous(&[(0, 50.0), (1, -50.0)])
        .unwrap();
    assert_eq!(dev.bus().dac_outputs()[..2], [9.998_779_296_875, -10.0]);
}

#[test]
fn adc_scan_returns_selected_channels() {
    let mut card = EmulatedCard::new();
    for (ch, v) in [(1u8, 3.3), (4, -7.5), (6, 9.9), (7, -0.01)] {
        card.set_adc_input(ch, v).unwrap();
    }
    card.faults_mut().eolc_delay_polls = 5;
    let mut dev = active(&mut card);
    let v = dev.read_adc(0b1101_0010).unwrap();
    for (ch, expected) in [(1, 3.3), (4, -7.5), (6, 9.9), (7, -0.01)] {
        assert!(
            (v[ch] - expected).abs() <= 0.5 * 20.0 / 16384.0 + 1e-12,
            "channel {ch}: {}",
            v[ch]
        );
    }
    for ch in [0, 2, 3, 5] {
        assert!(v[ch].is_nan(), "unselected channel {ch}");
    }
    let diag = dev.bus().diagnostics();
    assert_eq!(
        (diag.early_adc_reads, diag.fifo_underflows, diag.conversions),
        (0, 0, 1)
    );
    assert_eq!(dev.read_adc(0), Err(CardError::EmptyAdcMask));
}

#[test]
fn adc_timeout_is_a_time_bound_and_an_error() {
    let mut card = EmulatedCard::new();
    card.faults_mut().adc_timeout = true;
    let timeout = std::time::Duration::from_micros(2000);
    let mut dev = Mf624::with_options(
        &mut card,
        CardOptions {
            adc_timeout: timeout,
            ..Default::default()
        },
    );
    // EOLC never clears: the wait ends once the timeout has passed (at least that long; the
    // emulated card answers in nanoseconds, so that is many polls), with an error saying so.
    match dev.read_adc(0x01) {
        Err(
            e @ CardError::AdcTimeout {
                mask: 0x01,
                waited_us,
                polls,
            },
        ) => {
            assert!(waited_us >= 2000, "{e}");
            assert!(polls > 1, "{e}");
            assert!(
                e.to_string().contains(&format!("after {waited_us} µs")),
                "{e}"
            );
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    // A conversion that ends within the time (100 polls of the emulated card) is no timeout.
    dev.bus_mut().faults_mut().adc_timeout = false;
    dev.bus_mut().faults_mut().eolc_delay_polls = 100;
    assert!(dev.read_adc(0x01).is_ok());
}

#[test]
fn encoders_read_signed_and_reset_individually() {
    let mut card = EmulatedCard::new();
    card.set_encoder_position(0, 999).unwrap(); // before init: init zeroes the counters
    let mut dev = active(&mut card);
    dev.bus_mut().set_encoder_position(0, 1999).unwrap();
    dev.bus_mut().set_encoder_position(1, -250).unwrap();
    assert_eq!(dev.read_encoders().unwrap(), [1000, -250, 0, 0]);
    dev.bus_mut().set_recording(true);
    dev.reset_encoder(0).unwrap();
    assert_eq!(
        writes(dev.bus().trace()),
        vec![
            (Bar::Bar4, bar4::IRCCTRL, 32, 0x0000_0010),
            (Bar::Bar4, bar4::IRCCTRL, 32, 0)
        ]
    );
    assert_eq!(dev.read_encoders().unwrap(), [0, -250, 0, 0]);
    dev.bus_mut().set_encoder_position(0, 2009).unwrap();
    assert_eq!(dev.read_encoder(0).unwrap(), 10);
    assert!(matches!(
        dev.read_encoder(4),
        Err(CardError::InvalidChannel { channel: 4, .. })
    ));
}

#[test]
fn safe_shutdown_leaves_zero_volts_and_dacen_clear() {
    let mut card = EmulatedCard::new();
    let mut dev = active(&mut card);
    dev.write_dacs_synchronous(&[(0, 6.0), (1, -3.0)]).unwrap();
    // Leave a held update pending, as an interrupted synchronous write would.
    dev.bus_mut()
        .write32(
            Bar::Bar0,
            bar0::GPIOC,
            gpioc::BASE | gpioc::DACEN | gpioc::LDAC,
        )
        .unwrap();
    dev.bus_mut()
        .write16(Bar::Bar2, bar2::da(2), 0x3FFF)
        .unwrap();
    dev.bus_mut().set_recording(true);
    dev.safe_shutdown().unwrap();
    let card = dev.bus();
    assert_eq!(card.dac_outputs(), [0.0; 8]);
    // The pending +10 V on DA2 was never applied.
    assert!(
        card.dac_history().iter().all(|c| c.volts == 0.0),
        "{:?}",
        card.dac_history()
    );
    for ch in 0..8 {
        assert_eq!(card.dac_data_register(ch), Some(0x2000));
    }
    assert!(!dev.is_active());
    assert_eq!(
        dev.bus_mut().read32(Bar::Bar0, bar0::GPIOC).unwrap() & (gpioc::DACEN | gpioc::LDAC),
        0
    );
    dev.safe_shutdown().unwrap(); // idempotent
    assert_eq!(dev.bus().dac_outputs(), [0.0; 8]);
}

#[test]
fn dropping_an_active_driver_shuts_down() {
    let mut card = EmulatedCard::new();
    {
        let mut dev = active(&mut card);
        dev.write_dacs_synchronous(&[(0, 4.0)]).unwrap();
    }
    assert_eq!(card.dac_outputs(), [0.0; 8]);
    assert_eq!(
        card.read32(Bar::Bar0, bar0::GPIOC).unwrap() & gpioc::DACEN,
        0
    );
}

/// A bus whose GPIOC writes fail, to check that shutdown reports it and still zeroes the DACs.
struct BrokenGpioc(EmulatedCard);

impl RegisterBus for BrokenGpioc {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        self.0.read16(bar, off)
    }
    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        self.0.write16(bar, off, value)
    }
    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        self.0.read32(bar, off)
    }
    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        if bar == Bar::Bar0 && off == bar0::GPIOC {
            return Err(BusError::UnsupportedAccess {
                bar,
                off,
                width: 32,
                kind: AccessKind::Write,
            });
        }
        self.0.write32(bar, off, value)
    }
}

#[test]
fn safe_shutdown_never_fails_silently() {
    let mut card = EmulatedCard::new();
    // DACEN on with stale full-scale outputs, and a GPIOC that cannot be written.
    card.write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::DACEN)
        .unwrap();
    let mut dev = Mf624::new(BrokenGpioc(card));
    let e = dev.safe_shutdown().unwrap_err();
    assert!(e.to_string().contains("BAR0+0x54"), "{e}");
    // The DAC writes were still made: with LDAC transparent the outputs are at 0 V.
    assert_eq!(dev.bus().0.dac_outputs(), [0.0; 8]);
}

#[test]
fn faults_are_visible_through_the_driver() {
    let mut card = EmulatedCard::new();
    let mut dev = active(&mut card);
    // Encoder stuck: moves are lost, counting resumes from the new position without catch-up.
    dev.bus_mut().set_encoder_position(0, 100).unwrap();
    dev.bus_mut().faults_mut().encoder_stuck[0] = true;
    dev.bus_mut().set_encoder_position(0, 180).unwrap();
    assert_eq!(dev.read_encoder(0).unwrap(), 100);
    dev.bus_mut().faults_mut().encoder_stuck[0] = false;
    dev.bus_mut().set_encoder_position(0, 190).unwrap();
    assert_eq!(dev.read_encoder(0).unwrap(), 110);
    // Encoder jump: +N once.
    dev.bus_mut().faults_mut().encoder_jump[1] = 5000;
    dev.bus_mut().set_encoder_position(1, 3).unwrap();
    dev.bus_mut().set_encoder_position(1, 4).unwrap();
    assert_eq!(dev.read_encoder(1).unwrap(), 5004);
    assert_eq!(dev.bus().faults().encoder_jump[1], 0);
    // Dead DAC: the output stays at 0 V, its neighbour works.
    dev.bus_mut().faults_mut().dac_dead[1] = true;
    dev.write_dacs_synchronous(&[(0, 2.5), (1, 2.5)]).unwrap();
    assert_eq!(dev.bus().dac_outputs()[..2], [2.5, 0.0]);
    dev.bus_mut().faults_mut().dac_dead[1] = false;
    assert_eq!(dev.bus().dac_output_volts(1), 2.5);
}

#[test]
fn integrator_world_closes_the_loop() {
    let wiring = WiringConfig::default();
    let card = EmulatedCard::with_world(IntegratorWorld::new([100.0, -40.0, 0.0, 0.0]));
    let mut dev = Mf624::new(card);
    dev.init().unwrap();
    let (u1, u2) = (0.3, -0.5);
    dev.write_dacs_synchronous(&[
        (wiring.dac_u1, wiring.mu_to_volts(u1)),
        (wiring.dac_u2, wiring.mu_to_volts(u2)),
    ])
    .unwrap();
    for _ in 0..1000 {
        dev.bus_mut().advance(0.001).unwrap();
    }
    // 3 V · 1 s · 100 = 300 counts; −5 V · 1 s · (−40) = 200 counts (to DAC quantisation).
    let counts = dev.read_encoders().unwrap();
    assert!((counts[0] - 300).abs() <= 1, "{counts:?}");
    assert!((counts[1] - 200).abs() <= 1, "{counts:?}");
    // ADC loopback reads the DAC outputs.
    let v = dev.read_adc(0b11).unwrap();
    assert!(
        (v[0] - 3.0).abs() < 2e-3 && (v[1] + 5.0).abs() < 2e-3,
        "{v:?}"
    );
    assert!((dev.bus().time() - 1.0).abs() < 1e-9);
    assert!(dev.bus_mut().advance(-1.0).is_err());
    dev.safe_shutdown().unwrap();
}
