//! An emulated MF624: the card's register semantics behind [`RegisterBus`], and the analog
//! world behind the card, so the driver and everything above it run without hardware.
//!
//! Modelled (see `reference/mf624.md` §5): reads with side effects (ADSTART starts a
//! conversion, ADDATA pops the FIFO), write-only registers sharing an address with a read-only
//! one, DAC data registers with LDAC hold and DACEN, 32-bit paired DAC writes and ADC reads,
//! 14-bit formats, IRC counters, EOLC timing. Not modelled: the CTR0..4 counter/timers and
//! interrupts (their registers read 0 and ignore writes).
//!
//! Power-up state: GPIOC = base (DACEN = 0, LDAC = 0), DAC data registers at full scale
//! (0x3FFF, as the QEMU model of the card), counters 0. The full-scale data makes a wrong init
//! order visible: enabling DACEN before writing 0 V produces a +10 V glitch.

mod faults;
mod irc;
mod world;

pub use faults::Faults;
pub use world::{AnalogWorld, IntegratorWorld, NoWorld, Sensors};

use crate::bus::{AccessKind, Bar, BusError, RegisterBus, check_access};
use crate::regs::{
    ADC_CHANNELS, DAC_CHANNELS, DAC_MAX, ENCODER_CHANNELS, bar0, bar2, bar4, dac_code_to_volts,
    gpioc, intcsr, ircctrl, volts_to_adc_raw,
};
use irc::IrcChannel;

/// Size of each emulated BAR window.
pub const EMULATED_BAR_SIZE: u64 = 0x80;

/// Misuse of the emulator's own (non-register) interface.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmulationError {
    #[error("emulated card: {what} channel {channel} does not exist (valid: 0..{count})")]
    InvalidChannel {
        what: &'static str,
        channel: u8,
        count: u8,
    },
    #[error("emulated card: time step {0} s must be finite and >= 0")]
    InvalidStep(f64),
    #[error("emulated card: the analog world failed at t = {time} s: {message}")]
    World { time: f64, message: String },
}

/// One register access, recorded when recording is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Access {
    pub kind: AccessKind,
    pub bar: Bar,
    pub off: u32,
    pub width: u32,
    /// Value written, or value returned by the read.
    pub value: u32,
}

/// A change of a DAC output voltage, recorded when recording is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DacChange {
    /// Index of the register access that caused it (counting every access from 0).
    pub access: u64,
    pub channel: u8,
    pub volts: f64,
}

/// Counters of driver misbehaviour the card would punish with garbage data.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Diagnostics {
    /// ADSTART reads (conversions started).
    pub conversions: u64,
    /// ADDATA reads while a conversion was still running (returned 0).
    pub early_adc_reads: u64,
    /// ADDATA reads with the FIFO empty (returned 0).
    pub fifo_underflows: u64,
}

/// The emulated card with the world `W` behind it.
#[derive(Debug)]
pub struct EmulatedCard<W: AnalogWorld = NoWorld> {
    world: W,
    adc_inputs: [f64; 8],
    faults: Faults,
    time: f64,
    // BAR0
    gpioc: u32,
    intcsr: u32,
    bar0_other: [u32; (EMULATED_BAR_SIZE / 4) as usize],
    // BAR2
    adctrl: u8,
    fifo: [u16; 8],
    fifo_len: usize,
    fifo_pos: usize,
    converting: bool,
    polls_left: u32,
    din: u8,
    dout: u8,
    dac_data: [u16; 8],
    dac_out: [u16; 8],
    // BAR4
    ircctrl: u32,
    irc: [IrcChannel; 4],
    // Observation
    diagnostics: Diagnostics,
    accesses: u64,
    recording: bool,
    trace: Vec<Access>,
    dac_history: Vec<DacChange>,
    last_outputs: [f64; 8],
}

impl Default for EmulatedCard<NoWorld> {
    fn default() -> Self {
        Self::new()
    }
}

impl EmulatedCard<NoWorld> {
    /// A card at power-up with no world: inputs change only through the setters.
    pub fn new() -> Self {
        Self::with_world(NoWorld)
    }
}

fn check_channel(what: &'static str, channel: u8, count: u8) -> Result<usize, EmulationError> {
    if channel < count {
        Ok(usize::from(channel))
    } else {
        Err(EmulationError::InvalidChannel {
            what,
            channel,
            count,
        })
    }
}

impl<W: AnalogWorld> EmulatedCard<W> {
    /// A card at power-up driving `world`.
    pub fn with_world(world: W) -> Self {
        EmulatedCard {
            world,
            adc_inputs: [0.0; 8],
            faults: Faults::default(),
            time: 0.0,
            gpioc: gpioc::BASE,
            intcsr: 0,
            bar0_other: [0; (EMULATED_BAR_SIZE / 4) as usize],
            adctrl: 0,
            fifo: [0; 8],
            fifo_len: 0,
            fifo_pos: 0,
            converting: false,
            polls_left: 0,
            din: 0,
            dout: 0,
            dac_data: [DAC_MAX; 8],
            dac_out: [DAC_MAX; 8],
            ircctrl: 0,
            irc: Default::default(),
            diagnostics: Diagnostics::default(),
            accesses: 0,
            recording: false,
            trace: Vec::new(),
            dac_history: Vec::new(),
            last_outputs: [0.0; 8],
        }
    }

    pub fn world(&self) -> &W {
        &self.world
    }

    pub fn world_mut(&mut self) -> &mut W {
        &mut self.world
    }

    /// Seconds of emulated time (sum of `advance` steps).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Advances the world by `dt` seconds with the current DAC outputs, then latches the new
    /// sensor signals into the card's inputs (encoder counters follow the new positions).
    pub fn advance(&mut self, dt: f64) -> Result<(), EmulationError> {
        if !dt.is_finite() || dt < 0.0 {
            return Err(EmulationError::InvalidStep(dt));
        }
        let volts = self.dac_outputs();
        let mut sensors = Sensors {
            encoder_counts: std::array::from_fn(|n| self.irc[n].position),
            adc_volts: self.adc_inputs,
        };
        self.world
            .advance(dt, &volts, &mut sensors)
            .map_err(|message| EmulationError::World {
                time: self.time,
                message,
            })?;
        self.time += dt;
        self.adc_inputs = sensors.adc_volts;
        for ch in 0..4 {
            self.update_encoder(ch, sensors.encoder_counts[ch]);
        }
        Ok(())
    }

    // ----- the analog side -----

    /// Voltage at DAC output `ch` (what the motor amplifier sees): 0 V while DACEN = 0 or the
    /// channel is dead; NaN for a channel that does not exist.
    pub fn dac_output_volts(&self, ch: u8) -> f64 {
        if ch >= DAC_CHANNELS {
            return f64::NAN;
        }
        self.dac_outputs()[usize::from(ch)]
    }

    /// All eight DAC output voltages.
    pub fn dac_outputs(&self) -> [f64; 8] {
        let enabled = self.gpioc & gpioc::DACEN != 0;
        std::array::from_fn(|n| {
            if enabled && !self.faults.dac_dead[n] {
                dac_code_to_volts(self.dac_out[n])
            } else {
                0.0
            }
        })
    }

    /// Sets the voltage at ADC input `ch`; it is sampled at the next ADSTART.
    pub fn set_adc_input(&mut self, ch: u8, volts: f64) -> Result<(), EmulationError> {
        let n = check_channel("ADC", ch, ADC_CHANNELS)?;
        self.adc_inputs[n] = volts;
        Ok(())
    }

    /// Moves the axis at encoder input `ch` to `counts` (quadrature counts since power-up);
    /// the counter follows as quadrature counting would, wrapping at 32 bits.
    pub fn set_encoder_position(&mut self, ch: u8, counts: i64) -> Result<(), EmulationError> {
        let n = check_channel("encoder", ch, ENCODER_CHANNELS)?;
        self.update_encoder(n, counts);
        Ok(())
    }

    /// The axis position last applied to encoder input `ch`.
    pub fn encoder_position(&self, ch: u8) -> Option<i64> {
        self.irc.get(usize::from(ch)).map(|c| c.position)
    }

    /// Sets the level of encoder `ch`'s index input I.
    pub fn set_index_input(&mut self, ch: u8, level: bool) -> Result<(), EmulationError> {
        let n = check_channel("encoder", ch, ENCODER_CHANNELS)?;
        let ctrl = ircctrl::channel_byte(self.ircctrl, ch);
        self.irc[n].set_index(level, ctrl);
        Ok(())
    }

    /// Sets the 8 digital inputs.
    pub fn set_digital_inputs(&mut self, bits: u8) {
        self.din = bits;
    }

    /// The 8 digital outputs.
    pub fn digital_outputs(&self) -> u8 {
        self.dout
    }

    pub fn faults(&self) -> &Faults {
        &self.faults
    }

    /// Faults can be switched at any time, also in the middle of a run.
    pub fn faults_mut(&mut self) -> &mut Faults {
        &mut self.faults
    }

    pub fn set_faults(&mut self, faults: Faults) {
        self.faults = faults;
    }

    pub fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }

    // ----- observation -----

    /// Turns on or off recording of register accesses and DAC output changes (off by default:
    /// long runs would grow the logs without bound).
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
        self.last_outputs = self.dac_outputs();
    }

    /// Register accesses recorded so far.
    pub fn trace(&self) -> &[Access] {
        &self.trace
    }

    /// DAC output changes recorded so far.
    pub fn dac_history(&self) -> &[DacChange] {
        &self.dac_history
    }

    /// Clears both recordings.
    pub fn clear_recording(&mut self) {
        self.trace.clear();
        self.dac_history.clear();
    }

    /// The raw value in DAC data register `ch` (not necessarily on the output yet).
    pub fn dac_data_register(&self, ch: u8) -> Option<u16> {
        self.dac_data.get(usize::from(ch)).copied()
    }

    /// The IRCCTRL value last written (the card itself cannot read it back).
    pub fn ircctrl(&self) -> u32 {
        self.ircctrl
    }

    // ----- internals -----

    fn update_encoder(&mut self, n: usize, counts: i64) {
        let ctrl = ircctrl::channel_byte(self.ircctrl, n as u8);
        let extra = std::mem::take(&mut self.faults.encoder_jump[n]);
        self.irc[n].move_to(counts, ctrl, self.faults.encoder_stuck[n], extra);
    }

    fn record(&mut self, kind: AccessKind, bar: Bar, off: u32, width: u32, value: u32) {
        if self.recording {
            self.trace.push(Access {
                kind,
                bar,
                off,
                width,
                value,
            });
            let now = self.dac_outputs();
            for (n, (&new, old)) in now.iter().zip(self.last_outputs.iter_mut()).enumerate() {
                if new != *old {
                    self.dac_history.push(DacChange {
                        access: self.accesses,
                        channel: n as u8,
                        volts: new,
                    });
                    *old = new;
                }
            }
        }
        self.accesses += 1;
    }

    fn unsupported(bar: Bar, off: u32, width: u32, kind: AccessKind) -> BusError {
        BusError::UnsupportedAccess {
            bar,
            off,
            width,
            kind,
        }
    }

    fn read_gpioc(&mut self) -> u32 {
        let mut eolc = false;
        if self.converting {
            if self.faults.adc_timeout {
                eolc = true;
            } else if self.polls_left > 0 {
                self.polls_left -= 1;
                eolc = true;
            } else {
                self.converting = false;
            }
        }
        (self.gpioc & !gpioc::EOLC) | if eolc { gpioc::EOLC } else { 0 }
    }

    fn write_gpioc(&mut self, value: u32) {
        self.gpioc = value & !gpioc::EOLC;
        self.load_dacs_if_transparent();
    }

    fn load_dacs_if_transparent(&mut self) {
        if self.gpioc & gpioc::LDAC == 0 {
            self.dac_out = self.dac_data;
        }
    }

    fn write_dac(&mut self, n: usize, code: u16) {
        self.dac_data[n] = code & DAC_MAX;
        self.load_dacs_if_transparent();
    }

    fn start_conversion(&mut self) {
        self.diagnostics.conversions += 1;
        self.fifo_len = 0;
        self.fifo_pos = 0;
        for ch in 0..usize::from(ADC_CHANNELS) {
            if self.adctrl & (1 << ch) != 0 {
                self.fifo[self.fifo_len] = volts_to_adc_raw(self.adc_inputs[ch]);
                self.fifo_len += 1;
            }
        }
        self.polls_left = self.faults.eolc_delay_polls;
        self.converting = self.faults.adc_timeout || self.polls_left > 0;
    }

    fn pop_adc(&mut self) -> u16 {
        if self.converting {
            self.diagnostics.early_adc_reads += 1;
            return 0;
        }
        if self.fifo_pos >= self.fifo_len {
            self.diagnostics.fifo_underflows += 1;
            return 0;
        }
        let v = self.fifo[self.fifo_pos];
        self.fifo_pos += 1;
        v
    }

    fn read_ircstatus(&self) -> u32 {
        self.irc
            .iter()
            .enumerate()
            .map(|(n, c)| u32::from(c.index) << (8 * n))
            .sum()
    }

    fn write_ircctrl(&mut self, value: u32) {
        self.ircctrl = value;
        for (n, ch) in self.irc.iter_mut().enumerate() {
            ch.apply_ctrl(ircctrl::channel_byte(value, n as u8));
        }
    }
}

impl<W: AnalogWorld> RegisterBus for EmulatedCard<W> {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        check_access(bar, off, 16, EMULATED_BAR_SIZE)?;
        let value = match bar {
            Bar::Bar2 => match off {
                bar2::ADDATA => self.pop_adc(),
                bar2::DIN => u16::from(self.din),
                bar2::ADSTART => {
                    self.start_conversion();
                    0
                }
                _ => 0,
            },
            Bar::Bar0 | Bar::Bar4 => return Err(Self::unsupported(bar, off, 16, AccessKind::Read)),
        };
        self.record(AccessKind::Read, bar, off, 16, u32::from(value));
        Ok(value)
    }

    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        check_access(bar, off, 16, EMULATED_BAR_SIZE)?;
        match bar {
            Bar::Bar2 => match off {
                bar2::ADCTRL => self.adctrl = value as u8,
                bar2::DOUT => self.dout = value as u8,
                0x20..=0x2E => self.write_dac(((off - bar2::DA0) / 2) as usize, value),
                _ => {}
            },
            Bar::Bar0 | Bar::Bar4 => {
                return Err(Self::unsupported(bar, off, 16, AccessKind::Write));
            }
        }
        self.record(AccessKind::Write, bar, off, 16, u32::from(value));
        Ok(())
    }

    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        check_access(bar, off, 32, EMULATED_BAR_SIZE)?;
        let value = match bar {
            Bar::Bar0 => match off {
                bar0::INTCSR => self.intcsr,
                bar0::GPIOC => self.read_gpioc(),
                _ => self.bar0_other[(off / 4) as usize],
            },
            Bar::Bar2 => match off {
                bar2::ADDATA => {
                    let first = self.pop_adc();
                    let second = self.pop_adc();
                    u32::from(first) | (u32::from(second) << 16)
                }
                _ => return Err(Self::unsupported(bar, off, 32, AccessKind::Read)),
            },
            Bar::Bar4 => match off {
                bar4::IRCSTATUS => self.read_ircstatus(),
                0x70..=0x7C => self.irc[((off - bar4::IRC0) / 4) as usize].count as u32,
                _ => 0,
            },
        };
        self.record(AccessKind::Read, bar, off, 32, value);
        Ok(value)
    }

    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        check_access(bar, off, 32, EMULATED_BAR_SIZE)?;
        match bar {
            Bar::Bar0 => match off {
                bar0::INTCSR => {
                    self.intcsr = (value & !intcsr::READ_ONLY) | (self.intcsr & intcsr::READ_ONLY)
                }
                bar0::GPIOC => self.write_gpioc(value),
                _ => self.bar0_other[(off / 4) as usize] = value,
            },
            Bar::Bar2 => match off {
                0x20 | 0x24 | 0x28 | 0x2C => {
                    let n = ((off - bar2::DA0) / 2) as usize;
                    // Both halves land before the outputs are recomputed: a paired write is
                    // one bus cycle on the card.
                    self.dac_data[n] = value as u16 & DAC_MAX;
                    self.dac_data[n + 1] = (value >> 16) as u16 & DAC_MAX;
                    self.load_dacs_if_transparent();
                }
                _ => return Err(Self::unsupported(bar, off, 32, AccessKind::Write)),
            },
            Bar::Bar4 => {
                if off == bar4::IRCCTRL {
                    self.write_ircctrl(value);
                }
            }
        }
        self.record(AccessKind::Write, bar, off, 32, value);
        Ok(())
    }
}
