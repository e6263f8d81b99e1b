//! Deliberately broken force laws: each check of the kit catches the fault it is meant for,
//! with a message that names it, and passes the same law without the fault (so no check is
//! one that cannot fail, and none fails for everything).

use dpd_core::noise::{NoiseDistribution, PairNoise};
use dpd_core::{
    Accumulators, Boundary, Channels, Domain, ForceField, Pair, PairField, PairKernel, PairResult, ParticleView,
    Particles, Quat, Site, Species, StepContext, Vec3,
};
use testkit::field::{self, Evaluation};
use testkit::noise::{noise_statistics, noise_symmetry, NoiseRun};
use testkit::pair::{self as checks};
use testkit::{check_pair, strategy, Claims, PairSpace, Separation, Violation};

/// What is wrong with a [`Law`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    None,
    /// The force scales with particle i's mass: not the same seen from j.
    MassWeighted,
    /// The energy is twice the integral of the force.
    WrongEnergy,
    /// A spin drag on each particle, with no lever arm and no counter-torque.
    TorqueWithoutLever,
    /// A sideways push along a fixed axis.
    Sideways,
    /// The force is not cut at the cutoff.
    Leaks,
    /// The repulsion is not shifted to zero at the cutoff: it jumps there.
    Jumps,
    /// The strength depends on |r_x|: not isotropic.
    Anisotropic,
    /// The strength depends on where the particles are stored.
    StorageDependent,
    /// Negative dissipative and friction coefficients: they feed the relative motion.
    FeedsEnergy,
    /// The tangential friction is not capped at mu |F_n|.
    Uncapped,
    /// The noise is drawn with the ids in order, so i and j draw different numbers.
    AsymmetricNoise,
    /// The noise amplitude lacks the 1 / sqrt(dt).
    NoiseWithoutSqrtDt,
    /// The noise is keyed on the lower id alone: pairs sharing a particle share their noise.
    SharedNoise,
}

/// A DPD-like law with tangential friction: a (1 - r/r_c) repulsion, dissipative and random
/// parts with the weights of DPD, and a friction -zeta v_t on the surface velocity at the
/// midpoint (lever r/2 for both), capped at mu |F_n|, with the torques of its lever arms.
#[derive(Debug, Clone)]
struct Law {
    fault: Fault,
    a: f64,
    gamma: f64,
    kt: f64,
    zeta: f64,
    mu: f64,
    rc: f64,
    noise: PairNoise,
    random_scale: f64,
}

impl Law {
    fn new(fault: Fault) -> Self {
        Self {
            fault,
            a: 25.0,
            gamma: 4.5,
            kt: 1.0,
            zeta: 2.0,
            mu: 0.4,
            rc: 1.0,
            noise: PairNoise::new(0, 0, 0, NoiseDistribution::Uniform),
            random_scale: 0.0,
        }
    }

    /// The same law without noise (k_BT = 0) and friction: conservative and dissipative parts.
    fn quiet(fault: Fault) -> Self {
        Self { kt: 0.0, zeta: 0.0, ..Self::new(fault) }
    }
}

impl PairKernel for Law {
    type History = ();

    fn species_count(&self) -> u16 {
        1
    }

    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(self.rc)
    }

    fn begin_step(&mut self, ctx: &StepContext<'_>) {
        self.noise = PairNoise::new(ctx.seed, 1, ctx.step, NoiseDistribution::Uniform);
        let sigma = (2.0 * self.gamma * self.kt).sqrt();
        self.random_scale = if self.fault == Fault::NoiseWithoutSqrtDt { sigma } else { sigma / ctx.dt.sqrt() };
    }

    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        if pair.dist >= self.rc && self.fault != Fault::Leaks {
            return PairResult::default();
        }
        let e = pair.r / pair.dist;
        let w =
            if self.fault == Fault::Leaks { 1.0 - pair.dist / self.rc } else { (1.0 - pair.dist / self.rc).max(0.0) };
        let mut a = self.a;
        match self.fault {
            Fault::MassWeighted => a *= pair.i.mass,
            Fault::Anisotropic => a *= 1.0 + pair.r.x.abs(),
            Fault::StorageDependent => a *= 1.0 + 1e-3 * (pair.i.index + pair.j.index) as f64,
            _ => {}
        }
        let theta = match self.fault {
            Fault::AsymmetricNoise => self.noise.theta(pair.i.id, pair.j.id.wrapping_add(1)),
            Fault::SharedNoise => {
                let low = pair.i.id.min(pair.j.id);
                self.noise.theta(low, low)
            }
            _ => self.noise.theta(pair.i.id, pair.j.id),
        };
        let sign = if self.fault == Fault::FeedsEnergy { -1.0 } else { 1.0 };
        let (gamma, zeta) = (sign * self.gamma, sign * self.zeta);
        let conservative = if self.fault == Fault::Jumps { a * (w + 0.5) } else { a * w };
        let normal = conservative - gamma * w * w * e.dot(pair.v) + self.random_scale * w * theta;
        // Friction on the surface velocity at the midpoint, levers r/2.
        let lever = 0.5 * pair.dist;
        let surface = pair.v - lever * (pair.i.angular_velocity + pair.j.angular_velocity).cross(e);
        let tangential_velocity = surface - surface.dot(e) * e;
        let mut friction = -zeta * tangential_velocity;
        let cap = self.mu * normal.abs();
        if self.fault != Fault::Uncapped && friction.length() > cap {
            friction *= cap / friction.length();
        }
        let mut force = normal * e + friction;
        if self.fault == Fault::Sideways {
            force += 0.1 * a * w * Vec3::X;
        }
        let lever_torque = -lever * e.cross(friction);
        let (mut torque_i, mut torque_j) = (lever_torque, lever_torque);
        if self.fault == Fault::TorqueWithoutLever {
            torque_i -= 0.3 * pair.i.angular_velocity;
            torque_j -= 0.3 * pair.j.angular_velocity;
        }
        let factor = if self.fault == Fault::WrongEnergy { 1.0 } else { 0.5 };
        let energy = factor * a * self.rc * w * w;
        PairResult { force, torque_i, torque_j, energy, virial: pair.r.dot(force) }
    }
}

fn site(index: usize, id: u32, mass: f64, spin: Vec3) -> Site {
    Site { index, id, species: Species(0), mass, radius: 0.0, angular_velocity: spin }
}

/// A pair inside the cutoff, moving and spinning, with different masses.
fn moving() -> Pair {
    let r = Vec3::new(0.31, -0.22, 0.38);
    Pair {
        r,
        dist: r.length(),
        v: Vec3::new(-0.7, 0.4, 1.1),
        i: site(4, 3, 1.0, Vec3::new(0.5, -1.2, 0.3)),
        j: site(9, 40, 2.5, Vec3::new(-0.8, 0.2, 0.9)),
    }
}

fn at_rest() -> Pair {
    let mut p = moving();
    p.v = Vec3::ZERO;
    p.i.angular_velocity = Vec3::ZERO;
    p.j.angular_velocity = Vec3::ZERO;
    p
}

fn stepped(mut law: Law) -> Law {
    let domain = Domain::periodic_cube(5.0).unwrap();
    law.begin_step(&StepContext::new(12, 0.01, 99, &domain));
    law
}

/// `check` passes the sound law and fails the broken one with a violation of `name` whose
/// detail mentions `says`.
fn caught(check: impl Fn(Fault) -> Result<(), Violation>, fault: Fault, name: &str, says: &str) {
    check(Fault::None).unwrap_or_else(|v| panic!("the sound law must pass: {v}"));
    let v = check(fault).expect_err("the broken law must be caught");
    assert_eq!(v.check, name, "{fault:?} caught by the wrong check: {v}");
    assert!(v.to_string().contains(says), "{fault:?}: the message does not say '{says}': {v}");
}

proptest::proptest! {
    /// No false alarms: the sound law passes every check it claims over random pairs, moving,
    /// spinning, inside and beyond the cutoff, with any masses.
    #[test]
    fn the_sound_law_passes_the_checks_for_any_pair(
        pair in PairSpace::new(1).separation(Separation::Centres(0.001, 1.5)).speed(4.0).spin(3.0).mass(Species(0), 0.5, 5.0).strategy(),
        q in strategy::rotation(),
    ) {
        let law = stepped(Law::new(Fault::None));
        check_pair(&law, &pair, &(), &Claims { friction: Some(law.mu), ..Claims::default() })?;
        checks::rotation_invariance(&law, &pair, &(), q)?;
        check_pair(&stepped(Law::quiet(Fault::None)), &pair, &(), &Claims::central_potential())?;
    }
}

#[test]
fn the_sound_law_passes_every_pair_check() {
    let law = stepped(Law::new(Fault::None));
    let claims = Claims { friction: Some(law.mu), ..Claims::default() };
    check_pair(&law, &moving(), &(), &claims).unwrap();
    check_pair(&stepped(Law::quiet(Fault::None)), &moving(), &(), &Claims::central_potential()).unwrap();
}

#[test]
fn a_force_that_differs_seen_from_j_breaks_the_third_law() {
    caught(
        |f| checks::third_law(&stepped(Law::new(f)), &moving(), &()),
        Fault::MassWeighted,
        "Newton's third law",
        "evaluated from j, the force on i",
    );
}

#[test]
fn an_energy_that_does_not_match_the_force_is_caught_by_the_gradient() {
    caught(|f| checks::potential(&stepped(Law::quiet(f)), &moving(), &()), Fault::WrongEnergy, "F = -dU/dr", "∇U");
}

/// The pair at rest at `dist` from each other along x.
fn at_rest_along_x(dist: f64) -> Pair {
    Pair { r: dist * Vec3::X, dist, ..at_rest() }
}

#[test]
fn the_gradient_check_leaves_out_only_the_shell_its_stencil_straddles() {
    // Found by the property test: 5.3e-7 beyond the cutoff the force and energy are zero, but
    // the difference's inner point lies inside, where U is 2.7e-12; the stencil saw the kink.
    let straddling = at_rest_along_x(1.000_000_534_556_391_8);
    checks::potential(&stepped(Law::quiet(Fault::None)), &straddling, &()).unwrap();
    // Ten steps inside the cutoff the wrong energy is still caught.
    let inside = at_rest_along_x(1.0 - 1e-5);
    let v = checks::potential(&stepped(Law::quiet(Fault::WrongEnergy)), &inside, &()).unwrap_err();
    assert_eq!(v.check, "F = -dU/dr", "{v}");
}

#[test]
fn a_torque_without_a_lever_arm_breaks_angular_momentum() {
    caught(
        |f| checks::angular_momentum(&stepped(Law::new(f)), &moving(), &()),
        Fault::TorqueWithoutLever,
        "angular momentum balance",
        "r × F + T_i + T_j",
    );
}

#[test]
fn a_sideways_force_is_not_central() {
    caught(|f| checks::central(&stepped(Law::quiet(f)), &moving(), &()), Fault::Sideways, "central force", "across r");
}

#[test]
fn a_force_beyond_the_cutoff_or_a_jump_at_it_is_caught() {
    caught(|f| checks::cutoff(&stepped(Law::new(f)), &moving(), &()), Fault::Leaks, "cutoff", "beyond the cutoff");
    caught(|f| checks::cutoff(&stepped(Law::new(f)), &moving(), &()), Fault::Jumps, "cutoff", "does not vanish");
}

#[test]
fn an_anisotropic_law_is_not_rotation_invariant() {
    let turn = Quat::from_axis_angle(Vec3::new(0.0, 0.6, 0.8), 0.9);
    caught(
        |f| checks::rotation_invariance(&stepped(Law::new(f)), &moving(), &(), turn),
        Fault::Anisotropic,
        "rotation invariance",
        "turned",
    );
}

#[test]
fn a_law_reading_storage_indices_is_caught() {
    caught(
        |f| checks::storage_independence(&stepped(Law::new(f)), &moving(), &()),
        Fault::StorageDependent,
        "storage independence",
        "storage indices",
    );
}

#[test]
fn negative_friction_feeds_energy() {
    caught(
        |f| checks::dissipation(&stepped(Law::new(f)), &moving(), &()),
        Fault::FeedsEnergy,
        "non-negative dissipation",
        "power",
    );
}

#[test]
fn uncapped_friction_breaks_the_coulomb_bound() {
    // Slow normal approach, fast sliding: the friction wants more than mu |F_n|.
    let sliding = || {
        let mut p = moving();
        p.r = Vec3::new(0.0, 0.0, 0.9);
        p.dist = 0.9;
        p.v = Vec3::new(3.0, 0.0, 0.0);
        p
    };
    caught(
        |f| checks::coulomb(&stepped(Law::new(f)), &sliding(), &(), 0.4),
        Fault::Uncapped,
        "Coulomb bound",
        "above mu",
    );
}

#[test]
fn noise_drawn_with_the_ids_in_order_is_not_symmetric() {
    let run = NoiseRun { steps: 200, ..NoiseRun::default() };
    caught(
        |f| noise_symmetry(&mut Law::new(f), &at_rest(), &run),
        Fault::AsymmetricNoise,
        "noise symmetry",
        "but the force on j",
    );
    // A deterministic law is not stochastic at all.
    let quiet = noise_symmetry(&mut Law::quiet(Fault::None), &at_rest(), &run).unwrap_err();
    assert!(quiet.detail.contains("no noise"), "{quiet}");
}

#[test]
fn noise_with_the_wrong_amplitude_or_shared_between_pairs_is_caught() {
    let run = NoiseRun::default();
    let w = 1.0 - at_rest().dist;
    let expected = 2.0 * 4.5 * 1.0 * w * w / run.dt;
    let stats = |f| noise_statistics(&mut Law::new(f), &at_rest(), &run, expected);
    caught(stats, Fault::NoiseWithoutSqrtDt, "noise statistics", "variance");
    caught(stats, Fault::SharedNoise, "noise statistics", "between the noise of pair");
}

/// A tangential spring xi accumulated from the sliding velocity, F = -k xi, with lever torques;
/// `mirrors` and `rotates` say whether it declares how xi transforms.
#[derive(Debug, Clone, Copy)]
struct Spring {
    mirrors: bool,
    rotates: bool,
}

impl PairKernel for Spring {
    type History = Vec3;

    fn species_count(&self) -> u16 {
        1
    }

    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(1.0)
    }

    fn mirror_history(&self, xi: &Vec3) -> Vec3 {
        if self.mirrors {
            -*xi
        } else {
            *xi
        }
    }

    fn rotate_history(&self, xi: &Vec3, rotation: Quat) -> Vec3 {
        if self.rotates {
            rotation * *xi
        } else {
            *xi
        }
    }

    fn evaluate(&self, pair: &Pair, xi: &mut Vec3) -> PairResult {
        if pair.dist >= 1.0 {
            *xi = Vec3::ZERO;
            return PairResult::default();
        }
        let e = pair.r / pair.dist;
        let tangential = pair.v - pair.v.dot(e) * e;
        *xi = (*xi - xi.dot(e) * e) + 0.01 * tangential;
        let force = 10.0 * (1.0 - pair.dist) * e - 50.0 * *xi;
        let torque = -0.5 * pair.dist * e.cross(force);
        PairResult {
            force,
            torque_i: torque,
            torque_j: torque,
            energy: 25.0 * xi.length_squared(),
            virial: pair.r.dot(force),
        }
    }
}

#[test]
fn a_history_kept_in_the_wrong_frame_is_caught() {
    let xi = Vec3::new(0.02, 0.01, -0.01);
    let third = |mirrors| checks::third_law(&Spring { mirrors, rotates: true }, &moving(), &xi);
    third(true).unwrap();
    let v = third(false).unwrap_err();
    assert_eq!(v.check, "Newton's third law", "{v}");
    let turn = Quat::from_axis_angle(Vec3::Z, 1.1);
    let rotation = |rotates| checks::rotation_invariance(&Spring { mirrors: true, rotates }, &moving(), &xi, turn);
    rotation(true).unwrap();
    assert_eq!(rotation(false).unwrap_err().check, "rotation invariance");
}

/// A field that applies each pair's force to i only, forgetting the reaction on j.
struct OneSided(Law);

impl ForceField for OneSided {
    fn name(&self) -> &str {
        "one-sided"
    }

    fn channels(&self) -> Vec<dpd_core::ChannelSpec> {
        vec![dpd_core::ChannelSpec::within(dpd_core::SpeciesSet::ALL, 1.0)]
    }

    fn accumulate(
        &mut self,
        ctx: &StepContext<'_>,
        p: &ParticleView<'_>,
        channels: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> dpd_core::Result<()> {
        let Some(list) = channels.get(0) else { return Ok(()) };
        for i in 0..p.len() {
            for slot in list.row(i) {
                let j = list.partners()[slot] as usize;
                let r = ctx.domain.minimum_image(p.positions[i] - p.positions[j]);
                let pair = Pair {
                    r,
                    dist: r.length(),
                    v: p.velocities[i] - p.velocities[j],
                    i: Site::of(p, i),
                    j: Site::of(p, j),
                };
                out.force[i] += self.0.evaluate(&pair, &mut ()).force;
            }
        }
        Ok(())
    }
}

/// A field that ties every particle to the point (2, 2, 2): not a pair force.
struct Tethered;

impl ForceField for Tethered {
    fn name(&self) -> &str {
        "tethered"
    }

    fn accumulate(
        &mut self,
        _: &StepContext<'_>,
        p: &ParticleView<'_>,
        _: Channels<'_>,
        out: &mut Accumulators<'_>,
    ) -> dpd_core::Result<()> {
        for (f, x) in out.force.iter_mut().zip(p.positions) {
            *f -= *x - Vec3::splat(2.0);
        }
        Ok(())
    }
}

fn cluster() -> Particles {
    let mut p = Particles::new(1).unwrap();
    for k in 0..40 {
        let t = k as f64;
        let x = Vec3::new(1.0 + (t * 0.37) % 2.0, 1.0 + (t * 0.61) % 2.0, 1.0 + (t * 0.83) % 2.0);
        p.push(dpd_core::ParticleInit::new(Species(0), x).velocity(Vec3::new((t * 1.3).sin(), (t * 0.7).cos(), 0.1)))
            .unwrap();
    }
    p
}

#[test]
fn a_field_without_reactions_breaks_momentum_balance() {
    // Central (no friction): the point particles of the cluster do not rotate, so torques
    // would be dropped.
    let central = || Law { zeta: 0.0, ..Law::new(Fault::None) };
    let closed = Domain::new(Vec3::ZERO, Vec3::splat(4.0), [Boundary::Closed; 3]).unwrap();
    let at = Evaluation::default();
    field::momentum_balance(&mut PairField::new(central()).unwrap(), &cluster(), &closed, &at).unwrap();
    let v = field::momentum_balance(&mut OneSided(stepped(central())), &cluster(), &closed, &at).unwrap_err();
    assert_eq!(v.check, "momentum balance", "{v}");
    assert!(v.detail.contains("sum to"), "{v}");
}

#[test]
fn a_field_tied_to_a_point_is_not_translation_invariant() {
    let periodic = Domain::periodic_cube(4.0).unwrap();
    let (at, shift) = (Evaluation::default(), Vec3::new(0.7, 1.9, -1.3));
    field::invariance(|| PairField::new(Law::new(Fault::None)), &cluster(), &periodic, &at, shift).unwrap();
    let v = field::invariance(|| Ok(Tethered), &cluster(), &periodic, &at, shift).unwrap_err();
    assert_eq!(v.check, "translation and storage invariance", "{v}");
    assert!(v.detail.contains("translated"), "{v}");
}

/// A repulsion (1 − r) r̂ declared [`PairKernel::CENTRAL`], its strength scaled by
/// 1 + |ω_i + ω_j|² when `reads_spins` (so it breaks the promise), and with the sound law's
/// friction and lever torques when `rubs`.
struct DeclaredCentral {
    reads_spins: bool,
    rubs: bool,
}

impl PairKernel for DeclaredCentral {
    type History = ();
    const CENTRAL: bool = true;

    fn species_count(&self) -> u16 {
        1
    }

    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(1.0)
    }

    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        if pair.dist >= 1.0 {
            return PairResult::default();
        }
        if self.rubs {
            return stepped(Law::new(Fault::None)).evaluate(pair, &mut ());
        }
        let spin = pair.i.angular_velocity + pair.j.angular_velocity;
        let strength = if self.reads_spins { 1.0 + spin.length_squared() } else { 1.0 };
        let force = strength * (1.0 - pair.dist) * pair.r / pair.dist;
        PairResult { force, virial: pair.r.dot(force), ..Default::default() }
    }
}

#[test]
fn a_kernel_declared_central_must_be_central_and_ignore_spins() {
    let check =
        |law: DeclaredCentral| check_pair(&law, &moving(), &(), &Claims { dissipative: false, ..Claims::default() });
    check(DeclaredCentral { reads_spins: false, rubs: false }).unwrap();
    let v = check(DeclaredCentral { reads_spins: true, rubs: false }).unwrap_err();
    assert_eq!(v.check, "spin independence (PairKernel::CENTRAL)", "{v}");
    // Claimed central or not, a kernel declaring CENTRAL is checked for torques.
    let v = check(DeclaredCentral { reads_spins: false, rubs: true }).unwrap_err();
    assert_eq!(v.check, "central force", "{v}");
}

/// A soft repulsion (1 − r) r̂ that keeps its last force as history and declares
/// [`PairKernel::ODD_UNDER_EXCHANGE`]; with `offset` it adds a constant 10⁻¹² to the force,
/// which breaks the exchange by far less than the third-law tolerance.
struct DeclaredOdd {
    offset: bool,
}

impl PairKernel for DeclaredOdd {
    type History = Vec3;
    const ODD_UNDER_EXCHANGE: bool = true;

    fn species_count(&self) -> u16 {
        1
    }

    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(1.0)
    }

    fn mirror_history(&self, history: &Vec3) -> Vec3 {
        -*history
    }

    fn evaluate(&self, pair: &Pair, history: &mut Vec3) -> PairResult {
        if pair.dist >= 1.0 {
            *history = Vec3::ZERO;
            return PairResult::default();
        }
        let push = if self.offset { Vec3::splat(1e-12) } else { Vec3::ZERO };
        let force = (1.0 - pair.dist) * pair.r / pair.dist + push;
        *history = force;
        PairResult { force, virial: pair.r.dot(force), ..Default::default() }
    }
}

#[test]
fn a_kernel_declared_odd_under_exchange_must_be_so_to_the_bit() {
    let claims = Claims { dissipative: false, ..Claims::default() };
    check_pair(&DeclaredOdd { offset: false }, &moving(), &Vec3::ZERO, &claims).unwrap();
    let broken = DeclaredOdd { offset: true };
    // The third law holds to rounding, so only the exact check sees the fault.
    checks::third_law(&broken, &moving(), &Vec3::ZERO).unwrap();
    let v = check_pair(&broken, &moving(), &Vec3::ZERO, &claims).unwrap_err();
    assert_eq!(v.check, "exact exchange (PairKernel::ODD_UNDER_EXCHANGE)", "{v}");
}
