//! # sedimentation
//!
//! The seed paper's workflow for functionally graded materials (Al and HDPE powders settling
//! in ethanol). This crate is reserved and holds no code yet; it will hold:
//!
//! * scenarios in physical units (TOML), converted to DPD units in one place;
//! * stage 1 (mixing: random placement of grains, fluid filling the rest, relaxation),
//!   stage 2 (coupled DPD-DEM settling under gravity), stage 3 (drying: DEM packing alone);
//! * the gradation of the dried bed in layers, from exact sphere-cap volumes, written as CSV,
//!   SVG and JSON, with LAMMPS-format trajectories.
