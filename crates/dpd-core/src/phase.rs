//! Running the blocks of one phase of a pair list's schedule in parallel.
//!
//! A phase's blocks are few (5-10 at 24,000 fluid particles) and each takes tens of
//! microseconds, so the thread that finishes first usually waits for another's last block. Inside
//! rayon that wait ends in sleep after a few dozen yields, and the wake-up costs about as much as
//! a block on a virtual machine. Here the threads claim blocks from the two ends of the phase
//! (the caller from the front, the others from the back) and the first to run out spins until
//! every block is done. Which thread runs a block does not change any
//! result: the blocks of a phase write disjoint particles.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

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
///
/// The calling thread takes blocks from the front of `blocks`, the others from the back, until
/// they meet: with the blocks in increasing order, the caller works on the low particle ranges
/// and the other thread on the high ones, as a parallel pass over the particles splits them
/// (its caller runs the first half), so the forces a block wrote stay in the cache of the core
/// that reads them next.
pub(crate) fn run_blocks(blocks: &[u32], run: &(impl Fn(usize) + Sync)) {
    let threads = rayon::current_num_threads().min(blocks.len());
    if threads < 2 {
        blocks.iter().for_each(|&b| run(b as usize));
        return;
    }
    let caller = rayon::current_thread_index();
    // The unclaimed blocks are `blocks[front..back]`, front in the low 32 bits, back in the high.
    let ends = AtomicU64::new((blocks.len() as u64) << 32);
    let finished = AtomicUsize::new(0);
    let claim = |from_front: bool| -> Option<usize> {
        let mut current = ends.load(Ordering::Relaxed);
        loop {
            let (front, back) = (current & u32::MAX as u64, current >> 32);
            if front >= back {
                return None;
            }
            let (next, taken) = if from_front { (current + 1, front) } else { (current - (1 << 32), back - 1) };
            match ends.compare_exchange_weak(current, next, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => return Some(taken as usize),
                Err(seen) => current = seen,
            }
        }
    };
    (0..threads).into_par_iter().with_max_len(1).for_each(|_| {
        let from_front = caller.is_none() || rayon::current_thread_index() == caller;
        while let Some(k) = claim(from_front) {
            let _finished = Finished(&finished);
            run(blocks[k] as usize);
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
