//! The simulation driver: particles, box, force fields, neighbour structure and time stepping.

use dpd_core::{
    Accumulators, ChannelId, Channels, CoreError, Domain, ForceField, ForceSplit, ForceSum, LargestDisplacements,
    Neighbor, Particles, Reflection, RotationArrays, StepContext, TimeStepLimit, Vec3, VerletList,
};

use rayon::prelude::*;

use crate::error::SimError;
use crate::observables;
use crate::scheme::VelocityVerlet;

/// `out[i] = rate[i] + shift · inverse[i] · push[i]`: the predicted (angular) velocity of the
/// modified velocity-Verlet scheme.
fn predict(out: &mut Vec<Vec3>, rate: &[Vec3], push: &[Vec3], inverse: &[f64], shift: f64) {
    out.clear();
    out.extend(rate.iter().zip(push.iter().zip(inverse)).map(|(&v, (&f, &k))| v + (shift * k) * f));
}

/// Particles per parallel work item of the element-wise integration loops.
const PARALLEL_CHUNK: usize = 4096;

/// The rotational kick visits only the rotating particles when fewer than one in this many
/// rotate.
const SPARSE_SPIN_FRACTION: usize = 8;

/// Builds a [`Simulation`]; `time_step` and `seed` are required.
pub struct SimulationBuilder {
    particles: Particles,
    domain: Domain,
    dt: Option<f64>,
    lambda: f64,
    seed: Option<u64>,
    skin: f64,
    neighbor: Option<Box<dyn Neighbor>>,
    forces: ForceSum,
    inner: ForceSum,
    inner_steps: u32,
    start_step: u64,
    reflection: Option<Reflection>,
    dt_is_cap: bool,
    fold: bool,
}

impl SimulationBuilder {
    /// Whether a constant force listed first (a [`dpd_core::Gravity`]) is folded into the
    /// clearing of the forces (default true; see [`ForceSum::fold_first`]): the half kick that
    /// reads a step's forces for the last time leaves the constant force in their place, and
    /// the field is not evaluated again. The trajectory is the same bit for bit either way; the
    /// potential energy ([`Simulation::potential_energy`]) can differ in its last bits (the
    /// folded field's energy is added after the other fields' terms, not before them), and the
    /// field's time in [`Simulation::timings`] is then zero. Without r-RESPA only.
    pub fn fold_constant_forces(mut self, fold: bool) -> Self {
        self.fold = fold;
        self
    }

    /// Sends particles that cross a face of a closed axis back into the box after each drift
    /// (walls for the fluid; see [`Domain::reflect`]). Without it (the default) a particle
    /// outside a closed axis is an error.
    pub fn reflect_at_closed_faces(mut self, rule: Reflection) -> Self {
        self.reflection = Some(rule);
        self
    }

    /// The step number the run starts at (default 0): a restart continues its step count, and
    /// with it the pair noise and the committed contact history.
    pub fn start_step(mut self, step: u64) -> Self {
        self.start_step = step;
        self
    }

    /// The time step Δt (> 0); this or [`SimulationBuilder::time_step_at_most`] is required.
    pub fn time_step(mut self, dt: f64) -> Self {
        self.dt = Some(dt);
        self.dt_is_cap = false;
        self
    }

    /// Lets the force fields choose the time step: the smallest of `dt_max` (the fluid's own
    /// step, say) and the limits the fields report for these particles (DEM t_c/50, the
    /// solid-fluid stiffness); [`Simulation::time_step_limits`] tells which set it.
    pub fn time_step_at_most(mut self, dt_max: f64) -> Self {
        self.dt = Some(dt_max);
        self.dt_is_cap = true;
        self
    }

    /// λ of the modified velocity-Verlet scheme (default 0.5 = plain velocity-Verlet).
    pub fn lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }

    /// The master seed of all stochastic forces, required.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// The Verlet skin of the default neighbour structure (default 0.5).
    pub fn skin(mut self, skin: f64) -> Self {
        self.skin = skin;
        self
    }

    /// Uses another neighbour structure than the default [`VerletList`].
    pub fn neighbor(mut self, neighbor: impl Neighbor + 'static) -> Self {
        self.neighbor = Some(Box::new(neighbor));
        self
    }

    /// Adds a force field (fields are summed, in the order added).
    pub fn force(mut self, field: impl ForceField + 'static) -> Self {
        self.forces.push(Box::new(field));
        self
    }

    /// Adds a boxed force field.
    pub fn boxed_force(mut self, field: Box<dyn ForceField>) -> Self {
        self.forces.push(field);
        self
    }

    /// Adds a force field of the inner loop of r-RESPA multiple time stepping (Tuckerman, Berne
    /// & Martyna, J. Chem. Phys. 97, 1990 (1992)): it is evaluated
    /// [`SimulationBuilder::inner_steps`] times a step, at the inner step Δt / n, while the
    /// fields added with [`SimulationBuilder::force`] are evaluated once a step and kick with
    /// Δt. For the stiff, cheap parts of a model (DEM contacts, the solid-fluid repulsion) next
    /// to a soft, costly one (the DPD fluid). Needs λ = 0.5.
    pub fn inner_force(mut self, field: impl ForceField + 'static) -> Self {
        self.inner.push(Box::new(field));
        self
    }

    /// Adds a boxed force field of the inner loop (see [`SimulationBuilder::inner_force`]).
    pub fn boxed_inner_force(mut self, field: Box<dyn ForceField>) -> Self {
        self.inner.push(field);
        self
    }

    /// Inner steps n per step (default 1) for the fields added with
    /// [`SimulationBuilder::inner_force`]; their time-step limits bound Δt / n. Without inner
    /// fields it changes nothing.
    pub fn inner_steps(mut self, n: u32) -> Self {
        self.inner_steps = n;
        self
    }

    /// Validates everything and builds the neighbour lists.
    pub fn build(self) -> Result<Simulation, SimError> {
        let requested = self.dt.ok_or(SimError::Missing { setting: "time_step" })?;
        let seed = self.seed.ok_or(SimError::Missing { setting: "seed" })?;
        if self.inner_steps == 0 {
            return Err(CoreError::OutOfRange { field: "inner_steps", value: 0.0, allowed: ">= 1" }.into());
        }
        let respa = !self.inner.fields().is_empty();
        if respa && self.lambda != 0.5 {
            return Err(CoreError::OutOfRange {
                field: "lambda",
                value: self.lambda,
                allowed: "0.5 with inner force fields (r-RESPA is plain velocity-Verlet)",
            }
            .into());
        }
        let n = if respa { self.inner_steps } else { 1 };
        let mut particles = self.particles;
        particles.validate()?;
        particles.shrink_to_fit();
        let mut limits = Vec::new();
        self.forces.time_step_limits(&particles, &mut limits)?;
        let mut inner_limits = Vec::new();
        self.inner.time_step_limits(&particles, &mut inner_limits)?;
        limits.extend(inner_limits.into_iter().map(|l| TimeStepLimit {
            dt: l.dt * n as f64,
            reason: if n == 1 { l.reason } else { format!("{} on the inner step, {n} a step", l.reason) },
        }));
        // Fields sharing a kernel (a DEM pair field and its walls) each report the kernel's limit:
        // keep it once.
        let mut distinct: Vec<TimeStepLimit> = Vec::with_capacity(limits.len());
        for limit in limits {
            if !distinct.contains(&limit) {
                distinct.push(limit);
            }
        }
        let limits = distinct;
        let dt = if self.dt_is_cap { limits.iter().map(|l| l.dt).fold(requested, f64::min) } else { requested };
        let scheme = VelocityVerlet::new(dt, self.lambda)?;
        let lambda = scheme.lambda();
        let ctx = StepContext { step: self.start_step, dt, lambda, seed, domain: &self.domain };
        self.forces.check(&particles, &ctx)?;
        let inner_ctx = StepContext { step: self.start_step * n as u64, dt: dt / n as f64, ..ctx };
        self.inner.check(&particles, &inner_ctx)?;
        let mut neighbor = match self.neighbor {
            Some(n) => n,
            None => Box::new(VerletList::new(self.skin)?),
        };
        let mut add_channels = |sum: &ForceSum| {
            sum.channels()
                .into_iter()
                .map(|spec| neighbor.add_channel(spec, &self.domain))
                .collect::<Result<Vec<_>, _>>()
        };
        let channel_ids = add_channels(&self.forces)?;
        let inner_channel_ids = add_channels(&self.inner)?;
        let (mut forces, mut inner) = (self.forces, self.inner);
        if !channel_ids.is_empty() || !inner_channel_ids.is_empty() {
            let report = neighbor.update(&mut particles, &self.domain)?;
            if let Some(perm) = neighbor.last_permutation().filter(|_| report.reordered) {
                forces.particles_reordered(perm);
                inner.particles_reordered(perm);
            }
        }
        let mut constant_force = Vec::new();
        if self.fold && !respa {
            forces.fold_first(&particles.view(), &mut constant_force);
        }
        Ok(Simulation {
            constant_force,
            forces_at_base: false,
            refold: false,
            fold: self.fold && !respa,
            neighbors_stale: false,
            measured: None,
            particles,
            domain: self.domain,
            neighbor,
            forces,
            channel_ids,
            inner: Respa { fields: inner, channel_ids: inner_channel_ids, steps: n, ..Respa::default() },
            scheme,
            step: self.start_step,
            seed,
            predicted: Vec::new(),
            predicted_spin: Vec::new(),
            reflection: self.reflection,
            reflections: 0,
            limits,
            energy: 0.0,
            virial: 0.0,
            forces_current: false,
            started_next: false,
            first_step: self.start_step,
            stepping: std::time::Duration::ZERO,
            neighbor_time: std::time::Duration::ZERO,
        })
    }
}

/// The inner loop of r-RESPA: its fields, their channels and what they computed, and the outer
/// fields' forces kept between the steps (the particles' own arrays hold the inner forces).
#[derive(Default)]
struct Respa {
    fields: ForceSum,
    channel_ids: Vec<ChannelId>,
    /// Inner steps a step (1 without inner fields).
    steps: u32,
    energy: f64,
    virial: f64,
    outer_force: Vec<Vec3>,
    outer_torque: Vec<Vec3>,
    /// The outer forces and torques are still to be read by a step's opening half kick (they
    /// are dead between that kick and the next evaluation, which starts them from zero).
    outer_live: bool,
    /// Scratch for re-sorting the outer forces.
    scratch: Vec<Vec3>,
}

impl Respa {
    fn active(&self) -> bool {
        !self.fields.fields().is_empty()
    }

    /// The outer forces and torques re-sorted with the particles (where they are still to be
    /// read).
    fn particles_reordered(&mut self, new_to_old: &[u32]) {
        self.fields.particles_reordered(new_to_old);
        if !self.outer_live {
            return;
        }
        for array in [&mut self.outer_force, &mut self.outer_torque] {
            if array.len() == new_to_old.len() {
                self.scratch.clear();
                self.scratch.extend(new_to_old.iter().map(|&old| array[old as usize]));
                std::mem::swap(array, &mut self.scratch);
            }
        }
    }
}

/// A running simulation.
///
/// ```
/// use dpd_core::{dpd::{DpdKernel, DpdPair}, init, Domain, PairField};
/// use integrator::Simulation;
///
/// let domain = Domain::periodic_cube(5.0).unwrap();
/// let fluid = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
/// let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
/// let mut sim = Simulation::builder(fluid, domain).time_step(0.04).seed(1).force(dpd).build().unwrap();
/// sim.run(10).unwrap();
/// assert_eq!(sim.step(), 10);
/// ```
pub struct Simulation {
    particles: Particles,
    domain: Domain,
    neighbor: Box<dyn Neighbor>,
    forces: ForceSum,
    channel_ids: Vec<ChannelId>,
    inner: Respa,
    scheme: VelocityVerlet,
    step: u64,
    seed: u64,
    predicted: Vec<Vec3>,
    predicted_spin: Vec<Vec3>,
    reflection: Option<Reflection>,
    reflections: u64,
    limits: Vec<TimeStepLimit>,
    energy: f64,
    virial: f64,
    /// The first field's constant force on each particle where it is folded (empty if not):
    /// the forces start from it instead of zero.
    constant_force: Vec<Vec3>,
    /// Whether the forces hold `constant_force` (left by the last half kick).
    forces_at_base: bool,
    /// Whether the particles were handed out to change since the constant force was folded.
    refold: bool,
    /// Whether folding is asked for (and possible: no r-RESPA).
    fold: bool,
    /// Whether the particles were handed out to change since the last neighbour update.
    neighbors_stale: bool,
    /// The two largest squared displacements from the neighbour structure's reference, as the
    /// last drift left the particles, for the neighbour update right after it (taken by it).
    measured: Option<LargestDisplacements>,
    forces_current: bool,
    /// Whether the opening half kick and drift of the next step are done (by the last pass of
    /// the step before, within [`Simulation::run`]).
    started_next: bool,
    /// The step the simulation started at.
    first_step: u64,
    /// Wall time in [`Simulation::advance`] and, of it, in neighbour updates.
    stepping: std::time::Duration,
    neighbor_time: std::time::Duration,
}

/// Where a simulation's wall time went (see [`Simulation::timings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Timings {
    /// Steps advanced.
    pub steps: u64,
    /// Total wall time of the steps.
    pub total: std::time::Duration,
    /// Neighbour updates (displacement checks, rebuilds, re-sorts).
    pub neighbor: std::time::Duration,
    /// Force evaluation, per field (name, time), in evaluation order (initial evaluations
    /// included).
    pub fields: Vec<(String, std::time::Duration)>,
}

impl std::fmt::Display for Timings {
    /// One line: milliseconds per step and share of each part.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let total = self.total.as_secs_f64();
        let steps = self.steps.max(1) as f64;
        write!(f, "{:.3} ms per step:", 1e3 * total / steps)?;
        let parts = std::iter::once(("neighbour", self.neighbor))
            .chain(self.fields.iter().map(|(n, t)| (n.as_str(), *t)))
            .chain(std::iter::once(("integration and the rest", self.other())));
        for (k, (name, t)) in parts.enumerate() {
            let share = if total > 0.0 { 100.0 * t.as_secs_f64() / total } else { 0.0 };
            write!(
                f,
                "{} {name} {:.3} ms ({share:.1} %)",
                if k == 0 { "" } else { "," },
                1e3 * t.as_secs_f64() / steps
            )?;
        }
        Ok(())
    }
}

impl Timings {
    /// The rest of the step time: integration, bookkeeping and checks.
    pub fn other(&self) -> std::time::Duration {
        let forces: std::time::Duration = self.fields.iter().map(|(_, t)| *t).sum();
        self.total.saturating_sub(self.neighbor + forces)
    }
}

impl Simulation {
    /// Starts building a simulation of `particles` in `domain`.
    pub fn builder(particles: Particles, domain: Domain) -> SimulationBuilder {
        SimulationBuilder {
            particles,
            domain,
            dt: None,
            lambda: 0.5,
            seed: None,
            skin: 0.5,
            neighbor: None,
            forces: ForceSum::new(),
            inner: ForceSum::new(),
            inner_steps: 1,
            start_step: 0,
            reflection: None,
            dt_is_cap: false,
            fold: true,
        }
    }

    /// Advances `steps` steps. With more than one rayon thread, the pool's other workers poll
    /// for work between the step's parallel loops instead of sleeping (one that found no work
    /// for 1 ms sleeps until the next step), which saves their wake-ups; results do not depend
    /// on it.
    ///
    /// Within the run, each step's closing half kick and the next step's opening half kick and
    /// drift are one pass over the particles (with r-RESPA, the two half kicks of the outer
    /// forces), the same arithmetic in the same order as [`Simulation::advance`] step by step,
    /// so the same results; the run ends on a full step.
    /// A blow-up error therefore comes with the particles as that pass left them, drifted.
    pub fn run(&mut self, steps: u64) -> Result<(), SimError> {
        let mut left = steps;
        crate::awake::repeat_with_workers_awake(steps, || {
            left -= 1;
            self.advance_timed(left > 0)
        })
    }

    /// Where the wall time of the steps so far went: neighbour updates, each force field, and
    /// the rest (integration and checks).
    ///
    /// ```
    /// # use dpd_core::{dpd::{DpdKernel, DpdPair}, init, Domain, PairField};
    /// # use integrator::Simulation;
    /// # let domain = Domain::periodic_cube(6.0).unwrap();
    /// # let fluid = init::random_fluid(&domain, 3.0, 1.0, 1).unwrap();
    /// # let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    /// let mut sim = Simulation::builder(fluid, domain).time_step(0.04).seed(1).force(dpd.named("fluid")).build().unwrap();
    /// sim.run(20).unwrap();
    /// let t = sim.timings();
    /// assert_eq!((t.steps, t.fields[0].0.as_str()), (20, "fluid"));
    /// assert!(t.neighbor <= t.total && t.other() <= t.total);
    /// ```
    pub fn timings(&self) -> Timings {
        Timings {
            steps: self.step - self.first_step,
            total: self.stepping,
            neighbor: self.neighbor_time,
            fields: (self.forces.field_times().into_iter())
                .chain(self.inner.fields.field_times())
                .map(|(n, t)| (n.to_string(), t))
                .collect(),
        }
    }

    /// Advances one step: a half kick of v (and ω), a drift of x, the neighbour update, the new
    /// forces (and torques), and the second half kick. With inner fields (r-RESPA) the outer
    /// forces kick for half a step at each end, around n such inner steps of the inner
    /// fields; [`Particles::forces`] then holds the inner forces.
    pub fn advance(&mut self) -> Result<(), SimError> {
        self.advance_timed(false)
    }

    /// One step, timed; with `more`, its last pass also starts the next step.
    fn advance_timed(&mut self, more: bool) -> Result<(), SimError> {
        let started = std::time::Instant::now();
        let result = self.advance_untimed(more);
        self.stepping += started.elapsed();
        result
    }

    fn advance_untimed(&mut self, more: bool) -> Result<(), SimError> {
        if self.inner.active() {
            return self.advance_respa(more);
        }
        if !self.forces_current {
            self.update_stale_neighbors()?;
            self.compute_forces()?;
        }
        let dt = self.scheme.dt();
        // The modified scheme's predicted velocities need these forces; otherwise this is their
        // last use.
        let clear = !self.scheme.needs_prediction();
        if !std::mem::take(&mut self.started_next) {
            self.kick_pass::<false, true>(dt, clear);
        }
        self.step += 1;
        self.forces_current = false;
        self.update_neighbors()?;
        self.compute_forces()?;
        let finite = if more {
            self.started_next = true;
            self.kick_pass::<true, true>(dt, clear)
        } else {
            self.kick_pass::<true, false>(dt, clear)
        };
        self.check_finite(finite)
    }

    /// One step of r-RESPA: a half kick with the outer forces, n inner velocity-Verlet steps of
    /// Δt / n with the inner forces (each with its drift, neighbour update and inner
    /// evaluation), the outer forces at the new positions, and their second half kick; with
    /// `more`, that kick's pass also makes the next step's opening one.
    fn advance_respa(&mut self, more: bool) -> Result<(), SimError> {
        if !self.forces_current {
            self.update_stale_neighbors()?;
            self.compute_inner(self.step * self.inner.steps as u64)?;
            self.compute_outer()?;
        }
        let dt = self.scheme.dt();
        let h = dt / self.inner.steps as f64;
        if !std::mem::take(&mut self.started_next) {
            self.kick_outer::<false, true>(0.5 * dt);
        }
        let mut finite = true;
        let n = self.inner.steps as u64;
        // Each inner step's closing half kick and the next one's opening kick and drift are
        // one pass.
        self.kick_pass::<false, true>(h, true);
        for k in 1..=n {
            self.forces_current = false;
            self.update_neighbors()?;
            self.compute_inner((self.step * n) + k)?;
            finite &=
                if k < n { self.kick_pass::<true, true>(h, true) } else { self.kick_pass::<true, false>(h, true) };
        }
        self.step += 1;
        self.compute_outer()?;
        finite &= if more {
            self.started_next = true;
            self.kick_outer::<true, true>(0.5 * dt)
        } else {
            self.kick_outer::<true, false>(0.5 * dt)
        };
        self.check_finite(finite)
    }

    /// One pass over the particles with their forces (and torques) for a step of length `dt`:
    /// with `FINISH`, the closing half kick of the step that computed them, v += `dt`/2 · f/m
    /// and ω += `dt`/2 · T/I, and the blow-up probe; with `START`, the opening half kick of the
    /// next step and its drift, x += `dt` v, then the reflections at closed faces (`clear`
    /// zeroes the forces and torques as they are read for the last time). Returns whether every
    /// v, x and ω was finite after the closing kick (true without `FINISH`).
    fn kick_pass<const FINISH: bool, const START: bool>(&mut self, dt: f64, clear: bool) -> bool {
        let half_dt = 0.5 * dt;
        let translate = move |x: &mut Vec3, v: &mut Vec3, f: Vec3, inv_m: f64| {
            let dv = (half_dt * inv_m) * f;
            let mut finite = true;
            if FINISH {
                *v += dv;
                finite = non_finite_probe(*v) + non_finite_probe(*x) == Vec3::ZERO;
            }
            if START {
                *v += dv;
                *x += dt * *v;
            }
            finite
        };
        let spin = move |w: &mut Vec3, t: Vec3, inv_i: f64| {
            let dw = (half_dt * inv_i) * t;
            let mut finite = true;
            if FINISH {
                *w += dw;
                finite = non_finite_probe(*w) == Vec3::ZERO;
            }
            if START {
                *w += dw;
            }
            finite
        };
        let dense = self.rotation_is_dense();
        // A drift measures how far the particles moved for the neighbour update that follows,
        // unless the reflections move some of them again.
        let reference = match (START, self.reflection) {
            (true, None) => self.neighbor.displacement_reference().unwrap_or(&[]),
            _ => &[],
        };
        let motion =
            self.particles.update_motion(START && clear, &self.constant_force, dense, reference, translate, spin);
        let mut finite = motion.fine;
        self.measured = motion.largest;
        if START && clear {
            self.forces_at_base = !self.constant_force.is_empty();
        }
        if !dense {
            // Where few particles rotate, only those are visited, after the pass.
            if FINISH {
                finite &= self.kick_rotation(half_dt, false);
            }
            if START {
                self.kick_rotation(half_dt, false);
            }
        }
        if START {
            self.reflect_at_closed_faces();
        }
        finite
    }

    /// Reflects the particles that crossed a closed face (with a reflection rule), in parallel.
    fn reflect_at_closed_faces(&mut self) {
        if let Some(rule) = self.reflection {
            let domain = &self.domain;
            let (x, v, _, _) = self.particles.integration_arrays();
            let reflected: u64 = (x.par_chunks_mut(PARALLEL_CHUNK).zip(v.par_chunks_mut(PARALLEL_CHUNK)))
                .map(|(x, v)| {
                    x.iter_mut().zip(v.iter_mut()).map(|(x, v)| domain.reflect(x, v, rule) as u64).sum::<u64>()
                })
                .sum();
            self.reflections += reflected;
        }
    }

    /// Whether so many particles rotate that the rotational kick visits every particle, in the
    /// pass of the translational one (otherwise it visits only the rotating ones).
    fn rotation_is_dense(&self) -> bool {
        let p = &self.particles;
        p.rotates() && p.spinning_ids().len() * SPARSE_SPIN_FRACTION >= p.len()
    }

    /// The half kicks of the outer forces (r-RESPA) in one pass: with `FINISH`, the closing one
    /// of the step that computed them and the blow-up probe; with `START`, the opening one of
    /// the next step, which reads them for the last time and zeroes the forces. Returns whether
    /// every v, x and ω was finite after the closing kick (true without `FINISH`).
    fn kick_outer<const FINISH: bool, const START: bool>(&mut self, half_dt: f64) -> bool {
        let (x, v, _, inv_m) = self.particles.integration_arrays();
        let finite = kick::<FINISH, START>(v, x, &mut self.inner.outer_force, inv_m, half_dt);
        let mut spin_finite = true;
        if FINISH {
            spin_finite = self.kick_rotation(half_dt, true);
        }
        if START {
            self.kick_rotation(half_dt, true);
            self.inner.outer_live = false;
        }
        finite & spin_finite
    }

    /// The neighbour update after a drift, passing a re-sort on to the force fields.
    fn update_neighbors(&mut self) -> Result<(), SimError> {
        let neighbor_started = std::time::Instant::now();
        let report = match self.measured.take() {
            Some(largest) => self.neighbor.update_measured(&mut self.particles, &self.domain, largest)?,
            None => self.neighbor.update(&mut self.particles, &self.domain)?,
        };
        self.neighbor_time += neighbor_started.elapsed();
        if report.reordered {
            if let Some(perm) = self.neighbor.last_permutation() {
                self.forces.particles_reordered(perm);
                self.inner.particles_reordered(perm);
                // The forces holding the constant force were re-sorted with the particles.
                if !self.constant_force.is_empty() {
                    self.forces.fold_first(&self.particles.view(), &mut self.constant_force);
                }
            }
        }
        Ok(())
    }

    /// The neighbour update, if the particles were handed out to change since the last one
    /// (before the forces of the next step are evaluated on them).
    fn update_stale_neighbors(&mut self) -> Result<(), SimError> {
        match std::mem::take(&mut self.neighbors_stale) {
            true => self.update_neighbors(),
            false => Ok(()),
        }
    }

    /// Ok if `finite`, else the blow-up error naming the first non-finite particle.
    fn check_finite(&self, finite: bool) -> Result<(), SimError> {
        if finite {
            return Ok(());
        }
        let p = &self.particles;
        let spin = |i: usize| p.angular_velocities().get(i).copied().unwrap_or(Vec3::ZERO);
        let i = (0..p.len())
            .find(|&i| !(p.velocities()[i].is_finite() && p.positions()[i].is_finite() && spin(i).is_finite()))
            .unwrap_or(0);
        let (quantity, value) = if !p.positions()[i].is_finite() {
            ("position", p.positions()[i])
        } else if !p.velocities()[i].is_finite() {
            ("velocity", p.velocities()[i])
        } else {
            ("angular velocity", spin(i))
        };
        Err(SimError::BlowUp { step: self.step, id: p.ids()[i], quantity, value })
    }

    /// ω += `half_dt` T / I for every rotating particle, with the particles' torques or (`outer`)
    /// the outer fields' torques of r-RESPA; returns whether every rotating particle's ω is
    /// finite. Where few particles rotate (grains in a fluid) only those are visited; the
    /// others' ω would not change (I⁻¹ = 0).
    fn kick_rotation(&mut self, half_dt: f64, outer: bool) -> bool {
        let dense = self.rotation_is_dense();
        let RotationArrays { angular_velocities: w, torques, inverse_inertias: inv_i, spinning_ids, index_of_id } =
            self.particles.rotation_arrays();
        let t = if outer { &self.inner.outer_torque[..] } else { torques };
        if t.len() != w.len() {
            // The outer fields exert no torque (their buffer is kept empty).
            return true;
        }
        if !dense {
            let mut probe = Vec3::ZERO;
            for &id in spinning_ids {
                let i = index_of_id[id as usize] as usize;
                w[i] += (half_dt * inv_i[i]) * t[i];
                probe += non_finite_probe(w[i]);
            }
            return probe == Vec3::ZERO;
        }
        w.par_iter_mut()
            .zip(t.par_iter().zip(inv_i))
            .with_min_len(PARALLEL_CHUNK)
            .fold(
                || Vec3::ZERO,
                |probe, (w, (t, inv_i))| {
                    *w += (half_dt * inv_i) * *t;
                    probe + non_finite_probe(*w)
                },
            )
            .reduce(|| Vec3::ZERO, |a, b| a + b)
            == Vec3::ZERO
    }

    /// Evaluates all force fields for the current configuration (at step [`Simulation::step`]).
    fn compute_forces(&mut self) -> Result<(), SimError> {
        let dt = self.scheme.dt();
        let prediction = self.scheme.needs_prediction();
        if prediction {
            let shift = (self.scheme.lambda() - 0.5) * dt;
            let p = &self.particles;
            predict(&mut self.predicted, p.velocities(), p.forces(), p.inverse_masses(), shift);
            predict(&mut self.predicted_spin, p.angular_velocities(), p.torques(), p.inverse_inertias(), shift);
        }
        // After the predictions, the last use of the old forces.
        self.start_forces();
        let (predicted, predicted_spin) = match prediction {
            true => (Some(self.predicted.as_slice()), Some(self.predicted_spin.as_slice())),
            false => (None, None),
        };
        let split = self.particles.split_for_forces(predicted, predicted_spin)?;
        let ctx =
            StepContext { step: self.step, dt, lambda: self.scheme.lambda(), seed: self.seed, domain: &self.domain };
        let neighbor = self.neighbor.as_ref();
        let sum = &mut self.forces;
        (self.energy, self.virial) = evaluate(sum, &self.channel_ids, neighbor, &ctx, split)?;
        self.forces_current = true;
        Ok(())
    }

    /// Sets the forces to where an evaluation starts: zero, or the folded constant force
    /// (folded again first if the particles were handed out to change).
    fn start_forces(&mut self) {
        if std::mem::take(&mut self.refold) && self.fold {
            self.forces.fold_first(&self.particles.view(), &mut self.constant_force);
            self.forces_at_base = false;
        }
        if self.constant_force.is_empty() {
            self.particles.clear_forces();
        } else if !std::mem::take(&mut self.forces_at_base) {
            self.particles.reset_forces(&self.constant_force);
        }
    }

    /// Evaluates the inner fields of r-RESPA into the particles' forces, as inner step `index`
    /// (step · n + k) of length Δt / n.
    fn compute_inner(&mut self, index: u64) -> Result<(), SimError> {
        let dt = self.scheme.dt() / self.inner.steps as f64;
        self.particles.clear_forces();
        let split = self.particles.split_for_forces(None, None)?;
        let ctx = StepContext { step: index, dt, lambda: 0.5, seed: self.seed, domain: &self.domain };
        let Respa { fields, channel_ids, .. } = &mut self.inner;
        (self.inner.energy, self.inner.virial) = evaluate(fields, channel_ids, self.neighbor.as_ref(), &ctx, split)?;
        self.forces_current = true;
        Ok(())
    }

    /// Evaluates the outer fields of r-RESPA (at step [`Simulation::step`], length Δt) into
    /// their own force and torque arrays.
    fn compute_outer(&mut self) -> Result<(), SimError> {
        let Respa { outer_force, outer_torque, outer_live, .. } = &mut self.inner;
        // The opening half kick zeroed the forces it read; a first evaluation, or one after the
        // particles were handed out, starts them from zero here.
        if *outer_live || outer_force.len() != self.particles.len() {
            zeroed(outer_force, self.particles.len());
        }
        zeroed(outer_torque, self.particles.torques().len());
        *outer_live = true;
        let view = self.particles.split_for_forces(None, None)?.view;
        let split = ForceSplit { view, force: outer_force, torque: outer_torque };
        let ctx =
            StepContext { step: self.step, dt: self.scheme.dt(), lambda: 0.5, seed: self.seed, domain: &self.domain };
        let neighbor = self.neighbor.as_ref();
        (self.energy, self.virial) = evaluate(&mut self.forces, &self.channel_ids, neighbor, &ctx, split)?;
        Ok(())
    }

    /// The particles (storage order may change at neighbour rebuilds; ids do not).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable access to the particles; the neighbour lists are rebuilt and forces recomputed
    /// before the next step.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.neighbor.invalidate();
        self.forces_current = false;
        self.refold = true;
        self.forces_at_base = false;
        self.neighbors_stale = true;
        self.measured = None;
        &mut self.particles
    }

    /// The box.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The current step number (steps taken plus the start step).
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Simulated time, step × Δt.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.scheme.dt()
    }

    /// The time-stepping scheme.
    pub fn scheme(&self) -> VelocityVerlet {
        self.scheme
    }

    /// The master seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The neighbour structure.
    pub fn neighbor(&self) -> &dyn Neighbor {
        self.neighbor.as_ref()
    }

    /// The distinct time-step limits the force fields reported at build, in the fields' order
    /// (the step in use is [`Simulation::scheme`]`().dt()`).
    pub fn time_step_limits(&self) -> &[TimeStepLimit] {
        &self.limits
    }

    /// How many times particles were reflected at closed faces so far.
    pub fn reflections(&self) -> u64 {
        self.reflections
    }

    /// The force fields evaluated once a step, in evaluation order.
    pub fn forces(&self) -> &ForceSum {
        &self.forces
    }

    /// The force fields of the inner loop (r-RESPA; empty without them).
    pub fn inner_forces(&self) -> &ForceSum {
        &self.inner.fields
    }

    /// Inner steps a step (1 without inner fields).
    pub fn inner_steps(&self) -> u32 {
        self.inner.steps
    }

    /// The first force field of type `T`, e.g. a `PairField` whose contact history a checkpoint
    /// saves.
    pub fn field<T: ForceField>(&self) -> Option<&T> {
        self.forces.find::<T>().or_else(|| self.inner.fields.find::<T>())
    }

    /// The step count the first force field of type `T` evaluates with: [`Simulation::step`],
    /// or step · n for a field of the inner loop (r-RESPA), whose inner steps each count. A
    /// restart restores a field's contact history for this step.
    pub fn field_step<T: ForceField>(&self) -> Option<u64> {
        match self.forces.find::<T>() {
            Some(_) => Some(self.step),
            None => self.inner.fields.find::<T>().map(|_| self.step * self.inner.steps as u64),
        }
    }

    /// The first force field of type `T`, mutably (forces are recomputed before the next step),
    /// e.g. to restore contact history at a restart.
    pub fn field_mut<T: ForceField>(&mut self) -> Option<&mut T> {
        self.forces_current = false;
        // A folded constant force is folded again from the field as it is then.
        self.refold = true;
        self.forces_at_base = false;
        if self.forces.find::<T>().is_some() {
            return self.forces.find_mut::<T>();
        }
        self.inner.fields.find_mut::<T>()
    }

    /// Potential energy of the last force evaluation (a folded constant force's part from the
    /// current positions: those of the last evaluation after [`Simulation::advance`] and
    /// [`Simulation::run`]).
    pub fn potential_energy(&self) -> f64 {
        let constant = match self.constant_force.is_empty() {
            true => 0.0,
            false => dpd_core::body::constant_force_energy(&self.constant_force, self.particles.positions()),
        };
        constant + self.energy + self.inner.energy
    }

    /// Virial W = Σ r_ij · F_ij of the last force evaluation (all fields, all force parts).
    pub fn virial(&self) -> f64 {
        self.virial + self.inner.virial
    }

    /// Kinetic temperature (see [`observables::kinetic_temperature`]).
    pub fn temperature(&self) -> f64 {
        observables::kinetic_temperature(&self.particles)
    }

    /// Pressure p = (2 K + W) / 3V from the kinetic energy K and the full virial W (conservative,
    /// dissipative and random parts, like LAMMPS `compute pressure` with `pair dpd`).
    pub fn pressure(&self) -> f64 {
        observables::virial_pressure(self.particles.kinetic_energy(), self.virial, self.domain.volume())
    }
}

/// Sums the fields of `sum` (their channels `channel_ids`) over `split`'s view into its force
/// and torque arrays; returns the energy and the virial.
fn evaluate(
    sum: &mut ForceSum,
    channel_ids: &[ChannelId],
    neighbor: &dyn Neighbor,
    ctx: &StepContext<'_>,
    split: ForceSplit<'_>,
) -> Result<(f64, f64), SimError> {
    let mut out = Accumulators { force: split.force, torque: split.torque, energy: 0.0, virial: 0.0 };
    sum.accumulate(ctx, &split.view, Channels::new(neighbor, channel_ids), &mut out)?;
    Ok((out.energy, out.virial))
}

/// v += `half_dt` · f/m for every particle, once with `FINISH` (then the probe of v and x) and
/// once more with `START` (which zeroes f as it is read for the last time); returns whether
/// every v and x was finite after the first (true without `FINISH`).
fn kick<const FINISH: bool, const START: bool>(
    v: &mut [Vec3],
    x: &[Vec3],
    f: &mut [Vec3],
    inv_m: &[f64],
    half_dt: f64,
) -> bool {
    let pass = v.par_iter_mut().zip(x.par_iter()).zip(f.par_iter_mut().zip(inv_m)).with_min_len(PARALLEL_CHUNK);
    let probe = pass.fold(
        || Vec3::ZERO,
        |mut probe, ((v, x), (f, inv_m))| {
            let dv = (half_dt * inv_m) * *f;
            if FINISH {
                *v += dv;
                probe += non_finite_probe(*v) + non_finite_probe(*x);
            }
            if START {
                *v += dv;
                *f = Vec3::ZERO;
            }
            probe
        },
    );
    probe.reduce(|| Vec3::ZERO, |a, b| a + b) == Vec3::ZERO
}

/// Sets `array` to `len` zeros (in parallel where it already holds that many).
fn zeroed(array: &mut Vec<Vec3>, len: usize) {
    if array.len() == len {
        array.par_iter_mut().with_min_len(PARALLEL_CHUNK).for_each(|a| *a = Vec3::ZERO);
    } else {
        array.clear();
        array.resize(len, Vec3::ZERO);
    }
}

/// Zero for a finite vector, NaN in a component that is infinite or NaN: summed over the
/// particles, the probes stay exactly zero unless some value is not finite (a blow-up test
/// without a branch or a comparison per value).
#[inline(always)]
fn non_finite_probe(a: Vec3) -> Vec3 {
    a * 0.0
}
