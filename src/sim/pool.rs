//! Where a fleet's parallel steps run: on a thread pool of their own, with the stepping loop
//! itself on one of its threads.
//!
//! A loop on a thread outside the pool hands every step to the pool and sleeps until the pool's
//! threads are done, then is woken: two wake-ups across threads per step, each of them tens of
//! microseconds when a virtual CPU has to be woken. With the loop on a pool thread, a step's
//! parallel loop starts on that thread at once and the others join in by stealing its work.
//! Each vehicle steps on its own, so the results do not depend on where or on how many threads.

/// Runs `f` on a thread of a new pool (as many threads as the global pool would have, named
/// `NAME-N`); the calling thread waits for it. If the pool cannot be built, or the caller is
/// already on a pool thread, `f` runs here.
pub fn on_own_pool<R: Send>(name: &'static str, f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        return f(); // already in a pool (a test's or a caller's, with its own thread count)
    }
    match rayon::ThreadPoolBuilder::new()
        .thread_name(move |i| format!("{name}-{i}"))
        .build()
    {
        Ok(pool) => pool.install(f),
        Err(e) => {
            tracing::warn!("no thread pool for {name} ({e}); stepping on the shared one");
            f()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn the_work_runs_on_a_pool_thread_and_keeps_an_enclosing_pools_threads() {
        let (index, name) = on_own_pool("unit", || {
            let name = std::thread::current().name().map(str::to_string);
            (rayon::current_thread_index(), name)
        });
        assert!(index.is_some());
        assert!(name.is_some_and(|n| n.starts_with("unit-")));
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let threads = one.install(|| on_own_pool("unit", rayon::current_num_threads));
        assert_eq!(threads, 1);
        let sum: u64 = on_own_pool("unit", || (1..=1000u64).into_par_iter().sum());
        assert_eq!(sum, 500_500);
    }
}
