//! Running the blocks of one phase of a pair list's schedule in parallel.
//!
//! A phase's blocks are few (5-10 at 24,000 fluid particles) and each takes tens of
//! microseconds, so the thread that finishes first usually waits for another's last block. Inside
//! rayon that wait ends in sleep after a few dozen yields, and the wake-up costs about as much as
//! a block on a virtual machine. Here the threads take blocks from a shared counter and the first
//! to run out spins until every block is done. Which thread runs a block does not change any
//! result: the blocks of a phase write disjoint particles.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

/// Counts a block as finished when dropped, also when the block panics (so the waiting threads
/// are released and the panic reaches the caller).
struct Finished<'a>(&'a AtomicUsize);

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

/// Calls `run(block)` once for every entry of `blocks`, in parallel on the current rayon pool; returns
/// when all have returned.
pub(crate) fn run_blocks(blocks: &[u32], run: &(impl Fn(usize) + Sync)) {
    let threads = rayon::current_num_threads().min(blocks.len());
    if threads < 2 {
        blocks.iter().for_each(|&b| run(b as usize));
        return;
    }
    let (next, finished) = (AtomicUsize::new(0), AtomicUsize::new(0));
    (0..threads).into_par_iter().with_max_len(1).for_each(|_| {
        while let Some(&block) = blocks.get(next.fetch_add(1, Ordering::Relaxed)) {
            let _finished = Finished(&finished);
            run(block as usize);
        }
        // A thread that took no block, or whose blocks are done, waits for the others' here.
        while finished.load(Ordering::Acquire) < blocks.len() {
            std::hint::spin_loop();
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn every_block_runs_once_on_any_thread_count() {
        for threads in [1, 2, 3, 8] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let blocks: Vec<u32> = (0..37).map(|k| 3 * k + 1).collect();
            let seen = Mutex::new(Vec::new());
            pool.install(|| run_blocks(&blocks, &|b| seen.lock().unwrap().push(b as u32)));
            let mut seen = seen.into_inner().unwrap();
            seen.sort_unstable();
            assert_eq!(seen, blocks, "{threads} threads");
        }
    }

    #[test]
    fn a_panicking_block_reaches_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let blocks: Vec<u32> = (0..8).collect();
        let caught =
            pool.install(|| std::panic::catch_unwind(|| run_blocks(&blocks, &|b| assert_ne!(b, 5, "block 5 fails"))));
        assert!(caught.is_err());
    }
}
