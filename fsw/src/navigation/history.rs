//! Sensed velocity increments of the last minor cycles, in ECI, so a GNSS fix measured in
//! the past (its latency, DESIGN §8) can be carried to the present with the thrust that acted
//! since (§4.2: IRS increments plus a gravity model). The increments are the navigation's:
//! less the accelerometer bias estimated when they were sensed (a later update of the
//! estimate changes a 100 ms latency's share by under 1e-5 m/s, not worth re-rotating).

use crate::gravity;
use crate::math::{Vec3, v3};

/// Increments kept: 32 minor cycles, 0.64 s at 20 ms, six times the 100 ms GNSS latency of
/// DESIGN §8. A fix older than the window is refused.
pub const DV_HISTORY_LEN: usize = 32;

/// The sensed increment of one minor cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Increment {
    /// Start of the interval, s.
    pub t_start_s: f64,
    /// End of the interval, s.
    pub t_end_s: f64,
    /// Sensed (non-gravitational) velocity increment over the interval, less the estimated
    /// accelerometer bias, ECI, m/s.
    pub dv_eci_mps: [f64; 3],
}

/// Why a past state could not be carried to the present.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HistoryError {
    /// The epoch lies before the oldest kept increment.
    TooOld,
    /// The epoch lies after the newest increment.
    InFuture,
    /// Gravity failed on the way.
    Gravity(gravity::GravityError),
}

/// A ring of the last [`DV_HISTORY_LEN`] increments.
#[derive(Debug, Clone, Copy)]
pub struct DvHistory {
    buf: [Increment; DV_HISTORY_LEN],
    next: usize,
    len: usize,
}

impl Default for DvHistory {
    fn default() -> Self {
        Self::new()
    }
}

const EMPTY: Increment = Increment {
    t_start_s: 0.0,
    t_end_s: 0.0,
    dv_eci_mps: [0.0; 3],
};

impl DvHistory {
    /// An empty history.
    pub const fn new() -> Self {
        Self {
            buf: [EMPTY; DV_HISTORY_LEN],
            next: 0,
            len: 0,
        }
    }

    /// Forgets every increment.
    pub fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
    }

    /// Appends the newest increment, dropping the oldest when full.
    pub fn push(&mut self, inc: Increment) {
        if let Some(slot) = self.buf.get_mut(self.next) {
            *slot = inc;
        }
        self.next = (self.next + 1) % DV_HISTORY_LEN;
        if self.len < DV_HISTORY_LEN {
            self.len += 1;
        }
    }

    /// The `i`-th increment, oldest first.
    fn get(&self, i: usize) -> Option<&Increment> {
        let idx = (self.next + DV_HISTORY_LEN - self.len + i) % DV_HISTORY_LEN;
        if i < self.len {
            self.buf.get(idx)
        } else {
            None
        }
    }

    /// The state `(r, v)` valid at `t_from_s` carried to the end of the newest increment with
    /// gravity and the sensed increments after `t_from_s` (pro rata for a partly covered one).
    pub fn propagate(
        &self,
        r: &Vec3,
        v: &Vec3,
        t_from_s: f64,
    ) -> Result<(Vec3, Vec3), HistoryError> {
        let first = self.get(0).ok_or(HistoryError::TooOld)?;
        let last = self
            .get(self.len.saturating_sub(1))
            .ok_or(HistoryError::TooOld)?;
        // A fix stamped at the very end of the newest cycle is current.
        if t_from_s > last.t_end_s + 1e-9 {
            return Err(HistoryError::InFuture);
        }
        if t_from_s < first.t_start_s - 1e-9 {
            return Err(HistoryError::TooOld);
        }
        let (mut r, mut v) = (*r, *v);
        for i in 0..self.len {
            let Some(inc) = self.get(i) else { break };
            if inc.t_end_s <= t_from_s {
                continue;
            }
            let a = if inc.t_start_s > t_from_s {
                inc.t_start_s
            } else {
                t_from_s
            };
            let span = inc.t_end_s - inc.t_start_s;
            let frac = if span > 0.0 {
                (inc.t_end_s - a) / span
            } else {
                0.0
            };
            let dv = v3(&inc.dv_eci_mps) * frac;
            (r, v) = gravity::step(&r, &v, &dv, inc.t_end_s - a).map_err(HistoryError::Gravity)?;
        }
        Ok((r, v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(dv: f64) -> DvHistory {
        let mut h = DvHistory::new();
        for k in 0..40 {
            let t = f64::from(k) * 0.02;
            h.push(Increment {
                t_start_s: t,
                t_end_s: t + 0.02,
                dv_eci_mps: [dv, 0.0, 0.0],
            });
        }
        h
    }

    #[test]
    fn keeps_the_last_entries() {
        let h = filled(0.0);
        assert_eq!(h.len, DV_HISTORY_LEN);
        assert!((h.get(0).unwrap().t_start_s - 8.0 * 0.02).abs() < 1e-12);
        assert!((h.get(DV_HISTORY_LEN - 1).unwrap().t_end_s - 0.8).abs() < 1e-12);
        assert!(h.get(DV_HISTORY_LEN).is_none());
    }

    #[test]
    fn adds_the_increments_since_the_epoch() {
        let h = filled(0.01);
        let r = Vec3::new(7.0e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.5e3, 0.0);
        // From mid-cycle at 0.71 s to 0.8 s: 4.5 increments.
        let (_, v1) = h.propagate(&r, &v, 0.71).unwrap();
        let (_, v0) = filled(0.0).propagate(&r, &v, 0.71).unwrap();
        assert!(((v1 - v0).x - 0.045).abs() < 1e-9);
        assert_eq!(h.propagate(&r, &v, 0.1), Err(HistoryError::TooOld));
        assert_eq!(h.propagate(&r, &v, 0.9), Err(HistoryError::InFuture));
        assert_eq!(
            DvHistory::new().propagate(&r, &v, 0.0),
            Err(HistoryError::TooOld)
        );
    }
}
