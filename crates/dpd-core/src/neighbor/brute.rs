//! The O(N²) reference neighbour search.

use super::{ChannelId, ChannelSpec, Groups, Neighbor, PairList, UpdateReport};
use crate::domain::Domain;
use crate::error::Result;
use crate::particles::Particles;

/// Checks every pair at every update: slow, obviously correct, the reference for tests.
#[derive(Debug, Default, Clone)]
pub struct BruteForce {
    channels: Vec<(ChannelSpec, PairList)>,
    builds: u64,
}

impl BruteForce {
    /// An empty brute-force search.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds the exact pair list of `spec` (pairs strictly closer than `spec.cutoff`).
    pub fn build(particles: &Particles, domain: &Domain, spec: &ChannelSpec, out: &mut PairList) {
        let x = particles.positions();
        let s = particles.species();
        let r2 = spec.cutoff * spec.cutoff;
        let n = particles.len();
        out.begin(n);
        for i in 0..n {
            if spec.in_first(s[i]) {
                let start = if matches!(spec.groups, Groups::Within(_)) { i + 1 } else { 0 };
                for j in start..n {
                    if spec.lists(s[i], s[j]) && domain.minimum_image(x[j] - x[i]).length_squared() < r2 {
                        out.push(j as u32);
                    }
                }
            }
            out.end_row();
        }
        out.finish();
        if spec.slot_rows {
            out.note_slot_rows();
        }
    }
}

impl Neighbor for BruteForce {
    fn add_channel(&mut self, spec: ChannelSpec, domain: &Domain) -> Result<ChannelId> {
        spec.validate(domain)?;
        self.channels.push((spec, PairList::default()));
        Ok(ChannelId(self.channels.len() - 1))
    }

    fn update(&mut self, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport> {
        particles.wrap_into(domain)?;
        for (spec, list) in &mut self.channels {
            Self::build(particles, domain, spec, list);
        }
        self.builds += 1;
        Ok(UpdateReport { rebuilt: true, reordered: false })
    }

    fn pairs(&self, channel: ChannelId) -> &PairList {
        &self.channels[channel.0].1
    }

    fn last_permutation(&self) -> Option<&[u32]> {
        None
    }

    fn invalidate(&mut self) {}

    fn rebuild_count(&self) -> u64 {
        self.builds
    }
}
