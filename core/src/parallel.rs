//! Independent jobs on threads where there are threads (not on wasm32), in turn where not.

/// A piece of work that shares nothing with the others.
pub type Job<'a> = Box<dyn FnOnce() + Send + 'a>;

/// Jobs, each on a thread of its own where there are threads (the per-source and per-arm
/// sums of a million rows, the parts of a long list's sort), one after the other where not.
pub fn run_all(jobs: Vec<Job<'_>>) {
    #[cfg(not(target_arch = "wasm32"))]
    if jobs.len() > 1 {
        return std::thread::scope(|scope| {
            for job in jobs {
                scope.spawn(job);
            }
        });
    }
    jobs.into_iter().for_each(|job| job());
}
