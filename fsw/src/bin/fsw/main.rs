//! `fsw`: the flight program as its own process. The core steps; this binary only reaches the
//! "hardware" through iceoryx2 and paces the cycles (lockstep on the bench's frames, or real
//! time on absolute deadlines), DESIGN §2.

mod lockstep;
mod realtime;
mod replay;
mod session;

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
    #[arg(long, required_unless_present = "replay")]
    run_id: Option<String>,
    /// Busy-poll the link instead of blocking on events.
    #[arg(long, conflicts_with = "block")]
    spin: bool,
    /// Block on the bench's event at once, without spinning a bounded time first.
    #[arg(long)]
    block: bool,
    /// Pin this process to a CPU.
    #[arg(long)]
    cpu: Option<usize>,
    /// Real time at normal priority (SCHED_OTHER, no memory lock) instead of SCHED_FIFO.
    #[arg(long)]
    sched_other: bool,
    /// Seconds to wait for the first frame of the bench (finite, > 0).
    #[arg(long, default_value_t = 60.0, value_parser = parse_wait_s, allow_hyphen_values = true)]
    wait_bench_s: f64,
    /// Replay a recording of the bench's frames (`plant run --record FILE`) through the core,
    /// without the bench, and write the frames the core answers into --replay-out.
    #[arg(
        long,
        value_name = "FILE",
        requires = "replay_out",
        conflicts_with = "run_id"
    )]
    replay: Option<std::path::PathBuf>,
    /// Output of --replay: every frame the core emits, as `[u16 LE length][frame]` records.
    #[arg(long, value_name = "FILE", requires = "replay")]
    replay_out: Option<std::path::PathBuf>,
    /// Stop --replay after this many minor cycles (default: the whole recording; at least 1).
    #[arg(long, value_name = "N", requires = "replay", value_parser = clap::value_parser!(u32).range(1..))]
    replay_max_cycles: Option<u32>,
}

/// `--wait-bench-s`: a finite number of seconds > 0.
fn parse_wait_s(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s}: allowed a finite number of seconds > 0")),
    }
}

/// Exit status of a bad command line or run id, or a link that cannot be opened: nothing ran.
const EXIT_USAGE: u8 = 2;
/// Exit status of a session that ended on a fault of the link or of the bench.
const EXIT_PEER_FAULT: u8 = 3;

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let (Some(input), Some(output)) = (&cli.replay, &cli.replay_out) {
        return match replay::run(input, output, cli.replay_max_cycles.unwrap_or(u32::MAX)) {
            Ok(summary) => {
                interfaces::host::console::out_line(format_args!("{summary}"));
                ExitCode::SUCCESS
            }
            Err(e) => {
                interfaces::host::console::err_line(format_args!("fsw: replay: {e}"));
                ExitCode::from(e.code())
            }
        };
    }
    let Some(run_id) = cli.run_id.as_deref() else {
        // clap requires --run-id unless --replay (which requires --replay-out) is given.
        interfaces::host::console::err_line(format_args!("fsw: --run-id is required"));
        return ExitCode::from(EXIT_USAGE);
    };
    if !interfaces::ipc::valid_run_id(run_id) {
        interfaces::host::console::err_line(format_args!(
            "fsw: --run-id {run_id:?}: {}",
            interfaces::ipc::RUN_ID_RULE
        ));
        return ExitCode::from(EXIT_USAGE);
    }
    if let Err(e) = interfaces::host::signals::install() {
        interfaces::host::console::err_line(format_args!("fsw: warning: {e}"));
    }
    if let Some(cpu) = cli.cpu
        && let Err(e) = pin_to_cpu(cpu)
    {
        interfaces::host::console::err_line(format_args!("fsw: warning: {e}"));
    }
    let link = match Link::open(run_id, Side::Fsw) {
        Ok(l) if cli.spin => l.without_wakeups(),
        Ok(l) if cli.block => l.blocking(),
        Ok(l) => l,
        Err(e) => {
            interfaces::host::console::err_line(format_args!(
                "fsw: cannot open the link of run {run_id}: {e}"
            ));
            return ExitCode::from(EXIT_USAGE);
        }
    };
    match lockstep::serve(link, &cli, run_id) {
        Ok(()) => ExitCode::SUCCESS,
        Err(session::ServeError::Fault(e)) => {
            interfaces::host::console::err_line(format_args!("fsw: {e}"));
            ExitCode::from(EXIT_PEER_FAULT)
        }
        Err(session::ServeError::Interrupted { signal, cycle }) => {
            interfaces::host::console::err_line(format_args!(
                "fsw: interrupted by {} after cycle {cycle}",
                interfaces::host::signals::name(signal)
            ));
            ExitCode::from(interfaces::host::signals::exit_code(signal))
        }
    }
}
