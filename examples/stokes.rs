//! Stokes drag on one solid grain (the reduced rough-sphere model) in a periodic DPD fluid,
//! against F / (6π η r_S K) with the measured viscosity and the Hasimoto factor K.
//!
//! ```text
//! cargo run --release --example stokes -- --radius 2 --json
//! cargo run --release --example stokes -- --radius 3 --repulsion 1000 --viscosity 0.874 --json
//! cargo run --release --example stokes -- --radius 2 --a-fluid 31.666666666666668 --json
//! ```
//!
//! Without `--viscosity` the fluid's viscosity is measured first by periodic Poiseuille flow.
//! With `--json`, stdout gets exactly one JSON object; progress goes to stderr.

use clap::Parser;
use dpdem::core::{RadiusCutoff, Vec3};
use dpdem::coupling::Repulsion;
use dpdem::validation::stokes::{drag, StokesSetup};
use dpdem::validation::viscosity::{poiseuille, PoiseuilleSetup};

#[derive(Parser, Debug)]
#[command(about = "Stokes drag on a DPD solid grain against theory with the Hasimoto correction")]
struct Args {
    /// Solid radius r_S.
    #[arg(long, default_value_t = 2.0)]
    radius: f64,
    /// Edge of the periodic cube (default: 6 r_cut, rounded up).
    #[arg(long = "box")]
    edge: Option<f64>,
    /// Force on the solid (balanced by −F/N_f on the fluid).
    #[arg(long, default_value_t = 2.0)]
    force: f64,
    /// Fluid number density ρ.
    #[arg(long, default_value_t = 3.0)]
    density: f64,
    /// Fluid-fluid repulsion a_LL (25 water, 95/3 the seed's ethanol).
    #[arg(long, default_value_t = 25.0)]
    a_fluid: f64,
    /// Solid-fluid repulsion a_SL (default: Eq. 19 at the fluid density). Giving it is the
    /// explicit override: values below a_min are accepted, for sensitivity studies.
    #[arg(long)]
    repulsion: Option<f64>,
    /// Use Eq. 21 (in r_S) for a_SL instead of Eq. 19.
    #[arg(long)]
    radius_fit: bool,
    /// The solid-fluid cutoff r_cut = SLOPE · r_S + OFFSET instead of Eq. 20's 1.249 r_S + 0.369
    /// (the default box, 6 r_cut, follows it).
    #[arg(long, num_args = 2, value_names = ["SLOPE", "OFFSET"])]
    cutoff_rule: Option<Vec<f64>>,
    /// Time step (default: the solid-fluid limit times the inner steps, at most 0.02).
    #[arg(long)]
    dt: Option<f64>,
    /// Inner steps of the solid-fluid force per step (r-RESPA multiple time stepping; 1 = off).
    #[arg(long, default_value_t = 1)]
    inner_steps: u32,
    /// Time run before sampling, for the flow to set in (DPD time units; the box's slowest
    /// viscous mode relaxes in about L² / (4π² η / ρ)).
    #[arg(long, default_value_t = 50.0)]
    equilibrate: f64,
    /// Time sampled (DPD time units).
    #[arg(long, default_value_t = 500.0)]
    time: f64,
    /// The fluid's viscosity (default: measured by Poiseuille flow first).
    #[arg(long)]
    viscosity: Option<f64>,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let defaults = match args.cutoff_rule.as_deref() {
        Some(&[slope, offset]) => StokesSetup::new(args.radius).with_cutoff_rule(RadiusCutoff { slope, offset }),
        _ => StokesSetup::new(args.radius),
    };
    let repulsion = match (args.repulsion, args.radius_fit) {
        (Some(a), _) => Repulsion::Value(a),
        (None, true) => Repulsion::RadiusFit,
        (None, false) => Repulsion::DensityFit(Default::default()),
    };
    let setup = StokesSetup {
        edge: args.edge.unwrap_or(defaults.edge),
        force: args.force,
        density: args.density,
        fluid_repulsion: args.a_fluid,
        repulsion,
        dt: args.dt,
        inner_steps: args.inner_steps,
        equilibrate_time: args.equilibrate,
        sample_time: args.time,
        seed: args.seed,
        ..defaults
    };
    let (viscosity, viscosity_err) = match args.viscosity {
        Some(eta) => (eta, 0.0),
        None => {
            eprintln!("measuring the viscosity by Poiseuille flow ...");
            let flow = PoiseuilleSetup {
                density: args.density,
                repulsion: args.a_fluid,
                edges: Vec3::new(10.0, 10.0, 20.0),
                ..PoiseuilleSetup::default()
            };
            let o = poiseuille(&flow)?;
            eprintln!("eta = {:.4} ± {:.4}", o.viscosity, o.viscosity_err);
            (o.viscosity, o.viscosity_err)
        }
    };
    let o = drag(&setup, viscosity, |done, u| eprintln!("{:.0} %: <U> = {u:.5}", 100.0 * done))?;
    // The larger of the block estimate and the Brownian one: blocks shorter than the grain's
    // velocity correlations underestimate the error (StokesOutcome::velocity_err).
    let err = o.velocity_err.max(o.velocity_err_brownian);
    if args.json {
        let out = serde_json::json!({
            "radius": args.radius, "box": setup.edge, "force": args.force, "density": args.density,
            "a_fluid": args.a_fluid, "repulsion": o.repulsion,
            "cutoff": o.cutoff, "dt": o.dt, "inner_steps": args.inner_steps,
            "equilibrate": args.equilibrate,
            "time": args.time,
            "fluid_particles": o.fluid_particles, "seed": args.seed,
            "velocity": o.velocity, "velocity_err": err, "velocity_err_blocks": o.velocity_err,
            "velocity_err_brownian": o.velocity_err_brownian, "velocity_stokes": o.velocity_stokes,
            "hasimoto": o.hasimoto, "ratio": o.ratio, "ratio_err": err / o.velocity_stokes,
            "reynolds": o.reynolds, "viscosity": o.viscosity, "viscosity_err": viscosity_err,
            "closest_fluid_over_radius": o.closest_fluid, "temperature": o.temperature,
        });
        println!("{out}");
    } else {
        println!(
            "U = {:.5} ± {:.5} (blocks ± {:.5}, Brownian ± {:.5}), Stokes {:.5} (K = {:.4}, eta = {:.4}): \
             ratio {:.3} ± {:.3}, Re = {:.3}",
            o.velocity,
            err,
            o.velocity_err,
            o.velocity_err_brownian,
            o.velocity_stokes,
            o.hasimoto,
            o.viscosity,
            o.ratio,
            err / o.velocity_stokes,
            o.reynolds
        );
        println!(
            "a_SL = {:.1}, r_cut = {:.4}, dt = {:.5} ({} inner steps), closest fluid particle at {:.3} r_S",
            o.repulsion, o.cutoff, o.dt, args.inner_steps, o.closest_fluid
        );
    }
    Ok(())
}
