//! # dpd-core
//!
//! The shared vocabulary of [dpdem](https://docs.rs/dpdem) and its DPD fluid:
//!
//! * [`Particles`]: structure-of-arrays storage with stable ids, species, mass and radius;
//! * [`Domain`]: the box, a [`Boundary`] kind per axis, minimum image;
//! * [`neighbor`]: the [`Neighbor`] trait with channels, linked-cell Verlet lists and a
//!   brute-force reference;
//! * [`ForceField`], [`PairKernel`] and the generic [`PairField`] adapter (Newton's third law,
//!   rayon, deterministic accumulation), and [`ForceSum`] to compose fields; [`batch`]: pairs
//!   in structure-of-arrays form for kernels that evaluate several at once;
//! * [`history`]: per-contact kernel state keyed by stable ids (DEM tangential springs);
//! * [`wall`]: plane walls acting through any pair kernel, and [`body`]: gravity;
//! * [`dpd`]: the DPD kernel with its parameter helpers, and [`noise`]: counter-based pair noise;
//! * [`init`]: random initial configurations.
//!
//! Units are DPD reduced units: fluid particle mass 1, fluid cutoff r_c = 1, energy k_BT.
//! See `docs/architecture.md` and `docs/physics.md` in the repository.
//!
//! Writing a force law of your own, choosing its neighbour channel, composing it with the
//! built-in ones and testing it: `docs/guide.md` in the repository.

pub mod batch;
pub mod body;
pub mod domain;
pub mod dpd;
pub mod error;
pub mod force;
pub mod history;
pub mod init;
mod lanes;
pub mod neighbor;
pub mod noise;
pub mod pair;
pub mod particles;
mod phase;
mod reach_filter;
mod species_scan;
mod sweep;
pub mod wall;

/// The library's vector type (re-exported so a math-library change does not ripple to users).
pub use glam::DVec3 as Vec3;

/// The library's rotation type (a unit quaternion, double precision).
pub use glam::DQuat as Quat;

pub use batch::{BatchResults, PairBatch, BATCH_CAPACITY};
pub use body::{BalancedForce, Gravity, PoiseuilleForce};
pub use domain::{Boundary, Domain, Reflection};
pub use error::{CoreError, Result};
pub use force::{Accumulators, Channels, ForceField, ForceSum, StepContext, TimeStepLimit};
pub use history::HistoryEntry;
pub use neighbor::{
    BruteForce, ChannelId, ChannelSpec, Groups, LargestDisplacements, Neighbor, PairList, SpeciesSet, VerletList,
};
pub use pair::{evaluate_one_by_one, evaluate_oriented, Pair, PairField, PairKernel, PairResult, RadiusCutoff, Site};
pub use particles::{ForceSplit, MotionReport, ParticleInit, ParticleView, Particles, RotationArrays, Species};
pub use wall::{Plane, PlaneWalls};
