//! The uplink: one frame from the bench, decoded and sequence-gated as the flight program sees
//! it (DESIGN §3). Shared by the host binary (lockstep and real time) and by [`crate::replay`]
//! (the host replay and the firmware), so every one of them accepts and rejects alike.

use interfaces::frame::{self, peek_header};
use interfaces::{ControlMessage, FrameKind, ParamTable, SensorFrame, SequenceGate};

use crate::ports::SensorInput;

/// What one frame from the bench carries for the flight program; `P` is what became of a
/// parameter table (see [`classify_with`]).
// The frames travel by value, once per cycle; no allocation in the core.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Uplink<P> {
    /// A sensor frame (or a rejected one) for the next cycle, with its sim time, ns.
    Sensor(SensorInput, u64),
    /// The parameter table (or what the caller made of it).
    Params(P),
    /// A control message.
    Control(ControlMessage),
    /// Nothing usable (counted by the core as a rejected input when it was a sensor frame).
    Ignored,
}

/// One frame from the bench with its parameter table decoded by value (the host binary).
pub type Received = Uplink<ParamTable>;

/// Decodes one frame from the bench, applying the sequence gate.
pub fn classify(bytes: &[u8], gate: &mut SequenceGate) -> Received {
    classify_with(bytes, gate, |b| {
        frame::decode::<ParamTable>(b).ok().map(|(_, t)| t)
    })
}

/// [`classify`] with the parameter table left to `params`: called with the frame's bytes only
/// for a fresh parameter-upload frame, it decodes the table where it likes (e.g. in place, in
/// its own stack frame, so the 1 KB table does not travel in the result) and returns what
/// became of it, `None` when the table does not decode (the frame is then `Ignored`).
pub fn classify_with<P>(
    bytes: &[u8],
    gate: &mut SequenceGate,
    params: impl FnOnce(&[u8]) -> Option<P>,
) -> Uplink<P> {
    let Ok((header, _, _)) = peek_header(bytes) else {
        // Damaged beyond its header: most likely a sensor frame, the bench's steady traffic.
        return Uplink::Sensor(SensorInput::Rejected, 0);
    };
    let fresh = gate.accept(header.sequence);
    match header.kind {
        FrameKind::Sensor => match frame::decode::<SensorFrame>(bytes) {
            Ok((h, s)) if fresh => Uplink::Sensor(SensorInput::Fresh(s), h.sim_time_ns),
            _ => Uplink::Sensor(SensorInput::Rejected, header.sim_time_ns),
        },
        FrameKind::ParamUpload if fresh => params(bytes).map_or(Uplink::Ignored, Uplink::Params),
        FrameKind::Control => match frame::decode::<ControlMessage>(bytes) {
            Ok((_, c)) if fresh => Uplink::Control(c),
            _ => Uplink::Ignored,
        },
        _ => Uplink::Ignored,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::WIRE_CAPACITY;

    #[test]
    fn repeated_sensor_frame_is_rejected_and_damage_counts_as_sensor() {
        let mut gate = SequenceGate::default();
        let mut buf = [0u8; WIRE_CAPACITY];
        let n = frame::encode(&SensorFrame::default(), 3, 60, &mut buf).expect("fits");
        assert!(matches!(
            classify(&buf[..n], &mut gate),
            Received::Sensor(SensorInput::Fresh(_), 60)
        ));
        assert_eq!(
            classify(&buf[..n], &mut gate),
            Received::Sensor(SensorInput::Rejected, 60)
        );
        assert_eq!(
            classify(&buf[..5], &mut gate),
            Received::Sensor(SensorInput::Rejected, 0)
        );
        let n = frame::encode(&ControlMessage::Shutdown, 4, 0, &mut buf).expect("fits");
        assert_eq!(
            classify(&buf[..n], &mut gate),
            Received::Control(ControlMessage::Shutdown)
        );
    }
}
