//! The worker pool: the few low-priority threads on which surrogate rebuilds, calibrations and
//! diagnoses run, off the event loops (docs/design.md §Fleet). One node has its own; a container
//! of gearboxes shares one among all of them, so that 500 gearboxes cost a handful of threads
//! instead of seven each. The pool is a rayon pool: a job's parallel parts (PCE fits, MCMC
//! chains) run on the same threads, so they never take the cores of the event loops beyond the
//! pool's size.

use std::sync::Arc;

/// Threads at nice 10 (Linux) that run the jobs of every rebuild worker and diagnosis worker
/// given it.
pub struct WorkerPool {
    pool: rayon::ThreadPool,
    threads: usize,
}

impl std::fmt::Debug for WorkerPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WorkerPool")
            .field("threads", &self.threads)
            .finish()
    }
}

impl WorkerPool {
    /// A pool of `threads` (at least one) threads named `worker`.
    pub fn new(threads: usize) -> Result<Arc<Self>, String> {
        let threads = threads.max(1);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|_| "worker".into())
            .start_handler(|_| lower_priority())
            .build()
            .map_err(|e| format!("cannot start the worker pool: {e}"))?;
        Ok(Arc::new(Self { pool, threads }))
    }

    /// Runs `job` on a pool thread, when one is free.
    pub fn spawn(&self, job: impl FnOnce() + Send + 'static) {
        self.pool.spawn(job);
    }

    /// How many threads it has [-].
    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// Lowers this thread's scheduling priority (nice 10 on Linux), so that a calibration running
/// beside the event loops does not delay their predictions.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority on the calling thread (tid from gettid) changes only its nice value.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn jobs_run_on_at_most_the_pools_threads() {
        let pool = WorkerPool::new(2).unwrap();
        let (tx, rx) = mpsc::channel();
        for k in 0..16 {
            let tx = tx.clone();
            pool.spawn(move || {
                let name = std::thread::current().name().map(str::to_string);
                tx.send((k, name, std::thread::current().id())).unwrap();
            });
        }
        drop(tx);
        let got: Vec<_> = rx.iter().collect();
        assert_eq!(got.len(), 16);
        assert!(got.iter().all(|(_, n, _)| n.as_deref() == Some("worker")));
        let ids: std::collections::HashSet<_> = got.iter().map(|(_, _, id)| *id).collect();
        assert!(!ids.is_empty() && ids.len() <= 2, "{} threads", ids.len());
    }
}
