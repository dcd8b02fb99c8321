//! The end-stop state machine of one axis (MODEL.md section 6).
//!
//! Impacts are plastic and instantaneous. An axis in a stop keeps its position at the limit
//! and zero velocity; it leaves when the generalised force on it points away from the stop.
//! The coupled-arm parts of the rules (momentum transfer, constraint forces) are in
//! [`crate::arm`].

/// The discrete mode of an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Held at its lower limit.
    StopLeft,
    /// Free.
    #[default]
    Normal,
    /// Held at its upper limit.
    StopRight,
}

impl Mode {
    /// −1 StopLeft, 0 Normal, 1 StopRight (the `mode` columns of `run.csv`).
    pub fn as_f64(self) -> f64 {
        match self {
            Mode::StopLeft => -1.0,
            Mode::Normal => 0.0,
            Mode::StopRight => 1.0,
        }
    }

    /// True in either stop.
    #[inline(always)]
    pub fn is_held(self) -> bool {
        self != Mode::Normal
    }

    /// The mode after the exit test at the start of a step, given the generalised force
    /// `f` on the axis (N or N m): StopLeft leaves when `f > 0`, StopRight when `f < 0`.
    #[inline]
    pub fn after_exit_test(self, f: f64) -> Mode {
        match self {
            Mode::StopLeft if f > 0.0 => Mode::Normal,
            Mode::StopRight if f < 0.0 => Mode::Normal,
            m => m,
        }
    }
}

/// Stop entry after a step: a free axis at or beyond a limit is put on the limit and
/// enters the stop. Returns the new mode and whether the axis has just entered it. The
/// caller zeroes the velocity (for the arm, through [`crate::arm::Arm::impact`]).
#[inline]
pub fn enter(mode: Mode, pos: &mut f64, lo: f64, hi: f64) -> (Mode, bool) {
    if mode != Mode::Normal {
        return (mode, false);
    }
    if *pos <= lo {
        *pos = lo;
        (Mode::StopLeft, true)
    } else if *pos >= hi {
        *pos = hi;
        (Mode::StopRight, true)
    } else {
        (Mode::Normal, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_is_left_only_when_the_force_points_away() {
        assert_eq!(Mode::StopLeft.after_exit_test(-1.0), Mode::StopLeft);
        assert_eq!(Mode::StopLeft.after_exit_test(0.0), Mode::StopLeft);
        assert_eq!(Mode::StopLeft.after_exit_test(1.0), Mode::Normal);
        assert_eq!(Mode::StopRight.after_exit_test(1.0), Mode::StopRight);
        assert_eq!(Mode::StopRight.after_exit_test(-1.0), Mode::Normal);
        assert_eq!(Mode::Normal.after_exit_test(5.0), Mode::Normal);
    }

    #[test]
    fn entry_clamps_to_the_limit() {
        let mut x = -0.01;
        assert_eq!(enter(Mode::Normal, &mut x, 0.0, 1.0), (Mode::StopLeft, true));
        assert_eq!(x, 0.0);
        let mut x = 1.0;
        assert_eq!(enter(Mode::Normal, &mut x, 0.0, 1.0), (Mode::StopRight, true));
        let mut x = 0.5;
        assert_eq!(enter(Mode::Normal, &mut x, 0.0, 1.0), (Mode::Normal, false));
        let mut x = 1.0;
        assert_eq!(enter(Mode::StopRight, &mut x, 0.0, 1.0), (Mode::StopRight, false));
    }
}
