//! # dem-contact
//!
//! The solid grains' contact mechanics of dpdem (seed §2.2, Eqs. 11-18, with the corrections of
//! `docs/physics.md`):
//!
//! * [`DemKernel`]: the linear spring-dashpot law as a [`dpd_core::PairKernel`], with the
//!   tangential spring ξ kept per contact ([`ContactHistory`], keyed by the stable ids through
//!   [`dpd_core::history`]), Coulomb truncation, torques from each sphere's own lever arm, and the
//!   choice of what ends a contact ([`ContactEnd`]). Run it between grains with
//!   [`dpd_core::PairField`] and against plane walls with [`dpd_core::PlaneWalls`]: one law.
//! * [`ContactLaw`]: one species pair's parameters (k_n, e_n or C_n, μ, k_t = 2/7 k_n and
//!   C_t = C_n/2 by default).
//! * [`spring_dashpot`]: the parameters from physical choices: C_n from a restitution
//!   (corrected Eq. 15), the collision time (corrected Eq. 18), the restitution a force clamped at
//!   zero really gives, and the stable time step t_c / 50.
//!
//! Writing a force law of your own, choosing its neighbour channel, composing it with the
//! built-in ones and testing it: `docs/guide.md` in the repository.
//!
//! ```
//! use dem_contact::{ContactLaw, DemKernel};
//! use dpd_core::{Boundary, Domain, ParticleInit, Particles, PairField, Plane, PlaneWalls, Species, Vec3};
//! use integrator::Simulation;
//!
//! // One sphere (R = 2, density 2.7) dropped onto a floor.
//! let law = ContactLaw::new(1.0e5, 0.5, 0.3).unwrap();
//! let kernel = DemKernel::new(2).unwrap()
//!     .with_grains(Species(0), 2.7, 2.0, 2.0).unwrap()
//!     .with_wall(Species(1)).unwrap()
//!     .with_law_for_all(law).unwrap();
//! let mass = dem_contact::spring_dashpot::sphere_mass(2.0, 2.7).unwrap();
//! let mut grains = Particles::new(1).unwrap();
//! grains.push(ParticleInit::new(Species(0), Vec3::new(5.0, 5.0, 3.0)).radius(2.0).mass(mass)
//!     .velocity(Vec3::new(0.0, 0.0, -1.0))).unwrap();
//! let domain = Domain::new(Vec3::ZERO, Vec3::splat(10.0), [Boundary::Closed; 3]).unwrap();
//! let walls = PlaneWalls::new(kernel.clone(), Species(1), vec![Plane::floor(0.0).unwrap()]).unwrap();
//! let dt = kernel.stable_time_step().unwrap();
//! let mut sim = Simulation::builder(grains, domain).time_step(dt).seed(1)
//!     .force(PairField::new(kernel).unwrap()).force(walls).build().unwrap();
//! sim.run(2000).unwrap();
//! // It bounced: moving up at e_n = 0.5 times its impact speed (within the step's error).
//! let vz = sim.particles().velocities()[0].z;
//! assert!((vz - 0.5).abs() < 0.02, "{vz}");
//! ```

mod batch;
mod contact;
pub mod kernel;
mod lanes;
pub mod law;
pub mod spring_dashpot;

pub use kernel::{ContactEnd, ContactForces, ContactHistory, ContactTiming, DemKernel, LaneWidth};
pub use law::{ContactLaw, NormalDamping};
