//! Running the blocks of a pair list's schedule in parallel.
//!
//! A phase's blocks are few (5-16 at 24,000-32,000 particles) and each takes tens of
//! microseconds. With a barrier between phases, the thread that finishes a phase first waits
//! for another's last block, once per phase. Here it goes on with the next phase instead: a
//! block may start as soon as every block of an earlier phase that can touch one of its
//! particles has finished. Each particle therefore still receives its contributions phase by
//! phase, in the schedule's order, so no result depends on which thread ran what, or when.
//!
//! Threads claim blocks from the two ends of the current phase (the caller from the front, the
//! others from the back) and move to the next phase when it has none left; the first to run out
//! of blocks spins until every block is done (inside rayon a wait ends in sleep after a few dozen
//! yields, and the wake-up costs about as much as a block on a virtual machine).

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use rayon::prelude::*;

/// A schedule of blocks in phases: the blocks of one phase touch disjoint particles.
pub(crate) trait Schedule: Sync {
    /// Number of phases.
    fn phase_count(&self) -> usize;
    /// The blocks of phase `p`, each a number below [`Schedule::block_count`].
    fn phase(&self, p: usize) -> &[u32];
    /// Number of blocks.
    fn block_count(&self) -> usize;
    /// Whether blocks `a` and `b` may touch the same particle (true is always safe).
    fn may_share(&self, a: usize, b: usize) -> bool;
}

/// Per-block marks of which blocks of the current run have finished, kept between runs so a run
/// allocates nothing: a run is numbered, and a block is done when its mark holds the number.
#[derive(Debug, Default)]
pub(crate) struct BlockMarks {
    finished_in: Vec<AtomicU64>,
    runs: u64,
}

impl BlockMarks {
    /// Starts a run over `blocks` blocks; returns its number.
    fn begin(&mut self, blocks: usize) -> u64 {
        if self.finished_in.len() < blocks {
            self.finished_in.resize_with(blocks, AtomicU64::default);
        }
        self.runs += 1;
        self.runs
    }
}

/// Marks a block as finished when dropped, also when the block panics (so the waiting threads
/// are released and the panic reaches the caller).
struct Finished<'a> {
    mark: &'a AtomicU64,
    run: u64,
    count: &'a AtomicUsize,
}

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.mark.store(self.run, Ordering::Release);
        self.count.fetch_add(1, Ordering::Release);
    }
}

/// The unclaimed blocks as one word: the phase in the high 18 bits, then the back and the front
/// of its unclaimed range (`phase(p)[front..back]`) in 23 bits each (a list of u32 indices has
/// fewer than 2²³ blocks of [`crate::PairList::BLOCK`]).
#[derive(Clone, Copy)]
struct Cursor(u64);

impl Cursor {
    const FIELD: u64 = (1 << 23) - 1;
    const PHASES: usize = 1 << 18;

    fn new(phase: usize, front: usize, back: usize) -> Self {
        Self((phase as u64) << 46 | (back as u64) << 23 | front as u64)
    }

    fn phase(self) -> usize {
        (self.0 >> 46) as usize
    }

    fn back(self) -> usize {
        (self.0 >> 23 & Self::FIELD) as usize
    }

    fn front(self) -> usize {
        (self.0 & Self::FIELD) as usize
    }
}

/// Calls `run(block)` once for every block of `schedule`, in parallel on the current rayon pool;
/// returns when all have returned. A block starts only after every block of an earlier phase
/// that may share a particle with it has returned (its writes visible), so each particle sees
/// the blocks that touch it in phase order on any number of threads. `marks` is scratch.
///
/// The calling thread takes blocks from the front of each phase, the others from the back, until
/// they meet: with each phase's blocks in increasing order, the caller works on the low particle
/// ranges and the other thread on the high ones, as a parallel pass over the particles splits
/// them (its caller runs the first half), so the forces a block wrote stay in the cache of the
/// core that reads them next. (A schedule too large for [`Cursor`], 2¹⁸ phases or a phase of
/// 2²³ blocks, runs on the calling thread.)
pub(crate) fn run_schedule(schedule: &impl Schedule, marks: &mut BlockMarks, run: &(impl Fn(usize) + Sync)) {
    let phases = schedule.phase_count();
    let blocks: usize = (0..phases).map(|p| schedule.phase(p).len()).sum();
    let threads = rayon::current_num_threads().min(blocks);
    let fits = phases < Cursor::PHASES && (0..phases).all(|p| schedule.phase(p).len() as u64 <= Cursor::FIELD);
    if threads < 2 || !fits {
        (0..phases).flat_map(|p| schedule.phase(p)).for_each(|&b| run(b as usize));
        return;
    }
    let this_run = marks.begin(schedule.block_count());
    let marks = &marks.finished_in;
    let caller = rayon::current_thread_index();
    let cursor = AtomicU64::new(Cursor::new(0, 0, schedule.phase(0).len()).0);
    let finished = AtomicUsize::new(0);
    // The next block for a thread (from the front of the current phase or its back), with its
    // phase; None when every block is claimed.
    let claim = |from_front: bool| -> Option<(usize, usize)> {
        let mut current = Cursor(cursor.load(Ordering::Relaxed));
        loop {
            let (phase, front, back) = (current.phase(), current.front(), current.back());
            if phase >= phases {
                return None;
            }
            let (next, taken) = if front >= back {
                // This phase is all claimed: open the next one.
                let len = if phase + 1 < phases { schedule.phase(phase + 1).len() } else { 0 };
                (Cursor::new(phase + 1, 0, len), None)
            } else if from_front {
                (Cursor::new(phase, front + 1, back), Some(front))
            } else {
                (Cursor::new(phase, front, back - 1), Some(back - 1))
            };
            match cursor.compare_exchange_weak(current.0, next.0, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => match taken {
                    Some(k) => return Some((phase, schedule.phase(phase)[k] as usize)),
                    None => current = next,
                },
                Err(seen) => current = Cursor(seen),
            }
        }
    };
    // Waits until every block of an earlier phase that may share a particle with `block` is done.
    // All of them are claimed by now (a phase opens only when the one before is all claimed), and
    // a thread waits only for blocks of earlier phases than its own, so the waits end.
    let wait_for_earlier = |phase: usize, block: usize| {
        for earlier in (0..phase).rev() {
            for &other in schedule.phase(earlier) {
                let other = other as usize;
                if schedule.may_share(block, other) {
                    while marks[other].load(Ordering::Acquire) != this_run {
                        std::hint::spin_loop();
                    }
                }
            }
        }
    };
    (0..threads).into_par_iter().with_max_len(1).for_each(|_| {
        let from_front = caller.is_none() || rayon::current_thread_index() == caller;
        while let Some((phase, block)) = claim(from_front) {
            let _finished = Finished { mark: &marks[block], run: this_run, count: &finished };
            wait_for_earlier(phase, block);
            run(block);
        }
        // A thread that took no block, or whose blocks are done, waits for the others' here.
        while finished.load(Ordering::Acquire) < blocks {
            std::hint::spin_loop();
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Blocks on a line, each touching itself and its neighbours within `reach` (wrapping around),
    /// in phases by a greedy colouring as the pair list's builder does.
    struct Ring {
        blocks: usize,
        reach: usize,
        offsets: Vec<usize>,
        order: Vec<u32>,
    }

    impl Ring {
        fn new(blocks: usize, reach: usize) -> Self {
            let mut phases: Vec<Vec<u32>> = Vec::new();
            let mut ring = Self { blocks, reach, offsets: vec![0], order: Vec::new() };
            for b in 0..blocks {
                match phases.iter().position(|p| p.iter().all(|&o| !ring.may_share(b, o as usize))) {
                    Some(p) => phases[p].push(b as u32),
                    None => phases.push(vec![b as u32]),
                }
            }
            for p in phases {
                ring.order.extend(p);
                ring.offsets.push(ring.order.len());
            }
            ring
        }
    }

    impl Schedule for Ring {
        fn phase_count(&self) -> usize {
            self.offsets.len() - 1
        }
        fn phase(&self, p: usize) -> &[u32] {
            &self.order[self.offsets[p]..self.offsets[p + 1]]
        }
        fn block_count(&self) -> usize {
            self.blocks
        }
        fn may_share(&self, a: usize, b: usize) -> bool {
            let d = a.abs_diff(b);
            d.min(self.blocks - d) <= 2 * self.reach
        }
    }

    #[test]
    fn every_block_runs_once_and_after_the_earlier_blocks_it_may_share_with() {
        for (blocks, reach) in [(37, 1), (64, 2), (5, 3), (1, 0)] {
            let ring = Ring::new(blocks, reach);
            let phase_of: Vec<usize> = (0..blocks)
                .map(|b| (0..ring.phase_count()).find(|&p| ring.phase(p).contains(&(b as u32))).unwrap())
                .collect();
            for threads in [1, 2, 3, 8] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let mut marks = BlockMarks::default();
                for _ in 0..3 {
                    // Each block's (start, end) on a common clock.
                    let clock = AtomicUsize::new(0);
                    let spans = Mutex::new(vec![None; blocks]);
                    pool.install(|| {
                        run_schedule(&ring, &mut marks, &|b| {
                            let start = clock.fetch_add(1, Ordering::SeqCst);
                            // Uneven work, so threads overtake one another.
                            let spin = (b * 7919 % 13) * 200;
                            (0..spin).for_each(|_| std::hint::spin_loop());
                            let end = clock.fetch_add(1, Ordering::SeqCst);
                            let mut spans = spans.lock().unwrap();
                            assert!(spans[b].is_none(), "block {b} ran twice");
                            spans[b] = Some((start, end));
                        })
                    });
                    let spans: Vec<(usize, usize)> =
                        spans.into_inner().unwrap().into_iter().map(|s| s.expect("every block runs")).collect();
                    for a in 0..blocks {
                        for b in 0..blocks {
                            if phase_of[a] < phase_of[b] && ring.may_share(a, b) {
                                assert!(spans[a].1 < spans[b].0, "{threads} threads: block {b} began before {a} ended");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_panicking_block_reaches_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let ring = Ring::new(16, 1);
        let caught = pool.install(|| {
            std::panic::catch_unwind(|| {
                run_schedule(&ring, &mut BlockMarks::default(), &|b| assert_ne!(b, 5, "block 5 fails"))
            })
        });
        assert!(caught.is_err());
    }
}
