//! The rate-group table: what runs in which minor cycle (DESIGN §2, STYLE 6).
//!
//! Nothing else in the core decides when a task runs. Every minor cycle runs, in order:
//! input acceptance, navigation, flight-management event checks, control, commands and
//! telemetry. Every `guidance_divider`-th cycle (64 at 20 ms, the 1.28 s guidance cycle of
//! §4.3), counted on the sensor frame's cycle index, guidance runs between navigation and the
//! flight manager. The flight manager's event checks (thrust confirmation, the cut-off
//! condition, timers) run at the minor rate so a transition is executed at the right minor
//! cycle rather than rounded to the next guidance cycle (DESIGN §2).
//!
//! A guidance cycle is spread over two minor cycles so that no minor cycle carries more than
//! one ballistic arc (about a million soft-double instructions on the Cortex-M4F, firmware/README.md):
//! the boost law and the AVUM's IIP on the guidance cycle, the debris' IIP and the cut-off
//! prediction on the minor cycle after it. The cut-off cycle adds the AVUM's IIP at the
//! cut-off instant (and the debris' on the cycle after): once per flight, a cut-off that falls
//! on a debris-stage cycle runs two arcs (firmware/README.md). Both cut-off tasks are
//! scheduled here too: the cut-off's flight-management step reports the end of the boost
//! ([`Schedule::boost_ended`]), which says whether the AVUM's IIP is recomputed on the cut-off
//! cycle and marks the debris' for the next minor cycle ([`CycleTasks::debris_refresh`]).
//!
//! Input acceptance, navigation, flight management, control, commands and telemetry run on
//! every minor cycle: [`CycleTasks`] carries only the tasks that do not.
//!
//! | task | rate | module | inputs -> outputs (units, frames) |
//! | --- | --- | --- | --- |
//! | input acceptance | 20 ms | [`crate::inputs`] | sensor frame -> held or fresh inputs, stale count |
//! | navigation | 20 ms | [`crate::navigation`] | IRS (body, m/s), GNSS/probe (ECI, m, m/s) -> AVUM, debris state (ECI, m, m/s), health |
//! | guidance, stage 1 | 1.28 s | [`crate::guidance`], [`crate::iip`] | AVUM state (ECI) -> boost reference (ECI), AVUM IIP (rad, s) |
//! | guidance, stage 2 | 1.28 s, next minor cycle | [`crate::guidance`], [`crate::iip`] | debris state (ECI) -> debris IIP, cut-off instant (s) |
//! | cut-off IIP, AVUM | the cut-off cycle, unless stage 1 ran on it | [`crate::guidance`], [`crate::iip`] | AVUM state (ECI) with its tail-off -> AVUM IIP at the cut-off (rad, s) |
//! | cut-off IIP, debris | the minor cycle after the cut-off, unless stage 2 runs on it | [`crate::guidance`], [`crate::iip`] | debris state (ECI) -> debris IIP at the cut-off (rad, s) |
//! | flight management | 20 ms | [`crate::flight_manager`] | health, sensed accel (m/s^2), delta-v (m/s), instants (s) -> mode, events |
//! | control | 20 ms | [`crate::control`] | attitude (body to ECI), rates (rad/s), planar state -> TVC (rad), RACS on-times (s) |

/// Minor cycles per guidance cycle used before a parameter table is loaded.
pub const DEFAULT_GUIDANCE_DIVIDER: u32 = 64;

/// Tasks due in one minor cycle besides those of every cycle (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleTasks {
    /// Guidance, first stage: boost law and AVUM IIP (every `guidance_divider`-th cycle).
    pub guidance: bool,
    /// Guidance, second stage: debris IIP and cut-off prediction (the cycle after the first
    /// stage; the same cycle when the divider is 1).
    pub guidance_debris: bool,
    /// The debris' IIP at the cut-off: the minor cycle after a cut-off
    /// ([`Schedule::boost_ended`]) when the second stage does not run on it (which computes
    /// it anyway).
    pub debris_refresh: bool,
}

impl CycleTasks {
    /// Some guidance work is due: a stage or the debris' refresh.
    pub const fn any_guidance(&self) -> bool {
        self.guidance || self.guidance_debris || self.debris_refresh
    }

    /// The debris' IIP is computed this cycle (the second stage or the refresh).
    pub const fn debris_iip(&self) -> bool {
        self.guidance_debris || self.debris_refresh
    }
}

/// The divider table, and the cut-off's refresh of the debris' IIP pending for the next minor
/// cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    guidance_divider: u32,
    debris_refresh_pending: bool,
}

impl Default for Schedule {
    fn default() -> Self {
        Self::new(DEFAULT_GUIDANCE_DIVIDER)
    }
}

impl Schedule {
    /// A schedule with guidance every `guidance_divider` minor cycles (0 is taken as 1).
    pub const fn new(guidance_divider: u32) -> Self {
        Self {
            guidance_divider: if guidance_divider == 0 {
                1
            } else {
                guidance_divider
            },
            debris_refresh_pending: false,
        }
    }

    /// Minor cycles per guidance cycle.
    pub const fn guidance_divider(&self) -> u32 {
        self.guidance_divider
    }

    /// The tasks due in minor cycle `cycle` (the sensor frame's index), the cut-off's debris
    /// refresh included if one is pending; changes nothing ([`Self::start_cycle`] does).
    pub const fn tasks(&self, cycle: u32) -> CycleTasks {
        let guidance_debris = cycle % self.guidance_divider == 1 % self.guidance_divider;
        CycleTasks {
            guidance: cycle.is_multiple_of(self.guidance_divider),
            guidance_debris,
            debris_refresh: self.debris_refresh_pending && !guidance_debris,
        }
    }

    /// The tasks of minor cycle `cycle`, which starts now ([`Self::tasks`]): a debris refresh
    /// the cut-off left pending is handed over to this cycle alone. Called once per minor
    /// cycle, in order.
    pub fn start_cycle(&mut self, cycle: u32) -> CycleTasks {
        let tasks = self.tasks(cycle);
        self.debris_refresh_pending = false;
        tasks
    }

    /// The boost ended in this minor cycle (whose tasks are `now`): the debris' IIP at the
    /// cut-off is due on the next minor cycle. Returns whether the AVUM's IIP at the cut-off is
    /// to be computed now: not on a guidance cycle of the boost, whose first stage computed it
    /// from the same state (one ballistic arc fewer in the worst cycle, firmware/README.md).
    pub fn boost_ended(&mut self, now: &CycleTasks) -> bool {
        self.debris_refresh_pending = true;
        !now.guidance
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guidance_every_64th_cycle() {
        let s = Schedule::new(64);
        let due: u32 = (0..640).map(|k| u32::from(s.tasks(k).guidance)).sum();
        assert_eq!(due, 10);
        assert!(s.tasks(0).guidance && s.tasks(64).guidance && s.tasks(128).guidance);
        assert!(!s.tasks(1).guidance && !s.tasks(63).guidance && !s.tasks(65).guidance);
        assert!(
            (0..640).all(|k| !s.tasks(k).debris_refresh),
            "only after a cut-off"
        );
        // The second stage follows each first stage by one minor cycle.
        let second: u32 = (0..640)
            .map(|k| u32::from(s.tasks(k).guidance_debris))
            .sum();
        assert_eq!(second, 10);
        assert!(s.tasks(1).guidance_debris && s.tasks(65).guidance_debris);
        assert!(!s.tasks(0).guidance_debris && !s.tasks(64).guidance_debris);
        // Divider 1: both stages every cycle.
        let every = Schedule::new(1);
        assert!((0..8).all(|k| every.tasks(k).guidance && every.tasks(k).guidance_debris));
    }

    #[test]
    fn zero_divider_is_every_cycle() {
        let s = Schedule::new(0);
        assert_eq!(s.guidance_divider(), 1);
        assert!(s.tasks(7).guidance);
    }

    #[test]
    fn cut_off_refreshes_the_avum_now_and_the_debris_next_cycle() {
        let mut s = Schedule::new(64);
        // Cut-off on a minor cycle without guidance: the AVUM's IIP now, the debris' next.
        let now = s.start_cycle(30);
        assert!(!now.any_guidance());
        assert!(s.boost_ended(&now));
        assert!(
            s.tasks(31).debris_refresh && s.tasks(31).debris_refresh,
            "a look-up only"
        );
        let next = s.start_cycle(31);
        assert!(next.debris_refresh && next.debris_iip() && next.any_guidance());
        assert!(!next.guidance && !next.guidance_debris);
        assert!(!s.start_cycle(32).debris_refresh, "once");
        // On a guidance cycle the first stage's AVUM IIP is the cut-off's; stage 2 follows
        // and computes the debris' IIP itself.
        let now = s.start_cycle(64);
        assert!(!s.boost_ended(&now));
        let next = s.start_cycle(65);
        assert!(next.guidance_debris && !next.debris_refresh && next.debris_iip());
        assert!(!s.start_cycle(66).any_guidance());
    }
}
