//! A force law of your own, property-tested with dpdem's checks and composed with the built-in
//! DPD fluid: a Morse interaction between a grain's surface and the fluid (a grain the fluid
//! wets), in place of the reduced rough-sphere model.
//!
//! ```text
//! cargo run --release --example custom_force [-- --depth 2 --steps 3000]
//! ```
//!
//! It runs the law through the pair checks on random pairs and the field checks on the
//! starting configuration, prints what it checked, then simulates the grain in the fluid and
//! prints the fluid's density against the distance from the grain's surface: a wetting layer
//! (density above the bulk) at the Morse minimum.

use clap::Parser;
use dpdem::core::{Pair, PairKernel, PairResult, Species};
use dpdem::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
// The property checks: dpdem's feature `testkit` (on for this repository's examples).
use dpdem::testkit::field::{invariance, momentum_balance, Evaluation};
use dpdem::testkit::{check_pair, Claims, PairSpace, Separation};

/// Morse attraction of fluid to a grain's surface, U(s) = D [(1 − e^{−α (s − s₀)})² − 1] in the
/// surface gap s = r − R, force-shifted to vanish at s_c (U and F continuous there).
#[derive(Debug, Clone, Copy)]
struct SurfaceMorse {
    depth: f64,
    stiffness: f64,
    minimum: f64,
    range: f64,
    largest_radius: f64,
}

impl SurfaceMorse {
    /// U(s) and dU/ds of the plain Morse law.
    fn morse(&self, s: f64) -> (f64, f64) {
        let x = (-self.stiffness * (s - self.minimum)).exp();
        (self.depth * ((1.0 - x).powi(2) - 1.0), 2.0 * self.depth * self.stiffness * (1.0 - x) * x)
    }
}

impl PairKernel for SurfaceMorse {
    type History = ();
    fn species_count(&self) -> u16 {
        2
    }
    fn cutoff(&self, a: Species, b: Species) -> Option<f64> {
        (a != b).then_some(self.largest_radius + self.range) // solid-fluid pairs only
    }
    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        let s = pair.dist - pair.i.radius.max(pair.j.radius);
        if s >= self.range || pair.i.species == pair.j.species {
            return PairResult::default();
        }
        let ((u, du), (u_c, du_c)) = (self.morse(s), self.morse(self.range));
        let force = -(du - du_c) * pair.r / pair.dist;
        let energy = u - u_c - (s - self.range) * du_c;
        PairResult { force, energy, virial: pair.r.dot(force), ..Default::default() }
    }
}

#[derive(Parser, Debug)]
#[command(about = "A user-written Morse grain-fluid law: property checks, then a wetting layer in DPD fluid")]
struct Args {
    /// Morse well depth D (k_BT).
    #[arg(long, default_value_t = 2.0)]
    depth: f64,
    /// Steps of Δt = 0.01 to simulate.
    #[arg(long, default_value_t = 3000)]
    steps: u64,
    /// Random pairs for the pair checks.
    #[arg(long, default_value_t = 2000)]
    cases: u32,
    /// Seed of the fluid and the noise.
    #[arg(long, default_value_t = 5)]
    seed: u64,
}

const FLUID: Species = Species(0);
const GRAIN: Species = Species(1);
const RADIUS: f64 = 2.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let law = SurfaceMorse { depth: args.depth, stiffness: 3.0, minimum: 0.6, range: 2.0, largest_radius: RADIUS };

    // 1. Pair checks on random grain-fluid pairs (either one as i), moving, inside and beyond range.
    let pairs = PairSpace::new(2)
        .species(&[FLUID, GRAIN], &[FLUID, GRAIN])
        .radius(GRAIN, RADIUS, RADIUS)
        .separation(Separation::Centres(RADIUS - 0.3, RADIUS + 3.0))
        .speed(3.0)
        .strategy();
    let mut runner = TestRunner::new(Config { cases: args.cases, failure_persistence: None, ..Config::default() });
    runner
        .run(&pairs, |pair| check_pair(&law, &pair, &(), &Claims::central_potential()).map_err(TestCaseError::from))
        .map_err(|e| format!("the law failed a property check: {e}"))?;
    println!(
        "pair checks on {} random pairs: Newton's third law, angular momentum, central force, zero beyond \
         the cutoff and continuous at it, F = -dU/dr, rotation invariance, storage independence, dissipation: ok",
        args.cases
    );

    // 2. The system: a grain at the centre of a periodic box of DPD fluid (water, a = 25).
    let domain = Domain::periodic_cube(8.0)?;
    let centre = Vec3::splat(4.0);
    let fluid = init::random_fluid(&domain, 3.0, 1.0, args.seed)?;
    let mut particles = Particles::new(2)?;
    particles.push(ParticleInit::new(GRAIN, centre).radius(RADIUS).mass(100.0).inertia(0.0))?;
    for (x, v) in fluid.positions().iter().zip(fluid.velocities()) {
        if domain.minimum_image(*x - centre).length() > RADIUS + law.minimum {
            particles.push(ParticleInit::new(FLUID, *x).velocity(*v))?;
        }
    }
    let dpd = DpdKernel::new(2, 1.0)?.with_pair(FLUID, FLUID, DpdPair::new(25.0, 4.5, 1.0)?)?;
    // Grain-fluid pairs only: a channel between the two groups, so the long Morse range does
    // not put every fluid-fluid pair within 4 into the neighbour lists.
    let (grains, fluids) = (SpeciesSet::of(&[GRAIN]), SpeciesSet::of(&[FLUID]));
    let forces = || -> Result<ForceSum, CoreError> {
        let morse = PairField::between(law, grains, fluids)?;
        Ok(ForceSum::new().with(PairField::new(dpd.clone())?).with(morse))
    };
    // The fluid taken out of the grain carried momentum: start with none.
    let drift = particles.total_momentum() / particles.masses().iter().sum::<f64>();
    for v in particles.velocities_mut() {
        *v -= drift;
    }
    let at = Evaluation::default();
    momentum_balance(&mut forces()?, &particles, &domain, &at)?;
    invariance(forces, &particles, &domain, &at, Vec3::new(2.1, -3.3, 0.7))?;
    println!(
        "field checks on the {} particles, Morse and DPD composed: total force zero, unchanged by translation \
         and by storage order: ok",
        particles.len()
    );

    // 3. Simulate, then the fluid density against the gap to the grain's surface.
    let mut sim = Simulation::builder(particles, domain).time_step(0.01).seed(args.seed).force(forces()?).build()?;
    let (equilibrate, sample_every) = (args.steps / 3, 10);
    sim.run(equilibrate)?;
    // Shells up to half the box (s = 2), sampled every 10 steps.
    let (width, bins) = (0.2, 10);
    let mut counts = vec![0.0; bins];
    let samples = (args.steps - equilibrate) / sample_every;
    for _ in 0..samples {
        sim.run(sample_every)?;
        let p = sim.particles();
        let grain = p.positions()[p.index_of(0).ok_or("the grain is gone")?];
        for (x, s) in p.positions().iter().zip(p.species()) {
            let gap = sim.domain().minimum_image(*x - grain).length() - RADIUS;
            if *s == FLUID && gap >= 0.0 && ((gap / width) as usize) < bins {
                counts[(gap / width) as usize] += 1.0;
            }
        }
    }
    println!(
        "after {} steps: T = {:.3} (k_BT = 1), |total momentum| = {:.1e} (zero at the start)",
        args.steps,
        sim.temperature(),
        sim.particles().total_momentum().length()
    );
    let density: Vec<f64> = counts
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (inner, outer) = (RADIUS + k as f64 * width, RADIUS + (k + 1) as f64 * width);
            c / (4.0 / 3.0 * std::f64::consts::PI * (outer.powi(3) - inner.powi(3)) * samples.max(1) as f64)
        })
        .collect();
    let outer = density[bins - 3..].iter().sum::<f64>() / 3.0;
    println!("fluid density against the surface gap s (Morse minimum at s = {}):", law.minimum);
    for (k, d) in density.iter().enumerate() {
        println!(
            "  s = {:.1}-{:.1}: {d:5.2} {}",
            k as f64 * width,
            (k + 1) as f64 * width,
            "#".repeat((d * 8.0) as usize)
        );
    }
    let peak = density.iter().copied().fold(0.0, f64::max);
    println!("wetting layer: peak density {peak:.2}, {:.2} times the density {outer:.2} at s = 1.4-2.0", peak / outer);
    Ok(())
}
