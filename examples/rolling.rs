//! A sphere launched sliding (no spin) on a floor under gravity: friction slows it and spins it
//! up until it rolls at 5/7 of its launch speed. With `--incline DEG`, instead a sphere released
//! at rest on a slope: it rolls without slipping (a = 5/7 g sin θ) when tan θ ≤ 7μ/2 and slides
//! (a = g (sin θ − μ cos θ)) otherwise.
//!
//! ```text
//! cargo run --release --example rolling -- --friction 0.3 --json
//! cargo run --release --example rolling -- --friction 0.3 --incline 30
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object.

use clap::Parser;
use dpdem::validation::rolling::{incline, slide, SphereOnFloor};

#[derive(Parser, Debug)]
#[command(about = "Sliding-to-rolling transition and incline of a DEM sphere against exact results")]
struct Args {
    /// Coulomb friction coefficient μ.
    #[arg(long, default_value_t = 0.3)]
    friction: f64,
    /// Launch speed v₀.
    #[arg(long, default_value_t = 1.0)]
    v0: f64,
    /// Gravitational acceleration g (1 keeps the contact time well below the slide time).
    #[arg(long, default_value_t = 1.0)]
    gravity: f64,
    /// Restitution of the sphere-floor contact.
    #[arg(long, default_value_t = 0.5)]
    restitution: f64,
    /// Time steps per collision time: Δt = t_c / N.
    #[arg(long, default_value_t = 50.0)]
    steps_per_contact: f64,
    /// Release the sphere at rest on a slope of this many degrees instead.
    #[arg(long)]
    incline: Option<f64>,
    /// Duration of the incline run, in collision times.
    #[arg(long, default_value_t = 200.0)]
    contact_times: f64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let setup = SphereOnFloor {
        friction: args.friction,
        gravity: args.gravity,
        restitution: args.restitution,
        steps_per_contact: args.steps_per_contact,
    };
    if let Some(degrees) = args.incline {
        let o = incline(&setup, degrees.to_radians(), args.contact_times)?;
        let error = o.acceleration / o.acceleration_theory - 1.0;
        if args.json {
            let out = serde_json::json!({
                "friction": args.friction, "incline_degrees": degrees, "gravity": args.gravity,
                "rolls_theory": o.rolls_theory, "acceleration": o.acceleration,
                "acceleration_theory": o.acceleration_theory, "relative_error": error,
                "slip_fraction": o.slip_fraction,
            });
            println!("{out}");
        } else {
            let mode = if o.rolls_theory { "rolls (tan θ ≤ 7μ/2)" } else { "slides (tan θ > 7μ/2)" };
            println!(
                "{mode}: a = {:.5} (theory {:.5}, {:+.3} %), slip/v = {:.2e}",
                o.acceleration,
                o.acceleration_theory,
                100.0 * error,
                o.slip_fraction
            );
        }
        return Ok(());
    }
    let o = slide(&setup, args.v0)?;
    if args.json {
        let out = serde_json::json!({
            "friction": args.friction, "gravity": args.gravity, "dt": setup.contact_time()? / args.steps_per_contact,
            "v0": o.v0, "v_final": o.v_final, "ratio": o.ratio, "ratio_theory": 5.0 / 7.0,
            "slide_time": o.slide_time, "slide_time_theory": o.slide_time_theory,
            "energy_loss": o.energy_loss, "energy_loss_theory": 2.0 / 7.0,
        });
        println!("{out}");
    } else {
        println!("v_final/v0 = {:.5} (theory {:.5})", o.ratio, 5.0 / 7.0);
        println!("slide time = {:.5} (theory {:.5})", o.slide_time, o.slide_time_theory);
        println!("kinetic energy lost = {:.5} (theory {:.5})", o.energy_loss, 2.0 / 7.0);
    }
    Ok(())
}
