//! One emulated IRC encoder input: a signed 32-bit counter driven by the axis position,
//! with the per-byte IRCCTRL semantics (MODE, BLOCK, RESET).
//!
//! The input is an axis position in quadrature counts. For the edge-counting modes the A/B
//! signals are reconstructed from it with the usual Gray sequence (A, B) = 00, 10, 11, 01
//! for position mod 4 = 0, 1, 2, 3; edge modes count edges of A upwards (which input the card
//! counts in those modes is undocumented).

use crate::regs::ircctrl;

#[derive(Debug, Clone, Default)]
pub(crate) struct IrcChannel {
    pub(crate) count: i32,
    /// Last axis position seen, in quadrature counts.
    pub(crate) position: i64,
    /// Level of the index input I.
    pub(crate) index: bool,
}

/// Number of k in [lo, hi) with k ≡ r (mod 4).
fn congruent_in(lo: i128, hi: i128, r: i128) -> i128 {
    (hi - 1 - r).div_euclid(4) - (lo - 1 - r).div_euclid(4)
}

impl IrcChannel {
    fn reset_active(&self, ctrl: u8) -> bool {
        match (ctrl & ircctrl::RESET_MASK) >> ircctrl::RESET_SHIFT {
            0b001 => true,
            0b010 => !self.index,
            0b011 => self.index,
            _ => false,
        }
    }

    fn counting_enabled(&self, ctrl: u8) -> bool {
        match (ctrl & ircctrl::BLOCK_MASK) >> ircctrl::BLOCK_SHIFT {
            0b00 => true,
            0b01 => false,
            0b10 => !self.index,
            _ => self.index,
        }
    }

    /// Applies a newly written control byte: a counter put in reset reads 0 at once.
    pub(crate) fn apply_ctrl(&mut self, ctrl: u8) {
        if self.reset_active(ctrl) {
            self.count = 0;
        }
    }

    /// The axis moved to `position`. `stuck` freezes the counter (the move is lost, as with a
    /// broken encoder line); `extra` spurious counts are added once.
    pub(crate) fn move_to(&mut self, position: i64, ctrl: u8, stuck: bool, extra: i64) {
        let (from, to) = (i128::from(self.position), i128::from(position));
        self.position = position;
        if self.reset_active(ctrl) {
            self.count = 0;
            return;
        }
        if stuck || !self.counting_enabled(ctrl) {
            return;
        }
        let (lo, hi) = (from.min(to), from.max(to));
        // Steps k → k+1 with k ≡ 0 (mod 4) toggle A up when moving forward, down backward;
        // k ≡ 2 the other way round.
        let (up0, up2) = (congruent_in(lo, hi, 0), congruent_in(lo, hi, 2));
        let (rising, falling) = if to >= from { (up0, up2) } else { (up2, up0) };
        let delta = match ctrl & ircctrl::MODE_MASK {
            0b00 => to - from,
            0b01 => rising,
            0b10 => falling,
            _ => rising + falling,
        } + i128::from(extra);
        // Wrapping at 32 bits, as the hardware counter does.
        self.count = self.count.wrapping_add(delta as i32);
    }

    /// The index input changed level; handles the edge-triggered resets.
    pub(crate) fn set_index(&mut self, level: bool, ctrl: u8) {
        let rising = level && !self.index;
        let falling = !level && self.index;
        self.index = level;
        let edge_reset = match (ctrl & ircctrl::RESET_MASK) >> ircctrl::RESET_SHIFT {
            0b100 => rising,
            0b101 => falling,
            0b110 => rising || falling,
            _ => false,
        };
        if edge_reset || self.reset_active(ctrl) {
            self.count = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn congruence_count() {
        assert_eq!(congruent_in(0, 1, 0), 1);
        assert_eq!(congruent_in(0, 4, 2), 1);
        assert_eq!(congruent_in(-8, 0, 0), 2); // -8, -4
        assert_eq!(congruent_in(1, 4, 0), 0);
        assert_eq!(congruent_in(0, 0, 0), 0);
    }

    #[test]
    fn edge_modes_count_a_edges_upwards() {
        // 0..8 forward: A rises at 0→1 and 4→5, falls at 2→3 and 6→7.
        for (mode, expected) in [(0b01u8, 2), (0b10, 2), (0b11, 4), (0b00, 8)] {
            let mut ch = IrcChannel::default();
            ch.move_to(8, mode, false, 0);
            assert_eq!(ch.count, expected, "mode {mode:#b}");
        }
        // Backward 8 → 0 in rising mode: A rises at 3→2 and 7→6.
        let mut ch = IrcChannel {
            position: 8,
            ..Default::default()
        };
        ch.move_to(0, 0b01, false, 0);
        assert_eq!(ch.count, 2);
        // 1 → 2 leaves A high: no edge.
        let mut ch = IrcChannel {
            position: 1,
            ..Default::default()
        };
        ch.move_to(2, 0b11, false, 0);
        assert_eq!(ch.count, 0);
        // Single steps tell the edge modes apart (the ranges above hold as many rising as
        // falling edges). (A, B) = 00, 10, 11, 01: A rises on 0→1 and 3→2, falls on 1→0 and
        // 2→3. MODE 01 counts only rising edges, 10 only falling ones (docs/mf624.md §2.3),
        // whichever way the axis turns; each counted edge adds +1.
        for (from, to, rising) in [(0, 1, true), (1, 0, false), (2, 3, false), (3, 2, true)] {
            for (mode, counts_rising) in [(0b01u8, true), (0b10, false)] {
                let mut ch = IrcChannel {
                    position: from,
                    ..Default::default()
                };
                ch.move_to(to, mode, false, 0);
                let want = i32::from(rising == counts_rising);
                assert_eq!(ch.count, want, "{from}→{to} in mode {mode:#04b}");
            }
        }
    }
}
