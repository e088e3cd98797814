//! The test bench: boots the flight program, steps it against the plant, logs and judges.

pub mod fsw_process;
pub mod judge;
pub mod link;
pub mod run;
pub mod telemetry_log;

pub use run::{BenchError, RunOptions, RunResult, run};
