//! Verlet lists with a skin over linked cells, rebuilt automatically.

use super::{CellList, ChannelId, ChannelSpec, Neighbor, PairList, UpdateReport};
use crate::domain::Domain;
use crate::error::{require_non_negative, Result};
use crate::particles::Particles;
use crate::Vec3;
use rayon::prelude::*;

/// Linked-cell Verlet lists: each channel lists the pairs closer than cutoff + skin, and all
/// channels are rebuilt when the two largest displacements since the last build add up to more
/// than the skin (so no pair within a cutoff is ever missed). At each rebuild positions are wrapped into the
/// periodic box and, unless disabled, particles are re-sorted cell by cell for memory locality.
/// A skin of 0 rebuilds at every update (a plain linked-cell search).
#[derive(Debug, Clone)]
pub struct VerletList {
    skin: f64,
    sort: bool,
    channels: Vec<(ChannelSpec, PairList)>,
    cells: CellList,
    reference: Vec<Vec3>,
    valid: bool,
    permutation: Vec<u32>,
    reordered: bool,
    rebuilds: u64,
}

impl VerletList {
    /// Verlet lists with the given skin (>= 0, same length unit as the cutoffs).
    pub fn new(skin: f64) -> Result<Self> {
        require_non_negative("skin", skin)?;
        Ok(Self {
            skin,
            sort: true,
            channels: Vec::new(),
            cells: CellList::new(),
            reference: Vec::new(),
            valid: false,
            permutation: Vec::new(),
            reordered: false,
            rebuilds: 0,
        })
    }

    /// Keeps the storage order (no re-sorting at rebuilds).
    pub fn without_sorting(mut self) -> Self {
        self.sort = false;
        self
    }

    /// The skin.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    fn needs_rebuild(&self, positions: &[Vec3]) -> bool {
        if !self.valid || positions.len() != self.reference.len() {
            return true;
        }
        // A pair listed as farther than cutoff + skin can come within the cutoff only if the two
        // particles moved by more than the skin together: compare the two largest displacements
        // (a parallel reduction; the two largest do not depend on the order).
        let largest_two = |top: [f64; 2], d2: f64| {
            if d2 > top[0] {
                [d2, top[0]]
            } else {
                [top[0], top[1].max(d2)]
            }
        };
        let [first, second] = positions
            .par_iter()
            .zip(&self.reference)
            .with_min_len(4096)
            .fold(|| [0.0f64; 2], |top, (x, x0)| largest_two(top, (*x - *x0).length_squared()))
            .reduce(|| [0.0f64; 2], |a, b| largest_two(largest_two(a, b[0]), b[1]));
        first.sqrt() + second.sqrt() > self.skin
    }

    fn rebuild(&mut self, particles: &mut Particles, domain: &Domain) -> Result<()> {
        // The channel of the finest cutoff is built first: its build can reuse the binning of
        // the re-sort's grid, which the next build replaces. (Each list is independent of the
        // order the channels are built in.)
        let finest = self.channels.iter().enumerate().min_by(|(_, a), (_, b)| a.0.cutoff.total_cmp(&b.0.cutoff));
        let first = finest.map(|(k, _)| k);
        if let (true, Some((_, (spec, _)))) = (self.sort, finest) {
            // Positions are wrapped into the box by the re-sort's own pass.
            let cell = CellList::cell_size(domain, spec.cutoff + self.skin);
            if let Some(i) = self.cells.bin_for_sorting(particles.positions(), domain, cell) {
                domain.check_inside(particles.ids()[i], domain.wrap(particles.positions()[i]))?;
            }
            self.cells.take_order_for_sorting(&mut self.permutation);
            particles.permute_into_box(&self.permutation, domain);
            self.reordered = true;
        } else {
            particles.wrap_into(domain)?;
        }
        let order = first.into_iter().chain((0..self.channels.len()).filter(|&k| Some(k) != first));
        for k in order {
            let (spec, list) = &mut self.channels[k];
            self.cells.build(particles, domain, spec, spec.cutoff + self.skin, list);
        }
        // The reference positions serve the displacement check; with no skin every update
        // rebuilds and they are not needed.
        self.reference.clear();
        if self.skin > 0.0 {
            self.reference.extend_from_slice(particles.positions());
        }
        self.valid = true;
        self.rebuilds += 1;
        Ok(())
    }
}

impl Neighbor for VerletList {
    fn add_channel(&mut self, spec: ChannelSpec, domain: &Domain) -> Result<ChannelId> {
        spec.validate(domain)?;
        self.channels.push((spec, PairList::default()));
        self.valid = false;
        Ok(ChannelId(self.channels.len() - 1))
    }

    fn update(&mut self, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport> {
        self.reordered = false;
        if self.skin > 0.0 && !self.needs_rebuild(particles.positions()) {
            return Ok(UpdateReport::default());
        }
        self.rebuild(particles, domain)?;
        Ok(UpdateReport { rebuilt: true, reordered: self.reordered })
    }

    fn pairs(&self, channel: ChannelId) -> &PairList {
        &self.channels[channel.0].1
    }

    fn last_permutation(&self) -> Option<&[u32]> {
        self.reordered.then_some(self.permutation.as_slice())
    }

    fn invalidate(&mut self) {
        self.valid = false;
    }

    fn rebuild_count(&self) -> u64 {
        self.rebuilds
    }

    fn heap_bytes(&self) -> usize {
        use super::vec_bytes;
        vec_bytes(&self.channels)
            + self.channels.iter().map(|(_, list)| list.heap_bytes()).sum::<usize>()
            + self.cells.heap_bytes()
            + vec_bytes(&self.reference)
            + vec_bytes(&self.permutation)
    }
}
