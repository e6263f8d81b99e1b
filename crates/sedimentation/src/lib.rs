//! # sedimentation
//!
//! The seed paper's workflow for functionally graded materials: Al and HDPE powders settling
//! in ethanol, from physical inputs to the composition profile of the dried sediment.
//!
//! * [`Scenario`]: the inputs in physical units (TOML or Rust), validated field by field;
//! * [`units::Plan`]: the conversion to DPD units (PHYSICS §5.3) and the dimensionless numbers;
//! * [`calibration`]: the fluid-mediated mean force between two grains at rest, measured per
//!   pair of species at the start of a run and cancelled during it (grains would stick
//!   otherwise);
//! * [`mixing`]: stage 1 (grains placed without overlap, fluid outside their exclusion zones);
//! * [`model`]: the force fields of each stage;
//! * [`workflow::run`]: relaxation, stage 2 (coupled DPD-DEM settling), stage 3 (drying, DEM
//!   alone), the gradation, files and checkpoints;
//! * [`gradation`]: exact sphere-slab volumes per layer and the corrected Eq. 22.
//!
//! The main job is `cargo run --release --example sedimentation` in the repository; its presets
//! and the measured results are in `docs/validation.md`.
//!
//! ```no_run
//! let scenario = sedimentation::presets::preset("default").unwrap();
//! let options = sedimentation::RunOptions { out_dir: Some("out".into()), resume: false };
//! let summary = sedimentation::run(&scenario, &options, &mut sedimentation::Quiet).unwrap();
//! println!("bottom-minus-top Al fraction: {:.3}", summary.gradation.strength());
//! ```

pub mod calibration;
pub mod checkpoint;
pub mod error;
pub mod gradation;
pub mod mixing;
pub mod model;
pub mod output;
pub mod presets;
pub mod scenario;
pub mod units;
pub mod workflow;

pub use error::{Result, SedimentationError};
pub use scenario::Scenario;
pub use units::Plan;
pub use workflow::{run, Observer, Progress, Quiet, RunOptions, Summary};
