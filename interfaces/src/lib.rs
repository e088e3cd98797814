//! Frames exchanged by the flight program (`fsw`) and the bench (`plant`), DESIGN §3.
//!
//! Every frame is a postcard payload in a fixed-size buffer behind a header (magic, version,
//! kind, sequence, sim time) and a CRC-32 trailer; see [`frame`]. One file per frame kind.
//! The decoder never panics: every malformed input is an error value.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
// The flight core never panics (DESIGN §3, STYLE 9): no unwrap, expect, panic or unchecked
// indexing outside the tests.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

pub mod actuator;
pub mod control;
pub mod crc32;
pub mod finite;
pub mod frame;
#[cfg(feature = "ipc")]
pub mod host;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod params;
pub mod record;
pub mod sensor;
pub mod telemetry;

pub use actuator::{ActuatorFrame, RACS_LAYOUT, RACS_THRUSTERS};
pub use control::{ControlMessage, ParamAck};
pub use frame::{DecodeError, EncodeError, Frame, FrameKind, Header, SequenceGate, WIRE_CAPACITY};
pub use params::{
    GuidanceMode, IIP_POLY_EXPONENTS, IIP_POLY_TERMS, IIP_POLY_VARS, IgnitionMode,
    IipCorrectionTable, IipCutoffRule, IipPass, ParamError, ParamField, ParamTable, TVC_GAIN_LEN,
};
pub use sensor::{EquipmentStatus, GnssFix, IrsSample, SensorFrame};
pub use telemetry::{FlightMode, FswTelemetry};
