//! Plant dynamics (DESIGN §5): Earth gravity, the AVUM and the debris as rigid bodies in ECI, the
//! tether between them, and the AVUM's engine, TVC and RACS.

pub mod engine;
pub mod gravity;
pub mod state;
pub mod tether;
pub mod world;

pub use world::{BodyInit, Derived, HeldCommands, PhysicsError, PlantParams, World};
