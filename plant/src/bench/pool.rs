//! The worker pool of the commands that fly many runs (a campaign, the fault matrix): jobs
//! `0..jobs` taken in order by `workers` threads, each thread on a CPU of its own
//! ([`super::run::job_cpu`]), until every job is taken, a job fails or a signal is pending.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the pool gives back.
#[derive(Debug)]
pub struct Pooled<T, E> {
    /// The result of each job, by job index: `None` for a job not flown (stopped before it,
    /// or a job that gave no result).
    pub results: Vec<Option<T>>,
    /// The first failure, if a job failed: once it is set no worker starts another job.
    pub failure: Option<E>,
}

/// Runs `work(job, cpu)` for every job in `0..jobs`, `workers` (at least 1) at a time; `cpu` is
/// the CPU of the worker running it. `work` gives `Ok(Some(result))`, `Ok(None)` (no result:
/// a job skipped, or stopped by a signal) or `Err` (the first failure stops the pool). No job
/// starts once a signal is pending ([`interfaces::host::signals::pending`]).
pub fn run_jobs<T, E, F>(jobs: usize, workers: usize, work: F) -> Pooled<T, E>
where
    T: Send,
    E: Send,
    F: Fn(usize, Option<usize>) -> Result<Option<T>, E> + Sync,
{
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..jobs).map(|_| None).collect());
    let failure: Mutex<Option<E>> = Mutex::new(None);
    let failed = || failure.lock().map_or(true, |f| f.is_some());
    std::thread::scope(|s| {
        for worker in 0..workers.max(1) {
            let (next, results, failure, work) = (&next, &results, &failure, &work);
            s.spawn(move || {
                let cpu = super::run::job_cpu(worker);
                loop {
                    if interfaces::host::signals::pending().is_some() || failed() {
                        return;
                    }
                    let job = next.fetch_add(1, Ordering::SeqCst);
                    if job >= jobs {
                        return;
                    }
                    match work(job, cpu) {
                        Ok(Some(result)) => {
                            if let Ok(mut results) = results.lock()
                                && let Some(slot) = results.get_mut(job)
                            {
                                *slot = Some(result);
                            }
                        }
                        Ok(None) => {}
                        Err(e) => {
                            if let Ok(mut first) = failure.lock()
                                && first.is_none()
                            {
                                *first = Some(e);
                            }
                            return;
                        }
                    }
                }
            });
        }
    });
    Pooled {
        results: results.into_inner().unwrap_or_else(|p| p.into_inner()),
        failure: failure.into_inner().unwrap_or_else(|p| p.into_inner()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pool_gives_every_result_by_job_index() {
        let pooled: Pooled<usize, ()> =
            run_jobs(50, 3, |job, _| Ok((job % 7 != 0).then_some(job * 2)));
        assert_eq!(pooled.results.len(), 50);
        for (job, r) in pooled.results.iter().enumerate() {
            assert_eq!(*r, (job % 7 != 0).then_some(job * 2), "job {job}");
        }
        assert!(pooled.failure.is_none());
    }

    #[test]
    fn pool_stops_starting_jobs_after_the_first_failure() {
        let started = AtomicUsize::new(0);
        let pooled: Pooled<usize, String> = run_jobs(1000, 1, |job, _| {
            started.fetch_add(1, Ordering::SeqCst);
            if job == 5 {
                Err(format!("job {job}"))
            } else {
                Ok(Some(job))
            }
        });
        assert_eq!(pooled.failure.as_deref(), Some("job 5"));
        // One worker: jobs 0 to 5 started, none after the failure.
        assert_eq!(started.load(Ordering::SeqCst), 6);
        assert_eq!(pooled.results.iter().flatten().count(), 5);
    }
}
