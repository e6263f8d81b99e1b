//! The cost of the coupled sedimentation step against the fluid alone, at a chosen fluid count
//! (issue 6: "the default preset's composition at 200,000 fluid particles").
//!
//! The `default` preset (Al 38-45 μm and HDPE 21-28 μm, 5 % each by volume, 480 μm tall, L =
//! 12.5 μm) with its cross-section widened until the mixed column holds about `--fluid` fluid
//! particles; stage 1's mixing places grains and fluid; then two simulations from that state
//! with the same time step and skin: the settling stage as the workflow builds it (DPD fluid,
//! solid-fluid forces, DEM contacts and walls, the fluid walls at top and bottom, buoyant
//! gravity; the mean-force correction left out: it needs the calibration runs and is a
//! grain-grain table of a few hundred pairs) and the same fluid particles alone (DPD and the
//! fluid walls). Both run `--equilibrate` untimed steps, then `--steps` timed ones, the two
//! alternating every `--chunk` steps so the machine's drift weighs on both alike.
//!
//! `--preset table2 --inner-steps 3` takes the table2 composition instead (its r-RESPA step, as
//! the reduced table2 run of docs/validation.md steps it).
//!
//! ```text
//! cargo run --release --example compare_column -- --fluid 200000 --threads 1
//! cargo run --release --example compare_column -- --preset table2 --fluid 250000 --inner-steps 3
//! ```
//!
//! Prints one JSON line with both costs per step, their ratio, and the counts, among them each
//! run's fluid pairs within the DPD cutoff at the end (the fluid alone spreads into the space the
//! grains held, so it has fewer pairs than the coupled fluid as the run goes on); stderr gets
//! where each run's time went (`Simulation::timings`, untimed steps included).

use std::time::Instant;

use clap::Parser;
use dpdem::core::neighbor::CellList;
use dpdem::core::{ChannelSpec, PairList};
use dpdem::prelude::*;
use dpdem::sedimentation::model::{self, Stage};
use dpdem::sedimentation::{mixing, presets, Plan, Scenario};

#[derive(Parser, Debug)]
#[command(about = "Per-step cost of a sedimentation column against its fluid alone")]
struct Args {
    /// Fluid particles wanted (the cross-section is scaled to hold about this many).
    #[arg(long, default_value_t = 200_000)]
    fluid: usize,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Untimed steps first.
    #[arg(long, default_value_t = 50)]
    equilibrate: u64,
    /// Timed steps (of each run).
    #[arg(long, default_value_t = 200)]
    steps: u64,
    /// Steps per turn when the two runs alternate.
    #[arg(long, default_value_t = 10)]
    chunk: u64,
    /// The preset whose composition the column takes (`sedimentation --preset`).
    #[arg(long, default_value = "default")]
    preset: String,
    /// Inner steps of the grains' forces (r-RESPA, `time_step.inner_steps`); the fluid alone
    /// runs at the column's (outer) step.
    #[arg(long, default_value_t = 1)]
    inner_steps: u32,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    pool.install(|| run(&args)).map_err(|e| e as Box<dyn std::error::Error>)
}

/// Wall seconds and neighbour rebuilds of one run's timed steps.
#[derive(Debug, Default)]
struct TimedRun {
    seconds: f64,
    rebuilds: u64,
}

/// `args.equilibrate` untimed steps of each, then `args.steps` timed steps of each in
/// alternating chunks of `args.chunk`.
fn interleaved(a: &mut Simulation, b: &mut Simulation, args: &Args) -> Result<(TimedRun, TimedRun), SimError> {
    let mut runs = [(&mut *a, TimedRun::default()), (&mut *b, TimedRun::default())];
    for (sim, _) in &mut runs {
        sim.run(args.equilibrate)?;
    }
    let mut done = 0;
    while done < args.steps {
        let chunk = args.chunk.clamp(1, args.steps - done);
        for (sim, run) in &mut runs {
            let rebuilds = sim.neighbor().rebuild_count();
            let start = Instant::now();
            sim.run(chunk)?;
            run.seconds += start.elapsed().as_secs_f64();
            run.rebuilds += sim.neighbor().rebuild_count() - rebuilds;
        }
        done += chunk;
    }
    let [(_, first), (_, second)] = runs;
    Ok((first, second))
}

/// The DPD cutoff r_c of the fluid, in both runs (as the workflow's model sets it).
const FLUID_CUTOFF: f64 = 1.0;

/// Fluid-fluid pairs of `sim` closer than [`FLUID_CUTOFF`]: the work the DPD field does each
/// step, which the grains change by confining the fluid to the space around them.
fn fluid_pairs_within_cutoff(sim: &Simulation) -> usize {
    let spec = ChannelSpec::within(SpeciesSet::of(&[mixing::FLUID]), FLUID_CUTOFF);
    let mut list = PairList::default();
    CellList::new().build(sim.particles(), sim.domain(), &spec, FLUID_CUTOFF, &mut list);
    list.len()
}

/// The plan, the box and the mixed particles of `scenario`.
fn column(scenario: &Scenario) -> dpdem::sedimentation::Result<(Plan, Domain, (Particles, mixing::MixingReport))> {
    let plan = Plan::new(scenario)?;
    let domain = mixing::domain(scenario, &plan)?;
    let mixed = mixing::mix(scenario, &plan)?;
    Ok((plan, domain, mixed))
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let mut scenario = presets::preset(&args.preset)?;
    scenario.time_step.inner_steps = args.inner_steps;
    // The column runs without the mean-force correction (see above), so its reach does not bound
    // the cross-section either.
    scenario.mean_force.correct = false;
    // Widen the cross-section until the mixed column holds about the fluid count wanted: the
    // count grows with the area (the grains and their fluid-free shells are a fixed fraction).
    let (mut plan, mut domain, (mut particles, mut report)) = column(&scenario)?;
    for _ in 0..2 {
        let widen = (args.fluid as f64 / report.fluid_particles as f64).sqrt();
        if (widen - 1.0).abs() < 0.01 {
            break;
        }
        for side in &mut scenario.container.cross_section {
            *side *= widen;
        }
        (plan, domain, (particles, report)) = column(&scenario)?;
    }
    let grains: usize = report.grains.iter().sum();
    eprintln!("column {:?}: {} fluid particles, {grains} grains", plan.edges, report.fluid_particles);

    let mut coupled = model::simulation(&scenario, &plan, &[], particles.clone(), domain.clone(), Stage::Settle, 0)?;
    let dt = coupled.scheme().dt();

    let mut fluid_only = Particles::new(particles.species_count())?;
    for i in (0..particles.len()).filter(|&i| particles.species()[i] == mixing::FLUID) {
        fluid_only
            .push(ParticleInit::new(mixing::FLUID, particles.positions()[i]).velocity(particles.velocities()[i]))?;
    }
    let f = &plan.fluid;
    let fluids = SpeciesSet::of(&[mixing::FLUID]);
    let dpd = DpdKernel::new(particles.species_count(), f.kt)?.with_pair(
        mixing::FLUID,
        mixing::FLUID,
        DpdPair::new(f.repulsion, f.gamma, FLUID_CUTOFF)?,
    )?;
    let mut alone = Simulation::builder(fluid_only, domain)
        .seed(scenario.seed)
        .time_step(dt)
        .reflect_at_closed_faces(Reflection::BounceBack)
        .force(PairField::new(dpd)?)
        .force(FluidWall::new(2, fluids, f.repulsion, f.density, 1.0)?)
        .build()?;
    // The two runs alternate in chunks, so the machine's drift (±20 % over minutes here) weighs
    // on both alike.
    let (coupled_run, alone_run) = interleaved(&mut coupled, &mut alone, args)?;
    eprintln!("coupled: {}", coupled.timings());
    eprintln!("fluid alone: {}", alone.timings());
    let (coupled_cost, alone_cost) = (coupled_run.seconds / args.steps as f64, alone_run.seconds / args.steps as f64);
    let out = serde_json::json!({
        "case": "sedimentation_column", "preset": args.preset, "threads": args.threads, "steps": args.steps, "dt": dt,
        "inner_steps": args.inner_steps, "coupled_seconds_per_time_unit": coupled_cost / dt,
        "edges": plan.edges, "fluid_particles": report.fluid_particles, "grains": grains,
        "coupled_seconds_per_step": coupled_cost, "fluid_alone_seconds_per_step": alone_cost,
        "ratio": coupled_cost / alone_cost,
        "rebuilds": {"coupled": coupled_run.rebuilds, "fluid_alone": alone_run.rebuilds},
        "fluid_pairs_within_cutoff": {
            "coupled": fluid_pairs_within_cutoff(&coupled),
            "fluid_alone": fluid_pairs_within_cutoff(&alone),
        },
        "state_hash": {
            "coupled": format!("{:016x}", coupled.particles().state_hash()),
            "fluid_alone": format!("{:016x}", alone.particles().state_hash()),
        },
    });
    println!("{out}");
    Ok(())
}
