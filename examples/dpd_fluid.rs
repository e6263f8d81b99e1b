//! A periodic DPD fluid: equilibrate, then measure temperature, pressure and g(r).
//!
//! ```text
//! cargo run --release --example dpd_fluid -- --box 10 --dt 0.04 --steps 10000 --json
//! ```
//!
//! With `--json`, stdout gets exactly one JSON object; progress and logs go to stderr.
//! `particle_steps_per_second` counts only the time spent stepping (not sampling observables).

use std::time::Instant;

use clap::{Parser, ValueEnum};
use dpdem::core::noise::NoiseDistribution;
use dpdem::integrator::observables::{RadialDistribution, ThermoSampler};
use dpdem::prelude::*;

#[derive(Parser, Debug)]
#[command(about = "Periodic DPD fluid: temperature, pressure, g(r) and speed")]
struct Args {
    /// Number density ρ.
    #[arg(long, default_value_t = 3.0)]
    density: f64,
    /// Conservative repulsion a (k_BT / r_c).
    #[arg(long, default_value_t = 25.0)]
    a: f64,
    /// Friction γ.
    #[arg(long, default_value_t = 4.5)]
    gamma: f64,
    /// Temperature k_BT.
    #[arg(long, default_value_t = 1.0)]
    kt: f64,
    /// Time step.
    #[arg(long, default_value_t = 0.04)]
    dt: f64,
    /// λ of the modified velocity-Verlet scheme (0.5 = plain velocity-Verlet).
    #[arg(long, default_value_t = 0.5)]
    lambda: f64,
    /// Edge L of the cubic periodic box.
    #[arg(long = "box", default_value_t = 10.0)]
    edge: f64,
    /// Production steps.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// Equilibration steps before production.
    #[arg(long, default_value_t = 1000)]
    equilibrate: u64,
    /// Master seed.
    #[arg(long, default_value_t = 12345)]
    seed: u64,
    /// Verlet skin.
    #[arg(long, default_value_t = 0.5)]
    skin: f64,
    /// Sample T and p every this many steps.
    #[arg(long, default_value_t = 10)]
    sample_every: u64,
    /// Sample g(r) every this many steps (0 = never).
    #[arg(long, default_value_t = 50)]
    rdf_every: u64,
    /// Distribution of the pair noise θ.
    #[arg(long, value_enum, default_value_t = Noise::Uniform)]
    noise: Noise,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Noise {
    Uniform,
    Gaussian,
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

fn main() -> Result<(), BoxError> {
    let args = Args::parse();
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = args.threads {
        pool = pool.num_threads(t);
    }
    let pool = pool.build()?;
    pool.install(|| run(&args, pool.current_num_threads()))
}

fn run(args: &Args, threads: usize) -> Result<(), BoxError> {
    let domain = Domain::periodic_cube(args.edge)?;
    let particles = init::random_fluid(&domain, args.density, args.kt, args.seed)?;
    let n = particles.len();
    let noise = match args.noise {
        Noise::Uniform => NoiseDistribution::Uniform,
        Noise::Gaussian => NoiseDistribution::Gaussian,
    };
    let kernel = DpdKernel::fluid(DpdPair::new(args.a, args.gamma, 1.0)?, args.kt)?.with_noise(noise);
    let mut sim = Simulation::builder(particles, domain)
        .time_step(args.dt)
        .lambda(args.lambda)
        .seed(args.seed)
        .skin(args.skin)
        .force(PairField::new(kernel)?)
        .build()?;
    eprintln!(
        "dpd_fluid: N = {n}, L = {}, rho = {}, a = {}, gamma = {}, kT = {}, dt = {}, lambda = {}, {threads} thread(s)",
        args.edge, args.density, args.a, args.gamma, args.kt, args.dt, args.lambda
    );
    let t0 = Instant::now();
    sim.run(args.equilibrate)?;
    let equilibration = t0.elapsed();
    eprintln!("equilibrated {} steps: T = {:.4}, p = {:.4}", args.equilibrate, sim.temperature(), sim.pressure());
    let rdf = RadialDistribution::new(3.0f64.min(args.edge / 2.0), 300)?;
    let mut sampler = ThermoSampler::new(args.sample_every, args.rdf_every, rdf);
    let report = (args.steps / 10).max(1);
    let mut next = report;
    sampler.run(&mut sim, args.steps, |done, sim| {
        if done >= next {
            eprintln!("step {done}/{}: T = {:.4}, p = {:.4}", args.steps, sim.temperature(), sim.pressure());
            next += report;
        }
    })?;
    let stepping = equilibration + sampler.stepping_time();
    let (temperature, pressure) = (&sampler.temperature, &sampler.pressure);
    let blocks = 20.min(temperature.len());
    let t = temperature.estimate(blocks)?;
    let p = pressure.estimate(blocks)?;
    let (peak_r, peak_g) = sampler.rdf.fitted_peak(0.05);
    let (bin_r, bin_g) = sampler.rdf.highest_bin();
    let momentum = sim.particles().total_momentum().length();
    let rate = n as f64 * (args.equilibrate + args.steps) as f64 / stepping.as_secs_f64();
    let hash = format!("{:016x}", sim.particles().state_hash());
    if args.json {
        let out = serde_json::json!({
            "particles": n, "steps": args.steps, "equilibrate": args.equilibrate,
            "density": args.density, "a": args.a, "gamma": args.gamma, "kt": args.kt,
            "dt": args.dt, "lambda": args.lambda, "box": args.edge, "seed": args.seed, "skin": args.skin,
            "noise": format!("{:?}", args.noise).to_lowercase(), "threads": threads,
            "temperature": t.mean, "temperature_err": t.error,
            "pressure": p.mean, "pressure_err": p.error,
            "pressure_includes": "kinetic + conservative + dissipative + random virial",
            "rdf_peak_r": peak_r, "rdf_peak_g": peak_g, "rdf_highest_bin_r": bin_r, "rdf_highest_bin_g": bin_g,
            "momentum": momentum, "momentum_per_particle": momentum / n as f64,
            "particle_steps_per_second": rate, "neighbor_rebuilds": sim.neighbor().rebuild_count(), "state_hash": hash,
        });
        println!("{out}");
    } else {
        println!("T = {:.5} ± {:.5}", t.mean, t.error);
        println!("p = {:.4} ± {:.4}  (kinetic + full DPD virial)", p.mean, p.error);
        println!("g(r) first peak: r = {peak_r:.3}, g = {peak_g:.4}");
        println!("|P| = {momentum:.3e}   speed = {:.3} M particle-steps/s   state hash {hash}", rate / 1e6);
    }
    Ok(())
}
