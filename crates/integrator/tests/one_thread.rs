//! A run on a one-thread global pool, started from outside the pool (as a user's `main` does
//! with `RAYON_NUM_THREADS=1`), evaluates its forces on the pool's worker: a parallel loop
//! started from outside would hand its work over and sleep on every call. This file is its own
//! test binary, so it alone sets up the global pool.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use dpd_core::{
    Accumulators, Channels, Domain, ForceField, ParticleInit, ParticleView, Particles, Species, StepContext, Vec3,
};
use integrator::Simulation;

/// Adds no force; counts the calls made off the pool's workers.
struct WhereCalled {
    off_worker: Arc<AtomicUsize>,
    calls: Arc<AtomicUsize>,
}

impl ForceField for WhereCalled {
    fn name(&self) -> &str {
        "where-called"
    }

    fn accumulate(
        &mut self,
        _: &StepContext<'_>,
        _: &ParticleView<'_>,
        _: Channels<'_>,
        _: &mut Accumulators<'_>,
    ) -> dpd_core::Result<()> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        if rayon::current_thread_index().is_none() {
            self.off_worker.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }
}

#[test]
fn a_one_thread_run_steps_on_the_pools_worker() {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().unwrap();
    let mut particles = Particles::new(1).unwrap();
    particles.push(ParticleInit::new(Species(0), Vec3::splat(1.0))).unwrap();
    let (off_worker, calls) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let field = WhereCalled { off_worker: off_worker.clone(), calls: calls.clone() };
    let domain = Domain::periodic_cube(4.0).unwrap();
    let mut sim = Simulation::builder(particles, domain).time_step(0.01).seed(1).force(field).build().unwrap();
    assert!(rayon::current_thread_index().is_none(), "the test starts outside the pool");
    // The first step also evaluates the forces of the start.
    sim.run(1).unwrap();
    let before = calls.load(Ordering::Relaxed);
    sim.run(5).unwrap();
    assert_eq!(calls.load(Ordering::Relaxed) - before, 5, "one force evaluation a step");
    assert_eq!(off_worker.load(Ordering::Relaxed), 0, "evaluations made off the pool's worker");
}
