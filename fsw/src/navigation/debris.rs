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
use crate::math::{Vec3, arr3, finite3, v3};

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

/// Gain of the smoother of the debris' velocity relative to the AVUM (alpha of an alpha-beta
/// filter per ECI axis, one update per accepted probe fix; beta = alpha^2 / (2 - alpha), the
/// critically damped choice). 0.02 passes 0.12 of the fix's velocity noise (0.05 m/s 1-sigma
/// per axis in DESIGN §8: 0.006 m/s, 0.25 km at the impact, against 2 km for one fix). The
/// relative increments the IRS sees and the gravity gradient over the line are added between
/// fixes ([`RelativeVelocity::add`]); the rate term follows what is left (the turn of the line
/// with the orbit, 1e-3 m/s^2 in ECI, the slow errors of the thrust and mass estimates)
/// without lag.
pub const REL_VEL_ALPHA: f64 = 0.02;
/// A gap between accepted probe fixes longer than this restarts the smoother, s.
pub const REL_VEL_MAX_GAP_S: f64 = 5.0;

/// The debris' velocity relative to the AVUM, smoothed, ECI: what the debris' IIP is
/// computed from while towed (§5.4), one probe fix's velocity noise being worth about 2 km
/// at the impact. Between fixes it follows the relative increment the IRS sees
/// ([`Self::add`]: the tether's axial oscillation, 0.015 m/s at 1.3 rad/s nominally, which the
/// probe's 1 Hz fixes alias and a smoother alone would remove from the relative velocity
/// while the AVUM's navigated velocity keeps its share). Not used by control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeVelocity {
    /// Relative velocity, ECI, m/s.
    pub vel_eci_mps: [f64; 3],
    /// Its rate, m/s^2.
    pub rate_eci_mps2: [f64; 3],
    /// Time of the last update, s (minus infinity: no estimate).
    pub t_s: f64,
}

impl Default for RelativeVelocity {
    fn default() -> Self {
        Self::new()
    }
}

impl RelativeVelocity {
    /// No estimate.
    pub const fn new() -> Self {
        Self {
            vel_eci_mps: [0.0; 3],
            rate_eci_mps2: [0.0; 3],
            t_s: f64::NEG_INFINITY,
        }
    }

    /// Adds a relative increment `dv` (ECI, m/s) known from the IRS.
    pub fn add(&mut self, dv: &Vec3) {
        if self.t_s.is_finite() {
            for (x, d) in self.vel_eci_mps.iter_mut().zip(dv.iter()) {
                *x += d;
            }
        }
    }

    /// Updates with a measured relative velocity (ECI) at `t_s`.
    pub fn update(&mut self, rel_eci_mps: &Vec3, t_s: f64) {
        let dt = t_s - self.t_s;
        if !(dt > 0.0 && dt <= REL_VEL_MAX_GAP_S) {
            let finite = finite3(rel_eci_mps);
            *self = Self {
                vel_eci_mps: arr3(rel_eci_mps),
                rate_eci_mps2: [0.0; 3],
                t_s: if finite { t_s } else { f64::NEG_INFINITY },
            };
            return;
        }
        let a = REL_VEL_ALPHA;
        let b_per_dt = a * a / (2.0 - a) / dt;
        for ((x, r), m) in self
            .vel_eci_mps
            .iter_mut()
            .zip(self.rate_eci_mps2.iter_mut())
            .zip(rel_eci_mps.iter())
        {
            let predicted = *x + *r * dt;
            let residual = m - predicted;
            *x = predicted + a * residual;
            *r += b_per_dt * residual;
        }
        let finite = finite3(&v3(&self.vel_eci_mps)) && finite3(&v3(&self.rate_eci_mps2));
        self.t_s = if finite { t_s } else { f64::NEG_INFINITY };
    }

    /// The estimate at `t_s` (ECI), if there is one not older than [`REL_VEL_MAX_GAP_S`].
    pub fn at(&self, t_s: f64) -> Option<Vec3> {
        let dt = t_s - self.t_s;
        if !(0.0..=REL_VEL_MAX_GAP_S).contains(&dt) {
            return None;
        }
        Some(v3(&self.vel_eci_mps) + v3(&self.rate_eci_mps2) * dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_velocity_smoother_follows_a_drift_and_cuts_the_noise() {
        let mut s = RelativeVelocity::new();
        // A drift of 1.5 mm/s^2 on one axis, alternating +-0.05 m/s of noise.
        let mut worst = 0.0_f64;
        for k in 0..800 {
            let t = f64::from(k);
            let truth = -1.0 + 0.0015 * t;
            let noise = if k % 2 == 0 { 0.05 } else { -0.05 };
            s.update(&Vec3::new(truth + noise, 0.02, 0.0), t);
            if k > 500 {
                let e = s.at(t + 0.5).unwrap().x - (truth + 0.0015 * 0.5);
                worst = worst.max(e.abs());
            }
        }
        assert!(worst < 0.01, "{worst}");
        // A gap restarts it; too old an estimate is none.
        assert!(s.at(799.0 + REL_VEL_MAX_GAP_S + 1.0).is_none());
        s.update(&Vec3::new(3.0, 0.0, 0.0), 820.0);
        assert_eq!(s.at(820.0).unwrap().x, 3.0);
        s.add(&Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(s.at(820.0).unwrap().x, 3.5);
    }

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
