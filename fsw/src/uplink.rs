//! The uplink: one frame from the bench, decoded and sequence-gated as the flight program sees
//! it (DESIGN §3). Shared by the host binary (lockstep and real time) and by [`crate::replay`]
//! (the host replay and the firmware), so every one of them accepts and rejects alike.

use interfaces::frame::{self, peek_header};
use interfaces::{ControlMessage, FrameKind, ParamTable, SensorFrame, SequenceGate};

use crate::ports::SensorInput;

/// What one frame from the bench carries for the flight program.
// The frames travel by value, once per cycle; no allocation in the core.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Received {
    /// A sensor frame (or a rejected one) for the next cycle, with its sim time, ns.
    Sensor(SensorInput, u64),
    /// The parameter table.
    Params(ParamTable),
    /// A control message.
    Control(ControlMessage),
    /// Nothing usable (counted by the core as a rejected input when it was a sensor frame).
    Ignored,
}

/// Decodes one frame from the bench, applying the sequence gate.
pub fn classify(bytes: &[u8], gate: &mut SequenceGate) -> Received {
    let Ok((header, _, _)) = peek_header(bytes) else {
        // Damaged beyond its header: most likely a sensor frame, the bench's steady traffic.
        return Received::Sensor(SensorInput::Rejected, 0);
    };
    let fresh = gate.accept(header.sequence);
    match header.kind {
        FrameKind::Sensor => match frame::decode::<SensorFrame>(bytes) {
            Ok((h, s)) if fresh => Received::Sensor(SensorInput::Fresh(s), h.sim_time_ns),
            _ => Received::Sensor(SensorInput::Rejected, header.sim_time_ns),
        },
        FrameKind::ParamUpload => match frame::decode::<ParamTable>(bytes) {
            Ok((_, t)) if fresh => Received::Params(t),
            _ => Received::Ignored,
        },
        FrameKind::Control => match frame::decode::<ControlMessage>(bytes) {
            Ok((_, c)) if fresh => Received::Control(c),
            _ => Received::Ignored,
        },
        _ => Received::Ignored,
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
