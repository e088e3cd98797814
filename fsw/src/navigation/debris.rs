//! The debris track: probe GNSS fixes relayed over the link (§5.2), carried from their epoch
//! to the present (the link latency, 200 ms in DESIGN §8) and propagated between fixes by
//! gravity plus the tether pull.
//!
//! The tether pull is taken equal to the AVUM's sensed acceleration: towed, both bodies share
//! the system acceleration `F / (m1 + m2)` (§5.3: 0.2 m/s^2 nominal), the pendulum and axial
//! oscillations aside. Left out, it would put a sawtooth of 0.24 m/s into the relative
//! velocity between 1 Hz fixes, 0.24 mrad/s on the tether angle rate the paper's law feeds
//! back (§5.2); with it the error is the oscillating part of the tension alone.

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

    /// Propagates the track by `dt_s` with the non-gravitational increment `dv_eci_mps`
    /// (the AVUM's sensed increment of the cycle); a gravity failure drops the track.
    pub fn propagate(&mut self, dt_s: f64, dv_eci_mps: &Vec3) {
        if !self.valid {
            return;
        }
        match gravity::step(
            &v3(&self.pos_eci_m),
            &v3(&self.vel_eci_mps),
            dv_eci_mps,
            dt_s,
        ) {
            Ok((r, v)) => {
                self.pos_eci_m = arr3(&r);
                self.vel_eci_mps = arr3(&v);
            }
            Err(_) => self.valid = false,
        }
    }

    /// Resets the track to `fix` carried to `t_now_s` under gravity and the sensed
    /// acceleration `accel_eci_mps2` (the AVUM's, latest cycle). Returns whether it was used.
    pub fn accept_fix(&mut self, fix: &GnssFix, t_now_s: f64, accel_eci_mps2: &Vec3) -> bool {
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
            match gravity::step(&r, &v, &(accel_eci_mps2 * h), h) {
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
        let a0 = Vec3::zeros();
        assert!(!d.accept_fix(&fix, 13.0, &a0));
        assert!(!d.accept_fix(&fix, 9.0, &a0));
        assert!(d.accept_fix(&fix, 10.2, &a0));
        // 0.2 s along the velocity.
        assert!((d.pos_eci_m[1] - 1500.0).abs() < 1.0);
    }

    #[test]
    fn latency_is_compensated_with_the_towing_acceleration() {
        // The fix is 0.2 s old; the towed system accelerates at 0.24 m/s^2 along -y.
        let fix = GnssFix {
            t_fix_s: 10.0,
            pos_eci_m: [7.0e6, 0.0, 0.0],
            vel_eci_mps: [0.0, 7.5e3, 0.0],
        };
        let accel = Vec3::new(0.0, -0.24, 0.0);
        let (mut with, mut without) = (DebrisTrack::new(), DebrisTrack::new());
        assert!(with.accept_fix(&fix, 10.2, &accel));
        assert!(without.accept_fix(&fix, 10.2, &Vec3::zeros()));
        let dv = with.vel_eci_mps[1] - without.vel_eci_mps[1];
        let dr = with.pos_eci_m[1] - without.pos_eci_m[1];
        assert!((dv + 0.048).abs() < 1e-9, "{dv}");
        assert!((dr + 0.5 * 0.24 * 0.04).abs() < 1e-6, "{dr}");
        // And between fixes, one 20 ms cycle.
        with.propagate(0.02, &(accel * 0.02));
        without.propagate(0.02, &Vec3::zeros());
        let dv = with.vel_eci_mps[1] - without.vel_eci_mps[1];
        assert!((dv + 0.048 + 0.0048).abs() < 1e-9, "{dv}");
    }
}
