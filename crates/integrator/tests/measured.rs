//! The drift's measurement of how far the particles moved (handed to
//! `Neighbor::update_measured`) against the neighbour structure's own check: the same rebuilds,
//! so bitwise the same run. (The fold of the displacements is tested in dpd-core's neighbour
//! module.)

use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::neighbor::{ChannelId, ChannelSpec, LargestDisplacements, UpdateReport};
use dpd_core::{init, Domain, Neighbor, PairField, PairList, Particles, Result, Vec3, VerletList};
use integrator::Simulation;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// A Verlet list that offers its reference positions only when it has a counter, counting
/// there the updates handed measured displacements; without one, every update checks the
/// displacements itself.
struct Watched(VerletList, Option<Arc<AtomicU64>>);

impl Neighbor for Watched {
    fn add_channel(&mut self, spec: ChannelSpec, domain: &Domain) -> Result<ChannelId> {
        self.0.add_channel(spec, domain)
    }
    fn update(&mut self, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport> {
        self.0.update(particles, domain)
    }
    fn update_measured(
        &mut self,
        particles: &mut Particles,
        domain: &Domain,
        largest: LargestDisplacements,
    ) -> Result<UpdateReport> {
        if let Some(count) = &self.1 {
            count.fetch_add(1, Ordering::Relaxed);
        }
        self.0.update_measured(particles, domain, largest)
    }
    fn displacement_reference(&self) -> Option<&[Vec3]> {
        self.1.as_ref().and(self.0.displacement_reference())
    }
    fn pairs(&self, channel: ChannelId) -> &PairList {
        self.0.pairs(channel)
    }
    fn last_permutation(&self) -> Option<&[u32]> {
        self.0.last_permutation()
    }
    fn invalidate(&mut self) {
        self.0.invalidate()
    }
    fn rebuild_count(&self) -> u64 {
        self.0.rebuild_count()
    }
}

/// A DPD fluid run for `steps` steps through `neighbor`: its state hash and rebuild count.
fn fluid_run(neighbor: impl Neighbor + 'static, seed: u64, steps: u64) -> (u64, u64) {
    let domain = Domain::periodic_cube(6.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, seed).unwrap();
    let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    let mut sim =
        Simulation::builder(fluid, domain).time_step(0.04).seed(seed).neighbor(neighbor).force(dpd).build().unwrap();
    sim.run(steps).unwrap();
    (sim.particles().state_hash(), sim.neighbor().rebuild_count())
}

#[test]
fn a_run_measured_by_its_drifts_rebuilds_as_one_checked_by_its_list() {
    for skin in [0.05, 0.3] {
        let count = Arc::new(AtomicU64::new(0));
        let measured = fluid_run(Watched(VerletList::new(skin).unwrap(), Some(count.clone())), 7, 60);
        let checked = fluid_run(Watched(VerletList::new(skin).unwrap(), None), 7, 60);
        assert_eq!(measured, checked, "skin {skin}");
        assert!(measured.1 > 3, "skin {skin}: only {} rebuilds", measured.1);
        // Every update but the first (before any drift) came measured.
        assert_eq!(count.load(Ordering::Relaxed), 60, "skin {skin}");
    }
}
