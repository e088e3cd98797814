//! Which end of the link a process is: named by the transport (`ipc.rs`) and by the doorbell
//! both ends share (`doorbell.rs`), so neither needs the other for it.

/// Which end of the link this process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The simulator and test bench (time master in lockstep).
    Bench,
    /// The flight program.
    Fsw,
}
