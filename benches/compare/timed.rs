//! The timed run the comparison drivers share.

use std::time::Instant;

use dpdem::prelude::*;

/// What a timed run measured.
pub struct TimedRun {
    /// Wall seconds of the timed steps.
    pub seconds: f64,
    /// Neighbour rebuilds during the timed steps.
    pub rebuilds: u64,
}

/// Runs `equilibrate` untimed steps, then `steps` timed ones, and prints to stderr, after
/// `label`, where the simulation's time went (`Simulation::timings`, untimed steps included).
pub fn timed_run(sim: &mut Simulation, equilibrate: u64, steps: u64, label: &str) -> Result<TimedRun, SimError> {
    sim.run(equilibrate)?;
    let rebuilds = sim.neighbor().rebuild_count();
    let start = Instant::now();
    sim.run(steps)?;
    let seconds = start.elapsed().as_secs_f64();
    eprintln!("{label}{}", sim.timings());
    Ok(TimedRun { seconds, rebuilds: sim.neighbor().rebuild_count() - rebuilds })
}
