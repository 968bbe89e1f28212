//! The MF624 driver: init, synchronous DAC update, ADC scan, encoders and safe shutdown,
//! written against [`RegisterBus`] so it runs unchanged on hardware and on the emulator.
//! Sequences follow Humusoft's hudaqlib (`reference/mf624.md` §2).

use crate::bus::{Bar, BusError, RegisterBus};
use crate::regs::{
    ADC_CHANNELS, DAC_CHANNELS, DAC_ZERO, ENCODER_CHANNELS, adc_raw_to_volts, bar0, bar2, bar4,
    gpioc, ircctrl, volts_to_dac_code,
};

/// A driver operation that failed. Messages name the channel, register or step involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CardError {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("{what} channel {channel} does not exist (valid: 0..{count})")]
    InvalidChannel {
        what: &'static str,
        channel: u8,
        count: u8,
    },
    #[error("DAC channel {channel}: voltage {volts} is not finite")]
    NonFiniteVoltage { channel: u8, volts: f64 },
    #[error("DAC channel {channel} appears twice in one update")]
    DuplicateChannel { channel: u8 },
    #[error("ADC read with an empty channel mask")]
    EmptyAdcMask,
    #[error(
        "ADC conversion (mask {mask:#04x}) did not finish: GPIOC.EOLC still set after \
         {waited_us} µs ({polls} polls)"
    )]
    AdcTimeout {
        mask: u8,
        waited_us: u64,
        polls: u32,
    },
    #[error("{0}: the card is not initialised (call init first)")]
    NotInitialized(&'static str),
    #[error("safe shutdown incomplete: {0}")]
    ShutdownIncomplete(String),
}

/// Counting mode of one encoder input (IRCCTRL MODE field).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IrcCountMode {
    /// Incremental quadrature (A/B); the usual mode for the CE 150 encoders.
    #[default]
    Quadrature,
    RisingEdges,
    FallingEdges,
    BothEdges,
}

/// Configuration of one encoder input, written at init with counting enabled and no reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IrcSetup {
    pub mode: IrcCountMode,
    /// Digital input filter (IRCCTRL bit 7).
    pub filter: bool,
}

impl IrcSetup {
    /// The IRCCTRL byte: MODE, BLOCK = enabled, RESET = none, FILTER.
    pub fn ircctrl_byte(self) -> u8 {
        let mode = match self.mode {
            IrcCountMode::Quadrature => 0b00,
            IrcCountMode::RisingEdges => 0b01,
            IrcCountMode::FallingEdges => 0b10,
            IrcCountMode::BothEdges => 0b11,
        };
        mode | if self.filter { ircctrl::FILTER } else { 0 }
    }
}

/// Polls made before an ADC wait may time out, whatever the clock says.
const MIN_ADC_POLLS: u32 = 64;

/// Driver options.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CardOptions {
    pub irc: [IrcSetup; 4],
    /// How long an ADC conversion may keep GPIOC.EOLC set before it counts as timed out. A
    /// bound in time, not in polls: a poll's cost depends on the bus (about 1 µs on PCI, less on
    /// the emulated card), and a control loop must know how long it can stall.
    pub adc_timeout: std::time::Duration,
}

impl Default for CardOptions {
    fn default() -> Self {
        CardOptions {
            irc: [IrcSetup::default(); 4],
            // The conversion time is not published (docs/mf624.md): a fifth of a 1 ms period
            // is far longer than any conversion and short enough not to stall the loop.
            adc_timeout: std::time::Duration::from_micros(200),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Uninitialized,
    Active,
    ShutDown,
}

/// Driver of one MF624 card.
///
/// Dropping an initialised driver runs [`Mf624::safe_shutdown`], so an unwinding panic also
/// leaves the DACs at 0 V; call it explicitly to see its result.
#[derive(Debug)]
pub struct Mf624<B: RegisterBus> {
    bus: B,
    options: CardOptions,
    /// IRCCTRL is write-only (its address reads IRCSTATUS), so its value is kept here.
    ircctrl: u32,
    /// DOUT is write-only.
    dout: u8,
    state: State,
}

fn check_channel(what: &'static str, channel: u8, count: u8) -> Result<(), CardError> {
    if channel < count {
        Ok(())
    } else {
        Err(CardError::InvalidChannel {
            what,
            channel,
            count,
        })
    }
}

impl<B: RegisterBus> Mf624<B> {
    /// A driver with default options; nothing is written until [`Mf624::init`].
    pub fn new(bus: B) -> Self {
        Self::with_options(bus, CardOptions::default())
    }

    pub fn with_options(bus: B, options: CardOptions) -> Self {
        Mf624 {
            bus,
            options,
            ircctrl: 0,
            dout: 0,
            state: State::Uninitialized,
        }
    }

    /// The bus, e.g. to advance an emulated card.
    pub fn bus(&self) -> &B {
        &self.bus
    }

    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    /// True between a successful [`Mf624::init`] and [`Mf624::safe_shutdown`].
    pub fn is_active(&self) -> bool {
        self.state == State::Active
    }

    /// The IRCCTRL value last written.
    pub fn ircctrl_shadow(&self) -> u32 {
        self.ircctrl
    }

    /// Brings the card to a known state:
    /// 1. every DAn = 0x2000 (0 V) *before* the outputs are enabled, so no stale code reaches
    ///    the amplifiers;
    /// 2. GPIOC = base | DACEN, LDAC = 0 (transparent);
    /// 3. IRCCTRL = 0x10101010 (all counters held at 0), then the configured modes with
    ///    counting enabled;
    /// 4. DOUT = 0.
    pub fn init(&mut self) -> Result<(), CardError> {
        self.write_all_dacs_zero()?;
        self.bus
            .write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::DACEN)?;
        self.bus
            .write32(Bar::Bar4, bar4::IRCCTRL, ircctrl::ALL_HELD_IN_RESET)?;
        let mut word = 0u32;
        for (ch, setup) in self.options.irc.iter().enumerate() {
            word = ircctrl::with_channel_byte(word, ch as u8, setup.ircctrl_byte());
        }
        self.bus.write32(Bar::Bar4, bar4::IRCCTRL, word)?;
        self.ircctrl = word;
        self.bus.write16(Bar::Bar2, bar2::DOUT, 0)?;
        self.dout = 0;
        self.state = State::Active;
        Ok(())
    }

    /// Sets several DAC outputs so that they change together: LDAC hold → write the data
    /// registers (one 32-bit write for each adjacent pair DA(2k)/DA(2k+1)) → LDAC release.
    /// Voltages are clamped to the ±10 V range. Everything is validated before the first
    /// register access.
    pub fn write_dacs_synchronous(&mut self, outputs: &[(u8, f64)]) -> Result<(), CardError> {
        if self.state != State::Active {
            return Err(CardError::NotInitialized("write_dacs_synchronous"));
        }
        let mut codes: [Option<u16>; 8] = [None; 8];
        for &(channel, volts) in outputs {
            check_channel("DAC", channel, DAC_CHANNELS)?;
            if !volts.is_finite() {
                return Err(CardError::NonFiniteVoltage { channel, volts });
            }
            let slot = &mut codes[usize::from(channel)];
            if slot.is_some() {
                return Err(CardError::DuplicateChannel { channel });
            }
            *slot = Some(volts_to_dac_code(volts));
        }
        if outputs.is_empty() {
            return Ok(());
        }
        self.bus.write32(
            Bar::Bar0,
            bar0::GPIOC,
            gpioc::BASE | gpioc::DACEN | gpioc::LDAC,
        )?;
        for k in 0..4u8 {
            let (lo, hi) = (codes[usize::from(2 * k)], codes[usize::from(2 * k + 1)]);
            match (lo, hi) {
                (Some(lo), Some(hi)) => self.bus.write32(
                    Bar::Bar2,
                    bar2::da(2 * k),
                    u32::from(lo) | (u32::from(hi) << 16),
                )?,
                (Some(lo), None) => self.bus.write16(Bar::Bar2, bar2::da(2 * k), lo)?,
                (None, Some(hi)) => self.bus.write16(Bar::Bar2, bar2::da(2 * k + 1), hi)?,
                (None, None) => {}
            }
        }
        self.bus
            .write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::DACEN)?;
        Ok(())
    }

    /// Converts the channels selected in `channels` (bit n = channel n) simultaneously:
    /// ADCTRL = mask, dummy ADSTART read, poll GPIOC until EOLC = 0 (for at most
    /// `adc_timeout`), then read the FIFO in ascending channel order (two results per 32-bit
    /// read). Unselected channels are NaN.
    pub fn read_adc(&mut self, channels: u8) -> Result<[f64; 8], CardError> {
        if channels == 0 {
            return Err(CardError::EmptyAdcMask);
        }
        self.bus
            .write16(Bar::Bar2, bar2::ADCTRL, u16::from(channels))?;
        self.bus.read16(Bar::Bar2, bar2::ADSTART)?;
        let started = std::time::Instant::now();
        let mut polls = 0u32;
        loop {
            polls = polls.saturating_add(1);
            if self.bus.read32(Bar::Bar0, bar0::GPIOC)? & gpioc::EOLC == 0 {
                break;
            }
            // Both bounds: the time, and a few polls (a process preempted right after its
            // first poll has not given the card a chance yet).
            let waited = started.elapsed();
            if waited >= self.options.adc_timeout && polls >= MIN_ADC_POLLS {
                return Err(CardError::AdcTimeout {
                    mask: channels,
                    waited_us: waited.as_micros() as u64,
                    polls,
                });
            }
        }
        // Selected channels in FIFO order, without allocating in the control loop.
        let mut selected = [0usize; 8];
        let mut n = 0;
        for ch in 0..usize::from(ADC_CHANNELS) {
            if channels & (1 << ch) != 0 {
                selected[n] = ch;
                n += 1;
            }
        }
        let mut volts = [f64::NAN; 8];
        for pair in selected[..n].chunks(2) {
            match *pair {
                [first, second] => {
                    let word = self.bus.read32(Bar::Bar2, bar2::ADDATA)?;
                    volts[first] = adc_raw_to_volts(word as u16);
                    volts[second] = adc_raw_to_volts((word >> 16) as u16);
                }
                [only] => volts[only] = adc_raw_to_volts(self.bus.read16(Bar::Bar2, bar2::ADDATA)?),
                _ => {}
            }
        }
        Ok(volts)
    }

    /// The signed 32-bit count of encoder `ch` (0..4).
    pub fn read_encoder(&mut self, ch: u8) -> Result<i32, CardError> {
        check_channel("encoder", ch, ENCODER_CHANNELS)?;
        Ok(self.bus.read32(Bar::Bar4, bar4::irc(ch))? as i32)
    }

    /// All four encoder counts.
    pub fn read_encoders(&mut self) -> Result<[i32; 4], CardError> {
        let mut counts = [0; 4];
        for (ch, c) in counts.iter_mut().enumerate() {
            *c = self.read_encoder(ch as u8)?;
        }
        Ok(counts)
    }

    /// Zeroes encoder `ch`: writes the shadow with RESET_ch = "held in reset", then the shadow
    /// unchanged, so the other encoders keep counting.
    pub fn reset_encoder(&mut self, ch: u8) -> Result<(), CardError> {
        check_channel("encoder", ch, ENCODER_CHANNELS)?;
        if self.state != State::Active {
            return Err(CardError::NotInitialized("reset_encoder"));
        }
        let byte = ircctrl::channel_byte(self.ircctrl, ch);
        let held = (byte & !ircctrl::RESET_MASK) | (ircctrl::RESET_HOLD << ircctrl::RESET_SHIFT);
        self.bus.write32(
            Bar::Bar4,
            bar4::IRCCTRL,
            ircctrl::with_channel_byte(self.ircctrl, ch, held),
        )?;
        self.bus.write32(Bar::Bar4, bar4::IRCCTRL, self.ircctrl)?;
        Ok(())
    }

    /// The 8 digital inputs.
    pub fn read_digital_inputs(&mut self) -> Result<u8, CardError> {
        Ok(self.bus.read16(Bar::Bar2, bar2::DIN)? as u8)
    }

    /// Sets the 8 digital outputs.
    pub fn write_digital_outputs(&mut self, bits: u8) -> Result<(), CardError> {
        self.bus.write16(Bar::Bar2, bar2::DOUT, u16::from(bits))?;
        self.dout = bits;
        Ok(())
    }

    /// The digital outputs last written (DOUT cannot be read back).
    pub fn digital_outputs(&self) -> u8 {
        self.dout
    }

    /// Drives every DAC to 0 V and then disables the outputs: DAn = 0x2000, GPIOC = base |
    /// DACEN with LDAC released (a held update is replaced by 0 V, never applied), GPIOC =
    /// base, then GPIOC is read back to confirm DACEN is clear. Every step is attempted even
    /// if an earlier one failed; the first error is returned. Safe to call any number of
    /// times, also before `init`.
    pub fn safe_shutdown(&mut self) -> Result<(), CardError> {
        let mut first: Option<CardError> = None;
        let mut note = |r: Result<(), CardError>| {
            if let Err(e) = r
                && first.is_none()
            {
                first = Some(e);
            }
        };
        note(self.write_all_dacs_zero());
        note(
            self.bus
                .write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE | gpioc::DACEN)
                .map_err(Into::into),
        );
        note(
            self.bus
                .write32(Bar::Bar0, bar0::GPIOC, gpioc::BASE)
                .map_err(Into::into),
        );
        note(match self.bus.read32(Bar::Bar0, bar0::GPIOC) {
            Ok(v) if v & gpioc::DACEN != 0 => Err(CardError::ShutdownIncomplete(format!(
                "GPIOC reads {v:#010x}: DACEN still set"
            ))),
            Ok(_) => Ok(()),
            Err(e) => Err(e.into()),
        });
        match first {
            Some(e) => Err(e),
            None => {
                self.state = State::ShutDown;
                Ok(())
            }
        }
    }

    fn write_all_dacs_zero(&mut self) -> Result<(), CardError> {
        let pair = u32::from(DAC_ZERO) | (u32::from(DAC_ZERO) << 16);
        for k in 0..4u8 {
            self.bus.write32(Bar::Bar2, bar2::da(2 * k), pair)?;
        }
        Ok(())
    }
}

impl<B: RegisterBus> Drop for Mf624<B> {
    fn drop(&mut self) {
        if self.state == State::Active
            && let Err(e) = self.safe_shutdown()
        {
            // Drop cannot return the error; it must not vanish either.
            eprintln!("mf624: safe shutdown while dropping the driver failed: {e}");
        }
    }
}
