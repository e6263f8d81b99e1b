//! DEM contacts inside full simulations against exact results (PHYSICS §2.1): restitution and
//! contact time of head-on collisions over approach phases, sliding into rolling, the incline,
//! and, over random oblique impacts with spin, energy that never grows and momenta kept.

use dpdem::core::{Boundary, Domain, PairField, ParticleInit, Particles, Plane, PlaneWalls, Species, Vec3};
use dpdem::dem::{ContactEnd, ContactLaw, ContactTiming, DemKernel};
use dpdem::integrator::Simulation;
use dpdem::validation::collision::{sweep, CollisionSetup, PhaseSweep};
use dpdem::validation::rolling::{incline, slide, SphereOnFloor};
use proptest::prelude::*;

const RESTITUTIONS: [f64; 6] = [0.1, 0.3, 0.5, 0.7, 0.9, 0.95];
const PHASES: usize = 16;

/// The three acceptance setups: equal masses, mass ratio 10, sphere-wall.
fn setups(e: f64) -> [CollisionSetup; 3] {
    let equal = CollisionSetup::new(e);
    [equal, CollisionSetup { mass_ratio: 10.0, ..equal }, CollisionSetup { wall: true, ..equal }]
}

fn relative(s: &PhaseSweep) -> (f64, f64, f64) {
    let t = s.restitution_target;
    (s.restitution_mean / t - 1.0, s.restitution_min / t - 1.0, s.restitution_max / t - 1.0)
}

#[test]
fn restitution_over_phases_is_within_one_percent_at_tc_over_50_and_a_quarter_at_tc_over_200() {
    for e in RESTITUTIONS {
        for setup in setups(e) {
            let coarse = sweep(&setup, PHASES).unwrap();
            let fine = sweep(&CollisionSetup { steps_per_contact: 200.0, ..setup }, PHASES).unwrap();
            let (mean, min, max) = relative(&coarse);
            assert!(mean.abs() < 0.01, "{setup:?}: phase mean off by {mean}");
            // Goal beyond LAMMPS: even the worst phase within 1 % at t_c/50.
            assert!(min > -0.01 && max < 0.01, "{setup:?}: phases span {min}..{max}");
            assert!(relative(&fine).0.abs() < 0.0025, "{setup:?}: phase mean at t_c/200 off by {}", relative(&fine).0);
            // The spread shrinks at least linearly with Δt (4x smaller step, >= 4x smaller spread).
            let spread = |s: &PhaseSweep| s.restitution_max - s.restitution_min;
            assert!(
                spread(&fine) <= spread(&coarse) / 4.0 + 1e-12,
                "{setup:?}: spread {} -> {}",
                spread(&coarse),
                spread(&fine)
            );
            let t_err = coarse.contact_time / coarse.contact_time_theory - 1.0;
            assert!(t_err.abs() < 0.01, "{setup:?}: contact time off by {t_err}");
        }
    }
}

#[test]
fn clamped_force_gives_the_exact_clamped_restitution() {
    for e in [0.3, 0.5, 0.9] {
        for setup in setups(e) {
            let setup = CollisionSetup { contact_end: ContactEnd::ClampedForce, ..setup };
            let s = sweep(&setup, PHASES).unwrap();
            assert!(s.restitution_target > e, "clamping raises the restitution");
            assert!(relative(&s).0.abs() < 0.002, "{setup:?}: {s:?}");
            assert!((s.contact_time / s.contact_time_theory - 1.0).abs() < 0.01, "{s:?}");
        }
    }
}

#[test]
fn step_point_contacts_spread_with_the_phase_and_converge_linearly() {
    // Without resolving onset and end in the step (as LAMMPS), single collisions scatter by a
    // few per cent at t_c/50, and the scatter falls about linearly with Δt.
    let setup = CollisionSetup { timing: ContactTiming::StepPoints, ..CollisionSetup::new(0.5) };
    let coarse = sweep(&setup, PHASES).unwrap();
    let fine = sweep(&CollisionSetup { steps_per_contact: 200.0, ..setup }, PHASES).unwrap();
    let spread = |s: &PhaseSweep| s.restitution_max - s.restitution_min;
    assert!(spread(&coarse) > 0.01, "{coarse:?}");
    let ratio = spread(&fine) / spread(&coarse);
    assert!((0.15..0.35).contains(&ratio), "spread ratio {ratio} for a 4x smaller step");
}

#[test]
fn sliding_sphere_ends_rolling_at_five_sevenths() {
    for mu in [0.1, 0.3, 0.6] {
        let o = slide(&SphereOnFloor::new(mu), 1.0).unwrap();
        assert!((o.ratio / (5.0 / 7.0) - 1.0).abs() < 0.01, "mu {mu}: {o:?}");
        assert!((o.slide_time / o.slide_time_theory - 1.0).abs() < 0.02, "mu {mu}: {o:?}");
        assert!((o.energy_loss / (2.0 / 7.0) - 1.0).abs() < 0.01, "mu {mu}: {o:?}");
    }
}

#[test]
fn sphere_on_an_incline_rolls_or_slides_as_theory_says() {
    let setup = SphereOnFloor::new(0.3);
    // tan θ ≤ 7μ/2 = 1.05 up to 46.4°.
    for (degrees, rolls) in [(10.0, true), (30.0, true), (45.0, true), (50.0, false), (60.0, false)] {
        let o = incline(&setup, f64::to_radians(degrees), 200.0).unwrap();
        assert_eq!(o.rolls_theory, rolls);
        assert!((o.acceleration / o.acceleration_theory - 1.0).abs() < 0.02, "{degrees}°: {o:?}");
        if rolls {
            assert!(o.slip_fraction.abs() < 1e-6, "{degrees}°: rolling sphere slips, {o:?}");
        } else {
            assert!(o.slip_fraction > 0.1, "{degrees}°: sliding sphere does not slip, {o:?}");
        }
    }
}

/// Total energy (kinetic + rotational), momentum and angular momentum of the particles.
fn invariants(p: &Particles) -> (f64, Vec3, Vec3) {
    (p.kinetic_energy() + p.rotational_energy(), p.total_momentum(), p.angular_momentum())
}

/// Runs an oblique two-sphere (or sphere-wall) impact with spins until the bodies separate.
#[allow(clippy::too_many_arguments)]
fn impact(
    e: f64,
    mu: f64,
    radii: (f64, f64),
    masses: (f64, f64),
    direction: Vec3,
    offset: Vec3,
    spins: (Vec3, Vec3),
    wall: bool,
) -> ((f64, Vec3, Vec3), (f64, Vec3, Vec3)) {
    let law = ContactLaw::new(1.0e5, e, mu).unwrap();
    let kernel = DemKernel::new(2)
        .unwrap()
        .with_grains(Species(0), 1.0, 1.0, 5.0)
        .unwrap()
        .with_wall(Species(1))
        .unwrap()
        .with_law_for_all(law)
        .unwrap();
    let m_eff = if wall { masses.0 } else { masses.0 * masses.1 / (masses.0 + masses.1) };
    let dt = kernel.collision_time(Species(0), Species(0), m_eff).unwrap() / 100.0;
    let domain = Domain::new(Vec3::ZERO, Vec3::splat(100.0), [Boundary::Closed; 3]).unwrap();
    let mut p = Particles::new(1).unwrap();
    let centre = Vec3::splat(50.0);
    let builder = if wall {
        // Towards the floor along −z with a tangential part (grazing when nearly flat).
        let v = Vec3::new(direction.x, direction.y, -direction.z.abs() - 0.05);
        let start = Vec3::new(50.0, 50.0, radii.0 + 0.001 + 0.01 * v.z.abs());
        p.push(
            ParticleInit::new(Species(0), start).radius(radii.0).mass(masses.0).velocity(v).angular_velocity(spins.0),
        )
        .unwrap();
        let walls = PlaneWalls::new(kernel.clone(), Species(1), vec![Plane::floor(0.0).unwrap()]).unwrap();
        Simulation::builder(p, domain).force(walls)
    } else {
        let sum = radii.0 + radii.1;
        let sep = (offset - offset.dot(direction) * direction).clamp_length_max(0.9 * sum);
        let along = (sum * sum - sep.length_squared()).sqrt() + 0.01;
        let second = centre + along * direction + sep;
        p.push(
            ParticleInit::new(Species(0), centre)
                .radius(radii.0)
                .mass(masses.0)
                .velocity(direction)
                .angular_velocity(spins.0),
        )
        .unwrap();
        p.push(
            ParticleInit::new(Species(0), second)
                .radius(radii.1)
                .mass(masses.1)
                .velocity(-direction)
                .angular_velocity(spins.1),
        )
        .unwrap();
        Simulation::builder(p, domain)
    };
    let mut sim = builder.force(PairField::new(kernel).unwrap()).time_step(dt).seed(0).build().unwrap();
    let before = invariants(sim.particles());
    // Long enough for any of these contacts to begin and end.
    sim.run(2000).unwrap();
    (before, invariants(sim.particles()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Over random oblique impacts with spins, radii and masses, a contact never creates
    /// energy, and between two spheres it keeps momentum and angular momentum.
    #[test]
    fn impacts_dissipate_and_keep_momenta(
        e in 0.1..0.95f64, mu in 0.0..1.2f64,
        radii in (2.0..4.5f64, 2.0..4.5f64), masses in (10.0..500.0f64, 10.0..500.0f64),
        direction in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), offset in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64),
        spins in ((-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)),
        wall in any::<bool>(),
    ) {
        let v = |t: (f64, f64, f64)| Vec3::new(t.0, t.1, t.2);
        let direction = v(direction);
        prop_assume!(direction.length() > 0.2);
        let ((e0, p0, l0), (e1, p1, l1)) =
            impact(e, mu, radii, masses, direction.normalize(), v(offset), (v(spins.0), v(spins.1)), wall);
        prop_assert!(e1 <= e0 * (1.0 + 1e-12), "energy grew from {e0} to {e1}");
        if !wall {
            prop_assert!((p1 - p0).length() <= 1e-10 * (1.0 + p0.length()), "momentum {p0} -> {p1}");
            prop_assert!((l1 - l0).length() <= 1e-9 * (1.0 + l0.length()), "angular momentum {l0} -> {l1}");
        }
    }
}
