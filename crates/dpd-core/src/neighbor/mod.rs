//! Neighbour search: which pairs of particles are close enough to interact.
//!
//! A [`Neighbor`] serves several *channels* at once. A channel is a pair of particle groups
//! (by species) with its own cutoff, so a long solid-fluid range never inflates the cells the
//! fluid-fluid search uses. Each channel's result is a [`PairList`]: every pair once, in an
//! order that depends only on the particle configuration (never on the thread count).
//!
//! Implementations: [`VerletList`] (linked cells + Verlet list with a skin, rebuilt automatically
//! when the two largest displacements add up to more than the skin) and [`BruteForce`] (O(N²),
//! the reference the tests compare against).

mod brute;
mod candidate_filter;
mod cells;
mod list;
mod verlet;

pub use brute::BruteForce;
pub use cells::CellList;
pub use list::PairList;
pub use verlet::VerletList;

use crate::domain::Domain;
use crate::error::{require_positive, CoreError, Result};
use crate::pair::RadiusCutoff;
use crate::particles::{Particles, Species};
use crate::Vec3;

/// A set of species, as a bit mask (species indices below 64).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SpeciesSet(pub u64);

impl SpeciesSet {
    /// Every species.
    pub const ALL: SpeciesSet = SpeciesSet(u64::MAX);

    /// The set holding the given species.
    pub fn of(species: &[Species]) -> Self {
        Self(species.iter().fold(0, |m, s| m | (1u64 << s.0)))
    }

    /// Whether `s` is in the set.
    #[inline(always)]
    pub fn contains(self, s: Species) -> bool {
        s.0 < 64 && (self.0 >> s.0) & 1 == 1
    }

    /// Adds `s` to the set.
    pub fn insert(&mut self, s: Species) {
        self.0 |= 1u64 << s.0;
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

/// Which particles a channel pairs up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Groups {
    /// Every pair of distinct particles whose species are both in the set (each pair once).
    Within(SpeciesSet),
    /// Every pair (a, b) with a's species in the first set and b's in the second; the sets must
    /// be disjoint. In the pair list, `a` is the row particle and `b` its partner.
    Between(SpeciesSet, SpeciesSet),
}

/// What a force field asks of the neighbour structure: groups and interaction range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSpec {
    /// The particle groups paired.
    pub groups: Groups,
    /// The largest interaction distance the field needs (the structure may hand out pairs
    /// farther apart, up to cutoff + skin; the field checks its own cutoff).
    pub cutoff: f64,
    /// A pair of radii a, b interacts only closer than `rule.distance(a, b)` (as well as below
    /// `cutoff`): the structure may then leave out pairs beyond that distance + skin, so the
    /// small grains of a polydisperse set do not list partners out to the largest grains' range.
    /// None: `cutoff` alone.
    pub radius_rule: Option<RadiusCutoff>,
    /// Pairs whose two species both lie in this set are not listed (they do not interact, as the
    /// frozen grains of a granular base: LAMMPS's `neigh_modify exclude group A A`).
    pub excluded: SpeciesSet,
    /// The field scans the list slot by slot rather than row by row (kernels with history: a
    /// granular bed lists several times more pairs than it has contacts, in rows of three or
    /// four), so the structure notes the row of each slot too ([`PairList::slot_rows`]).
    pub slot_rows: bool,
}

impl ChannelSpec {
    /// Pairs within one group.
    pub fn within(set: SpeciesSet, cutoff: f64) -> Self {
        Self {
            groups: Groups::Within(set),
            cutoff,
            radius_rule: None,
            excluded: SpeciesSet::default(),
            slot_rows: false,
        }
    }

    /// Pairs between two disjoint groups.
    pub fn between(a: SpeciesSet, b: SpeciesSet, cutoff: f64) -> Self {
        Self {
            groups: Groups::Between(a, b),
            cutoff,
            radius_rule: None,
            excluded: SpeciesSet::default(),
            slot_rows: false,
        }
    }

    /// The same channel with pairs interacting only closer than `rule.distance(a, b)`.
    pub fn with_radius_rule(self, rule: Option<RadiusCutoff>) -> Self {
        Self { radius_rule: rule, ..self }
    }

    /// The same channel asking (or not) for the row of each slot ([`ChannelSpec::slot_rows`]).
    pub fn with_slot_rows(self, slot_rows: bool) -> Self {
        Self { slot_rows, ..self }
    }

    /// The same channel without the pairs whose species both lie in `excluded`.
    pub fn excluding(self, excluded: SpeciesSet) -> Self {
        Self { excluded, ..self }
    }

    /// Whether the channel lists pairs of a row particle of species `a` and a partner of
    /// species `b` (when close enough).
    #[inline(always)]
    pub fn lists(&self, a: Species, b: Species) -> bool {
        self.in_first(a) && self.in_second(b) && !(self.excluded.contains(a) && self.excluded.contains(b))
    }

    /// Checks the cutoff and, for cross-group channels, that the groups are disjoint.
    pub fn validate(&self, domain: &Domain) -> Result<()> {
        require_positive("channel cutoff", self.cutoff)?;
        domain.check_range(self.cutoff)?;
        if let Groups::Between(a, b) = self.groups {
            let common = a.0 & b.0;
            if common != 0 {
                return Err(CoreError::OverlappingGroups { species: common.trailing_zeros() as u16 });
            }
        }
        Ok(())
    }

    /// Whether a particle of species `s` can be the row particle of a pair.
    #[inline(always)]
    pub(crate) fn in_first(&self, s: Species) -> bool {
        match self.groups {
            Groups::Within(g) | Groups::Between(g, _) => g.contains(s),
        }
    }

    /// Whether a particle of species `s` can be the partner of a pair.
    #[inline(always)]
    pub(crate) fn in_second(&self, s: Species) -> bool {
        match self.groups {
            Groups::Within(g) | Groups::Between(_, g) => g.contains(s),
        }
    }
}

/// Handle of a channel registered with a [`Neighbor`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId(pub usize);

/// What an [`Neighbor::update`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UpdateReport {
    /// The pair lists were rebuilt.
    pub rebuilt: bool,
    /// Particles were re-sorted in storage; [`Neighbor::last_permutation`] tells how.
    pub reordered: bool,
}

/// A neighbour structure serving several channels.
pub trait Neighbor: Send {
    /// Registers a channel and returns its handle. Fails if the cutoff does not fit the box.
    fn add_channel(&mut self, spec: ChannelSpec, domain: &Domain) -> Result<ChannelId>;

    /// Brings every channel's pair list up to date for the current positions, rebuilding when
    /// needed. May wrap positions into the box and re-sort particles in storage.
    fn update(&mut self, particles: &mut Particles, domain: &Domain) -> Result<UpdateReport>;

    /// The current pairs of a channel. Pairs farther apart than the channel cutoff may be
    /// included; every pair closer than it (and than its radius rule, if it has one) is, except
    /// the pairs the channel excludes ([`ChannelSpec::excluded`]), which must not be: a field
    /// that lists no such pair judges its cutoffs without them.
    fn pairs(&self, channel: ChannelId) -> &PairList;

    /// When the last update re-sorted particles: `new_to_old[k]` is the old index of the particle
    /// now at `k`.
    fn last_permutation(&self) -> Option<&[u32]>;

    /// Forces a rebuild at the next update (after positions were changed by hand).
    fn invalidate(&mut self);

    /// How many times the pair lists have been built so far.
    fn rebuild_count(&self) -> u64;

    /// Bytes of heap memory the structure holds (lists, cells, buffers), for memory reports;
    /// 0 if it does not say.
    fn heap_bytes(&self) -> usize {
        0
    }

    /// The positions (in storage order) from which the next [`Neighbor::update`] would measure
    /// how far the particles moved, if it measures that (a skin's reference positions). A
    /// caller that moves the particles can measure the displacements as it moves them and call
    /// [`Neighbor::update_measured`] instead, sparing the update its own pass over the
    /// positions. None (the default) if the structure does not measure displacements.
    fn displacement_reference(&self) -> Option<&[Vec3]> {
        None
    }

    /// [`Neighbor::update`] for positions whose two largest squared displacements from
    /// [`Neighbor::displacement_reference`] are `largest` (measured after the particles last
    /// moved, against the reference as it is now). The default ignores them and updates.
    fn update_measured(
        &mut self,
        particles: &mut Particles,
        domain: &Domain,
        largest: LargestDisplacements,
    ) -> Result<UpdateReport> {
        let _ = largest;
        self.update(particles, domain)
    }
}

/// The two largest squared displacements |x − x₀|² over a set of particles (a NaN is passed
/// over; both 0 for none), as [`Neighbor::update_measured`] takes them: `[largest, second]`.
///
/// ```
/// use dpd_core::neighbor::LargestDisplacements;
/// let some = [0.5, 2.0, f64::NAN, 1.0].into_iter().fold(LargestDisplacements::default(), LargestDisplacements::with);
/// let more = LargestDisplacements::default().with(1.5);
/// assert_eq!(some.merged(more).0, [2.0, 1.5]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LargestDisplacements(pub [f64; 2]);

impl LargestDisplacements {
    /// These with one more squared displacement `d2` (selects, no branch: a drift folds in one
    /// for every particle it moves).
    #[inline(always)]
    pub fn with(self, d2: f64) -> Self {
        let [first, second] = self.0;
        // The one of `first` and `d2` that is not the new largest (d2 itself if NaN, which the
        // second then passes over).
        let other = if d2 > first { first } else { d2 };
        Self([larger(first, d2), larger(second, other)])
    }

    /// The two largest of these and `other`'s.
    pub fn merged(self, other: Self) -> Self {
        self.with(other.0[0]).with(other.0[1])
    }
}

/// The larger of `a` and `b`, passing over a NaN `b` (maxima that start at 0 never hold one).
#[inline(always)]
pub(crate) fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// Bytes a vector holds on the heap (its capacity, not its length).
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

#[cfg(test)]
mod tests {
    use super::LargestDisplacements;
    use proptest::prelude::*;

    proptest! {
        /// Folding squared displacements one by one (and merging two folds) keeps the largest and
        /// the second largest of them (a value that occurs twice counts twice), passing over NaNs,
        /// with 0 for missing ones: the pair the list's own check finds.
        #[test]
        fn the_fold_keeps_the_two_largest(
            values in proptest::collection::vec(prop_oneof![Just(f64::NAN), Just(0.25), 0.0..4.0f64], 0..40),
            split in 0usize..40,
        ) {
            let split = split.min(values.len());
            let fold = |v: &[f64]| v.iter().fold(LargestDisplacements::default(), |top, &d2| top.with(d2));
            let mut sorted: Vec<f64> = values.iter().copied().filter(|d2| !d2.is_nan()).collect();
            sorted.sort_by(|a, b| b.total_cmp(a));
            let expected = [sorted.first().copied().unwrap_or(0.0), sorted.get(1).copied().unwrap_or(0.0)];
            prop_assert_eq!(fold(&values).0, expected);
            prop_assert_eq!(fold(&values[..split]).merged(fold(&values[split..])).0, expected);
        }
    }
}
