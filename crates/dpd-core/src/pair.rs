//! Pair kernels and the generic adapter that runs any kernel over a neighbour channel.

use crate::batch::{BatchResults, PairBatch};
use crate::error::{CoreError, Result};
use crate::force::{Accumulators, Channels, ForceField, StepContext, TimeStepLimit};
use crate::history::{HistoryEntry, PairHistory};
use crate::neighbor::{ChannelSpec, Groups, SpeciesSet};
use crate::particles::{ParticleView, Particles, Species};
use crate::sweep::{DisjointWrites, Sweep};
use crate::Vec3;

/// One particle of a pair, as a kernel sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Storage index (changes at re-sorts; do not key state on it).
    pub index: usize,
    /// Stable id.
    pub id: u32,
    /// Species.
    pub species: Species,
    /// Mass.
    pub mass: f64,
    /// Radius.
    pub radius: f64,
    /// Angular velocity (zero for particles that do not rotate).
    pub angular_velocity: Vec3,
}

impl Site {
    /// The site of particle `index` of a view.
    #[inline(always)]
    pub fn of(view: &ParticleView<'_>, index: usize) -> Self {
        Self::with_spin(view, index, true)
    }

    /// The site of particle `index`, its angular velocity read only if `spin` (else zero).
    #[inline(always)]
    pub(crate) fn with_spin(view: &ParticleView<'_>, index: usize, spin: bool) -> Self {
        Self {
            index,
            id: view.ids[index],
            species: view.species[index],
            mass: view.masses[index],
            radius: view.radii[index],
            angular_velocity: if spin { view.angular_velocity(index) } else { Vec3::ZERO },
        }
    }
}

/// What a pair kernel sees: minimum-image geometry and both particles' state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// x_i - x_j, minimum image.
    pub r: Vec3,
    /// |r| (> 0 and below the kernel's cutoff for this species pair).
    pub dist: f64,
    /// v_i - v_j (the velocities forces are evaluated with).
    pub v: Vec3,
    /// Particle i.
    pub i: Site,
    /// Particle j.
    pub j: Site,
}

impl Pair {
    /// The same pair seen from j: i and j swapped, r and v reversed.
    pub fn swapped(&self) -> Self {
        Self { r: -self.r, dist: self.dist, v: -self.v, i: self.j, j: self.i }
    }
}

/// A cutoff that grows with the particles' radii: slope · (R_i + R_j) + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusCutoff {
    /// Factor on the sum of the radii.
    pub slope: f64,
    /// Constant part (length).
    pub offset: f64,
}

impl RadiusCutoff {
    /// The cutoff of a pair with radii `a` and `b`.
    #[inline(always)]
    pub fn distance(&self, a: f64, b: f64) -> f64 {
        self.slope * (a + b) + self.offset
    }

    /// `cutoff_squared` shrunk to this rule's distance² for radii `a` and `b` where that is
    /// smaller (a NaN distance leaves it as it is).
    #[inline(always)]
    pub(crate) fn cap_squared(&self, cutoff_squared: f64, a: f64, b: f64) -> f64 {
        let d = self.distance(a, b);
        if d * d < cutoff_squared {
            d * d
        } else {
            cutoff_squared
        }
    }
}

/// What a pair kernel returns.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairResult {
    /// Force on i; j receives the opposite (Newton's third law is applied by the adapter).
    pub force: Vec3,
    /// Torque on i (zero for central forces).
    pub torque_i: Vec3,
    /// Torque on j.
    pub torque_j: Vec3,
    /// Potential energy of the pair.
    pub energy: f64,
    /// Virial contribution r · F.
    pub virial: f64,
}

impl PairResult {
    /// The same result with i and j swapped (force reversed, torques exchanged).
    pub fn swapped(&self) -> Self {
        Self { force: -self.force, torque_i: self.torque_j, torque_j: self.torque_i, ..*self }
    }
}

/// A force law between two particles: a function of one pair's geometry and state, and of the
/// pair's own history if it keeps one.
///
/// Wrap it in a [`PairField`] to run it over a neighbour channel, or in a
/// [`crate::wall::PlaneWalls`] to apply the same law against walls.
///
/// ```
/// use dpd_core::{Pair, PairKernel, PairResult, Species};
///
/// /// A soft linear repulsion F = k (1 - r/r_c) e between every pair closer than r_c.
/// struct Soft { k: f64, rc: f64 }
///
/// impl PairKernel for Soft {
///     type History = ();
///     fn species_count(&self) -> u16 { 1 }
///     fn cutoff(&self, _: Species, _: Species) -> Option<f64> { Some(self.rc) }
///     fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
///         if pair.dist >= self.rc {
///             return PairResult::default(); // nothing beyond the cutoff
///         }
///         let magnitude = self.k * (1.0 - pair.dist / self.rc);
///         PairResult {
///             force: magnitude * pair.r / pair.dist,
///             energy: 0.5 * self.k * self.rc * (1.0 - pair.dist / self.rc).powi(2),
///             virial: magnitude * pair.dist,
///             ..Default::default()
///         }
///     }
/// }
/// ```
pub trait PairKernel: Send + Sync + 'static {
    /// Per-contact state kept between steps, keyed by the pair's stable ids (see
    /// [`crate::history`]); `()` for stateless laws. `Default` means "no contact". A kernel with
    /// state sees every pair with the lower stable id as i.
    type History: Copy + Default + PartialEq + Send + Sync;

    /// Whether the law is a central pair force that neither reads the particles' angular
    /// velocities nor exerts torques (DPD, the solid-fluid law): [`PairField`] then hands it
    /// zero spins and skips the torque arrays, which in a system with rotating grains saves two
    /// gathers and two scatters a pair. Default `false`. A kernel declaring it must pass the
    /// `testkit` crate's `central` check, which `check_pair` then runs whatever the claims.
    const CENTRAL: bool = false;

    /// Whether the law is exactly odd under exchanging i and j: evaluating the pair as given
    /// with the history mirrored ([`PairKernel::mirror_history`]) gives bitwise the result and
    /// the (mirrored) history of evaluating the swapped pair, as a law built from sums,
    /// products and square roots of the pair's relative quantities is (rounding is symmetric
    /// under negation). Kernels with history are shown the lower stable id as i; one declaring
    /// this is instead handed the pair as listed with its history mirrored when the order is
    /// reversed, which skips copying the pair and its result. Default `false`. A kernel declaring
    /// it must pass the `testkit` crate's `exact_exchange` check, which `check_pair` then runs.
    const ODD_UNDER_EXCHANGE: bool = false;

    /// Number of species the kernel's parameter table covers.
    fn species_count(&self) -> u16;

    /// Interaction range for a species pair; `None` = these species do not interact.
    fn cutoff(&self, a: Species, b: Species) -> Option<f64>;

    /// Called once per force evaluation before any pair (per-step keys, 1/√dt, ...).
    fn begin_step(&mut self, _ctx: &StepContext<'_>) {}

    /// Some(rule) if the law acts only between particles closer than a distance set by their
    /// radii, `rule.slope · (R_i + R_j) + rule.offset` (grains of many sizes): the adapter then
    /// skips farther pairs without calling [`PairKernel::evaluate`] (their history is reset),
    /// and the neighbour list leaves out those beyond the rule + skin (a small grain's row does
    /// not reach out to the largest grain's range). `None` (the default): only the species
    /// cutoff applies.
    fn radius_cutoff(&self) -> Option<RadiusCutoff> {
        None
    }

    /// The largest stable time step the law allows for these particles, if it limits it.
    fn time_step_limit(&self, _particles: &Particles) -> Result<Option<TimeStepLimit>> {
        Ok(None)
    }

    /// Checks the kernel against the particles and the run before it starts (radii in range,
    /// time step stable, ...).
    fn check(&self, _particles: &Particles, _ctx: &StepContext<'_>) -> Result<()> {
        Ok(())
    }

    /// The pair's history as seen from the other particle (i and j exchanged). The default,
    /// the history unchanged, is right for state without a direction (scalars, `()`); a law
    /// keeping a vector oriented from i to j returns it reversed. The third-law check of the
    /// `testkit` crate evaluates the swapped pair with this history.
    fn mirror_history(&self, history: &Self::History) -> Self::History {
        *history
    }

    /// The pair's history in a frame turned by `rotation`. The default, the history unchanged,
    /// is right for state without a direction; a law keeping vectors rotates them. The
    /// rotation-invariance check of the `testkit` crate evaluates the turned pair with this
    /// history.
    fn rotate_history(&self, history: &Self::History, _rotation: crate::Quat) -> Self::History {
        *history
    }

    /// The interaction of one pair closer than its cutoff (the adapters call it only for
    /// those; a kernel still returns zero and a default history beyond its cutoff, so direct
    /// callers and the `testkit` cutoff check see the law as it is). `history` holds the pair's state
    /// committed at the previous step (default for a new contact); the kernel leaves in it the
    /// state after this step (default when the contact has ended).
    fn evaluate(&self, pair: &Pair, history: &mut Self::History) -> PairResult;

    /// Evaluates every pair k of `batch` with `histories[k]` (one per pair of the batch) into
    /// result k of `results`, each exactly as [`evaluate_oriented`] would, to the bit: the pair
    /// as given, the lower stable id presented as i. [`PairField`] hands a kernel with history
    /// the contacts of a few rows at a time through it, so a kernel may override it to evaluate
    /// several pairs at once in the lanes of vector instructions (the batch keeps each quantity
    /// in its own array). The default evaluates them one by one. The `testkit` crate's
    /// `batch_consistency` check, part of `check_pair`, compares the two.
    fn evaluate_batch(&self, batch: &PairBatch, histories: &mut [Self::History], results: &mut BatchResults)
    where
        Self: Sized,
    {
        evaluate_one_by_one(self, batch, histories, results);
    }
}

/// Evaluates `kernel` on `pair`, presenting the pair with the lower stable id as i when the
/// kernel keeps history (or, for a kernel [`PairKernel::ODD_UNDER_EXCHANGE`], the history
/// mirrored), and returns the result for the pair as given.
#[inline(always)]
pub fn evaluate_oriented<K: PairKernel>(kernel: &K, pair: &Pair, history: &mut K::History) -> PairResult {
    let reversed = std::mem::size_of::<K::History>() > 0 && pair.i.id > pair.j.id;
    if reversed && !K::ODD_UNDER_EXCHANGE {
        return kernel.evaluate(&pair.swapped(), history).swapped();
    }
    // One call site, so a kernel inlined here is inlined once.
    let mirror = reversed && K::ODD_UNDER_EXCHANGE;
    if mirror {
        *history = kernel.mirror_history(history);
    }
    let result = kernel.evaluate(pair, history);
    if mirror {
        *history = kernel.mirror_history(history);
    }
    result
}

/// [`PairKernel::evaluate_batch`]'s default: each pair k of `batch` with `histories[k]` through
/// [`evaluate_oriented`] into result k (for a kernel's own override to fall back on).
pub fn evaluate_one_by_one<K: PairKernel>(
    kernel: &K,
    batch: &PairBatch,
    histories: &mut [K::History],
    results: &mut BatchResults,
) {
    for (k, history) in histories.iter_mut().enumerate().take(batch.len()) {
        results.set(k, &evaluate_oriented(kernel, &batch.pair(k), history));
    }
}

/// Runs a [`PairKernel`] over one neighbour channel: each pair once, force on i and the opposite
/// on j, in parallel with a deterministic accumulation order.
///
/// Work follows the pair list's schedule ([`crate::PairList::phase`]): fixed blocks of rows,
/// grouped in phases whose blocks touch disjoint particles. Blocks of a phase run in parallel and
/// scatter reactions directly, and a block of a later phase starts as soon as the earlier blocks
/// that may share a particle with it are done; every particle receives its contributions in the
/// same order (phase by phase) for any thread count, and energy and virial are reduced in block
/// order. Results are therefore bitwise identical for 1 or many threads.
pub struct PairField<K: PairKernel> {
    kernel: K,
    name: String,
    /// The neighbour channel the field asks for.
    spec: ChannelSpec,
    range: f64,
    species_count: usize,
    cutoff_squared: Vec<f64>,
    /// Some(r_c²) when every species pair the channel can list has the same cutoff (no per-pair
    /// lookup).
    uniform_cutoff_squared: Option<f64>,
    block_sums: Vec<[f64; 2]>,
    /// Which blocks of the current sweep have finished (scratch of the parallel schedule).
    block_marks: crate::phase::BlockMarks,
    history: PairHistory<K::History>,
}

impl<K: PairKernel> PairField<K> {
    /// Runs `kernel` over the pairs within the group of all species it lets interact.
    pub fn new(kernel: K) -> Result<Self> {
        let ns = kernel.species_count();
        let mut set = SpeciesSet::default();
        for a in 0..ns {
            for b in 0..ns {
                if kernel.cutoff(Species(a), Species(b)).is_some() {
                    set.insert(Species(a));
                }
            }
        }
        Self::with_groups(kernel, Groups::Within(set))
    }

    /// Runs `kernel` over pairs between two disjoint groups only (e.g. solids and fluid), so a
    /// long range between the groups does not list the pairs within a group.
    ///
    /// ```
    /// use dpd_core::dpd::{DpdKernel, DpdPair};
    /// use dpd_core::{ForceField, Groups, PairField, Species, SpeciesSet};
    /// // Species 1 reaches species 0 out to 2.5; nothing else interacts.
    /// let kernel = DpdKernel::new(2, 1.0).unwrap()
    ///     .with_pair(Species(1), Species(0), DpdPair::new(50.0, 4.5, 2.5).unwrap()).unwrap();
    /// let (ones, zeros) = (SpeciesSet::of(&[Species(1)]), SpeciesSet::of(&[Species(0)]));
    /// let field = PairField::between(kernel, ones, zeros).unwrap();
    /// let spec = field.channels()[0];
    /// assert_eq!((spec.groups, spec.cutoff), (Groups::Between(ones, zeros), 2.5));
    /// ```
    pub fn between(kernel: K, first: SpeciesSet, second: SpeciesSet) -> Result<Self> {
        Self::with_groups(kernel, Groups::Between(first, second))
    }

    fn with_groups(kernel: K, groups: Groups) -> Result<Self> {
        let ns = kernel.species_count() as usize;
        if ns > 64 {
            return Err(CoreError::OutOfRange { field: "species_count", value: ns as f64, allowed: "<= 64" });
        }
        let mut cutoff_squared = vec![-1.0; ns * ns];
        let mut range: f64 = 0.0;
        for a in 0..ns {
            for b in 0..ns {
                if let Some(c) = kernel.cutoff(Species(a as u16), Species(b as u16)) {
                    crate::error::require_positive("pair cutoff", c)?;
                    cutoff_squared[a * ns + b] = c * c;
                    range = range.max(c);
                }
            }
        }
        if range == 0.0 {
            return Err(CoreError::OutOfRange {
                field: "pair cutoff",
                value: 0.0,
                allowed: "> 0 for at least one species pair",
            });
        }
        // Species that do not interact with themselves nor with each other (the fixed grains of
        // a granular base) are excluded from the list among themselves.
        let mut excluded = SpeciesSet::default();
        for a in 0..ns as u16 {
            if (0..ns as u16).filter(|&b| b == a || excluded.contains(Species(b))).all(|b| {
                kernel.cutoff(Species(a), Species(b)).is_none() && kernel.cutoff(Species(b), Species(a)).is_none()
            }) {
                excluded.insert(Species(a));
            }
        }
        let spec = ChannelSpec {
            groups,
            cutoff: range,
            radius_rule: kernel.radius_cutoff(),
            excluded,
            slot_rows: crate::sweep::Sweep::<K>::STATEFUL,
        };
        // Uniform if every species pair the channel can list has one cutoff: the pairs of other
        // species pairs never reach the kernel.
        let listed = |(a, b): (usize, usize)| spec.lists(Species(a as u16), Species(b as u16));
        let mut listed_cutoffs = (0..ns)
            .flat_map(|a| (0..ns).map(move |b| (a, b)))
            .filter(|&ab| listed(ab))
            .map(|(a, b)| cutoff_squared[a * ns + b]);
        let first = listed_cutoffs.next().unwrap_or(-1.0);
        let uniform_cutoff_squared = (first > 0.0 && listed_cutoffs.all(|c| c == first)).then_some(first);
        Ok(Self {
            kernel,
            name: std::any::type_name::<K>().rsplit("::").next().unwrap_or("pair").to_string(),
            spec,
            range,
            species_count: ns,
            cutoff_squared,
            uniform_cutoff_squared,
            block_sums: Vec::new(),
            block_marks: Default::default(),
            history: PairHistory::default(),
        })
    }

    /// Gives the field a name for messages.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The largest cutoff over all species pairs.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// The contacts with non-default history, sorted by ids, as committed before the evaluation
    /// of the returned step (`None` if nothing was evaluated yet): what a checkpoint stores.
    pub fn history(&self) -> (Option<u64>, Vec<HistoryEntry<K::History>>) {
        self.history.export()
    }

    /// Restores contacts saved by [`PairField::history`] for a run that resumes at `step`.
    pub fn restore_history(&mut self, step: u64, entries: &[HistoryEntry<K::History>]) {
        self.history.restore(step, entries);
    }
}

impl<K: PairKernel> ForceField for PairField<K> {
    fn name(&self) -> &str {
        &self.name
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        vec![self.spec]
    }

    fn check(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        if particles.species_count() as usize > self.species_count {
            return Err(CoreError::UnknownSpecies {
                species: particles.species_count() - 1,
                count: self.species_count as u16,
                context: "a pair force field",
            });
        }
        self.kernel.check(particles, ctx)
    }

    fn time_step_limits(&self, particles: &Particles, out: &mut Vec<TimeStepLimit>) -> Result<()> {
        out.extend(self.kernel.time_step_limit(particles)?);
        Ok(())
    }

    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        let list = channels.get(0).ok_or_else(|| CoreError::ChannelMismatch {
            field: self.name.clone(),
            expected: 1,
            got: channels.len(),
        })?;
        if Sweep::<K>::STATEFUL && list.slot_rows().is_none() && !list.is_empty() {
            return Err(CoreError::MissingSlotRows { field: self.name.clone() });
        }
        self.kernel.begin_step(ctx);
        self.history.begin(ctx.step, list, p.ids);
        let n = p.len();
        let with_torque = !K::CENTRAL && !out.torque.is_empty();
        // The lengths every write of the sweep relies on, checked once here.
        for (field, len, wanted) in [
            ("particle count of the pair list", list.particle_count(), n),
            ("force accumulator length", out.force.len().min(n), n),
            ("torque accumulator length", if with_torque { out.torque.len().min(n) } else { n }, n),
        ] {
            if len != wanted {
                return Err(CoreError::OutOfRange { field, value: len as f64, allowed: "one entry per particle" });
            }
        }
        self.block_sums.clear();
        self.block_sums.resize(n.div_ceil(crate::PairList::BLOCK), [0.0; 2]);
        let slots = self.history.slots();
        // The history's arrays cover the list (the history was just aligned to it).
        assert!(!Sweep::<K>::STATEFUL || slots.current.len() >= self.block_sums.len());
        let sweep = Sweep {
            kernel: &self.kernel,
            particles: p,
            domain: ctx.domain,
            list,
            cutoff_squared: &self.cutoff_squared,
            species_count: self.species_count,
            uniform_cutoff_squared: self.uniform_cutoff_squared,
            radius_rule: self.spec.radius_rule,
            with_torque,
            committed: slots.committed,
            forces: DisjointWrites::new(&mut out.force[..n]),
            torques: DisjointWrites::new(out.torque),
            current: DisjointWrites::new(slots.current),
        };
        let sums = DisjointWrites::new(&mut self.block_sums);
        // SAFETY: blocks that run at the same time share no particle (those of one phase by the
        // list's schedule; one of a later phase starts only after the earlier blocks that may
        // share a particle with it, `run_schedule`), and each block writes only its own entry
        // of the sums.
        let run_block = |block: usize| unsafe { sums.update(block, |s| *s = sweep.block(block)) };
        crate::phase::run_schedule(list, &mut self.block_marks, &run_block);
        for s in &self.block_sums {
            out.energy += s[0];
            out.virial += s[1];
        }
        Ok(())
    }
}
