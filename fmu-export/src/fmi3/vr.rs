//! FMI 3.0 value references, derived from the model description's FMI 2.0 ones by a fixed rule.
//!
//! FMI 2.0 makes value references unique per type only (§2.2.7), and the models here use that:
//! the plant's Boolean `quantize` and its Real `u1` are both 0. FMI 3.0 makes them unique across
//! all variables (§2.4.7), so its description numbers each type in a block of its own: a Real
//! keeps its number (`Float64`), an Integer (`Int32`) or Enumeration is `10000 + vr`, a Boolean
//! `20000 + vr`, a String `30000 + vr`; the independent variable `time` is 40000, event
//! indicator `k` (from 0) `40001 + k`, and the sample clock of Scheduled Execution 50000. A
//! model description whose FMI 2.0 numbers reach 10000 ([`of`] answers `None`) is refused when
//! its FMI 3.0 description is written, and such a model's instantiation fails naming the
//! variable, so the blocks never overlap. xtask writes the FMI 3.0 XML with [`of`], the layer
//! reads a reference with [`decode`]: one rule for both.

use crate::description::VarType;

/// Width of each type's block.
pub const BLOCK: u32 = 10_000;
pub const INTEGER_BASE: u32 = BLOCK;
pub const BOOLEAN_BASE: u32 = 2 * BLOCK;
pub const STRING_BASE: u32 = 3 * BLOCK;
/// The independent variable `time`.
pub const TIME: u32 = 4 * BLOCK;
/// Event indicator `k` (0-based) is `EVENT_INDICATOR_BASE + k`.
pub const EVENT_INDICATOR_BASE: u32 = TIME + 1;
/// At most this many event indicators fit their block.
pub const MAX_EVENT_INDICATORS: usize = (BLOCK - 1) as usize;
/// The sample clock of a model with Scheduled Execution ([`crate::Model::SAMPLE_PERIOD`]).
pub const SAMPLE_CLOCK: u32 = 5 * BLOCK;

/// The FMI 3.0 value reference of the FMI 2.0 variable (`ty`, `vr`); `None` when `vr` is
/// outside the blocks.
pub const fn of(ty: VarType, vr: u32) -> Option<u32> {
    if vr >= BLOCK {
        return None;
    }
    Some(match ty {
        VarType::Real => vr,
        VarType::Integer | VarType::Enumeration => INTEGER_BASE + vr,
        VarType::Boolean => BOOLEAN_BASE + vr,
        VarType::String => STRING_BASE + vr,
    })
}

/// What an FMI 3.0 value reference names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// A variable of the model description: its FMI 2.0 access type and value reference
    /// (`Integer` covers Integer and Enumeration, as the FMI 2.0 functions do).
    Variable(VarType, u32),
    /// The independent variable.
    Time,
    /// Event indicator `k` (0-based).
    EventIndicator(usize),
    /// The sample clock.
    SampleClock,
    /// Outside every block.
    Unknown,
}

/// The inverse of [`of`] (and of the `time` and event-indicator numbers).
#[inline]
pub const fn decode(vr3: u32) -> Target {
    let (block, vr) = (vr3 / BLOCK, vr3 % BLOCK);
    match block {
        0 => Target::Variable(VarType::Real, vr),
        1 => Target::Variable(VarType::Integer, vr),
        2 => Target::Variable(VarType::Boolean, vr),
        3 => Target::Variable(VarType::String, vr),
        4 if vr == 0 => Target::Time,
        4 => Target::EventIndicator((vr - 1) as usize),
        5 if vr == 0 => Target::SampleClock,
        _ => Target::Unknown,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_round_trip_and_never_overlap() {
        for ty in [
            VarType::Real,
            VarType::Integer,
            VarType::Enumeration,
            VarType::Boolean,
            VarType::String,
        ] {
            for vr in [0, 1, 157, BLOCK - 1] {
                let v3 = of(ty, vr).unwrap();
                assert_eq!(decode(v3), Target::Variable(ty.access(), vr), "{ty:?} {vr}");
            }
            assert_eq!(of(ty, BLOCK), None);
        }
        assert_eq!(of(VarType::Boolean, 0), Some(20_000));
        assert_eq!(decode(TIME), Target::Time);
        assert_eq!(decode(40_001), Target::EventIndicator(0));
        assert_eq!(decode(40_004), Target::EventIndicator(3));
        assert_eq!(decode(50_000), Target::SampleClock);
        assert_eq!(decode(50_001), Target::Unknown);
        assert_eq!(decode(60_000), Target::Unknown);
        assert_eq!(decode(u32::MAX), Target::Unknown);
    }
}
