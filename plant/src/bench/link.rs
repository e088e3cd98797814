//! The bench's end of the link: typed frames in, with the dead- and silent-peer watch, over
//! iceoryx2 (the host fsw), a byte stream (the firmware under QEMU, [`super::stream_link`]) or
//! an in-memory queue to the flight program in this process ([`super::in_process`]).

use std::time::{Duration, Instant};

use interfaces::frame::{self, peek_header};
use interfaces::ipc::{IpcError, Link, Side};
use interfaces::{
    ActuatorFrame, ControlMessage, DecodeError, Frame, FrameKind, FswTelemetry, ParamAck,
    SequenceGate,
};

use super::fsw_process::FswProcess;
use super::in_process::InProcessFsw;
use super::stream_link::StreamLink;

/// What carries the frames.
enum Transport {
    /// Shared memory (iceoryx2), to the host fsw.
    Ipc(Box<Link>),
    /// Named pipes, to the processor-in-the-loop target.
    Stream(StreamLink),
    /// The flight program in this process (`--transport in-process`).
    InProcess(Box<InProcessFsw>),
}

impl Transport {
    fn send<T: Frame>(&mut self, payload: &T, sim_time_ns: u64) -> Result<(), LinkFault> {
        match self {
            Self::Ipc(l) => Ok(l.send(payload, sim_time_ns)?),
            Self::Stream(s) => s.send(payload, sim_time_ns).map_err(LinkFault::Peer),
            Self::InProcess(p) => p.send(payload, sim_time_ns).map_err(LinkFault::Peer),
        }
    }

    fn send_raw(&mut self, bytes: &[u8]) -> Result<(), LinkFault> {
        match self {
            Self::Ipc(l) => Ok(l.send_raw(bytes)?),
            Self::Stream(s) => s.send_raw(bytes).map_err(LinkFault::Peer),
            Self::InProcess(p) => p.send_raw(bytes).map_err(LinkFault::Peer),
        }
    }

    fn peer_attached(&self) {
        if let Self::Ipc(l) = self {
            l.peer_attached();
        }
    }

    fn wait_frames(&self, timeout: Duration) -> Result<(), LinkFault> {
        match self {
            Self::Ipc(l) => l.wait_frames(timeout).map(|_| ()).map_err(LinkFault::from),
            Self::Stream(s) => s.wait(timeout).map_err(LinkFault::Peer),
            Self::InProcess(p) => p.wait().map_err(LinkFault::Peer),
        }
    }

    fn last_sent(&self) -> &[u8] {
        match self {
            Self::Ipc(l) => l.last_sent(),
            Self::Stream(s) => s.last_sent(),
            Self::InProcess(p) => p.last_sent(),
        }
    }

    fn receive<R>(&mut self, f: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, LinkFault> {
        match self {
            Self::Ipc(l) => Ok(l.receive(f)?),
            Self::Stream(s) => s.receive(f).map_err(LinkFault::Peer),
            Self::InProcess(p) => p.receive(f).map_err(LinkFault::Peer),
        }
    }
}

/// A frame from the fsw. By value, the telemetry (with its event stamps) the largest: one
/// frame of each kind a cycle, moved into the bench's state, so no allocation per frame.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Incoming {
    /// Actuator commands.
    Actuator(ActuatorFrame),
    /// Telemetry.
    Telemetry(FswTelemetry),
    /// Boot, heartbeat, goodbye.
    Control(ControlMessage),
    /// Verdict on the parameter table.
    Ack(ParamAck),
}

/// Why a wait on the link ended without its frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkFault {
    /// A fault of the link or of the peer, with the message the user sees.
    Peer(String),
    /// A SIGINT or SIGTERM arrived while waiting ([`super::interrupt`]).
    Interrupted(i32),
    /// The recording (`--record`) could not be written.
    Output(String),
}

impl From<IpcError> for LinkFault {
    fn from(e: IpcError) -> Self {
        Self::Peer(e.to_string())
    }
}

/// Longest silence of an fsw whose process is alive before it is declared not answering (a
/// hung fsw). Long, because a silent fsw is nearly always a slow one: a lockstep run is
/// deterministic, and a busy host must make it slower, never end it. A dead fsw is seen within
/// [`LIVENESS_POLL`] instead, from its process ([`FswProcess::check_alive`]).
pub const HUNG_PEER_TIMEOUT: Duration = Duration::from_secs(60);
/// Poll period of the fsw's liveness while waiting.
const LIVENESS_POLL: Duration = Duration::from_millis(20);

/// The bench end.
pub struct BenchLink {
    link: Transport,
    gate: SequenceGate,
    /// Frames rejected (decode failures and stale sequence numbers).
    pub rejected: u32,
    /// Busy-poll instead of blocking waits.
    pub spin: bool,
    /// Waits end on a SIGINT or SIGTERM (off for the shutdown exchange).
    pub interruptible: bool,
    recorder: Option<std::io::BufWriter<std::fs::File>>,
}

fn decode_as<T: Frame>(
    bytes: &[u8],
    wrap: fn(T) -> Incoming,
) -> Result<(u32, Incoming), DecodeError> {
    frame::decode::<T>(bytes).map(|(h, v)| (h.sequence, wrap(v)))
}

fn decode_incoming(bytes: &[u8]) -> Result<(u32, Incoming), DecodeError> {
    let (header, _, _) = peek_header(bytes)?;
    match header.kind {
        FrameKind::Actuator => decode_as(bytes, Incoming::Actuator),
        FrameKind::Telemetry => decode_as(bytes, Incoming::Telemetry),
        FrameKind::Control => decode_as(bytes, Incoming::Control),
        FrameKind::ParamAck => decode_as(bytes, Incoming::Ack),
        other => Err(DecodeError::WrongKind { found: other as u8 }),
    }
}

impl BenchLink {
    /// Opens the bench side of run `run_id`: `spin` busy-polls (no wake-ups), `block` waits on
    /// the event at once, neither spins a bounded time first ([`Link::wait_frames`]).
    pub fn open(run_id: &str, spin: bool, block: bool) -> Result<Self, LinkFault> {
        let link = Link::open(run_id, Side::Bench)?;
        let link = match (spin, block) {
            (true, _) => link.without_wakeups(),
            (false, true) => link.blocking(),
            (false, false) => link,
        };
        Ok(Self {
            link: Transport::Ipc(Box::new(link)),
            gate: SequenceGate::default(),
            rejected: 0,
            spin,
            interruptible: true,
            recorder: None,
        })
    }

    /// The bench end of a byte stream to the processor-in-the-loop target.
    pub fn over_stream(stream: StreamLink) -> Self {
        Self {
            link: Transport::Stream(stream),
            gate: SequenceGate::default(),
            rejected: 0,
            spin: false,
            interruptible: true,
            recorder: None,
        }
    }

    /// The bench end of a flight program booted in this process.
    pub fn in_process() -> Result<Self, LinkFault> {
        Ok(Self {
            link: Transport::InProcess(Box::new(InProcessFsw::boot().map_err(LinkFault::Peer)?)),
            gate: SequenceGate::default(),
            rejected: 0,
            spin: false,
            interruptible: true,
            recorder: None,
        })
    }

    /// Whether the peer announces its boot (the host fsw does, and so does the one in this
    /// process; the target is booted once it has opened the stream).
    pub fn peer_announces_boot(&self) -> bool {
        matches!(self.link, Transport::Ipc(_) | Transport::InProcess(_))
    }

    /// Records every frame sent to the fsw into `path`, in the format of [`interfaces::record`]
    /// (the firmware replays it).
    pub fn record_to(&mut self, path: &std::path::Path) -> Result<(), LinkFault> {
        let file = interfaces::host::files::create_output(path).map_err(|e| {
            LinkFault::Output(format!(
                "cannot create the recording {}: {e}",
                interfaces::host::files::shown(path)
            ))
        })?;
        self.recorder = Some(std::io::BufWriter::new(file));
        Ok(())
    }

    /// Sends a frame.
    pub fn send<T: Frame>(&mut self, payload: &T, sim_time_ns: u64) -> Result<(), LinkFault> {
        self.link.send(payload, sim_time_ns)?;
        self.record_last()
    }

    /// Sends `payload` damaged on the bus (fault injection, DESIGN §12): with `corrupt` one
    /// payload byte flipped (the CRC fails), else a one-byte stub in its slot (a lost frame
    /// in lockstep: the fsw runs its cycle on held inputs). Recorded as sent.
    pub fn send_damaged<T: Frame>(
        &mut self,
        payload: &T,
        sim_time_ns: u64,
        corrupt: bool,
    ) -> Result<(), LinkFault> {
        let mut buf = [0u8; interfaces::WIRE_CAPACITY];
        let n = frame::encode(payload, 0, sim_time_ns, &mut buf)
            .map_err(|e| LinkFault::Output(format!("encoding a damaged frame: {e:?}")))?;
        let bytes = if corrupt {
            let at = frame::HEADER_LEN + (n - frame::HEADER_LEN - frame::TRAILER_LEN) / 2;
            buf[at] ^= 0x5A;
            &buf[..n]
        } else {
            &buf[..1]
        };
        self.link.send_raw(bytes)?;
        self.record_last()
    }

    fn record_last(&mut self) -> Result<(), LinkFault> {
        if let Some(rec) = &mut self.recorder {
            use std::io::Write;
            let bytes = self.link.last_sent();
            let len = interfaces::record::prefix(bytes.len()).ok_or_else(|| {
                LinkFault::Output(format!(
                    "a frame of {} bytes cannot be recorded",
                    bytes.len()
                ))
            })?;
            rec.write_all(&len)
                .and_then(|()| rec.write_all(bytes))
                .map_err(|e| LinkFault::Output(format!("writing the recording: {e}")))?;
        }
        Ok(())
    }

    /// The fsw has booted (its end is open): see [`Link::peer_attached`].
    pub fn peer_attached(&self) {
        self.link.peer_attached();
    }

    /// Flushes the recording, if any.
    pub fn finish_recording(&mut self) -> Result<(), LinkFault> {
        if let Some(rec) = &mut self.recorder {
            use std::io::Write;
            rec.flush()
                .map_err(|e| LinkFault::Output(format!("writing the recording: {e}")))?;
        }
        Ok(())
    }

    /// The next good frame already received, if any; bad ones are counted and skipped.
    pub fn try_next(&mut self) -> Result<Option<Incoming>, LinkFault> {
        loop {
            let Some(decoded) = self.link.receive(decode_incoming)? else {
                return Ok(None);
            };
            match decoded {
                Ok((seq, incoming)) if self.gate.accept(seq) => return Ok(Some(incoming)),
                _ => self.rejected += 1,
            }
        }
    }

    /// Waits for the first frame `pick` turns into a value (others are dropped); fails when the
    /// fsw dies or stays silent for `timeout`. `what` and `cycle` go into the message.
    pub fn await_frame<T>(
        &mut self,
        fsw: &mut FswProcess,
        timeout: Duration,
        what: &str,
        cycle: Option<u32>,
        mut pick: impl FnMut(Incoming) -> Option<T>,
    ) -> Result<T, LinkFault> {
        let start = Instant::now();
        let mut last_liveness = start;
        loop {
            while let Some(incoming) = self.try_next()? {
                if let Some(v) = pick(incoming) {
                    return Ok(v);
                }
            }
            if self.interruptible
                && let Some(signal) = interfaces::host::signals::pending()
            {
                return Err(LinkFault::Interrupted(signal));
            }
            let now = Instant::now();
            if now.duration_since(last_liveness) >= LIVENESS_POLL {
                last_liveness = now;
                if let Err(how) = fsw.check_alive() {
                    return Err(LinkFault::Peer(format!(
                        "fsw{} {how} {}",
                        pid_text(fsw),
                        after(cycle)
                    )));
                }
            }
            if now.duration_since(start) >= timeout {
                return Err(LinkFault::Peer(format!(
                    "fsw{} stopped answering: no {what} within {:.1} s {} (its process is alive)",
                    pid_text(fsw),
                    timeout.as_secs_f64(),
                    after(cycle)
                )));
            }
            if self.spin {
                std::hint::spin_loop();
            } else {
                // A signal interrupts the wait (EINTR): that is a wake-up, and the loop above
                // ends on the signal when interruptible.
                if let Err(e) = self.link.wait_frames(LIVENESS_POLL)
                    && interfaces::host::signals::pending().is_none()
                {
                    return Err(e);
                }
            }
        }
    }
}

fn pid_text(fsw: &FswProcess) -> String {
    fsw.pid().map(|p| format!(" (pid {p})")).unwrap_or_default()
}

fn after(cycle: Option<u32>) -> String {
    match cycle {
        Some(c) => format!("after cycle {c}"),
        None => "before the first cycle".into(),
    }
}
