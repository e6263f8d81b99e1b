//! A head-on collision of two spheres (or of a sphere and a floor), repeated over approach
//! phases spread uniformly over one time step, against the exact restitution and contact time.
//!
//! ```text
//! cargo run --release --example collision -- --restitution 0.5 --phases 16 --json
//! cargo run --release --example collision -- --restitution 0.9 --mass-ratio 10 --steps-per-contact 200
//! cargo run --release --example collision -- --restitution 0.3 --wall --clamped
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object.

use clap::Parser;
use dpdem::dem::{ContactEnd, ContactTiming};
use dpdem::validation::collision::{sweep, CollisionSetup};

#[derive(Parser, Debug)]
#[command(about = "Head-on DEM collision: restitution and contact time over approach phases")]
struct Args {
    /// Restitution e_n the contact law is built for, in (0, 1].
    #[arg(long, default_value_t = 0.5)]
    restitution: f64,
    /// Mass of the second sphere over the first (same radius).
    #[arg(long, default_value_t = 1.0)]
    mass_ratio: f64,
    /// Collide with a floor (a wall of infinite mass) instead of a second sphere.
    #[arg(long)]
    wall: bool,
    /// Time steps per collision time: Δt = t_c / N.
    #[arg(long, default_value_t = 50.0)]
    steps_per_contact: f64,
    /// Approach phases, spread uniformly over one time step.
    #[arg(long, default_value_t = 1)]
    phases: usize,
    /// Clamp the normal force at zero (no attraction at the end of the contact).
    #[arg(long)]
    clamped: bool,
    /// Evaluate contacts at the step points only (no resolution of onset and end within the
    /// step; LAMMPS-like).
    #[arg(long)]
    step_points: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let setup = CollisionSetup {
        restitution: args.restitution,
        mass_ratio: args.mass_ratio,
        wall: args.wall,
        steps_per_contact: args.steps_per_contact,
        contact_end: if args.clamped { ContactEnd::ClampedForce } else { ContactEnd::ZeroOverlap },
        timing: if args.step_points { ContactTiming::StepPoints } else { ContactTiming::WithinStep },
    };
    let s = sweep(&setup, args.phases)?;
    let error = s.restitution_mean / s.restitution_target - 1.0;
    if args.json {
        let out = serde_json::json!({
            "restitution_input": args.restitution, "mass_ratio": args.mass_ratio, "wall": args.wall,
            "clamped": args.clamped, "step_points": args.step_points, "steps_per_contact": args.steps_per_contact, "phases": args.phases,
            "dt": setup.time_step()?,
            "restitution_target": s.restitution_target, "restitution_measured": s.restitution_mean,
            "restitution_min": s.restitution_min, "restitution_max": s.restitution_max,
            "restitution_relative_error": error,
            "contact_time": s.contact_time, "contact_time_theory": s.contact_time_theory,
            "max_overlap": s.max_overlap,
        });
        println!("{out}");
    } else {
        println!(
            "e: target {:.5}, mean {:.5} ({:+.3} %), min {:.5}, max {:.5} over {} phase(s)",
            s.restitution_target,
            s.restitution_mean,
            100.0 * error,
            s.restitution_min,
            s.restitution_max,
            args.phases
        );
        println!(
            "contact time {:.6} (theory {:.6}), max overlap {:.3e}",
            s.contact_time, s.contact_time_theory, s.max_overlap
        );
    }
    Ok(())
}
