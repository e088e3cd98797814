//! Real-time pacing: the fsw wakes on its own absolute deadlines, takes the newest sensor frame
//! (stale or missing ones counted, never waited for) and measures lateness, compute time and
//! frame age every cycle (DESIGN §2, STYLE 7-8).

use fsw::{FlightProgram, SensorInput};
use interfaces::SequenceGate;
use interfaces::host::{enter_realtime, monotonic_ns, sleep_until_ns};
use interfaces::ipc::Link;
use interfaces::{ControlMessage, SensorFrame};

use crate::lockstep::{PEER_TIMEOUT, Received, ServeError, check_signal, classify, cycle_and_send};

/// Final busy-wait before each deadline, ns. DESIGN §9 found 0.5 ms enough for a µs-range p99; on an
/// idle 2-core guest the halted vCPU wakes later (p99 72 µs measured with 0.5 ms): 1.5 ms covers it.
const SPIN_NS: u64 = 1_500_000;

/// Runs a dry cycle on a copy of the program with the last cycle's input (as the next frame)
/// and throws it away:
/// the code and data of the coming cycle are in the caches when it starts. After 18 ms asleep
/// (other processes running meanwhile) a cycle computes 10-20x slower than back to back in
/// lockstep (p99 19-27 µs against 2-4 µs measured): the cold caches of the host, not the
/// algorithm (the Cortex-M4F target has no cache). The dry cycle takes the time of the final
/// busy-wait, spent anyway; the real cycle runs on the program itself, untouched by it.
fn warm_up(program: &FlightProgram, last_input: Option<SensorInput>, period_s: f64) {
    if let Some(mut input) = last_input {
        // As the next frame: the copy takes it as fresh and runs the cycle's usual path.
        if let SensorInput::Fresh(s) = &mut input {
            s.cycle = s.cycle.wrapping_add(1);
            s.t_s += period_s;
        }
        let mut dry = *program;
        let mut ports = fsw::CyclePorts::with_input(input);
        dry.run_cycle(&mut ports);
        std::hint::black_box((&dry, &ports));
    }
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
    while k < schedule.cycles {
        // Sleep to the final busy-wait, warm the caches there, then wait out the deadline.
        let _ = sleep_until_ns(deadline_of(k).saturating_sub(SPIN_NS), 0);
        warm_up(&program, last_input, period_ns as f64 * 1e-9);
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
        while let Some(received) = link
            .receive(|b| classify(b, &mut gate))
            .map_err(|e| e.to_string())?
        {
            match received {
                Received::Sensor(SensorInput::Fresh(s), sim_ns) => newest = Some((s, sim_ns)),
                Received::Sensor(_, _) => rejected = true,
                Received::Control(ControlMessage::Shutdown) => {
                    let _ = link.send(
                        &ControlMessage::Goodbye {
                            last_cycle: program.cycle(),
                        },
                        0,
                    );
                    return Ok(());
                }
                _ => {}
            }
        }
        let now = monotonic_ns();
        let (input, sim_ns, frame_age_ns) = match newest {
            Some((s, sim_ns)) => {
                last_frame_ns = now;
                (
                    SensorInput::Fresh(s),
                    sim_ns,
                    now.saturating_sub(schedule.epoch_ns + sim_ns),
                )
            }
            None if rejected => (SensorInput::Rejected, 0, 0),
            None => (SensorInput::Missing, 0, 0),
        };
        if now.saturating_sub(last_frame_ns) > PEER_TIMEOUT.as_nanos() as u64 {
            return Err(ServeError::Fault(format!(
                "bench (plant) stopped answering: no sensor frame for {:.1} s after cycle {}",
                PEER_TIMEOUT.as_secs_f64(),
                program.cycle()
            )));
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
    let until = monotonic_ns() + 2 * PEER_TIMEOUT.as_nanos() as u64;
    while monotonic_ns() < until {
        while let Some(received) = link
            .receive(|b| classify(b, &mut gate))
            .map_err(|e| e.to_string())?
        {
            if let Received::Control(ControlMessage::Shutdown) = received {
                let _ = link.send(
                    &ControlMessage::Goodbye {
                        last_cycle: program.cycle(),
                    },
                    0,
                );
                return Ok(());
            }
        }
        crate::lockstep::wait(&link, &program, std::time::Duration::from_millis(20))?;
    }
    Ok(())
}
