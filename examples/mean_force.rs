//! The fluid-mediated mean force between two grains held at rest in a DPD fluid, against their
//! surface gap, and (with `--check`) what the correction built from it leaves.
//!
//! ```text
//! cargo run --release --example mean_force                         # two HDPE grains, r = 1.2
//! cargo run --release --example mean_force -- --radii 2.07 1.2 --time 50 --json
//! cargo run --release --example mean_force -- --check --time 30   # residual with the correction
//! ```
//!
//! The fluid is the seed's ethanol at ρ = 3 (a = 95/3, γ = 4.5, k_BT = 1); a_SL is Eq. 19's
//! 775.8 unless `--repulsion` says otherwise. Positive forces push the grains apart.

use clap::Parser;
use dpdem::sedimentation::calibration::{self, Fluid, HeldGrain, MeanForcePoint, MeanForceSetup};

#[derive(Parser, Debug)]
#[command(about = "Mean force between two grains at rest in a DPD fluid, and the correction's residual")]
struct Args {
    /// The two radii r_S.
    #[arg(long, num_args = 2, default_values_t = [1.2, 1.2])]
    radii: Vec<f64>,
    /// The fluid's repulsion a.
    #[arg(long, default_value_t = 95.0 / 3.0)]
    a_fluid: f64,
    /// Solid-fluid repulsion a_SL.
    #[arg(long, default_value_t = 775.8)]
    repulsion: f64,
    /// Spacing of the gaps.
    #[arg(long, default_value_t = 0.15)]
    gap_step: f64,
    /// Sampling per gap, DPD time.
    #[arg(long, default_value_t = 20.0)]
    time: f64,
    /// Also measure, with another seed, the force left with the correction from this table.
    #[arg(long)]
    check: bool,
    /// Seed.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn print(title: &str, points: &[MeanForcePoint]) {
    eprintln!("{title}\n     gap      force    error");
    for p in points {
        eprintln!("{:8.3} {:10.3} {:8.3}", p.gap, p.force, p.error);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let (r1, r2) = (args.radii[0], args.radii[1]);
    let fluid = Fluid { density: 3.0, repulsion: args.a_fluid, gamma: 4.5, kt: 1.0 };
    let grain = |radius| HeldGrain { radius, repulsion: args.repulsion };
    let setup = MeanForceSetup {
        fluid,
        grains: [grain(r1), grain(r2)],
        equilibrate_time: 5.0,
        sample_time: args.time,
        seed: args.seed,
    };
    let (gaps, range) = calibration::gaps(r1, r2, args.gap_step)?;
    eprintln!("radii {r1} and {r2}: {} gaps up to {range:.3}, {} time units each", gaps.len(), args.time);
    let measured = calibration::measure(&setup, &gaps, None)?;
    print("mean force between the grains at rest", &measured);
    let residual = if args.check {
        let table = calibration::table(&measured, range, (r1, r2))?;
        let check = MeanForceSetup { seed: args.seed + 1000, ..setup.clone() };
        let residual = calibration::measure(&check, &gaps, Some(&table))?;
        print("with the correction (another seed)", &residual);
        let worst = residual.iter().map(|p| p.force.abs() / p.error.max(1e-12)).fold(0.0, f64::max);
        eprintln!("largest |residual| / error: {worst:.2}");
        Some(residual)
    } else {
        None
    };
    if args.json {
        let out = serde_json::json!({
            "radii": [r1, r2], "a_fluid": args.a_fluid, "repulsion": args.repulsion, "time": args.time,
            "range": range, "measured": measured, "residual": residual,
        });
        println!("{out}");
    }
    Ok(())
}
