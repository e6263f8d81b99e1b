//! # integrator
//!
//! Time stepping for dpdem: the modified velocity-Verlet scheme of Groot & Warren
//! ([`VelocityVerlet`], λ = 0.5 is plain velocity-Verlet), the [`Simulation`] driver that composes
//! force fields with a neighbour structure, and [`observables`] (kinetic temperature, virial
//! pressure, momentum, radial distribution function, block-averaged error bars).
//!
//! Translation only for now; rotation of grains comes with the DEM contacts.

mod error;
pub mod observables;
mod scheme;
mod simulation;

pub use error::SimError;
pub use scheme::VelocityVerlet;
pub use simulation::{Simulation, SimulationBuilder};
