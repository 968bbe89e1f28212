//! State-event detection and location shared by both integrators.
//!
//! Crossing rule: relative to its value `z0` at the step start, an indicator crosses when it goes
//! from `z0 > 0` to `z <= 0` or from `z0 < 0` to `z >= 0`. An indicator that is exactly zero at the
//! step start (one the handler has just re-initialised: a velocity set to 0, a height clamped to 0;
//! or one whose located root evaluated to exactly 0.0) has no side yet. It takes the side of its
//! value at a probe point `PROBE_FRACTION` into the step, and crossings are searched from there, so
//! it neither re-triggers at once nor misses a return through zero later in the same step (a
//! bouncing ball whose whole next flight fits in one long adaptive step).

/// Where a zero-start indicator's side is probed, as a fraction of the step: late enough to be
/// above rounding noise for an indicator growing quadratically from rest, early enough that a
/// return through zero before it is negligible.
const PROBE_FRACTION: f64 = 1e-3;

/// Stop after this many events without time advancing beyond the event tolerance.
pub const MAX_EVENTS_AT_SAME_TIME: usize = 100;

/// Upper bound on root-finding iterations (bisection alone needs ~45 to reach 1e-12 relative).
const MAX_LOCATE_ITERATIONS: usize = 200;

/// Whether one indicator crossed zero between the step start (`z0`) and `z`.
#[inline]
pub(crate) fn crossed(z0: f64, z: f64) -> bool {
    if z0 > 0.0 {
        z <= 0.0
    } else if z0 < 0.0 {
        z >= 0.0
    } else {
        false
    }
}

/// Whether any indicator crossed.
pub(crate) fn any_crossed(z0: &[f64], z: &[f64]) -> bool {
    z0.iter().zip(z).any(|(&a, &b)| crossed(a, b))
}

/// Event-location tolerance in time for a step of length `h` starting at `t`: relative to `h`,
/// but never below a few ulps of `t` (finer is not representable).
pub(crate) fn time_tolerance(t: f64, h: f64) -> f64 {
    (1e-12 * h.abs()).max(4.0 * f64::EPSILON * t.abs())
}

/// Scratch vectors for [`locate`], allocated once per integrator.
#[derive(Debug, Clone, Default)]
pub(crate) struct LocateScratch {
    pub z0: Vec<f64>,
    pub z1: Vec<f64>,
    zlo: Vec<f64>,
    zhi: Vec<f64>,
    zmid: Vec<f64>,
}

impl LocateScratch {
    pub fn resize(&mut self, n: usize) {
        for v in [
            &mut self.z0,
            &mut self.z1,
            &mut self.zlo,
            &mut self.zhi,
            &mut self.zmid,
        ] {
            v.resize(n, 0.0);
        }
    }

    /// Whether [`Self::search`] has anything to do (a crossing at the end, or a zero-start
    /// indicator to probe); lets the caller skip preparing its interpolant.
    pub fn needs_search(&self) -> bool {
        self.z0.contains(&0.0) || any_crossed(&self.z0, &self.z1)
    }

    /// Searches the step of length `w` for a state event, given `z0` (at the step start) and
    /// `z1` (at the end). `eval(θ, z)` writes the indicators at offset θ. Returns the offset of
    /// the earliest crossing, to within `tol`, or `None`. If zero-start indicators needed a probe,
    /// `z0` afterwards holds the probe values (the caller replaces it by `z1` anyway).
    pub fn search<E>(
        &mut self,
        w: f64,
        tol: f64,
        mut eval: impl FnMut(f64, &mut [f64]) -> Result<(), E>,
    ) -> Result<Option<f64>, E> {
        let mut lo = 0.0;
        if self.z0.contains(&0.0) {
            let probe = PROBE_FRACTION * w;
            eval(probe, &mut self.zmid)?;
            if any_crossed(&self.z0, &self.zmid) {
                self.z1.copy_from_slice(&self.zmid);
                return self.locate(0.0, probe, tol, eval).map(Some);
            }
            // Nothing crossed before the probe: its values are a valid reference for the rest.
            self.z0.copy_from_slice(&self.zmid);
            lo = probe;
        }
        if any_crossed(&self.z0, &self.z1) {
            self.locate(lo, w, tol, eval).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Finds the earliest offset `θ ∈ (lo, hi]` at which some indicator has crossed relative to
    /// `z0` (the values at `lo`), to within `tol`, given `z1` (at `hi`, known to have crossed).
    /// Returns the right end of the final bracket, so the state there is already past the event.
    ///
    /// Illinois (modified regula falsi) on the earliest linear-interpolation root of the crossed
    /// indicators, with a bisection every fourth iteration as a safeguard against slow brackets.
    fn locate<E>(
        &mut self,
        lo: f64,
        hi: f64,
        tol: f64,
        mut eval: impl FnMut(f64, &mut [f64]) -> Result<(), E>,
    ) -> Result<f64, E> {
        let (mut lo, mut hi) = (lo, hi);
        self.zlo.copy_from_slice(&self.z0);
        self.zhi.copy_from_slice(&self.z1);
        let (mut scale_lo, mut scale_hi) = (1.0_f64, 1.0_f64);
        // Which end was replaced last: +1 hi, -1 lo, 0 none.
        let mut last_moved = 0_i8;
        for iter in 0..MAX_LOCATE_ITERATIONS {
            if hi - lo <= tol {
                break;
            }
            let mut cand = f64::INFINITY;
            for ((&z0, &a), &b) in self.z0.iter().zip(&self.zlo).zip(&self.zhi) {
                if crossed(z0, b) {
                    let (a, b) = (a * scale_lo, b * scale_hi);
                    let denom = a - b;
                    let c = if denom != 0.0 && a * b <= 0.0 {
                        lo + (hi - lo) * (a / denom)
                    } else {
                        0.5 * (lo + hi)
                    };
                    cand = cand.min(c);
                }
            }
            if iter % 4 == 3 || !(cand > lo && cand < hi) {
                cand = 0.5 * (lo + hi);
                if !(cand > lo && cand < hi) {
                    break; // bracket is down to adjacent floats
                }
            }
            eval(cand, &mut self.zmid)?;
            if any_crossed(&self.z0, &self.zmid) {
                hi = cand;
                self.zhi.copy_from_slice(&self.zmid);
                scale_hi = 1.0;
                if last_moved == 1 {
                    scale_lo *= 0.5;
                }
                last_moved = 1;
            } else {
                lo = cand;
                self.zlo.copy_from_slice(&self.zmid);
                scale_lo = 1.0;
                if last_moved == -1 {
                    scale_hi *= 0.5;
                }
                last_moved = -1;
            }
        }
        Ok(hi)
    }
}

/// Counts consecutive events at (numerically) the same time to break mode cycles.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EventGuard {
    last_t: f64,
    count: usize,
}

impl Default for EventGuard {
    fn default() -> Self {
        Self {
            last_t: f64::NEG_INFINITY,
            count: 0,
        }
    }
}

impl EventGuard {
    /// Records an event at `t`; `Err(count)` once too many happened within `tol` of each other.
    pub fn record(&mut self, t: f64, tol: f64) -> Result<(), usize> {
        if (t - self.last_t).abs() <= tol {
            self.count += 1;
        } else {
            self.count = 1;
        }
        self.last_t = t;
        if self.count > MAX_EVENTS_AT_SAME_TIME {
            Err(self.count)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_rule_matches_documented_semantics() {
        assert!(crossed(1.0, 0.0));
        assert!(crossed(1.0, -1.0));
        assert!(!crossed(1.0, 1e-300));
        assert!(crossed(-1.0, 0.0));
        assert!(!crossed(-1.0, -1e-300));
        assert!(!crossed(0.0, 0.0));
        assert!(!crossed(0.0, 1.0));
        assert!(!crossed(0.0, -1.0));
    }

    #[test]
    fn locate_finds_earliest_of_two_roots() {
        // z_a = 0.7 - θ, z_b = (θ - 0.3)^3 * -1 + small: roots at 0.7 and 0.3; earliest is 0.3.
        let mut s = LocateScratch::default();
        s.resize(2);
        let f = |th: f64, z: &mut [f64]| -> Result<(), ()> {
            z[0] = 0.7 - th;
            z[1] = -(th - 0.3).powi(3);
            Ok(())
        };
        let f0 = f;
        f0(0.0, &mut s.z0).unwrap();
        f0(1.0, &mut s.z1).unwrap();
        let th = s.search(1.0, 1e-13, f).unwrap().unwrap();
        // The cubic is flat at its root: |θ - 0.3| is bounded by the cube root of the z resolution
        // only if the locator stalls; the bracket guarantees 1e-13 here.
        assert!((th - 0.3).abs() <= 2e-13, "θ = {th}");
        assert!(th >= 0.3);
    }

    #[test]
    fn zero_start_indicator_gets_its_side_from_the_probe() {
        // z = θ (1 - θ)·4 - 0.5·θ: starts at 0, rises, returns through 0 at θ = 0.875.
        let mut s = LocateScratch::default();
        s.resize(1);
        let f = |th: f64, z: &mut [f64]| -> Result<(), ()> {
            z[0] = 4.0 * th * (1.0 - th) - 0.5 * th;
            Ok(())
        };
        let f0 = f;
        f0(0.0, &mut s.z0).unwrap();
        f0(1.0, &mut s.z1).unwrap();
        let th = s
            .search(1.0, 1e-13, f)
            .unwrap()
            .expect("return through zero is an event");
        assert!((th - 0.875).abs() <= 2e-13, "θ = {th}");
        // Leaving zero without coming back is no event.
        s.z0[0] = 0.0;
        s.z1[0] = 1.0;
        assert_eq!(
            s.search(1.0, 1e-13, |th, z: &mut [f64]| -> Result<(), ()> {
                z[0] = th;
                Ok(())
            }),
            Ok(None)
        );
    }

    #[test]
    fn guard_trips_after_limit() {
        let mut g = EventGuard::default();
        for _ in 0..MAX_EVENTS_AT_SAME_TIME {
            g.record(1.0, 1e-12).unwrap();
        }
        assert_eq!(g.record(1.0, 1e-12), Err(MAX_EVENTS_AT_SAME_TIME + 1));
        assert!(g.record(2.0, 1e-12).is_ok());
    }
}
