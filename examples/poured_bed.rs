//! A bed of polydisperse Al and HDPE spheres (D = 4-9) poured under gravity onto a floor, run
//! until its kinetic energy falls below 10⁻⁶ of its peak.
//!
//! ```text
//! cargo run --release --example poured_bed -- --json
//! cargo run --release --example poured_bed -- --grains 2000 --width 90
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object; progress goes to stderr.

use std::time::Instant;

use clap::Parser;
use dpdem::validation::bed::{pour, BedSetup};

#[derive(Parser, Debug)]
#[command(about = "Poured bed of polydisperse DEM spheres: settling, overlaps, speed")]
struct Args {
    /// Number of grains.
    #[arg(long, default_value_t = 500)]
    grains: usize,
    /// Edge of the square periodic cross-section.
    #[arg(long, default_value_t = 60.0)]
    width: f64,
    /// Gravitational acceleration.
    #[arg(long, default_value_t = 0.5)]
    gravity: f64,
    /// Normal stiffness k_n (the time step is t_c/50 of the lightest pair).
    #[arg(long, default_value_t = 2.0e6)]
    stiffness: f64,
    /// Friction coefficient μ.
    #[arg(long, default_value_t = 0.5)]
    friction: f64,
    /// Seed of the initial packing.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let args = Args::parse();
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = args.threads {
        pool = pool.num_threads(t);
    }
    pool.build()?.install(|| run(&args))
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let defaults = BedSetup::default();
    let setup = BedSetup {
        grains: args.grains,
        width: args.width,
        gravity: args.gravity,
        law: (args.stiffness, defaults.law.1, args.friction),
        seed: args.seed,
        ..defaults
    };
    let start = Instant::now();
    let o = pour(&setup, |step, ratio| eprintln!("step {step}: kinetic energy / peak = {ratio:.3e}"))?;
    let seconds = start.elapsed().as_secs_f64();
    if args.json {
        let out = serde_json::json!({
            "grains": o.grains, "width": args.width, "gravity": args.gravity, "stiffness": args.stiffness,
            "friction": args.friction, "seed": args.seed, "steps": o.steps, "dt": o.dt, "seconds": seconds,
            "peak_kinetic_energy": o.peak_kinetic_energy, "final_kinetic_energy": o.final_kinetic_energy,
            "kinetic_ratio": o.final_kinetic_energy / o.peak_kinetic_energy,
            "final_overlap": o.final_overlap, "peak_overlap": o.peak_overlap,
            "peak_wall_overlap": o.peak_wall_overlap, "lowest_centre": o.lowest_centre,
            "bed_height": o.bed_height, "contacts": o.contacts, "pair_count": o.pair_count,
            "grain_steps_per_second": o.grains as f64 * o.steps as f64 / seconds,
        });
        println!("{out}");
    } else {
        println!("{} grains settled in {} steps ({seconds:.1} s)", o.grains, o.steps);
        println!(
            "kinetic energy: peak {:.3e}, final {:.3e} (ratio {:.2e})",
            o.peak_kinetic_energy,
            o.final_kinetic_energy,
            o.final_kinetic_energy / o.peak_kinetic_energy
        );
        println!(
            "overlap / smaller diameter: final {:.2e}, peak {:.2e}; wall peak {:.2e}",
            o.final_overlap, o.peak_overlap, o.peak_wall_overlap
        );
        println!("bed height {:.2}, {} contacts, lowest centre/R {:.4}", o.bed_height, o.contacts, o.lowest_centre);
    }
    Ok(())
}
