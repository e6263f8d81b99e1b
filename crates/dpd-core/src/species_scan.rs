//! Finding the particles of a few species among many: a force on the grains of a sedimentation
//! column (gravity, the walls' contacts) visits 1,545 particles among 201,595, and a test of
//! every particle's species one by one costs more than the force on the grains.
//!
//! On x86-64 a set of at most [`COMPARED`] species is found sixteen particles at a time with
//! SSE2 compares (part of every x86-64 CPU), the matches read off a bit mask; other sets, and
//! other CPUs, test the particles one by one. Both visit the same particles in the same order.

use crate::neighbor::SpeciesSet;
use crate::particles::Species;

/// The most species a set may hold for the compared scan.
const COMPARED: usize = 4;

impl SpeciesSet {
    /// Calls `visit(first + k)` for every entry k of `species` that is in the set, in
    /// increasing order of k.
    ///
    /// ```
    /// use dpd_core::{Species, SpeciesSet};
    /// let mut species = vec![Species(0); 1000];
    /// (species[3], species[700], species[999]) = (Species(1), Species(2), Species(1));
    /// let mut members = Vec::new();
    /// SpeciesSet::of(&[Species(1), Species(2)]).for_each_member(&species, 10, |i| members.push(i));
    /// assert_eq!(members, [13, 710, 1009]);
    /// ```
    pub fn for_each_member(self, species: &[Species], first: usize, mut visit: impl FnMut(usize)) {
        #[cfg(target_arch = "x86_64")]
        if let Some(values) = self.compared_values() {
            return for_each_match(species, values, first, &mut visit);
        }
        for (i, &s) in (first..).zip(species) {
            if self.contains(s) {
                visit(i);
            }
        }
    }

    /// The set's species as [`COMPARED`] values to compare with (the last repeated), or None
    /// if it holds none or more than that.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    fn compared_values(self) -> Option<[u16; COMPARED]> {
        let count = self.0.count_ones() as usize;
        if count == 0 || count > COMPARED {
            return None;
        }
        let mut values = [0u16; COMPARED];
        let mut bits = self.0;
        for k in 0..COMPARED {
            values[k] = bits.trailing_zeros() as u16;
            if k + 1 < count {
                bits &= bits - 1;
            }
        }
        Some(values)
    }
}

/// [`SpeciesSet::for_each_member`] for the set of the species `values`: sixteen entries at a
/// time, each compared with every value, the matches' bits walked in order.
#[cfg(target_arch = "x86_64")]
fn for_each_match(species: &[Species], values: [u16; COMPARED], first: usize, visit: &mut impl FnMut(usize)) {
    use std::arch::x86_64::*;
    const GROUP: usize = 16;
    let groups = species.len() / GROUP;
    // SAFETY: SSE2 is part of x86-64; `Species` is a transparent u16, so group g's entries
    // are the 32 bytes from entry 16 g, which lie in the slice (g < groups).
    unsafe {
        let wanted = values.map(|v| _mm_set1_epi16(v as i16));
        let matches = |x: __m128i| {
            let (a, b) = (_mm_cmpeq_epi16(x, wanted[0]), _mm_cmpeq_epi16(x, wanted[1]));
            let (c, d) = (_mm_cmpeq_epi16(x, wanted[2]), _mm_cmpeq_epi16(x, wanted[3]));
            _mm_or_si128(_mm_or_si128(a, b), _mm_or_si128(c, d))
        };
        let entries = species.as_ptr().cast::<__m128i>();
        for g in 0..groups {
            let (low, high) = (_mm_loadu_si128(entries.add(2 * g)), _mm_loadu_si128(entries.add(2 * g + 1)));
            // Each 16-bit lane's match (0 or −1) packed to a byte, entry k's at byte k.
            let mut mask = _mm_movemask_epi8(_mm_packs_epi16(matches(low), matches(high))) as u32;
            while mask != 0 {
                visit(first + GROUP * g + mask.trailing_zeros() as usize);
                mask &= mask - 1;
            }
        }
    }
    let done = groups * GROUP;
    for (i, s) in (first + done..).zip(&species[done..]) {
        if values.contains(&s.0) {
            visit(i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The same members in the same order as testing each entry with `contains`, for sets
        /// of one to six species (compared and not) and species beyond the set's 64.
        #[test]
        fn visits_what_contains_accepts_in_order(
            codes in proptest::collection::vec(0u16..70, 0..300),
            members in proptest::collection::vec(0u16..64, 1..7),
            first in 0usize..1000,
        ) {
            let species: Vec<Species> = codes.iter().map(|&c| Species(c)).collect();
            let set = SpeciesSet::of(&members.iter().map(|&m| Species(m)).collect::<Vec<_>>());
            let expected: Vec<usize> =
                (first..).zip(&species).filter(|&(_, &s)| set.contains(s)).map(|(i, _)| i).collect();
            let mut visited = Vec::new();
            set.for_each_member(&species, first, |i| visited.push(i));
            prop_assert_eq!(visited, expected);
        }
    }

    #[test]
    fn an_empty_set_visits_nothing_and_a_set_of_all_visits_every_species_below_64() {
        let species = [Species(0), Species(63), Species(64), Species(u16::MAX)];
        let mut visited = Vec::new();
        SpeciesSet::default().for_each_member(&species, 0, |i| visited.push(i));
        assert!(visited.is_empty());
        SpeciesSet::ALL.for_each_member(&species, 0, |i| visited.push(i));
        assert_eq!(visited, [0, 1]);
    }
}
