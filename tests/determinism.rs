//! Bitwise determinism: the same seed gives the same final state for 1, 2 and 3 threads, inside
//! a pool or outside any, and for repeated runs; another seed gives another state.

mod common;
use common::fluid;

fn run_hash(seed: u64) -> u64 {
    // 8,000 particles: several blocks per phase, so two threads really share the work.
    let mut sim = fluid(20.0, 1.0, 25.0, 0.04, 0.65, seed);
    sim.run(300).unwrap();
    sim.particles().state_hash()
}

fn final_hash(threads: usize, seed: u64) -> u64 {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| run_hash(seed))
}

#[test]
fn same_state_for_any_thread_count_and_run() {
    let one = final_hash(1, 5);
    assert_eq!(one, final_hash(2, 5), "1 and 2 threads differ");
    assert_eq!(one, final_hash(2, 5), "two runs with the same seed differ");
    assert_eq!(one, final_hash(3, 5), "1 and 3 threads differ");
    // Called from outside any pool, the run moves onto the global pool's workers.
    assert_eq!(one, run_hash(5), "a run outside a pool differs");
    assert_ne!(one, final_hash(1, 6), "another seed gives the same state");
}
