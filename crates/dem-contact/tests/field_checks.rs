//! The shared field checks of `testkit` on a packed block of spinning grains: the contact forces
//! sum to zero and, with the torques, so does the net torque about the origin in a closed box;
//! translating the block through a periodic box or storing it in reverse changes nothing.

use dem_contact::{ContactLaw, DemKernel};
use dpd_core::{Boundary, Domain, PairField, ParticleInit, Particles, Species, Vec3};
use testkit::field::{invariance, momentum_balance, Evaluation};

fn kernel() -> DemKernel {
    DemKernel::new(1)
        .unwrap()
        .with_grains(Species(0), 2.7, 1.9, 2.1)
        .unwrap()
        .with_law_for_all(ContactLaw::new(1.0e5, 0.5, 0.4).unwrap())
        .unwrap()
}

/// 27 grains of radius 1.9-2.1 on a cubic lattice of spacing 3.97 (neighbours overlap by up to
/// 0.6 % of a diameter), moving and spinning in every direction.
fn block() -> Particles {
    let mut grains = Particles::new(1).unwrap();
    let wobble = |k: f64| (k * 12.9898).sin() * 43758.5453 % 1.0;
    for n in 0..27 {
        let (a, b, c) = ((n % 3) as f64, ((n / 3) % 3) as f64, (n / 9) as f64);
        let k = n as f64;
        let radius = 1.99 + 0.01 * wobble(k);
        let mass = dem_contact::spring_dashpot::sphere_mass(radius, 2.7).unwrap();
        let init = ParticleInit::new(Species(0), Vec3::new(3.0 + 3.97 * a, 3.0 + 3.97 * b, 3.0 + 3.97 * c))
            .radius(radius)
            .mass(mass)
            .velocity(Vec3::new(wobble(k + 0.1), wobble(k + 0.2), wobble(k + 0.3)))
            .angular_velocity(Vec3::new(wobble(k + 0.4), wobble(k + 0.5), wobble(k + 0.6)));
        grains.push(init).unwrap();
    }
    grains
}

#[test]
fn a_spinning_packed_block_passes_the_field_checks() {
    let at = Evaluation { dt: kernel().stable_time_step().unwrap(), ..Evaluation::default() };
    let closed = Domain::new(Vec3::ZERO, Vec3::splat(15.0), [Boundary::Closed; 3]).unwrap();
    let field = || PairField::new(kernel());
    momentum_balance(&mut field().unwrap(), &block(), &closed, &at).unwrap();
    let periodic = Domain::periodic_cube(15.0).unwrap();
    invariance(field, &block(), &periodic, &at, Vec3::new(6.1, -4.3, 9.7)).unwrap();
    // The block is in contact: the checks compared real forces and torques.
    let res = testkit::field::evaluate(&mut field().unwrap(), &block(), &closed, &at).unwrap();
    assert!(res.force.iter().all(|f| f.length() > 0.0) && res.torque.iter().all(|t| t.length() > 0.0));
}
