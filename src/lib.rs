//! # dpdem
//!
//! Coupled Dissipative Particle Dynamics (the fluid) and Discrete Element Method (the grains)
//! simulation, built for the sedimentation of micrometre Al and HDPE powders in ethanol toward
//! functionally graded materials.
//!
//! This facade re-exports the workspace crates:
//!
//! * [`core`] (crate `dpd-core`): particles, box, neighbour channels, the [`ForceField`] and
//!   [`PairKernel`] traits and the DPD fluid;
//! * [`integrator`]: the modified velocity-Verlet scheme, the [`Simulation`] driver, observables;
//! * [`dem`] (crate `dem-contact`): the grains' spring-dashpot contacts with tangential history,
//!   Coulomb friction and torques;
//! * [`coupling`]: the solid-fluid force of the reduced rough-sphere model, its fits, walls for
//!   the fluid;
//! * [`sedimentation`]: the FGM workflow: scenario in physical units, mixing, settling, drying,
//!   gradation of the dried bed;
//! * `testkit` (feature `testkit`): property checks and proptest strategies for force laws,
//!   the ones the built-in kernels are tested with;
//! * [`validation`]: exactly solvable experiments (collisions, rolling, a poured bed) that the
//!   examples print and the tests assert.
//!
//! Writing a force law of your own, choosing its neighbour channel, composing it with the
//! built-in ones, testing it with `testkit` and reading the results: `docs/guide.md` in the
//! repository (its examples run as this crate's doc tests).
//!
//! ```
//! use dpdem::prelude::*;
//!
//! let domain = Domain::periodic_cube(6.0)?;
//! let particles = init::random_fluid(&domain, 3.0, 1.0, 42)?;
//! let fluid = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0)?, 1.0)?)?;
//! let mut sim = Simulation::builder(particles, domain)
//!     .time_step(0.04)
//!     .seed(42)
//!     .force(fluid)
//!     .build()?;
//! sim.run(20)?;
//! assert!(sim.particles().total_momentum().length() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod validation;

pub use coupling;
pub use dem_contact as dem;
pub use dpd_core as core;
pub use integrator;
pub use sedimentation;
#[cfg(feature = "testkit")]
pub use testkit;

pub use dpd_core::{ForceField, PairKernel};
pub use integrator::Simulation;

/// The names most programs need.
pub mod prelude {
    pub use coupling::{FluidWall, Repulsion, SolidFluidKernel};
    pub use dem_contact::{ContactLaw, DemKernel};
    pub use dpd_core::dpd::{DpdKernel, DpdPair};
    pub use dpd_core::{
        init, BalancedForce, Boundary, ChannelSpec, CoreError, Domain, ForceField, ForceSum, Gravity, Neighbor, Pair,
        PairField, PairKernel, PairResult, ParticleInit, Particles, Plane, PlaneWalls, PoiseuilleForce, Reflection,
        Species, SpeciesSet, Vec3, VerletList,
    };
    pub use integrator::{observables, SimError, Simulation};
}

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The code blocks of `docs/guide.md`, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../docs/guide.md")]
pub struct GuideDoctests;
