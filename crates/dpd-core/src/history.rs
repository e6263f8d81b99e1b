//! Per-contact state of pair kernels (DEM tangential history), keyed by stable ids.
//!
//! A kernel with state reads the value *committed* at the end of the previous step and writes
//! the value of the current step; the current values become the committed ones when the next
//! step is evaluated. Evaluating the same step twice (after the user edited particles, say)
//! therefore gives the same result: a force evaluation is a pure function of the configuration
//! and the committed history.
//!
//! A contact is identified by the stable ids of its two particles as (min id, max id); a kernel
//! with state always sees the lower id as particle i, so a direction stored in the history (the
//! tangential spring ξ) is that of the lower-id particle relative to the higher-id one. A value
//! equal to `Default::default()` means "no contact" and is not stored.

use crate::neighbor::PairList;
use crate::sweep::DisjointWrites;

/// One stored contact: the stable ids (`low` < `high`) and the state. Serialisable (serde) for
/// checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HistoryEntry<H> {
    /// The lower stable id.
    pub low: u32,
    /// The higher stable id (for a wall: the wall's index, see [`crate::wall`]).
    pub high: u32,
    /// The state, oriented from `low` to `high`.
    pub state: H,
}

/// Committed and current values of a per-slot state, with the step they belong to.
#[derive(Debug, Clone, Default)]
pub(crate) struct StepBuffers<H> {
    pub(crate) committed: Vec<H>,
    pub(crate) current: Vec<H>,
    step: Option<u64>,
}

impl<H: Copy + Default> StepBuffers<H> {
    /// Prepares evaluation of `step`: the previous step's values become the committed ones when
    /// the step changed. Both arrays are resized to `len` (new slots hold no contact).
    pub(crate) fn begin(&mut self, step: u64, len: usize) {
        if self.step.is_some_and(|s| s != step) {
            std::mem::swap(&mut self.committed, &mut self.current);
        }
        self.step = Some(step);
        self.committed.resize(len, H::default());
        self.current.resize(len, H::default());
    }

    /// Sets the committed values for `step` (restart), as if `step` had not been evaluated yet.
    pub(crate) fn restore(&mut self, step: u64, committed: Vec<H>) {
        self.current = vec![H::default(); committed.len()];
        self.committed = committed;
        self.step = Some(step);
    }

    /// The step last prepared.
    pub(crate) fn step(&self) -> Option<u64> {
        self.step
    }
}

#[inline]
fn key(a: u32, b: u32) -> u64 {
    ((a.min(b) as u64) << 32) | a.max(b) as u64
}

/// The contacts of one block of rows of a pair list: (slot, state) in slot order.
pub(crate) type BlockContacts<H> = Vec<(u32, H)>;

/// Per-slot history of one pair list, re-keyed through stable ids whenever the list is rebuilt.
///
/// Only live states are stored: each block of rows of the list ([`PairList::BLOCK`]) keeps the
/// states of its slots in contact densely, in slot order, each with its slot. An evaluation
/// walks them in step with its own walk over the block's slots, so a pair out of contact costs
/// nothing here and a contact's state is read and written in sequence, where a per-slot array
/// would be touched at every listed pair (most listed pairs of a granular bed do not touch).
#[derive(Debug, Clone, Default)]
pub(crate) struct PairHistory<H> {
    committed: Vec<BlockContacts<H>>,
    current: Vec<BlockContacts<H>>,
    /// The step the current values belong to.
    step: Option<u64>,
    /// (min id, max id) of every slot of the list the slots are aligned with.
    keys: Vec<u64>,
    stamp: u64,
    /// Contacts from a restart, to be placed at the next evaluation.
    restored: Option<Vec<(u64, H)>>,
    scratch: Vec<(u64, H)>,
    /// Reused by the realignment: each id's storage index ([`ABSENT`] for an id no particle
    /// has), where each row's places end, and the places of the contacts in the rebuilt list's
    /// rows, grouped by row.
    index_of_id: Vec<u32>,
    row_ends: Vec<u32>,
    places: Vec<Place>,
}

/// No particle has this id (see [`PairHistory::realign`]).
const ABSENT: u32 = u32::MAX;

/// Where a contact may sit in a row of a rebuilt list: with partner `partner` (a storage
/// index); `contact` is its position among the contacts being realigned.
#[derive(Debug, Clone, Copy, Default)]
struct Place {
    partner: u32,
    contact: u32,
}

impl<H: Copy + Default + PartialEq + Send + Sync> PairHistory<H> {
    /// Prepares evaluation of `step` over `list` (storage ids `ids`), moving every stored contact
    /// to its slot in `list` if the list was rebuilt since the last evaluation.
    pub(crate) fn begin(&mut self, step: u64, list: &PairList, ids: &[u32]) {
        if std::mem::size_of::<H>() == 0 {
            return;
        }
        if self.step.is_some_and(|s| s != step) {
            std::mem::swap(&mut self.committed, &mut self.current);
        }
        self.step = Some(step);
        let rebuilt = list.stamp() != self.stamp || self.restored.is_some();
        if rebuilt {
            self.realign(list, ids);
        }
        let blocks = self.committed.len();
        self.current.resize_with(blocks, Vec::new);
        self.current.iter_mut().for_each(Vec::clear);
    }

    /// Aligns the committed states with the slots of the rebuilt `list`, the blocks in
    /// parallel (each writes its own contacts and its own range of keys; the result does not
    /// depend on the thread count).
    ///
    /// Each contact is placed in the rows of both its particles' new storage indices, grouped by
    /// row (a counting sort): each block then walks its rows and their places together, in
    /// storage order, where a lookup by id would jump through memory at every slot (the
    /// particles are re-sorted by cell, their ids are not).
    fn realign(&mut self, list: &PairList, ids: &[u32]) {
        use rayon::prelude::*;
        let mut active = std::mem::take(&mut self.scratch);
        active.clear();
        match self.restored.take() {
            Some(restored) => active.extend(restored),
            None => active.extend(self.committed_entries()),
        }
        let n = list.particle_count();
        let mut index_of = std::mem::take(&mut self.index_of_id);
        index_of.clear();
        index_of.resize(ids.len(), ABSENT);
        for (k, &id) in ids.iter().enumerate() {
            if let Some(index) = index_of.get_mut(id as usize) {
                *index = k as u32;
            }
        }
        // The rows of each contact, (a, b): both storage indices, or none for a contact of a
        // particle no longer present (or of a row the list does not have).
        let rows_of = |pair_key: u64| {
            let index = |id: u64| index_of.get(id as usize).copied().filter(|&row| (row as usize) < n);
            index(pair_key >> 32).zip(index(pair_key & u64::from(u32::MAX)))
        };
        // Row r's places end up at places[ends[r - 1]..ends[r]] (from 0 for r = 0).
        let mut ends = std::mem::take(&mut self.row_ends);
        ends.clear();
        ends.resize(n + 1, 0);
        for &(k, _) in &active {
            if let Some((a, b)) = rows_of(k) {
                ends[a as usize + 1] += 1;
                ends[b as usize + 1] += 1;
            }
        }
        for r in 0..n {
            ends[r + 1] += ends[r];
        }
        let mut places = std::mem::take(&mut self.places);
        places.clear();
        places.resize(ends[n] as usize, Place::default());
        for (c, &(k, _)) in active.iter().enumerate() {
            if let Some((a, b)) = rows_of(k) {
                for (row, partner) in [(a, b), (b, a)] {
                    places[ends[row as usize] as usize] = Place { partner, contact: c as u32 };
                    ends[row as usize] += 1;
                }
            }
        }
        let blocks = n.div_ceil(PairList::BLOCK);
        // Every slot's key is written below (each slot belongs to one row of one block), so only
        // the entries the list grew by are filled first, not all of them.
        self.keys.resize(list.partners().len(), 0);
        let keys = DisjointWrites::new(&mut self.keys);
        let partners = list.partners();
        self.committed.resize_with(blocks, Vec::new);
        self.committed.par_iter_mut().enumerate().for_each(|(b, contacts)| {
            contacts.clear();
            for i in b * PairList::BLOCK..((b + 1) * PairList::BLOCK).min(n) {
                let row_places = &places[if i == 0 { 0 } else { ends[i - 1] as usize }..ends[i] as usize];
                for slot in list.row(i) {
                    let j = partners[slot];
                    if let Some(place) = row_places.iter().find(|p| p.partner == j) {
                        contacts.push((slot as u32, active[place.contact as usize].1));
                    }
                    // SAFETY: a slot is below the partner count, the keys' length, and belongs
                    // to one row, so to one block: no two blocks write one key.
                    unsafe { keys.update(slot, |key_of_slot| *key_of_slot = key(ids[i], ids[j as usize])) };
                }
            }
        });
        self.stamp = list.stamp();
        self.scratch = active;
        self.index_of_id = index_of;
        self.row_ends = ends;
        self.places = places;
    }

    /// The (key, value) of every committed contact.
    fn committed_entries(&self) -> impl Iterator<Item = (u64, H)> + '_ {
        self.committed.iter().flatten().map(|&(slot, state)| (self.keys[slot as usize], state))
    }

    /// The committed states (read) and the current ones (written), per slot and per block.
    pub(crate) fn slots(&mut self) -> Slots<'_, H> {
        Slots { committed: &self.committed, current: &mut self.current }
    }

    /// The stored contacts as committed before the evaluation of step `step` (returned), sorted.
    pub(crate) fn export(&self) -> (Option<u64>, Vec<HistoryEntry<H>>) {
        let entries = match &self.restored {
            Some(restored) => restored.iter().map(|&(k, h)| entry(k, h)).collect(),
            None => {
                let mut v: Vec<_> = self.committed_entries().map(|(k, h)| entry(k, h)).collect();
                v.sort_unstable_by_key(|e| (e.low, e.high));
                v
            }
        };
        (self.step, entries)
    }

    /// Restores contacts exported by [`PairHistory::export`] for `step`.
    pub(crate) fn restore(&mut self, step: u64, entries: &[HistoryEntry<H>]) {
        self.restored = Some(entries.iter().map(|e| (key(e.low, e.high), e.state)).collect());
        self.step = Some(step);
        self.keys.clear();
        self.committed.clear();
        self.current.clear();
    }
}

/// The history of one evaluation (see [`PairHistory::slots`]): slot `s` of a row in block `b`
/// has the committed state paired with `s` in `committed[b]`, if any (else none: the default);
/// the evaluation pushes each slot's new state (when not default) with its slot onto
/// `current[b]`, in slot order.
pub(crate) struct Slots<'a, H> {
    pub(crate) committed: &'a [BlockContacts<H>],
    pub(crate) current: &'a mut [BlockContacts<H>],
}

fn entry<H>(k: u64, state: H) -> HistoryEntry<H> {
    HistoryEntry { low: (k >> 32) as u32, high: k as u32, state }
}

/// Per-particle history against fixed objects (walls), indexed by stable id.
#[derive(Debug, Clone, Default)]
pub(crate) struct IdHistory<H> {
    pub(crate) buffers: StepBuffers<H>,
}

impl<H: Copy + Default + PartialEq> IdHistory<H> {
    /// Prepares evaluation of `step` for ids below `id_count`.
    pub(crate) fn begin(&mut self, step: u64, id_count: usize) {
        self.buffers.begin(step, id_count);
    }

    /// The stored contacts (`object` as the `high` field), committed before `step` (returned).
    pub(crate) fn export(&self, object: u32) -> (Option<u64>, Vec<HistoryEntry<H>>) {
        let entries = self
            .buffers
            .committed
            .iter()
            .enumerate()
            .filter(|(_, h)| **h != H::default())
            .map(|(id, &state)| HistoryEntry { low: id as u32, high: object, state })
            .collect();
        (self.buffers.step(), entries)
    }

    /// Restores the contacts of `entries` whose `high` field is `object`, for `step`.
    pub(crate) fn restore(&mut self, step: u64, object: u32, entries: &[HistoryEntry<H>]) {
        let len = entries.iter().map(|e| e.low as usize + 1).max().unwrap_or(0);
        let mut committed = vec![H::default(); len];
        for e in entries.iter().filter(|e| e.high == object) {
            committed[e.low as usize] = e.state;
        }
        self.buffers.restore(step, committed);
    }
}
