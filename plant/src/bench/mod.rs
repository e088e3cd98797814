//! The test bench: boots the flight program, steps it against the plant, logs and judges.

pub mod diff;
pub mod fault_matrix;
pub mod fsw_process;
pub mod judge;
pub mod link;
pub mod out_dir;
pub mod pool;
pub mod run;
pub mod stream_link;
pub mod summary;
pub mod target;
pub mod telemetry_csv;
pub mod telemetry_log;

pub use run::{BenchError, RunError, RunOptions, exit_code, run};
pub use summary::{RunResult, Summary};
