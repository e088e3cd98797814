//! The core's ports on the host: the sensor input of this cycle in, the commands and telemetry
//! kept until the binary stamps and sends them.

use fsw::{Ports, SensorInput};
use interfaces::{ActuatorFrame, FswTelemetry};

/// One cycle's worth of port traffic.
pub struct HostPorts {
    /// Input the core reads this cycle (taken once).
    pub input: Option<SensorInput>,
    /// Commands the core wrote.
    pub command: Option<ActuatorFrame>,
    /// Telemetry the core wrote.
    pub telemetry: Option<FswTelemetry>,
}

impl HostPorts {
    /// Ports carrying `input` for the coming cycle.
    pub fn with_input(input: SensorInput) -> Self {
        Self {
            input: Some(input),
            command: None,
            telemetry: None,
        }
    }
}

impl Ports for HostPorts {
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
