//! SIGINT and SIGTERM to the host processes (`plant run`, and an `fsw` started by hand for
//! `plant run --attach`; an fsw the bench starts has a process group of its own, so a
//! terminal's Ctrl-C reaches only the bench, which shuts it down at a cycle boundary). `plant run`: the handlers only record the signal (signal-hook, no
//! unsafe code here); the run loops poll [`pending`] at every minor-cycle boundary and stop in
//! order: the fsw is told to shut down, the telemetry is flushed to the last completed cycle,
//! `summary.json` says `interrupted`, the run's iceoryx2 resources go, and the process exits
//! with `128 + signal` (130 for SIGINT, 143 for SIGTERM), as shells report a signal.
//!
//! A second signal while the first is being handled ends the process at once with the same
//! code: the escape hatch when the orderly stop itself hangs.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

pub use signal_hook::consts::{SIGINT, SIGTERM};

static SIGNAL: AtomicUsize = AtomicUsize::new(0);
static SEEN: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// Installs the handlers of SIGINT and SIGTERM (once per process).
pub fn install() -> Result<(), String> {
    INSTALLED
        .get_or_init(|| {
            for sig in [SIGINT, SIGTERM] {
                let register = || -> std::io::Result<()> {
                    // Registration order is execution order: the immediate exit only fires when
                    // an earlier signal already set SEEN.
                    signal_hook::flag::register_conditional_shutdown(
                        sig,
                        i32::from(exit_code(sig)),
                        &SEEN,
                    )?;
                    signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize)?;
                    signal_hook::flag::register(sig, &SEEN)?;
                    Ok(())
                };
                register().map_err(|e| format!("cannot handle {}: {e}", name(sig)))?;
            }
            Ok(())
        })
        .clone()
}

/// The signal received, if any.
pub fn pending() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => i32::try_from(s).ok(),
    }
}

/// The exit status of a process stopped by `sig`: 128 + its number, as shells report a signal
/// (130 SIGINT, 143 SIGTERM); 128 for a number outside 1..=127.
pub fn exit_code(sig: i32) -> u8 {
    u8::try_from(sig)
        .ok()
        .filter(|s| (1..=127).contains(s))
        .map_or(128, |s| 128 + s)
}

/// `SIGINT`, `SIGTERM`, or `signal N`.
pub fn name(sig: i32) -> String {
    match sig {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        other => format!("signal {other}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_exits_with_128_plus_its_number() {
        assert_eq!(exit_code(SIGINT), 130);
        assert_eq!(exit_code(SIGTERM), 143);
        assert_eq!(exit_code(0), 128);
        assert_eq!(exit_code(200), 128);
        assert_eq!(exit_code(-1), 128);
    }
}
