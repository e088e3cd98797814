//! The debris track: probe GNSS fixes relayed over the link (§5.2), carried from their epoch
//! to the present by gravity alone (issue 5 compensates the link latency with the tether pull)
//! and propagated by gravity between fixes.

use interfaces::GnssFix;

use crate::gravity;
use crate::math::{Vec3, arr3, v3};

/// Oldest probe fix accepted, s (link latency 200 ms in DESIGN §8, with margin).
pub const PROBE_FIX_MAX_AGE_S: f64 = 2.0;
/// Sub-step of the propagation of a fix to the present, s.
pub const PROBE_SUBSTEP_S: f64 = 0.1;
/// Bound of the sub-step loop (`PROBE_FIX_MAX_AGE_S / PROBE_SUBSTEP_S`, plus one).
const MAX_SUBSTEPS: u32 = 21;

/// Debris position and velocity, ECI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DebrisTrack {
    /// A fix has been accepted and the track is usable.
    pub valid: bool,
    /// Debris (probe antenna) position, ECI, m.
    pub pos_eci_m: [f64; 3],
    /// Debris velocity, ECI, m/s.
    pub vel_eci_mps: [f64; 3],
    /// Time of the last accepted fix's arrival, s.
    pub last_fix_t_s: f64,
}

impl DebrisTrack {
    /// No track.
    pub const fn new() -> Self {
        Self {
            valid: false,
            pos_eci_m: [0.0; 3],
            vel_eci_mps: [0.0; 3],
            last_fix_t_s: 0.0,
        }
    }

    /// Propagates the track by `dt_s`; a gravity failure drops the track.
    pub fn propagate(&mut self, dt_s: f64) {
        if !self.valid {
            return;
        }
        match gravity::step(
            &v3(&self.pos_eci_m),
            &v3(&self.vel_eci_mps),
            &Vec3::zeros(),
            dt_s,
        ) {
            Ok((r, v)) => {
                self.pos_eci_m = arr3(&r);
                self.vel_eci_mps = arr3(&v);
            }
            Err(_) => self.valid = false,
        }
    }

    /// Resets the track to `fix` carried to `t_now_s`. Returns whether the fix was used.
    pub fn accept_fix(&mut self, fix: &GnssFix, t_now_s: f64) -> bool {
        let age = t_now_s - fix.t_fix_s;
        if !(-1e-9..=PROBE_FIX_MAX_AGE_S).contains(&age) {
            return false;
        }
        let (mut r, mut v) = (v3(&fix.pos_eci_m), v3(&fix.vel_eci_mps));
        let mut t = fix.t_fix_s;
        for _ in 0..MAX_SUBSTEPS {
            let h = if t_now_s - t > PROBE_SUBSTEP_S {
                PROBE_SUBSTEP_S
            } else {
                t_now_s - t
            };
            if h <= 0.0 {
                break;
            }
            match gravity::step(&r, &v, &Vec3::zeros(), h) {
                Ok(s) => (r, v) = s,
                Err(_) => return false,
            }
            t += h;
        }
        self.valid = true;
        self.pos_eci_m = arr3(&r);
        self.vel_eci_mps = arr3(&v);
        self.last_fix_t_s = t_now_s;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn old_or_future_fixes_are_refused() {
        let mut d = DebrisTrack::new();
        let fix = GnssFix {
            t_fix_s: 10.0,
            pos_eci_m: [7.0e6, 0.0, 0.0],
            vel_eci_mps: [0.0, 7.5e3, 0.0],
        };
        assert!(!d.accept_fix(&fix, 13.0));
        assert!(!d.accept_fix(&fix, 9.0));
        assert!(d.accept_fix(&fix, 10.2));
        // 0.2 s along the velocity.
        assert!((d.pos_eci_m[1] - 1500.0).abs() < 1.0);
    }
}
