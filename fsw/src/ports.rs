//! Ports: how the core reaches its hardware (DESIGN §1, STYLE 11).
//!
//! The host binary implements them over iceoryx2, the firmware over drivers, the tests in
//! memory. The core calls each exactly once per minor cycle, in the order read, command,
//! telemetry.

use interfaces::{ActuatorFrame, FswTelemetry, SensorFrame};

/// What arrived on the sensor port this minor cycle.
// No allocation in the core: the frame travels by value, once per cycle.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorInput {
    /// A frame that passed the transport's checks (magic, version, CRC, sequence).
    Fresh(SensorFrame),
    /// Nothing arrived in time.
    Missing,
    /// Something arrived and was refused by the decoder.
    Rejected,
}

/// The hardware seen by the flight program.
pub trait Ports {
    /// The sensor frame of this minor cycle.
    fn read_sensors(&mut self) -> SensorInput;
    /// Sends the commands of this minor cycle.
    fn command(&mut self, frame: &ActuatorFrame);
    /// Sends the telemetry of this minor cycle.
    fn telemetry(&mut self, tm: &FswTelemetry);
}
