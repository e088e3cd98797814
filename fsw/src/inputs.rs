//! Input acceptance (DESIGN §3, §6): what the flight program uses in one minor cycle.
//!
//! A fresh frame is used if every float is finite, its time and cycle are newer than the last
//! good frame's, its time is within `max_stale_cycles + 1` minor cycles of the time the inputs
//! have been held to, and (for the IRS part) the IRS reports valid with a unit quaternion.
//! Otherwise the frame counts as rejected. Held cycles do not raise the bar a frame must clear:
//! in real time a late, lost or duplicated frame, or a stall of either process, may leave the
//! held cycle ahead of the bench's next frame, and that frame is still taken (the inputs
//! resynchronize on it, time and cycle its own), so nothing stays rejected after a hiccup. When the frame is missing or rejected, or its IRS part unusable, the last good IRS
//! sample and equipment status are held (time advanced by one minor cycle, cycle index by one)
//! for up to `max_stale_cycles` cycles; after that the inputs are *lost* and the flight
//! manager goes Safe (engine off; RACS rate damping once rates return). GNSS and probe fixes
//! are never held: they are one-shot measurements.

use interfaces::finite::AllFinite;
use interfaces::{EquipmentStatus, GnssFix, SensorFrame};

use crate::math::{Quat, Vec3, quat_from_wire, v3};
use crate::ports::SensorInput;

/// Minor cycle assumed before a parameter table is loaded (DESIGN §2), s.
pub const DEFAULT_MINOR_CYCLE_S: f64 = 0.02;
/// Hold allowance before arming: nothing is flown, so any gap is accepted.
pub const UNARMED_MAX_STALE_CYCLES: u32 = 1_000_000;

/// A usable IRS sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrsData {
    /// Attitude, body to ECI.
    pub q_eci_from_body: Quat,
    /// Body rates, rad/s.
    pub rate_body_rad_s: Vec3,
    /// Sensed increment of the cycle, body axes, m/s.
    pub dv_body_mps: Vec3,
}

/// The inputs of one minor cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleInput {
    /// Minor cycle index.
    pub cycle: u32,
    /// Sim time, s.
    pub t_s: f64,
    /// Time since the previous cycle, s (0 before the first good frame).
    pub dt_s: f64,
    /// IRS sample, fresh or held; `None` when lost or never received.
    pub irs: Option<IrsData>,
    /// The IRS sample is this cycle's and valid.
    pub irs_fresh: bool,
    /// AVUM GNSS fix of this cycle.
    pub gnss: Option<GnssFix>,
    /// Probe fix of this cycle.
    pub probe: Option<GnssFix>,
    /// Equipment status, fresh or held.
    pub equipment: EquipmentStatus,
    /// This cycle's frame was missing or rejected.
    pub stale: bool,
    /// Inputs are being held from an earlier cycle.
    pub held: bool,
    /// Held beyond `max_stale_cycles`.
    pub lost: bool,
}

/// Input acceptance state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputMonitor {
    has_time: bool,
    /// Time and cycle of the last cycle's inputs, fresh or held.
    last_t_s: f64,
    last_cycle: u32,
    /// Time and cycle of the last good frame.
    good_t_s: f64,
    good_cycle: u32,
    cycles_seen: u32,
    last_irs: Option<IrsData>,
    last_equipment: EquipmentStatus,
    held_cycles: u32,
    frames_rejected: u32,
}

impl Default for InputMonitor {
    fn default() -> Self {
        Self::new()
    }
}

const NO_EQUIPMENT: EquipmentStatus = EquipmentStatus {
    engine_on: false,
    engine_thrust_fraction: 0.0,
    tvc_meas_rad: [0.0; 2],
    tether_cut: false,
};

impl InputMonitor {
    /// Nothing received yet.
    pub const fn new() -> Self {
        Self {
            has_time: false,
            last_t_s: 0.0,
            last_cycle: 0,
            good_t_s: 0.0,
            good_cycle: 0,
            cycles_seen: 0,
            last_irs: None,
            last_equipment: NO_EQUIPMENT,
            held_cycles: 0,
            frames_rejected: 0,
        }
    }

    /// Missing and rejected frames so far.
    pub fn frames_rejected(&self) -> u32 {
        self.frames_rejected
    }

    fn usable(&self, f: &SensorFrame, minor_cycle_s: f64, max_stale: u32) -> bool {
        if !f.all_finite() {
            return false;
        }
        if !self.has_time {
            return true;
        }
        let max_gap = (f64::from(max_stale) + 1.5) * minor_cycle_s;
        // Newer than the last good frame (a repeat or an older frame is refused), and near the
        // held time on either side (a frame from far ahead or behind is implausible).
        let newer = f.cycle > self.good_cycle && f.t_s > self.good_t_s;
        newer && (f.t_s - self.last_t_s).abs() <= max_gap
    }

    /// The inputs of this cycle from what the port delivered.
    pub fn accept(
        &mut self,
        input: &SensorInput,
        minor_cycle_s: f64,
        max_stale: u32,
    ) -> CycleInput {
        self.cycles_seen = self.cycles_seen.wrapping_add(1);
        let fresh = match input {
            SensorInput::Fresh(f) if self.usable(f, minor_cycle_s, max_stale) => Some(f),
            _ => None,
        };
        let (cycle, t_s, dt_s) = match (fresh, self.has_time) {
            // Held cycles may have run ahead of this frame: no time passed since then.
            (Some(f), true) => (f.cycle, f.t_s, (f.t_s - self.last_t_s).max(0.0)),
            (Some(f), false) => (f.cycle, f.t_s, 0.0),
            (None, true) => (
                self.last_cycle.wrapping_add(1),
                self.last_t_s + minor_cycle_s,
                minor_cycle_s,
            ),
            (None, false) => (self.cycles_seen.wrapping_sub(1), 0.0, 0.0),
        };
        let mut out = CycleInput {
            cycle,
            t_s,
            dt_s,
            irs: None,
            irs_fresh: false,
            gnss: None,
            probe: None,
            equipment: self.last_equipment,
            stale: fresh.is_none(),
            held: false,
            lost: false,
        };
        if let Some(f) = fresh {
            self.has_time = true;
            self.last_t_s = f.t_s;
            self.last_cycle = f.cycle;
            self.good_t_s = f.t_s;
            self.good_cycle = f.cycle;
            self.last_equipment = f.equipment;
            out.equipment = f.equipment;
            out.gnss = f.gnss;
            out.probe = f.probe;
            let q = if f.irs.valid {
                quat_from_wire(&f.irs.q_eci_from_body)
            } else {
                None
            };
            if let Some(q) = q {
                let irs = IrsData {
                    q_eci_from_body: q,
                    rate_body_rad_s: v3(&f.irs.rate_body_rad_s),
                    dv_body_mps: v3(&f.irs.dv_body_mps),
                };
                self.last_irs = Some(irs);
                self.held_cycles = 0;
                out.irs = Some(irs);
                out.irs_fresh = true;
                return out;
            }
        } else {
            self.frames_rejected = self.frames_rejected.saturating_add(1);
            if self.has_time {
                self.last_t_s = t_s;
                self.last_cycle = cycle;
            }
        }
        // No usable IRS sample this cycle: hold the last one, for a while.
        self.held_cycles = self.held_cycles.saturating_add(1);
        out.lost = self.held_cycles > max_stale;
        out.held = !out.lost && self.last_irs.is_some();
        out.irs = if out.lost { None } else { self.last_irs };
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(k: u32) -> SensorFrame {
        let mut f = SensorFrame {
            cycle: k,
            t_s: f64::from(k) * 0.02,
            ..Default::default()
        };
        f.irs.valid = true;
        f.irs.q_eci_from_body = [1.0, 0.0, 0.0, 0.0];
        f.irs.dv_body_mps = [0.01, 0.0, 0.0];
        f
    }

    #[test]
    fn holds_then_loses() {
        let mut m = InputMonitor::new();
        let a = m.accept(&SensorInput::Fresh(frame(10)), 0.02, 3);
        assert!(a.irs_fresh && !a.held && a.dt_s == 0.0);
        for k in 1..=3 {
            let c = m.accept(&SensorInput::Missing, 0.02, 3);
            assert!(c.held && !c.lost && c.stale);
            assert_eq!(c.cycle, 10 + k);
            assert!(c.irs.is_some());
        }
        let c = m.accept(&SensorInput::Rejected, 0.02, 3);
        assert!(c.lost && !c.held && c.irs.is_none());
        assert_eq!(m.frames_rejected(), 4);
        // Too long a gap: the frame is refused too.
        let c = m.accept(&SensorInput::Fresh(frame(40)), 0.02, 3);
        assert!(c.stale);
        // Back with the next expected frame.
        let c = m.accept(&SensorInput::Fresh(frame(16)), 0.02, 3);
        assert!(c.irs_fresh && !c.lost && (c.dt_s - 0.02).abs() < 1e-12);
    }

    /// The hiccup of issue 14: one held cycle too many (the fsw woke before the bench's late
    /// frame, or ran a cycle the bench did not) put the held cycle on the number of the bench's
    /// next frame, and every later frame was refused as a repeat until the inputs were lost.
    #[test]
    fn a_held_cycle_ahead_of_the_bench_does_not_reject_its_later_frames() {
        let mut m = InputMonitor::new();
        for k in 0..=10 {
            assert!(m.accept(&SensorInput::Fresh(frame(k)), 0.02, 25).irs_fresh);
        }
        // Two cycles without a frame: held to cycle 12.
        for _ in 0..2 {
            assert!(m.accept(&SensorInput::Missing, 0.02, 25).held);
        }
        // The bench's frames 11, 12 (late), then 13 onwards: taken, on their own time.
        for k in 11..200 {
            let c = m.accept(&SensorInput::Fresh(frame(k)), 0.02, 25);
            assert!(c.irs_fresh && !c.stale && !c.lost, "frame {k}");
            assert_eq!(c.cycle, k);
            assert!(c.dt_s >= 0.0);
        }
        assert_eq!(m.frames_rejected(), 2);
        // A duplicate and an older frame are still refused, and cost only their cycle.
        assert!(m.accept(&SensorInput::Fresh(frame(199)), 0.02, 25).stale);
        assert!(m.accept(&SensorInput::Fresh(frame(150)), 0.02, 25).stale);
        assert!(
            m.accept(&SensorInput::Fresh(frame(201)), 0.02, 25)
                .irs_fresh
        );
        // A stall of 10 cycles (200 ms): the next frame is taken.
        let c = m.accept(&SensorInput::Fresh(frame(211)), 0.02, 25);
        assert!(c.irs_fresh && (c.dt_s - 0.2).abs() < 1e-9);
        assert_eq!(m.frames_rejected(), 4);
    }

    #[test]
    fn non_finite_and_repeated_frames_are_rejected() {
        let mut m = InputMonitor::new();
        m.accept(&SensorInput::Fresh(frame(1)), 0.02, 3);
        let mut bad = frame(2);
        bad.irs.rate_body_rad_s[1] = f64::NAN;
        assert!(m.accept(&SensorInput::Fresh(bad), 0.02, 3).stale);
        // Cycle 2 is now the held cycle; a good frame of cycle 2 (late) is newer than the last
        // good frame and is taken, no time having passed; a repeat of it is refused.
        let c = m.accept(&SensorInput::Fresh(frame(2)), 0.02, 3);
        assert!(c.irs_fresh && c.cycle == 2 && c.dt_s == 0.0);
        assert!(m.accept(&SensorInput::Fresh(frame(2)), 0.02, 3).stale);
        assert!(!m.accept(&SensorInput::Fresh(frame(4)), 0.02, 3).stale);
        let mut invalid = frame(5);
        invalid.irs.valid = false;
        let c = m.accept(&SensorInput::Fresh(invalid), 0.02, 3);
        assert!(!c.stale && !c.irs_fresh && c.held);
    }
}
