//! The DEM contact law as a [`PairKernel`]: linear spring-dashpot normal force, tangential
//! spring-dashpot with history and Coulomb truncation, torques from each sphere's lever arm.

use dpd_core::error::{require_non_negative, require_positive, CoreError, Result};
use dpd_core::{
    BatchResults, Pair, PairBatch, PairKernel, PairResult, Particles, Quat, RadiusCutoff, Species, StepContext,
    TimeStepLimit, Vec3,
};

use crate::contact::{resolve, Coefficients, ContactInput, Memory, StepRule};
use crate::law::ContactLaw;
use crate::spring_dashpot::{collision_time, effective_mass, sphere_mass};

/// What ends a contact when the damped normal force k_n δ − C_n v_n would turn attractive
/// while the spheres still overlap (on the way out).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactEnd {
    /// The force may pull until the overlap is zero: the restitution is exactly e_n and the
    /// contact lasts exactly t_c (seed Eqs. 15 and 18). The default.
    #[default]
    ZeroOverlap,
    /// The normal force is clamped at zero (LAMMPS `limit_damping`): the spheres part earlier
    /// and rebound with a restitution larger than e_n
    /// ([`crate::spring_dashpot::clamped_contact`] gives it).
    ClampedForce,
}

/// When in a time step the contact force acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactTiming {
    /// The default: the force evaluated at step t stands for the interval [t − Δt/2, t + Δt/2],
    /// over which the overlap is extrapolated linearly; only the part of the interval in
    /// contact counts (so contacts begin and end inside a step), and the dashpot uses the pair's
    /// own implicit estimate of the normal velocity at t. This removes the dependence of the
    /// restitution on where in a step a contact begins (worst phase within 0.3 % of e_n at
    /// Δt = t_c/50, against ±3 % for [`ContactTiming::StepPoints`]). Pairs up to
    /// `lookahead` apart (see [`DemKernel::with_lookahead`]) are examined.
    #[default]
    WithinStep,
    /// The force from the state at the step alone, dashpot on the velocities handed in
    /// (LAMMPS `gran/hooke/history` with `fix nve/sphere`): no force unless δ > 0.
    StepPoints,
}

/// How many contacts a batch evaluates at once in vector lanes (the results are bitwise the
/// same for every choice; only the speed differs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LaneWidth {
    /// The widest the CPU offers: eight with AVX-512F, four with AVX2, else one. The default.
    #[default]
    Widest,
    /// At most four (AVX2), for CPUs that slow down under AVX-512.
    AtMostFour,
    /// One contact at a time.
    One,
}

/// The state one contact keeps between steps. Default = no contact. Serialisable (serde) for
/// checkpoints.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory {
    /// The tangential spring ξ (length): the accumulated tangential displacement of the lower-id
    /// particle's contact point relative to the higher-id one's (or the wall's), kept in the
    /// current tangent plane. Zero when the spheres do not touch.
    pub displacement: Vec3,
    /// The normal approach rate −v_c·n handed in at the previous step, when the pair was examined
    /// then (within the lookahead of [`ContactTiming::WithinStep`]).
    pub previous_approach: Option<f64>,
    /// The normal force magnitude of the previous step.
    pub previous_normal_force: f64,
}

/// Field by field with `==` on each number, as a derived comparison would, but every field
/// compared without a branch: the pair sweep compares each contact's new state with the default
/// (no contact), and the derived one's chain of branches cost twice the instructions.
impl PartialEq for ContactHistory {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        let (a, b) = (self.displacement, other.displacement);
        let approach = match (self.previous_approach, other.previous_approach) {
            (Some(p), Some(q)) => p == q,
            (p, q) => p.is_none() & q.is_none(),
        };
        (a.x == b.x)
            & (a.y == b.y)
            & (a.z == b.z)
            & approach
            & (self.previous_normal_force == other.previous_normal_force)
    }
}

/// The force of one contact, split into its parts (force on i).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForces {
    /// Overlap δ = R_i + R_j − |r| (≤ 0: no contact, all forces zero).
    pub overlap: f64,
    /// Unit normal from j to i.
    pub normal: Vec3,
    /// Normal force on i, (k_n δ − C_n v_n) n (clamped at zero under [`ContactEnd::ClampedForce`]).
    pub normal_force: Vec3,
    /// Tangential force on i, |F_t| ≤ μ |F_n|.
    pub tangential_force: Vec3,
    /// Whether the Coulomb limit truncated the tangential force (the contact slides).
    pub sliding: bool,
    /// Torque on i, (−l_i n) × F_t with lever l_i = R_i − δ/2.
    pub torque_i: Vec3,
    /// Torque on j, (l_j n) × (−F_t) with lever l_j = R_j − δ/2.
    pub torque_j: Vec3,
    /// Elastic energy ½ k_n δ² + ½ k_t |ξ|².
    pub energy: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    None,
    /// `fixed`: held in place ([`dpd_core::ParticleInit::fixed`]), of infinite mass to contacts.
    Grain {
        density: f64,
        min_radius: f64,
        max_radius: f64,
        fixed: bool,
    },
    Wall,
}

impl Role {
    /// Whether contacts see this species as immovable (infinite mass): walls and fixed grains.
    fn immobile(self) -> bool {
        matches!(self, Role::Wall | Role::Grain { fixed: true, .. })
    }
}

/// Linear spring-dashpot contacts between grains (and against walls of a wall species).
///
/// Each species is declared a grain species (density and radius range: the range sets the
/// neighbour cutoff R_a,max + R_b,max) or a wall species; each interacting species pair gets a
/// [`ContactLaw`]. Geometry (PHYSICS §2): n = (x_i − x_j)/|x_i − x_j|, δ = R_i + R_j − |x_i − x_j|,
/// contact point at lever l_i = R_i − δ/2 from i along −n and l_j = R_j − δ/2 from j along +n
/// (the same point, so angular momentum is conserved exactly), relative surface velocity
/// v_c = v_i − v_j − (l_i ω_i + l_j ω_j) × n.
///
/// Each evaluation adds v_t Δt to ξ after rotating ξ into the current tangent plane (its length
/// kept), and when |−k_t ξ − C_t v_t| exceeds μ|F_n| scales the force to μ|F_n| and sets
/// ξ = −(F_t + C_t v_t)/k_t (as LAMMPS `gran/hooke/history`).
///
/// ```
/// use dem_contact::{ContactLaw, DemKernel};
/// use dpd_core::Species;
/// // Two grain species (Al-like and HDPE-like) with diameters 4-9 and a wall species.
/// let kernel = DemKernel::new(3).unwrap()
///     .with_grains(Species(0), 2.7, 2.0, 4.5).unwrap()
///     .with_grains(Species(1), 0.95, 2.0, 4.5).unwrap()
///     .with_wall(Species(2)).unwrap()
///     .with_law_for_all(ContactLaw::new(1.0e5, 0.5, 0.3).unwrap()).unwrap();
/// let dt = kernel.stable_time_step().unwrap(); // t_c / 50 of the lightest contact
/// assert!(dt > 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct DemKernel {
    species_count: u16,
    roles: Vec<Role>,
    laws: Vec<Option<ContactLaw>>,
    /// Per (species of i, species of j), row-major: the laws flattened for the contact, kept in
    /// step with `roles` and `laws` by every builder.
    coefficients: Vec<Coefficients<f64>>,
    end: ContactEnd,
    timing: ContactTiming,
    lane_width: LaneWidth,
    lookahead: f64,
    min_steps_per_contact: f64,
    max_initial_overlap: f64,
    dt: f64,
    /// Time from the velocities handed in to the evaluation instant, (1 − λ) Δt.
    lead: f64,
}

impl DemKernel {
    /// A kernel for `species_count` species (1..=64), none of which interacts yet.
    pub fn new(species_count: u16) -> Result<Self> {
        if !(1..=64).contains(&species_count) {
            return Err(CoreError::OutOfRange {
                field: "species_count",
                value: species_count as f64,
                allowed: "in 1..=64",
            });
        }
        let n = species_count as usize;
        Ok(Self {
            species_count,
            roles: vec![Role::None; n],
            laws: vec![None; n * n],
            coefficients: vec![Coefficients::default(); n * n],
            end: ContactEnd::default(),
            timing: ContactTiming::default(),
            lane_width: LaneWidth::default(),
            lookahead: 0.05,
            min_steps_per_contact: 50.0,
            max_initial_overlap: 0.01,
            dt: 0.0,
            lead: 0.0,
        })
    }

    fn species_index(&self, s: Species) -> Result<usize> {
        if s.0 < self.species_count {
            Ok(s.index())
        } else {
            Err(CoreError::UnknownSpecies { species: s.0, count: self.species_count, context: "the DEM kernel" })
        }
    }

    /// Declares `species` grains of mass density `density` (> 0) with radii in
    /// [`min_radius`, `max_radius`] (0 < min ≤ max).
    pub fn with_grains(self, species: Species, density: f64, min_radius: f64, max_radius: f64) -> Result<Self> {
        self.declare_grains(species, density, (min_radius, max_radius), false)
    }

    /// Declares `species` grains held in place (a frozen base, as LAMMPS `fix freeze`): every
    /// particle of it must be pushed with [`dpd_core::ParticleInit::fixed`]. Contacts see them
    /// as of infinite mass (m_eff = the other grain's mass, as LAMMPS does for frozen atoms);
    /// two fixed grains never interact.
    pub fn with_fixed_grains(self, species: Species, density: f64, min_radius: f64, max_radius: f64) -> Result<Self> {
        self.declare_grains(species, density, (min_radius, max_radius), true)
    }

    fn declare_grains(mut self, species: Species, density: f64, radii: (f64, f64), fixed: bool) -> Result<Self> {
        let (min_radius, max_radius) = radii;
        let k = self.species_index(species)?;
        require_positive("grain density", density)?;
        require_positive("grain min_radius", min_radius)?;
        require_positive("grain max_radius", max_radius)?;
        if max_radius < min_radius {
            return Err(CoreError::OutOfRange {
                field: "grain max_radius",
                value: max_radius,
                allowed: ">= min_radius",
            });
        }
        self.roles[k] = Role::Grain { density, min_radius, max_radius, fixed };
        Ok(self.with_coefficients())
    }

    /// Declares `species` a wall species (infinite mass, radius 0; see [`dpd_core::PlaneWalls`]).
    pub fn with_wall(mut self, species: Species) -> Result<Self> {
        let k = self.species_index(species)?;
        self.roles[k] = Role::Wall;
        Ok(self.with_coefficients())
    }

    /// Sets the law between species `a` and `b` (either order; not between two immobile species:
    /// walls or fixed grains).
    pub fn with_law(mut self, a: Species, b: Species, law: ContactLaw) -> Result<Self> {
        let (ka, kb) = (self.species_index(a)?, self.species_index(b)?);
        for (k, s) in [(ka, a), (kb, b)] {
            if self.roles[k] == Role::None {
                return Err(CoreError::UnknownSpecies {
                    species: s.0,
                    count: self.species_count,
                    context: "the DEM kernel's grain or wall species (declare it with with_grains or with_wall first)",
                });
            }
        }
        if self.roles[ka].immobile() && self.roles[kb].immobile() {
            return Err(CoreError::UnknownSpecies {
                species: b.0,
                count: self.species_count,
                context: "a contact law between two immobile species (walls and fixed grains do not touch each other)",
            });
        }
        let n = self.species_count as usize;
        self.laws[ka * n + kb] = Some(law);
        self.laws[kb * n + ka] = Some(law);
        Ok(self.with_coefficients())
    }

    /// The kernel with its coefficient table rebuilt from its roles and laws.
    fn with_coefficients(mut self) -> Self {
        let n = self.species_count as usize;
        self.coefficients = (0..n * n)
            .map(|k| {
                let (a, b) = (k / n, k % n);
                Coefficients::of(self.laws[k].as_ref(), self.roles[a].immobile(), self.roles[b].immobile())
            })
            .collect();
        self
    }

    /// Sets `law` for every pair of declared species (grain-grain and grain-wall; none between
    /// two immobile species).
    pub fn with_law_for_all(mut self, law: ContactLaw) -> Result<Self> {
        for a in 0..self.species_count {
            for b in a..self.species_count {
                let (ra, rb) = (self.roles[a as usize], self.roles[b as usize]);
                let declared = ra != Role::None && rb != Role::None;
                if declared && !(ra.immobile() && rb.immobile()) {
                    self = self.with_law(Species(a), Species(b), law)?;
                }
            }
        }
        Ok(self)
    }

    /// Chooses what ends a contact (default [`ContactEnd::ZeroOverlap`]).
    pub fn with_contact_end(mut self, end: ContactEnd) -> Self {
        self.end = end;
        self
    }

    /// Chooses when in a step the contact force acts (default [`ContactTiming::WithinStep`]).
    pub fn with_timing(mut self, timing: ContactTiming) -> Self {
        self.timing = timing;
        self
    }

    /// Chooses how many contacts a batch evaluates at once (default [`LaneWidth::Widest`]).
    pub fn with_lane_width(mut self, width: LaneWidth) -> Self {
        self.lane_width = width;
        self
    }

    /// How many contacts a batch evaluates at once.
    pub fn lane_width(&self) -> LaneWidth {
        self.lane_width
    }

    /// How far apart (surface gap, same unit as the radii; default 0.05) two grains may be and
    /// still be examined for a contact beginning within the step: gaps up to |approach speed| ×
    /// Δt/2 matter, so the default serves approach speeds up to 0.1/Δt.
    pub fn with_lookahead(mut self, gap: f64) -> Result<Self> {
        self.lookahead = require_non_negative("lookahead", gap)?;
        Ok(self)
    }

    /// The fewest steps per collision time a run may use (default 50, as the seed): a time step
    /// above t_c / `steps` of the shortest contact is an error at start.
    pub fn with_min_steps_per_contact(mut self, steps: f64) -> Result<Self> {
        if !(steps.is_finite() && steps >= 1.0) {
            return Err(CoreError::OutOfRange { field: "min_steps_per_contact", value: steps, allowed: ">= 1" });
        }
        self.min_steps_per_contact = steps;
        Ok(self)
    }

    /// The largest initial overlap allowed, as a fraction of the smaller diameter (default
    /// 0.01); a larger one is an error at start.
    pub fn with_max_initial_overlap(mut self, fraction: f64) -> Result<Self> {
        self.max_initial_overlap = require_non_negative("max_initial_overlap", fraction)?;
        Ok(self)
    }

    /// The law between two species, if any.
    pub fn law(&self, a: Species, b: Species) -> Option<&ContactLaw> {
        self.laws.get(a.index() * self.species_count as usize + b.index())?.as_ref()
    }

    /// What ends a contact.
    pub fn contact_end(&self) -> ContactEnd {
        self.end
    }

    /// When in a step the contact force acts.
    pub fn timing(&self) -> ContactTiming {
        self.timing
    }

    fn radius_limits(&self, s: usize) -> (f64, f64) {
        match self.roles[s] {
            Role::Grain { min_radius, max_radius, .. } => (min_radius, max_radius),
            _ => (0.0, 0.0),
        }
    }

    /// Collision time t_c of a contact between species `a` and `b` with effective mass
    /// `effective_mass` (corrected seed Eq. 18).
    pub fn collision_time(&self, a: Species, b: Species, effective_mass: f64) -> Result<f64> {
        let law = self.law(a, b).ok_or(CoreError::UnknownSpecies {
            species: b.0,
            count: self.species_count,
            context: "the DEM kernel's laws (no law for this species pair)",
        })?;
        collision_time(law.normal_stiffness(), law.normal_damping_for(effective_mass), effective_mass)
    }

    /// The stable time step: t_c / (min steps per contact, default 50) of the shortest contact
    /// the declared species can make, between the lightest grains (density and smallest
    /// radius) or a lightest grain and a wall.
    pub fn stable_time_step(&self) -> Result<f64> {
        let lightest = |s: usize| match self.roles[s] {
            Role::Grain { fixed: true, .. } | Role::Wall => Ok(Some([f64::INFINITY; 2])),
            Role::Grain { density, min_radius, .. } => sphere_mass(min_radius, density).map(|m| Some([m, m])),
            Role::None => Ok(None),
        };
        let masses = (0..self.roles.len()).map(lightest).collect::<Result<Vec<_>>>()?;
        self.limit_for_masses(&masses).map(|(dt, _)| dt)
    }

    /// The smallest t_c / min-steps over the laws, given the two lightest masses per species
    /// (None: absent; ∞ for walls and missing second grains).
    fn limit_for_masses(&self, lightest: &[Option<[f64; 2]>]) -> Result<(f64, String)> {
        let n = self.species_count as usize;
        let mut best = (f64::INFINITY, String::from("no DEM contact"));
        for a in 0..n {
            for b in a..n {
                let (Some(_), Some(ma), Some(mb)) = (self.laws[a * n + b], lightest[a], lightest[b]) else { continue };
                let (m1, m2) = if a == b { (ma[0], ma[1]) } else { (ma[0], mb[0]) };
                let m_eff = match (m1 == f64::INFINITY, m2 == f64::INFINITY) {
                    (true, true) => continue,
                    (true, false) => m2,
                    (false, true) if a != b => m1,
                    (false, true) => continue, // a single grain of its species: no contact within it
                    (false, false) => effective_mass(m1, m2)?,
                };
                let limit =
                    self.collision_time(Species(a as u16), Species(b as u16), m_eff)? / self.min_steps_per_contact;
                if limit < best.0 {
                    let context = format!(
                        "DEM contacts of species {a}-{b} (t_c / {} for m_eff = {m_eff:.4})",
                        self.min_steps_per_contact
                    );
                    best = (limit, context);
                }
            }
        }
        Ok(best)
    }

    /// The contact of one pair, split into its parts, updating its `history` (reset when the
    /// pair is out of reach), for a step of length `dt` whose forces see velocities `lead`
    /// before the evaluation instant ((1 − λ) Δt; see [`ContactTiming`]).
    #[inline(always)]
    pub fn contact(&self, pair: &Pair, history: &mut ContactHistory, dt: f64, lead: f64) -> ContactForces {
        let input = ContactInput {
            r: pair.r.into(),
            dist: pair.dist,
            v: pair.v.into(),
            radius_i: pair.i.radius,
            radius_j: pair.j.radius,
            mass_i: pair.i.mass,
            mass_j: pair.j.mass,
            spin_i: pair.i.angular_velocity.into(),
            spin_j: pair.j.angular_velocity.into(),
            memory: Memory::from(&*history),
            coefficients: self.coefficients_of(pair.i.species, pair.j.species),
        };
        let out = resolve(&input, &self.rule(dt, lead));
        *history = out.memory.into();
        ContactForces {
            overlap: out.overlap,
            normal: out.normal.into(),
            normal_force: out.normal_force.into(),
            tangential_force: out.tangential_force.into(),
            sliding: out.sliding,
            torque_i: out.torque_i.into(),
            torque_j: out.torque_j.into(),
            energy: out.energy,
        }
    }

    /// The flattened law between species `a` and `b` (none for species beyond the table).
    #[inline(always)]
    pub(crate) fn coefficients_of(&self, a: Species, b: Species) -> Coefficients<f64> {
        let n = self.species_count as usize;
        if a.index() < n && b.index() < n {
            self.coefficients[a.index() * n + b.index()]
        } else {
            Coefficients::default()
        }
    }

    /// What every contact of the step prepared by `begin_step` shares.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // used by the lane batches
    pub(crate) fn step_rule(&self) -> StepRule {
        self.rule(self.dt, self.lead)
    }

    /// What every contact of a step of length `dt` with forces `lead` after the velocities
    /// handed in shares.
    #[inline(always)]
    pub(crate) fn rule(&self, dt: f64, lead: f64) -> StepRule {
        StepRule {
            within_step: self.timing == ContactTiming::WithinStep,
            clamped: self.end == ContactEnd::ClampedForce,
            lookahead: self.lookahead,
            dt,
            lead,
        }
    }

    /// Checks radii and that fixed species hold exactly the fixed grains; returns the two
    /// lightest masses per species (walls and fixed grains: ∞).
    fn check_grains(&self, particles: &Particles) -> Result<Vec<Option<[f64; 2]>>> {
        let mut lightest: Vec<Option<[f64; 2]>> =
            self.roles.iter().map(|r| r.immobile().then_some([f64::INFINITY; 2])).collect();
        for i in 0..particles.len() {
            let s = particles.species()[i].index();
            let Some(&Role::Grain { min_radius, max_radius, fixed, .. }) = self.roles.get(s) else { continue };
            if fixed != particles.is_fixed(i) {
                return Err(CoreError::FixedGrain { id: particles.ids()[i], species: s as u16, declared_fixed: fixed });
            }
            let radius = particles.radii()[i];
            if !(radius >= min_radius && radius <= max_radius) {
                return Err(CoreError::GrainRadius {
                    id: particles.ids()[i],
                    radius,
                    min: min_radius,
                    max: max_radius,
                });
            }
            if fixed {
                continue;
            }
            let m = particles.masses()[i];
            let [first, second] = lightest[s].unwrap_or([f64::INFINITY; 2]);
            lightest[s] = Some(if m < first { [m, first] } else { [first, second.min(m)] });
        }
        Ok(lightest)
    }

    /// The first pair (in storage order of the lower index) that overlaps more than the
    /// allowed fraction of the smaller diameter, found through a sorted grid of cells as wide as
    /// the largest diameter: O(N log N) in the grains.
    fn check_overlaps(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        let (x, r, s) = (particles.positions(), particles.radii(), particles.species());
        let is_grain = |i: usize| matches!(self.roles.get(s[i].index()), Some(Role::Grain { .. }));
        let reach = 2.0 * (0..self.roles.len()).map(|k| self.radius_limits(k).1).fold(0.0, f64::max);
        let domain = ctx.domain;
        let grid = OverlapGrid::new(domain, reach);
        let mut sorted: Vec<(u64, usize)> =
            (0..particles.len()).filter(|&i| is_grain(i)).map(|i| (grid.key(x[i]), i)).collect();
        sorted.sort_unstable();
        for i in (0..particles.len()).filter(|&i| is_grain(i)) {
            for key in grid.neighbour_keys(x[i]) {
                let from = sorted.partition_point(|&(k, _)| k < key);
                for &(_, j) in sorted[from..].iter().take_while(|&&(k, _)| k == key) {
                    if j <= i || self.law(s[i], s[j]).is_none() {
                        continue;
                    }
                    let overlap = r[i] + r[j] - domain.minimum_image(x[i] - x[j]).length();
                    let limit = self.max_initial_overlap * 2.0 * r[i].min(r[j]);
                    if overlap > limit {
                        let (a, b) = (particles.ids()[i], particles.ids()[j]);
                        return Err(CoreError::InitialOverlap { a: a.min(b), b: a.max(b), overlap, limit });
                    }
                }
            }
        }
        Ok(())
    }
}

/// Cells at least `reach` wide over the domain, for the start-up overlap check: two spheres
/// closer than `reach` lie in the same or adjacent cells.
struct OverlapGrid {
    lo: Vec3,
    width: Vec3,
    counts: [u64; 3],
    periodic: [bool; 3],
}

impl OverlapGrid {
    fn new(domain: &dpd_core::Domain, reach: f64) -> Self {
        let lengths = domain.lengths();
        // At most 2^20 cells per axis, so a key fits in 60 bits.
        let count = |axis: usize| ((lengths[axis] / reach.max(f64::MIN_POSITIVE)).floor() as u64).clamp(1, 1 << 20);
        let counts = [count(0), count(1), count(2)];
        let width = Vec3::new(lengths.x / counts[0] as f64, lengths.y / counts[1] as f64, lengths.z / counts[2] as f64);
        Self { lo: domain.lo(), width, counts, periodic: [0, 1, 2].map(|a| domain.is_periodic(a)) }
    }

    /// The cell of `x` along each axis (wrapped on periodic axes, clamped on closed ones).
    fn cell(&self, x: Vec3) -> [i64; 3] {
        [0, 1, 2].map(|a| {
            let c = ((x[a] - self.lo[a]) / self.width[a]).floor() as i64;
            let n = self.counts[a] as i64;
            if self.periodic[a] {
                c.rem_euclid(n)
            } else {
                c.clamp(0, n - 1)
            }
        })
    }

    fn key_of(&self, c: [i64; 3]) -> u64 {
        (c[0] as u64 * self.counts[1] + c[1] as u64) * self.counts[2] + c[2] as u64
    }

    fn key(&self, x: Vec3) -> u64 {
        self.key_of(self.cell(x))
    }

    /// The keys of the distinct cells adjacent to (and including) the cell of `x`.
    fn neighbour_keys(&self, x: Vec3) -> Vec<u64> {
        let centre = self.cell(x);
        let along = |a: usize| -> Vec<i64> {
            let n = self.counts[a] as i64;
            let mut cells: Vec<i64> = (-1..=1)
                .map(|d| centre[a] + d)
                .filter_map(|c| if self.periodic[a] { Some(c.rem_euclid(n)) } else { (0..n).contains(&c).then_some(c) })
                .collect();
            cells.sort_unstable();
            cells.dedup();
            cells
        };
        let (cx, cy, cz) = (along(0), along(1), along(2));
        let mut keys = Vec::with_capacity(27);
        for &a in &cx {
            for &b in &cy {
                for &c in &cz {
                    keys.push(self.key_of([a, b, c]));
                }
            }
        }
        keys
    }
}

impl PairKernel for DemKernel {
    type History = ContactHistory;

    /// Every vector of the law (normal, relative and surface velocities, ξ, forces, torques) is
    /// built from the pair's relative quantities by sums, products, cross products and
    /// square roots, all exactly odd or even under the exchange; the scalars (m_eff, levers,
    /// approach rate) are symmetric sums and products.
    const ODD_UNDER_EXCHANGE: bool = true;

    fn species_count(&self) -> u16 {
        self.species_count
    }

    fn cutoff(&self, a: Species, b: Species) -> Option<f64> {
        self.law(a, b)?;
        let range = self.radius_limits(a.index()).1 + self.radius_limits(b.index()).1;
        let reach = if self.timing == ContactTiming::WithinStep { self.lookahead } else { 0.0 };
        (range > 0.0).then_some(range + reach)
    }

    /// R_i + R_j (+ the lookahead within a step); none where every species' grains have one
    /// radius: the species pair's cutoff is then that distance exactly, and the sweep and the
    /// list skip the per-pair rule.
    fn radius_cutoff(&self) -> Option<RadiusCutoff> {
        let monodisperse = (0..self.roles.len()).all(|s| {
            let (min, max) = self.radius_limits(s);
            min == max
        });
        let offset = if self.timing == ContactTiming::WithinStep { self.lookahead } else { 0.0 };
        (!monodisperse).then_some(RadiusCutoff { slope: 1.0, offset })
    }

    /// t_c / (min steps per contact) of the shortest contact the particles can make.
    fn time_step_limit(&self, particles: &Particles) -> Result<Option<TimeStepLimit>> {
        let (dt, reason) = self.limit_for_masses(&self.check_grains(particles)?)?;
        Ok(dt.is_finite().then_some(TimeStepLimit { dt, reason }))
    }

    fn begin_step(&mut self, ctx: &StepContext<'_>) {
        self.dt = ctx.dt;
        self.lead = (1.0 - ctx.lambda) * ctx.dt;
    }

    /// Checks grain radii against their species' range, the time step against t_c / (min steps
    /// per contact) of the lightest contact present, fixed grains against their species, and
    /// initial overlaps (through a grid of cells: O(N log N) over grains).
    fn check(&self, particles: &Particles, ctx: &StepContext<'_>) -> Result<()> {
        let lightest = self.check_grains(particles)?;
        let (limit, context) = self.limit_for_masses(&lightest)?;
        if ctx.dt > limit {
            return Err(CoreError::TimeStepTooLarge { dt: ctx.dt, limit, context });
        }
        self.check_overlaps(particles, ctx)
    }

    /// ξ is the lower-id particle's displacement relative to the other's: seen from the
    /// other particle it is reversed.
    fn mirror_history(&self, history: &ContactHistory) -> ContactHistory {
        ContactHistory { displacement: -history.displacement, ..*history }
    }

    fn rotate_history(&self, history: &ContactHistory, rotation: Quat) -> ContactHistory {
        ContactHistory { displacement: rotation * history.displacement, ..*history }
    }

    #[inline(always)]
    fn evaluate(&self, pair: &Pair, history: &mut ContactHistory) -> PairResult {
        let c = self.contact(pair, history, self.dt, self.lead);
        let force = c.normal_force + c.tangential_force;
        PairResult { force, torque_i: c.torque_i, torque_j: c.torque_j, energy: c.energy, virial: pair.r.dot(force) }
    }

    /// Eight pairs at a time in the lanes of vector instructions (AVX-512 or AVX2 where the CPU
    /// has them), bitwise as one by one.
    fn evaluate_batch(&self, batch: &PairBatch, histories: &mut [ContactHistory], results: &mut BatchResults) {
        crate::batch::evaluate(self, batch, histories, results);
    }
}
