//! The flight program in the bench's own process (`--transport in-process`): the same core,
//! served by the same step as the host fsw's lockstep loop and the firmware's replay
//! ([`fsw::replay::Replay`]: the same uplink classification, sequence gate, parameter
//! acknowledgement and goodbye), every frame still encoded and decoded through `interfaces`
//! (CRC included). Only the shared-memory hop and the second process are gone: each frame the
//! bench sends is served at once, and what the program answers waits in a byte queue until
//! the bench reads it.
//!
//! As the host fsw does, it announces its boot first (`Booted`, with this process's pid) and
//! stamps each cycle's telemetry with the monotonic time its core cycle took
//! (`compute_time_ns`), so the bench's judge, timing statistics and summary read alike.

use std::convert::Infallible;

use fsw::replay::{CycleMeter, Fed, Replay, ReplayError};
use interfaces::FswTelemetry;
use interfaces::frame::{self, Frame, WIRE_CAPACITY};
use interfaces::host::monotonic_ns;
use interfaces::record::{LEN_BYTES, records};

/// Bytes the answer queue holds before it first grows: a boot message and a parameter
/// acknowledgement, or a cycle's actuator and telemetry frames, many times over. The bench
/// drains the queue each cycle, so it is emptied (its room kept) long before it would grow.
const QUEUE_BYTES: usize = 8 * WIRE_CAPACITY;

/// The compute time of one core cycle on the monotonic clock, as the host fsw measures it.
#[derive(Default)]
struct ComputeClock {
    started_ns: u64,
    compute_ns: u64,
}

impl CycleMeter for ComputeClock {
    fn start(&mut self) {
        self.started_ns = monotonic_ns();
    }

    fn stop(&mut self, _guidance: bool) {
        self.compute_ns = monotonic_ns().saturating_sub(self.started_ns);
    }

    fn stamp(&self, telemetry: &mut FswTelemetry) {
        telemetry.compute_time_ns = u32::try_from(self.compute_ns).unwrap_or(u32::MAX);
    }
}

/// One run's flight program, in this process: nothing is shared between runs.
pub struct InProcessFsw {
    program: Replay,
    clock: ComputeClock,
    /// Sequence number of the bench's last frame (numbered from 1, as over iceoryx2).
    sequence: u32,
    /// The bench's last frame, as sent (for `--record`).
    sent: [u8; WIRE_CAPACITY],
    sent_len: usize,
    /// The program's answers not read yet, as records (`[u16 LE length][frame]`), from `read`.
    answers: Vec<u8>,
    read: usize,
    /// The program answered the shutdown: it has ended, and reads nothing more.
    ended: bool,
}

impl InProcessFsw {
    /// A fresh flight program that has announced its boot.
    pub fn boot() -> Result<Self, String> {
        let mut fsw = Self {
            program: Replay::new(),
            clock: ComputeClock::default(),
            sequence: 0,
            sent: [0; WIRE_CAPACITY],
            sent_len: 0,
            answers: Vec::with_capacity(QUEUE_BYTES),
            read: 0,
            ended: false,
        };
        let answers = &mut fsw.answers;
        fsw.program
            .announce_boot(std::process::id(), &mut |r: &[u8]| {
                answers.extend_from_slice(r);
                Ok::<(), Infallible>(())
            })
            .map_err(refused)?;
        Ok(fsw)
    }

    /// Encodes `payload` (stamped with `sim_time_ns`) and serves it.
    pub fn send<T: Frame>(&mut self, payload: &T, sim_time_ns: u64) -> Result<(), String> {
        self.sequence = self.sequence.wrapping_add(1);
        self.sent_len = frame::encode(payload, self.sequence, sim_time_ns, &mut self.sent)
            .map_err(|e| format!("encoding a frame for the in-process flight program: {e:?}"))?;
        self.serve()
    }

    /// Serves `bytes` as one frame, as received (fault injection: damaged frames).
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.sent_len = bytes.len().min(WIRE_CAPACITY);
        for (d, s) in self.sent.iter_mut().zip(bytes) {
            *d = *s;
        }
        self.serve()
    }

    /// The bench's last frame, as sent.
    pub fn last_sent(&self) -> &[u8] {
        self.sent.get(..self.sent_len).unwrap_or(&[])
    }

    /// Hands the oldest answer not read yet to `f`; `None` when there is none.
    pub fn receive<R>(&mut self, f: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, String> {
        let pending = self.answers.get(self.read..).unwrap_or(&[]);
        let Some(record) = records(pending).next() else {
            return Ok(None);
        };
        let frame = record.map_err(|e| format!("the in-process flight program's answers: {e}"))?;
        self.read += LEN_BYTES + frame.len();
        Ok(Some(f(frame)))
    }

    /// Whether an answer waits; the program answers each frame as it is sent, so none waiting
    /// means none will come (a lockstep wait would be in vain).
    pub fn wait(&self) -> Result<(), String> {
        if self.read < self.answers.len() {
            Ok(())
        } else {
            Err(format!(
                "the in-process flight program sent nothing more after cycle {}",
                self.program.program().cycle()
            ))
        }
    }

    /// One frame (the last sent) through the program's serving step; its answers queued.
    fn serve(&mut self) -> Result<(), String> {
        if self.ended {
            return Ok(());
        }
        if self.read >= self.answers.len() {
            // All read: the room is kept, so no frame allocates.
            self.answers.clear();
            self.read = 0;
        }
        let answers = &mut self.answers;
        let frame = self.sent.get(..self.sent_len).unwrap_or(&[]);
        let fed = self
            .program
            .feed(frame, &mut self.clock, &mut |r: &[u8]| {
                answers.extend_from_slice(r);
                Ok::<(), Infallible>(())
            })
            .map_err(refused)?;
        self.ended = fed == Fed::Shutdown;
        Ok(())
    }
}

/// What an answer that cannot be encoded (a non-finite field) says, as the host fsw that
/// cannot send it ends on it.
fn refused(e: ReplayError<Infallible>) -> String {
    match e {
        ReplayError::Encode(e) => {
            format!("the in-process flight program could not encode its answer: {e:?}")
        }
        ReplayError::Sink(never) => match never {},
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::frame::{decode, peek_header};
    use interfaces::{ControlMessage, FrameKind, ParamAck, SensorFrame};

    fn kind(frame: &[u8]) -> FrameKind {
        peek_header(frame).expect("a frame").0.kind
    }

    #[test]
    fn boots_then_answers_each_frame_at_once_as_the_host_fsw() {
        let mut fsw = InProcessFsw::boot().expect("boots");
        let booted = fsw
            .receive(|b| decode::<ControlMessage>(b).expect("boot message"))
            .expect("queue")
            .expect("one frame");
        assert_eq!(booted.0.sequence, 1);
        let pid = std::process::id();
        assert_eq!(booted.1, ControlMessage::Booted { pid });
        assert!(fsw.wait().is_err(), "nothing more until the bench sends");
        let scenario = crate::scenario::Scenario::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../config/nominal.toml"
        )))
        .expect("config/nominal.toml");
        fsw.send(&scenario.param_table(), 0).expect("served");
        let ack = fsw
            .receive(|b| decode::<ParamAck>(b).expect("acknowledgement").1)
            .expect("queue");
        assert_eq!(ack.map(|a| a.refusal), Some(None));
        let mut sensor = SensorFrame::default();
        sensor.irs.q_eci_from_body = [1.0, 0.0, 0.0, 0.0];
        fsw.send(&sensor, 20_000_000).expect("served");
        assert!(fsw.wait().is_ok());
        assert_eq!(fsw.receive(kind).expect("queue"), Some(FrameKind::Actuator));
        let tm = fsw
            .receive(|b| decode::<FswTelemetry>(b).expect("telemetry"))
            .expect("queue")
            .expect("telemetry frame");
        assert_eq!((tm.0.sequence, tm.0.sim_time_ns), (4, 20_000_000));
        assert!(
            tm.1.compute_time_ns > 0,
            "the cycle's compute time is stamped"
        );
        fsw.send(&ControlMessage::Shutdown, 0).expect("served");
        let bye = fsw
            .receive(|b| decode::<ControlMessage>(b).expect("goodbye").1)
            .expect("queue");
        assert_eq!(bye, Some(ControlMessage::Goodbye { last_cycle: 0 }));
        fsw.send(&ControlMessage::Shutdown, 0).expect("ignored");
        assert_eq!(fsw.receive(|_| ()).expect("queue"), None, "ended");
    }
}
