//! Structure-of-arrays particle storage with stable ids.
//!
//! Storage order changes when the neighbour structure re-sorts particles by cell; the stable id of a
//! particle never changes and is what pair noise and per-pair state are keyed on.

use std::sync::OnceLock;

use crate::error::{require_non_negative, require_positive, CoreError, Result};
use crate::{LargestDisplacements, Vec3};

/// A species (particle type) index, `0..species_count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
#[repr(transparent)]
pub struct Species(pub u16);

impl Species {
    /// The index as `usize`, for parameter tables.
    #[inline(always)]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The initial state of one particle, for [`Particles::push`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleInit {
    /// Species index.
    pub species: Species,
    /// Position.
    pub position: Vec3,
    /// Velocity.
    pub velocity: Vec3,
    /// Mass, in fluid-particle masses (> 0).
    pub mass: f64,
    /// Physical radius (0 for point-like fluid particles; grains use it).
    pub radius: f64,
    /// Moment of inertia; `None` = that of a solid sphere, 2/5 m R² (0 for radius 0).
    pub inertia: Option<f64>,
    /// Angular velocity (ignored when the moment of inertia is 0).
    pub angular_velocity: Vec3,
    /// Held in place (see [`ParticleInit::fixed`]).
    pub fixed: bool,
}

impl ParticleInit {
    /// A particle of unit mass and zero radius at rest at `position`.
    pub fn new(species: Species, position: Vec3) -> Self {
        Self {
            species,
            position,
            velocity: Vec3::ZERO,
            mass: 1.0,
            radius: 0.0,
            inertia: None,
            angular_velocity: Vec3::ZERO,
            fixed: false,
        }
    }

    /// Sets the velocity.
    pub fn velocity(mut self, velocity: Vec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// Sets the mass.
    pub fn mass(mut self, mass: f64) -> Self {
        self.mass = mass;
        self
    }

    /// Sets the radius.
    pub fn radius(mut self, radius: f64) -> Self {
        self.radius = radius;
        self
    }

    /// Sets the moment of inertia (0 = the particle does not rotate).
    pub fn inertia(mut self, inertia: f64) -> Self {
        self.inertia = Some(inertia);
        self
    }

    /// Sets the angular velocity (rad per time unit).
    pub fn angular_velocity(mut self, angular_velocity: Vec3) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }

    /// Holds the particle in place, as LAMMPS `fix freeze`: it gets zero inverse mass and zero
    /// inverse moment of inertia, so forces and torques on it neither move nor spin it, while
    /// force laws still see its mass and radius. Its velocity and angular velocity must be zero
    /// ([`Particles::push`] refuses others). A frozen base of grains under a flow is the use.
    pub fn fixed(mut self) -> Self {
        self.fixed = true;
        self
    }

    /// The moment of inertia this particle gets: the one set, else 2/5 m R².
    pub fn moment_of_inertia(&self) -> f64 {
        self.inertia.unwrap_or(0.4 * self.mass * self.radius * self.radius)
    }
}

/// Read-only per-particle arrays handed to force fields, in storage order.
///
/// `velocities` (and `angular_velocities`) are those the forces are to be evaluated with (the
/// predicted velocities of the modified velocity-Verlet scheme), which are not always the stored
/// ones.
#[derive(Debug, Clone, Copy)]
pub struct ParticleView<'a> {
    /// Stable ids.
    pub ids: &'a [u32],
    /// Species.
    pub species: &'a [Species],
    /// Positions.
    pub positions: &'a [Vec3],
    /// Velocities to evaluate velocity-dependent forces with.
    pub velocities: &'a [Vec3],
    /// Masses.
    pub masses: &'a [f64],
    /// Radii.
    pub radii: &'a [f64],
    /// Angular velocities; empty when no particle rotates (see [`Particles::rotates`]).
    pub angular_velocities: &'a [Vec3],
}

impl ParticleView<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The same view with every per-particle slice cut to [`ParticleView::len`] (panics if one
    /// is shorter; the angular velocities stay empty if they are): one bound check of an index
    /// then covers every slice, so loads a kernel does not use can be left out.
    #[inline(always)]
    pub(crate) fn cut_to_len(&self) -> ParticleView<'_> {
        let n = self.len();
        let spins =
            if self.angular_velocities.is_empty() { self.angular_velocities } else { &self.angular_velocities[..n] };
        ParticleView {
            ids: &self.ids[..n],
            species: &self.species[..n],
            positions: &self.positions[..n],
            velocities: &self.velocities[..n],
            masses: &self.masses[..n],
            radii: &self.radii[..n],
            angular_velocities: spins,
        }
    }

    /// Angular velocity of particle `index` (zero when nothing rotates).
    #[inline(always)]
    pub fn angular_velocity(&self, index: usize) -> Vec3 {
        self.angular_velocities.get(index).copied().unwrap_or(Vec3::ZERO)
    }
}

/// The element-wise loops of [`Particles::update_motion`] over one piece, built for AVX2 too.
mod motion {
    use crate::{LargestDisplacements, Vec3};

    /// Runs `work` built for AVX2 where `vector` (the CPU has it), else as it is. The loops
    /// inlined into it do the same operations on each element either way (Rust does not fuse
    /// multiply-adds), so the results have the same bits.
    #[inline(always)]
    pub(super) fn vectorized<R>(vector: bool, work: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        if vector {
            // SAFETY: `vector` is true only where the CPU has AVX2 (lanes::avx2_available).
            return unsafe { avx2(work) };
        }
        let _ = vector;
        work()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn avx2<R>(work: impl FnOnce() -> R) -> R {
        work()
    }

    /// One piece of [`super::Particles::update_motion`]: its translational arrays (positions,
    /// velocities, forces, inverse masses), the forces' base values (for [`BASE`]), its
    /// rotational arrays if it rotates, and whether the torques are zeroed.
    pub(super) struct Piece<'a> {
        pub(super) translation: (&'a mut [Vec3], &'a mut [Vec3], &'a mut [Vec3], &'a [f64]),
        pub(super) base: &'a [Vec3],
        /// The positions to measure the displacements from (empty: none).
        pub(super) reference: &'a [Vec3],
        pub(super) rotation: Option<Rotation<'a>>,
        pub(super) clear_torques: bool,
    }

    /// A piece, built for AVX2 where `vector`: `translate(x, v, f, k)` over its translational
    /// arrays, each force then reset as `RESET` says (to its base for [`BASE`]), and
    /// `rotate(ω, T, k)` over its rotational arrays, if any; whether every call returned true,
    /// and the two largest squared displacements of the new positions from the piece's
    /// reference (both 0 without one). The reset is a constant of each form, so each stays
    /// small enough to be inlined into the AVX2 build and vectorised.
    #[inline(always)]
    pub(super) fn piece<const RESET: u8>(
        vector: bool,
        piece: Piece<'_>,
        translate: impl Fn(&mut Vec3, &mut Vec3, Vec3, f64) -> bool,
        rotate: impl Fn(&mut Vec3, Vec3, f64) -> bool,
    ) -> (bool, LargestDisplacements) {
        vectorized(vector, move || piece_loops::<RESET>(piece, translate, rotate))
    }

    /// The loops of [`piece`], in a function of their own that is always inlined: the closure
    /// [`vectorized`] runs then stays a single call, which the compiler inlines into the AVX2
    /// build (a closure holding the loops itself was not).
    #[inline(always)]
    fn piece_loops<const RESET: u8>(
        piece: Piece<'_>,
        translate: impl Fn(&mut Vec3, &mut Vec3, Vec3, f64) -> bool,
        rotate: impl Fn(&mut Vec3, Vec3, f64) -> bool,
    ) -> (bool, LargestDisplacements) {
        let Piece { translation: (x, v, f, inverse_m), base, reference, rotation, clear_torques } = piece;
        let mut largest = LargestDisplacements::default();
        let mut fine = if reference.is_empty() {
            let moving = x.iter_mut().zip(v.iter_mut());
            update_resetting::<_, RESET>(moving, f, inverse_m, base, |(x, v), f, k| translate(x, v, f, k))
        } else {
            // Measured as each position is left, in the same pass: the neighbour update then
            // need not read the positions again.
            let reference = &reference[..x.len()];
            let moving = x.iter_mut().zip(v.iter_mut()).zip(reference);
            update_resetting::<_, RESET>(moving, f, inverse_m, base, |((x, v), x0), f, k| {
                let fine = translate(x, v, f, k);
                largest = largest.with((*x - *x0).length_squared());
                fine
            })
        };
        if let Some((w, (t, inverse_i))) = rotation {
            fine &= match clear_torques {
                true => update_resetting::<_, ZERO>(w.iter_mut(), t, inverse_i, &[], rotate),
                false => update_resetting::<_, KEEP>(w.iter_mut(), t, inverse_i, &[], rotate),
            };
        }
        (fine, largest)
    }

    /// A piece's rotational arrays: angular velocities, torques, inverse moments of inertia.
    pub(super) type Rotation<'a> = (&'a mut [Vec3], (&'a mut [Vec3], &'a [f64]));

    /// The resets of a pass's pushes, as constants: kept, zeroed, set to a base value.
    pub(super) const KEEP: u8 = 0;
    pub(super) const ZERO: u8 = 1;
    pub(super) const BASE: u8 = 2;

    /// `each(state, push, k)` for the states and the entries of `push` and `k` in step, each
    /// push then reset as `RESET` says (to its entry of `base` for [`BASE`]); whether every call
    /// returned true.
    #[inline(always)]
    fn update_resetting<S, const RESET: u8>(
        states: impl Iterator<Item = S>,
        push: &mut [Vec3],
        k: &[f64],
        base: &[Vec3],
        mut each: impl FnMut(S, Vec3, f64) -> bool,
    ) -> bool {
        let mut fine = true;
        let base = if RESET == BASE { &base[..push.len()] } else { base };
        for (n, ((state, push), &k)) in states.zip(push.iter_mut()).zip(k).enumerate() {
            fine &= each(state, *push, k);
            match RESET {
                ZERO => *push = Vec3::ZERO,
                BASE => *push = base[n],
                _ => {}
            }
        }
        fine
    }
}

/// What a pass of [`Particles::update_motion`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionReport {
    /// Whether every call of the pass returned true.
    pub fine: bool,
    /// The two largest squared displacements of the positions the pass left from the reference
    /// it was given (None without one).
    pub largest: Option<LargestDisplacements>,
}

/// The rotational state an integrator advances ([`Particles::rotation_arrays`]): per particle
/// (empty when nothing rotates) the angular velocity, torque and inverse moment of inertia (0:
/// does not rotate), and the particles that do rotate.
#[derive(Debug)]
pub struct RotationArrays<'a> {
    /// Angular velocities.
    pub angular_velocities: &'a mut [Vec3],
    /// Torques.
    pub torques: &'a [Vec3],
    /// Inverse moments of inertia (0 for particles that neither rotate nor spin, fixed ones
    /// included).
    pub inverse_inertias: &'a [f64],
    /// Ids of the particles with an inverse moment of inertia > 0, in push order.
    pub spinning_ids: &'a [u32],
    /// Storage index of each id (empty when no particle spins).
    pub index_of_id: &'a [u32],
}

/// Which of the arrays that only [`Particles::push`] writes hold more than one value (compared
/// bit for bit).
#[derive(Debug, Clone, Copy, Default)]
struct Varied {
    species: bool,
    masses: bool,
    inverse_masses: bool,
    radii: bool,
    inverse_inertias: bool,
}

/// Whether `array`, after its last entry was pushed, holds more than one bit pattern, given
/// that it did (`varied`) before.
fn still_varied<T: Copy>(varied: bool, array: &[T], bits: impl Fn(T) -> u64) -> bool {
    varied || matches!((array.first(), array.last()), (Some(&a), Some(&b)) if bits(a) != bits(b))
}

/// Particle storage: one array per quantity, all of the same length.
///
/// The rotational arrays (angular velocity, torque, inverse moment of inertia) exist only once a
/// particle with a moment of inertia > 0 is pushed, so a pure fluid carries and pays nothing for
/// rotation.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    species_count: u16,
    ids: Vec<u32>,
    species: Vec<Species>,
    positions: Vec<Vec3>,
    velocities: Vec<Vec3>,
    forces: Vec<Vec3>,
    masses: Vec<f64>,
    inverse_masses: Vec<f64>,
    radii: Vec<f64>,
    /// Empty, or one entry per particle when any particle rotates.
    angular_velocities: Vec<Vec3>,
    /// Empty, or one entry per particle when any particle rotates.
    torques: Vec<Vec3>,
    /// Empty, or one entry per particle when any particle rotates (0 = does not rotate).
    inverse_inertias: Vec<f64>,
    /// Whether the rotational arrays are in use.
    rotating: bool,
    /// Ids of the particles that rotate (inverse moment of inertia > 0), in push order.
    spinning_ids: Vec<u32>,
    /// Storage index of each id; dropped by a re-sort and rebuilt when next asked for (a fluid's
    /// steps never ask).
    index_of_id: OnceLock<Vec<u32>>,
    /// The dropped index's storage, for the next rebuild through `&mut self`.
    spare_index: Vec<u32>,
    /// Which per-particle constants differ between particles; a permutation leaves the others'
    /// arrays as they are (every entry has the same bits).
    varied: Varied,
    /// Whether every force is known to be zero (set by [`Particles::clear_forces`] and
    /// [`Particles::update_motion`], unset when the forces are handed out to write).
    forces_cleared: bool,
    /// Whether every torque is known to be zero (as `forces_cleared`).
    torques_cleared: bool,
    scratch_vec3: Vec<Vec3>,
    scratch_f64: Vec<f64>,
    scratch_u32: Vec<u32>,
    scratch_species: Vec<Species>,
}

impl Particles {
    /// Empty storage for a system with `species_count` species (at least 1).
    pub fn new(species_count: u16) -> Result<Self> {
        if species_count == 0 {
            return Err(CoreError::OutOfRange { field: "species_count", value: 0.0, allowed: ">= 1" });
        }
        Ok(Self { species_count, ..Self::default() })
    }

    /// Adds a particle and returns its stable id (ids are handed out 0, 1, 2, ... in push order).
    ///
    /// ```
    /// use dpd_core::{ParticleInit, Particles, Species, Vec3};
    /// let mut p = Particles::new(1).unwrap();
    /// let id = p.push(ParticleInit::new(Species(0), Vec3::new(1.0, 2.0, 3.0))).unwrap();
    /// assert_eq!(id, 0);
    /// assert!(p.push(ParticleInit::new(Species(4), Vec3::ZERO)).is_err()); // unknown species
    /// ```
    pub fn push(&mut self, init: ParticleInit) -> Result<u32> {
        let id = u32::try_from(self.ids.len()).map_err(|_| CoreError::OutOfRange {
            field: "particle count",
            value: self.ids.len() as f64,
            allowed: "< 2^32",
        })?;
        if init.species.0 >= self.species_count {
            return Err(CoreError::UnknownSpecies {
                species: init.species.0,
                count: self.species_count,
                context: "the particle storage",
            });
        }
        check_vec(id, "position", init.position)?;
        check_vec(id, "velocity", init.velocity)?;
        require_positive("mass", init.mass)?;
        require_non_negative("radius", init.radius)?;
        let inertia = require_non_negative("inertia", init.moment_of_inertia())?;
        if init.fixed {
            for (field, value) in [
                ("velocity of a fixed particle", init.velocity),
                ("angular velocity of a fixed particle", init.angular_velocity),
            ] {
                if value != Vec3::ZERO {
                    return Err(CoreError::OutOfRange {
                        field,
                        value: value.length(),
                        allowed: "0 (fixed particles rest)",
                    });
                }
            }
        }
        let mobility = if init.fixed { 0.0 } else { 1.0 };
        if inertia > 0.0 && !self.rotating {
            self.angular_velocities = vec![Vec3::ZERO; self.ids.len()];
            self.torques = vec![Vec3::ZERO; self.ids.len()];
            self.inverse_inertias = vec![0.0; self.ids.len()];
            self.rotating = true;
        }
        if self.rotates() {
            check_vec(id, "angular velocity", init.angular_velocity)?;
            let rotating = inertia > 0.0;
            self.angular_velocities.push(if rotating { init.angular_velocity } else { Vec3::ZERO });
            self.torques.push(Vec3::ZERO);
            self.inverse_inertias.push(if rotating { mobility / inertia } else { 0.0 });
            if rotating && mobility > 0.0 {
                self.spinning_ids.push(id);
            }
        }
        self.ids.push(id);
        self.species.push(init.species);
        self.positions.push(init.position);
        self.velocities.push(init.velocity);
        self.forces.push(Vec3::ZERO);
        self.masses.push(init.mass);
        self.inverse_masses.push(mobility / init.mass);
        self.radii.push(init.radius);
        if let Some(index) = self.index_of_id.get_mut() {
            index.push(id);
        }
        let v = &mut self.varied;
        v.species = still_varied(v.species, &self.species, |s| u64::from(s.0));
        v.masses = still_varied(v.masses, &self.masses, f64::to_bits);
        v.inverse_masses = still_varied(v.inverse_masses, &self.inverse_masses, f64::to_bits);
        v.radii = still_varied(v.radii, &self.radii, f64::to_bits);
        v.inverse_inertias = still_varied(v.inverse_inertias, &self.inverse_inertias, f64::to_bits);
        Ok(id)
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Number of species this storage accepts.
    pub fn species_count(&self) -> u16 {
        self.species_count
    }

    /// Stable ids in storage order.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// Species in storage order.
    pub fn species(&self) -> &[Species] {
        &self.species
    }

    /// Positions in storage order.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Mutable positions (re-checked by [`Particles::validate`] before a run).
    pub fn positions_mut(&mut self) -> &mut [Vec3] {
        &mut self.positions
    }

    /// Velocities in storage order.
    pub fn velocities(&self) -> &[Vec3] {
        &self.velocities
    }

    /// Mutable velocities.
    pub fn velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.velocities
    }

    /// Total force on each particle from the last force evaluation.
    pub fn forces(&self) -> &[Vec3] {
        &self.forces
    }

    /// Masses.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Reciprocal masses (0 for fixed particles).
    pub fn inverse_masses(&self) -> &[f64] {
        &self.inverse_masses
    }

    /// Whether the particle at storage index `index` is held in place ([`ParticleInit::fixed`]).
    pub fn is_fixed(&self, index: usize) -> bool {
        self.inverse_masses[index] == 0.0
    }

    /// Radii.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Whether any particle rotates (then the rotational arrays hold one entry per particle).
    pub fn rotates(&self) -> bool {
        self.rotating
    }

    /// Ids of the particles with an inverse moment of inertia > 0, in push order.
    pub fn spinning_ids(&self) -> &[u32] {
        &self.spinning_ids
    }

    /// Angular velocities (empty when nothing rotates).
    pub fn angular_velocities(&self) -> &[Vec3] {
        &self.angular_velocities
    }

    /// Mutable angular velocities (empty when nothing rotates).
    pub fn angular_velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.angular_velocities
    }

    /// Total torque on each particle from the last force evaluation (empty when nothing rotates).
    pub fn torques(&self) -> &[Vec3] {
        &self.torques
    }

    /// Reciprocal moments of inertia (0 for particles that do not rotate; empty when none does).
    pub fn inverse_inertias(&self) -> &[f64] {
        &self.inverse_inertias
    }

    /// Current storage index of the particle with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.index().get(id as usize).map(|&i| i as usize)
    }

    /// The storage index of each id, built from the ids if a re-sort dropped it.
    fn index(&self) -> &[u32] {
        self.index_of_id.get_or_init(|| index_of_ids(&self.ids, Vec::new()))
    }

    /// A read-only view for force evaluation, with the stored velocities.
    pub fn view(&self) -> ParticleView<'_> {
        ParticleView {
            ids: &self.ids,
            species: &self.species,
            positions: &self.positions,
            velocities: &self.velocities,
            masses: &self.masses,
            radii: &self.radii,
            angular_velocities: &self.angular_velocities,
        }
    }

    /// Wraps positions into the box along periodic axes and checks that every particle lies
    /// inside along closed ones.
    pub fn wrap_into(&mut self, domain: &crate::Domain) -> Result<()> {
        use rayon::prelude::*;
        // Wrapped in pieces, each reporting its first particle outside: the least of those is the
        // first in storage order, whatever the number of threads.
        let outside = self
            .positions
            .par_chunks_mut(GATHER_CHUNK)
            .enumerate()
            .filter_map(|(piece, xs)| {
                xs.iter_mut().for_each(|x| *x = domain.wrap(*x));
                xs.iter().position(|&x| !domain.contains(x)).map(|k| piece * GATHER_CHUNK + k)
            })
            .min();
        match outside {
            Some(i) => domain.check_inside(self.ids[i], self.positions[i]),
            None => Ok(()),
        }
    }

    /// Splits the storage into a view for force evaluation and the force and torque arrays to
    /// accumulate into. `velocities` and `angular_velocities`, when given, replace the stored ones
    /// in the view; each must hold one entry per particle (angular: when anything rotates).
    pub fn split_for_forces<'a>(
        &'a mut self,
        velocities: Option<&'a [Vec3]>,
        angular_velocities: Option<&'a [Vec3]>,
    ) -> Result<ForceSplit<'a>> {
        let velocities = replacement(velocities, &self.velocities, "velocity count of the force view")?;
        let angular_velocities =
            replacement(angular_velocities, &self.angular_velocities, "angular velocity count of the force view")?;
        let view = ParticleView {
            ids: &self.ids,
            species: &self.species,
            positions: &self.positions,
            velocities,
            masses: &self.masses,
            radii: &self.radii,
            angular_velocities,
        };
        self.forces_cleared = false;
        self.torques_cleared = false;
        Ok(ForceSplit { view, force: &mut self.forces, torque: &mut self.torques })
    }

    /// Sets every force to `base` (one force per particle: the constant forces an integrator
    /// folds, [`crate::ForceSum::fold_first`]) and every torque to zero, in parallel.
    ///
    /// # Panics
    /// If `base` does not hold one force per particle.
    pub fn reset_forces(&mut self, base: &[Vec3]) {
        use rayon::prelude::*;
        assert_eq!(base.len(), self.len(), "reset_forces needs one base force per particle");
        (self.forces.par_iter_mut().zip(base).with_min_len(GATHER_CHUNK)).for_each(|(f, b)| *f = *b);
        if !self.torques_cleared {
            self.torques.par_iter_mut().with_min_len(GATHER_CHUNK).for_each(|t| *t = Vec3::ZERO);
        }
        self.forces_cleared = false;
        self.torques_cleared = true;
    }

    /// Sets every force and torque to zero (in parallel; only those not known to be zero
    /// already).
    pub fn clear_forces(&mut self) {
        use rayon::prelude::*;
        let arrays =
            [(!self.forces_cleared).then_some(&mut self.forces), (!self.torques_cleared).then_some(&mut self.torques)];
        for array in arrays.into_iter().flatten() {
            array.par_iter_mut().with_min_len(GATHER_CHUNK).for_each(|a| *a = Vec3::ZERO);
        }
        self.forces_cleared = true;
        self.torques_cleared = true;
    }

    /// One parallel pass over the particles for an integrator: calls `translate(position,
    /// velocity, force, inverse mass)` for every particle and, with `rotate_all` (where
    /// particles rotate), `rotate(angular velocity, torque, inverse moment of inertia)` too;
    /// returns whether every call returned true (a blow-up check, see the integrator). With
    /// `clear`, each force (and, with the rotation, torque) is read for the last time and set
    /// to zero in the same pass (for a first half kick and drift when the next forces do not
    /// need the old ones; a re-sort before the next evaluation then does not move the zeros),
    /// or, where `base` holds one force per particle, set to its entry (the constant forces an
    /// integrator folds: [`crate::ForceSum::fold_first`]; the torques are still zeroed).
    ///
    /// Where `reference` holds one position per particle (a neighbour structure's
    /// [`crate::Neighbor::displacement_reference`]), the pass also measures the two largest
    /// squared displacements of the positions it leaves from it, for
    /// [`crate::Neighbor::update_measured`]; otherwise (empty, say) it measures nothing.
    ///
    /// # Panics
    /// If `base` is neither empty nor one force per particle.
    pub fn update_motion(
        &mut self,
        clear: bool,
        base: &[Vec3],
        rotate_all: bool,
        reference: &[Vec3],
        translate: impl Fn(&mut Vec3, &mut Vec3, Vec3, f64) -> bool + Sync + Copy,
        rotate: impl Fn(&mut Vec3, Vec3, f64) -> bool + Sync + Copy,
    ) -> MotionReport {
        use rayon::iter::Either;
        use rayon::prelude::*;
        const C: usize = GATHER_CHUNK;
        let rotate_all = rotate_all && self.rotating;
        assert!(base.is_empty() || base.len() == self.len(), "update_motion needs one base force per particle");
        let to_base = clear && !base.is_empty();
        let measure = !reference.is_empty() && reference.len() == self.len();
        let translation = (self.positions.par_chunks_mut(C).zip(self.velocities.par_chunks_mut(C)))
            .zip(self.forces.par_chunks_mut(C).zip(self.inverse_masses.par_chunks(C)))
            .map(|((x, v), (f, inverse_m))| (x, v, f, inverse_m))
            .enumerate();
        // The rotation arrays split at the same particles, or nothing to do for each piece.
        let rotation = if rotate_all {
            let pieces = self.angular_velocities.par_chunks_mut(C);
            Either::Left(pieces.zip(self.torques.par_chunks_mut(C).zip(self.inverse_inertias.par_chunks(C))).map(Some))
        } else {
            Either::Right((0..translation.len()).into_par_iter().map(|_| None))
        };
        let (translate, rotate) = (&translate, &rotate);
        let vector = crate::lanes::avx2_available();
        let fine = translation.zip(rotation).map(move |((k, translation), rotation)| {
            // Local copies of the closures, so the loops keep what they captured in registers:
            // through a reference it is reloaded after every store to the arrays.
            let (translate, rotate) = (*translate, *rotate);
            let len = translation.2.len();
            let base = if to_base { &base[k * C..][..len] } else { &[] };
            let reference = if measure { &reference[k * C..][..len] } else { &[] };
            let piece = motion::Piece { translation, base, reference, rotation, clear_torques: clear };
            match (clear, to_base) {
                (_, true) => motion::piece::<{ motion::BASE }>(vector, piece, translate, rotate),
                (true, false) => motion::piece::<{ motion::ZERO }>(vector, piece, translate, rotate),
                (false, _) => motion::piece::<{ motion::KEEP }>(vector, piece, translate, rotate),
            }
        });
        let none = LargestDisplacements::default();
        let (fine, largest) = fine.reduce(|| (true, none), |(a, top), (b, other)| (a & b, top.merged(other)));
        self.forces_cleared = (self.forces_cleared || clear) && !to_base;
        self.torques_cleared |= clear && rotate_all;
        MotionReport { fine, largest: measure.then_some(largest) }
    }

    /// Mutable positions, velocities, forces and inverse masses at once (for integrators).
    pub fn integration_arrays(&mut self) -> (&mut [Vec3], &mut [Vec3], &[Vec3], &[f64]) {
        (&mut self.positions, &mut self.velocities, &self.forces, &self.inverse_masses)
    }

    /// Mutable angular velocities with the torques and inverse moments of inertia, and which
    /// particles rotate, at once (for integrators; the arrays are empty when nothing rotates).
    pub fn rotation_arrays(&mut self) -> RotationArrays<'_> {
        // Only the sparse kick of the spinning particles looks particles up by id.
        if !self.spinning_ids.is_empty() && self.index_of_id.get().is_none() {
            let index = index_of_ids(&self.ids, std::mem::take(&mut self.spare_index));
            self.index_of_id = OnceLock::from(index);
        }
        let index_of_id =
            if self.spinning_ids.is_empty() { &[] } else { self.index_of_id.get().map_or(&[][..], Vec::as_slice) };
        RotationArrays {
            angular_velocities: &mut self.angular_velocities,
            torques: &self.torques,
            inverse_inertias: &self.inverse_inertias,
            spinning_ids: &self.spinning_ids,
            index_of_id,
        }
    }

    /// Releases the spare capacity of every per-particle array (pushing particles one by one
    /// leaves up to twice what they need); a [`crate::Neighbor`]-driven run calls it once at its
    /// start. The arrays grow again if particles are pushed later.
    pub fn shrink_to_fit(&mut self) {
        self.ids.shrink_to_fit();
        self.species.shrink_to_fit();
        self.positions.shrink_to_fit();
        self.velocities.shrink_to_fit();
        self.forces.shrink_to_fit();
        self.masses.shrink_to_fit();
        self.inverse_masses.shrink_to_fit();
        self.radii.shrink_to_fit();
        self.angular_velocities.shrink_to_fit();
        self.torques.shrink_to_fit();
        self.inverse_inertias.shrink_to_fit();
        self.spinning_ids.shrink_to_fit();
        if let Some(index) = self.index_of_id.get_mut() {
            index.shrink_to_fit();
        }
        self.spare_index.shrink_to_fit();
    }

    /// Bytes of heap memory the storage holds (every per-particle array and reused buffer, by
    /// capacity).
    pub fn heap_bytes(&self) -> usize {
        use crate::neighbor::vec_bytes as bytes;
        bytes(&self.ids)
            + bytes(&self.species)
            + bytes(&self.positions)
            + bytes(&self.velocities)
            + bytes(&self.forces)
            + bytes(&self.masses)
            + bytes(&self.inverse_masses)
            + bytes(&self.radii)
            + bytes(&self.angular_velocities)
            + bytes(&self.torques)
            + bytes(&self.inverse_inertias)
            + bytes(&self.spinning_ids)
            + self.index_of_id.get().map_or(0, bytes)
            + bytes(&self.spare_index)
            + bytes(&self.scratch_vec3)
            + bytes(&self.scratch_f64)
            + bytes(&self.scratch_u32)
            + bytes(&self.scratch_species)
    }

    /// Checks every particle's state for NaN/inf, non-positive mass, unknown species, and fixed
    /// particles that were given a velocity.
    pub fn validate(&self) -> Result<()> {
        for i in 0..self.len() {
            let id = self.ids[i];
            check_vec(id, "position", self.positions[i])?;
            check_vec(id, "velocity", self.velocities[i])?;
            if let Some(&w) = self.angular_velocities.get(i) {
                check_vec(id, "angular velocity", w)?;
            }
            if !(self.masses[i].is_finite() && self.masses[i] > 0.0) {
                return Err(CoreError::OutOfRange { field: "mass", value: self.masses[i], allowed: "finite and > 0" });
            }
            if self.is_fixed(i) && self.velocities[i] != Vec3::ZERO {
                return Err(CoreError::OutOfRange {
                    field: "velocity of a fixed particle",
                    value: self.velocities[i].length(),
                    allowed: "0 (fixed particles rest)",
                });
            }
            if self.species[i].0 >= self.species_count {
                return Err(CoreError::UnknownSpecies {
                    species: self.species[i].0,
                    count: self.species_count,
                    context: "the particle storage",
                });
            }
        }
        Ok(())
    }

    /// Reorders storage so that new index `k` holds the particle previously at `new_to_old[k]`.
    ///
    /// # Panics
    /// If `new_to_old` is not as long as the storage (a neighbour-structure bug, not user input).
    pub fn permute(&mut self, new_to_old: &[u32]) {
        self.permute_storing(new_to_old, |x| x);
    }

    /// [`Particles::permute`] that also wraps every position into the periodic box, in the
    /// same pass (as [`Particles::wrap_into`] would, without its check of the closed axes).
    ///
    /// # Panics
    /// If `new_to_old` is not as long as the storage (a neighbour-structure bug, not user input).
    pub fn permute_into_box(&mut self, new_to_old: &[u32], domain: &crate::Domain) {
        self.permute_storing(new_to_old, |x| domain.wrap(x));
    }

    /// Permutes the storage, storing `position(x)` for each moved position `x`.
    fn permute_storing(&mut self, new_to_old: &[u32], position: impl Fn(Vec3) -> Vec3 + Sync) {
        assert_eq!(new_to_old.len(), self.len(), "permutation has the wrong length");
        let varied = self.varied;
        gather_map(&mut self.positions, &mut self.scratch_vec3, new_to_old, position);
        gather(&mut self.velocities, &mut self.scratch_vec3, new_to_old);
        // Zeros, like an array whose entries all have the same bits, are their own permutation.
        if !self.forces_cleared {
            gather(&mut self.forces, &mut self.scratch_vec3, new_to_old);
        }
        for (array, varied) in [
            (&mut self.masses, varied.masses),
            (&mut self.inverse_masses, varied.inverse_masses),
            (&mut self.radii, varied.radii),
        ] {
            if varied {
                gather(array, &mut self.scratch_f64, new_to_old);
            }
        }
        if self.rotates() {
            gather(&mut self.angular_velocities, &mut self.scratch_vec3, new_to_old);
            if !self.torques_cleared {
                gather(&mut self.torques, &mut self.scratch_vec3, new_to_old);
            }
            if varied.inverse_inertias {
                gather(&mut self.inverse_inertias, &mut self.scratch_f64, new_to_old);
            }
        }
        gather(&mut self.ids, &mut self.scratch_u32, new_to_old);
        if varied.species {
            gather(&mut self.species, &mut self.scratch_species, new_to_old);
        }
        if let Some(index) = self.index_of_id.take() {
            self.spare_index = index;
        }
    }

    /// Total momentum Σ m v.
    pub fn total_momentum(&self) -> Vec3 {
        self.masses.iter().zip(&self.velocities).map(|(&m, &v)| m * v).sum()
    }

    /// Total kinetic energy Σ ½ m v².
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.masses.iter().zip(&self.velocities).map(|(&m, v)| m * v.length_squared()).sum::<f64>()
    }

    /// Kinetic energy of the motion along the unit vector `direction`, Σ ½ m (v · direction)²
    /// (for example the vertical part, which a settling bed loses last).
    pub fn kinetic_energy_along(&self, direction: Vec3) -> f64 {
        0.5 * self.masses.iter().zip(&self.velocities).map(|(&m, v)| m * v.dot(direction).powi(2)).sum::<f64>()
    }

    /// Total rotational kinetic energy Σ ½ I ω².
    pub fn rotational_energy(&self) -> f64 {
        let inertia = |k: f64| if k > 0.0 { 1.0 / k } else { 0.0 };
        0.5 * self
            .inverse_inertias
            .iter()
            .zip(&self.angular_velocities)
            .map(|(&k, w)| inertia(k) * w.length_squared())
            .sum::<f64>()
    }

    /// Total angular momentum about the origin, Σ (x × m v + I ω), with positions as stored (for
    /// closed boxes or particles that have not crossed a periodic face).
    pub fn angular_momentum(&self) -> Vec3 {
        let orbital: Vec3 = (0..self.len()).map(|i| self.positions[i].cross(self.masses[i] * self.velocities[i])).sum();
        let spin: Vec3 = self
            .inverse_inertias
            .iter()
            .zip(&self.angular_velocities)
            .map(|(&k, &w)| if k > 0.0 { w / k } else { Vec3::ZERO })
            .sum();
        orbital + spin
    }

    /// A 64-bit hash of every particle's position, velocity and angular velocity bits, taken in stable-id order (so it
    /// does not depend on storage order). Equal hashes mean bitwise-equal states.
    pub fn state_hash(&self) -> u64 {
        let mut h = 0x243f_6a88_85a3_08d3_u64;
        for &index in self.index() {
            let i = index as usize;
            let spin = self.angular_velocities.get(i).copied();
            for v in [Some(self.positions[i]), Some(self.velocities[i]), spin].into_iter().flatten() {
                for c in v.to_array() {
                    h = crate::noise::mix64(h ^ c.to_bits());
                }
            }
        }
        h
    }
}

/// `given` if it is as long as `stored` (an error naming `field` otherwise), else `stored`.
fn replacement<'a>(given: Option<&'a [Vec3]>, stored: &'a [Vec3], field: &'static str) -> Result<&'a [Vec3]> {
    match given {
        Some(v) if v.len() != stored.len() => Err(CoreError::OutOfRange {
            field,
            value: v.len() as f64,
            allowed: "one entry per particle (angular: when particles rotate, else none)",
        }),
        Some(v) => Ok(v),
        None => Ok(stored),
    }
}

/// A particle view for force evaluation plus the arrays forces and torques accumulate into.
#[derive(Debug)]
pub struct ForceSplit<'a> {
    /// What force fields read.
    pub view: ParticleView<'a>,
    /// Force per particle.
    pub force: &'a mut [Vec3],
    /// Torque per particle (empty when nothing rotates).
    pub torque: &'a mut [Vec3],
}

fn check_vec(id: u32, field: &'static str, value: Vec3) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CoreError::NonFinite { id, field, value })
    }
}

/// The storage index of each id given the ids in storage order, in `into`'s storage (ids beyond
/// the count, which a permutation with repeats could leave, are skipped).
fn index_of_ids(ids: &[u32], mut into: Vec<u32>) -> Vec<u32> {
    into.clear();
    into.resize(ids.len(), 0);
    for (k, &id) in ids.iter().enumerate() {
        if let Some(slot) = into.get_mut(id as usize) {
            *slot = k as u32;
        }
    }
    into
}

/// `data` re-ordered by `new_to_old`, through `scratch` (in parallel; the result does not depend
/// on the thread count).
fn gather<T: Copy + Send + Sync>(data: &mut Vec<T>, scratch: &mut Vec<T>, new_to_old: &[u32]) {
    gather_map(data, scratch, new_to_old, |x| x);
}

/// [`gather`] storing `map(x)` for each moved entry `x`.
fn gather_map<T: Copy + Send + Sync>(
    data: &mut Vec<T>,
    scratch: &mut Vec<T>,
    new_to_old: &[u32],
    map: impl Fn(T) -> T + Sync,
) {
    use rayon::prelude::*;
    scratch.clear();
    new_to_old.par_iter().with_min_len(GATHER_CHUNK).map(|&o| map(data[o as usize])).collect_into_vec(scratch);
    std::mem::swap(data, scratch);
}

/// Elements per parallel task of a gather or a wrap (smaller arrays are done by one thread).
const GATHER_CHUNK: usize = 4096;

#[cfg(test)]
mod tests {
    use super::*;

    fn three() -> Particles {
        let mut p = Particles::new(2).unwrap();
        for k in 0..3 {
            let x = k as f64;
            p.push(ParticleInit::new(Species(k % 2), Vec3::splat(x)).velocity(Vec3::X * x).mass(1.0 + x)).unwrap();
        }
        p
    }

    #[test]
    fn shrink_to_fit_leaves_exactly_the_arrays_of_the_particles() {
        let mut p = Particles::new(1).unwrap();
        for k in 0..1000 {
            p.push(ParticleInit::new(Species(0), Vec3::splat(k as f64))).unwrap();
        }
        // id, species, position, velocity, force, mass, inverse mass, radius.
        let exact = 1000 * (4 + 2 + 3 * 24 + 3 * 8);
        assert!(p.heap_bytes() > exact, "pushing one by one leaves spare capacity");
        p.shrink_to_fit();
        assert_eq!(p.heap_bytes(), exact);
        // The id index exists once asked for.
        assert_eq!(p.index_of(999), Some(999));
        assert_eq!(p.heap_bytes(), exact + 1000 * 4);
    }

    #[test]
    fn permute_keeps_ids_with_their_state() {
        let mut p = three();
        let before = p.state_hash();
        p.permute(&[2, 0, 1]);
        assert_eq!(p.ids(), &[2, 0, 1]);
        assert_eq!(p.positions()[0], Vec3::splat(2.0));
        assert_eq!(p.masses()[0], 3.0);
        assert_eq!(p.species()[0], Species(0));
        assert_eq!(p.index_of(2), Some(0));
        assert_eq!(p.state_hash(), before);
    }

    #[test]
    fn permute_keeps_each_constant_with_its_id_whether_the_array_varies_or_not() {
        // Mass varies only in the middle particle, species only in the fourth, the radius nowhere;
        // -0.0 and 0.0 differ in their bits.
        let mut p = Particles::new(2).unwrap();
        for k in 0..5u32 {
            let init = ParticleInit::new(Species(u16::from(k == 3)), Vec3::splat(f64::from(k)))
                .mass(if k == 2 { 2.5 } else { 1.0 })
                .radius(0.5)
                .velocity(if k == 4 { Vec3::new(-0.0, 0.0, 0.0) } else { Vec3::ZERO });
            p.push(init).unwrap();
        }
        let of_id = |p: &Particles| {
            let mut rows: Vec<_> = (0..p.len())
                .map(|i| (p.ids()[i], p.species()[i], p.masses()[i], p.inverse_masses()[i], p.radii()[i]))
                .collect();
            rows.sort_by_key(|r| r.0);
            rows
        };
        let before = of_id(&p);
        p.permute(&[4, 2, 0, 3, 1]);
        assert_eq!(p.ids(), &[4, 2, 0, 3, 1]);
        assert_eq!((p.masses()[1], p.species()[3]), (2.5, Species(1)));
        assert_eq!(of_id(&p), before);
        assert_eq!(p.velocities()[0].x.to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn forces_written_after_a_clear_move_with_their_ids() {
        let mut p = three();
        let by_id = |id: u32| Vec3::new(f64::from(id) + 1.0, 0.0, 0.0);
        let write_forces = |p: &mut Particles| {
            let ids = p.ids().to_vec();
            let split = p.split_for_forces(None, None).unwrap();
            for (f, id) in split.force.iter_mut().zip(ids) {
                *f = by_id(id);
            }
        };
        write_forces(&mut p);
        // The update sees each particle's own force; then every force is zero, also after a
        // re-sort. An update that keeps the forces leaves them as they were.
        let spin = |_: &mut Vec3, _: Vec3, _: f64| true;
        assert!(p.update_motion(false, &[], true, &[], |_, _, _, _| true, spin).fine);
        assert_eq!(p.forces()[1], by_id(1));
        // The pass reports whether every call returned true: here all but particle 1's.
        let fine = p
            .update_motion(
                true,
                &[],
                true,
                &[],
                |x, v, f, inverse_mass| {
                    *v = f * inverse_mass;
                    *x += Vec3::ONE;
                    f != by_id(1)
                },
                spin,
            )
            .fine;
        assert!(!fine, "one call returned false");
        assert_eq!(p.velocities()[2], by_id(2) / 3.0);
        assert_eq!(p.positions()[1], Vec3::splat(2.0));
        p.permute(&[1, 2, 0]);
        assert!(p.forces().iter().all(|&f| f == Vec3::ZERO));
        // Forces written again are no longer known to be zero: a re-sort moves them.
        write_forces(&mut p);
        p.permute(&[2, 0, 1]);
        for (&id, &f) in p.ids().iter().zip(p.forces()) {
            assert_eq!(f, by_id(id), "particle {id}");
        }
        p.clear_forces();
        assert!(p.forces().iter().all(|&f| f == Vec3::ZERO));
    }

    #[test]
    fn permuting_into_the_box_wraps_as_wrap_into_does() {
        let domain = crate::Domain::periodic_cube(2.0).unwrap();
        let mut p = Particles::new(1).unwrap();
        for x in [Vec3::new(-0.5, 1.0, 2.5), Vec3::new(0.25, -4.1, 1.0), Vec3::new(3.9, 0.5, -1e-17)] {
            p.push(ParticleInit::new(Species(0), x)).unwrap();
        }
        let mut expected = p.clone();
        expected.wrap_into(&domain).unwrap();
        expected.permute(&[2, 0, 1]);
        p.permute_into_box(&[2, 0, 1], &domain);
        assert_eq!(p.ids(), expected.ids());
        assert_eq!(p.positions(), expected.positions());
        assert!(p.positions().iter().all(|&x| domain.wrap(x) == x));
    }

    #[test]
    fn the_id_index_follows_re_sorts_and_pushes() {
        let mut p = three();
        let check = |p: &Particles| {
            for (k, &id) in p.ids().iter().enumerate() {
                assert_eq!(p.index_of(id), Some(k), "id {id}");
            }
            assert_eq!(p.index_of(p.len() as u32), None);
        };
        check(&p);
        p.permute(&[2, 0, 1]);
        p.push(ParticleInit::new(Species(0), Vec3::ZERO)).unwrap();
        check(&p);
        p.permute(&[3, 1, 0, 2]);
        check(&p);
        p.push(ParticleInit::new(Species(1), Vec3::ONE)).unwrap();
        check(&p);
        // Nothing spins: the integrator's view holds no index.
        assert!(p.rotation_arrays().index_of_id.is_empty());
    }

    #[test]
    fn invalid_particles_are_rejected() {
        let mut p = Particles::new(1).unwrap();
        let nan = Vec3::new(f64::NAN, 0.0, 0.0);
        assert!(matches!(
            p.push(ParticleInit::new(Species(0), nan)),
            Err(CoreError::NonFinite { field: "position", .. })
        ));
        assert!(matches!(
            p.push(ParticleInit::new(Species(0), Vec3::ZERO).velocity(nan)),
            Err(CoreError::NonFinite { field: "velocity", .. })
        ));
        assert!(matches!(
            p.push(ParticleInit::new(Species(0), Vec3::ZERO).mass(0.0)),
            Err(CoreError::OutOfRange { field: "mass", .. })
        ));
        assert!(matches!(p.push(ParticleInit::new(Species(1), Vec3::ZERO)), Err(CoreError::UnknownSpecies { .. })));
        assert!(Particles::new(0).is_err());
        assert!(p.is_empty());
    }

    #[test]
    fn the_kinetic_energy_splits_over_three_orthogonal_directions() {
        let mut p = three();
        p.velocities_mut()[2] = Vec3::new(0.5, -2.0, 3.0);
        // Particle 1: mass 2, v = x̂; particle 2: mass 3.
        assert_eq!(p.kinetic_energy_along(Vec3::Z), 0.5 * 3.0 * 9.0);
        assert_eq!(p.kinetic_energy_along(-Vec3::X), 0.5 * (2.0 + 3.0 * 0.25));
        let d = Vec3::new(1.0, 1.0, 0.0).normalize();
        let (a, b) = (Vec3::new(1.0, -1.0, 0.0).normalize(), Vec3::Z);
        let sum = p.kinetic_energy_along(d) + p.kinetic_energy_along(a) + p.kinetic_energy_along(b);
        assert!((sum - p.kinetic_energy()).abs() < 1e-12 * p.kinetic_energy());
    }

    #[test]
    fn validate_catches_nan_written_through_mut_access() {
        let mut p = three();
        p.velocities_mut()[1].y = f64::INFINITY;
        assert!(matches!(p.validate(), Err(CoreError::NonFinite { id: 1, field: "velocity", .. })));
    }

    #[test]
    fn the_spinning_particles_are_those_with_an_inverse_inertia_and_survive_a_permutation() {
        let mut p = Particles::new(1).unwrap();
        let at = Vec3::splat(1.0);
        p.push(ParticleInit::new(Species(0), at)).unwrap(); // point particle: does not rotate
        p.push(ParticleInit::new(Species(0), at).radius(0.5)).unwrap(); // a sphere: rotates
        p.push(ParticleInit::new(Species(0), at).radius(0.5).fixed()).unwrap(); // held: does not
        p.push(ParticleInit::new(Species(0), at).radius(0.5)).unwrap();
        p.permute(&[3, 2, 1, 0]);
        for (&id, &inv) in p.ids().iter().zip(p.inverse_inertias()) {
            assert_eq!(inv > 0.0, [1, 3].contains(&id), "particle {id}");
        }
        let r = p.rotation_arrays();
        assert_eq!(r.spinning_ids, &[1, 3]);
        assert_eq!(r.spinning_ids.iter().map(|&id| r.index_of_id[id as usize]).collect::<Vec<_>>(), [2, 0]);
    }

    #[test]
    fn the_motion_pass_turns_every_spinning_particle_and_clears_torques_only_when_it_turned_them() {
        // 9,000 spheres: more than one piece of the pass, so the pieces' rotation arrays must
        // split at the same particles as their translation arrays.
        let mut p = Particles::new(1).unwrap();
        for k in 0..9_000 {
            p.push(ParticleInit::new(Species(0), Vec3::splat(k as f64)).radius(0.5)).unwrap();
        }
        let torque_of = |id: u32| Vec3::new(0.0, f64::from(id), 1.0);
        let write_torques = |p: &mut Particles| {
            let ids = p.ids().to_vec();
            let split = p.split_for_forces(None, None).unwrap();
            for (t, id) in split.torque.iter_mut().zip(ids) {
                *t = torque_of(id);
            }
        };
        // Each call reports whether its particle is not the one of id 8,500 (in the third piece).
        let spin = |w: &mut Vec3, t: Vec3, inverse_i: f64| {
            *w = t * inverse_i;
            t.y != 8_500.0
        };
        let inverse_i = p.inverse_inertias()[0];
        for rotate_all in [false, true] {
            write_torques(&mut p);
            let fine = p.update_motion(true, &[], rotate_all, &[], |_, _, _, _| true, spin).fine;
            assert_eq!(fine, !rotate_all, "the rotation ran (and saw id 8,500) only with rotate_all");
            // Without the rotation the torques stay, and a re-sort moves them with their ids.
            p.permute(&(0..9_000).rev().collect::<Vec<u32>>());
            for i in [0, 4_095, 4_096, 8_999] {
                let id = p.ids()[i];
                let (w, t) = (p.angular_velocities()[i], p.torques()[i]);
                assert_eq!(w, if rotate_all { torque_of(id) * inverse_i } else { Vec3::ZERO }, "particle {id}");
                assert_eq!(t, if rotate_all { Vec3::ZERO } else { torque_of(id) }, "particle {id}");
            }
        }
    }

    #[test]
    fn the_vector_build_of_the_motion_loops_gives_the_same_bits() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut random = || Vec3::new(rng.random(), rng.random::<f64>() - 0.5, 1e3 * rng.random::<f64>());
        let n = 1_003; // not a multiple of any lane count
        let (x0, v0, f0): (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) = (0..n).map(|_| (random(), random(), random())).collect();
        let k: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + i as f64 / 7.0)).collect();
        let kick = |x: &mut Vec3, v: &mut Vec3, f: Vec3, k: f64| {
            let dv = (0.013 * k) * f;
            *v += dv;
            let fine = *v * 0.0 + *x * 0.0 == Vec3::ZERO;
            *v += dv;
            *x += 0.026 * *v;
            fine
        };
        let base: Vec<Vec3> = (0..n).map(|_| random()).collect();
        // The displacements are measured from the starting positions, or not at all.
        let run = |vector: bool, to_base: bool, measure: bool| {
            let (mut x, mut v, mut f) = (x0.clone(), v0.clone(), f0.clone());
            let spin = |_: &mut Vec3, _: Vec3, _: f64| true;
            let translation = (&mut x[..], &mut v[..], &mut f[..], &k[..]);
            let piece = motion::Piece {
                translation,
                base: if to_base { &base } else { &[] },
                reference: if measure { &x0 } else { &[] },
                rotation: None,
                clear_torques: true,
            };
            let (fine, largest) = match to_base {
                true => motion::piece::<{ motion::BASE }>(vector, piece, kick, spin),
                false => motion::piece::<{ motion::ZERO }>(vector, piece, kick, spin),
            };
            (fine, x, v, f, largest)
        };
        let bits = |a: &[Vec3]| a.iter().flat_map(|v| v.to_array().map(f64::to_bits)).collect::<Vec<_>>();
        for (to_base, measure) in [(false, false), (true, false), (false, true), (true, true)] {
            let (plain, vector) = (run(false, to_base, measure), run(crate::lanes::avx2_available(), to_base, measure));
            assert!(plain.0 && vector.0);
            assert_eq!((bits(&plain.1), bits(&plain.2)), (bits(&vector.1), bits(&vector.2)));
            let reset = if to_base { bits(&base) } else { bits(&vec![Vec3::ZERO; n]) };
            assert_eq!((bits(&plain.3), bits(&vector.3)), (reset.clone(), reset));
            // The two largest of |x − x0|² over the positions left, or nothing measured.
            let mut d2: Vec<f64> = plain.1.iter().zip(&x0).map(|(x, x0)| (*x - *x0).length_squared()).collect();
            d2.sort_by(|a, b| b.total_cmp(a));
            let expected = if measure { [d2[0], d2[1]] } else { [0.0; 2] };
            assert_eq!((plain.4 .0, vector.4 .0), (expected, expected));
        }
    }

    /// A pass that leaves base forces in place of the ones it read: they are not zero, so a
    /// re-sort moves them with their particles; `reset_forces` sets them the same way.
    #[test]
    fn base_forces_take_the_place_of_the_forces_read() {
        let mut p = Particles::new(1).unwrap();
        for k in 0..3 {
            p.push(ParticleInit::new(Species(0), Vec3::splat(k as f64)).inertia(1.0)).unwrap();
        }
        let base = [Vec3::X, Vec3::Y, Vec3::Z];
        let spin = |_: &mut Vec3, _: Vec3, _: f64| true;
        assert!(p.update_motion(true, &base, true, &[], |_, _, _, _| true, spin).fine);
        assert_eq!(p.forces(), &base);
        p.permute(&[2, 0, 1]);
        assert_eq!(p.forces(), &[Vec3::Z, Vec3::X, Vec3::Y]);
        p.split_for_forces(None, None).unwrap().torque.fill(Vec3::ONE);
        p.reset_forces(&base);
        assert_eq!(p.forces(), &base);
        assert!(p.torques().iter().all(|&t| t == Vec3::ZERO));
    }

    #[test]
    fn fixed_particles_have_no_mobility_and_must_rest() {
        let mut p = Particles::new(1).unwrap();
        let at = Vec3::new(1.0, 2.0, 3.0);
        p.push(ParticleInit::new(Species(0), at).radius(0.5).mass(2.0).fixed()).unwrap();
        p.push(ParticleInit::new(Species(0), at).radius(0.5).mass(2.0)).unwrap();
        assert!(p.is_fixed(0) && !p.is_fixed(1));
        assert_eq!((p.inverse_masses()[0], p.inverse_inertias()[0]), (0.0, 0.0));
        assert_eq!(p.masses()[0], 2.0); // force laws still see the mass
        assert_eq!(p.inverse_inertias()[1], 1.0 / (0.4 * 2.0 * 0.25));
        for init in [
            ParticleInit::new(Species(0), at).velocity(Vec3::X).fixed(),
            ParticleInit::new(Species(0), at).radius(0.5).angular_velocity(Vec3::Y).fixed(),
        ] {
            assert!(matches!(p.push(init), Err(CoreError::OutOfRange { allowed: "0 (fixed particles rest)", .. })));
        }
        p.velocities_mut()[0] = Vec3::Z;
        assert!(matches!(p.validate(), Err(CoreError::OutOfRange { field: "velocity of a fixed particle", .. })));
    }
}
