//! Boot, heartbeat and shutdown exchange, and the answer to a parameter upload (DESIGN §3).

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::finite::AllFinite;
use crate::frame::{Frame, FrameKind};
use crate::params::ParamError;

/// A process-level message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub enum ControlMessage {
    /// Fsw to bench: booted, ports open, waiting for the parameter table.
    Booted {
        /// Process id of the fsw process.
        pid: u32,
    },
    /// Bench to fsw: run in real time, minor cycle k starting at CLOCK_MONOTONIC
    /// `epoch_monotonic_ns + k * minor_cycle`; the fsw wakes `fsw_offset_ns` after that.
    StartRealtime {
        /// CLOCK_MONOTONIC of sim time 0, ns.
        epoch_monotonic_ns: u64,
        /// Wake-up offset of the fsw after each cycle start, ns.
        fsw_offset_ns: u64,
        /// Cycles to run.
        cycles: u32,
    },
    /// Either way: alive (real-time mode, and while waiting).
    Heartbeat,
    /// Bench to fsw: end the run and exit.
    Shutdown,
    /// Fsw to bench: shutting down after `Shutdown`, last cycle run.
    Goodbye {
        /// Last minor cycle the fsw ran.
        last_cycle: u32,
    },
}

impl AllFinite for ControlMessage {
    fn all_finite(&self) -> bool {
        true
    }
}

impl Frame for ControlMessage {
    const KIND: FrameKind = FrameKind::Control;
    const VERSION: u8 = 1;
}

/// Fsw to bench: the verdict on a parameter upload.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct ParamAck {
    /// Table version the fsw expects.
    pub expected_version: u8,
    /// `None`: accepted and armed; `Some`: refused for this reason.
    pub refusal: Option<ParamError>,
}

impl AllFinite for ParamAck {
    fn all_finite(&self) -> bool {
        // Refusal bounds are reports, not inputs: infinities are allowed there.
        true
    }
}

impl Frame for ParamAck {
    const KIND: FrameKind = FrameKind::ParamAck;
    const VERSION: u8 = 2;
}

// The worst case of every field (postcard's maximum varint and option sizes) fits one wire buffer.
const _: () =
    assert!(crate::frame::max_frame_len::<ControlMessage>() <= crate::frame::WIRE_CAPACITY);

// The worst case of every field (postcard's maximum varint and option sizes) fits one wire buffer.
const _: () = assert!(crate::frame::max_frame_len::<ParamAck>() <= crate::frame::WIRE_CAPACITY);
