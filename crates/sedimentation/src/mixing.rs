//! Stage 1, mixing: grains drawn from each species' size distribution, placed at random without
//! overlap through the column, and fluid filling the rest outside the grains' exclusion zones.
//!
//! Placement is random sequential addition (largest grains first, a grid for the overlap test),
//! stratified in height: the grains of each species are dealt, in random order, one to each of
//! as many equal slices of the column, and a grain's first tries stay in its slice. Each
//! species then fills the column evenly from the start; plain uniform sampling leaves the
//! centroid of a few dozen grains several grain diameters off the middle (one seed put the Al
//! 4 DPD units above the HDPE), which a suspension too dense to settle keeps to the end.
//! Random sequential addition jams near ϕ ≈ 0.38 for equal spheres; grains it cannot place are
//! put where they overlap least and a push-apart relaxation (each overlapping pair moved apart
//! along its line of centres, sweep after sweep) removes the overlaps, which reaches the seed's
//! densest ϕ = 0.5.

use dpd_core::{init, Boundary, Domain, ParticleInit, Particles, Species, Vec3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;

use crate::error::{Result, SedimentationError};
use crate::scenario::{Diameters, Scenario};
use crate::units::Plan;

/// The fluid's species index; solid species k of the scenario is `Species(k + 1)`.
pub const FLUID: Species = Species(0);

/// Clearance kept between grains (and from the walls) at placement, in DPD lengths.
pub const PLACEMENT_GAP: f64 = 0.02;

/// One grain to place, in DPD units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grain {
    /// Species (1-based: 0 is the fluid).
    pub species: Species,
    /// Radius.
    pub radius: f64,
}

/// What stage 1 did.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct MixingReport {
    /// Grains per species (scenario order).
    pub grains: Vec<usize>,
    /// Solid volume fraction realised, per species.
    pub volume_fractions: Vec<f64>,
    /// Grains placed by random sequential addition.
    pub placed_directly: usize,
    /// Grains placed with overlap and pushed apart.
    pub placed_by_relaxation: usize,
    /// Push-apart sweeps run.
    pub relaxation_sweeps: usize,
    /// Largest overlap left, over the smaller diameter of the pair.
    pub max_overlap: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
}

fn sphere_volume(radius: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

fn radius_of_volume(volume: f64) -> f64 {
    (volume * 3.0 / (4.0 * std::f64::consts::PI)).cbrt()
}

/// A standard normal variate (Box-Muller).
fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One diameter from `distribution`, in the units it is given in.
fn draw_diameter(distribution: &Diameters, rng: &mut Xoshiro256PlusPlus, field: &str) -> Result<f64> {
    match *distribution {
        Diameters::Uniform { min, max } => Ok(min + (max - min) * rng.random::<f64>()),
        Diameters::Gaussian { mean, sd, min, max } => {
            for _ in 0..1_000_000 {
                let d = mean + sd * gaussian(rng);
                if (min..=max).contains(&d) {
                    return Ok(d);
                }
            }
            Err(SedimentationError::field(
                format!("{field}.mean"),
                mean,
                "a Gaussian with a reasonable probability (> 1e-6) of falling in [min, max]",
            ))
        }
    }
}

/// The grains of every species, in DPD units: diameters drawn until the species' volume
/// fraction of `box_volume` is reached, the last grain sized to hit it exactly (or, when the
/// remainder is below the smallest grain, added onto a grain that has room to grow), so the
/// realised fractions equal the scenario's.
pub fn draw_grains(scenario: &Scenario, plan: &Plan, rng: &mut Xoshiro256PlusPlus) -> Result<Vec<Grain>> {
    let box_volume = plan.edges.iter().product::<f64>();
    let mut grains = Vec::new();
    for (k, (solid, sp)) in scenario.solids.iter().zip(&plan.solids).enumerate() {
        let species = Species(k as u16 + 1);
        let field = format!("solid[{k}] ({}).diameter", solid.name);
        let (r_min, r_max) = sp.radius_range;
        let (v_min, v_max) = (sphere_volume(r_min), sphere_volume(r_max));
        let mut remaining = solid.volume_fraction * box_volume;
        let first = grains.len();
        while remaining > v_max {
            let radius = (0.5 * draw_diameter(&solid.diameter, rng, &field)? / plan.units.length).clamp(r_min, r_max);
            remaining -= sphere_volume(radius);
            grains.push(Grain { species, radius });
        }
        if remaining >= v_min {
            grains.push(Grain { species, radius: radius_of_volume(remaining).clamp(r_min, r_max) });
        } else if remaining > 0.0 {
            match grains[first..].iter_mut().find(|g| sphere_volume(g.radius) + remaining <= v_max) {
                Some(g) => g.radius = radius_of_volume(sphere_volume(g.radius) + remaining).clamp(r_min, r_max),
                None if remaining > 0.5 * v_min => grains.push(Grain { species, radius: r_min }),
                None => {}
            }
        }
        if grains.len() == first {
            return Err(SedimentationError::field(
                format!("solid[{k}] ({}).volume_fraction", solid.name),
                solid.volume_fraction,
                "large enough for at least one grain in the container",
            ));
        }
    }
    Ok(grains)
}

/// A uniform grid of cells over the box for neighbour queries among spheres.
pub(crate) struct Grid {
    cells: [usize; 3],
    size: [f64; 3],
    periodic: [bool; 3],
    members: Vec<Vec<usize>>,
}

impl Grid {
    pub(crate) fn new(domain: &Domain, reach: f64) -> Self {
        let len = domain.lengths();
        let cells = [0, 1, 2].map(|a| ((len[a] / reach).floor() as usize).max(1));
        let size = [0, 1, 2].map(|a| len[a] / cells[a] as f64);
        let periodic = [0, 1, 2].map(|a| domain.is_periodic(a));
        Self { cells, size, periodic, members: vec![Vec::new(); cells[0] * cells[1] * cells[2]] }
    }

    fn cell_of(&self, x: Vec3) -> [usize; 3] {
        [0, 1, 2].map(|a| ((x[a] / self.size[a]).floor().max(0.0) as usize).min(self.cells[a] - 1))
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.cells[1] + c[1]) * self.cells[0] + c[0]
    }

    pub(crate) fn insert(&mut self, x: Vec3, item: usize) {
        let i = self.index(self.cell_of(x));
        self.members[i].push(item);
    }

    fn clear(&mut self) {
        self.members.iter_mut().for_each(Vec::clear);
    }

    /// Calls `visit` for every item in the 27 cells around `x` (each cell once).
    pub(crate) fn for_near(&self, x: Vec3, mut visit: impl FnMut(usize)) {
        let c = self.cell_of(x);
        let mut seen = [usize::MAX; 27];
        let mut n = 0;
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let mut cell = [0usize; 3];
                    let mut valid = true;
                    for (a, d) in [dx, dy, dz].into_iter().enumerate() {
                        let k = c[a] as i64 + d;
                        let m = self.cells[a] as i64;
                        cell[a] = if self.periodic[a] {
                            k.rem_euclid(m) as usize
                        } else if (0..m).contains(&k) {
                            k as usize
                        } else {
                            valid = false;
                            0
                        };
                    }
                    if !valid {
                        continue;
                    }
                    let i = self.index(cell);
                    if seen[..n].contains(&i) {
                        continue;
                    }
                    seen[n] = i;
                    n += 1;
                    self.members[i].iter().for_each(|&m| visit(m));
                }
            }
        }
    }
}

/// The box of the run: x and y periodic unless the scenario has side walls, z closed.
pub fn domain(scenario: &Scenario, plan: &Plan) -> Result<Domain> {
    let side = if scenario.container.side_walls { Boundary::Closed } else { Boundary::Periodic };
    Ok(Domain::new(Vec3::ZERO, Vec3::from_array(plan.edges), [side, side, Boundary::Closed])?)
}

/// The range of centres a grain of radius `r` may take along `axis`, with the grains' walls
/// `clearance` inside the box's closed faces.
fn centre_range(domain: &Domain, axis: usize, r: f64, clearance: f64) -> (f64, f64) {
    let len = domain.lengths()[axis];
    if domain.is_periodic(axis) {
        (0.0, len)
    } else {
        (clearance + r + PLACEMENT_GAP, len - clearance - r - PLACEMENT_GAP)
    }
}

/// Where the grains went and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Centres, in the order the grains were given.
    pub centres: Vec<Vec3>,
    /// Grains placed by random sequential addition.
    pub direct: usize,
    /// Grains placed with overlap and pushed apart.
    pub relaxed: usize,
    /// Push-apart sweeps run.
    pub sweeps: usize,
    /// Largest overlap left, over the smaller diameter of the pair.
    pub max_overlap: f64,
}

/// Places `grains` without overlap, between walls standing `clearance` inside the box's closed
/// faces.
pub fn place_grains(
    grains: &[Grain],
    domain: &Domain,
    clearance: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<Placement> {
    let r_max = grains.iter().map(|g| g.radius).fold(0.0, f64::max);
    let mut grid = Grid::new(domain, 2.0 * r_max + PLACEMENT_GAP);
    let mut order: Vec<usize> = (0..grains.len()).collect();
    order.sort_by(|&a, &b| grains[b].radius.total_cmp(&grains[a].radius));
    let mut centres = vec![Vec3::ZERO; grains.len()];
    let overlap_with = |x: Vec3, r: f64, centres: &[Vec3], grid: &Grid| {
        let mut worst: f64 = 0.0;
        grid.for_near(x, |m| {
            let d = domain.minimum_image(x - centres[m]).length();
            worst = worst.max(r + grains[m].radius + PLACEMENT_GAP - d);
        });
        worst
    };
    let slices = height_slices(grains, rng);
    // A random centre; its height within `slice` (k of n equal slices) if given.
    let random_centre = |rng: &mut Xoshiro256PlusPlus, r: f64, slice: Option<(usize, usize)>| {
        Vec3::from_array([0, 1, 2].map(|a| {
            let (lo, hi) = centre_range(domain, a, r, clearance);
            let (lo, hi) = match slice {
                Some((k, n)) if a == 2 => {
                    (lo + (hi - lo) * k as f64 / n as f64, lo + (hi - lo) * (k + 1) as f64 / n as f64)
                }
                _ => (lo, hi),
            };
            lo + (hi - lo) * rng.random::<f64>()
        }))
    };
    let (mut direct, mut overlapping) = (0, 0);
    const TRIES: usize = 2000;
    /// Tries kept inside the grain's own height slice before the whole column is open to it.
    const SLICE_TRIES: usize = 200;
    for &g in &order {
        let r = grains[g].radius;
        let mut best = (f64::INFINITY, Vec3::ZERO);
        for attempt in 0..TRIES {
            let x = random_centre(rng, r, (attempt < SLICE_TRIES).then_some(slices[g]));
            let overlap = overlap_with(x, r, &centres, &grid);
            if overlap < best.0 {
                best = (overlap, x);
            }
            if overlap <= 0.0 {
                break;
            }
        }
        if best.0 <= 0.0 {
            direct += 1;
        } else {
            overlapping += 1;
        }
        centres[g] = best.1;
        grid.insert(best.1, g);
    }
    let (sweeps, max_overlap) =
        if overlapping > 0 { push_apart(grains, &mut centres, domain, clearance, &mut grid) } else { (0, 0.0) };
    if max_overlap > 1e-3 {
        let box_volume = domain.volume();
        let target = grains.iter().map(|g| sphere_volume(g.radius)).sum::<f64>() / box_volume;
        let reached = order[..direct].iter().map(|&g| sphere_volume(grains[g].radius)).sum::<f64>() / box_volume;
        return Err(SedimentationError::Placement { reached, target, overlap: max_overlap });
    }
    Ok(Placement { centres, direct, relaxed: overlapping, sweeps, max_overlap })
}

/// For each grain, its height slice (k, n): the n grains of a species take the slices 0..n in
/// random order.
fn height_slices(grains: &[Grain], rng: &mut Xoshiro256PlusPlus) -> Vec<(usize, usize)> {
    let mut slices = vec![(0, 1); grains.len()];
    let mut species: Vec<Species> = grains.iter().map(|g| g.species).collect();
    species.sort_by_key(|s| s.0);
    species.dedup();
    for s in species {
        let members: Vec<usize> = (0..grains.len()).filter(|&i| grains[i].species == s).collect();
        let n = members.len();
        let mut ranks: Vec<usize> = (0..n).collect();
        // Fisher-Yates with the placement's own generator (deterministic per seed).
        for k in (1..n).rev() {
            ranks.swap(k, rng.random_range(0..=k));
        }
        for (m, &i) in members.iter().enumerate() {
            slices[i] = (ranks[m], n);
        }
    }
    slices
}

/// Moves overlapping grains apart until no pair overlaps by more than 10⁻⁴ of its smaller
/// diameter (at most 20,000 sweeps); returns the sweeps run and the largest overlap left.
fn push_apart(
    grains: &[Grain],
    centres: &mut [Vec3],
    domain: &Domain,
    clearance: f64,
    grid: &mut Grid,
) -> (usize, f64) {
    let mut worst = f64::INFINITY;
    let mut sweeps = 0;
    let mut shift = vec![Vec3::ZERO; grains.len()];
    while sweeps < 20_000 && worst > 1e-4 {
        sweeps += 1;
        worst = 0.0;
        shift.iter_mut().for_each(|s| *s = Vec3::ZERO);
        for i in 0..grains.len() {
            let (xi, ri) = (centres[i], grains[i].radius);
            grid.for_near(xi, |j| {
                if j <= i {
                    return;
                }
                let d = domain.minimum_image(xi - centres[j]);
                let dist = d.length();
                let overlap = ri + grains[j].radius + PLACEMENT_GAP - dist;
                if overlap > 0.0 {
                    let dir = if dist > 1e-12 { d / dist } else { Vec3::Z };
                    // Each moves half the way, a little further so the sweep converges.
                    shift[i] += 0.55 * overlap * dir;
                    shift[j] -= 0.55 * overlap * dir;
                    worst = worst.max((overlap - PLACEMENT_GAP).max(0.0) / (2.0 * ri.min(grains[j].radius)));
                }
            });
        }
        grid.clear();
        for (i, x) in centres.iter_mut().enumerate() {
            let r = grains[i].radius;
            let mut y = *x + shift[i];
            for a in 0..3 {
                let (lo, hi) = centre_range(domain, a, r, clearance);
                y[a] = if domain.is_periodic(a) { y[a].rem_euclid(hi) } else { y[a].clamp(lo, hi) };
            }
            *x = y;
            grid.insert(y, i);
        }
    }
    (sweeps, worst)
}

/// Adds to `particles` a random fluid (species [`FLUID`], number density `density`, Maxwell
/// velocities at `kt`, drawn from `seed`) filling `domain` outside the sphere of radius
/// `cutoffs[k]` around every `centres[k]` (the grains' solid-fluid cutoffs); returns how many.
pub fn fill_fluid_outside(
    particles: &mut Particles,
    domain: &Domain,
    centres: &[Vec3],
    cutoffs: &[f64],
    density: f64,
    kt: f64,
    seed: u64,
) -> Result<usize> {
    let reach = cutoffs.iter().copied().fold(0.0, f64::max);
    let mut grid = Grid::new(domain, reach.max(f64::MIN_POSITIVE));
    centres.iter().enumerate().for_each(|(i, x)| grid.insert(*x, i));
    let fluid = init::random_fluid(domain, density, kt, seed)?;
    let mut added = 0;
    for (x, v) in fluid.positions().iter().zip(fluid.velocities()) {
        let mut free = true;
        grid.for_near(*x, |m| free &= domain.minimum_image(*x - centres[m]).length() >= cutoffs[m]);
        if free {
            particles.push(ParticleInit::new(FLUID, *x).velocity(*v))?;
            added += 1;
        }
    }
    Ok(added)
}

/// Stage 1: the grains (ids 0..n_grains, at rest) and the fluid outside every grain's
/// solid-fluid cutoff, at density ρ and temperature k_BT.
pub fn mix(scenario: &Scenario, plan: &Plan) -> Result<(Particles, MixingReport)> {
    let domain = domain(scenario, plan)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(scenario.seed);
    let grains = draw_grains(scenario, plan, &mut rng)?;
    let placement = place_grains(&grains, &domain, crate::model::wall_clearance(plan)?, &mut rng)?;
    let centres = &placement.centres;
    let species_count = scenario.solids.len() as u16 + 2; // fluid, solids, wall
    let mut particles = Particles::new(species_count)?;
    let box_volume = domain.volume();
    let mut counts = vec![0; scenario.solids.len()];
    let mut fractions = vec![0.0; scenario.solids.len()];
    for (g, x) in grains.iter().zip(centres) {
        let k = g.species.index() - 1;
        counts[k] += 1;
        fractions[k] += sphere_volume(g.radius) / box_volume;
        let mass = plan.solids[k].mass_density * sphere_volume(g.radius);
        particles.push(ParticleInit::new(g.species, *x).radius(g.radius).mass(mass))?;
    }
    let cutoffs =
        grains.iter().map(|g| coupling::fits::cutoff(g.radius)).collect::<std::result::Result<Vec<f64>, _>>()?;
    let fluid_particles = fill_fluid_outside(
        &mut particles,
        &domain,
        centres,
        &cutoffs,
        plan.fluid.density,
        plan.fluid.kt,
        rng.random(),
    )?;
    Ok((
        particles,
        MixingReport {
            grains: counts,
            volume_fractions: fractions,
            placed_directly: placement.direct,
            placed_by_relaxation: placement.relaxed,
            relaxation_sweeps: placement.sweeps,
            max_overlap: placement.max_overlap,
            fluid_particles,
        },
    ))
}
