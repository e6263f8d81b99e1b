//! r-RESPA multiple time stepping (`SimulationBuilder::inner_force`): its inner loop is exactly
//! velocity-Verlet at the inner step, and it integrates a stiff force at an outer step that
//! plain velocity-Verlet cannot take.

use dpd_core::dpd::{DpdKernel, DpdPair};
use dpd_core::{init, Boundary, Domain, PairField, ParticleInit, Particles, Reflection, Species, Vec3};
use integrator::{SimError, Simulation};

mod common;
use common::Spring;

fn fluid_field() -> PairField<DpdKernel> {
    PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap()).unwrap()
}

#[test]
fn the_inner_loop_alone_is_velocity_verlet_at_the_inner_step_bit_for_bit() {
    // With no outer field, n inner steps of Δt / n are n plain steps of Δt / n: the same kicks,
    // drifts, neighbour updates and noise keys (inner step k of step s counts as s · n + k).
    let domain = Domain::periodic_cube(5.0).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 7).unwrap();
    let (dt, n) = (0.04, 4u32);
    let mut respa = Simulation::builder(fluid.clone(), domain.clone())
        .time_step(dt)
        .seed(3)
        .inner_steps(n)
        .inner_force(fluid_field())
        .build()
        .unwrap();
    let mut plain =
        Simulation::builder(fluid, domain).time_step(dt / n as f64).seed(3).force(fluid_field()).build().unwrap();
    respa.run(25).unwrap();
    plain.run(25 * n as u64).unwrap();
    assert_eq!(respa.particles().state_hash(), plain.particles().state_hash());
    assert!(respa.time() > 0.99 && (respa.time() - plain.time()).abs() < 1e-12);
    assert_eq!(respa.potential_energy(), plain.potential_energy());
    assert_eq!(respa.field_step::<PairField<DpdKernel>>(), Some(25 * n as u64));
    assert_eq!(plain.field_step::<PairField<DpdKernel>>(), Some(25 * n as u64));
}

#[test]
fn a_run_gives_the_same_bits_as_its_steps_one_by_one() {
    // Within `run`, a step's closing outer half kick and the next step's opening one are one
    // pass, which zeroes the outer forces as it reads them: the same arithmetic as `advance`
    // step by step, here through neighbour re-sorts and reflections at closed faces.
    let domain =
        Domain::new(Vec3::ZERO, Vec3::splat(5.0), [Boundary::Periodic, Boundary::Periodic, Boundary::Closed]).unwrap();
    let fluid = init::random_fluid(&domain, 3.0, 1.0, 11).unwrap();
    let soft = || PairField::new(DpdKernel::fluid(DpdPair::new(5.0, 1.0, 1.0).unwrap(), 1.0).unwrap()).unwrap();
    let build = || {
        Simulation::builder(fluid.clone(), domain.clone())
            .time_step(0.04)
            .seed(5)
            .reflect_at_closed_faces(Reflection::BounceBack)
            .force(fluid_field())
            .inner_force(soft())
            .inner_steps(3)
            .build()
            .unwrap()
    };
    let (mut together, mut one_by_one) = (build(), build());
    together.run(40).unwrap();
    for _ in 0..40 {
        one_by_one.advance().unwrap();
    }
    assert_eq!(together.particles().state_hash(), one_by_one.particles().state_hash());
    assert_eq!(together.potential_energy(), one_by_one.potential_energy());
    assert!(together.reflections() > 0 && together.neighbor().rebuild_count() > 2);
    assert_eq!(together.reflections(), one_by_one.reflections());
}

/// Two unit masses at unit separation, at rest, joined by a soft spring (k = 1) and a stiff one
/// (k = 100), each given to `field_of` (outer or inner).
fn two_springs(dt: f64, inner_steps: Option<u32>) -> Simulation {
    let mut p = Particles::new(1).unwrap();
    p.push(ParticleInit::new(Species(0), Vec3::new(5.0, 5.0, 5.0))).unwrap();
    p.push(ParticleInit::new(Species(0), Vec3::new(6.0, 5.0, 5.0))).unwrap();
    let b = Simulation::builder(p, Domain::periodic_cube(10.0).unwrap()).time_step(dt).seed(0);
    let (soft, stiff) = (PairField::new(Spring { k: 1.0 }).unwrap(), PairField::new(Spring { k: 100.0 }).unwrap());
    let b = match inner_steps {
        Some(n) => b.force(soft).inner_force(stiff).inner_steps(n),
        None => b.force(soft).force(stiff),
    };
    b.build().unwrap()
}

/// Largest |E − E₀| / E₀ over `time` of the two-spring pair, or the blow-up.
fn energy_error(sim: &mut Simulation, time: f64) -> Result<f64, SimError> {
    let e0 = 0.5 * 101.0;
    let steps = (time / sim.scheme().dt()).round() as u64;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        sim.advance()?;
        let e = sim.particles().kinetic_energy() + sim.potential_energy();
        worst = worst.max((e - e0).abs() / e0);
    }
    Ok(worst)
}

#[test]
fn a_stiff_inner_force_is_integrated_at_an_outer_step_plain_verlet_cannot_take() {
    // Relative motion: reduced mass 1/2, ω = √(2 · 101) = 14.2, so velocity-Verlet needs
    // Δt < 2/ω = 0.141. At Δt = 0.15 it blows up. With the stiff spring on 10 inner steps the
    // energy error is that of Δt = 0.015 ((ω Δt)² / 4 ≈ 1.1 %) plus the soft spring's kicks
    // every 0.15 (about 1.3 % more, the same at 20 or 40 inner steps), and it stays bounded.
    let plain = energy_error(&mut two_springs(0.15, None), 20.0);
    assert!(plain.as_ref().map_or(true, |&e| e > 1.0), "plain velocity-Verlet at Δt = 0.15: {plain:?}");
    let fine = energy_error(&mut two_springs(0.015, None), 20.0).unwrap();
    assert!(fine < 0.015, "plain at Δt = 0.015: {fine}");
    let respa = energy_error(&mut two_springs(0.15, Some(10)), 20.0).unwrap();
    assert!(respa < 0.04, "r-RESPA energy error {respa} (plain at the inner step: {fine})");
    let longer = energy_error(&mut two_springs(0.15, Some(10)), 200.0).unwrap();
    assert!(longer < 1.2 * respa, "r-RESPA energy error over 200 time units {longer} against {respa} over 20: a drift");
}

#[test]
fn outer_and_inner_fields_follow_the_fine_trajectory() {
    // The separation after 2 time units (4.5 periods of the stiff spring): r-RESPA at Δt = 0.05
    // with 10 inner steps against plain velocity-Verlet at 0.005 and at 0.0005 (the reference).
    let separation = |sim: &Simulation| {
        let p = sim.particles();
        (p.positions()[p.index_of(1).unwrap()] - p.positions()[p.index_of(0).unwrap()]).x
    };
    let run = |mut sim: Simulation| {
        let steps = (2.0 / sim.scheme().dt()).round() as u64;
        sim.run(steps).unwrap();
        separation(&sim)
    };
    let reference = run(two_springs(0.0005, None));
    let respa = run(two_springs(0.05, Some(10)));
    let plain_inner = run(two_springs(0.005, None));
    let plain_outer = run(two_springs(0.05, None));
    // Velocity-Verlet's phase error grows as Δt²: 0.005 is close, 0.05 far off.
    assert!((plain_inner - reference).abs() < 0.002, "{plain_inner} vs {reference}");
    assert!((plain_outer - reference).abs() > 0.2, "{plain_outer} vs {reference}");
    // r-RESPA follows plain velocity-Verlet at its inner step (they differ by 1e-5 here).
    assert!((respa - plain_inner).abs() < 1e-3, "r-RESPA {respa} vs plain at 0.005 {plain_inner}");
}

#[test]
fn bad_settings_get_typed_errors() {
    let p = || {
        let mut p = Particles::new(1).unwrap();
        p.push(ParticleInit::new(Species(0), Vec3::splat(1.0))).unwrap();
        p
    };
    let domain = Domain::periodic_cube(5.0).unwrap();
    let spring = || PairField::new(Spring { k: 1.0 }).unwrap();
    let builder = || Simulation::builder(p(), domain.clone()).time_step(0.01).seed(1);
    let zero = builder().inner_force(spring()).inner_steps(0).build();
    assert!(matches!(zero, Err(SimError::Core(dpd_core::CoreError::OutOfRange { field: "inner_steps", .. }))));
    let lambda = builder().inner_force(spring()).inner_steps(2).lambda(0.65).build();
    assert!(matches!(lambda, Err(SimError::Core(dpd_core::CoreError::OutOfRange { field: "lambda", .. }))));
    // Without inner fields the count changes nothing.
    let sim = builder().force(spring()).inner_steps(3).build().unwrap();
    assert_eq!(sim.inner_steps(), 1);
}
