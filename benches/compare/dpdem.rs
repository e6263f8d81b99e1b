//! dpdem's side of `benches/compare/run.sh`: the same DPD fluid as the LAMMPS input
//! `in.dpd` (ρ = 3, a = 25, γ = 4.5, k_BT = 1, r_c = 1, Δt = 0.04, plain velocity-Verlet,
//! neighbour check every step, rebuild when the two largest displacements exceed the skin),
//! timed over the production steps only, like LAMMPS's loop time of its second `run`.
//!
//! ```text
//! cargo run --release --example compare -- --box 20 --threads 1 --equilibrate 200 --steps 500
//! ```
//!
//! Prints one JSON line: particles, threads, million particle-steps per second, neighbour
//! rebuilds in the timed part, heap bytes per particle (particle state plus neighbour lists,
//! cells and buffers), temperature and state hash (a check that the physics ran).

use clap::Parser;
use dpdem::prelude::*;

#[path = "timed.rs"]
mod timed;
use timed::{timed_run, TimedRun};

#[derive(Parser, Debug)]
#[command(about = "dpdem's DPD fluid benchmark for the side-by-side comparison with LAMMPS")]
struct Args {
    /// Edge L of the periodic cubic box (N = 3 L³).
    #[arg(long = "box", default_value_t = 20.0)]
    edge: f64,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Untimed steps first (leave the random start, reach the steady rebuild rate).
    #[arg(long, default_value_t = 200)]
    equilibrate: u64,
    /// Timed steps.
    #[arg(long, default_value_t = 500)]
    steps: u64,
    /// Verlet skin.
    #[arg(long, default_value_t = 0.5)]
    skin: f64,
    /// Seed.
    #[arg(long, default_value_t = 12345)]
    seed: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let domain = Domain::periodic_cube(args.edge)?;
        let particles = init::random_fluid(&domain, 3.0, 1.0, args.seed)?;
        let dpd = PairField::new(DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0)?, 1.0)?)?;
        let mut sim = Simulation::builder(particles, domain)
            .time_step(0.04)
            .seed(args.seed)
            .skin(args.skin)
            .force(dpd)
            .build()?;
        let TimedRun { seconds, rebuilds } = timed_run(&mut sim, args.equilibrate, args.steps, "")?;
        let n = sim.particles().len();
        let bytes = sim.particles().heap_bytes() + sim.neighbor().heap_bytes();
        let out = serde_json::json!({
            "case": "dpd_fluid", "particles": n, "threads": args.threads, "steps": args.steps,
            "skin": args.skin, "seconds": seconds,
            "mps": (n as f64 * args.steps as f64) / seconds / 1e6,
            "rebuilds": rebuilds,
            "bytes_per_particle": bytes as f64 / n as f64,
            "temperature": sim.temperature(),
            "state_hash": format!("{:016x}", sim.particles().state_hash()),
        });
        println!("{out}");
        Ok(())
    })
    .map_err(|e| e as Box<dyn std::error::Error>)
}
