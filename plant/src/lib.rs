//! The bench process (DESIGN §1), in three parts that never mix:
//! - [`sim`]: the simulator: dynamics of AVUM, debris and tether, Earth and atmosphere,
//!   re-entry propagation, sensors, initial state (DESIGN §5);
//! - [`bench`]: the test bench: boots the flight program, steps it over the link, logs and
//!   judges the run (DESIGN §2, §3, §5); it meets the flight program only through frames;
//! - [`ground`]: the ground tools: linear analysis and LQR design, ignition target, IIP table,
//!   `plant check`, plots (DESIGN §7); the only part that may call the flight program's own
//!   pure functions, since what it designs must match what flies.
//!
//! [`scenario`] is what all three read: the scenario files and their validation (DESIGN §10);
//! [`campaign`] flies many dispersed scenarios through the bench (DESIGN §11).

pub mod bench;
pub mod campaign;
pub mod ground;
pub mod scenario;
pub mod sim;
pub mod timing;

/// `println!` that stops quietly on a closed stdout ([`interfaces::host::console`]).
#[macro_export]
macro_rules! stdout_line {
    ($($arg:tt)*) => { interfaces::host::console::out_line(format_args!($($arg)*)) };
}

/// `eprintln!` that stops quietly on a closed stderr ([`interfaces::host::console`]).
#[macro_export]
macro_rules! stderr_line {
    ($($arg:tt)*) => { interfaces::host::console::err_line(format_args!($($arg)*)) };
}
