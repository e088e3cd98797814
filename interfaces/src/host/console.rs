//! Lines for the user on stdout and stderr that never panic.
//!
//! `println!` panics when stdout is a closed pipe (`plant run ... | head -1`, `fsw ... | head`): Rust ignores
//! SIGPIPE, so the write fails with `BrokenPipe`. These helpers treat a broken pipe as the
//! reader having seen enough: further lines on that stream are dropped and the program goes on.
//! Resetting SIGPIPE to its default instead would kill the bench in the middle of a run (for
//! instance at the `--attach` prompt) and leave the flight program, the run's iceoryx2
//! resources and an unfinished `summary.json` behind: what a clean failure must not do.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);
static STDERR_CLOSED: AtomicBool = AtomicBool::new(false);

fn line(closed: &AtomicBool, out: &mut dyn Write, args: fmt::Arguments<'_>) {
    if closed.load(Ordering::Relaxed) {
        return;
    }
    let written = out
        .write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    if written.is_err() {
        // A closed pipe, a full disk, a revoked terminal: nobody reads this stream any more.
        closed.store(true, Ordering::Relaxed);
    }
}

/// One line on stdout (plant's `say!`).
pub fn out_line(args: fmt::Arguments<'_>) {
    line(&STDOUT_CLOSED, &mut std::io::stdout().lock(), args);
}

/// One line on stderr (plant's `tell!`).
pub fn err_line(args: fmt::Arguments<'_>) {
    line(&STDERR_CLOSED, &mut std::io::stderr().lock(), args);
}
