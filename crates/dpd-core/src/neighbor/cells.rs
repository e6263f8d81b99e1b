//! Linked cells: particles binned into cells of edge at least the search radius, so every
//! partner of a particle lies in its own cell or one of the 26 around it.
//!
//! The stencil is scanned in *strips*: the cells of one (y, z) row that a particle's stencil
//! covers are consecutive in memory, so each strip is one contiguous range of particles; the
//! forward half stencil is 5 strips. Cells of half the radius (13 strips scanning 58 % of the
//! volume) were measured slower for the DPD fluid: at ρ = 3 they hold about one particle, and
//! the per-strip work outweighs the candidates saved (docs/performance.md).

#[cfg(target_arch = "x86_64")]
use super::candidate_filter;
use super::{ChannelSpec, Groups, PairList};
use crate::domain::Domain;
use crate::pair::RadiusCutoff;
use crate::particles::{Particles, Species};
use crate::sweep::DisjointWrites;
use crate::Vec3;
use rayon::prelude::*;
use std::ops::Range;

/// A contiguous run of cells `first..=last` (linear indices) seen through one image `shift`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Strip {
    first: usize,
    last: usize,
    shift: Vec3,
    /// The strip starts at the row particle's own cell: scan only the slots after it.
    after_self: bool,
}

/// Where a row particle lies in its cell and how far it searches: its stencil then leaves out
/// the cells no point of which lies within `radius` of it (see [`CellList::unaliased_strips`]).
#[derive(Debug, Clone, Copy)]
struct RowTrim {
    /// The particle's position within its cell along each axis, in cells (0 to 1).
    fraction: Vec3,
    /// The row's search radius.
    radius: f64,
}

/// A strip resolved to the slots of its particles, `first..last`, seen through `shift`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    first: usize,
    last: usize,
    shift: Vec3,
    after_self: bool,
}

/// A reusable cell grid. [`CellList::build`] bins the partner group of a channel and scans the
/// stencil of every row particle (the forward half when pairing one group with itself).
#[derive(Debug, Clone, Default)]
pub struct CellList {
    dims: [usize; 3],
    inverse_cell: Vec3,
    cell_start: Vec<u32>,
    members: Vec<u32>,
    member_positions: Vec<Vec3>,
    /// The particles were binned in storage order and inside the box: `member_positions` is
    /// empty and the positions themselves are scanned.
    in_order: bool,
    slot_of: Vec<u32>,
    /// Next free slot of each cell while binning, for each piece of the parallel binning.
    fill: Vec<u32>,
    /// The pieces of rows of the list build.
    pieces: Vec<Piece>,
    /// The cell size of the last binning.
    binned_cell: f64,
    /// Every particle binned last lay inside the box (its position wraps to itself).
    binned_inside: bool,
    /// The particles were re-sorted into the order of the last binning, which holds them all
    /// ([`CellList::take_order_for_sorting`]): a build on the same grid keeping every particle need
    /// not bin again.
    presorted: bool,
    /// Where a build reuses the re-sort's grid for a channel that does not take every particle
    /// as a partner: bit k of word k / 64 is set where slot k (particle k) is not a partner.
    others: Vec<u64>,
}

/// The settings of one pair search, shared by the pieces that run it.
#[derive(Clone, Copy)]
struct Search<'a> {
    spec: &'a ChannelSpec,
    species: &'a [Species],
    positions: &'a [Vec3],
    radii: &'a [f64],
    domain: &'a Domain,
    reach: i32,
    half: bool,
    aliased: bool,
    ordered: bool,
    radius_squared: f64,
    /// With the channel's radius rule: (the rule, the largest partner radius, the skin), which
    /// bound each row's search radius by rule(row radius, largest partner) + skin.
    row_bound: Option<(RadiusCutoff, f64, f64)>,
    /// Every binned particle's position lies inside the box (its binned copy is itself).
    members_inside: bool,
    /// Particles that are not the channel's partners are binned too (the re-sort's grid
    /// reused): a row whose stencil holds one ([`CellList::others`]) drops them from its
    /// partners.
    filter_partners: bool,
    /// [`CellList::others`] where `filter_partners`.
    others: &'a [u64],
    /// Each row's stencil is cut to the cells within its own search radius of the row particle
    /// ([`RowTrim`]): for searches through more than one cell layer with rows of a group of
    /// their own (a few grains reaching far into a fluid), where a row scans many times more
    /// candidates than its stencil has strips.
    trim_rows: bool,
}

impl Search<'_> {
    /// The squared search radius of row particle `i`: the channel's, or less under its radius
    /// rule.
    #[inline(always)]
    fn row_radius_squared(&self, i: usize) -> f64 {
        match self.row_bound {
            Some((rule, largest_partner, skin)) => {
                let bound = (rule.distance(self.radii[i], largest_partner) + skin).max(0.0);
                (bound * bound).min(self.radius_squared)
            }
            None => self.radius_squared,
        }
    }
}

/// One piece of consecutive rows of a list build: where in the partner array it writes, what
/// it wrote, and its reusable stencil buffers.
#[derive(Debug, Clone, Default)]
struct Piece {
    /// Its rows: consecutive, a whole number of 64-row words of direct flags (but in the last).
    rows: Range<usize>,
    /// The first slot of its region of the partner array (which ends where the next begins).
    start: usize,
    /// Partners written in its region, and after them in `overflow`.
    len: usize,
    overflow_len: usize,
    /// Rows that found no room in the region go on here (reused capacity).
    overflow: Vec<u32>,
    /// The most slots a row of the last build might have needed (see [`RowsBuilt::widest`]).
    widest: usize,
    /// Where its partners are moved when the regions are closed up.
    destination: usize,
    stencil: Stencil,
}

/// The reusable buffers of a row scan: the strips of the row's cell and their slot ranges.
#[derive(Debug, Clone, Default)]
struct Stencil {
    strips: Vec<Strip>,
    spans: Vec<Span>,
}

/// Where [`CellList::build_rows`] writes its rows: partners from `partners[len]` on; each row's
/// end, `base` plus the partners' end in `partners` after it, from `ends[0]` (the first row's);
/// the direct flags ([`PairList::is_direct`]) into `direct`, whose word 0 holds the first row's.
struct RowsOut<'a> {
    partners: &'a mut [u32],
    base: usize,
    len: usize,
    ends: &'a mut [u32],
    direct: &'a mut [u64],
}

/// What [`CellList::build_rows`] did: the partners' end in its `partners`, the row it stopped
/// at because the row's candidates might not fit (rows before it are complete), and the most
/// slots a row asked for (candidates plus [`VECTOR_SLACK`]).
struct RowsBuilt {
    len: usize,
    stopped_at: Option<usize>,
    widest: usize,
}

/// Closes up the regions the `pieces` (of `rows_per_piece` rows each) were built into: each
/// piece's partners, region part then overflow, follow the pieces before it from slot 0, and its
/// row ends (counted from its first slot) move with it. Returns the pair count.
fn close_up(pieces: &mut [Piece], rows_per_piece: usize, partners: &mut Vec<u32>, ends: &mut [u32]) -> usize {
    let mut len = 0;
    for piece in pieces.iter_mut() {
        piece.destination = len;
        len += piece.len + piece.overflow_len;
    }
    if partners.len() < len {
        grow(partners, len);
    }
    // The row ends in parallel; then the partners: pieces moving down in order, then those
    // moving up in reverse order, so that no piece's new place overwrites one still to move;
    // the overflows last.
    ends.par_chunks_mut(rows_per_piece).zip(&*pieces).for_each(|(ends, piece)| {
        if piece.destination != 0 {
            ends.iter_mut().for_each(|end| *end += piece.destination as u32);
        }
    });
    let down = pieces.iter().filter(|piece| piece.destination < piece.start);
    let up = pieces.iter().rev().filter(|piece| piece.destination > piece.start);
    for piece in down.chain(up) {
        partners.copy_within(piece.start..piece.start + piece.len, piece.destination);
    }
    for piece in pieces.iter().filter(|piece| piece.overflow_len != 0) {
        let at = piece.destination + piece.len;
        partners[at..at + piece.overflow_len].copy_from_slice(&piece.overflow[..piece.overflow_len]);
    }
    len
}

/// Whether any bit of `words` (bit k in word k / 64) in `range` is set.
fn any_bit(words: &[u64], range: Range<usize>) -> bool {
    if range.is_empty() {
        return false;
    }
    let (first, last) = (range.start / 64, (range.end - 1) / 64);
    (first..=last).any(|w| {
        let mut word = words[w];
        if w == first {
            word &= u64::MAX << (range.start % 64);
        }
        if w == last {
            word &= u64::MAX >> (63 - (range.end - 1) % 64);
        }
        word != 0
    })
}

/// Grows `partners` to `len` entries; where the capacity must grow, to a sixteenth more than
/// that, not double: the array is the largest of the list (4 bytes a pair) and is reused at
/// every rebuild.
fn grow(partners: &mut Vec<u32>, len: usize) {
    if partners.capacity() < len {
        partners.reserve_exact(len + len / 16 - partners.len());
    }
    partners.resize(len, 0);
}

/// Spare slots in each parallel piece's region past the pairs its rows had at the last build:
/// this many (or the most its widest row asked for), plus one in [`REGION_MARGIN_ONE_IN`] of
/// those pairs.
const REGION_SPARE: usize = 1024;

/// See [`REGION_SPARE`].
const REGION_MARGIN_ONE_IN: usize = 32;

/// The particles of one strip, tested against one row particle.
#[derive(Clone, Copy)]
struct Candidates<'a> {
    /// Their (binned) positions.
    positions: &'a [Vec3],
    /// The row particle's position, shifted into the strip's image.
    origin: Vec3,
    radius_squared: f64,
    /// The row particle.
    row: u32,
}

impl Candidates<'_> {
    /// Writes the storage indices (from `indices`, one per position) of the candidates closer
    /// than the radius (and, if `ORDERED`, above the row particle) to the front of `out` and
    /// returns how many; `ALIASED`: separations by the minimum image. Branch-free compaction:
    /// every candidate is written, the cursor advances only on a hit. `out` holds at least one
    /// slot per candidate.
    #[inline(always)]
    fn compact<const ALIASED: bool, const ORDERED: bool>(
        &self,
        indices: impl Iterator<Item = u32>,
        domain: &Domain,
        out: &mut [u32],
    ) -> usize {
        assert!(out.len() >= self.positions.len());
        let mut len = 0;
        for (&x, j) in self.positions.iter().zip(indices) {
            let d = if ALIASED { domain.minimum_image(x - self.origin) } else { x - self.origin };
            // SAFETY: `len` counts the hits before this candidate, so it is at most the
            // candidate's index, which is below positions.len() <= out.len() (asserted).
            unsafe { *out.get_unchecked_mut(len) = j };
            let keep = (d.length_squared() < self.radius_squared) & (!ORDERED | (j > self.row));
            len += keep as usize;
        }
        len
    }

    /// [`Candidates::compact`] for candidates stored at consecutive indices from `first`; with
    /// `VECTOR`, which only a caller compiled for AVX2 may set, groups of four go through
    /// [`candidate_filter`]'s vector filter (the same indices in the same order).
    /// `readable` continues the strip's positions to the end of the array; the vector filter
    /// may read that far and write up to [`VECTOR_SLACK`] slots of `out` past the strip.
    #[inline(always)]
    fn compact_run<const ALIASED: bool, const ORDERED: bool, const VECTOR: bool>(
        &self,
        readable: &[Vec3],
        first: u32,
        domain: &Domain,
        out: &mut [u32],
    ) -> usize {
        let count = self.positions.len();
        #[cfg(target_arch = "x86_64")]
        let (consumed, kept) = if VECTOR && !ALIASED && !ORDERED {
            // SAFETY: VECTOR is set only where the CPU has AVX2 (see CellList::build_rows).
            unsafe {
                candidate_filter::within_radius_in_fours(readable, count, self.origin, self.radius_squared, first, out)
            }
        } else {
            (0, 0)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (consumed, kept) = {
            let _ = readable;
            (0, 0)
        };
        let rest = Candidates { positions: &self.positions[consumed..], ..*self };
        kept + rest.compact::<ALIASED, ORDERED>(first + consumed as u32.., domain, &mut out[kept..count])
    }
}

/// A channel reuses the re-sort's grid of every particle when at most one particle in this many
/// is not its partner.
const MAY_FILTER_ONE_IN: usize = 8;

/// The longest stencil reach (in cells along each axis) at which a channel of a longer radius
/// searches the re-sort's grid instead of binning its own cells.
const MAX_GRID_REACH: i32 = 5;

/// Spare partner slots past a row's candidates, for the vector filter's last group.
const VECTOR_SLACK: usize = 3;

const NOT_BINNED: u32 = u32::MAX;

/// Particles per parallel task of the grid's passes over all particles.
const PIECE: usize = 4096;

impl CellList {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Bins the particles accepted by `keep` into cells of edge at least `cell_size`; afterwards
    /// [`CellList::order`] lists them cell by cell.
    pub fn bin(&mut self, positions: &[Vec3], domain: &Domain, cell_size: f64, keep: impl Fn(usize) -> bool + Sync) {
        self.bin_stored(positions, domain, cell_size, keep, false);
    }

    /// Bins every particle by the position a re-sort will store for it, `domain.wrap(x)`; returns
    /// the first particle whose wrapped position lies outside a closed axis of the box, if any
    /// (the binning is then of no use). [`CellList::take_order_for_sorting`] follows.
    pub(crate) fn bin_for_sorting(&mut self, positions: &[Vec3], domain: &Domain, cell_size: f64) -> Option<usize> {
        self.bin_stored(positions, domain, cell_size, |_| true, true)
    }

    /// Bins the particles accepted by `keep` by their stored positions: `x`, or with
    /// `wrap_first` the `domain.wrap(x)` a re-sort stores. Notes whether every stored position
    /// lies inside the box (wraps to itself) and returns, with `wrap_first`, the first particle
    /// whose stored position lies outside a closed axis.
    fn bin_stored(
        &mut self,
        positions: &[Vec3],
        domain: &Domain,
        cell_size: f64,
        keep: impl Fn(usize) -> bool + Sync,
        wrap_first: bool,
    ) -> Option<usize> {
        self.presorted = false;
        self.binned_cell = cell_size;
        let len = domain.lengths();
        for k in 0..3 {
            // Cap the cell count so a tiny radius in a huge box cannot exhaust memory.
            let m = ((len[k] / cell_size).floor() as usize).clamp(1, 1 << 10);
            self.dims[k] = m;
            self.inverse_cell[k] = m as f64 / len[k];
        }
        let cells = self.dims[0] * self.dims[1] * self.dims[2];
        let n = positions.len();
        self.cell_start.clear();
        self.cell_start.resize(cells + 1, 0);
        // First pass: the cell of every kept particle (parked in slot_of, in parallel), noting
        // whether every stored position lies inside the box and the first outside a closed
        // axis; then the counts per cell.
        let mut cells_of = std::mem::take(&mut self.slot_of);
        cells_of.resize(n, 0);
        let this = &*self;
        let (inside, first_outside) = cells_of
            .par_chunks_mut(PIECE)
            .zip(positions.par_chunks(PIECE))
            .enumerate()
            .map(|(piece, (cells, xs))| {
                let (mut inside, mut first_outside) = (true, usize::MAX);
                for (i, (cell, &x)) in (piece * PIECE..).zip(cells.iter_mut().zip(xs)) {
                    *cell = if keep(i) {
                        let stored = if wrap_first { domain.wrap(x) } else { x };
                        if wrap_first && first_outside == usize::MAX && !domain.contains(stored) {
                            first_outside = i;
                        }
                        let wrapped = domain.wrap(stored);
                        inside &= wrapped == stored;
                        this.cell_index(this.cell_coords(domain, wrapped)) as u32
                    } else {
                        NOT_BINNED
                    };
                }
                (inside, first_outside)
            })
            .reduce(|| (true, usize::MAX), |a, b| (a.0 && b.0, a.1.min(b.1)));
        self.binned_inside = inside;
        self.slot_of = cells_of;
        // A stable counting sort by cell (each cell's members in storage order) over `pieces`
        // consecutive ranges of particles, counted and placed in parallel: `fill` holds, piece
        // after piece, the next free slot of each cell.
        let threads = rayon::current_num_threads();
        let pieces = if threads > 1 { threads.min(n.div_ceil(PIECE)).max(1) } else { 1 };
        let per_piece = n.div_ceil(pieces).max(1);
        self.fill.clear();
        self.fill.resize(pieces * cells, 0);
        self.fill.par_chunks_mut(cells).zip(self.slot_of.par_chunks(per_piece)).for_each(|(counts, cells_of)| {
            for &c in cells_of {
                if c != NOT_BINNED {
                    counts[c as usize] += 1;
                }
            }
        });
        let mut binned = 0;
        for c in 0..cells {
            self.cell_start[c] = binned;
            for k in 0..pieces {
                binned += std::mem::replace(&mut self.fill[k * cells + c], binned);
            }
        }
        self.cell_start[cells] = binned;
        self.members.clear();
        self.members.resize(binned as usize, 0);
        let members = DisjointWrites::new(&mut self.members);
        self.fill.par_chunks_mut(cells).zip(self.slot_of.par_chunks_mut(per_piece)).enumerate().for_each(
            |(k, (next, cells_of))| {
                for (i, c) in (k * per_piece..).zip(cells_of) {
                    if *c != NOT_BINNED {
                        let slot = next[*c as usize];
                        next[*c as usize] += 1;
                        // SAFETY: piece k's slots in cell c are the range after the earlier
                        // pieces' and before the later ones', all below `binned`: no two
                        // particles get the same slot.
                        unsafe { members.update(slot as usize, |m| *m = i as u32) };
                        *c = slot;
                    }
                }
            },
        );
        (first_outside != usize::MAX).then_some(first_outside)
    }

    /// Bytes of heap memory the grid holds (cells, binned copies, buffers of the list build).
    pub fn heap_bytes(&self) -> usize {
        use super::vec_bytes;
        let pieces: usize = (self.pieces.iter())
            .map(|piece| {
                vec_bytes(&piece.overflow) + vec_bytes(&piece.stencil.strips) + vec_bytes(&piece.stencil.spans)
            })
            .sum();
        vec_bytes(&self.cell_start)
            + vec_bytes(&self.members)
            + vec_bytes(&self.member_positions)
            + vec_bytes(&self.slot_of)
            + vec_bytes(&self.fill)
            + vec_bytes(&self.pieces)
            + vec_bytes(&self.others)
            + pieces
    }

    /// The binned particles, cell by cell (a locality-improving storage order).
    pub fn order(&self) -> &[u32] {
        &self.members
    }

    /// Moves [`CellList::order`] into `order` (whose old contents are dropped) and records that
    /// the particles are being permuted into it, every particle having been binned: particle k
    /// becomes member k, so the grid stays valid for the new storage order and the next
    /// [`CellList::build`] on it that keeps every particle skips binning. The caller permutes
    /// the particles by `order`, storing each position wrapped into the box as
    /// [`CellList::bin_for_sorting`] binned it, before that build.
    pub(crate) fn take_order_for_sorting(&mut self, order: &mut Vec<u32>) {
        std::mem::swap(&mut self.members, order);
        let n = order.len() as u32;
        self.members.clear();
        self.members.extend(0..n);
        self.slot_of.clear();
        self.slot_of.extend(0..n);
        self.presorted = true;
    }

    /// The cell edge [`CellList::build`] uses for a search radius: the radius itself (cells grow
    /// to fill the box).
    pub fn cell_size(_domain: &Domain, radius: f64) -> f64 {
        radius
    }

    /// Whether stencil offsets alias on some periodic axis: with fewer than 3 cells along it,
    /// -1 and +1 reach the same cell, and the search visits each neighbouring cell once with the
    /// minimum image and j > i.
    fn aliased(domain: &Domain, radius: f64) -> bool {
        (0..3).any(|k| domain.is_periodic(k) && (domain.lengths()[k] / radius).floor() < 3.0)
    }

    /// Builds the list of pairs of `spec` closer than `radius` (the Verlet list passes
    /// cutoff + skin); under the channel's radius rule, a row lists only partners closer than
    /// rule(its radius, the largest partner radius) + (radius − cutoff), which keeps every pair
    /// of radii a, b closer than rule(a, b) + (radius − cutoff). Positions may lie outside the
    /// periodic box: they are wrapped for binning.
    pub fn build(
        &mut self,
        particles: &Particles,
        domain: &Domain,
        spec: &ChannelSpec,
        radius: f64,
        out: &mut PairList,
    ) {
        let (positions, species, radii) = (particles.positions(), particles.species(), particles.radii());
        // The re-sort's grid (every particle binned) serves a channel that takes nearly every
        // particle as a partner too: the few others are dropped from each row's partners
        // (`filter_partners`), which costs less than binning the channel's own copies. A longer
        // radius than the grid's is searched through a stencil of more of its cells.
        let n = positions.len();
        let grid_reach =
            (self.presorted && self.members.len() == n).then(|| self.reach_on_grid(domain, radius)).flatten();
        // Counted only where the grid could serve: other builds bin the partners anyway.
        let partner_count = grid_reach.map(|_| self.mark_others(species, spec));
        let reuse = partner_count.is_some_and(|count| count >= n - n / MAY_FILTER_ONE_IN);
        let filter_partners = reuse && partner_count != Some(n);
        let (reach, aliased) = match (reuse, grid_reach) {
            (true, Some(reach)) if reach > 1 => (reach, false),
            _ => (1, Self::aliased(domain, radius)),
        };
        if !reuse {
            // Binning replaces the re-sort's grid.
            self.bin(positions, domain, radius, |i| spec.in_second(species[i]));
        }
        // Particles already stored cell by cell and inside the box (as the Verlet list leaves
        // them after its re-sort) are scanned in place; otherwise from binned copies. Whether
        // they lie inside was noted by the binning, of these positions or (a re-sort's grid) of
        // the same ones before they were permuted.
        self.in_order = self.members.len() == n
            && self.binned_inside
            && (reuse
                || self
                    .members
                    .par_chunks(PIECE)
                    .enumerate()
                    .all(|(piece, members)| (piece * PIECE..).zip(members).all(|(k, &i)| k == i as usize)));
        self.member_positions.clear();
        let mut members_inside = true;
        if !self.in_order {
            let members = &self.members;
            members
                .par_iter()
                .map(|&i| domain.wrap(positions[i as usize]))
                .collect_into_vec(&mut self.member_positions);
            members_inside = (self.member_positions.par_iter().zip(members).with_min_len(PIECE))
                .all(|(wrapped, &i)| *wrapped == positions[i as usize]);
        }
        let within = matches!(spec.groups, Groups::Within(_));
        let half = within && !aliased;
        // A rule that grows with the radii (slope ≥ 0) is largest at the largest partner.
        let row_bound = spec.radius_rule.filter(|rule| rule.slope >= 0.0).map(|rule| {
            let largest_partner = (species.par_iter().zip(radii).with_min_len(PIECE))
                .filter(|(&s, _)| spec.in_second(s))
                .map(|(_, &r)| r)
                .reduce(|| 0.0, f64::max);
            (rule, largest_partner, (radius - spec.cutoff).max(0.0))
        });
        let search = Search {
            spec,
            species,
            positions,
            radii,
            domain,
            reach,
            half,
            aliased,
            // Without the half stencil, a within-group pair is seen from both sides: keep j > i.
            ordered: within && !half,
            radius_squared: radius * radius,
            row_bound,
            members_inside,
            filter_partners,
            others: if filter_partners { &self.others } else { &[] },
            trim_rows: reach > 1 && !within,
        };
        // Rows are independent, so the list does not depend on how they are split. On several
        // threads, pieces of rows are built in parallel, each into its own region of the partner
        // array, sized by the pairs its rows had at the last build (rows that find no room go
        // on in the piece's overflow buffer); the regions are then closed up in place. One
        // thread, or a first build, fills the array in one pass that grows it as needed.
        let (last_ends, last_rows, last_len) = (out.offsets(), out.particle_count(), out.len());
        let threads = rayon::current_num_threads();
        let piece_count = if threads > 1 && last_rows == n { (4 * threads).min(n.div_ceil(1024)).max(1) } else { 1 };
        // Pieces of whole words of direct flags.
        let rows_per_piece = n.div_ceil(piece_count).next_multiple_of(64);
        let mut pieces = std::mem::take(&mut self.pieces);
        pieces.resize_with(piece_count, Piece::default);
        let mut regions_end = 0;
        for (k, piece) in pieces.iter_mut().enumerate() {
            piece.rows = (k * rows_per_piece).min(n)..((k + 1) * rows_per_piece).min(n);
            let last_pairs = if last_rows == n {
                (last_ends[piece.rows.end] - last_ends[piece.rows.start]) as usize
            } else {
                last_len * piece.rows.len() / last_rows.max(1)
            };
            piece.start = regions_end;
            regions_end += last_pairs + last_pairs / REGION_MARGIN_ONE_IN + piece.widest.max(REGION_SPARE);
        }
        let this = &*self;
        out.fill_rows(n, |partners, ends, direct| {
            if partners.len() < regions_end {
                grow(partners, regions_end);
            }
            if let [piece] = &mut pieces[..] {
                let built = this.build_growing(&search, 0..n, &mut piece.stencil, partners, 0, ends, direct);
                piece.widest = built.widest;
                return built.len;
            }
            this.build_pieces(&search, &mut pieces, &mut partners[..], ends, direct);
            close_up(&mut pieces, rows_per_piece, partners, ends)
        });
        self.pieces = pieces;
        out.finish();
        if spec.slot_rows {
            out.note_slot_rows();
        }
    }

    /// The stencil reach at which the grid, binned last for a radius of `binned_cell`, covers a
    /// search radius `radius`: 1 for that radius itself; for a longer one the fewest cells that
    /// span it (cells are at least `binned_cell` wide), at most [`MAX_GRID_REACH`], where every
    /// periodic axis holds more than twice that many cells (so that no offset aliases).
    fn reach_on_grid(&self, domain: &Domain, radius: f64) -> Option<i32> {
        if radius == self.binned_cell {
            return Some(1);
        }
        let cells = radius / self.binned_cell;
        if !(cells > 1.0 && cells <= MAX_GRID_REACH as f64) {
            return None;
        }
        let reach = cells.ceil() as i32;
        (0..3).all(|k| !domain.is_periodic(k) || self.dims[k] as i32 > 2 * reach).then_some(reach)
    }

    /// Ends the builds on the re-sort's grid ([`CellList::take_order_for_sorting`]): later
    /// builds bin again (the particles may have moved).
    pub(crate) fn release_sorting_grid(&mut self) {
        self.presorted = false;
    }

    /// Sets [`CellList::others`] for `spec` on the re-sort's grid (slot k holds particle k) and
    /// returns the number of partners.
    fn mark_others(&mut self, species: &[Species], spec: &ChannelSpec) -> usize {
        let mut words = std::mem::take(&mut self.others);
        (species.par_chunks(64).with_min_len(256))
            .map(|word| (word.iter().enumerate()).fold(0u64, |w, (k, &s)| w | ((!spec.in_second(s) as u64) << k)))
            .collect_into_vec(&mut words);
        let others: usize = words.iter().map(|w| w.count_ones() as usize).sum();
        self.others = words;
        species.len() - others
    }

    /// Builds the rows of `pieces` (consecutive) in parallel, each into its region of `partners`
    /// (which starts at the first piece's region) and, for rows that find no room there, its
    /// overflow buffer; `ends` and `direct` start at the first piece's first row. Row ends count
    /// from the piece's first slot.
    fn build_pieces(
        &self,
        search: &Search<'_>,
        pieces: &mut [Piece],
        partners: &mut [u32],
        ends: &mut [u32],
        direct: &mut [u64],
    ) {
        match pieces {
            [] => {}
            [piece] => {
                let rows = piece.rows.clone();
                let out = RowsOut { partners, base: 0, len: 0, ends, direct };
                let built = self.build_rows(search, rows.clone(), &mut piece.stencil, out);
                (piece.len, piece.widest, piece.overflow_len) = (built.len, built.widest, 0);
                if let Some(stop) = built.stopped_at {
                    let (ends, direct) = (&mut ends[stop - rows.start..], &mut direct[stop / 64 - rows.start / 64..]);
                    let (stencil, overflow) = (&mut piece.stencil, &mut piece.overflow);
                    let more = self.build_growing(search, stop..rows.end, stencil, overflow, built.len, ends, direct);
                    (piece.overflow_len, piece.widest) = (more.len, piece.widest.max(more.widest));
                }
            }
            _ => {
                let (left, right) = pieces.split_at_mut(pieces.len() / 2);
                let left_rows = right[0].rows.start - left[0].rows.start;
                let (partners_left, partners_right) = partners.split_at_mut(right[0].start - left[0].start);
                let (ends_left, ends_right) = ends.split_at_mut(left_rows);
                let (direct_left, direct_right) = direct.split_at_mut(left_rows.div_ceil(64).min(direct.len()));
                rayon::join(
                    || self.build_pieces(search, left, partners_left, ends_left, direct_left),
                    || self.build_pieces(search, right, partners_right, ends_right, direct_right),
                );
            }
        }
    }

    /// Builds rows `rows` into `buffer` from its start, their ends counted from slot `base`
    /// (`ends` and `direct` start at the first row), growing the buffer by a quarter whenever
    /// the next row might not fit.
    #[allow(clippy::too_many_arguments)]
    fn build_growing(
        &self,
        search: &Search<'_>,
        rows: Range<usize>,
        stencil: &mut Stencil,
        buffer: &mut Vec<u32>,
        base: usize,
        ends: &mut [u32],
        direct: &mut [u64],
    ) -> RowsBuilt {
        let (mut row, mut len, mut widest) = (rows.start, 0, 0);
        loop {
            let (ends, direct) = (&mut ends[row - rows.start..], &mut direct[row / 64 - rows.start / 64..]);
            let out = RowsOut { partners: &mut buffer[..], base, len, ends, direct };
            let built = self.build_rows(search, row..rows.end, stencil, out);
            (len, widest) = (built.len, widest.max(built.widest));
            match built.stopped_at {
                Some(stop) => row = stop,
                None => return RowsBuilt { len, stopped_at: None, widest },
            }
            grow(buffer, buffer.len() + (buffer.len() / 4).max(REGION_SPARE));
        }
    }

    /// Finds the partners of rows `rows` into `out`, stopping before a row whose candidates
    /// might not fit.
    fn build_rows(
        &self,
        search: &Search<'_>,
        rows: Range<usize>,
        stencil: &mut Stencil,
        out: RowsOut<'_>,
    ) -> RowsBuilt {
        match (self.in_order, search.aliased, search.ordered) {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2.
            (true, false, false) if candidate_filter::available() => unsafe {
                self.build_rows_avx2(search, rows, stencil, out)
            },
            (true, false, false) => self.build_rows_with::<true, false, false, false>(search, rows, stencil, out),
            (true, false, true) => self.build_rows_with::<true, false, true, false>(search, rows, stencil, out),
            (true, true, false) => self.build_rows_with::<true, true, false, false>(search, rows, stencil, out),
            (true, true, true) => self.build_rows_with::<true, true, true, false>(search, rows, stencil, out),
            (false, false, false) => self.build_rows_with::<false, false, false, false>(search, rows, stencil, out),
            (false, false, true) => self.build_rows_with::<false, false, true, false>(search, rows, stencil, out),
            (false, true, false) => self.build_rows_with::<false, true, false, false>(search, rows, stencil, out),
            (false, true, true) => self.build_rows_with::<false, true, true, false>(search, rows, stencil, out),
        }
    }

    /// [`CellList::build_rows`] in its commonest form (particles in place, no aliasing, no order
    /// test), compiled for AVX2 so that the candidates are filtered four at a time.
    ///
    /// # Safety
    /// The CPU supports AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    unsafe fn build_rows_avx2(
        &self,
        search: &Search<'_>,
        rows: Range<usize>,
        stencil: &mut Stencil,
        out: RowsOut<'_>,
    ) -> RowsBuilt {
        self.build_rows_with::<true, false, false, true>(search, rows, stencil, out)
    }

    /// [`CellList::build_rows`] for particles scanned in place (`IN_ORDER`: slot k holds
    /// particle k, inside the box) or from binned copies, with aliased stencil offsets
    /// (`ALIASED`: separations by the minimum image) or not, keeping only partners above the row
    /// (`ORDERED`) or all; `VECTOR` (set only on CPUs with AVX2, by a caller compiled for it)
    /// filters runs of in-place candidates four at a time.
    #[inline(always)]
    fn build_rows_with<const IN_ORDER: bool, const ALIASED: bool, const ORDERED: bool, const VECTOR: bool>(
        &self,
        search: &Search<'_>,
        rows: Range<usize>,
        stencil: &mut Stencil,
        out: RowsOut<'_>,
    ) -> RowsBuilt {
        let Search { spec, species, positions, domain, reach, half, members_inside, .. } = *search;
        let binned_positions: &[Vec3] = if IN_ORDER { positions } else { &self.member_positions };
        let Stencil { strips, spans } = stencil;
        let RowsOut { partners, base, mut len, ends, direct: direct_words } = out;
        let first_word = rows.start / 64;
        // The flags of the rows before the first in its word were written already.
        let mut word = direct_words.first().map_or(0, |&w| w & ((1u64 << (rows.start % 64)) - 1));
        let mut cached_cell = usize::MAX;
        // Candidates of all spans of the cached cell: an upper bound on a row's partners.
        let mut candidates_per_row = 0;
        let mut widest = 0;
        // Whether the cached cell's spans all lie in the primary image (rows found through them
        // are direct when the positions scanned are the particles' own).
        let mut spans_direct = false;
        // Whether the cached cell's spans hold a particle that is not a partner (to be dropped).
        let mut spans_hold_others = false;
        // In place, row i is slot i: its cell (and the cell's coordinates) are found by walking
        // the cell starts forward.
        let mut walked_cell = if IN_ORDER {
            self.cell_start.partition_point(|&start| start as usize <= rows.start).saturating_sub(1)
        } else {
            0
        };
        let mut walked_coords = self.cell_of_index(walked_cell);
        for i in rows.clone() {
            if spec.in_first(species[i]) {
                let (xi, cell, ci) = if IN_ORDER {
                    while self.cell_start[walked_cell + 1] as usize <= i {
                        walked_cell += 1;
                        self.next_cell(&mut walked_coords);
                    }
                    (positions[i], walked_cell, walked_coords)
                } else {
                    let xi = domain.wrap(positions[i]);
                    let ci = self.cell_coords(domain, xi);
                    (xi, self.cell_index(ci), ci)
                };
                let row_radius_squared = search.row_radius_squared(i);
                // A trimmed stencil is the row's own; others are the cell's.
                let trim = (!ALIASED && search.trim_rows).then(|| RowTrim {
                    fraction: (xi - domain.lo()) * self.inverse_cell
                        - Vec3::new(ci[0] as f64, ci[1] as f64, ci[2] as f64),
                    radius: row_radius_squared.sqrt(),
                });
                if cell != cached_cell || trim.is_some() {
                    // Interior spans lie in the primary image.
                    spans_direct = !ALIASED;
                    if ALIASED || reach != 1 || !self.interior_spans(cell, ci, half, spans) {
                        if ALIASED {
                            self.stencil_strips(domain, ci, reach, half, true, strips);
                        } else {
                            self.unaliased_strips(domain, ci, reach, half, trim, strips);
                        }
                        spans.clear();
                        spans.extend(strips.iter().map(|strip| Span {
                            first: self.cell_start[strip.first] as usize,
                            last: self.cell_start[strip.last + 1] as usize,
                            shift: strip.shift,
                            after_self: strip.after_self,
                        }));
                        spans_direct &= strips.iter().all(|strip| strip.shift == Vec3::ZERO);
                    }
                    candidates_per_row = spans.iter().map(|span| span.last - span.first).sum();
                    spans_hold_others = search.filter_partners
                        && spans.iter().any(|span| any_bit(search.others, span.first..span.last));
                    widest = widest.max(candidates_per_row + VECTOR_SLACK);
                    cached_cell = cell;
                }
                let direct = spans_direct && (IN_ORDER || (members_inside && xi == positions[i]));
                if len + candidates_per_row + VECTOR_SLACK > partners.len() {
                    if i % 64 != 0 {
                        direct_words[i / 64 - first_word] = word;
                    }
                    return RowsBuilt { len, stopped_at: Some(i), widest };
                }
                let row_start = len;
                for span in spans.iter() {
                    // The row's own strip starts just after the row particle's slot.
                    let first = match (span.after_self, IN_ORDER) {
                        (false, _) => span.first,
                        (true, true) => i + 1,
                        (true, false) => self.slot_of[i] as usize + 1,
                    };
                    let count = span.last - first;
                    let candidates = Candidates {
                        positions: &binned_positions[first..span.last],
                        origin: xi - span.shift,
                        radius_squared: row_radius_squared,
                        row: i as u32,
                    };
                    let out = &mut partners[len..len + count + VECTOR_SLACK];
                    len += if IN_ORDER {
                        candidates.compact_run::<ALIASED, ORDERED, VECTOR>(
                            &binned_positions[first..],
                            first as u32,
                            domain,
                            out,
                        )
                    } else {
                        candidates.compact::<ALIASED, ORDERED>(
                            self.members[first..span.last].iter().copied(),
                            domain,
                            out,
                        )
                    };
                }
                let excluded_row = spec.excluded.contains(species[i]);
                if spans_hold_others || excluded_row {
                    // Branch-free, like the candidates' compaction.
                    let mut kept = row_start;
                    for k in row_start..len {
                        let j = partners[k];
                        partners[kept] = j;
                        kept += spec.lists(species[i], species[j as usize]) as usize;
                    }
                    len = kept;
                }
                word |= (direct as u64) << (i % 64);
            }
            ends[i - rows.start] = (base + len) as u32;
            if (i + 1) % 64 == 0 {
                direct_words[i / 64 - first_word] = word;
                word = 0;
            }
        }
        if !rows.end.is_multiple_of(64) && !rows.is_empty() {
            direct_words[rows.end / 64 - first_word] = word;
        }
        RowsBuilt { len, stopped_at: None, widest }
    }

    /// The spans of the stencil (reach 1) of cell `cell` at coordinates `c`, the same and in the
    /// same order as [`CellList::unaliased_strips`] gives, when the stencil lies inside the grid
    /// (no wrap, no face): each (y, z) row is then the three cells around the centre's
    /// neighbour in that row, at a fixed offset in the linear index. Returns false, leaving
    /// `out` as it was, for other cells. About three cells in four of a 20³ grid are interior.
    #[inline(always)]
    fn interior_spans(&self, cell: usize, c: [usize; 3], half: bool, out: &mut Vec<Span>) -> bool {
        let [nx, ny, nz] = self.dims;
        // The half stencil reaches z + 1 only; the full one z - 1 too.
        let z_inside = c[2] + 1 < nz && (half || c[2] >= 1);
        if !(c[0] >= 1 && c[0] + 1 < nx && c[1] >= 1 && c[1] + 1 < ny && z_inside) {
            return false;
        }
        out.clear();
        let dzs = if half { 0..=1 } else { -1..=1 };
        for dz in dzs {
            for dy in -1isize..=1 {
                if half && dz == 0 && dy < 0 {
                    continue;
                }
                let own_row = half && dz == 0 && dy == 0;
                // The neighbour of `cell` in this row; the strip spans it and its x neighbours
                // (from `cell` itself in the own row of the half stencil).
                let centre = cell.wrapping_add_signed(dz * (nx * ny) as isize + dy * nx as isize);
                let from = if own_row { centre } else { centre - 1 };
                out.push(Span {
                    first: self.cell_start[from] as usize,
                    last: self.cell_start[centre + 2] as usize,
                    shift: Vec3::ZERO,
                    after_self: own_row,
                });
            }
        }
        true
    }

    /// The strips of [`CellList::stencil_strips`] when offsets do not alias (every periodic axis
    /// holds more than 2 · reach cells), in the same order: each axis then wraps at most once, so
    /// a comparison finds the wrap and each row is one strip, or two where it crosses a periodic
    /// x boundary. This is the common case, and it runs for nearly every row particle (cells hold
    /// about one particle).
    ///
    /// With `trim`, the cells no point of which lies within the row's radius of its particle are
    /// left out: rows of cells beyond it, and the ends of the others. The strips left hold the
    /// same candidates in reach in the same order, so the row's partners are the same.
    fn unaliased_strips(
        &self,
        domain: &Domain,
        c: [usize; 3],
        reach: i32,
        half: bool,
        trim: Option<RowTrim>,
        out: &mut Vec<Strip>,
    ) {
        out.clear();
        let len = domain.lengths();
        let m = self.dims[0] as i32;
        let cx = c[0] as i32;
        let offsets = (-reach, reach);
        let width = |k: usize| len[k] / self.dims[k] as f64;
        // The distance along axis k from the particle (at `fraction` of its cell) to the cell d
        // cells away, made a little shorter (and the reach below a little longer) so that
        // rounding never leaves out a cell that holds a candidate in reach.
        let gap = |k: usize, d: i32, fraction: f64| {
            let cells = match d {
                0 => 0.0,
                1.. => d as f64 - fraction,
                _ => fraction - (d + 1) as f64,
            };
            (cells * width(k) * (1.0 - 1e-9)).max(0.0)
        };
        let offset = |k: usize, v: usize, images: i32| v as i32 + images * self.dims[k] as i32 - c[k] as i32;
        self.for_each_row(domain, c, (offsets, offsets), half, |(y, sy), (z, sz), own_row| {
            let (mut from, mut to) = (-reach, reach);
            if let Some(RowTrim { fraction, radius }) = trim {
                let (gy, gz) = (gap(1, offset(1, y, sy), fraction.y), gap(2, offset(2, z, sz), fraction.z));
                let left = radius * radius - gy * gy - gz * gz;
                if left < 0.0 {
                    return;
                }
                let along = left.sqrt() / width(0) * (1.0 + 1e-9);
                from = -reach.min((1.0 - fraction.x + along).floor().max(0.0) as i32);
                to = reach.min((fraction.x + along).floor().max(0.0) as i32);
            }
            let (mut lo, mut hi) = (cx + if own_row { 0 } else { from }, cx + to);
            let shift = |sx: i32| Vec3::new(sx as f64 * len.x, sy as f64 * len.y, sz as f64 * len.z);
            let mut push = |x0: i32, x1: i32, sx: i32| {
                out.push(Strip {
                    first: self.cell_index([x0 as usize, y, z]),
                    last: self.cell_index([x1 as usize, y, z]),
                    shift: shift(sx),
                    after_self: own_row && x0 == cx && sx == 0,
                })
            };
            if !domain.is_periodic(0) {
                (lo, hi) = (lo.max(0), hi.min(m - 1));
                if lo <= hi {
                    push(lo, hi, 0);
                }
            } else if lo < 0 {
                push(lo + m, m - 1, -1);
                push(0, hi, 0);
            } else if hi >= m {
                push(lo, m - 1, 0);
                push(0, hi - m, 1);
            } else {
                push(lo, hi, 0);
            }
        });
    }

    /// Calls `row((y, y images), (z, z images), own_row)` for every (y, z) row of the stencil of
    /// cell `c` with offsets in `spans` = ((dy from, to), (dz from, to)), z slowest, the forward
    /// half only when `half` (`own_row`: the row through `c` itself), skipping rows past a closed
    /// face: the enumeration both stencils share.
    #[inline(always)]
    fn for_each_row(
        &self,
        domain: &Domain,
        c: [usize; 3],
        spans: ((i32, i32), (i32, i32)),
        half: bool,
        mut row: impl FnMut((usize, i32), (usize, i32), bool),
    ) {
        let (ys, zs) = spans;
        for dz in zs.0..=zs.1 {
            for dy in ys.0..=ys.1 {
                if half && !(dz > 0 || (dz == 0 && dy >= 0)) {
                    continue;
                }
                if let (Some(y), Some(z)) = (self.step_axis(domain, 1, c[1], dy), self.step_axis(domain, 2, c[2], dz)) {
                    row(y, z, half && dz == 0 && dy == 0);
                }
            }
        }
    }

    /// Cell coordinate `c + d` along `axis` with its image count, or `None` past a closed face.
    /// Every stencil offset wraps at most once: |d| ≤ 1 (the stencil's reach), or, along an
    /// aliased axis, `c + d` inside the axis.
    #[inline(always)]
    fn step_axis(&self, domain: &Domain, axis: usize, c: usize, d: i32) -> Option<(usize, i32)> {
        let m = self.dims[axis] as i32;
        let v = c as i32 + d;
        if (0..m).contains(&v) {
            Some((v as usize, 0))
        } else if !domain.is_periodic(axis) {
            None
        } else if v < 0 {
            Some(((v + m) as usize, -1))
        } else {
            Some(((v - m) as usize, 1))
        }
    }

    /// The strips of the stencil of cell `c`: every (y, z) row offset within `reach` (the forward
    /// half when `half`), each split where it wraps around a periodic x boundary.
    fn stencil_strips(
        &self,
        domain: &Domain,
        c: [usize; 3],
        reach: i32,
        half: bool,
        aliased: bool,
        out: &mut Vec<Strip>,
    ) {
        out.clear();
        let len = domain.lengths();
        // Along an aliased periodic axis, visit each cell of the axis once.
        let span = |k: usize| -> (i32, i32) {
            if aliased && domain.is_periodic(k) && self.dims[k] < 3 {
                (-(c[k] as i32), self.dims[k] as i32 - 1 - c[k] as i32)
            } else {
                (-reach, reach)
            }
        };
        let xs = span(0);
        self.for_each_row(domain, c, (span(1), span(2)), half, |(y, sy), (z, sz), own_row| {
            let x_from = if own_row { 0 } else { xs.0 };
            // Split the x range into runs that share one wrap.
            let mut dx = x_from;
            while dx <= xs.1 {
                let Some((x0, sx)) = self.step_axis(domain, 0, c[0], dx) else {
                    dx += 1;
                    continue;
                };
                let mut run_end = dx;
                while run_end < xs.1 {
                    match self.step_axis(domain, 0, c[0], run_end + 1) {
                        Some((x1, s1)) if s1 == sx && x1 == x0 + (run_end + 1 - dx) as usize => run_end += 1,
                        _ => break,
                    }
                }
                let x1 = x0 + (run_end - dx) as usize;
                let shift = Vec3::new(sx as f64 * len.x, sy as f64 * len.y, sz as f64 * len.z);
                out.push(Strip {
                    first: self.cell_index([x0, y, z]),
                    last: self.cell_index([x1, y, z]),
                    shift: if aliased { Vec3::ZERO } else { shift },
                    after_self: own_row && dx == 0,
                });
                dx = run_end + 1;
            }
        });
    }

    /// Cell coordinates of a wrapped position.
    #[inline(always)]
    fn cell_coords(&self, domain: &Domain, x: Vec3) -> [usize; 3] {
        let u = (x - domain.lo()) * self.inverse_cell;
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] = (u[k].max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }

    #[inline(always)]
    fn cell_index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Cell coordinates of a linear cell index (the inverse of [`CellList::cell_index`]).
    fn cell_of_index(&self, cell: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [cell % nx, (cell / nx) % ny, cell / (nx * ny)]
    }

    /// Steps cell coordinates `c` to the next linear cell index (x fastest, z slowest).
    #[inline(always)]
    fn next_cell(&self, c: &mut [usize; 3]) {
        c[0] += 1;
        if c[0] == self.dims[0] {
            c[0] = 0;
            c[1] += 1;
            if c[1] == self.dims[1] {
                c[1] = 0;
                c[2] += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Boundary;

    /// The interior shortcut gives, for every cell it accepts, exactly the spans (same slots,
    /// same order) the general strips resolve to, for half and full stencils, periodic and closed
    /// axes; and it accepts the cells whose stencil lies inside the grid.
    #[test]
    fn interior_spans_match_the_general_strips() {
        for boundary in [[Boundary::Periodic; 3], [Boundary::Periodic, Boundary::Periodic, Boundary::Closed]] {
            let domain = Domain::new(Vec3::ZERO, Vec3::new(5.0, 4.0, 6.0), boundary).unwrap();
            // A few particles per cell of edge 1, in storage order.
            let positions: Vec<Vec3> = (0..400)
                .map(|k| {
                    let u = |a: u64| ((k as u64 * a) % 1009) as f64 / 1009.0;
                    Vec3::new(5.0 * u(389), 4.0 * u(601), 6.0 * u(823))
                })
                .collect();
            let mut grid = CellList::new();
            grid.bin(&positions, &domain, 1.0, |_| true);
            assert_eq!(grid.dims, [5, 4, 6]);
            let mut accepted = 0;
            for half in [true, false] {
                for cell in 0..5 * 4 * 6 {
                    let c = grid.cell_of_index(cell);
                    assert_eq!(grid.cell_index(c), cell);
                    let mut strips = Vec::new();
                    grid.unaliased_strips(&domain, c, 1, half, None, &mut strips);
                    let general: Vec<Span> = strips
                        .iter()
                        .map(|s| Span {
                            first: grid.cell_start[s.first] as usize,
                            last: grid.cell_start[s.last + 1] as usize,
                            shift: s.shift,
                            after_self: s.after_self,
                        })
                        .collect();
                    let mut spans = Vec::new();
                    let inside = c[0] >= 1 && c[0] <= 3 && c[1] >= 1 && c[1] <= 2 && c[2] <= 4 && (half || c[2] >= 1);
                    assert_eq!(grid.interior_spans(cell, c, half, &mut spans), inside, "cell {c:?}");
                    if inside {
                        assert_eq!(spans, general, "cell {c:?}, half {half}");
                        accepted += 1;
                    }
                }
            }
            assert_eq!(accepted, 3 * 2 * 5 + 3 * 2 * 4);
        }
    }
}
