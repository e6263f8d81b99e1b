//! Fixed grains (a frozen base, as LAMMPS `fix freeze`), the mass-proportional damping of
//! LAMMPS `gran/hooke/history`, and the start-up overlap check against a brute-force search.

use dem_contact::spring_dashpot::{collision_time, damping_ratio, sphere_mass};
use dem_contact::{ContactLaw, DemKernel};
use dpd_core::{
    Boundary, CoreError, Domain, ForceField, PairField, ParticleInit, Particles, Species, StepContext, Vec3,
};
use integrator::{SimError, Simulation};
use proptest::prelude::*;

const RADIUS: f64 = 0.5;
const DENSITY: f64 = 1.0;

fn closed_box() -> Domain {
    Domain::new(Vec3::ZERO, Vec3::splat(10.0), [Boundary::Closed; 3]).unwrap()
}

/// A grain moving at `speed` along −z onto a target just below it (fixed or mobile, as `fixed`
/// says), both of radius 0.5, with `law`; returns the simulation after the collision and the
/// target's initial position.
fn head_on(law: ContactLaw, fixed: bool, speed: f64) -> (Simulation, Vec3) {
    let mut kernel = DemKernel::new(2).unwrap().with_grains(Species(0), DENSITY, RADIUS, RADIUS).unwrap();
    kernel = if fixed {
        kernel.with_fixed_grains(Species(1), DENSITY, RADIUS, RADIUS).unwrap()
    } else {
        kernel.with_grains(Species(1), DENSITY, RADIUS, RADIUS).unwrap()
    };
    let kernel = kernel.with_law_for_all(law).unwrap();
    let mass = sphere_mass(RADIUS, DENSITY).unwrap();
    let target = Vec3::new(5.0, 5.0, 4.0);
    let mut p = Particles::new(2).unwrap();
    let base = ParticleInit::new(Species(1), target).radius(RADIUS).mass(mass);
    p.push(if fixed { base.fixed() } else { base }).unwrap();
    p.push(
        ParticleInit::new(Species(0), target + Vec3::new(0.0, 0.0, 1.02))
            .radius(RADIUS)
            .mass(mass)
            .velocity(-speed * Vec3::Z),
    )
    .unwrap();
    let dt = kernel.stable_time_step().unwrap();
    let mut sim = Simulation::builder(p, closed_box())
        .time_step(dt)
        .seed(1)
        .force(PairField::new(kernel).unwrap())
        .build()
        .unwrap();
    // Long enough to close the gap and finish the contact (t_c < 0.01 for these laws).
    sim.run((0.1 / dt) as u64).unwrap();
    (sim, target)
}

fn velocity_of(sim: &Simulation, id: u32) -> Vec3 {
    let p = sim.particles();
    p.velocities()[p.index_of(id).unwrap()]
}

#[test]
fn a_fixed_grain_stays_put_and_returns_the_restitution_of_a_wall() {
    let e = 0.6;
    let (sim, target) = head_on(ContactLaw::new(2.0e5, e, 0.5).unwrap(), true, 1.0);
    let p = sim.particles();
    let base = p.index_of(0).unwrap();
    assert_eq!(p.positions()[base], target, "the fixed grain moved");
    assert_eq!(p.velocities()[base], Vec3::ZERO);
    // m_eff = the mobile grain's mass (as against a wall), so the rebound is e_n of the impact.
    let rebound = velocity_of(&sim, 1).z;
    assert!((rebound / 1.0 - e).abs() < 1e-3 * e, "rebound {rebound}, e_n {e}");
}

#[test]
fn mass_proportional_damping_gives_the_damped_oscillator_restitution() {
    // C_n = γ_n m_eff: ζ = γ_n √m_eff / (2 √k_n), e = exp(−π ζ / √(1 − ζ²)), for a free pair
    // (m_eff = m/2) and against a fixed grain (m_eff = m).
    let (k_n, gamma_n) = (2.0e5, 50.0);
    let mass = sphere_mass(RADIUS, DENSITY).unwrap();
    for (fixed, m_eff) in [(false, 0.5 * mass), (true, mass)] {
        let law = ContactLaw::with_damping_rate(k_n, gamma_n, 0.5).unwrap();
        assert_eq!(law.normal_damping_for(m_eff), gamma_n * m_eff);
        let zeta = gamma_n * m_eff.sqrt() / (2.0 * k_n.sqrt());
        let expected = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        let (sim, _) = head_on(law, fixed, 1.0);
        let relative = velocity_of(&sim, 1).z - velocity_of(&sim, 0).z;
        assert!((relative - expected).abs() < 1e-3 * expected, "fixed {fixed}: e = {relative}, expected {expected}");
        // The same restitution as the law of that damping ratio (the tables of analytic.rs).
        let zeta_of_e = damping_ratio(expected).unwrap();
        assert!((zeta_of_e - zeta).abs() < 1e-9);
        assert!(collision_time(k_n, gamma_n * m_eff, m_eff).unwrap() > 0.0);
    }
}

#[test]
fn fixed_species_and_fixed_particles_must_agree() {
    let mass = sphere_mass(RADIUS, DENSITY).unwrap();
    let law = ContactLaw::new(2.0e5, 0.5, 0.5).unwrap();
    // A fixed species alone gets no law (two fixed grains never touch): the field has no cutoff.
    let alone = DemKernel::new(1).unwrap().with_fixed_grains(Species(0), DENSITY, RADIUS, RADIUS).unwrap();
    assert!(PairField::new(alone.with_law_for_all(law).unwrap()).is_err());
    let kernel = DemKernel::new(2)
        .unwrap()
        .with_fixed_grains(Species(0), DENSITY, RADIUS, RADIUS)
        .unwrap()
        .with_grains(Species(1), DENSITY, RADIUS, RADIUS)
        .unwrap();
    assert!(kernel.clone().with_law(Species(0), Species(0), law).is_err(), "fixed-fixed law accepted");
    let kernel = kernel.with_law_for_all(law).unwrap();
    assert!(kernel.law(Species(0), Species(0)).is_none() && kernel.law(Species(0), Species(1)).is_some());
    for (species, fixed, declared_fixed) in [(0, false, true), (1, true, false)] {
        let mut p = Particles::new(2).unwrap();
        let init = ParticleInit::new(Species(species), Vec3::splat(5.0)).radius(RADIUS).mass(mass);
        p.push(if fixed { init.fixed() } else { init }).unwrap();
        let e = Simulation::builder(p, closed_box())
            .time_step(1e-5)
            .seed(1)
            .force(PairField::new(kernel.clone()).unwrap())
            .build()
            .map(|_| ())
            .unwrap_err();
        assert!(
            matches!(e, SimError::Core(CoreError::FixedGrain { id: 0, declared_fixed: d, .. }) if d == declared_fixed),
            "{e}"
        );
        assert!(e.to_string().contains("ParticleInit::fixed"), "{e}");
    }
}

/// Whether any grain pair overlaps more than `fraction` of the smaller diameter, by brute force.
fn brute_force_overlap(p: &Particles, domain: &Domain, fraction: f64) -> Option<(u32, u32)> {
    let (x, r) = (p.positions(), p.radii());
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if r[i] + r[j] - domain.minimum_image(x[i] - x[j]).length() > fraction * 2.0 * r[i].min(r[j]) {
                return Some((p.ids()[i], p.ids()[j]));
            }
        }
    }
    None
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The grid search finds an overlap exactly when the brute-force search does, in boxes from
    /// smaller than three cells to many cells wide, periodic or closed, and names an
    /// overlapping pair.
    #[test]
    fn the_overlap_check_agrees_with_brute_force(
        edges in prop::array::uniform3(1.5f64..9.0),
        periodic in prop::array::uniform3(any::<bool>()),
        grains in prop::collection::vec((prop::array::uniform3(0.0f64..1.0), 0.2f64..0.7), 2..40),
    ) {
        let lengths = Vec3::from(edges);
        let boundary = periodic.map(|p| if p { Boundary::Periodic } else { Boundary::Closed });
        let domain = Domain::new(Vec3::ZERO, lengths, boundary).unwrap();
        let mut p = Particles::new(1).unwrap();
        for (at, radius) in &grains {
            let x = Vec3::from(*at) * lengths;
            p.push(ParticleInit::new(Species(0), x).radius(*radius).mass(1.0)).unwrap();
        }
        let law = ContactLaw::new(1.0e3, 0.5, 0.5).unwrap();
        let kernel = DemKernel::new(1).unwrap().with_grains(Species(0), 1.0, 0.2, 0.7).unwrap().with_law_for_all(law).unwrap();
        let field = PairField::new(kernel).unwrap();
        let ctx = StepContext::new(0, 1e-6, 1, &domain);
        let expected = brute_force_overlap(&p, &domain, 0.01);
        match field.check(&p, &ctx) {
            Ok(()) => prop_assert!(expected.is_none(), "missed the overlap of {:?}", expected),
            Err(CoreError::InitialOverlap { a, b, .. }) => {
                prop_assert!(expected.is_some(), "reported {a}-{b}, brute force found none");
                let (ia, ib) = (p.index_of(a).unwrap(), p.index_of(b).unwrap());
                let gap = domain.minimum_image(p.positions()[ia] - p.positions()[ib]).length();
                prop_assert!(p.radii()[ia] + p.radii()[ib] - gap > 0.0, "{a}-{b} do not overlap");
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}
