//! The flight program's process as the bench sees it: a child it started, one started by
//! hand in another terminal (`--attach`), or none: the flight program in the bench's own
//! process (`--transport in-process`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use interfaces::host::process_alive;

/// The fsw process.
pub enum FswProcess {
    /// Started by the bench.
    Child(Child),
    /// Started by hand; its pid is learnt from its boot message.
    Attached {
        /// Pid from the boot message.
        pid: Option<u32>,
    },
    /// No process of its own: the flight program is stepped in the bench's process, alive as
    /// long as the bench is.
    InProcess,
}

/// Where the `fsw` binary is: `explicit`, else next to the running `plant` binary.
pub fn locate_fsw(explicit: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = explicit {
        return Ok(p.to_path_buf());
    }
    let me = std::env::current_exe().map_err(|e| format!("cannot locate the plant binary: {e}"))?;
    let candidate = me.with_file_name(format!("fsw{}", std::env::consts::EXE_SUFFIX));
    if candidate.is_file() {
        Ok(candidate)
    } else {
        Err(format!(
            "fsw binary not found at {} (build it with `cargo build --release -p fsw`, or pass --fsw PATH)",
            candidate.display()
        ))
    }
}

impl FswProcess {
    /// Starts `exe` for run `run_id` with extra arguments.
    ///
    /// The child gets a process group of its own, so a Ctrl-C in the terminal (SIGINT to the
    /// foreground group) reaches the bench only: the bench then stops at a cycle boundary and
    /// tells the fsw to shut down, instead of both dying at once mid-cycle. Should the bench
    /// itself die, the fsw still ends on its peer timeout.
    pub fn spawn(exe: &Path, run_id: &str, extra: &[String]) -> Result<Self, String> {
        use std::os::unix::process::CommandExt;
        let child = Command::new(exe)
            .arg(format!("--run-id={run_id}"))
            .args(extra)
            .stdin(Stdio::null())
            .process_group(0)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        Ok(Self::Child(child))
    }

    /// Pid, if known; none in-process (there is no flight program process: `summary.json`'s
    /// `plant_pid` is the one process).
    pub fn pid(&self) -> Option<u32> {
        match self {
            Self::Child(c) => Some(c.id()),
            Self::Attached { pid } => *pid,
            Self::InProcess => None,
        }
    }

    /// `Err` with how it ended when the process is gone.
    pub fn check_alive(&mut self) -> Result<(), String> {
        match self {
            Self::Child(c) => match c.try_wait() {
                Ok(None) => Ok(()),
                Ok(Some(status)) => Err(describe_exit(status)),
                Err(e) => Err(format!("cannot query: {e}")),
            },
            Self::Attached { pid: Some(pid) } => {
                if process_alive(*pid) {
                    Ok(())
                } else {
                    Err("exited".into())
                }
            }
            Self::Attached { pid: None } | Self::InProcess => Ok(()),
        }
    }

    /// A child's exit code once it has exited (after [`Self::finish`]).
    pub fn exit_code(&mut self) -> Option<i32> {
        match self {
            Self::Child(c) => c.try_wait().ok().flatten().and_then(|s| s.code()),
            Self::Attached { .. } | Self::InProcess => None,
        }
    }

    /// Asks a child to stop (SIGTERM): for a flight program that does not read the link yet.
    pub fn terminate(&mut self) {
        if let Self::Child(c) = self
            && let Ok(pid) = libc::pid_t::try_from(c.id())
            && matches!(c.try_wait(), Ok(None))
        {
            // SAFETY: a plain signal to our own child, which has not been reaped (so its pid
            // names no other process).
            unsafe { libc::kill(pid, libc::SIGTERM) };
        }
    }

    /// Waits up to `timeout` for the process to exit; kills a child that does not.
    pub fn finish(&mut self, timeout: std::time::Duration) -> Option<String> {
        let Self::Child(c) = self else { return None };
        let start = std::time::Instant::now();
        // The fsw exits within a millisecond or two of its goodbye: poll from 50 µs, doubling
        // up to 5 ms, so a short run does not wait out a long sleep.
        let mut nap = std::time::Duration::from_micros(50);
        while start.elapsed() < timeout {
            match c.try_wait() {
                Ok(Some(status)) if status.success() => return None,
                Ok(Some(status)) => return Some(describe_exit(status)),
                Ok(None) => {
                    std::thread::sleep(nap);
                    nap = (nap * 2).min(std::time::Duration::from_millis(5));
                }
                Err(e) => return Some(format!("cannot query: {e}")),
            }
        }
        let _ = c.kill();
        let _ = c.wait();
        Some(format!(
            "did not exit within {:.1} s and was killed",
            timeout.as_secs_f64()
        ))
    }
}

impl Drop for FswProcess {
    /// A child still running when the bench gives up (an early error) is not left behind.
    fn drop(&mut self) {
        if let Self::Child(c) = self
            && matches!(c.try_wait(), Ok(None))
        {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn describe_exit(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => "ended".into(),
    }
}
