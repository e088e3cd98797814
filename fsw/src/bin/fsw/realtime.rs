//! Real-time pacing: the fsw wakes on its own absolute deadlines, takes the newest sensor frame
//! (stale or missing ones counted, never waited for) and measures lateness, compute time and
//! frame age every cycle (DESIGN §2, STYLE 7-8).

use fsw::{FlightProgram, SensorInput};
use interfaces::SequenceGate;
use interfaces::host::{enter_realtime, monotonic_ns, sleep_until_ns};
use interfaces::ipc::Link;
use interfaces::{ControlMessage, GnssFix, SensorFrame};

use crate::session::{
    BenchWatch, PEER_CHECK_AFTER, Received, ServeError, check_hung, check_signal, cycle_and_send,
    receive, say_goodbye, wait,
};

/// How long the fsw waits for the bench's shutdown after its last cycle, ns (the bench sends it
/// right after its own last cycle); then it exits as if it had come.
const SHUTDOWN_WAIT_NS: u64 = 3_000_000_000;

/// Final busy-wait before each deadline, ns: longer than the wake-up of a halted vCPU on the
/// 2-core guest, so that the deadline itself is met spinning (README "Real time: stalls").
const SPIN_NS: u64 = 1_500_000;

/// How long before each deadline the dry cycles of [`warm_up`] run, ns: after them, so little
/// time that nothing evicts what they brought into the caches, yet enough for both cold cycles
/// to end before the deadline (their compute times: README "Real time: stalls").
const WARM_UP_LEAD_NS: u64 = 50_000;

/// Runs dry cycles on a copy of the program with the last cycle's input (as the next frame) and
/// throws them away: the code and data of the coming cycle are in the caches when it starts.
/// After most of a period asleep (other processes running meanwhile) a cycle computes many
/// times slower than back to back in lockstep: the cold caches of the host, not the algorithm
/// (the Cortex-M4F target has no cache; the figures: README "Real time: stalls"). The dry
/// cycles take the time of the final busy-wait, spent anyway; the real cycle runs on the
/// program itself, untouched by them.
///
/// Two dry cycles: one as the last frame came, one with the newest GNSS and probe fixes carried
/// to the coming cycle (dead-reckoned: as good as a new fix for the gates), so that the
/// navigation update of a fix cycle (one in 50, a few µs of code of its own) is warm too.
fn warm_up(program: &FlightProgram, last_input: Option<SensorInput>, fixes: &Fixes, period_s: f64) {
    let Some(SensorInput::Fresh(mut frame)) = last_input else {
        if let Some(input) = last_input {
            dry_cycle(program, input);
        }
        return;
    };
    frame.cycle = frame.cycle.wrapping_add(1);
    frame.t_s += period_s;
    frame.gnss = None;
    frame.probe = None;
    dry_cycle(program, SensorInput::Fresh(frame));
    frame.gnss = fixes.gnss.map(|f| carried_to(f, frame.t_s));
    frame.probe = fixes.probe.map(|f| carried_to(f, frame.t_s));
    if frame.gnss.is_some() || frame.probe.is_some() {
        dry_cycle(program, SensorInput::Fresh(frame));
    }
}

fn dry_cycle(program: &FlightProgram, input: SensorInput) {
    let mut dry = *program;
    let mut ports = fsw::CyclePorts::with_input(input);
    dry.run_cycle(&mut ports);
    std::hint::black_box((&dry, &ports));
}

/// The newest GNSS and probe fixes received (for [`warm_up`]).
#[derive(Default)]
struct Fixes {
    gnss: Option<GnssFix>,
    probe: Option<GnssFix>,
}

impl Fixes {
    fn note(&mut self, frame: &SensorFrame) {
        self.gnss = frame.gnss.or(self.gnss);
        self.probe = frame.probe.or(self.probe);
    }
}

/// `fix` moved along its velocity to time `t_s` (s): close to what a fix then would say.
fn carried_to(fix: GnssFix, t_s: f64) -> GnssFix {
    let dt_s = t_s - fix.t_fix_s;
    let mut f = fix;
    f.t_fix_s = t_s;
    for (p, v) in f.pos_eci_m.iter_mut().zip(fix.vel_eci_mps) {
        *p += v * dt_s;
    }
    f
}

/// The cycle schedule sent by the bench.
pub struct Schedule {
    /// CLOCK_MONOTONIC of cycle 0, ns.
    pub epoch_ns: u64,
    /// Minor cycle period, ns.
    pub period_ns: u64,
    /// Wake-up offset after each cycle start, ns.
    pub offset_ns: u64,
    /// Cycles to run.
    pub cycles: u32,
    /// Run at SCHED_FIFO with memory locked (else at normal priority).
    pub fifo: bool,
}

/// Runs `schedule.cycles` paced cycles, then waits for the shutdown.
pub fn run(
    mut program: FlightProgram,
    mut link: Link,
    mut gate: SequenceGate,
    mut watch: BenchWatch,
    schedule: Schedule,
) -> Result<(), ServeError> {
    if schedule.fifo {
        for w in enter_realtime(60) {
            interfaces::host::console::err_line(format_args!("fsw: {w}"));
        }
    }
    let period_ns = schedule.period_ns;
    let mut overruns = 0u32;
    let mut last_frame_ns = monotonic_ns();
    let deadline_of = |k: u32| schedule.epoch_ns + u64::from(k) * period_ns + schedule.offset_ns;
    let mut k = 0u32;
    let mut last_input: Option<SensorInput> = None;
    let mut fixes = Fixes::default();
    while k < schedule.cycles {
        // Sleep to the final busy-wait, warm the caches there, then wait out the deadline.
        let _ = sleep_until_ns(deadline_of(k).saturating_sub(WARM_UP_LEAD_NS), SPIN_NS);
        warm_up(&program, last_input, &fixes, period_ns as f64 * 1e-9);
        let lateness_ns = sleep_until_ns(deadline_of(k), u64::MAX);
        // Woken a period or more late (this process was stopped, or the guest stalled): the
        // cycles whose deadlines passed meanwhile are lost, counted as overruns, and this wake-up
        // runs the current cycle on the newest frame instead of a burst of late cycles without
        // frames (DESIGN §13: a stall costs the cycles it spans).
        let missed = u32::try_from(lateness_ns / period_ns.max(1)).unwrap_or(u32::MAX);
        if missed > 0 {
            overruns = overruns.saturating_add(missed);
            k = k.saturating_add(missed);
            if k >= schedule.cycles {
                break;
            }
        }
        let deadline = deadline_of(k);
        k += 1;
        check_signal(&program)?;
        let mut newest: Option<(SensorFrame, u64)> = None;
        let mut rejected = false;
        while let Some(received) = receive(&mut link, &mut gate)? {
            match received {
                Received::Sensor(SensorInput::Fresh(s), sim_ns) => newest = Some((s, sim_ns)),
                Received::Sensor(_, _) => rejected = true,
                Received::Control(ControlMessage::Shutdown) => {
                    say_goodbye(&mut link, &program);
                    return Ok(());
                }
                _ => {}
            }
        }
        let now = monotonic_ns();
        let (input, sim_ns, frame_age_ns) = match newest {
            Some((s, sim_ns)) => {
                last_frame_ns = now;
                fixes.note(&s);
                (
                    SensorInput::Fresh(s),
                    sim_ns,
                    now.saturating_sub(schedule.epoch_ns + sim_ns),
                )
            }
            None if rejected => (SensorInput::Rejected, 0, 0),
            None => (SensorInput::Missing, 0, 0),
        };
        // Missing frames are counted by the core, not waited for; whether the bench is dead
        // is asked of its process once it has been silent a while (a stall of the bench, or of
        // the host, is not its death).
        let silent = std::time::Duration::from_nanos(now.saturating_sub(last_frame_ns));
        if silent >= PEER_CHECK_AFTER {
            watch.check(&link, &program)?;
            check_hung(silent, "sensor frame", &program)?;
        }
        last_input = Some(input);
        let next_deadline = deadline + period_ns;
        cycle_and_send(&mut program, &mut link, input, sim_ns, |tm| {
            if monotonic_ns() > next_deadline {
                overruns += 1;
            }
            tm.wake_lateness_ns = u32::try_from(lateness_ns).unwrap_or(u32::MAX);
            tm.frame_age_ns = u32::try_from(frame_age_ns).unwrap_or(u32::MAX);
            tm.overruns = overruns;
        })?;
    }
    // Wait for the bench's shutdown.
    let until = monotonic_ns() + SHUTDOWN_WAIT_NS;
    while monotonic_ns() < until {
        while let Some(received) = receive(&mut link, &mut gate)? {
            if let Received::Control(ControlMessage::Shutdown) = received {
                say_goodbye(&mut link, &program);
                return Ok(());
            }
        }
        wait(&link, &program, std::time::Duration::from_millis(20))?;
    }
    Ok(())
}
