//! The DPD fluid's shear viscosity from periodic Poiseuille flow.
//!
//! ```text
//! cargo run --release --example poiseuille -- --json
//! cargo run --release --example poiseuille -- --a 31.666666666666668 --dt 0.005 --json
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object (the profile included).

use clap::Parser;
use dpdem::core::Vec3;
use dpdem::validation::viscosity::{poiseuille, PoiseuilleSetup};

#[derive(Parser, Debug)]
#[command(about = "Shear viscosity of the DPD fluid from periodic Poiseuille flow")]
struct Args {
    /// Number density ρ.
    #[arg(long, default_value_t = 3.0)]
    density: f64,
    /// Conservative repulsion a.
    #[arg(long, default_value_t = 25.0)]
    a: f64,
    /// Friction γ.
    #[arg(long, default_value_t = 4.5)]
    gamma: f64,
    /// Time step.
    #[arg(long, default_value_t = 0.02)]
    dt: f64,
    /// Box edge along x and y.
    #[arg(long, default_value_t = 10.0)]
    width: f64,
    /// Box edge along z (across the flow).
    #[arg(long, default_value_t = 20.0)]
    height: f64,
    /// Body-force acceleration g.
    #[arg(long, default_value_t = 0.01)]
    acceleration: f64,
    /// Steps before sampling.
    #[arg(long, default_value_t = 3000)]
    equilibrate: u64,
    /// Steps sampled.
    #[arg(long, default_value_t = 20000)]
    steps: u64,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let setup = PoiseuilleSetup {
        density: args.density,
        repulsion: args.a,
        gamma: args.gamma,
        dt: args.dt,
        edges: Vec3::new(args.width, args.width, args.height),
        acceleration: args.acceleration,
        equilibrate: args.equilibrate,
        steps: args.steps,
        seed: args.seed,
        ..PoiseuilleSetup::default()
    };
    let o = poiseuille(&setup)?;
    if args.json {
        let out = serde_json::json!({
            "density": args.density, "a": args.a, "gamma": args.gamma, "dt": args.dt,
            "box": [args.width, args.width, args.height], "acceleration": args.acceleration,
            "equilibrate": args.equilibrate, "steps": args.steps, "seed": args.seed,
            "viscosity": o.viscosity, "viscosity_err": o.viscosity_err, "r_squared": o.r_squared,
            "temperature": o.temperature, "peak_velocity": o.peak_velocity, "reynolds": o.reynolds,
            "profile": o.profile,
        });
        println!("{out}");
    } else {
        println!(
            "eta = {:.4} ± {:.4}  (R² = {:.5}, kT = {:.4}, v_peak = {:.4}, Re = {:.3})",
            o.viscosity, o.viscosity_err, o.r_squared, o.temperature, o.peak_velocity, o.reynolds
        );
    }
    Ok(())
}
