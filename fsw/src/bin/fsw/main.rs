//! `fsw`: the flight program as its own process. The core steps; this binary only reaches the
//! "hardware" through iceoryx2 and paces the cycles (lockstep on the bench's frames, or real
//! time on absolute deadlines), DESIGN §2.

mod host_ports;
mod lockstep;
mod realtime;

use std::process::ExitCode;

use clap::Parser;
use interfaces::host::pin_to_cpu;
use interfaces::ipc::{Link, Side};

/// Command line of the flight program.
#[derive(Parser, Debug)]
#[command(
    name = "fsw",
    about = "Flight program of the tethered-debris de-orbit (host build)"
)]
pub struct Cli {
    /// Run id shared with the bench (`plant run` prints it with --attach).
    #[arg(long)]
    run_id: String,
    /// Busy-poll the link instead of blocking on events.
    #[arg(long)]
    spin: bool,
    /// Pin this process to a CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Seconds to wait for the first frame of the bench.
    #[arg(long, default_value_t = 60.0)]
    wait_bench_s: f64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(cpu) = cli.cpu
        && let Err(e) = pin_to_cpu(cpu)
    {
        eprintln!("fsw: warning: {e}");
    }
    let link = match Link::open(&cli.run_id, Side::Fsw) {
        Ok(l) if cli.spin => l.without_wakeups(),
        Ok(l) => l,
        Err(e) => {
            eprintln!("fsw: cannot open the link of run {}: {e}", cli.run_id);
            return ExitCode::from(2);
        }
    };
    match lockstep::serve(link, &cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fsw: {e}");
            ExitCode::from(3)
        }
    }
}
