//! Discrete friction/stop mode of each mechanical axis.

/// Mode of one axis. Coulomb friction is a mode, not `sgn(v)`: while sliding, the friction
/// direction is fixed until the velocity reaches zero (an event), so there is no chattering; at
/// zero velocity the axis is held (stuck or on a stop) until the other torques exceed the
/// friction level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisMode {
    /// Moving with `sign(v) = +1` (friction −C).
    SlidingPos,
    /// Moving with `sign(v) = −1` (friction +C).
    SlidingNeg,
    /// At rest inside the range, held by stiction.
    Stuck,
    /// At rest on the lower stop.
    AtLowerStop,
    /// At rest on the upper stop.
    AtUpperStop,
}

impl AxisMode {
    /// Direction of motion while sliding.
    pub fn sliding_sign(self) -> Option<f64> {
        match self {
            Self::SlidingPos => Some(1.0),
            Self::SlidingNeg => Some(-1.0),
            _ => None,
        }
    }

    /// Integer code for state serialization: Stuck 0, SlidingPos 1, SlidingNeg −1,
    /// AtLowerStop 2, AtUpperStop 3.
    pub fn code(self) -> i32 {
        match self {
            Self::Stuck => 0,
            Self::SlidingPos => 1,
            Self::SlidingNeg => -1,
            Self::AtLowerStop => 2,
            Self::AtUpperStop => 3,
        }
    }

    /// Inverse of [`AxisMode::code`].
    pub fn from_code(code: i32) -> Option<Self> {
        Some(match code {
            0 => Self::Stuck,
            1 => Self::SlidingPos,
            -1 => Self::SlidingNeg,
            2 => Self::AtLowerStop,
            3 => Self::AtUpperStop,
            _ => return None,
        })
    }
}

/// Modes of both axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modes {
    /// Elevation axis.
    pub psi: AxisMode,
    /// Azimuth axis.
    pub phi: AxisMode,
}
