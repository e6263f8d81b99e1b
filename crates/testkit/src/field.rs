//! Whole-system checks of a [`ForceField`]: forces evaluated once on a small configuration with
//! the exact O(N²) neighbour search ([`BruteForce`]).

use dpd_core::{Accumulators, BruteForce, Channels, Domain, ForceField, Neighbor, Particles, StepContext, Vec3};

use crate::violation::Violation;

/// What a field gave one configuration, particle by particle in ascending id order (so
/// configurations stored in different orders compare).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldForces {
    /// The particles' ids, ascending.
    pub ids: Vec<u32>,
    /// Each particle's position (wrapped into the box).
    pub position: Vec<Vec3>,
    /// Force on each particle.
    pub force: Vec<Vec3>,
    /// Torque on each particle (empty when nothing rotates).
    pub torque: Vec<Vec3>,
    /// Potential energy.
    pub energy: f64,
    /// Virial Σ r · F.
    pub virial: f64,
}

/// The step a field is evaluated at: step number, time step and seed (what stochastic and
/// time-step-dependent laws see, and what their checks test against).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Step number.
    pub step: u64,
    /// Time step.
    pub dt: f64,
    /// Master seed.
    pub seed: u64,
}

impl Default for Evaluation {
    /// Step 1, Δt = 0.01, seed 7.
    fn default() -> Self {
        Self { step: 1, dt: 0.01, seed: 7 }
    }
}

/// Evaluates `field` once on `particles` (wrapped into `domain`) at `at`, after the field's own
/// checks ([`ForceField::check`]).
pub fn evaluate(
    field: &mut dyn ForceField,
    particles: &Particles,
    domain: &Domain,
    at: &Evaluation,
) -> Result<FieldForces, dpd_core::CoreError> {
    let mut particles = particles.clone();
    let ctx = StepContext::new(at.step, at.dt, at.seed, domain);
    field.check(&particles, &ctx)?;
    let mut neighbor = BruteForce::new();
    let ids =
        field.channels().into_iter().map(|spec| neighbor.add_channel(spec, domain)).collect::<Result<Vec<_>, _>>()?;
    neighbor.update(&mut particles, domain)?;
    let split = particles.split_for_forces(None, None)?;
    split.force.fill(Vec3::ZERO);
    split.torque.fill(Vec3::ZERO);
    let mut out = Accumulators { force: split.force, torque: split.torque, energy: 0.0, virial: 0.0 };
    field.accumulate(&ctx, &split.view, Channels::new(&neighbor, &ids), &mut out)?;
    let (energy, virial) = (out.energy, out.virial);
    let mut order: Vec<usize> = (0..particles.len()).collect();
    order.sort_by_key(|&k| particles.ids()[k]);
    let ids = order.iter().map(|&k| particles.ids()[k]).collect();
    let position = order.iter().map(|&k| particles.positions()[k]).collect();
    let force = order.iter().map(|&k| particles.forces()[k]).collect();
    let torque = if particles.rotates() { order.iter().map(|&k| particles.torques()[k]).collect() } else { Vec::new() };
    Ok(FieldForces { ids, position, force, torque, energy, virial })
}

fn setup(check: &'static str, e: dpd_core::CoreError) -> Violation {
    Violation::for_system(check, "the configuration handed in", format!("the field could not be evaluated: {e}"))
}

fn describe(particles: &Particles, domain: &Domain) -> String {
    format!("{} particles in the box {} to {}", particles.len(), domain.lo(), domain.hi())
}

/// Momentum balance of a whole system: the forces sum to zero, and, in a box with no periodic
/// axis, so do the torques about the origin, Σ (x × F + T). Use a configuration where every
/// particle interacts.
///
/// ```
/// use dpd_core::dpd::{DpdKernel, DpdPair};
/// use dpd_core::{init, Boundary, Domain, PairField, Vec3};
/// use testkit::field::{momentum_balance, Evaluation};
/// let closed = Domain::new(Vec3::ZERO, Vec3::splat(4.0), [Boundary::Closed; 3]).unwrap();
/// let fluid = init::random_fluid(&closed, 3.0, 1.0, 1).unwrap();
/// let mut dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap();
/// momentum_balance(&mut dpd, &fluid, &closed, &Evaluation::default()).unwrap();
/// ```
pub fn momentum_balance(
    field: &mut dyn ForceField,
    particles: &Particles,
    domain: &Domain,
    at: &Evaluation,
) -> Result<(), Violation> {
    const CHECK: &str = "momentum balance";
    let res = evaluate(field, particles, domain, at).map_err(|e| setup(CHECK, e))?;
    let scale: f64 =
        res.force.iter().map(|f| f.length()).sum::<f64>() + res.torque.iter().map(|t| t.length()).sum::<f64>();
    let total: Vec3 = res.force.iter().sum();
    if total.length() > crate::pair::ROUNDING * scale {
        let detail = format!("the forces sum to {total} (sum of magnitudes {scale})");
        return Err(Violation::for_system(CHECK, describe(particles, domain), detail));
    }
    if (0..3).any(|axis| domain.is_periodic(axis)) {
        return Ok(());
    }
    let lever = res.position.iter().map(|x| x.length()).fold(0.0, f64::max);
    let torque: Vec3 =
        res.position.iter().zip(&res.force).map(|(x, f)| x.cross(*f)).sum::<Vec3>() + res.torque.iter().sum::<Vec3>();
    if torque.length() > crate::pair::ROUNDING * scale * (1.0 + lever) {
        let detail = format!("the torques about the origin sum to {torque}");
        return Err(Violation::for_system(CHECK, describe(particles, domain), detail));
    }
    Ok(())
}

/// Invariance of a whole system: translating every particle by `shift` (wrapped into the
/// periodic box) and storing the particles in reverse order changes no particle's force or
/// torque (beyond rounding) and neither the energy nor the virial. `make_field` builds a fresh
/// field for each evaluation (so contact history does not carry over).
pub fn invariance<F: ForceField>(
    mut make_field: impl FnMut() -> Result<F, dpd_core::CoreError>,
    particles: &Particles,
    domain: &Domain,
    at: &Evaluation,
    shift: Vec3,
) -> Result<(), Violation> {
    const CHECK: &str = "translation and storage invariance";
    let mut run = |config: &Particles| {
        let mut field = make_field()?;
        evaluate(&mut field, config, domain, at)
    };
    let reference = run(particles).map_err(|e| setup(CHECK, e))?;
    let mut shifted = particles.clone();
    for x in shifted.positions_mut() {
        *x += shift;
    }
    shifted.wrap_into(domain).map_err(|e| setup(CHECK, e))?;
    let reverse: Vec<u32> = (0..particles.len() as u32).rev().collect();
    let mut reversed = particles.clone();
    reversed.permute(&reverse);
    let scale: f64 = reference.force.iter().map(|f| f.length()).fold(0.0, f64::max)
        + reference.torque.iter().map(|t| t.length()).fold(0.0, f64::max);
    for (what, config) in [(format!("translated by {shift}"), &shifted), ("stored in reverse".to_string(), &reversed)] {
        let res = run(config).map_err(|e| setup(CHECK, e))?;
        let pairs = reference.force.iter().zip(&res.force).chain(reference.torque.iter().zip(&res.torque));
        for (k, (a, b)) in pairs.enumerate() {
            if (*a - *b).length() > 1e3 * crate::pair::ROUNDING * scale {
                let id = reference.ids[k % reference.ids.len()];
                let detail = format!("particle id {id}: {a} before, {b} {what}");
                return Err(Violation::for_system(CHECK, describe(particles, domain), detail));
            }
        }
        let energy_scale = reference.energy.abs() + reference.virial.abs() + scale;
        if (res.energy - reference.energy).abs() > 1e3 * crate::pair::ROUNDING * energy_scale
            || (res.virial - reference.virial).abs() > 1e3 * crate::pair::ROUNDING * energy_scale
        {
            let detail = format!(
                "energy / virial {} / {} before, {} / {} {what}",
                reference.energy, reference.virial, res.energy, res.virial
            );
            return Err(Violation::for_system(CHECK, describe(particles, domain), detail));
        }
    }
    Ok(())
}
