//! # coupling
//!
//! The solid-liquid coupling of dpdem: the reduced rough-sphere model of Yang & Yin (Phys.
//! Rev. E 90, 033311, 2014) used by the seed paper (§2.3.1, Eqs. 19-21).
//!
//! * [`fits`]: the cutoff r_cut = 1.249 r_S + 0.369 (Eq. 20) and the minimum repulsion a_min of
//!   Eqs. 19 (in the fluid density) and 21 (in the solid radius), as reconstructed in
//!   `docs/physics.md`;
//! * [`solid_fluid`]: the solid-fluid DPD force with a per-grain cutoff and a strong repulsion;
//! * [`mean_force`]: the opposite of the fluid-mediated (depletion) mean force between grains,
//!   from a measured table, so that grains in the fluid do not stick;
//! * [`wall`]: walls for the fluid at the faces of a closed axis (a mean-field wall force, with
//!   the simulation reflecting particles at the faces).
//!
//! Writing a force law of your own, choosing its neighbour channel, composing it with the
//! built-in ones and testing it: `docs/guide.md` in the repository.
//!
//! The net buoyant weight on solids, the default gravity for sedimentation, is
//! `dpd_core::Gravity::with_buoyancy`.

pub mod fits;
pub mod mean_force;
pub mod solid_fluid;
pub mod wall;

pub use mean_force::{MeanForceCorrection, MeanForceTable};
pub use solid_fluid::{Repulsion, SolidFluidKernel};
pub use wall::FluidWall;
