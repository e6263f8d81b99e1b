//! The inner loop of [`crate::PairField`]: the pairs of one block of rows of a pair list, each
//! evaluated once, the reactions scattered straight into the partners' accumulators (the list's
//! schedule keeps the blocks that run at the same time disjoint).
//!
//! For kernels without history (DPD: at skin 0 every listed pair interacts) the scan runs row by
//! row and evaluates each interacting pair inline ([`Sweep::interact`]), the row's reaction
//! summed in registers. For kernels with history (DEM: most listed pairs of a granular bed do not
//! touch, and a grain lists three or four partners) the scan runs over the block's slots, not its
//! rows: a filter finds the slots within reach without a branch, four at a time where the CPU has
//! AVX2 ([`crate::reach_filter`]), and their pairs are evaluated out of line in batches, so the
//! scan's loop makes no call and runs with its values in registers.

use crate::batch::{BatchResults, PairBatch, BATCH_CAPACITY};
use crate::history::BlockContacts;
use crate::neighbor::PairList;
use crate::pair::{evaluate_oriented, Pair, PairKernel, PairResult, RadiusCutoff, Site};
use crate::particles::ParticleView;
#[cfg(target_arch = "x86_64")]
use crate::reach_filter;
use crate::{Domain, Vec3};
use std::cell::RefCell;

/// A slice several threads write into at disjoint indices.
#[derive(Clone, Copy)]
pub(crate) struct DisjointWrites<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: threads only write disjoint indices (see `update`), so sharing the pointer is sound.
unsafe impl<T: Send> Sync for DisjointWrites<T> {}

impl<T> DisjointWrites<T> {
    pub(crate) fn new(slice: &mut [T]) -> Self {
        Self { ptr: slice.as_mut_ptr(), len: slice.len() }
    }

    /// The address of element `k` (for prefetching; not dereferenced).
    #[inline(always)]
    pub(crate) fn address(&self, k: usize) -> *const T {
        self.ptr.wrapping_add(k)
    }

    /// Applies `change` to element `k`.
    ///
    /// # Safety
    /// `k` must be below the slice's length (checked only in debug builds: the sweep checks its
    /// lengths once per evaluation), and no other thread may access index `k` while this runs.
    #[inline(always)]
    pub(crate) unsafe fn update(&self, k: usize, change: impl FnOnce(&mut T)) {
        debug_assert!(k < self.len);
        // SAFETY: in bounds and exclusive (the caller's contract).
        change(unsafe { &mut *self.ptr.add(k) })
    }
}

/// What one evaluation of a pair kernel over a pair list reads and writes.
///
/// Its writes are bound-checked only in debug builds: whoever builds it ([`crate::PairField`])
/// must ensure that `forces` (and `torques`, when `with_torque`) hold an entry per particle of
/// `particles`, that the list was built for those particles, and, for kernels with history, that
/// `current` holds an entry per block.
pub(crate) struct Sweep<'a, K: PairKernel> {
    pub(crate) kernel: &'a K,
    pub(crate) particles: &'a ParticleView<'a>,
    pub(crate) domain: &'a Domain,
    pub(crate) list: &'a PairList,
    /// r_c² per (species of i, species of j), row-major over `species_count` species.
    pub(crate) cutoff_squared: &'a [f64],
    pub(crate) species_count: usize,
    /// Some(r_c²) when every species pair the list can hold has the same cutoff.
    pub(crate) uniform_cutoff_squared: Option<f64>,
    pub(crate) radius_rule: Option<RadiusCutoff>,
    /// Whether torques are accumulated (a kernel that is not central, particles that rotate).
    pub(crate) with_torque: bool,
    /// Committed history: per block its contacts as (slot, state), in slot order.
    pub(crate) committed: &'a [BlockContacts<K::History>],
    pub(crate) forces: DisjointWrites<Vec3>,
    pub(crate) torques: DisjointWrites<Vec3>,
    /// The current step's contacts, per block, as `committed`.
    pub(crate) current: DisjointWrites<BlockContacts<K::History>>,
}

// SAFETY: the raw writers are only used at disjoint indices (see `Sweep::block`); the rest is
// shared read-only.
unsafe impl<K: PairKernel + Sync> Sync for Sweep<'_, K> where K::History: Send + Sync {}

/// How many partners ahead the scan of long rows ([`PairList::has_long_rows`]) prefetches.
const PREFETCH_AHEAD: usize = 8;

/// Asks the processor to bring the value at `address` closer (a hint; never faults): its
/// cache line, and the next one too where a value larger than its alignment (a `Vec3`, a
/// committed contact) may straddle two.
#[inline(always)]
fn prefetch<T>(address: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is only a hint and never faults, whatever the address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let first = address.cast::<i8>();
        _mm_prefetch::<_MM_HINT_T0>(first);
        if std::mem::size_of::<T>() > std::mem::align_of::<T>() {
            _mm_prefetch::<_MM_HINT_T0>(first.wrapping_add(std::mem::size_of::<T>() - 1));
        }
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}

/// Particle i of the row being scanned.
#[derive(Clone, Copy)]
struct RowOrigin {
    velocity: Vec3,
    site: Site,
}

impl RowOrigin {
    /// Particle `i` of the view, its angular velocity read if `spin`.
    #[inline(always)]
    fn of(p: &ParticleView<'_>, i: usize, spin: bool) -> Self {
        Self { velocity: p.velocities[i], site: Site::with_spin(p, i, spin) }
    }
}

/// A listed partner j within the cutoff: its index, its list slot, the minimum-image
/// separation r = x_i − x_j with |r|², and the row's particle i.
#[derive(Clone, Copy)]
struct Candidate {
    j: usize,
    slot: usize,
    r: Vec3,
    r2: f64,
    i: usize,
}

/// No row: the value of [`Pending::carried`]'s particle when nothing is carried.
const NO_ROW: usize = usize::MAX;

/// Slots the scan of a kernel with history filters at a time (the offsets of those within reach
/// are noted in the thread's [`Staging`]).
const FLAT_SLOTS: usize = 256;

/// The interacting candidates not yet evaluated (kernels with history), over consecutive rows:
/// the scan collects them and evaluates them when full or at the end of the block, so its own
/// loop makes no call and keeps its values in registers, and the call's setup is shared by
/// several rows (a granular bed has about one contact a row). The order of evaluation stays the
/// order of the rows and slots, and a row's reaction is added to its particle before any later
/// row's pair is evaluated, so every accumulator receives its terms in the same order as when
/// each pair is evaluated during a scan row by row.
struct Pending<'s, H> {
    /// The candidates (the first `len`), their pairs and results when evaluated.
    staged: &'s mut Staged,
    len: usize,
    /// The last evaluated row's particle (or [`NO_ROW`]) with the reaction and torque on it from
    /// its pairs evaluated so far: added to the particle when a later row's pair comes, or at
    /// the end of the block.
    carried: (usize, Vec3, Vec3),
    /// The position in the block's committed contacts of the first not yet passed (they come
    /// in slot order, as the candidates do).
    cursor: usize,
    /// The candidates' histories.
    states: [H; BATCH_CAPACITY],
    /// The block's contacts of this step so far (the block's entry of the sweep's `current`,
    /// taken for the block's scan: behind the sweep's raw pointer, its length and capacity
    /// would be loaded and stored again at every push).
    contacts: Vec<(u32, H)>,
}

impl<'s, H: Copy + Default> Pending<'s, H> {
    /// None pending, staged in `staged`.
    fn new(staged: &'s mut Staged) -> Self {
        Self {
            staged,
            len: 0,
            carried: (NO_ROW, Vec3::ZERO, Vec3::ZERO),
            cursor: 0,
            states: [H::default(); BATCH_CAPACITY],
            contacts: Vec::new(),
        }
    }
}

/// The arrays a block's pending candidates are staged in: their list, their pairs as a batch,
/// and the batch's results. Whatever a block leaves in them is overwritten before the next
/// block reads it.
struct Staged {
    items: [Candidate; BATCH_CAPACITY],
    batch: PairBatch,
    results: BatchResults,
}

/// What the scan of a kernel with history works in besides its registers: the staged
/// candidates, and the offsets of the slots within reach of the window being filtered.
struct Staging {
    staged: Staged,
    within: [u32; FLAT_SLOTS],
}

impl Default for Staging {
    fn default() -> Self {
        let none = Candidate { j: 0, slot: 0, r: Vec3::ZERO, r2: 0.0, i: 0 };
        let staged =
            Staged { items: [none; BATCH_CAPACITY], batch: PairBatch::new(), results: BatchResults::default() };
        Self { staged, within: [0; FLAT_SLOTS] }
    }
}

thread_local! {
    /// Each thread's [`Staging`] (11 KB), made at its first block of a kernel with history and
    /// kept while the thread lives. Set up afresh for every block of rows, its zeroing took
    /// 3.6 % of the instructions of a step of the granular chute.
    static STAGING: RefCell<Option<Box<Staging>>> = const { RefCell::new(None) };
}

/// Running sums of one block: the reaction and torque on the row's particle i, and the block's
/// energy and virial.
#[derive(Default)]
struct Sums {
    force: Vec3,
    torque: Vec3,
    energy: f64,
    virial: f64,
}

impl<K: PairKernel> Sweep<'_, K> {
    /// Whether the kernel keeps a history per pair.
    pub(crate) const STATEFUL: bool = std::mem::size_of::<K::History>() > 0;

    /// Evaluates every pair of the rows of block `block` and returns its [energy, virial].
    ///
    /// # Safety
    /// No block that shares a particle with this one may run at the same time (the list's
    /// schedule, run by `phase::run_schedule`, guarantees it).
    pub(crate) unsafe fn block(&self, block: usize) -> [f64; 2] {
        // SAFETY: forwarded from the caller.
        unsafe {
            // Contact laws (kernels with history) list short rows of nearby grains: they are never
            // prefetched for.
            if !Self::STATEFUL && self.list.has_long_rows() {
                self.block_by_cutoff::<true>(block)
            } else {
                self.block_by_cutoff::<false>(block)
            }
        }
    }

    /// [`Sweep::block`] with prefetching decided (`PREFETCH`), dispatching on the cutoff rules.
    ///
    /// # Safety
    /// As [`Sweep::block`].
    #[inline(always)]
    unsafe fn block_by_cutoff<const PREFETCH: bool>(&self, block: usize) -> [f64; 2] {
        // SAFETY: forwarded from the caller.
        unsafe {
            match (self.uniform_cutoff_squared.is_some(), self.radius_rule.is_some()) {
                (false, false) => self.block_with::<false, false, PREFETCH>(self.kernel, block),
                (false, true) => self.block_with::<false, true, PREFETCH>(self.kernel, block),
                (true, false) => self.block_with::<true, false, PREFETCH>(self.kernel, block),
                (true, true) => self.block_with::<true, true, PREFETCH>(self.kernel, block),
            }
        }
    }

    /// [`Sweep::block`] with one cutoff for every pair (`UNIFORM`) or one per species pair, with a
    /// cutoff that shrinks with the radii (`RADIUS_RULE`) or not, and prefetching the partners'
    /// data a few slots ahead (`PREFETCH`, for lists of long rows) or not. The kernel comes as a
    /// parameter, not through `self`: as a reference argument it cannot change during the call,
    /// so the compiler need not load its fields (the noise keys, the coefficient table) again
    /// after each write through the scatter's raw pointers.
    ///
    /// # Safety
    /// As [`Sweep::block`].
    unsafe fn block_with<const UNIFORM: bool, const RADIUS_RULE: bool, const PREFETCH: bool>(
        &self,
        kernel: &K,
        block: usize,
    ) -> [f64; 2] {
        if Self::STATEFUL {
            // SAFETY: forwarded from the caller.
            return unsafe { self.block_flat::<UNIFORM, RADIUS_RULE>(kernel, block) };
        }
        const BLOCK: usize = PairList::BLOCK;
        // Every slice cut to n: one bound check of j covers all of them.
        let view = self.particles.cut_to_len();
        let p = &view;
        let n = p.len();
        let (partners, positions, species, radii) = (self.list.partners(), p.positions, p.species, p.radii);
        // Local copies: the writes through raw pointers below could alias anything, so values
        // read through references would be loaded again at every pair.
        let domain = self.domain.clone();
        let uniform = self.uniform_cutoff_squared.unwrap_or(0.0);
        let rule = self.radius_rule.unwrap_or(RadiusCutoff { slope: 0.0, offset: 0.0 });
        let ns = self.species_count;
        let mut sums = Sums::default();
        for i in block * BLOCK..((block + 1) * BLOCK).min(n) {
            let row = self.list.row(i);
            if row.is_empty() {
                continue;
            }
            let origin = RowOrigin::of(p, i, !K::CENTRAL);
            let row_cut = &self.cutoff_squared[species[i].index() * ns..][..ns];
            let (xi, ri) = (positions[i], radii[i]);
            (sums.force, sums.torque) = (Vec3::ZERO, Vec3::ZERO);
            // A direct row's separations are their own minimum images (see PairList::is_direct).
            let direct = self.list.is_direct(i);
            // The row's partners as one slice: one bound check a row, not one a pair.
            let (row_start, row_partners) = (row.start, &partners[row]);
            for (k, &j) in row_partners.iter().enumerate() {
                let (slot, j) = (row_start + k, j as usize);
                if PREFETCH && k + PREFETCH_AHEAD < row_partners.len() {
                    let ahead = row_partners[k + PREFETCH_AHEAD] as usize;
                    prefetch(positions.as_ptr().wrapping_add(ahead));
                    prefetch(p.velocities.as_ptr().wrapping_add(ahead));
                    prefetch(self.forces.address(ahead));
                    prefetch(p.ids.as_ptr().wrapping_add(ahead));
                    if !UNIFORM {
                        prefetch(species.as_ptr().wrapping_add(ahead));
                    }
                    if RADIUS_RULE {
                        prefetch(radii.as_ptr().wrapping_add(ahead));
                    }
                }
                let d = xi - positions[j];
                let r = if direct { d } else { domain.minimum_image(d) };
                let r2 = r.length_squared();
                let mut c2 = if UNIFORM { uniform } else { row_cut[species[j].index()] };
                if RADIUS_RULE {
                    c2 = rule.cap_squared(c2, ri, radii[j]);
                }
                if r2 < c2 {
                    // SAFETY: forwarded from the caller.
                    unsafe { self.interact(kernel, p, &origin, Candidate { j, slot, r, r2, i }, &mut sums) };
                }
            }
            // SAFETY: row i belongs to this block.
            unsafe { self.add_reaction(i, sums.force, sums.torque) };
        }
        [sums.energy, sums.virial]
    }

    /// [`Sweep::block_with`] for kernels with history: a scan over the block's slots rather than
    /// its rows. Contact lists have short rows (a grain has three or four listed neighbours) and
    /// few contacts among them, so a loop per row would mispredict at the end of nearly every
    /// row and at most contact tests. The row of each slot comes from the list
    /// ([`PairList::slot_rows`]); a filter notes which slots of a window (at most
    /// [`FLAT_SLOTS`], within one run of direct rows or of rows that are not) hold a pair within
    /// reach, without a branch (four slots at a time with AVX2 where every pair has the same
    /// cutoff), and only those pairs are imaged again (outside direct runs) and queued for the
    /// pending batch.
    ///
    /// # Safety
    /// As [`Sweep::block`].
    unsafe fn block_flat<const UNIFORM: bool, const RADIUS_RULE: bool>(&self, kernel: &K, block: usize) -> [f64; 2] {
        // SAFETY (both calls): forwarded from the caller.
        STAGING.with(|cell| match cell.try_borrow_mut() {
            Ok(mut kept) => unsafe {
                self.block_flat_in::<UNIFORM, RADIUS_RULE>(kernel, block, kept.get_or_insert_with(Box::default))
            },
            // This thread is inside another block's scan already (a kernel that runs parallel
            // work of its own can have its thread take another block meanwhile).
            Err(_) => unsafe { self.block_flat_in::<UNIFORM, RADIUS_RULE>(kernel, block, &mut Staging::default()) },
        })
    }

    /// [`Sweep::block_flat`] staging its candidates in `staging`.
    ///
    /// # Safety
    /// As [`Sweep::block`].
    unsafe fn block_flat_in<const UNIFORM: bool, const RADIUS_RULE: bool>(
        &self,
        kernel: &K,
        block: usize,
        staging: &mut Staging,
    ) -> [f64; 2] {
        const BLOCK: usize = PairList::BLOCK;
        let view = self.particles.cut_to_len();
        let p = &view;
        let rows = block * BLOCK..((block + 1) * BLOCK).min(p.len());
        if rows.is_empty() {
            return [0.0; 2];
        }
        let committed = self.committed.get(block).map_or(&[][..], Vec::as_slice);
        let (partners, positions, species, radii) = (self.list.partners(), p.positions, p.species, p.radii);
        // Local copies, as in block_with.
        let domain = self.domain.clone();
        let uniform = self.uniform_cutoff_squared.unwrap_or(0.0);
        let rule = self.radius_rule.unwrap_or(RadiusCutoff { slope: 0.0, offset: 0.0 });
        let ns = self.species_count;
        let slots = self.list.row(rows.start).start..self.list.row(rows.end - 1).end;
        let mut sums = Sums::default();
        let mut pending = Pending::<K::History>::new(&mut staging.staged);
        // SAFETY: the block's own entry (the caller's contract).
        unsafe { self.current.update(block, |contacts| std::mem::swap(contacts, &mut pending.contacts)) };
        let within = &mut staging.within;
        let mut kept_in_block = 0;
        #[cfg(target_arch = "x86_64")]
        let vector_filter = reach_filter::available();
        // The pending candidates (kept out of `pending` between batches, in a register).
        let mut len = 0;
        let mut start = slots.start;
        // Every list with slots notes their rows for a kernel with history (`PairField` checks).
        let slot_rows = self.list.slot_rows().unwrap_or(&[]);
        // The first slot past the run of rows (direct or not, PairList::is_direct) that holds
        // the window's first slot, and whether they are direct.
        let (mut run_end, mut direct) = (slots.start, false);
        while start < slots.end {
            if start >= run_end {
                let next_run;
                (direct, next_run) = self.list.direct_run(slot_rows[start] as usize);
                // Offsets hold one entry more than rows: the run's first row past them starts there.
                run_end = self.list.offsets()[next_run] as usize;
            }
            // A window lies within one run: a direct one's separations need no minimum image
            // (the same bits, see PairList::is_direct).
            let end = (start + FLAT_SLOTS).min(slots.end).min(run_end);
            let separation = |i: usize, j: usize| {
                let d = positions[i] - positions[j];
                if direct {
                    d
                } else {
                    domain.minimum_image(d)
                }
            };
            // The window's slots within reach (their offsets from `start`), found four at a time
            // where the CPU can, the rest one by one, without a branch.
            let rows_of_window = &slot_rows[start..end];
            let window = &partners[start..end];
            #[cfg(target_arch = "x86_64")]
            let (filtered, mut kept) = if UNIFORM && vector_filter {
                let filter = if direct {
                    reach_filter::within_reach_in_fours::<RADIUS_RULE, false>
                } else {
                    reach_filter::within_reach_in_fours::<RADIUS_RULE, true>
                };
                // SAFETY: the CPU has AVX2 (`vector_filter`); the list was built for these
                // particles (the sweep's contract), so every row and partner indexes them.
                unsafe { filter(positions, radii, rows_of_window, window, &domain, uniform, rule, within) }
            } else {
                (0, 0)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let (filtered, mut kept) = (0, 0);
            for (offset, (&j, &row)) in window.iter().zip(rows_of_window).enumerate().skip(filtered) {
                let (i, j) = (row as usize, j as usize);
                let r2 = separation(i, j).length_squared();
                let mut c2 =
                    if UNIFORM { uniform } else { self.cutoff_squared[species[i].index() * ns + species[j].index()] };
                if RADIUS_RULE {
                    c2 = rule.cap_squared(c2, radii[i], radii[j]);
                }
                within[kept] = offset as u32;
                kept += usize::from(r2 < c2);
            }
            for &offset in &within[..kept] {
                let offset = offset as usize;
                debug_assert!(offset < window.len());
                // SAFETY: the filter and the loop above note offsets into the window only.
                let (i, j) =
                    unsafe { (*rows_of_window.get_unchecked(offset) as usize, *window.get_unchecked(offset) as usize) };
                let slot = start + offset;
                // Every separation of a run that is not direct imaged: for a pair closer than half
                // a period that is the separation itself, bit for bit.
                let r = separation(i, j);
                debug_assert!(len < BATCH_CAPACITY);
                // SAFETY: the batch is evaluated and `len` reset whenever it reaches the capacity.
                *unsafe { pending.staged.items.get_unchecked_mut(len) } =
                    Candidate { j, slot, r, r2: r.length_squared(), i };
                len += 1;
                // What the batch's evaluation reads and writes of j, asked for now: it arrives
                // while the scan goes on.
                prefetch(p.velocities.as_ptr().wrapping_add(j));
                prefetch(p.angular_velocities.as_ptr().wrapping_add(j));
                prefetch(p.masses.as_ptr().wrapping_add(j));
                prefetch(p.radii.as_ptr().wrapping_add(j));
                prefetch(p.ids.as_ptr().wrapping_add(j));
                prefetch(self.forces.address(j));
                prefetch(self.torques.address(j));
                // The pair's committed state, if any, is about as far into the block's contacts
                // as this pair is into the pairs kept (most contacts last from step to step).
                prefetch(committed.as_ptr().wrapping_add(kept_in_block));
                kept_in_block += 1;
                if len == BATCH_CAPACITY {
                    pending.len = len;
                    // SAFETY: forwarded from the caller.
                    unsafe { self.interact_pending(kernel, p, committed, &mut pending, &mut sums) };
                    len = 0;
                }
            }
            start = end;
        }
        if len > 0 {
            pending.len = len;
            // SAFETY: forwarded from the caller.
            unsafe { self.interact_pending(kernel, p, committed, &mut pending, &mut sums) };
        }
        let (last, force, torque) = pending.carried;
        if last != NO_ROW {
            // SAFETY: the row belongs to this block.
            unsafe { self.add_reaction(last, force, torque) };
        }
        // SAFETY: as above.
        unsafe { self.current.update(block, |contacts| std::mem::swap(contacts, &mut pending.contacts)) };
        [sums.energy, sums.virial]
    }

    /// Adds the reaction `force` and `torque` of its row's pairs to particle `i`.
    ///
    /// # Safety
    /// Row i belongs to a block of the caller (see [`Sweep::block`]).
    #[inline(always)]
    unsafe fn add_reaction(&self, i: usize, force: Vec3, torque: Vec3) {
        // SAFETY: forwarded from the caller.
        unsafe {
            self.forces.update(i, |f| *f += force);
            if !K::CENTRAL && self.with_torque {
                self.torques.update(i, |t| *t += torque);
            }
        }
    }

    /// Evaluates the pending candidates in one batch ([`PairKernel::evaluate_batch`]; kernels
    /// with history), then scatters their results in order, adding each completed row's
    /// reaction to its particle and recording each pair's new history; empties `pending`, whose
    /// last row's sums carry over (its scan may go on). `sums` collects the energy and virial.
    ///
    /// # Safety
    /// As [`Sweep::interact`], for every pending candidate.
    #[inline(never)]
    unsafe fn interact_pending(
        &self,
        kernel: &K,
        p: &ParticleView<'_>,
        committed: &[(u32, K::History)],
        pending: &mut Pending<K::History>,
        sums: &mut Sums,
    ) {
        // Cut again here (out of line, the caller's cut is not seen): one bound check of an
        // index then covers every slice.
        let view = p.cut_to_len();
        let p = &view;
        let len = pending.len;
        let Staged { items, batch, results } = &mut *pending.staged;
        // A local copy: the pushes below could alias the one in `pending` for all the compiler
        // knows, which would then be stored and loaded again around each.
        let mut cursor = pending.cursor;
        let none = K::History::default();
        for (k, (candidate, state)) in items[..len].iter().zip(&mut pending.states).enumerate() {
            let Candidate { i, j, r, r2, slot } = *candidate;
            // Read for every pair, not once a row: a grain has about one contact a row, so a
            // test for a new row would mispredict often, where i's data lies in the first cache.
            let origin = RowOrigin::of(p, i, !K::CENTRAL);
            let site = Site::with_spin(p, j, !K::CENTRAL);
            // |r|² for now, its square root taken below for the whole batch at once.
            batch.put_parts(k, r, r2, origin.velocity - p.velocities[j], &origin.site, &site);
            // The committed contacts come in slot order, as the candidates do.
            while committed.get(cursor).is_some_and(|&(s, _)| (s as usize) < slot) {
                cursor += 1;
            }
            // The state copied from where it lies, its address selected: a value selected by a
            // match was staged on the stack in pieces that its copy then read across.
            let source = match committed.get(cursor) {
                Some((s, value)) if *s as usize == slot => value,
                _ => &none,
            };
            *state = *source;
        }
        pending.cursor = cursor;
        batch.set_len(len);
        // In lanes (the loop vectorises), the same bits as one by one.
        batch.dist[..len].iter_mut().for_each(|d| *d = d.sqrt());
        let states = &mut pending.states[..len];
        kernel.evaluate_batch(batch, states, results);
        let (mut row, mut force, mut torque) = pending.carried;
        // The sums in a local: the caller's, reached through a reference, would be stored and
        // loaded again around every write through the scatter's raw pointers.
        let mut local = Sums { energy: sums.energy, virial: sums.virial, ..Sums::default() };
        for k in 0..len {
            let Candidate { i, j, slot, .. } = items[k];
            if i != row {
                if row != NO_ROW {
                    // SAFETY: the row belongs to the caller's block.
                    unsafe { self.add_reaction(row, force, torque) };
                }
                (row, force, torque) = (i, Vec3::ZERO, Vec3::ZERO);
            }
            (local.force, local.torque) = (force, torque);
            // SAFETY: forwarded from the caller.
            unsafe {
                self.scatter(j, &results.get(k), &mut local);
                let state = pending.states[k];
                if state != K::History::default() {
                    pending.contacts.push((slot as u32, state));
                }
            }
            (force, torque) = (local.force, local.torque);
        }
        (sums.energy, sums.virial) = (local.energy, local.virial);
        pending.carried = (row, force, torque);
        pending.len = 0;
    }

    /// The pair (origin, candidate) of the particles `p` (the sweep's view cut to length).
    #[inline(always)]
    fn pair_of(p: &ParticleView<'_>, origin: &RowOrigin, candidate: &Candidate) -> Pair {
        let Candidate { j, r, r2, .. } = *candidate;
        Pair {
            r,
            dist: r2.sqrt(),
            v: origin.velocity - p.velocities[j],
            i: origin.site,
            j: Site::with_spin(p, j, !K::CENTRAL),
        }
    }

    /// Adds `res` (of a pair with partner `j`) to the row's sums and scatters its reaction on j.
    ///
    /// # Safety
    /// As [`Sweep::block`]: j is touched only by the caller's block within the current phase.
    #[inline(always)]
    unsafe fn scatter(&self, j: usize, res: &PairResult, sums: &mut Sums) {
        sums.energy += res.energy;
        sums.virial += res.virial;
        sums.force += res.force;
        // SAFETY: forwarded from the caller.
        unsafe {
            self.forces.update(j, |f| *f -= res.force);
            if !K::CENTRAL && self.with_torque {
                sums.torque += res.torque_i;
                self.torques.update(j, |t| *t += res.torque_j);
            }
        }
    }

    /// Evaluates the pair (origin, candidate) of a kernel without history, adds the reaction
    /// on i to `sums` and scatters the one on j.
    ///
    /// # Safety
    /// As [`Sweep::block`]; the candidate belongs to the row of `origin`.
    #[inline(always)]
    unsafe fn interact(
        &self,
        kernel: &K,
        p: &ParticleView<'_>,
        origin: &RowOrigin,
        candidate: Candidate,
        sums: &mut Sums,
    ) {
        let pair = Self::pair_of(p, origin, &candidate);
        let res = evaluate_oriented(kernel, &pair, &mut K::History::default());
        // SAFETY: forwarded from the caller.
        unsafe { self.scatter(candidate.j, &res, sums) };
    }
}
