//! SIGINT and SIGTERM, and lines for the user that never panic.
//!
//! The handlers only record the signal (signal-hook); the serving loops poll it and end with
//! `128 + signal`, dropping the link so the run's iceoryx2 resources go with them. This matters
//! for an fsw started by hand (`plant run --attach`): an fsw the bench starts has a process
//! group of its own, so a terminal's Ctrl-C reaches only the bench, which then shuts the fsw
//! down through the control exchange at a cycle boundary.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};

static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// Installs the handlers.
pub fn install() -> Result<(), String> {
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(sig, &SIGNAL, sig as usize)
            .map_err(|e| format!("cannot handle {}: {e}", name(sig)))?;
    }
    Ok(())
}

/// The signal received, if any.
pub fn pending() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => i32::try_from(s).ok(),
    }
}

/// `SIGINT`, `SIGTERM`, or `signal N`.
pub fn name(sig: i32) -> String {
    match sig {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        other => format!("signal {other}"),
    }
}

/// One line on stdout; a closed pipe (`| head`) is ignored instead of panicking.
pub fn say(args: fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_fmt(args).and_then(|()| out.write_all(b"\n"));
}

/// One line on stderr; a closed pipe is ignored instead of panicking.
pub fn tell(args: fmt::Arguments<'_>) {
    let mut out = std::io::stderr().lock();
    let _ = out.write_fmt(args).and_then(|()| out.write_all(b"\n"));
}
