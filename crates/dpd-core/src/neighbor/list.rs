//! The pair list every neighbour structure produces: compressed rows plus a reverse index.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

/// Source of build stamps: every list build in the process gets a fresh one.
static NEXT_STAMP: AtomicU64 = AtomicU64::new(1);

/// Pairs in compressed-row form: row `i` holds the partners `j` of particle `i` (storage
/// indices), each unordered pair once over the whole list.
///
/// The list also carries a parallel *schedule*: rows are cut into fixed blocks of
/// [`PairList::BLOCK`] particles, and blocks are grouped into phases such that no two blocks of a
/// phase touch the same particle (as row or partner). A force field may then process the blocks
/// of a phase in parallel, scattering Newton's-third-law reactions directly, and every particle
/// still receives its contributions in one fixed order (phase by phase, row by row), whatever
/// the number of threads. Re-sorting particles by cell keeps phases few and wide.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    offsets: Vec<u32>,
    partners: Vec<u32>,
    phase_offsets: Vec<u32>,
    phase_blocks: Vec<u32>,
    /// Unique per build (0 = never built): lets per-slot state notice that the slots changed.
    stamp: u64,
    /// Whether the non-empty rows hold more than [`PairList::LONG_ROW`] partners on average.
    long_rows: bool,
    /// Bit i of word i / 64: row i is direct ([`PairList::is_direct`]).
    direct: Vec<u64>,
    /// What each block touches, as two intervals of particle indices (see `finish`): a function
    /// of the rows, so not compared by `==`, and kept for [`crate::phase::Schedule::may_share`].
    touched: Vec<[(u32, u32); 2]>,
    /// A reused buffer of the schedule builder (not part of the list's value).
    phases: Vec<Vec<u32>>,
    /// The row of every slot, where the builder was asked to note them ([`PairList::slot_rows`]):
    /// a function of the rows, so not compared by `==`.
    slot_rows: Vec<u32>,
    /// Whether `slot_rows` was filled for this build (cleared by every build).
    slot_rows_noted: bool,
}

impl PartialEq for PairList {
    fn eq(&self, other: &Self) -> bool {
        self.offsets == other.offsets
            && self.partners == other.partners
            && self.phase_offsets == other.phase_offsets
            && self.phase_blocks == other.phase_blocks
    }
}

impl Eq for PairList {}

impl PairList {
    /// Bytes of heap memory the list holds, schedule and reused buffers included.
    pub fn heap_bytes(&self) -> usize {
        use super::vec_bytes;
        vec_bytes(&self.offsets)
            + vec_bytes(&self.partners)
            + vec_bytes(&self.phase_offsets)
            + vec_bytes(&self.phase_blocks)
            + vec_bytes(&self.direct)
            + vec_bytes(&self.touched)
            + vec_bytes(&self.phases)
            + self.phases.iter().map(vec_bytes).sum::<usize>()
            + vec_bytes(&self.slot_rows)
    }

    /// Number of particles the list was built for.
    pub fn particle_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// A number unique to this build of the list (a fresh one at every rebuild, 0 if never
    /// built): state kept per slot must be re-keyed when it changes.
    pub fn stamp(&self) -> u64 {
        self.stamp
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.partners.len()
    }

    /// Whether the list holds no pair.
    pub fn is_empty(&self) -> bool {
        self.partners.is_empty()
    }

    /// Row start offsets (length particle_count + 1).
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// Partner index of every slot.
    pub fn partners(&self) -> &[u32] {
        &self.partners
    }

    /// The slots of row `i`.
    #[inline(always)]
    pub fn row(&self, i: usize) -> Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// Partners per non-empty row above which rows count as long: such rows (a grain's fluid
    /// neighbours) reach over many cells, so their partners' data lies beyond the first cache
    /// levels and the pair sweep prefetches it.
    pub const LONG_ROW: usize = 64;

    /// Whether the non-empty rows hold more than [`PairList::LONG_ROW`] partners on average.
    pub fn has_long_rows(&self) -> bool {
        self.long_rows
    }

    /// Whether row `i` is direct: the builder found all its partners without a periodic image
    /// (their cells around i's do not wrap across a periodic face, and the positions lay inside
    /// the box), so until the next build x_i − x_j is its own minimum image for every partner
    /// that can be within the cutoff, and the pair sweep skips the minimum-image rounding
    /// (bitwise the same separation). False for rows of builders that do not tell.
    #[inline(always)]
    pub fn is_direct(&self, i: usize) -> bool {
        self.direct.get(i / 64).is_some_and(|word| word >> (i % 64) & 1 == 1)
    }

    /// The run of rows that holds row `i` (below [`PairList::particle_count`]): whether they are
    /// direct ([`PairList::is_direct`]), and the first row after i whose flag differs (the
    /// particle count if none).
    pub(crate) fn direct_run(&self, i: usize) -> (bool, usize) {
        let n = self.particle_count();
        let flag = self.is_direct(i);
        // The rows whose flag differs from row i's, 64 to a word.
        let differing = |w: usize| {
            let word = self.direct.get(w).copied().unwrap_or(0);
            if flag {
                !word
            } else {
                word
            }
        };
        let mut w = i / 64;
        let mut bits = differing(w) & (u64::MAX << (i % 64));
        while bits == 0 {
            w += 1;
            if w * 64 >= n {
                return (flag, n);
            }
            bits = differing(w);
        }
        (flag, (w * 64 + bits.trailing_zeros() as usize).min(n))
    }

    /// Particles per block of the parallel schedule.
    pub const BLOCK: usize = 512;

    /// Number of phases of the parallel schedule.
    pub fn phase_count(&self) -> usize {
        self.phase_offsets.len().saturating_sub(1)
    }

    /// The blocks of phase `p`: block `b` holds rows `b * BLOCK .. (b + 1) * BLOCK`. Blocks of one
    /// phase touch disjoint particles.
    pub fn phase(&self, p: usize) -> &[u32] {
        &self.phase_blocks[self.phase_offsets[p] as usize..self.phase_offsets[p + 1] as usize]
    }

    /// The row of every slot, where the builder noted them (for channels that ask:
    /// [`crate::ChannelSpec::slot_rows`]); None otherwise.
    #[inline(always)]
    pub fn slot_rows(&self) -> Option<&[u32]> {
        self.slot_rows_noted.then_some(self.slot_rows.as_slice())
    }

    /// Notes the row of every slot ([`PairList::slot_rows`]), in parallel over halves of the
    /// rows down to a block (no allocation: the halves are cut from the array in place).
    pub(crate) fn note_slot_rows(&mut self) {
        self.slot_rows.resize(self.partners.len(), 0);
        fill_slot_rows(&self.offsets, 0..self.particle_count(), &mut self.slot_rows);
        self.slot_rows_noted = true;
    }

    /// Every pair as (row particle, partner).
    pub fn iter(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.particle_count()).flat_map(move |i| self.row(i).map(move |k| (i as u32, self.partners[k])))
    }

    /// Every pair as (smaller index, larger index), sorted: for comparing lists.
    pub fn canonical_pairs(&self) -> Vec<(u32, u32)> {
        let mut v: Vec<_> = self.iter().map(|(a, b)| (a.min(b), a.max(b))).collect();
        v.sort_unstable();
        v
    }

    /// Starts a new list for `n` particles, keeping allocations.
    pub(crate) fn begin(&mut self, n: usize) {
        self.offsets.clear();
        self.offsets.reserve(n + 1);
        self.offsets.push(0);
        self.partners.clear();
        self.direct.clear();
        self.direct.reserve(n.div_ceil(64));
        self.slot_rows_noted = false;
        self.stamp = NEXT_STAMP.fetch_add(1, Ordering::Relaxed);
    }

    /// Appends a partner to the current row.
    #[inline(always)]
    pub(crate) fn push(&mut self, j: u32) {
        self.partners.push(j);
    }

    /// Builds a list of `n` rows at once (bulk builders), keeping allocations: `fill` gets the
    /// partner array (still holding the last build's partners, so reuse costs no zero-filling),
    /// the `n` row ends to write (the partner count after each row) and the `n.div_ceil(64)`
    /// words of direct flags ([`PairList::is_direct`]; bit k of word w for row 64 w + k), and
    /// returns the pair count. [`PairList::finish`] follows.
    pub(crate) fn fill_rows(&mut self, n: usize, fill: impl FnOnce(&mut Vec<u32>, &mut [u32], &mut [u64]) -> usize) {
        let mut partners = std::mem::take(&mut self.partners);
        self.begin(n);
        self.offsets.resize(n + 1, 0);
        self.direct.resize(n.div_ceil(64), 0);
        let len = fill(&mut partners, &mut self.offsets[1..], &mut self.direct);
        partners.truncate(len);
        self.partners = partners;
    }

    /// Closes the current row.
    #[inline(always)]
    pub(crate) fn end_row(&mut self) {
        self.offsets.push(self.partners.len() as u32);
    }

    /// Closes the list and builds the parallel schedule.
    pub(crate) fn finish(&mut self) {
        let n = self.particle_count();
        // Long rows: fewer than len / LONG_ROW rows hold partners (the count stops there).
        let needed = self.partners.len().div_ceil(Self::LONG_ROW);
        let filled = self.offsets.windows(2).filter(|row| row[1] > row[0]).take(needed).count();
        self.long_rows = filled < needed;
        let blocks = n.div_ceil(Self::BLOCK);
        // What each block touches, as two index intervals: partners below the block (periodic
        // wrap-around) and the block itself with everything above it. Empty interval = (MAX, 0).
        let mut touched = std::mem::take(&mut self.touched);
        let (offsets, partners) = (&self.offsets, &self.partners);
        (0..blocks)
            .into_par_iter()
            .map(|b| {
                let (first, end) = (b * Self::BLOCK, ((b + 1) * Self::BLOCK).min(n));
                block_reach(&partners[offsets[first] as usize..offsets[end] as usize], first as u32, end as u32 - 1)
            })
            .collect_into_vec(&mut touched);
        // Greedy phases: a block joins the first phase none of whose blocks it overlaps. The
        // per-phase lists are reused from the last build; `used` of them are live.
        let mut phases = std::mem::take(&mut self.phases);
        let mut used = 0;
        for b in 0..blocks {
            let free = |phase: &Vec<u32>| phase.iter().all(|&o| !intervals_meet(&touched[b], &touched[o as usize]));
            match phases[..used].iter().position(free) {
                Some(p) => phases[p].push(b as u32),
                None => {
                    if used == phases.len() {
                        phases.push(Vec::new());
                    }
                    phases[used].clear();
                    phases[used].push(b as u32);
                    used += 1;
                }
            }
        }
        self.phase_offsets.clear();
        self.phase_offsets.push(0);
        self.phase_blocks.clear();
        for p in &phases[..used] {
            self.phase_blocks.extend_from_slice(p);
            self.phase_offsets.push(self.phase_blocks.len() as u32);
        }
        self.touched = touched;
        self.phases = phases;
    }
}

/// Writes row i into the slots of row i, for the rows `rows`, into `slots` (their slots, from the
/// first row's start): halves of the rows in parallel, a block's worth serially.
fn fill_slot_rows(offsets: &[u32], rows: Range<usize>, slots: &mut [u32]) {
    if rows.len() <= PairList::BLOCK {
        let base = offsets[rows.start] as usize;
        for i in rows {
            slots[offsets[i] as usize - base..offsets[i + 1] as usize - base].fill(i as u32);
        }
        return;
    }
    let middle = rows.start + rows.len() / 2;
    let (low, high) = slots.split_at_mut((offsets[middle] - offsets[rows.start]) as usize);
    rayon::join(
        || fill_slot_rows(offsets, rows.start..middle, low),
        || fill_slot_rows(offsets, middle..rows.end, high),
    );
}

/// Whether any interval of one block's [`block_reach`] meets any of another's (empty intervals,
/// (MAX, 0), meet none).
fn intervals_meet(a: &[(u32, u32); 2], b: &[(u32, u32); 2]) -> bool {
    a.iter().any(|&(a0, a1)| b.iter().any(|&(b0, b1)| a0 <= b1 && b0 <= a1))
}

impl crate::phase::Schedule for PairList {
    fn phase_count(&self) -> usize {
        PairList::phase_count(self)
    }

    fn phase(&self, p: usize) -> &[u32] {
        PairList::phase(self, p)
    }

    fn block_count(&self) -> usize {
        self.touched.len()
    }

    fn may_share(&self, a: usize, b: usize) -> bool {
        intervals_meet(&self.touched[a], &self.touched[b])
    }
}

/// What the rows `start..=last` of a block touch, as two index intervals: the partners below
/// the block (periodic wrap-around; empty = (MAX, 0)) and the block with everything above it.
fn block_reach(partners: &[u32], start: u32, last: u32) -> [(u32, u32); 2] {
    #[cfg(target_arch = "x86_64")]
    if super::candidate_filter::available() {
        // SAFETY: the CPU has AVX2.
        return unsafe { block_reach_avx2(partners, start, last) };
    }
    block_reach_with(partners, start, last)
}

/// [`block_reach`] compiled for AVX2, where its loop runs eight partners at a time.
///
/// # Safety
/// The CPU supports AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn block_reach_avx2(partners: &[u32], start: u32, last: u32) -> [(u32, u32); 2] {
    block_reach_with(partners, start, last)
}

/// [`block_reach`]'s loops: the least and greatest partner (plain reductions, which vectorise),
/// and only for a block with partners below it (wrapping around a periodic face) the greatest
/// of those.
#[inline(always)]
fn block_reach_with(partners: &[u32], start: u32, last: u32) -> [(u32, u32); 2] {
    let lowest = partners.iter().copied().fold(u32::MAX, u32::min);
    let highest = partners.iter().copied().fold(last, u32::max);
    let below = if lowest < start {
        (lowest, partners.iter().copied().filter(|&j| j < start).fold(0, u32::max))
    } else {
        (u32::MAX, 0)
    };
    [below, (start, highest)]
}

#[cfg(test)]
mod tests {
    use super::{block_reach, block_reach_with, PairList};
    use proptest::prelude::*;

    proptest! {
        /// The vectorised block reach (and its portable form) equals the plain loop over the
        /// partners, one at a time.
        #[test]
        fn block_reach_matches_the_plain_loop(partners in proptest::collection::vec(0u32..5000, 0..300),
                start in 0u32..5000, rows in 1u32..600) {
            let last = start + rows - 1;
            let (mut below, mut above) = ((u32::MAX, 0u32), (start, last));
            for &j in &partners {
                if j < start {
                    below = (below.0.min(j), below.1.max(j));
                } else {
                    above.1 = above.1.max(j);
                }
            }
            prop_assert_eq!(block_reach(&partners, start, last), [below, above]);
            prop_assert_eq!(block_reach_with(&partners, start, last), [below, above]);
        }
    }

    /// A list over `n` particles whose row `i` holds the partners `rows(i)`.
    fn list_of(n: u32, rows: impl Fn(u32) -> Vec<u32>) -> PairList {
        let mut list = PairList::default();
        list.begin(n as usize);
        for i in 0..n {
            for j in rows(i) {
                list.push(j);
            }
            list.end_row();
        }
        list.finish();
        list
    }

    /// The row noted for every slot is the row holding it, over empty rows, short and long
    /// ones, and blocks of the schedule (512 rows) of uneven size.
    #[test]
    fn slot_rows_name_the_row_of_every_slot() {
        let n = 1300;
        let mut list = list_of(n, |i| match i % 7 {
            0 | 3 => vec![],
            1 => (0..40).map(|k| (i + k + 1) % n).collect(),
            _ => vec![(i + 1) % n, (i + 5) % n],
        });
        assert_eq!(list.slot_rows(), None);
        list.note_slot_rows();
        let expected: Vec<u32> = (0..n as usize).flat_map(|i| list.row(i).map(move |_| i as u32)).collect();
        assert_eq!(list.slot_rows(), Some(expected.as_slice()));
        // A new build forgets them until noted again.
        list.begin(n as usize);
        assert_eq!(list.slot_rows(), None);
    }

    proptest! {
        /// The end of a run of rows with the same direct flag is the first later row whose flag
        /// differs, or the row count, for runs within a word of flags, across words and up to
        /// the last (partly used) word.
        #[test]
        fn a_direct_run_ends_where_the_flag_first_changes(
            words in proptest::collection::vec(prop_oneof![Just(0u64), Just(u64::MAX), any::<u64>()], 1..5),
            cut in 0usize..64,
        ) {
            let n = (64 * words.len() - cut).max(1);
            let mut list = PairList::default();
            list.fill_rows(n, |_, ends, direct| {
                ends.fill(0);
                direct.copy_from_slice(&words[..n.div_ceil(64)]);
                0
            });
            list.finish();
            for i in 0..n {
                let expected = (i + 1..n).find(|&k| list.is_direct(k) != list.is_direct(i)).unwrap_or(n);
                prop_assert_eq!(list.direct_run(i), (list.is_direct(i), expected), "row {}", i);
            }
        }
    }

    #[test]
    fn long_rows_are_judged_over_the_rows_that_hold_partners() {
        let wide = PairList::LONG_ROW as u32;
        // One grain-like row of LONG_ROW + 1 partners among empty rows: long.
        assert!(list_of(200, |i| if i == 0 { (1..=wide + 1).collect() } else { vec![] }).has_long_rows());
        // Exactly LONG_ROW partners: not long.
        assert!(!list_of(200, |i| if i == 0 { (1..=wide).collect() } else { vec![] }).has_long_rows());
        // Fluid-like rows of a few partners each: not long, whatever the total.
        assert!(!list_of(5000, |i| (i + 1..(i + 7).min(5000)).collect()).has_long_rows());
        // The mean over the rows with partners decides: rows of L and L and 1 partners.
        let mixed = |long: u32| {
            list_of(300, move |i| match i {
                0 => (1..=long).collect(),
                100 => (101..=100 + long).collect(),
                200 => vec![201],
                _ => vec![],
            })
        };
        assert!(mixed(wide + 40).has_long_rows()); // (2 L + 1) / 3 = 69.7 partners a row
        assert!(!mixed(wide + 10).has_long_rows()); // 49.7
        assert!(!PairList::default().has_long_rows());
    }
}
