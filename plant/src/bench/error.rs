//! Why a run did not complete ([`RunError`]) and the exit code of each reason ([`exit_code`]).

use interfaces::host::signals as interrupt;

use super::link::LinkFault;
use super::summary::Outcome;

/// Exit codes of `plant run`, one per [`RunError`] variant (`plant --help` and the README list
/// them).
pub mod exit_code {
    /// Bad command line, scenario, run id or output directory; nothing was started.
    pub const USAGE: u8 = 2;
    /// The flight program died, went silent, or the link failed.
    pub const PEER_FAULT: u8 = 3;
    /// The flight program refused the parameter table.
    pub const TABLE_REFUSED: u8 = 4;
    /// An output (telemetry, summary, recording, output directory) could not be written.
    pub const OUTPUT_IO: u8 = 5;
    /// The simulation diverged (a state became non-finite).
    pub const PHYSICS: u8 = 6;
    // Stopped by a signal: `interfaces::host::signals::exit_code` (128 + its number).
}

/// Why a run did not complete; each variant has its own exit code ([`exit_code`]).
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// Bad command line, scenario, run id or output directory (2).
    Usage(String),
    /// The flight program died, stopped answering, or the link failed (3).
    PeerFault(String),
    /// The flight program refused the parameter table (4).
    TableRefused(String),
    /// An output could not be written (5).
    OutputIo(String),
    /// The simulation diverged: the message names the state and the time (6).
    Physics(String),
    /// SIGINT or SIGTERM (128 + signal).
    Interrupted {
        /// Signal number.
        signal: i32,
        /// What was stopped where.
        message: String,
    },
}

impl RunError {
    /// The run stopped by `signal`, at a cycle boundary.
    pub fn interrupted(signal: i32) -> Self {
        Self::Interrupted {
            signal,
            message: format!("interrupted by {}", interrupt::name(signal)),
        }
    }

    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Self::Usage(_) => exit_code::USAGE,
            Self::PeerFault(_) => exit_code::PEER_FAULT,
            Self::TableRefused(_) => exit_code::TABLE_REFUSED,
            Self::OutputIo(_) => exit_code::OUTPUT_IO,
            Self::Physics(_) => exit_code::PHYSICS,
            Self::Interrupted { signal, .. } => interrupt::exit_code(*signal),
        }
    }

    /// The message for the user.
    pub fn message(&self) -> &str {
        match self {
            Self::Usage(m)
            | Self::PeerFault(m)
            | Self::TableRefused(m)
            | Self::OutputIo(m)
            | Self::Physics(m)
            | Self::Interrupted { message: m, .. } => m,
        }
    }

    /// Whether the run itself ended this way (the flight program, the link, the table or the
    /// physics), rather than its outputs' disk or a signal to the bench: what flying the same
    /// run again reproduces.
    pub fn is_of_the_run(&self) -> bool {
        !matches!(self, Self::OutputIo(_) | Self::Interrupted { .. })
    }

    /// The outcome (`summary.json`, a campaign's `runs.csv`) of a run that ended on this error.
    pub fn outcome(&self) -> Outcome {
        match self {
            Self::Usage(_) => Outcome::Refused,
            Self::PeerFault(_) => Outcome::Fault,
            Self::TableRefused(_) => Outcome::TableRefused,
            Self::OutputIo(_) => Outcome::OutputError,
            Self::Physics(_) => Outcome::Diverged,
            Self::Interrupted { .. } => Outcome::Interrupted,
        }
    }

    /// The same error with `message` instead of its own.
    pub fn with_message(&self, message: String) -> Self {
        match self {
            Self::Usage(_) => Self::Usage(message),
            Self::PeerFault(_) => Self::PeerFault(message),
            Self::TableRefused(_) => Self::TableRefused(message),
            Self::OutputIo(_) => Self::OutputIo(message),
            Self::Physics(_) => Self::Physics(message),
            Self::Interrupted { signal, .. } => Self::Interrupted {
                signal: *signal,
                message,
            },
        }
    }
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for RunError {}

impl From<LinkFault> for RunError {
    fn from(f: LinkFault) -> Self {
        match f {
            LinkFault::Peer(m) => Self::PeerFault(m),
            LinkFault::Interrupted(signal) => Self::interrupted(signal),
            LinkFault::Output(m) => Self::OutputIo(m),
        }
    }
}

/// Stops a loop at a cycle boundary when a signal came: every cycle before is complete.
pub fn check_interrupt() -> Result<(), RunError> {
    match interrupt::pending() {
        None => Ok(()),
        Some(signal) => Err(RunError::interrupted(signal)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_error_has_its_own_exit_code_and_outcome() {
        let empty = String::new;
        let errors = [
            RunError::Usage(empty()),
            RunError::PeerFault(empty()),
            RunError::TableRefused(empty()),
            RunError::OutputIo(empty()),
            RunError::Physics(empty()),
            RunError::interrupted(interrupt::SIGINT),
            RunError::interrupted(interrupt::SIGTERM),
        ];
        let codes = errors.each_ref().map(RunError::code);
        assert_eq!(codes, [2, 3, 4, 5, 6, 130, 143]);
        let outcomes = errors.each_ref().map(|e| e.outcome().to_string());
        assert_eq!(
            outcomes,
            [
                "refused",
                "fault",
                "table_refused",
                "output_error",
                "diverged",
                "interrupted",
                "interrupted"
            ]
        );
        assert_eq!(errors[5].message(), "interrupted by SIGINT");
    }
}
