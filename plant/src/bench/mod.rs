//! The test bench: boots the flight program, steps it against the plant, logs and judges.
//!
//! A run ([`run()`]) in the order it happens: its options ([`options`]) and errors ([`error`]),
//! where its processes execute ([`cpu`]), its output directory ([`out_dir`], [`run_naming`]),
//! what flies beside the bench ([`launch`]), the flight ([`session`]), what its end says
//! ([`verdict`]) and what it writes ([`summary`], [`telemetry_log`]).

pub mod cpu;
pub mod diff;
pub mod error;
pub mod fault_matrix;
pub mod fsw_process;
mod in_process;
pub mod judge;
mod launch;
pub mod link;
pub mod options;
pub mod out_dir;
pub mod pool;
pub mod run;
pub mod run_naming;
mod session;
pub mod stream_link;
pub mod summary;
pub mod target;
pub mod telemetry_csv;
pub mod telemetry_log;
pub mod verdict;

pub use error::{RunError, exit_code};
pub use options::RunOptions;
pub use run::run;
pub use summary::{RunResult, Summary};
