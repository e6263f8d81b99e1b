//! dpdem's side of the granular case of `benches/compare/run.sh`: LAMMPS's own benchmark
//! `bench/in.chute` (32,000 spheres of diameter 1 and density 1 flowing down a chute tilted at
//! 26°, a frozen base of 912 of them), started from the same `data.chute`, with the same law:
//! `gran/hooke/history 2e5 NULL 50 NULL 0.5 0` is k_n = 2·10⁵, k_t = 2/7 k_n, C_n = 50 m_eff,
//! no tangential damping, μ = 0.5 (`ContactLaw::with_damping_rate`), forces at the step points
//! on the half-step velocities (`ContactTiming::StepPoints`, LAMMPS `fix nve/sphere`); gravity 1
//! along (sin 26°, 0, −cos 26°) on the flowing grains, listed first so the simulation folds it
//! into the clearing of the forces (`--no-fold` evaluates it at every step: the same bits); the
//! base held in place
//! (`DemKernel::with_fixed_grains`, `ParticleInit::fixed`: LAMMPS `fix freeze` and `neigh_modify
//! exclude`); Δt = 10⁻⁴; a Verlet list with skin 0.1 checked every step. The box is periodic in
//! x and y; LAMMPS's shrink-wrapped z becomes a closed axis from 1 below the lowest centre to 20
//! above the highest. Δt = 10⁻⁴ is t_c / 36 of a free pair, so the run relaxes dpdem's default
//! of 50 steps per contact to 30.
//!
//! ```text
//! cargo run --release --example compare_chute -- --data PATH/TO/data.chute --threads 1
//! ```
//!
//! Prints one JSON line: particles, threads, million particle-steps per second over the timed
//! steps, rebuilds, and the totals LAMMPS's thermo prints (kinetic energy `ke`, rotational
//! energy `c_1` of `compute erotate/sphere`) at the last step, to check both ran the same flow.

use clap::Parser;
use dpdem::dem::ContactTiming;
use dpdem::prelude::*;

#[path = "timed.rs"]
mod timed;
use timed::{timed_run, TimedRun};

#[derive(Parser, Debug)]
#[command(about = "dpdem's granular chute, the equivalent of LAMMPS's bench/in.chute")]
struct Args {
    /// The LAMMPS data file `data.chute` (from LAMMPS's `bench` folder).
    #[arg(long)]
    data: std::path::PathBuf,
    /// Worker threads.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Untimed steps first.
    #[arg(long, default_value_t = 10)]
    equilibrate: u64,
    /// Timed steps.
    #[arg(long, default_value_t = 1000)]
    steps: u64,
    /// Evaluate the gravity at every step instead of folding it into the clearing of the forces
    /// (the same trajectory, bit for bit; for timing the fold).
    #[arg(long)]
    no_fold: bool,
}

/// One atom of the data file: type, diameter, density, position, velocity, angular velocity.
struct Atom {
    kind: u32,
    diameter: f64,
    density: f64,
    position: Vec3,
    velocity: Vec3,
    spin: Vec3,
}

/// The atoms of a LAMMPS `atom_style sphere` data file (sections Atoms and Velocities) in id
/// order, and the box's x-y extent.
fn read_data(path: &std::path::Path) -> Result<(Vec<Atom>, Vec3, Vec3), Box<dyn std::error::Error + Send + Sync>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut lo, mut hi) = (Vec3::ZERO, Vec3::ZERO);
    let mut atoms: Vec<Option<Atom>> = Vec::new();
    let mut section = "";
    for (number, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64, String> {
            f.get(k)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| format!("{}:{}: bad field {k}", path.display(), number + 1))
        };
        match f.as_slice() {
            [] => continue,
            [_, _, axis @ ("xlo" | "ylo" | "zlo"), _] => {
                let a = ["xlo", "ylo", "zlo"].iter().position(|s| s == axis).unwrap_or(0);
                (lo[a], hi[a]) = (num(0)?, num(1)?);
            }
            [name] if name.chars().all(|c| c.is_ascii_alphabetic()) => section = name,
            _ if section == "Atoms" => {
                let id = num(0)? as usize;
                atoms.resize_with(atoms.len().max(id), || None);
                let (diameter, density) = (num(2)?, num(3)?);
                let position = Vec3::new(num(4)?, num(5)?, num(6)?);
                atoms[id - 1] = Some(Atom {
                    kind: num(1)? as u32,
                    diameter,
                    density,
                    position,
                    velocity: Vec3::ZERO,
                    spin: Vec3::ZERO,
                });
            }
            _ if section == "Velocities" => {
                let id = num(0)? as usize;
                let atom =
                    atoms.get_mut(id.wrapping_sub(1)).and_then(Option::as_mut).ok_or("velocity of an unknown atom")?;
                atom.velocity = Vec3::new(num(1)?, num(2)?, num(3)?);
                atom.spin = Vec3::new(num(4)?, num(5)?, num(6)?);
            }
            _ => {}
        }
    }
    let atoms: Option<Vec<Atom>> = atoms.into_iter().collect();
    Ok((atoms.ok_or("atom ids are not 1..N")?, lo, hi))
}

/// Grain pairs that touch (centres closer than the sum of the radii).
fn contacts(sim: &Simulation) -> usize {
    let (p, domain) = (sim.particles(), sim.domain());
    let list = sim.neighbor().pairs(dpdem::core::ChannelId(0));
    (0..list.particle_count())
        .map(|i| {
            let row = &list.partners()[list.row(i)];
            row.iter()
                .filter(|&&j| {
                    let j = j as usize;
                    domain.minimum_image(p.positions()[i] - p.positions()[j]).length() < p.radii()[i] + p.radii()[j]
                })
                .count()
        })
        .sum()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    pool.install(|| run(&args)).map_err(|e| e as Box<dyn std::error::Error>)
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (atoms, lo, hi) = read_data(&args.data)?;
    let radius = 0.5 * atoms.first().ok_or("no atoms")?.diameter;
    let density = atoms[0].density;
    if atoms.iter().any(|a| a.diameter != 2.0 * radius || a.density != density || !(1..=2).contains(&a.kind)) {
        return Err(
            "this benchmark expects monodisperse spheres of one density and types 1 (flowing) and 2 (base)".into()
        );
    }
    let mass = dpdem::dem::spring_dashpot::sphere_mass(radius, density)?;
    let mut particles = Particles::new(2)?;
    let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for a in &atoms {
        let grain = ParticleInit::new(Species(a.kind as u16 - 1), a.position).radius(radius).mass(mass);
        particles.push(if a.kind == 2 {
            grain.fixed()
        } else {
            grain.velocity(a.velocity).angular_velocity(a.spin)
        })?;
        (z_min, z_max) = (z_min.min(a.position.z), z_max.max(a.position.z));
    }
    let domain = Domain::new(
        Vec3::new(lo.x, lo.y, z_min - 1.0),
        Vec3::new(hi.x, hi.y, z_max + 20.0),
        [Boundary::Periodic, Boundary::Periodic, Boundary::Closed],
    )?;
    let law = ContactLaw::with_damping_rate(2.0e5, 50.0, 0.5)?.with_tangential_damping(0.0)?;
    let kernel = DemKernel::new(2)?
        .with_grains(Species(0), density, radius, radius)?
        .with_fixed_grains(Species(1), density, radius, radius)?
        .with_law_for_all(law)?
        .with_timing(ContactTiming::StepPoints)
        .with_min_steps_per_contact(30.0)?;
    let tilt = 26f64.to_radians();
    let gravity = Gravity::new(Vec3::new(tilt.sin(), 0.0, -tilt.cos()), SpeciesSet::of(&[Species(0)]))?;
    let mut sim = Simulation::builder(particles, domain)
        .time_step(1.0e-4)
        .lambda(0.5)
        .seed(1)
        .skin(0.1)
        .force(gravity)
        .force(PairField::new(kernel)?.named("dem"))
        .fold_constant_forces(!args.no_fold)
        .build()?;
    let TimedRun { seconds, rebuilds } = timed_run(&mut sim, args.equilibrate, args.steps, "")?;
    let n = sim.particles().len();
    let out = serde_json::json!({
        "case": "chute", "particles": n, "threads": args.threads, "steps": args.steps,
        "total_steps": sim.step(), "seconds": seconds,
        "mps": (n as f64 * args.steps as f64) / seconds / 1e6,
        "rebuilds": rebuilds,
        "listed_pairs": sim.neighbor().pairs(dpdem::core::ChannelId(0)).len(),
        "contacts": contacts(&sim),
        "kinetic_energy": sim.particles().kinetic_energy(),
        "rotational_energy": sim.particles().rotational_energy(),
        "state_hash": format!("{:016x}", sim.particles().state_hash()),
    });
    println!("{out}");
    Ok(())
}
