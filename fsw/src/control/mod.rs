//! Control laws (§4.4, §4.5, DESIGN §6): the TVC law of the boost and the RACS laws with
//! their pulse-width modulation. Pure functions of their inputs; the executive wires them.

pub mod pwm;
pub mod racs;
pub mod tvc;
