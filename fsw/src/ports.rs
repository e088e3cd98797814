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

/// Ports holding one cycle's traffic in memory: the input the core reads, the commands and
/// telemetry it writes, for the caller to send afterwards (host binary, replay, tests).
#[derive(Debug, Clone, Copy)]
pub struct CyclePorts {
    /// Input the core reads this cycle (taken once).
    pub input: Option<SensorInput>,
    /// Commands the core wrote.
    pub command: Option<ActuatorFrame>,
    /// Telemetry the core wrote.
    pub telemetry: Option<FswTelemetry>,
}

impl CyclePorts {
    /// Ports carrying `input` for the coming cycle.
    pub fn with_input(input: SensorInput) -> Self {
        Self {
            input: Some(input),
            command: None,
            telemetry: None,
        }
    }
}

impl Ports for CyclePorts {
    fn read_sensors(&mut self) -> SensorInput {
        self.input.take().unwrap_or(SensorInput::Missing)
    }
    fn command(&mut self, frame: &ActuatorFrame) {
        self.command = Some(*frame);
    }
    fn telemetry(&mut self, tm: &FswTelemetry) {
        self.telemetry = Some(*tm);
    }
}
