//! # testkit
//!
//! Property checks for force laws written against [`dpd_core::PairKernel`], and the
//! [proptest](https://docs.rs/proptest) strategies that feed them. The built-in DPD, DEM and
//! solid-fluid kernels are tested with exactly these checks; a downstream crate reaches them as
//! `dpdem::testkit` (feature `testkit` of `dpdem`).
//!
//! * [`strategy`]: vectors, rotations, and [`PairSpace`], random pair geometries with species,
//!   radii, masses, velocities and spins;
//! * [`pair`]: one call per property of one pair: Newton's third law, angular momentum,
//!   central force, zero beyond the cutoff (and vanishing at it), F = −∇U, rotation invariance,
//!   independence of storage order, non-negative dissipation, the Coulomb bound; and
//!   [`check_pair`], which runs every check a law [`Claims`];
//! * [`noise`]: symmetry, variance and independence of a stochastic kernel's random force;
//! * [`field`]: whole-system checks of a [`dpd_core::ForceField`]: total momentum and
//!   angular momentum, invariance under translation and re-ordering.
//!
//! Every check returns `Result<(), Violation>`; [`Violation`] is a `std::error::Error`, so
//! `?` works inside `proptest!` bodies and the message says which property failed, by how
//! much, and for which pair.
//!
//! ```
//! use dpd_core::{Pair, PairKernel, PairResult, Species};
//! use proptest::prelude::*;
//! use testkit::{check_pair, Claims, PairSpace, Separation};
//!
//! /// A soft repulsion U = k/2 (r_c − r)², F = k (r_c − r) e.
//! struct Soft { k: f64, rc: f64 }
//!
//! impl PairKernel for Soft {
//!     type History = ();
//!     fn species_count(&self) -> u16 { 1 }
//!     fn cutoff(&self, _: Species, _: Species) -> Option<f64> { Some(self.rc) }
//!     fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
//!         if pair.dist >= self.rc {
//!             return PairResult::default();
//!         }
//!         let overlap = self.rc - pair.dist;
//!         let force = self.k * overlap * pair.r / pair.dist;
//!         PairResult { force, energy: 0.5 * self.k * overlap * overlap,
//!                      virial: pair.r.dot(force), ..Default::default() }
//!     }
//! }
//!
//! let space = PairSpace::new(1).separation(Separation::Centres(0.01, 1.2));
//! proptest!(|(pair in space.strategy())| {
//!     check_pair(&Soft { k: 50.0, rc: 1.0 }, &pair, &(), &Claims::central_potential())?;
//! });
//! ```
//!
//! The guide, `docs/guide.md` in the repository, walks through writing and testing a law.

pub mod field;
pub mod noise;
pub mod pair;
pub mod strategy;
mod violation;

pub use pair::{check_pair, Claims};
pub use strategy::{PairSpace, Separation};
pub use violation::Violation;
