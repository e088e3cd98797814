//! Replay: a recorded uplink (the bench's `plant run --record`) run through the core, one
//! frame at a time, the way the lockstep host serves it (the firmware comparison, firmware/README.md). The host binary's
//! `--replay` and the Cortex-M4F firmware both drive this, so their outputs can be compared bit
//! for bit: only the core's own arithmetic differs between them.
//!
//! Per frame ([`crate::uplink::classify`], the same sequence gate as the host):
//! - parameter table: [`FlightProgram::load_params`], then a [`ParamAck`] is emitted;
//! - sensor frame (fresh or rejected): one [`FlightProgram::run_cycle`], then its
//!   [`interfaces::ActuatorFrame`] and [`interfaces::FswTelemetry`] (navigation, IIP, control
//!   terms) are emitted, stamped with the sensor frame's sim time; timing fields stay 0
//!   unless the [`CycleMeter`] stamps them (the bench's in-process flight program stamps the
//!   compute time, as the host binary does);
//! - shutdown: a `Goodbye` is emitted and the replay ends; anything else is ignored.
//!
//! Emitted frames are numbered from 1 and written as records ([`interfaces::record`]); a host
//! that announces its boot first ([`Replay::announce_boot`], the host binary's `Booted`) has
//! that message numbered 1.

use interfaces::frame::{self, max_frame_len};
use interfaces::record::{LEN_BYTES, encode_record};
use interfaces::{
    ActuatorFrame, ControlMessage, EncodeError, Frame, FswTelemetry, ParamAck, ParamError,
    ParamTable, SequenceGate,
};

use crate::executive::FlightProgram;
use crate::ports::{CyclePorts, SensorInput};
use crate::uplink::{Uplink, classify_with};

const fn max(a: usize, b: usize) -> usize {
    if a > b { a } else { b }
}

/// Largest record the replay emits: an actuator or telemetry frame, a parameter
/// acknowledgement or a control message behind its length prefix (not a whole wire buffer:
/// RAM is scarce on the target).
pub const OUT_CAPACITY: usize = LEN_BYTES
    + max(
        max(
            max_frame_len::<ActuatorFrame>(),
            max_frame_len::<FswTelemetry>(),
        ),
        max(
            max_frame_len::<ParamAck>(),
            max_frame_len::<ControlMessage>(),
        ),
    );

/// Largest frame the replay decodes into something (a parameter table, a sensor frame or a
/// control message); a longer one cannot pass the decoder. A streaming reader needs a buffer of
/// this size only.
pub const IN_CAPACITY: usize = max(
    max_frame_len::<ParamTable>(),
    max(
        max_frame_len::<interfaces::SensorFrame>(),
        max_frame_len::<ControlMessage>(),
    ),
);

/// Decodes the parameter table of a frame in place, in this function's own stack frame (never
/// beside a cycle's), and offers it to `program`. `None` when it does not decode.
#[inline(never)]
fn load_params_frame(program: &mut FlightProgram, bytes: &[u8]) -> Option<Option<ParamError>> {
    let mut table = ParamTable::blank();
    frame::decode_into(bytes, &mut table).ok()?;
    Some(offer_params(program, &table))
}

/// [`FlightProgram::load_params`] in a stack frame of its own.
#[inline(never)]
fn offer_params(program: &mut FlightProgram, table: &ParamTable) -> Option<ParamError> {
    program.load_params(table).err()
}

/// Brackets each core cycle, e.g. to count its instructions; `()` measures nothing.
pub trait CycleMeter {
    /// Right before [`FlightProgram::run_cycle`].
    fn start(&mut self);
    /// Right after it; `guidance` is true when the guidance task ran in that cycle.
    fn stop(&mut self, guidance: bool);
    /// Stamps the cycle's telemetry before it is emitted (e.g. its `compute_time_ns`, ns);
    /// by default it stays as the core made it.
    fn stamp(&self, _telemetry: &mut FswTelemetry) {}
}

impl CycleMeter for () {
    fn start(&mut self) {}
    fn stop(&mut self, _guidance: bool) {}
}

/// Why the replay stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplayError<E> {
    /// An output frame could not be encoded (a non-finite field).
    Encode(EncodeError),
    /// The output sink failed.
    Sink(E),
}

/// What one frame did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fed {
    /// A parameter table was offered (accepted or not).
    Params,
    /// One minor cycle ran.
    Cycle,
    /// The bench said shutdown: the replay is over.
    Shutdown,
    /// Nothing for the core (unusable or unexpected frame).
    Ignored,
}

/// Counts of a replay so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReplayStats {
    /// Frames fed.
    pub frames_in: u32,
    /// Minor cycles run.
    pub cycles: u32,
    /// Of those, cycles on a rejected sensor frame.
    pub rejected: u32,
    /// Guidance cycles run.
    pub guidance_cycles: u32,
    /// Parameter tables offered.
    pub params_offered: u32,
    /// Frames ignored.
    pub ignored: u32,
    /// Frames emitted.
    pub frames_out: u32,
}

/// A flight program fed from a recording.
pub struct Replay {
    program: FlightProgram,
    gate: SequenceGate,
    sequence: u32,
    stats: ReplayStats,
    out: [u8; OUT_CAPACITY],
}

impl Default for Replay {
    fn default() -> Self {
        Self::new()
    }
}

impl Replay {
    /// A fresh, unarmed flight program. Not inlined: the caller's slot is written through the
    /// return pointer, and any temporary of the 3.9 KB state lives in this short-lived frame
    /// only, never beside the caller's replay (stack RAM on the target).
    #[inline(never)]
    pub const fn new() -> Self {
        Self {
            program: FlightProgram::new(),
            gate: SequenceGate::new(),
            sequence: 0,
            stats: ReplayStats {
                frames_in: 0,
                cycles: 0,
                rejected: 0,
                guidance_cycles: 0,
                params_offered: 0,
                ignored: 0,
                frames_out: 0,
            },
            out: [0; OUT_CAPACITY],
        }
    }

    /// Counts so far.
    pub fn stats(&self) -> ReplayStats {
        self.stats
    }

    /// The flight program.
    pub fn program(&self) -> &FlightProgram {
        &self.program
    }

    /// Emits the boot message a host sends before anything else ([`ControlMessage::Booted`]
    /// with the pid of the process the program runs in).
    pub fn announce_boot<E>(
        &mut self,
        pid: u32,
        sink: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<(), ReplayError<E>> {
        self.emit(&ControlMessage::Booted { pid }, 0, sink)
    }

    /// Feeds one recorded frame; each frame the flight program answers with goes to `sink` as
    /// one record (`[u16 LE length][frame]`).
    pub fn feed<E>(
        &mut self,
        frame: &[u8],
        meter: &mut impl CycleMeter,
        sink: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<Fed, ReplayError<E>> {
        self.stats.frames_in = self.stats.frames_in.saturating_add(1);
        match self.classify(frame) {
            Uplink::Params(refusal) => {
                self.stats.params_offered = self.stats.params_offered.saturating_add(1);
                let ack = ParamAck {
                    expected_version: ParamTable::VERSION,
                    refusal,
                };
                self.emit(&ack, 0, sink)?;
                Ok(Fed::Params)
            }
            Uplink::Sensor(input, sim_time_ns) => {
                self.cycle(input, sim_time_ns, meter, sink)?;
                Ok(Fed::Cycle)
            }
            Uplink::Control(ControlMessage::Shutdown) => {
                let bye = ControlMessage::Goodbye {
                    last_cycle: self.program.cycle(),
                };
                self.emit(&bye, 0, sink)?;
                Ok(Fed::Shutdown)
            }
            Uplink::Control(_) | Uplink::Ignored => {
                self.stats.ignored = self.stats.ignored.saturating_add(1);
                Ok(Fed::Ignored)
            }
        }
    }

    /// The frame decoded (a parameter table straight into the program), in a stack frame of
    /// its own: the decoder's temporaries are gone when the cycle runs.
    #[inline(never)]
    fn classify(&mut self, frame: &[u8]) -> Uplink<Option<ParamError>> {
        let program = &mut self.program;
        classify_with(frame, &mut self.gate, |b| load_params_frame(program, b))
    }

    /// One minor cycle on `input` and its commands out, in a stack frame of its own (the
    /// cycle's temporaries never sit beside a parameter table being decoded).
    #[inline(never)]
    fn cycle<E>(
        &mut self,
        input: SensorInput,
        sim_time_ns: u64,
        meter: &mut impl CycleMeter,
        sink: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<(), ReplayError<E>> {
        if input == SensorInput::Rejected {
            self.stats.rejected = self.stats.rejected.saturating_add(1);
        }
        let mut ports = CyclePorts::with_input(input);
        let guidance_before = self.program.guidance_runs();
        meter.start();
        self.program.run_cycle(&mut ports);
        let guidance = self.program.guidance_runs() != guidance_before;
        meter.stop(guidance);
        self.stats.cycles = self.stats.cycles.saturating_add(1);
        if guidance {
            self.stats.guidance_cycles = self.stats.guidance_cycles.saturating_add(1);
        }
        if let Some(cmd) = ports.command {
            self.emit(&cmd, sim_time_ns, sink)?;
        }
        if let Some(mut tm) = ports.telemetry {
            meter.stamp(&mut tm);
            self.emit(&tm, sim_time_ns, sink)?;
        }
        Ok(())
    }

    fn emit<T: Frame, E>(
        &mut self,
        payload: &T,
        sim_time_ns: u64,
        sink: &mut impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<(), ReplayError<E>> {
        self.sequence = self.sequence.wrapping_add(1);
        let n = encode_record(payload, self.sequence, sim_time_ns, &mut self.out)
            .map_err(ReplayError::Encode)?;
        let record = self
            .out
            .get(..n)
            .ok_or(ReplayError::Encode(EncodeError::BufferTooSmall))?;
        sink(record).map_err(ReplayError::Sink)?;
        self.stats.frames_out = self.stats.frames_out.saturating_add(1);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support;
    use interfaces::frame::{decode, peek_header};
    use interfaces::record::records;
    use interfaces::{FrameKind, WIRE_CAPACITY};

    fn frame_of<T: Frame>(payload: &T, sequence: u32) -> std::vec::Vec<u8> {
        let mut buf = [0u8; WIRE_CAPACITY];
        let n = interfaces::frame::encode(payload, sequence, 0, &mut buf).expect("fits");
        buf[..n].to_vec()
    }

    #[test]
    fn params_then_cycles_then_shutdown_emit_ack_commands_telemetry_goodbye() {
        let mut replay = Replay::new();
        let mut out = std::vec::Vec::new();
        let mut sink = |r: &[u8]| -> Result<(), ()> {
            out.extend_from_slice(r);
            Ok(())
        };
        let table = test_support::nominal_params();
        assert_eq!(
            replay.feed(&frame_of(&table, 1), &mut (), &mut sink),
            Ok(Fed::Params)
        );
        let mut sensor = interfaces::SensorFrame {
            t_s: 0.0,
            ..Default::default()
        };
        sensor.irs.q_eci_from_body = [1.0, 0.0, 0.0, 0.0];
        let f = frame_of(&sensor, 2);
        assert_eq!(replay.feed(&f, &mut (), &mut sink), Ok(Fed::Cycle));
        // Same sequence again: rejected by the gate, still a cycle.
        assert_eq!(replay.feed(&f, &mut (), &mut sink), Ok(Fed::Cycle));
        sensor.cycle = 1;
        sensor.t_s = 0.02;
        assert_eq!(
            replay.feed(&frame_of(&sensor, 3), &mut (), &mut sink),
            Ok(Fed::Cycle)
        );
        assert_eq!(
            replay.feed(&frame_of(&ControlMessage::Shutdown, 4), &mut (), &mut sink),
            Ok(Fed::Shutdown)
        );
        let stats = replay.stats();
        assert_eq!(stats.cycles, 3);
        assert_eq!(stats.rejected, 1);
        assert_eq!(stats.frames_out, 1 + 3 * 2 + 1);
        let kinds: std::vec::Vec<FrameKind> = records(&out)
            .map(|r| peek_header(r.expect("record")).expect("frame").0.kind)
            .collect();
        assert_eq!(kinds.len(), 8);
        assert_eq!(kinds[0], FrameKind::ParamAck);
        assert_eq!(kinds[1], FrameKind::Actuator);
        assert_eq!(kinds[2], FrameKind::Telemetry);
        assert_eq!(kinds[7], FrameKind::Control);
        let ack = records(&out).next().expect("first").expect("record");
        let (_, ack) = decode::<ParamAck>(ack).expect("ack");
        assert_eq!(ack.refusal, None);
    }

    #[test]
    fn sink_failure_stops_the_replay_with_its_error() {
        let mut replay = Replay::new();
        let mut sink = |_: &[u8]| -> Result<(), &'static str> { Err("disk full") };
        assert_eq!(
            replay.feed(
                &frame_of(&test_support::nominal_params(), 1),
                &mut (),
                &mut sink
            ),
            Err(ReplayError::Sink("disk full"))
        );
    }
}
