//! Verlet lists with a skin over linked cells, rebuilt automatically.

use super::{larger, CellList, ChannelId, ChannelSpec, LargestDisplacements, Neighbor, PairList, UpdateReport};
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
    /// Reused by the rebuild check: the largest squared displacement of each piece.
    piece_largest: Vec<f64>,
    /// The channels in the order of their builds (reused).
    order: Vec<usize>,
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
            piece_largest: Vec::new(),
            order: Vec::new(),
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

    /// Whether the list was built for these particles (and is still valid).
    fn valid_for(&self, positions: &[Vec3]) -> bool {
        self.valid && positions.len() == self.reference.len()
    }

    /// A pair listed as farther than cutoff + skin can come within the cutoff only if the two
    /// particles moved by more than the skin together: the two largest displacements are
    /// compared with it.
    fn exceeds_skin(&self, largest: LargestDisplacements) -> bool {
        let [first, second] = largest.0;
        first.sqrt() + second.sqrt() > self.skin
    }

    /// The two largest squared displacements of `positions` from the reference. Each piece's
    /// largest is found in lanes (no chain of dependent maxima); the second largest overall is
    /// the largest of the other pieces' or the second of the piece holding the largest, which
    /// one more pass over that piece finds. Neither depends on the split.
    fn largest_displacements(&mut self, positions: &[Vec3]) -> LargestDisplacements {
        let mut largest = std::mem::take(&mut self.piece_largest);
        positions
            .par_chunks(CHECK_PIECE)
            .zip(self.reference.par_chunks(CHECK_PIECE))
            .map(|(xs, x0s)| largest_squared_displacement(xs, x0s))
            .collect_into_vec(&mut largest);
        let (piece, first) =
            largest.iter().enumerate().fold((0, 0.0), |(k, m), (j, &d2)| if d2 > m { (j, d2) } else { (k, m) });
        let others = (largest.iter().enumerate()).filter(|&(j, _)| j != piece).fold(0.0, |m, (_, &d2)| larger(m, d2));
        let start = piece * CHECK_PIECE;
        let end = (start + CHECK_PIECE).min(positions.len());
        let within = (positions[start..end].iter().zip(&self.reference[start..end]))
            .fold(LargestDisplacements::default(), |top, (x, x0)| top.with((*x - *x0).length_squared()));
        self.piece_largest = largest;
        debug_assert_eq!(within.0[0].to_bits(), first.to_bits());
        LargestDisplacements([first, larger(others, within.0[1])])
    }

    /// Rebuilds if `due`, and says what it did.
    fn rebuild_if(&mut self, due: bool, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport> {
        self.reordered = false;
        if !due {
            return Ok(UpdateReport::default());
        }
        self.rebuild(particles, domain)?;
        Ok(UpdateReport { rebuilt: true, reordered: self.reordered })
    }

    fn rebuild(&mut self, particles: &mut Particles, domain: &Domain) -> Result<()> {
        // The channels are built from the finest cutoff up: the re-sort's grid is binned for the
        // finest, and the builds that take nearly every particle as partners search it (through
        // more of its cells for a longer cutoff) until one bins its own cells, replacing it. (Each
        // list is the same whatever the order; the order of a row's partners depends on the grid.)
        self.order.clear();
        self.order.extend(0..self.channels.len());
        let cutoff = |k: usize| self.channels[k].0.cutoff;
        self.order.sort_by(|&a, &b| cutoff(a).total_cmp(&cutoff(b)));
        let finest = self.order.first().map(|&k| &self.channels[k]);
        if let (true, Some((spec, _))) = (self.sort, finest) {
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
        for &k in &self.order {
            let (spec, list) = &mut self.channels[k];
            self.cells.build(particles, domain, spec, spec.cutoff + self.skin, list);
        }
        self.cells.release_sorting_grid();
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

/// Particles per piece of the rebuild check (as the half kicks' pieces, so each thread mostly
/// reads what it just wrote).
const CHECK_PIECE: usize = 4096;

/// The largest |x − x0|² over a piece (0 if empty; a NaN is passed over), in four independent
/// lanes.
fn largest_squared_displacement(xs: &[Vec3], x0s: &[Vec3]) -> f64 {
    const LANES: usize = 4;
    let mut lanes = [0.0f64; LANES];
    let mut lane = |k: usize, x: Vec3, x0: Vec3| lanes[k] = larger(lanes[k], (x - x0).length_squared());
    let (groups, group_refs) = (xs.chunks_exact(LANES), x0s.chunks_exact(LANES));
    let (rest, rest_refs) = (groups.remainder(), group_refs.remainder());
    for (g, g0) in groups.zip(group_refs) {
        for k in 0..LANES {
            lane(k, g[k], g0[k]);
        }
    }
    for (k, (&x, &x0)) in rest.iter().zip(rest_refs).enumerate() {
        lane(k, x, x0);
    }
    lanes.into_iter().fold(0.0, larger)
}

impl Neighbor for VerletList {
    fn add_channel(&mut self, spec: ChannelSpec, domain: &Domain) -> Result<ChannelId> {
        spec.validate(domain)?;
        self.channels.push((spec, PairList::default()));
        self.valid = false;
        Ok(ChannelId(self.channels.len() - 1))
    }

    fn update(&mut self, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport> {
        let positions = particles.positions();
        let due = self.skin <= 0.0 || !self.valid_for(positions) || {
            let largest = self.largest_displacements(positions);
            self.exceeds_skin(largest)
        };
        self.rebuild_if(due, particles, domain)
    }

    /// The same decision as [`Neighbor::update`]'s, from the displacements handed in.
    fn update_measured(
        &mut self,
        particles: &mut Particles,
        domain: &Domain,
        largest: LargestDisplacements,
    ) -> Result<UpdateReport> {
        let due = self.skin <= 0.0 || !self.valid_for(particles.positions()) || self.exceeds_skin(largest);
        self.rebuild_if(due, particles, domain)
    }

    fn displacement_reference(&self) -> Option<&[Vec3]> {
        (self.valid && self.skin > 0.0).then_some(self.reference.as_slice())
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
            + vec_bytes(&self.order)
    }
}
