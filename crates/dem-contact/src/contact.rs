//! The contact law itself, written once over [`Real`] numbers: for one pair (`f64`, through
//! [`crate::DemKernel::contact`]) or, on x86-64 with AVX2 or AVX-512F, for four or eight at once
//! (`F64x4` and `F64x8` of [`crate::lanes`], through the batches of [`crate::batch`]), bitwise
//! the same per pair. Branches of the law are selects of
//! both outcomes; see [`crate::DemKernel`] for the law and [`crate::ContactTiming`] for the
//! normal motion within a step.

use crate::kernel::ContactHistory;
use crate::lanes::{Real, V3};
use crate::law::{ContactLaw, NormalDamping};

/// One species pair's law, flattened for the contact (what [`ContactLaw`] and the two species'
/// roles decide), over lanes; `Coefficients<f64>` is one species pair's entry of the kernel's
/// table, and its default is "no law".
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Coefficients<R: Real> {
    /// Whether the species pair has a law.
    pub(crate) exists: R::Mask,
    /// Whether contacts see species i (j) as immovable: a wall or fixed grains.
    pub(crate) immobile_i: R::Mask,
    pub(crate) immobile_j: R::Mask,
    pub(crate) normal_stiffness: R,
    pub(crate) tangential_stiffness: R,
    pub(crate) friction: R,
    /// 2ζ (`by_restitution`: C_n = 2ζ √(m_eff k_n)), γ_n (`by_rate`: C_n = γ_n m_eff) or C_n
    /// itself (neither).
    pub(crate) damping: R,
    pub(crate) by_restitution: R::Mask,
    pub(crate) by_rate: R::Mask,
    /// Whether C_t is set explicitly (else C_n / 2), and its value.
    pub(crate) explicit_tangential_damping: R::Mask,
    pub(crate) tangential_damping: R,
}

impl Coefficients<f64> {
    /// The coefficients of `law` between species seen as immovable or not.
    pub(crate) fn of(law: Option<&ContactLaw>, immobile_i: bool, immobile_j: bool) -> Self {
        let Some(law) = law else { return Self::default() };
        let (damping, by_restitution, by_rate) = match law.normal_damping {
            // C_n = (2ζ) √(m_eff k_n), as ContactLaw::normal_damping_for computes it.
            NormalDamping::Restitution(_) => (2.0 * law.damping_ratio, true, false),
            NormalDamping::Coefficient(c) => (c, false, false),
            NormalDamping::MassProportional(rate) => (rate, false, true),
        };
        Self {
            exists: true,
            immobile_i,
            immobile_j,
            normal_stiffness: law.normal_stiffness,
            tangential_stiffness: law.tangential_stiffness,
            friction: law.friction,
            damping,
            by_restitution,
            by_rate,
            explicit_tangential_damping: law.tangential_damping.is_some(),
            tangential_damping: law.tangential_damping.unwrap_or(0.0),
        }
    }
}

/// What a contact keeps between steps ([`crate::ContactHistory`]) over lanes.
#[derive(Clone, Copy, Default)]
pub(crate) struct Memory<R: Real> {
    pub(crate) displacement: V3<R>,
    /// Whether the previous approach rate is known (the `Some` of
    /// [`crate::ContactHistory::previous_approach`]).
    pub(crate) has_previous: R::Mask,
    pub(crate) previous_approach: R,
    pub(crate) previous_normal_force: R,
}

/// One pair's geometry, motion and memory (the lower-id particle as i) over lanes.
#[derive(Clone, Copy, Default)]
pub(crate) struct ContactInput<R: Real> {
    /// x_i − x_j and its length.
    pub(crate) r: V3<R>,
    pub(crate) dist: R,
    /// v_i − v_j.
    pub(crate) v: V3<R>,
    pub(crate) radius_i: R,
    pub(crate) radius_j: R,
    pub(crate) mass_i: R,
    pub(crate) mass_j: R,
    pub(crate) spin_i: V3<R>,
    pub(crate) spin_j: V3<R>,
    pub(crate) memory: Memory<R>,
    pub(crate) coefficients: Coefficients<R>,
}

/// What the whole step shares: the kernel's choices and the step's times.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepRule {
    /// [`crate::ContactTiming::WithinStep`].
    pub(crate) within_step: bool,
    /// [`crate::ContactEnd::ClampedForce`].
    pub(crate) clamped: bool,
    /// The lookahead gap (used within the step only).
    pub(crate) lookahead: f64,
    pub(crate) dt: f64,
    /// (1 − λ) Δt.
    pub(crate) lead: f64,
}

/// The contact of one pair over lanes ([`crate::ContactForces`] and the memory it leaves).
#[derive(Clone, Copy)]
pub(crate) struct ContactOutput<R: Real> {
    pub(crate) overlap: R,
    pub(crate) normal: V3<R>,
    pub(crate) normal_force: V3<R>,
    pub(crate) tangential_force: V3<R>,
    pub(crate) sliding: R::Mask,
    pub(crate) torque_i: V3<R>,
    pub(crate) torque_j: V3<R>,
    pub(crate) energy: R,
    pub(crate) memory: Memory<R>,
}

/// The contact law (see [`crate::DemKernel`]): forces, torques, elastic energy and the memory
/// left for the next step.
#[inline(always)]
pub(crate) fn resolve<R: Real>(input: &ContactInput<R>, rule: &StepRule) -> ContactOutput<R> {
    let (zero, half, one) = (R::splat(0.0), R::splat(0.5), R::splat(1.0));
    let k = &input.coefficients;
    let memory = &input.memory;
    let overlap = input.radius_i + input.radius_j - input.dist;
    let reach = R::splat(if rule.within_step { rule.lookahead } else { 0.0 });
    let engaged = k.exists & (overlap + reach).gt(zero) & input.dist.gt(zero);
    let normal = input.r.over(input.dist);
    // A law exists only when at least one side is mobile (see `DemKernel::with_law`).
    let pooled = input.mass_i * input.mass_j / (input.mass_i + input.mass_j);
    let j_immobile = k.immobile_j | input.mass_j.eq(R::splat(f64::INFINITY));
    let m_eff = R::select(j_immobile, input.mass_i, R::select(k.immobile_i, input.mass_j, pooled));
    let k_n = k.normal_stiffness;
    let by_mass = R::select(k.by_rate, k.damping * m_eff, k.damping);
    // The square root only where a lane's damping is set by restitution: it is the costliest
    // operation of the law, and a group's lanes usually share one species pair's law.
    let c_n = if R::any(k.by_restitution) {
        R::select(k.by_restitution, k.damping * (m_eff * k_n).sqrt(), by_mass)
    } else {
        by_mass
    };
    let c_t = R::select(k.explicit_tangential_damping, k.tangential_damping, half * c_n);
    let depth = overlap.max(zero);
    // Both levers end at one point (l_i + l_j = |r|, also before the spheres touch within the
    // step), which keeps angular momentum exact.
    let (lever_i, lever_j) = (input.radius_i - half * overlap, input.radius_j - half * overlap);
    let surface = input.v - (input.spin_i.scale(lever_i) + input.spin_j.scale(lever_j)).cross(normal);
    let approach = -surface.dot(normal);
    let tangential_velocity = surface + normal.scale(approach);
    let clamp = |f: R| if rule.clamped { f.max(zero) } else { f };
    let (mean_overlap, fraction, rate) = if rule.within_step {
        let dynamics = NormalDynamics { k_n, c_n, m_eff, dt: rule.dt, lead: rule.lead };
        dynamics.resolve_within_step(overlap, approach, memory, clamp)
    } else {
        let touching = overlap.gt(zero);
        (R::select(touching, overlap, zero), R::select(touching, one, zero), approach)
    };
    let active = engaged & fraction.ne(zero);
    let normal_magnitude = clamp(k_n * mean_overlap + c_n * rate * fraction);
    // Rotate ξ into the current tangent plane, keeping its length, then advance it over the part
    // of the step in contact.
    let old = memory.displacement;
    let projected = old - normal.scale(old.dot(normal));
    let projected_length = projected.length();
    let turned = projected.scale(old.length() / projected_length);
    let xi = V3::select(projected_length.gt(zero), turned, V3::zero())
        + tangential_velocity.scale(fraction * R::splat(rule.dt));
    let k_t = k.tangential_stiffness;
    let damping = tangential_velocity.scale(c_t * fraction);
    let trial_force = xi.scale(-k_t) - damping;
    let limit = k.friction * normal_magnitude.abs();
    let trial = trial_force.length();
    let sliding = trial.gt(limit);
    let truncated = trial_force.scale(R::select(trial.gt(zero), limit / trial, zero));
    let tangential_force = V3::select(sliding, truncated, trial_force);
    let xi = V3::select(sliding, (-(tangential_force + damping)).over(k_t), xi);
    let lever_cross = normal.cross(tangential_force);
    let energy = half * k_n * depth * depth + half * k_t * xi.length_squared();
    let when_active = |v: V3<R>| V3::select(active, v, V3::zero());
    ContactOutput {
        overlap,
        normal: when_active(normal),
        normal_force: when_active(normal.scale(normal_magnitude)),
        tangential_force: when_active(tangential_force),
        sliding: active & sliding,
        torque_i: when_active(lever_cross.scale(-lever_i)),
        torque_j: when_active(lever_cross.scale(-lever_j)),
        energy: R::select(active, energy, zero),
        memory: Memory {
            displacement: when_active(xi),
            // A pair examined within the step remembers its approach even before it touches.
            has_previous: active | (engaged & R::mask(rule.within_step)),
            previous_approach: R::select(engaged, approach, zero),
            previous_normal_force: R::select(active, normal_magnitude, zero),
        },
    }
}

/// The mean overlap over [−h, h] (counting only the part in contact) and the fraction of the
/// interval in contact, for an overlap `overlap` at the centre changing at `rate`.
#[inline(always)]
fn window_of<R: Real>(overlap: R, rate: R, h: R) -> (R, R) {
    let (zero, half, one) = (R::splat(0.0), R::splat(0.5), R::splat(1.0));
    let (lo, hi) = (overlap - rate.abs() * h, overlap + rate.abs() * h);
    let (apart, through) = (hi.le(zero), lo.ge(zero));
    let fraction = hi / (hi - lo);
    let mean = R::select(apart, zero, R::select(through, overlap, half * hi * fraction));
    (mean, R::select(apart, zero, R::select(through, one, fraction)))
}

/// The normal motion of one contact over a step, for [`crate::ContactTiming::WithinStep`].
struct NormalDynamics<R> {
    k_n: R,
    c_n: R,
    m_eff: R,
    dt: f64,
    /// (1 − λ) Δt: from the velocities handed in to the evaluation instant.
    lead: f64,
}

impl<R: Real> NormalDynamics<R> {
    /// Resolves the normal contact over the step's force interval [−Δt/2, Δt/2] around the
    /// evaluation instant, over which the overlap is extrapolated linearly. Returns the mean
    /// overlap over the interval (counting only the part in contact), the fraction of the
    /// interval in contact, and the approach rate at the instant.
    ///
    /// The rate is estimated as the rate handed in plus the lead times the acceleration the
    /// pair will have: its acceleration at the previous step, from the change of the rate since
    /// then (`memory`: last rate and normal force; all forces, gravity and neighbours included),
    /// corrected for the change of this contact's own force. A resting contact thus feels
    /// exactly k_n δ, and an isolated collision is integrated as if the dashpot saw the
    /// end-of-step velocity. Solved exactly when the whole interval is in contact, else by a few
    /// fixed-point passes.
    #[inline(always)]
    fn resolve_within_step(&self, overlap: R, approach: R, memory: &Memory<R>, clamp: impl Fn(R) -> R) -> (R, R, R) {
        let Self { k_n, c_n, m_eff, dt, lead } = *self;
        let (zero, one) = (R::splat(0.0), R::splat(1.0));
        let h = R::splat(0.5 * dt);
        let known = memory.has_previous & R::mask(dt > 0.0);
        let acceleration = R::select(known, (approach - memory.previous_approach) / R::splat(dt), zero);
        let previous_force = R::select(known, memory.previous_normal_force, zero);
        let relax = h / m_eff;
        let explicit = approach + R::splat(lead) * acceleration;
        // A step far beyond t_c/50 (only with a relaxed step limit): the implicit estimate would
        // not converge, so use the explicit one.
        let explicit_only = (relax * (k_n * h + c_n)).ge(R::splat(0.5));
        let (explicit_mean, explicit_fraction) = window_of(overlap, explicit, h);
        // rate = base − (h / m_eff) F(rate), with F the mean normal force over the interval.
        let base = explicit + relax * previous_force;
        let first = (base - relax * k_n * overlap.max(zero)) / (one + relax * c_n);
        let (mut mean, mut fraction) = window_of(overlap, first, h);
        // The whole interval in contact: the first estimate is exact (unless clamped).
        let whole = fraction.eq(one);
        let force = k_n * overlap + c_n * first;
        let whole_rate = R::select(clamp(force).ne(force), base - relax * clamp(force), first);
        let mut rate = first;
        for _ in 0..4 {
            rate = base - relax * clamp(k_n * mean + c_n * rate * fraction);
            (mean, fraction) = window_of(overlap, rate, h);
        }
        let pick =
            |explicit: R, exact: R, iterated: R| R::select(explicit_only, explicit, R::select(whole, exact, iterated));
        (pick(explicit_mean, overlap, mean), pick(explicit_fraction, one, fraction), pick(explicit, whole_rate, rate))
    }
}

impl From<&ContactHistory> for Memory<f64> {
    #[inline(always)]
    fn from(h: &ContactHistory) -> Self {
        Self {
            displacement: h.displacement.into(),
            has_previous: h.previous_approach.is_some(),
            previous_approach: h.previous_approach.unwrap_or(0.0),
            previous_normal_force: h.previous_normal_force,
        }
    }
}

impl From<Memory<f64>> for ContactHistory {
    #[inline(always)]
    fn from(m: Memory<f64>) -> Self {
        Self {
            displacement: m.displacement.into(),
            previous_approach: m.has_previous.then_some(m.previous_approach),
            previous_normal_force: m.previous_normal_force,
        }
    }
}
