//! What both serving loops use (lockstep on the bench's frames, `lockstep.rs`; real time on the
//! fsw's own deadlines, `realtime.rs`): one core cycle sent over the link, the bench's liveness,
//! signals, the receipt of the bench's frames and the one reply to its shutdown.

use std::time::Duration;

pub use fsw::uplink::Received;
use fsw::uplink::classify;
use fsw::{FlightProgram, SensorInput};
use interfaces::host::monotonic_ns;
use interfaces::host::peer::PeerProcess;
use interfaces::ipc::{Link, PeerNode};
use interfaces::{ControlMessage, SequenceGate};

/// Longest silence of a bench whose process is alive, once in contact, before the fsw gives up:
/// a hung bench. Long, because a silent bench is nearly always a slow one: a lockstep run is
/// deterministic and a busy host must make it slower, never end it: a bench held at a
/// telemetry batch boundary (`plant/src/bench/telemetry_log.rs`, its writer thread batches
/// behind on a loaded machine) is silent for seconds. A bench that has died is seen at once
/// instead ([`BenchWatch`]).
pub const HUNG_PEER_TIMEOUT: Duration = Duration::from_secs(60);
/// Silence of the bench after which each wait asks the kernel whether its process still
/// exists ([`BenchWatch::check`]): a dead bench ends the fsw this long after its last frame, plus
/// one wait (50 ms) at most, well within the 2 s of README "Process faults".
pub const PEER_CHECK_AFTER: Duration = Duration::from_millis(100);

/// Runs one core cycle on `input` and sends its commands and telemetry, stamped with timing.
pub fn cycle_and_send(
    program: &mut FlightProgram,
    link: &mut Link,
    input: SensorInput,
    sim_time_ns: u64,
    stamp: impl FnOnce(&mut interfaces::FswTelemetry),
) -> Result<(), String> {
    let mut ports = fsw::CyclePorts::with_input(input);
    let t0 = monotonic_ns();
    program.run_cycle(&mut ports);
    let compute_ns = monotonic_ns().saturating_sub(t0);
    if let Some(cmd) = ports.command {
        link.send(&cmd, sim_time_ns).map_err(|e| e.to_string())?;
    }
    if let Some(mut tm) = ports.telemetry {
        tm.compute_time_ns = u32::try_from(compute_ns).unwrap_or(u32::MAX);
        stamp(&mut tm);
        link.send(&tm, sim_time_ns).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Why serving ended before the bench's shutdown.
#[derive(Debug)]
pub enum ServeError {
    /// The bench died or went silent, or the link failed (exit 3).
    Fault(String),
    /// SIGINT or SIGTERM to this process (exit 128 + signal).
    Interrupted {
        /// Signal number.
        signal: i32,
        /// Last cycle run.
        cycle: u32,
    },
}

impl From<String> for ServeError {
    fn from(e: String) -> Self {
        Self::Fault(e)
    }
}

/// The bench's process, watched by the fsw: found through the link once the bench has sent a
/// frame (the other node of the run's services, [`Link::peer_node`]), then watched through a
/// pidfd ([`PeerProcess`]). Works alike for an fsw the bench started and one started by hand.
#[derive(Default)]
pub struct BenchWatch {
    bench: Option<PeerProcess>,
}

impl BenchWatch {
    /// Finds the bench's process, if not known yet (call once the bench has been heard).
    /// Returns whether the bench's node is alive on the run's services (true when the listing
    /// fails: that says nothing of the bench).
    pub fn learn(&mut self, link: &Link) -> bool {
        if self.bench.is_some() {
            return true;
        }
        match link.peer_node() {
            Ok(PeerNode::Alive { pid }) => {
                self.bench = pid.and_then(PeerProcess::watch);
                true
            }
            Ok(PeerNode::Absent) => false,
            Err(_) => true,
        }
    }

    /// `Err` when the bench has ended: its process is gone, or (its pid unknown) its node is
    /// no longer alive on the run's services.
    pub fn check(&mut self, link: &Link, program: &FlightProgram) -> Result<(), ServeError> {
        let node_alive = self.learn(link);
        let who = match &self.bench {
            Some(p) if p.ended() => format!("bench (plant, pid {})", p.pid()),
            None if !node_alive => "bench (plant)".to_string(),
            _ => return Ok(()),
        };
        Err(ServeError::Fault(format!(
            "{who} ended after cycle {}",
            program.cycle()
        )))
    }
}

/// `Err` for a bench silent for `silent` while its process lives on: longer than
/// [`HUNG_PEER_TIMEOUT`]. `what` names what did not come.
pub fn check_hung(silent: Duration, what: &str, program: &FlightProgram) -> Result<(), ServeError> {
    if silent <= HUNG_PEER_TIMEOUT {
        return Ok(());
    }
    Err(ServeError::Fault(format!(
        "bench (plant) stopped answering: no {what} for {:.0} s after cycle {} (its process is alive)",
        HUNG_PEER_TIMEOUT.as_secs_f64(),
        program.cycle()
    )))
}

/// `Err` when a signal came (started by hand; a bench's child has its own process group and is
/// stopped by the bench's shutdown instead).
pub fn check_signal(program: &FlightProgram) -> Result<(), ServeError> {
    match interfaces::host::signals::pending() {
        None => Ok(()),
        Some(signal) => Err(ServeError::Interrupted {
            signal,
            cycle: program.cycle(),
        }),
    }
}

/// Waits for a wake-up of the bench; a signal interrupting the wait (EINTR) ends serving as
/// [`ServeError::Interrupted`], not as a link fault.
pub fn wait(link: &Link, program: &FlightProgram, timeout: Duration) -> Result<(), ServeError> {
    match link.wait_frames(timeout) {
        Ok(_) => Ok(()),
        Err(e) => {
            check_signal(program)?;
            Err(ServeError::Fault(e.to_string()))
        }
    }
}

/// The next frame of the bench, classified and gated, if one has come.
pub fn receive(link: &mut Link, gate: &mut SequenceGate) -> Result<Option<Received>, ServeError> {
    link.receive(|b| classify(b, gate))
        .map_err(|e| ServeError::Fault(e.to_string()))
}

/// Answers the bench's shutdown with the last cycle run. A failed send is not reported: the
/// fsw ends either way, and the bench sees the missing goodbye.
pub fn say_goodbye(link: &mut Link, program: &FlightProgram) {
    let _ = link.send(
        &ControlMessage::Goodbye {
            last_cycle: program.cycle(),
        },
        0,
    );
}
