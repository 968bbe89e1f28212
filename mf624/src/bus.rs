//! The register-bus abstraction: the driver talks to the card only through this trait, so the
//! same driver code runs against the mmapped hardware ([`crate::uio::UioBus`]) and the
//! emulator ([`crate::emulated::EmulatedCard`]).

use std::fmt;

/// One of the card's three register windows. The numbering is the PCI BAR number; the UIO
/// driver exposes them as `map0`, `map1`, `map2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bar {
    /// PCI9030 bridge registers (INTCSR, GPIOC); 32-bit access only.
    Bar0,
    /// ADC, DAC and digital I/O; 16-bit registers, some 32-bit paired accesses.
    Bar2,
    /// Counter/timers and IRC encoders; 32-bit access only.
    Bar4,
}

impl Bar {
    /// All windows in UIO map order.
    pub const ALL: [Bar; 3] = [Bar::Bar0, Bar::Bar2, Bar::Bar4];

    /// Index of the UIO map (`mapK`) that holds this BAR.
    pub fn uio_map_index(self) -> usize {
        match self {
            Bar::Bar0 => 0,
            Bar::Bar2 => 1,
            Bar::Bar4 => 2,
        }
    }
}

impl fmt::Display for Bar {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = match self {
            Bar::Bar0 => 0,
            Bar::Bar2 => 2,
            Bar::Bar4 => 4,
        };
        write!(f, "BAR{n}")
    }
}

/// A failed register access. Every variant names the window and the offset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BusError {
    /// The access reaches past the end of the window.
    #[error("{width}-bit access at {bar}+{off:#x} is outside the {size:#x}-byte window")]
    OutOfBounds {
        bar: Bar,
        off: u32,
        width: u32,
        size: u64,
    },
    /// The offset is not a multiple of the access width.
    #[error("{width}-bit access at {bar}+{off:#x} is not {width}-bit aligned")]
    Misaligned { bar: Bar, off: u32, width: u32 },
    /// The card does not support this width at this address (e.g. 16-bit access to BAR0).
    #[error("{width}-bit {kind} at {bar}+{off:#x} is not supported by the card")]
    UnsupportedAccess {
        bar: Bar,
        off: u32,
        width: u32,
        kind: AccessKind,
    },
}

/// Direction of a register access.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AccessKind {
    Read,
    Write,
}

impl fmt::Display for AccessKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AccessKind::Read => "read",
            AccessKind::Write => "write",
        })
    }
}

/// Checks that a `width_bits` access at `off` is aligned and lies inside a window of `size`
/// bytes. Shared by every bus implementation so that they reject the same accesses.
pub fn check_access(bar: Bar, off: u32, width_bits: u32, size: u64) -> Result<(), BusError> {
    let bytes = width_bits / 8;
    if !off.is_multiple_of(bytes) {
        return Err(BusError::Misaligned {
            bar,
            off,
            width: width_bits,
        });
    }
    if u64::from(off) + u64::from(bytes) > size {
        return Err(BusError::OutOfBounds {
            bar,
            off,
            width: width_bits,
            size,
        });
    }
    Ok(())
}

/// Exact-width register access to the card. Reads take `&mut self` because many of the card's
/// reads have side effects (ADSTART starts a conversion, ADDATA pops a FIFO).
pub trait RegisterBus {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError>;
    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError>;
    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError>;
    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError>;
}

impl<T: RegisterBus + ?Sized> RegisterBus for &mut T {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        (**self).read16(bar, off)
    }
    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        (**self).write16(bar, off, value)
    }
    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        (**self).read32(bar, off)
    }
    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        (**self).write32(bar, off, value)
    }
}

impl<T: RegisterBus + ?Sized> RegisterBus for Box<T> {
    fn read16(&mut self, bar: Bar, off: u32) -> Result<u16, BusError> {
        (**self).read16(bar, off)
    }
    fn write16(&mut self, bar: Bar, off: u32, value: u16) -> Result<(), BusError> {
        (**self).write16(bar, off, value)
    }
    fn read32(&mut self, bar: Bar, off: u32) -> Result<u32, BusError> {
        (**self).read32(bar, off)
    }
    fn write32(&mut self, bar: Bar, off: u32, value: u32) -> Result<(), BusError> {
        (**self).write32(bar, off, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn access_checks_name_bar_and_offset() {
        assert!(check_access(Bar::Bar2, 0x2E, 16, 0x80).is_ok());
        assert!(check_access(Bar::Bar4, 0x7C, 32, 0x80).is_ok());
        let e = check_access(Bar::Bar4, 0x80, 32, 0x80).unwrap_err();
        assert!(matches!(e, BusError::OutOfBounds { off: 0x80, .. }));
        assert!(e.to_string().contains("BAR4+0x80"), "{e}");
        let e = check_access(Bar::Bar0, 0x4E, 32, 0x80).unwrap_err();
        assert!(matches!(
            e,
            BusError::Misaligned {
                bar: Bar::Bar0,
                off: 0x4E,
                ..
            }
        ));
        assert!(e.to_string().contains("BAR0+0x4e"), "{e}");
        // A 32-bit access straddling the end is out of bounds even though it starts inside.
        assert!(check_access(Bar::Bar2, 0x7C, 32, 0x7E).is_err());
        // Offsets near u32::MAX do not overflow the check.
        assert!(check_access(Bar::Bar2, u32::MAX - 3, 32, 0x80).is_err());
    }
}
