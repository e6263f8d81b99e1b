//! A DPD fluid in a column closed by walls at both ends (periodic x, y; walls in z): particle
//! count, escapes, momentum, and the density profile near the walls.
//!
//! ```text
//! cargo run --release --example fluid_column -- --json
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object.

use clap::{Parser, ValueEnum};
use dpdem::core::Reflection;
use dpdem::validation::column::{column, ColumnSetup};

#[derive(Parser, Debug)]
#[command(about = "DPD fluid between two walls: containment, momentum, density near the walls")]
struct Args {
    /// Steps.
    #[arg(long, default_value_t = 100_000)]
    steps: u64,
    /// Fluid (and wall) repulsion a.
    #[arg(long, default_value_t = 25.0)]
    a: f64,
    /// Time step.
    #[arg(long, default_value_t = 0.02)]
    dt: f64,
    /// How a particle crossing a wall is sent back.
    #[arg(long, value_enum, default_value_t = Rule::BounceBack)]
    reflection: Rule,
    /// Master seed.
    #[arg(long, default_value_t = 3)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Rule {
    BounceBack,
    Specular,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let reflection = match args.reflection {
        Rule::BounceBack => Reflection::BounceBack,
        Rule::Specular => Reflection::Specular,
    };
    let setup = ColumnSetup {
        steps: args.steps,
        repulsion: args.a,
        dt: args.dt,
        reflection,
        seed: args.seed,
        ..ColumnSetup::default()
    };
    let o = column(&setup)?;
    let (lo, hi) = o.wall_profile.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    if args.json {
        let out = serde_json::json!({
            "steps": args.steps, "a": args.a, "dt": args.dt, "reflection": format!("{:?}", args.reflection),
            "particles_start": o.particles.0, "particles_end": o.particles.1, "escaped": o.escaped,
            "reflections": o.reflections, "bulk_density": o.bulk_density,
            "wall_density_min": lo, "wall_density_max": hi, "wall_profile": o.wall_profile,
            "momentum_excursion": o.momentum_excursion, "centre_offset": o.centre_offset, "temperature": o.temperature,
        });
        println!("{out}");
    } else {
        println!(
            "particles {} -> {}, escaped {}, reflections {}",
            o.particles.0, o.particles.1, o.escaped, o.reflections
        );
        println!("bulk density {:.4}; within 2 r_c of the walls density/bulk in [{lo:.3}, {hi:.3}]", o.bulk_density);
        for (z, r) in o.wall_profile.iter().step_by(2) {
            println!("  z = {z:.2}: {r:.3}");
        }
        println!(
            "max |P|/sqrt(N kT) = {:.2}, centre offset {:.2e}, kT = {:.4}",
            o.momentum_excursion, o.centre_offset, o.temperature
        );
    }
    Ok(())
}
