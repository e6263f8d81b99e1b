//! Contact history (the tangential spring) is kept by stable ids: it survives neighbour-list
//! rebuilds and re-sorting, is dropped when a contact ends, and restores a run exactly.

use dpdem::core::{
    Boundary, BruteForce, Domain, Gravity, Neighbor, PairField, ParticleInit, Particles, Species, SpeciesSet, Vec3,
    VerletList,
};
use dpdem::dem::{ContactLaw, DemKernel};
use dpdem::integrator::Simulation;

type DemField = PairField<DemKernel>;

const ANGLE: f64 = 0.35; // rad from the top of the base sphere; tan 0.35 = 0.37 < μ = 0.5
const STEPS: u64 = 3000;

/// A non-rotating sphere (it can only slide) resting on a far heavier one, off its top, held by
/// static friction alone; plus a few spectators so re-sorting shuffles storage.
fn perched(neighbor: impl Neighbor + 'static, start_step: u64, particles: Option<Particles>) -> Simulation {
    let law = ContactLaw::new(1.0e5, 0.3, 0.5).unwrap();
    let kernel = DemKernel::new(2)
        .unwrap()
        .with_grains(Species(0), 1.0, 2.0, 4.5)
        .unwrap()
        .with_grains(Species(1), 1.0e6, 2.0, 4.5)
        .unwrap()
        .with_law_for_all(law)
        .unwrap();
    let particles = particles.unwrap_or_else(|| {
        let mut p = Particles::new(2).unwrap();
        let base = Vec3::new(30.0, 30.0, 10.0);
        let (r_top, r_base, m) = (2.0, 4.5, 30.0);
        let normal = Vec3::new(ANGLE.sin(), 0.0, ANGLE.cos());
        // Start at the static overlap under the normal load m g cos θ (g = 1).
        let dist = r_top + r_base - m * ANGLE.cos() / 1.0e5;
        p.push(ParticleInit::new(Species(0), base + dist * normal).radius(r_top).mass(m).inertia(0.0)).unwrap();
        p.push(ParticleInit::new(Species(1), base).radius(r_base).mass(1.0e12).inertia(0.0)).unwrap();
        for k in 0..6 {
            let x = Vec3::new(5.0 + 8.0 * k as f64, 52.0, 40.0);
            p.push(ParticleInit::new(Species(0), x).radius(2.0).mass(m).velocity(Vec3::X * 0.01)).unwrap();
        }
        p
    });
    let domain = Domain::new(Vec3::ZERO, Vec3::splat(60.0), [Boundary::Closed; 3]).unwrap();
    let dt = 8.0e-4;
    Simulation::builder(particles, domain)
        .time_step(dt)
        .seed(0)
        .start_step(start_step)
        .neighbor(neighbor)
        .force(PairField::new(kernel).unwrap())
        .force(Gravity::new(-Vec3::Z, SpeciesSet::of(&[Species(0)])).unwrap())
        .build()
        .unwrap()
}

fn position(sim: &Simulation, id: u32) -> Vec3 {
    sim.particles().positions()[sim.particles().index_of(id).unwrap()]
}

#[test]
fn history_survives_rebuilds_and_resorting() {
    let mut rebuilt_every_step = perched(VerletList::new(0.0).unwrap(), 0, None);
    let mut brute = perched(BruteForce::new(), 0, None);
    let mut rarely_rebuilt = perched(VerletList::new(3.0).unwrap(), 0, None);
    let start = position(&rarely_rebuilt, 0);
    for sim in [&mut rebuilt_every_step, &mut brute, &mut rarely_rebuilt] {
        sim.run(STEPS).unwrap();
    }
    assert!(rebuilt_every_step.neighbor().rebuild_count() > STEPS);
    assert!(rarely_rebuilt.neighbor().rebuild_count() < 10);
    let reference = position(&rarely_rebuilt, 0);
    for sim in [&rebuilt_every_step, &brute] {
        let d = (position(sim, 0) - reference).length();
        assert!(d < 1e-9, "perched sphere differs by {d} between neighbour structures");
    }
    // Static friction held it: it moved only by the spring's stretch, μ-limited, not slid off.
    let moved = (reference - start).length();
    assert!(moved < 1e-3, "perched sphere slid by {moved}");
    let (_, contacts) = rarely_rebuilt.field::<DemField>().unwrap().history();
    assert_eq!(contacts.len(), 1, "one contact: {contacts:?}");
    assert_eq!((contacts[0].low, contacts[0].high), (0, 1));
    assert!(contacts[0].state.displacement.length() > 0.0);
}

#[test]
fn restored_history_continues_the_run() {
    let mut straight = perched(VerletList::new(0.5).unwrap(), 0, None);
    straight.run(2 * STEPS).unwrap();

    let mut first = perched(VerletList::new(0.5).unwrap(), 0, None);
    first.run(STEPS).unwrap();
    let (step, contacts) = first.field::<DemField>().unwrap().history();
    assert_eq!(step, Some(STEPS));
    // Through a checkpoint file's text and back.
    let saved = serde_json::to_string(&contacts).unwrap();
    let contacts: Vec<dpdem::core::HistoryEntry<dpdem::dem::ContactHistory>> = serde_json::from_str(&saved).unwrap();
    let resume = |restore: bool| {
        let mut sim = perched(VerletList::new(0.5).unwrap(), STEPS, Some(first.particles().clone()));
        if restore {
            sim.field_mut::<DemField>().unwrap().restore_history(STEPS, &contacts);
        }
        sim.run(STEPS).unwrap();
        sim
    };
    let restored = resume(true);
    let d = (position(&restored, 0) - position(&straight, 0)).length();
    assert!(d < 1e-9, "restored run differs by {d}");
    // Without its history the spring starts from zero and the sphere slips: the test can tell.
    let forgotten = resume(false);
    let d = (position(&forgotten, 0) - position(&straight, 0)).length();
    assert!(d > 1e-6, "losing the history changed nothing ({d})");
}

#[test]
fn history_is_dropped_when_the_contact_ends() {
    let law = ContactLaw::new(1.0e5, 0.5, 0.4).unwrap();
    let kernel =
        DemKernel::new(1).unwrap().with_grains(Species(0), 1.0, 2.0, 2.0).unwrap().with_law_for_all(law).unwrap();
    let mut p = Particles::new(1).unwrap();
    let c = Vec3::splat(20.0);
    let m = dpdem::dem::spring_dashpot::sphere_mass(2.0, 1.0).unwrap();
    // An oblique approach so that the tangential spring is loaded during the contact.
    p.push(ParticleInit::new(Species(0), c).radius(2.0).mass(m).velocity(Vec3::new(0.5, 0.2, 0.0))).unwrap();
    p.push(ParticleInit::new(Species(0), c + Vec3::new(4.05, 1.0, 0.0)).radius(2.0).mass(m)).unwrap();
    let domain = Domain::new(Vec3::ZERO, Vec3::splat(40.0), [Boundary::Closed; 3]).unwrap();
    let dt = kernel.stable_time_step().unwrap();
    let mut sim =
        Simulation::builder(p, domain).time_step(dt).seed(0).force(PairField::new(kernel).unwrap()).build().unwrap();
    let mut seen = false;
    for _ in 0..2000 {
        sim.advance().unwrap();
        let (_, contacts) = sim.field::<DemField>().unwrap().history();
        seen |= contacts.iter().any(|c| c.state.displacement.length() > 0.0);
    }
    assert!(seen, "the contact never loaded its tangential spring");
    // Two steps after the last evaluation the committed history holds no contact.
    let (_, contacts) = sim.field::<DemField>().unwrap().history();
    assert!(contacts.is_empty(), "{contacts:?}");
}
