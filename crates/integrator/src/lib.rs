//! # integrator
//!
//! Time stepping for dpdem: the modified velocity-Verlet scheme of Groot & Warren
//! ([`VelocityVerlet`], λ = 0.5 is plain velocity-Verlet), the [`Simulation`] driver that composes
//! force fields with a neighbour structure, and [`observables`] (kinetic temperature, virial
//! pressure, momentum, radial distribution function, block-averaged error bars).
//!
//! Grains with a moment of inertia also rotate: torques from the force fields drive their
//! angular velocities with the same half kicks.
//!
//! Writing a force law of your own, choosing its neighbour channel, composing it with the
//! built-in ones and testing it: `docs/guide.md` in the repository.

mod awake;
mod error;
pub mod observables;
mod scheme;
mod simulation;

pub use error::SimError;
pub use scheme::VelocityVerlet;
pub use simulation::{Simulation, SimulationBuilder, Timings};
