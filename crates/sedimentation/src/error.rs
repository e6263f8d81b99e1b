//! The errors of the sedimentation workflow.

use dpd_core::error::CoreError;
use integrator::SimError;

/// What can go wrong between reading a scenario and writing the gradation.
#[derive(Debug, thiserror::Error)]
pub enum SedimentationError {
    /// A scenario field has a value outside its allowed range.
    #[error("{field} = {value} is out of range: must be {allowed}")]
    Field {
        /// The field's path in the scenario, e.g. `solid[0].diameter.min`.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A scenario file could not be parsed (unknown field, wrong type, bad TOML).
    #[error("scenario {source_name}: {message}")]
    Parse {
        /// The file (or "string").
        source_name: String,
        /// The parser's message, naming the field.
        message: String,
    },
    /// No preset has this name.
    #[error("unknown preset {name:?}: choose one of {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The presets there are.
        known: String,
    },
    /// The grains could not be placed without overlap.
    #[error(
        "could not place the grains without overlap: reached solid volume fraction {reached:.3} of {target:.3} \
         (max overlap left {overlap:.3e} of the smaller diameter); lower the volume fractions or widen the size range"
    )]
    Placement {
        /// The overlap-free solid fraction reached.
        reached: f64,
        /// The solid fraction asked for.
        target: f64,
        /// The largest overlap left, over the smaller diameter of the pair.
        overlap: f64,
    },
    /// A checkpoint is not one of ours, is of another format version, or is damaged.
    #[error("checkpoint {path}: {problem}")]
    Checkpoint {
        /// The file.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A library error (bad parameter, particle, box).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The simulation failed (blow-up, bad setup).
    #[error(transparent)]
    Simulation(#[from] SimError),
}

impl SedimentationError {
    /// A field error.
    pub fn field(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Self::Field { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }

    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io { path: path.display().to_string(), source }
    }
}

/// Results of the workflow.
pub type Result<T> = std::result::Result<T, SedimentationError>;
