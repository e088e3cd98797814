//! The bench process: plant dynamics, sensors and actuators, the two-process run with the flight
//! program, and the ground analysis (DESIGN §1, §5, §7).

pub mod analysis;
pub mod bench;
pub mod campaign;
pub mod check;
pub mod design;
pub mod dynamics;
pub mod earth;
pub mod fonts;
pub mod ignition;
pub mod initial;
pub mod plot;
pub mod reentry;
pub mod rng;
pub mod scenario;
pub mod sensors;
