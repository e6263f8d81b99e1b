//! Keeping the thread pool's other workers awake through a run.
//!
//! A step is a string of short parallel loops with serial work between them (the cell list's
//! counts, the pair schedule, the checks). A rayon worker that finds no work goes to sleep after
//! a few dozen yields, and waking it for the next loop costs tens of microseconds on a virtual
//! machine: at 24,000 fluid particles on two threads, about a quarter of each 3.5 ms step. While
//! [`repeat_with_workers_awake`] runs, the other workers instead keep looking for work (and run what they
//! find), as OpenMP's active wait policy does. Scheduling does not change any result: every
//! parallel loop gives bitwise the same output on any thread and in any order.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long a waiting worker may find no work before it leaves the wait and goes back to rayon's
/// own sleep (so a long serial stretch, or a run nested in other parallel work, does not hold it
/// spinning); the next repetition calls it back.
const LONGEST_IDLE: Duration = Duration::from_millis(1);

thread_local! {
    /// Whether this worker is already in [`wait_for_work`] (further calls to wait return at once).
    static WAITING: Cell<bool> = const { Cell::new(false) };
}

/// Sets its flag when dropped, so the waiting workers are released even if the work panics.
struct Release<'a>(&'a AtomicBool);

impl Drop for Release<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// Runs pool work as it appears until `done` is set or no work came for [`LONGEST_IDLE`].
fn wait_for_work(done: &AtomicBool) {
    let mut idle_since = None;
    while !done.load(Ordering::Acquire) {
        if let Some(rayon::Yield::Executed) = rayon::yield_now() {
            idle_since = None;
            continue;
        }
        if idle_since.get_or_insert_with(Instant::now).elapsed() > LONGEST_IDLE {
            return;
        }
        std::hint::spin_loop();
    }
}

/// Calls `step` `times` times (stopping at its first error) on a worker of the current rayon
/// pool (the global one outside a pool) while the pool's other workers wait for work by polling
/// instead of sleeping; a worker that left the wait is called back before the next call. With
/// one thread the calls still run on the pool's worker: a parallel loop started from outside the
/// pool would hand its work to that worker and sleep until it is done, two thread wake-ups a
/// loop (7 % of a one-thread sedimentation run, measured).
pub(crate) fn repeat_with_workers_awake<E: Send>(
    times: u64,
    mut step: impl FnMut() -> Result<(), E> + Send,
) -> Result<(), E> {
    let threads = rayon::current_num_threads();
    if threads < 2 {
        // Runs in place when already on a worker.
        return rayon::scope(|_| (0..times).try_for_each(|_| step()));
    }
    let (done, waiting) = (AtomicBool::new(false), AtomicUsize::new(0));
    rayon::scope(|scope| {
        let caller = rayon::current_thread_index();
        let _release = Release(&done);
        for _ in 0..times {
            if waiting.load(Ordering::Acquire) + 1 < threads {
                let (done, waiting) = (&done, &waiting);
                scope.spawn_broadcast(move |_, context| {
                    if Some(context.index()) == caller || WAITING.get() {
                        return;
                    }
                    WAITING.set(true);
                    waiting.fetch_add(1, Ordering::AcqRel);
                    wait_for_work(done);
                    waiting.fetch_sub(1, Ordering::AcqRel);
                    WAITING.set(false);
                });
            }
            step()?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
    }

    #[test]
    fn every_repetition_runs_once_and_its_parallel_loops_complete() {
        for threads in [1, 2, 3] {
            let (mut sum, mut calls) = (0, 0);
            let result = pool(threads).install(|| {
                repeat_with_workers_awake(10, || -> Result<(), ()> {
                    sum += (0..100_000u64).into_par_iter().map(|i| i ^ calls).sum::<u64>();
                    calls += 1;
                    Ok(())
                })
            });
            let expected: u64 = (0..10u64).map(|k| (0..100_000u64).map(|i| i ^ k).sum::<u64>()).sum();
            assert_eq!((result, calls, sum), (Ok(()), 10, expected), "{threads} threads");
        }
    }

    #[test]
    fn runs_nested_in_parallel_work_finish() {
        // Several runs at once on one pool, each keeping the others' workers awake: the idle
        // limit lets a waiting worker go back to its own run.
        let sums: Vec<u64> = pool(2).install(|| {
            (0..4u64)
                .into_par_iter()
                .map(|k| {
                    let mut sum = 0;
                    repeat_with_workers_awake(3, || -> Result<(), ()> {
                        sum += (0..50_000u64).into_par_iter().map(|i| i + k).sum::<u64>();
                        Ok(())
                    })
                    .map(|()| sum)
                    .unwrap()
                })
                .collect()
        });
        let expected: Vec<u64> = (0..4u64).map(|k| 3 * (0..50_000u64).map(|i| i + k).sum::<u64>()).collect();
        assert_eq!(sums, expected);
    }

    #[test]
    fn an_error_stops_the_repetition() {
        let mut calls = 0;
        let result = pool(2).install(|| {
            repeat_with_workers_awake(10, || {
                calls += 1;
                if calls == 4 {
                    Err("step 4")
                } else {
                    Ok(())
                }
            })
        });
        assert_eq!((result, calls), (Err("step 4"), 4));
    }

    #[test]
    fn a_panic_in_the_work_releases_the_workers() {
        let caught = pool(2).install(|| {
            std::panic::catch_unwind(|| repeat_with_workers_awake(1, || -> Result<(), ()> { panic!("blown up") }))
        });
        assert!(caught.is_err());
        // The pool still runs parallel work afterwards.
        assert_eq!(pool(2).install(|| (0..1000u64).into_par_iter().sum::<u64>()), 499_500);
    }
}
