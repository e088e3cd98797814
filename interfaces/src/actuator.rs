//! Actuator frame, fsw to bench, once per minor cycle (DESIGN §3).

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::all_finite_fields;
use crate::frame::{Frame, FrameKind};

/// Number of RACS thrusters: two clusters of three (§2.3).
pub const RACS_THRUSTERS: usize = 6;

/// Commands for one minor cycle, held by the bench until the next frame.
///
/// TVC channel y deflects the thrust so that its component along -y_body is
/// `thrust * sin(tvc_cmd_rad[0])`; channel z likewise along -z_body. With the body aligned on
/// the reference frame this is the paper's `delta` of §6.2 (B = -F [1, l1]) in each plane.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, MaxSize)]
pub struct ActuatorFrame {
    /// Minor cycle index these commands answer.
    pub cycle: u32,
    /// TVC deflection commands [channel y, channel z], rad.
    pub tvc_cmd_rad: [f64; 2],
    /// RACS thruster on-times within the coming minor cycle, from its start, s.
    pub racs_on_time_s: [f64; RACS_THRUSTERS],
    /// Engine valve command.
    pub engine_on: bool,
    /// Fire the tether cutter (latched by the bench).
    pub tether_cut: bool,
}
all_finite_fields!(ActuatorFrame {
    tvc_cmd_rad,
    racs_on_time_s
});

impl Frame for ActuatorFrame {
    const KIND: FrameKind = FrameKind::Actuator;
    const VERSION: u8 = 1;
}

// The worst case of every field (postcard's maximum varint and option sizes) fits one wire buffer.
const _: () =
    assert!(crate::frame::max_frame_len::<ActuatorFrame>() <= crate::frame::WIRE_CAPACITY);

/// RACS thruster layout (§2.3), the contract between the bench's thruster model and the flight
/// program's allocation. Cluster A sits at `(-x_r, +y_a, 0)` and cluster B at `(-x_r, -y_a, 0)`
/// in body axes from the AVUM centre of mass, `x_r` the pitch arm and `y_a` the roll arm
/// (scenario and parameter table). Each entry: cluster sign of y (`+1` A, `-1` B) and the unit
/// direction of the force the thruster exerts on the vehicle, body axes.
///
/// Pairs give pure torques: roll+ `{0, 3}`, roll- `{1, 4}`, pitch+ `{0, 4}`, pitch- `{1, 3}`;
/// single thrusters give yaw: `2` yaw+ and `5` yaw- (with a net lateral force).
pub const RACS_LAYOUT: [(f64, [f64; 3]); RACS_THRUSTERS] = [
    (1.0, [0.0, 0.0, 1.0]),
    (1.0, [0.0, 0.0, -1.0]),
    (1.0, [0.0, -1.0, 0.0]),
    (-1.0, [0.0, 0.0, -1.0]),
    (-1.0, [0.0, 0.0, 1.0]),
    (-1.0, [0.0, 1.0, 0.0]),
];
