//! Where the processes of a run execute (DESIGN §9): the CPU the bench and the fsw share in
//! lockstep ([`lockstep_cpu`]), the CPUs of the telemetry writer, and the CPU of a campaign's
//! parallel job ([`job_cpu`]).

use std::time::Duration;

use interfaces::host::{allowed_cpus, current_cpu};

use super::options::RunOptions;

/// The CPUs of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Placement {
    /// The bench's CPU, if it is pinned.
    pub bench_cpu: Option<usize>,
    /// The fsw's CPU, if it is pinned (`--cpu` of the fsw).
    pub fsw_cpu: Option<usize>,
    /// The telemetry writer's CPUs (empty: the telemetry is written by the bench's thread).
    pub writer_cpus: Vec<usize>,
}

impl Placement {
    /// The placement of the run of `opts` (`qemu_target`: the firmware flies under QEMU);
    /// `busy` says whether another process is running ([`machine_busy`]). Read before the
    /// bench's thread is pinned (the writer's CPUs are the allowed ones but the shared one).
    pub fn of_run(opts: &RunOptions, qemu_target: bool, busy: impl FnOnce() -> bool) -> Self {
        let shared_cpu = lockstep_cpu(opts, qemu_target, busy);
        let writer_cpus: Vec<usize> = shared_cpu
            .map(|c| allowed_cpus().into_iter().filter(|&x| x != c).collect())
            .unwrap_or_default();
        // Real time with --pin: the bench on CPU 0, the fsw on CPU 1; lockstep: the shared CPU.
        let (bench_cpu, fsw_cpu) = if opts.realtime && opts.pin {
            (Some(0), Some(1))
        } else {
            (shared_cpu, shared_cpu)
        };
        Self {
            bench_cpu,
            fsw_cpu,
            writer_cpus,
        }
    }
}

/// The CPU the bench and the fsw share in a lockstep run, if they share one (DESIGN §9).
///
/// They take turns, so one CPU is enough for both: the waiting side's `sched_yield` hands the
/// CPU to the other at once, and the other CPU is left to the telemetry writer and to the
/// rest of the machine (the scheduler moves other busy processes there). On a CPU each, a
/// process busy on either CPU makes the hand-overs on it wait for its time slices; on an idle
/// machine a CPU each is faster (the bench's row and step overlap the fsw's cycle). So:
/// shared when `busy()` says another process is running ([`machine_busy`]), with `--block`,
/// when a CPU is given ([`RunOptions::cpu`]: a campaign's parallel jobs) or with `--pin` (CPU
/// 0); the CPU is the given one or the one the bench runs on now (a new process starts on the
/// idlest). Never shared: real time, `--spin` (a core per process), `--spread`, an fsw started
/// by hand, the QEMU target.
pub fn lockstep_cpu(
    opts: &RunOptions,
    qemu_target: bool,
    busy: impl FnOnce() -> bool,
) -> Option<usize> {
    if opts.realtime || opts.spin || opts.spread || opts.attach || qemu_target {
        return None;
    }
    if opts.pin {
        return Some(0);
    }
    // Blocking waits always share: the wake-up is then a local one (DESIGN §9).
    if opts.cpu.is_none() && !opts.block && !busy() {
        return None;
    }
    let allowed = allowed_cpus();
    opts.cpu
        .or_else(current_cpu)
        .filter(|c| allowed.contains(c))
        .or_else(|| allowed.first().copied())
}

/// Whether another process is running on the machine now: the kernel's count of runnable
/// tasks (`/proc/loadavg`, fourth field, this thread included) sampled 8 times over about 4 ms,
/// above 1.5 on average. Unreadable: taken as busy (sharing a CPU is the safe choice).
pub fn machine_busy() -> bool {
    let mut others = 0u32;
    for i in 0..8 {
        if i > 0 {
            std::thread::sleep(Duration::from_micros(500));
        }
        match std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|t| runnable_tasks(&t))
        {
            Some(n) => others += n.saturating_sub(1),
            None => return true,
        }
    }
    others >= 4
}

/// The runnable tasks of a `/proc/loadavg` text (`0.52 0.58 0.59 3/1029 12345`: the 3).
fn runnable_tasks(loadavg: &str) -> Option<u32> {
    let field = loadavg.split_whitespace().nth(3)?;
    field.split('/').next()?.parse::<u32>().ok()
}

/// The CPU of parallel job `job` (a campaign's, the fault matrix's): the allowed CPUs in turn,
/// so that each job's bench and fsw share a CPU of their own ([`lockstep_cpu`]).
pub fn job_cpu(job: usize) -> Option<usize> {
    let allowed = allowed_cpus();
    allowed.get(job % allowed.len().max(1)).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lockstep_shares_one_allowed_cpu_when_busy_or_told() {
        let allowed = allowed_cpus();
        let base = RunOptions::default;
        let busy = || true;
        let idle = || false;
        let shared = lockstep_cpu(&base(), false, busy).expect("busy: one CPU shared");
        assert!(allowed.contains(&shared), "{shared} not in {allowed:?}");
        assert_eq!(lockstep_cpu(&base(), false, idle), None, "idle: a CPU each");
        let pinned = RunOptions {
            pin: true,
            ..base()
        };
        assert_eq!(lockstep_cpu(&pinned, false, idle), Some(0));
        let last = *allowed.last().expect("some CPU");
        let given = RunOptions {
            cpu: Some(last),
            ..base()
        };
        assert_eq!(lockstep_cpu(&given, false, idle), Some(last));
        let blocking = RunOptions {
            block: true,
            ..base()
        };
        assert!(
            lockstep_cpu(&blocking, false, idle).is_some(),
            "--block shares"
        );
        for apart in [
            RunOptions {
                spin: true,
                ..base()
            },
            RunOptions {
                spread: true,
                ..base()
            },
            RunOptions {
                realtime: true,
                ..base()
            },
            RunOptions {
                attach: true,
                ..base()
            },
        ] {
            assert_eq!(lockstep_cpu(&apart, false, busy), None, "{apart:?}");
        }
        assert_eq!(lockstep_cpu(&base(), true, busy), None, "the QEMU target");
        assert_eq!(
            job_cpu(allowed.len()),
            allowed.first().copied(),
            "jobs wrap"
        );
    }

    #[test]
    fn real_time_pinned_puts_the_bench_on_cpu_0_and_the_fsw_on_cpu_1() {
        let opts = RunOptions {
            realtime: true,
            pin: true,
            ..RunOptions::default()
        };
        let p = Placement::of_run(&opts, false, || true);
        assert_eq!((p.bench_cpu, p.fsw_cpu), (Some(0), Some(1)));
        assert!(p.writer_cpus.is_empty(), "{p:?}");
    }

    #[test]
    fn the_runnable_tasks_are_the_fourth_fields_numerator() {
        assert_eq!(runnable_tasks("0.52 0.58 0.59 3/1029 12345\n"), Some(3));
        assert_eq!(runnable_tasks("0.52 0.58"), None);
        assert_eq!(runnable_tasks("a b c x/9 1"), None);
    }
}
