//! Errors of the integrator.

use dpd_core::{CoreError, Vec3};

/// Errors raised while building or running a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// An error from dpd-core (bad parameter, particle, box, channel).
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A required builder setting was not given.
    #[error("{setting} is required: call SimulationBuilder::{setting}(...)")]
    Missing {
        /// The builder method to call.
        setting: &'static str,
    },
    /// The run blew up: a particle's state became NaN or infinite.
    #[error("blow-up at step {step}: particle id {id} has non-finite {quantity} {value}; reduce the time step or check the forces")]
    BlowUp {
        /// The step at which it was detected.
        step: u64,
        /// Stable id of the first offending particle.
        id: u32,
        /// "position" or "velocity".
        quantity: &'static str,
        /// The offending value.
        value: Vec3,
    },
}
