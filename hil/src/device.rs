//! What the adapter needs from a card beyond its registers: the real card ([`UioBus`]) and
//! the emulated one ([`EmulatedBackend`]) differ only in how time reaches the plant, whether
//! simulated disturbances can be applied, fault injection, and what can be read back at the
//! end.

use super::faults::{FaultKind, FaultSchedule, FaultSpec};
use super::world::HilWorld;
use mf624::WiringConfig;
use mf624::bus::{Bar, BusError, RegisterBus};
use mf624::emulated::EmulatedCard;
use mf624::regs::{bar0, dac_code_to_volts, gpioc};
use mf624::uio::UioBus;
use realtime::VirtualClock;
use serde::Serialize;
use std::time::{Duration, Instant};

/// One DAC channel at the end of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DacState {
    /// The DAC channel, 0 to 7.
    pub channel: u8,
    /// The data register: read from the emulated card, or the code the driver last wrote
    /// on a real card (whose DAC registers cannot be read).
    pub code: u16,
    /// The voltage that code stands for (offset binary: 0x2000 = 0 V).
    pub volts: f64,
    /// The voltage at the output pin, where the device can tell (emulated card only).
    pub output_volts: Option<f64>,
}

/// The card's state after the run (`card_final.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CardSnapshot {
    /// The card's label ([`CardBackend::label`]).
    pub device: String,
    /// GPIOC as read back from the card.
    pub gpioc: u32,
    /// GPIOC's DAC enable bit: whether the outputs are driven (false: 0 V at every pin).
    pub dacen: bool,
    /// GPIOC's LDAC bit: whether the outputs hold their value instead of following the
    /// data registers.
    pub ldac_hold: bool,
    /// Every DAC channel, 0 to 7.
    pub dac: Vec<DacState>,
}

impl CardSnapshot {
    /// From a GPIOC read-back and each DAC channel's code (and measured output, if known).
    pub(crate) fn new(device: String, gpioc: u32, dac: impl Fn(u8) -> (u16, Option<f64>)) -> Self {
        CardSnapshot {
            device,
            gpioc,
            dacen: gpioc & gpioc::DACEN != 0,
            ldac_hold: gpioc & gpioc::LDAC != 0,
            dac: (0..8u8)
                .map(|channel| {
                    let (code, output_volts) = dac(channel);
                    DacState {
                        channel,
                        code,
                        volts: dac_code_to_volts(code),
                        output_volts,
                    }
                })
                .collect(),
        }
    }
}

/// A card the adapter can drive.
pub trait CardBackend: RegisterBus {
    /// Short description for messages and reports.
    fn label(&self) -> String;
    /// Moves the analog world on by `dt` seconds with the DAC outputs held. A real plant
    /// moves by itself, so the default does nothing.
    fn advance(&mut self, _dt: f64) -> Result<(), String> {
        Ok(())
    }
    /// Applies the scenario's disturbance torques; false if the device cannot.
    fn set_disturbances(&mut self, _d: [f64; 2]) -> bool {
        false
    }
    /// Switches on the faults due at master time `t`.
    fn inject_faults(&mut self, _t: f64, _wiring: &WiringConfig) {}
    /// ADC inputs that read the u1 and u2 DAC outputs back because of how the device is
    /// built (none for a real card: that is site wiring, given in the configuration).
    fn implied_loopback(&self, _wiring: &WiringConfig) -> Option<[u8; 2]> {
        None
    }
    /// The final register state; `written` are the DAC codes the driver last wrote.
    fn snapshot(&mut self, written: &[u16; 8]) -> CardSnapshot {
        let gpioc = self.read32(Bar::Bar0, bar0::GPIOC).unwrap_or(0);
        CardSnapshot::new(self.label(), gpioc, |ch| (written[usize::from(ch)], None))
    }
}

impl CardBackend for UioBus {
    fn label(&self) -> String {
        "MF624 (uio)".into()
    }
}

/// Where the extra latency of a `delay` fault is spent.
#[derive(Debug, Clone)]
pub enum LatencyClock {
    /// Moves the virtual clock the loop's timer runs on.
    Virtual(VirtualClock),
    /// Busy-waits, as a slow bus would stall the CPU.
    Wall,
}

/// The emulated MF624 with its plant world, the fault schedule and access latency.
pub struct EmulatedBackend<W: HilWorld> {
    card: EmulatedCard<W>,
    schedule: FaultSchedule,
    access_delay: Duration,
    latency: LatencyClock,
}

impl<W: HilWorld> EmulatedBackend<W> {
    /// The emulated card around `world`, switching on `faults` at their times; a `delay`
    /// fault's latency is spent on `latency`.
    pub fn new(world: W, faults: Vec<FaultSpec>, latency: LatencyClock) -> Self {
        EmulatedBackend {
            card: EmulatedCard::with_world(world),
            schedule: FaultSchedule::new(faults),
            access_delay: Duration::ZERO,
            latency,
        }
    }

    /// The emulated card (its registers and world), e.g. for tests.
    pub fn card(&self) -> &EmulatedCard<W> {
        &self.card
    }

    /// The emulated card, mutable.
    pub fn card_mut(&mut self) -> &mut EmulatedCard<W> {
        &mut self.card
    }

    fn delay(&self) {
        if self.access_delay.is_zero() {
            return;
        }
        match &self.latency {
            LatencyClock::Virtual(clock) => clock.advance(self.access_delay),
            LatencyClock::Wall => {
                let until = Instant::now() + self.access_delay;
                while Instant::now() < until {
                    std::hint::spin_loop();
                }
            }
        }
    }

    fn apply(&mut self, fault: FaultSpec, wiring: &WiringConfig) {
        log::warn!("injecting fault {fault}");
        let f = self.card.faults_mut();
        match fault.kind {
            FaultKind::EncoderStuck(axis) => {
                f.encoder_stuck[usize::from(wiring.axis(axis).encoder)] = true
            }
            FaultKind::EncoderJump(axis, n) => {
                f.encoder_jump[usize::from(wiring.axis(axis).encoder)] += n
            }
            FaultKind::DacDead(motor) => f.dac_dead[usize::from(wiring.dac_channel(motor))] = true,
            FaultKind::AdcTimeout => f.adc_timeout = true,
            FaultKind::Delay(us) => {
                self.access_delay = Duration::from_nanos((us * 1e3).round() as u64)
            }
            FaultKind::Panic => panic!("injected fault {fault}: panic inside the control loop"),
        }
    }
}

impl<W: HilWorld> RegisterBus for EmulatedBackend<W> {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        self.delay();
        self.card.read16(bar, off)
    }
    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        self.delay();
        self.card.write16(bar, off, value)
    }
    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        self.delay();
        self.card.read32(bar, off)
    }
    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        self.delay();
        self.card.write32(bar, off, value)
    }
}

impl<W: HilWorld> CardBackend for EmulatedBackend<W> {
    fn label(&self) -> String {
        "emulated MF624".into()
    }

    fn advance(&mut self, dt: f64) -> Result<(), String> {
        self.card.advance(dt).map_err(|e| e.to_string())
    }

    fn set_disturbances(&mut self, d: [f64; 2]) -> bool {
        self.card.world_mut().set_disturbances(d)
    }

    fn inject_faults(&mut self, t: f64, wiring: &WiringConfig) {
        for fault in self.schedule.due(t) {
            self.apply(fault, wiring);
        }
    }

    fn implied_loopback(&self, wiring: &WiringConfig) -> Option<[u8; 2]> {
        Some([wiring.dac_u1, wiring.dac_u2])
    }

    fn snapshot(&mut self, _written: &[u16; 8]) -> CardSnapshot {
        // GPIOC has no read side effect outside a conversion; the latency fault is bypassed.
        let gpioc = self.card.read32(Bar::Bar0, bar0::GPIOC).unwrap_or(0);
        let card = &self.card;
        CardSnapshot::new(self.label(), gpioc, |ch| {
            (
                card.dac_data_register(ch).unwrap_or(0),
                Some(card.dac_output_volts(ch)),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mf624::Mf624;
    use mf624::emulated::IntegratorWorld;

    #[test]
    fn faults_switch_on_at_their_time_on_the_wired_channels() {
        let mut wiring = WiringConfig::default();
        wiring.phi.encoder = 3;
        wiring.dac_u2 = 5;
        let faults =
            ["encoder-stuck@1:phi", "dac-dead@2:u2", "adc-timeout@3"].map(|s| s.parse().unwrap());
        let mut b = EmulatedBackend::new(
            IntegratorWorld::new([0.0; 4]),
            faults.to_vec(),
            LatencyClock::Wall,
        );
        b.inject_faults(0.5, &wiring);
        assert_eq!(*b.card().faults(), mf624::Faults::default());
        b.inject_faults(2.0, &wiring);
        assert!(b.card().faults().encoder_stuck[3] && b.card().faults().dac_dead[5]);
        assert!(!b.card().faults().adc_timeout);
        b.inject_faults(3.0, &wiring);
        assert!(b.card().faults().adc_timeout);
    }

    #[test]
    fn delay_fault_moves_the_virtual_clock_per_access() {
        let clock = VirtualClock::new(0);
        let mut b = EmulatedBackend::new(
            IntegratorWorld::new([0.0; 4]),
            vec!["delay@0:250".parse().unwrap()],
            LatencyClock::Virtual(clock.clone()),
        );
        b.read32(Bar::Bar4, 0x70).unwrap();
        assert_eq!(clock.now(), 0, "no delay before the fault");
        b.inject_faults(0.0, &WiringConfig::default());
        b.read32(Bar::Bar4, 0x70).unwrap();
        b.write16(Bar::Bar2, 0x20, 0x2000).unwrap();
        assert_eq!(clock.now(), 500_000, "two accesses at 250 µs");
    }

    /// A card whose DAC registers cannot be read back, like the real one: only the default
    /// [`CardBackend::snapshot`].
    struct WriteOnlyDacs(EmulatedCard<IntegratorWorld>);

    impl RegisterBus for WriteOnlyDacs {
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
            self.0.write32(bar, off, value)
        }
    }

    impl CardBackend for WriteOnlyDacs {
        fn label(&self) -> String {
            "write-only".into()
        }
    }

    #[test]
    fn the_default_snapshot_reads_gpioc_and_reports_the_codes_written() {
        let card = EmulatedCard::with_world(IntegratorWorld::new([0.0; 4]));
        let mut dev = Mf624::new(WriteOnlyDacs(card));
        dev.init().unwrap();
        dev.write_dacs_synchronous(&[(0, 5.0)]).unwrap();
        let written = [
            0x3000, 0x2000, 0x2000, 0x2000, 0x2000, 0x2000, 0x2000, 0x1000,
        ];
        let s = dev.bus_mut().snapshot(&written);
        assert_eq!(s.device, "write-only");
        assert!(s.dacen, "DACEN read back from GPIOC");
        assert_eq!((s.dac[0].code, s.dac[0].volts), (0x3000, 5.0));
        assert_eq!((s.dac[7].code, s.dac[7].volts), (0x1000, -5.0));
        assert!(
            s.dac.iter().all(|d| d.output_volts.is_none()),
            "outputs unknown"
        );
        dev.safe_shutdown().unwrap();
        assert!(!dev.bus_mut().snapshot(&[0x2000; 8]).dacen);
    }

    #[test]
    fn snapshot_reads_the_emulated_registers() {
        let b = EmulatedBackend::new(IntegratorWorld::new([0.0; 4]), vec![], LatencyClock::Wall);
        let mut dev = Mf624::new(b);
        dev.init().unwrap();
        dev.write_dacs_synchronous(&[(0, 5.0), (1, -2.5)]).unwrap();
        let s = dev.bus_mut().snapshot(&[0; 8]);
        assert!(s.dacen && !s.ldac_hold);
        // +5 V = 0x3000 and −2.5 V = 0x2000 − 2048 = 0x1800 in offset binary.
        assert_eq!(
            (s.dac[0].code, s.dac[1].code, s.dac[2].code),
            (0x3000, 0x1800, 0x2000)
        );
        assert_eq!(s.dac[0].output_volts, Some(5.0));
        dev.safe_shutdown().unwrap();
        let s = dev.bus_mut().snapshot(&[0; 8]);
        assert!(!s.dacen);
        assert!(
            s.dac
                .iter()
                .all(|d| d.code == 0x2000 && d.volts == 0.0 && d.output_volts == Some(0.0))
        );
    }
}
