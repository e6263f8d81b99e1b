//! Small, exactly solvable experiments that validate the force laws inside full simulations.
//! The examples (`collision`, `rolling`, `poured_bed`) print them as JSON; the tests assert them.

pub mod bed;
pub mod collision;
pub mod column;
pub mod rolling;
pub mod stokes;
pub mod viscosity;

/// Why an experiment could not give a result.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A parameter or the setup was rejected.
    #[error(transparent)]
    Core(#[from] dpd_core::CoreError),
    /// The simulation failed.
    #[error(transparent)]
    Simulation(#[from] integrator::SimError),
    /// The event measured did not finish within the steps allowed.
    #[error("the {what} did not finish within {steps} steps")]
    Unfinished {
        /// What was measured.
        what: &'static str,
        /// Steps run.
        steps: u64,
    },
}
