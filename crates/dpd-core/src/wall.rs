//! Plane walls that act on particles through a pair kernel: the same force law as between two
//! particles, with the wall as a partner of infinite mass, zero radius and no spin.
//!
//! Reusing the pair law (rather than a second wall law) keeps wall and pair contacts from
//! drifting apart; LAMMPS once injected energy at grazing wall impacts because its wall law had.

use crate::error::{require_finite, CoreError, Result};
use crate::force::{Accumulators, Channels, ForceField, StepContext, TimeStepLimit};
use crate::history::{HistoryEntry, IdHistory};
use crate::neighbor::SpeciesSet;
use crate::pair::{Pair, PairKernel, Site};
use crate::particles::{ParticleView, Particles, Species};
use crate::Vec3;

/// The largest overlap with a wall a particle may start with, as a fraction of its diameter.
pub const INITIAL_OVERLAP: f64 = 0.01;

/// An infinite plane {x : n·x = offset}; particles live on the side n·x > offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    normal: Vec3,
    offset: f64,
    velocity: Vec3,
}

impl Plane {
    /// The plane through `point` whose unit normal is `normal` (normalised here; must be
    /// finite and non-zero), pointing into the region the particles occupy.
    pub fn new(point: Vec3, normal: Vec3) -> Result<Self> {
        let length = normal.length();
        if !(length.is_finite() && length > 0.0 && point.is_finite()) {
            return Err(CoreError::OutOfRange {
                field: "wall normal",
                value: length,
                allowed: "a finite non-zero vector, with a finite point",
            });
        }
        let normal = normal / length;
        Ok(Self { normal, offset: normal.dot(point), velocity: Vec3::ZERO })
    }

    /// A floor at height `z` (normal +z).
    pub fn floor(z: f64) -> Result<Self> {
        Self::new(Vec3::new(0.0, 0.0, require_finite("floor height", z)?), Vec3::Z)
    }

    /// A ceiling at height `z` (normal −z).
    pub fn ceiling(z: f64) -> Result<Self> {
        Self::new(Vec3::new(0.0, 0.0, require_finite("ceiling height", z)?), -Vec3::Z)
    }

    /// Moves the wall's surface with `velocity` (the velocity its contacts see; the plane
    /// itself does not move).
    pub fn with_surface_velocity(mut self, velocity: Vec3) -> Self {
        self.velocity = velocity;
        self
    }

    /// Unit normal, pointing to the particles' side.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// Signed distance of `x` from the plane (positive on the particles' side).
    pub fn distance(&self, x: Vec3) -> f64 {
        self.normal.dot(x) - self.offset
    }
}

/// One or more plane walls acting through kernel `K`.
///
/// A wall is the partner j of every pair it forms: species `wall_species` (whose row of the
/// kernel's table gives the particle-wall parameters and cutoff), mass ∞, radius 0, zero spin,
/// at the foot of the perpendicular from the particle (so r = distance × normal). Kernel history
/// is kept per (particle id, wall index).
pub struct PlaneWalls<K: PairKernel> {
    kernel: K,
    species: Species,
    planes: Vec<Plane>,
    history: Vec<IdHistory<K::History>>,
    max_initial_overlap: f64,
    /// The kernel's cutoff of each species against the walls (None: it does not touch them).
    cutoffs: Vec<Option<f64>>,
    /// The species with a cutoff against the walls, where all are below 64 (else None, and the
    /// particles that may touch the walls are found one by one).
    touching_species: Option<SpeciesSet>,
    /// Reused: the storage index and wall cutoff of each particle whose species touches the walls.
    touching: Vec<(u32, f64)>,
}

impl<K: PairKernel> PlaneWalls<K> {
    /// Walls `planes` of species `wall_species` acting through `kernel`.
    pub fn new(kernel: K, wall_species: Species, planes: Vec<Plane>) -> Result<Self> {
        if wall_species.0 >= kernel.species_count() {
            return Err(CoreError::UnknownSpecies {
                species: wall_species.0,
                count: kernel.species_count(),
                context: "the kernel of a wall",
            });
        }
        if (0..kernel.species_count()).all(|s| kernel.cutoff(Species(s), wall_species).is_none()) {
            return Err(CoreError::OutOfRange {
                field: "wall cutoff",
                value: 0.0,
                allowed: "> 0 for at least one species against the wall species",
            });
        }
        let history = planes.iter().map(|_| IdHistory::default()).collect();
        let cutoffs: Vec<Option<f64>> =
            (0..kernel.species_count()).map(|s| kernel.cutoff(Species(s), wall_species)).collect();
        let touching: Vec<Species> =
            (0..).zip(&cutoffs).filter(|(_, c)| c.is_some()).map(|(s, _)| Species(s)).collect();
        let touching_species = touching.iter().all(|s| s.0 < 64).then(|| SpeciesSet::of(&touching));
        Ok(Self {
            kernel,
            species: wall_species,
            planes,
            history,
            max_initial_overlap: INITIAL_OVERLAP,
            cutoffs,
            touching_species,
            touching: Vec::new(),
        })
    }

    /// Sets the largest overlap with a wall a particle may start with, as a fraction of its
    /// diameter (default [`INITIAL_OVERLAP`]); a restart from a bed resting on the floor needs
    /// more.
    pub fn with_max_initial_overlap(mut self, fraction: f64) -> Result<Self> {
        self.max_initial_overlap = crate::error::require_non_negative("max_initial_overlap", fraction)?;
        Ok(self)
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The walls.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// Stored contacts (particle id as `low`, wall index as `high`), committed before the
    /// evaluation of the returned step.
    pub fn history(&self) -> (Option<u64>, Vec<HistoryEntry<K::History>>) {
        let mut step = None;
        let mut entries = Vec::new();
        for (w, h) in self.history.iter().enumerate() {
            let (s, e) = h.export(w as u32);
            step = step.or(s);
            entries.extend(e);
        }
        (step, entries)
    }

    /// Restores contacts saved by [`PlaneWalls::history`] for a run that resumes at `step`.
    pub fn restore_history(&mut self, step: u64, entries: &[HistoryEntry<K::History>]) {
        for (w, h) in self.history.iter_mut().enumerate() {
            h.restore(step, w as u32, entries);
        }
    }

    fn wall_site(&self, wall: usize) -> Site {
        Site {
            index: usize::MAX,
            id: u32::MAX - wall as u32,
            species: self.species,
            mass: f64::INFINITY,
            radius: 0.0,
            angular_velocity: Vec3::ZERO,
        }
    }
}

impl<K: PairKernel> ForceField for PlaneWalls<K> {
    fn name(&self) -> &str {
        "plane walls"
    }

    fn check(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        if particles.species_count() > self.kernel.species_count() {
            return Err(CoreError::UnknownSpecies {
                species: particles.species_count() - 1,
                count: self.kernel.species_count(),
                context: "the kernel of a wall",
            });
        }
        for (w, plane) in self.planes.iter().enumerate() {
            for (i, &x) in particles.positions().iter().enumerate() {
                let species = particles.species()[i];
                if self.kernel.cutoff(species, self.species).is_none() {
                    continue;
                }
                let (distance, radius) = (plane.distance(x), particles.radii()[i]);
                if distance <= 0.0 {
                    return Err(CoreError::BehindWall { id: particles.ids()[i], wall: w, distance });
                }
                // A sphere may start touching a wall, not pressed into it (1 % of its diameter).
                let limit = self.max_initial_overlap * 2.0 * radius;
                if radius - distance > limit {
                    let id = particles.ids()[i];
                    return Err(CoreError::InitialOverlap {
                        a: id,
                        b: u32::MAX - w as u32,
                        overlap: radius - distance,
                        limit,
                    });
                }
            }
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
        _channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> Result<()> {
        self.kernel.begin_step(ctx);
        let with_torque = !out.torque.is_empty();
        // Species that do not touch the walls never get a history, so they are skipped whole:
        // one pass finds the particles that may (grains among many fluid particles: a vector
        // scan of the species), and each wall visits only those.
        let cutoffs = &self.cutoffs;
        let with_cutoff = |i: usize| cutoffs.get(p.species[i].index()).copied().flatten().map(|c| (i as u32, c));
        self.touching.clear();
        match self.touching_species {
            Some(set) => set.for_each_member(p.species, 0, |i| self.touching.extend(with_cutoff(i))),
            None => self.touching.extend((0..p.len()).filter_map(with_cutoff)),
        }
        let touching = &self.touching;
        for w in 0..self.planes.len() {
            let plane = self.planes[w];
            let wall = self.wall_site(w);
            let history = &mut self.history[w];
            history.begin(ctx.step, p.len());
            let buffers = &mut history.buffers;
            for &(i, cutoff) in touching {
                let i = i as usize;
                let id = p.ids[i] as usize;
                buffers.current[id] = K::History::default();
                let h = plane.distance(p.positions[i]);
                if h >= cutoff {
                    continue;
                }
                if h <= 0.0 {
                    return Err(CoreError::BehindWall { id: p.ids[i], wall: w, distance: h });
                }
                let pair = Pair {
                    r: h * plane.normal,
                    dist: h,
                    v: p.velocities[i] - plane.velocity,
                    i: Site::of(p, i),
                    j: wall,
                };
                let mut state = buffers.committed[id];
                let res = self.kernel.evaluate(&pair, &mut state);
                buffers.current[id] = state;
                out.force[i] += res.force;
                if with_torque {
                    out.torque[i] += res.torque_i;
                }
                out.energy += res.energy;
                out.virial += res.virial;
            }
        }
        Ok(())
    }
}
