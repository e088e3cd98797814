//! Control laws (§4.4, §4.5, DESIGN §6): the TVC law of the boost and the RACS laws with
//! their pulse-width modulation, and [`law`], the one rule that says which of them flies in
//! which mode and what each falls back to. All run every minor cycle (20 ms,
//! [`crate::schedule`]). Pure functions of their inputs; the executive wires them.

pub mod law;
pub mod pwm;
pub mod racs;
pub mod tvc;
