//! Unwrapping the card's 32-bit encoder counters into a continuous position.

/// Follows a wrapping signed 32-bit counter and accumulates it into an `i64` position, so a
/// long run never sees the jump at ±2^31. The difference between two readings is taken modulo
/// 2^32, which is correct as long as the axis moves fewer than 2^31 counts between readings.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EncoderTracker {
    last: Option<i32>,
    position: i64,
}

impl EncoderTracker {
    /// A tracker whose first reading defines position `start`.
    pub fn new(start: i64) -> Self {
        EncoderTracker {
            last: None,
            position: start,
        }
    }

    /// Takes a new raw reading; returns the change since the previous reading (0 for the
    /// first one).
    pub fn update(&mut self, raw: i32) -> i64 {
        let delta = match self.last {
            Some(last) => i64::from(raw.wrapping_sub(last)),
            None => 0,
        };
        self.last = Some(raw);
        self.position += delta;
        delta
    }

    /// Accumulated position in counts.
    pub fn position(&self) -> i64 {
        self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwraps_across_the_32_bit_boundary() {
        let mut t = EncoderTracker::new(100);
        assert_eq!(t.update(i32::MAX - 1), 0);
        assert_eq!(t.position(), 100);
        assert_eq!(t.update(i32::MAX), 1);
        // MAX + 3 wraps to MIN + 2: a step of +3.
        assert_eq!(t.update(i32::MIN + 2), 3);
        assert_eq!(t.position(), 104);
        assert_eq!(t.update(i32::MAX - 4), -7);
        assert_eq!(t.position(), 97);
    }
}
