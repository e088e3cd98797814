//! Host-side runtime shared by both processes (DESIGN §2, §9): the monotonic clock, sleeping to
//! absolute deadlines, real-time scheduling where permitted, CPU pinning, percentiles, SIGINT and
//! SIGTERM ([`signals`]), whether two paths are one file ([`paths`]), files read and written
//! safely ([`files`]), lines for the user that never panic ([`console`]), the peer process's
//! liveness ([`peer`]) and which end of the link a process is ([`side`]).
#![allow(unsafe_code)] // libc calls, each one a thin wrapper with its result checked.

pub mod console;
pub mod doorbell;
pub mod files;
pub mod paths;
pub mod peer;
pub mod side;
pub mod signals;

/// CLOCK_MONOTONIC now, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    (ts.tv_sec as u64) * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns` (no drift accumulates), the
/// last `spin_ns` of it spent polling the clock to cut the wake-up lateness. Returns the
/// lateness of the wake-up, ns.
pub fn sleep_until_ns(deadline_ns: u64, spin_ns: u64) -> u64 {
    let sleep_to = deadline_ns.saturating_sub(spin_ns);
    if monotonic_ns() < sleep_to {
        let ts = libc::timespec {
            tv_sec: (sleep_to / 1_000_000_000) as libc::time_t,
            tv_nsec: (sleep_to % 1_000_000_000) as libc::c_long,
        };
        // SAFETY: valid timespec; interrupted sleeps are simply retried by the spin below.
        unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                core::ptr::null_mut(),
            )
        };
    }
    let mut now = monotonic_ns();
    while now < deadline_ns {
        core::hint::spin_loop();
        now = monotonic_ns();
    }
    now - deadline_ns
}

/// Asks for SCHED_FIFO at `priority` and locks memory; returns one warning line per refusal.
pub fn enter_realtime(priority: i32) -> Vec<String> {
    let mut warnings = Vec::new();
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: plain syscalls on the calling process with valid arguments.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        warnings.push(format!(
            "warning: SCHED_FIFO refused ({}); running at normal priority",
            std::io::Error::last_os_error()
        ));
    }
    // SAFETY: as above.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        warnings.push(format!(
            "warning: mlockall refused ({}); memory may page",
            std::io::Error::last_os_error()
        ));
    }
    warnings
}

/// Pins the calling thread (and the processes it starts from now on) to CPU `cpu`.
pub fn pin_to_cpu(cpu: usize) -> Result<(), String> {
    set_affinity(&[cpu]).map_err(|e| format!("cannot pin to CPU {cpu}: {e}"))
}

/// Restricts the calling thread to `cpus` (and the processes it starts from now on).
pub fn set_affinity(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET stays within it (indices checked).
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        for &cpu in cpus {
            if cpu >= libc::CPU_SETSIZE as usize {
                return Err(format!(
                    "CPU {cpu} is beyond the {} a set holds",
                    libc::CPU_SETSIZE
                ));
            }
            libc::CPU_SET(cpu, &mut set);
        }
        if libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(std::io::Error::last_os_error().to_string());
        }
    }
    Ok(())
}

/// The CPUs the process may run on (its main thread's set, whatever other threads were pinned
/// to), in increasing order; empty if it cannot be read.
pub fn allowed_cpus() -> Vec<usize> {
    // SAFETY: a zeroed cpu_set_t is a valid out-buffer; CPU_ISSET reads within it; getpid
    // cannot fail.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        let size = core::mem::size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(libc::getpid(), size, &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &set))
            .collect()
    }
}

/// The CPU the calling thread runs on now, if the kernel says.
pub fn current_cpu() -> Option<usize> {
    // SAFETY: no arguments; returns -1 on failure.
    usize::try_from(unsafe { libc::sched_getcpu() }).ok()
}

/// Whether process `pid` exists.
pub fn process_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only checks for existence and permission.
    unsafe { libc::kill(pid, 0) == 0 }
}

/// Nearest-rank percentiles of a sample set: the percentile at fraction `p` is the smallest
/// sample with at least `p` of the samples at or below it, `x[ceil(p n) - 1]` of the samples
/// sorted ascending (the smallest for `p` = 0). The one percentile rule of the workspace (the
/// run's timing, a campaign's statistics).
#[derive(Debug, Clone, Copy)]
pub struct NearestRank<'a> {
    sorted: &'a [f64],
}

impl<'a> NearestRank<'a> {
    /// Sorts `samples` in place (ascending, [`f64::total_cmp`]) and ranks them.
    pub fn sort(samples: &'a mut [f64]) -> Self {
        samples.sort_by(f64::total_cmp);
        Self { sorted: samples }
    }

    /// The percentile at fraction `p` (0 to 1), in the samples' unit; `None` without samples.
    pub fn at(&self, p: f64) -> Option<f64> {
        let n = self.sorted.len();
        let i = ((p * n as f64).ceil() as usize).clamp(1, n.max(1)) - 1;
        self.sorted.get(i).copied()
    }

    /// The largest sample; `None` without samples.
    pub fn max(&self) -> Option<f64> {
        self.sorted.last().copied()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }
}

/// p50, p99, p99.9 and maximum of a sample set, in the samples' unit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest sample.
    pub max: f64,
    /// Number of samples.
    pub count: usize,
}

impl Percentiles {
    /// Nearest-rank percentiles ([`NearestRank`]) of `samples` (sorted in place); all zero when
    /// empty.
    pub fn of(samples: &mut [f64]) -> Self {
        let ranked = NearestRank::sort(samples);
        let at = |p: f64| ranked.at(p).unwrap_or_default();
        Self {
            p50: at(0.50),
            p99: at(0.99),
            p999: at(0.999),
            max: ranked.max().unwrap_or_default(),
            count: ranked.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let mut v: Vec<f64> = (1..=1000).map(f64::from).collect();
        let p = Percentiles::of(&mut v);
        assert_eq!(
            (p.p50, p.p99, p.p999, p.max, p.count),
            (500.0, 990.0, 999.0, 1000.0, 1000)
        );
        assert_eq!(Percentiles::of(&mut []), Percentiles::default());
        let mut v = [3.0, 1.0, 2.0];
        let ranked = NearestRank::sort(&mut v);
        assert_eq!(
            (
                ranked.at(0.0),
                ranked.at(0.5),
                ranked.at(0.67),
                ranked.at(1.0)
            ),
            (Some(1.0), Some(2.0), Some(3.0), Some(3.0))
        );
        assert_eq!(NearestRank::sort(&mut []).at(0.5), None);
    }
}
