//! What flies the scenario beside the bench: the host fsw (started by the bench or by hand) over
//! iceoryx2, the same flight program in the bench's process (`--transport in-process`), or the
//! firmware under QEMU over a byte stream (processor in the loop).

// `RunError` is returned by value beside the link and the process it names.
#![allow(clippy::result_large_err)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use super::error::RunError;
use super::fsw_process::FswProcess;
use super::link::BenchLink;
use super::options::{FswTransport, RunOptions};
use super::out_dir::TARGET_CONSOLE_FILE;
use super::stream_link::{StreamLink, StreamPaths};
use super::target::{TargetReport, parse_report, spawn_qemu};

/// The flight program started for a run, and the link to it.
pub(super) struct Launched {
    /// The link, recording when `--record` asks.
    pub link: BenchLink,
    /// Its process.
    pub fsw: FswProcess,
    /// The QEMU target's pipes and console (`--fsw-target qemu`).
    pub pil: Option<PilTarget>,
}

/// Starts what flies the run `run_id`: the firmware `firmware` under QEMU, else the flight
/// program in this process (`--transport in-process`), else the host fsw `fsw_exe` (on
/// `fsw_cpu`), or waits for one started by hand when there is none.
pub(super) fn launch(
    opts: &RunOptions,
    firmware: Option<&Path>,
    fsw_exe: Option<PathBuf>,
    run_id: &str,
    out_dir: &Path,
    fsw_cpu: Option<usize>,
) -> Result<Launched, RunError> {
    let mut launched = match firmware {
        Some(image) => {
            let (link, fsw, target) = start_target(image, run_id, out_dir)?;
            Launched {
                link,
                fsw,
                pil: Some(target),
            }
        }
        None if opts.transport == FswTransport::InProcess => Launched {
            link: BenchLink::in_process().map_err(RunError::from)?,
            fsw: FswProcess::InProcess,
            pil: None,
        },
        None => Launched {
            link: BenchLink::open(run_id, opts.spin, opts.block).map_err(RunError::from)?,
            fsw: spawn_host_fsw(fsw_exe, opts, run_id, fsw_cpu)?,
            pil: None,
        },
    };
    if let Some(path) = &opts.record {
        launched.link.record_to(path).map_err(RunError::from)?;
    }
    Ok(launched)
}

/// The host fsw for the run: started by the bench, or by hand (`--attach`).
fn spawn_host_fsw(
    fsw_exe: Option<PathBuf>,
    opts: &RunOptions,
    run_id: &str,
    fsw_cpu: Option<usize>,
) -> Result<FswProcess, RunError> {
    Ok(if let Some(exe) = fsw_exe {
        let mut extra = Vec::new();
        if opts.spin {
            extra.push("--spin".to_string());
        }
        if opts.block {
            extra.push("--block".to_string());
        }
        if let Some(cpu) = fsw_cpu {
            extra.push("--cpu".to_string());
            extra.push(cpu.to_string());
        }
        if opts.sched_other {
            extra.push("--sched-other".to_string());
        }
        FswProcess::spawn(&exe, run_id, &extra).map_err(RunError::Usage)?
    } else {
        crate::stderr_line!(
            "plant: waiting for a flight program: start `fsw --run-id {run_id}` in another terminal"
        );
        FswProcess::Attached { pid: None }
    })
}

/// The processor-in-the-loop target of a run: its pipes' directory and its console.
pub(super) struct PilTarget {
    dir: PathBuf,
    console: PathBuf,
}

impl PilTarget {
    /// The target's report from its console, once it has exited; the pipes go.
    pub(super) fn finish(self, exit_status: Option<i32>) -> TargetReport {
        let text = std::fs::read_to_string(&self.console).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&self.dir);
        TargetReport {
            exit_status,
            ..parse_report(&text)
        }
    }
}

/// Boots QEMU on `image` with the run's pipes (in a directory of the system's temporary one:
/// QEMU's semihosting command line cannot carry every output path) and connects to it.
fn start_target(
    image: &Path,
    run_id: &str,
    out_dir: &Path,
) -> Result<(BenchLink, FswProcess, PilTarget), RunError> {
    let dir = std::env::temp_dir().join(format!("plant-pil-{run_id}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)
        .map_err(|e| RunError::OutputIo(format!("cannot create {}: {e}", dir.display())))?;
    let paths = StreamPaths::create(&dir).map_err(|e| {
        RunError::OutputIo(format!("cannot create the pipes in {}: {e}", dir.display()))
    })?;
    let target = PilTarget {
        dir,
        console: out_dir.join(TARGET_CONSOLE_FILE),
    };
    let mut fsw = spawn_qemu(image, &paths, &target.console).map_err(RunError::Usage)?;
    let stream = StreamLink::connect(&paths, Duration::from_secs(10), || fsw.check_alive())
        .map_err(|e| RunError::PeerFault(format!("the QEMU target: {e}")))?;
    Ok((BenchLink::over_stream(stream), fsw, target))
}
