//! The [`ForceField`] trait and the composition of force fields.

use crate::domain::Domain;
use crate::error::{CoreError, Result};
use crate::neighbor::{ChannelId, ChannelSpec, Neighbor, PairList};
use crate::particles::{ParticleView, Particles};
use crate::Vec3;

/// What every force field may know about the step being evaluated.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Step number of the configuration being evaluated (0 = initial state).
    pub step: u64,
    /// Time step.
    pub dt: f64,
    /// λ of the modified velocity-Verlet scheme: the velocities forces see are
    /// v(t − Δt) + λ Δt a(t − Δt) (0.5 = plain velocity-Verlet, the half-step velocity), so a
    /// law that wants v(t) extrapolates by (1 − λ) Δt.
    pub lambda: f64,
    /// The run's master seed (stochastic forces derive their noise from it).
    pub seed: u64,
    /// The simulation box.
    pub domain: &'a Domain,
}

impl<'a> StepContext<'a> {
    /// The context of step `step` with time step `dt`, seed `seed`, box `domain` and λ = 0.5.
    pub fn new(step: u64, dt: f64, seed: u64, domain: &'a Domain) -> Self {
        Self { step, dt, lambda: 0.5, seed, domain }
    }
}

/// Where force fields add their results.
#[derive(Debug)]
pub struct Accumulators<'a> {
    /// Force on each particle (storage order); fields add to it.
    pub force: &'a mut [Vec3],
    /// Torque on each particle (storage order); empty when no particle rotates, and fields then
    /// drop their torques.
    pub torque: &'a mut [Vec3],
    /// Potential energy, summed over fields.
    pub energy: f64,
    /// Virial W = Σ_pairs r_ij · F_ij, summed over fields (enters the pressure as W / 3V).
    pub virial: f64,
}

/// The pair lists of the channels one force field asked for, in the order of its
/// [`ForceField::channels`].
#[derive(Clone, Copy)]
pub struct Channels<'a> {
    neighbor: &'a dyn Neighbor,
    ids: &'a [ChannelId],
}

impl<'a> Channels<'a> {
    /// Channels `ids` of `neighbor`.
    pub fn new(neighbor: &'a dyn Neighbor, ids: &'a [ChannelId]) -> Self {
        Self { neighbor, ids }
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The pair list of the `k`-th channel.
    pub fn get(&self, k: usize) -> Option<&'a PairList> {
        self.ids.get(k).map(|&id| self.neighbor.pairs(id))
    }

    /// The channels `start..start + len` (for composed fields).
    pub fn slice(&self, start: usize, len: usize) -> Channels<'a> {
        Channels { neighbor: self.neighbor, ids: &self.ids[start..start + len] }
    }
}

/// The largest stable time step one force law allows, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeStepLimit {
    /// The largest stable Δt.
    pub dt: f64,
    /// What sets it, e.g. "DEM contacts of species 0-1 (t_c / 50 for m_eff = 15)".
    pub reason: String,
}

/// Access to a force field as [`std::any::Any`], so a composed field can be found again by its
/// type ([`ForceSum::find`]); implemented for every `'static` type.
pub trait AsAny {
    /// `self` as `Any`.
    fn as_any(&self) -> &dyn std::any::Any;
    /// `self` as mutable `Any`.
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

impl<T: std::any::Any> AsAny for T {
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

/// Anything that adds forces (and energy and virial) to the particles.
///
/// Pair laws are best written as a [`crate::PairKernel`] and wrapped in a [`crate::PairField`];
/// field-level forces (gravity, walls, body forces) implement this trait directly.
pub trait ForceField: Send + AsAny + 'static {
    /// A short name for messages and reports.
    fn name(&self) -> &str;

    /// The neighbour channels this field needs (by default none: field-level forces such as
    /// gravity and walls need no pairs).
    fn channels(&self) -> Vec<ChannelSpec> {
        Vec::new()
    }

    /// Checks that the field fits the particles and the run (species known, time step stable,
    /// ...), before a run; `ctx` describes the first step.
    fn check(&self, _particles: &Particles, _ctx: &StepContext<'_>) -> Result<()> {
        Ok(())
    }

    /// The largest stable time step this field allows for these particles, if it limits it
    /// (stiff laws: DEM contacts, the solid-fluid repulsion).
    fn time_step_limits(&self, _particles: &Particles, _out: &mut Vec<TimeStepLimit>) -> Result<()> {
        Ok(())
    }

    /// Where this field's force on each particle depends on nothing but that particle's own
    /// species, mass and radius (a uniform gravity: never on positions, velocities, the step or
    /// other particles), writes it into `force` (one entry per particle: bit for bit what
    /// [`ForceField::accumulate`] adds to accumulators that hold zero) and returns true; its
    /// potential energy is then −Σ F·x ([`crate::body::constant_force_energy`]). By default
    /// false: the force must be evaluated. A [`ForceSum`] may fold such a field, when it comes
    /// first, into the clearing of the accumulators ([`ForceSum::fold_first`]).
    fn constant_force(&self, _particles: &ParticleView<'_>, _force: &mut [Vec3]) -> bool {
        false
    }

    /// Adds this field's forces for the configuration `particles` to `out`.
    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        particles: &ParticleView<'_>,
        channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()>;

    /// Told when particles were re-sorted in storage (`new_to_old[k]` = old index of the particle
    /// now at `k`), for fields that keep per-particle state by storage index.
    fn particles_reordered(&mut self, _new_to_old: &[u32]) {}
}

/// A sum of force fields, evaluated in order (like LAMMPS `hybrid/overlay`).
///
/// ```
/// use dpd_core::dpd::{DpdKernel, DpdPair};
/// use dpd_core::{ForceField, ForceSum, Gravity, PairField, SpeciesSet, Vec3};
/// let fluid = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
/// let gravity = Gravity::new(Vec3::new(0.0, 0.0, -0.01), SpeciesSet::ALL).unwrap();
/// let sum = ForceSum::new().with(fluid).with(gravity);
/// assert_eq!(sum.fields().len(), 2);
/// assert_eq!(sum.channels().len(), 1); // gravity needs no pairs
/// // A field is found again by its type, e.g. to read a contact history.
/// assert!(sum.find::<Gravity>().is_some());
/// ```
#[derive(Default)]
pub struct ForceSum {
    fields: Vec<Box<dyn ForceField>>,
    /// Number of channels of each field, cached so a step allocates nothing.
    channel_counts: Vec<usize>,
    /// Wall time spent in each field's `accumulate`, summed over all evaluations.
    elapsed: Vec<std::time::Duration>,
    /// The first field is a constant force that the caller writes into the accumulators before
    /// each evaluation ([`ForceSum::fold_first`]): `accumulate` passes over it.
    first_folded: bool,
}

impl ForceSum {
    /// An empty sum.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a field.
    pub fn push(&mut self, field: Box<dyn ForceField>) {
        self.channel_counts.push(field.channels().len());
        self.elapsed.push(std::time::Duration::ZERO);
        self.fields.push(field);
    }

    /// Adds a field, builder style.
    pub fn with(mut self, field: impl ForceField + 'static) -> Self {
        self.push(Box::new(field));
        self
    }

    /// Folds the first field into the accumulators' starting values, if it is a constant force
    /// ([`ForceField::constant_force`]): writes its force into `force` and returns true, and
    /// from then on [`ForceField::accumulate`] passes over it, so the caller must start every
    /// evaluation's forces from `force` instead of zero (the sum of the forces is then the same,
    /// bit for bit, as the first field adds its force to zeros before any other field adds
    /// anything) and count its energy, [`crate::body::constant_force_energy`], itself. Otherwise
    /// returns false and evaluates every field, as before. Integrators use it to save a pass
    /// over the particles a step (`integrator::Simulation` folds a gravity listed first).
    pub fn fold_first(&mut self, particles: &ParticleView<'_>, force: &mut Vec<Vec3>) -> bool {
        force.clear();
        force.resize(particles.len(), Vec3::ZERO);
        self.first_folded = self.fields.first().is_some_and(|f| f.constant_force(particles, force));
        if !self.first_folded {
            force.clear();
        }
        self.first_folded
    }

    /// The fields, in evaluation order.
    pub fn fields(&self) -> &[Box<dyn ForceField>] {
        &self.fields
    }

    /// The wall time each field has spent evaluating forces so far (name and total, in
    /// evaluation order): where a step's force time goes.
    pub fn field_times(&self) -> Vec<(&str, std::time::Duration)> {
        self.fields.iter().zip(&self.elapsed).map(|(f, &t)| (f.name(), t)).collect()
    }

    /// The first field of type `T` (searching nested sums too), e.g. to read or restore a
    /// `PairField`'s contact history.
    pub fn find<T: ForceField>(&self) -> Option<&T> {
        self.fields.iter().find_map(|f| {
            let any = f.as_ref().as_any();
            any.downcast_ref::<T>().or_else(|| any.downcast_ref::<ForceSum>().and_then(|s| s.find::<T>()))
        })
    }

    /// The first field of type `T`, mutably (searching nested sums too).
    pub fn find_mut<T: ForceField>(&mut self) -> Option<&mut T> {
        for f in &mut self.fields {
            if f.as_ref().as_any().is::<T>() {
                return f.as_mut().as_any_mut().downcast_mut::<T>();
            }
            if let Some(found) = f.as_mut().as_any_mut().downcast_mut::<ForceSum>().and_then(|s| s.find_mut::<T>()) {
                return Some(found);
            }
        }
        None
    }
}

impl ForceField for ForceSum {
    fn name(&self) -> &str {
        "sum"
    }

    fn channels(&self) -> Vec<ChannelSpec> {
        self.fields.iter().flat_map(|f| f.channels()).collect()
    }

    fn check(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        self.fields.iter().try_for_each(|f| f.check(particles, ctx))
    }

    fn time_step_limits(&self, particles: &Particles, out: &mut Vec<TimeStepLimit>) -> Result<()> {
        self.fields.iter().try_for_each(|f| f.time_step_limits(particles, out))
    }

    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        particles: &ParticleView<'_>,
        channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        let mut start = 0;
        let fields = self.fields.iter_mut().zip(&self.channel_counts).zip(&mut self.elapsed);
        for (k, ((field, &n), elapsed)) in fields.enumerate() {
            if k == 0 && self.first_folded {
                start += n;
                continue;
            }
            if start + n > channels.len() {
                return Err(CoreError::ChannelMismatch {
                    field: field.name().to_string(),
                    expected: start + n,
                    got: channels.len(),
                });
            }
            let started = std::time::Instant::now();
            field.accumulate(ctx, particles, channels.slice(start, n), out)?;
            *elapsed += started.elapsed();
            start += n;
        }
        Ok(())
    }

    fn particles_reordered(&mut self, new_to_old: &[u32]) {
        for f in &mut self.fields {
            f.particles_reordered(new_to_old);
        }
    }
}
