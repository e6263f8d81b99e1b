//! proptest strategies for the inputs of pair kernels.

use dpd_core::{Pair, Quat, Site, Species, Vec3};
use proptest::prelude::*;

/// Vectors with each component uniform in [−`range`, `range`] (the zero vector for `range` 0).
pub fn vector(range: f64) -> BoxedStrategy<Vec3> {
    if range == 0.0 || !range.is_finite() {
        return Just(Vec3::ZERO).boxed();
    }
    let r = range.abs();
    (-r..=r, -r..=r, -r..=r).prop_map(|(x, y, z)| Vec3::new(x, y, z)).boxed()
}

/// Unit vectors, uniform on the sphere.
pub fn unit_vector() -> impl Strategy<Value = Vec3> {
    (-1.0..=1.0f64, 0.0..std::f64::consts::TAU).prop_map(|(z, phi): (f64, f64)| {
        let s = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), z)
    })
}

/// Rotations: a random axis and an angle in [0, 2π).
pub fn rotation() -> impl Strategy<Value = Quat> {
    (unit_vector(), 0.0..std::f64::consts::TAU).prop_map(|(axis, angle)| Quat::from_axis_angle(axis, angle))
}

/// Values uniform in [lo, hi] (either order; exactly `lo` when the two are equal).
pub fn value(lo: f64, hi: f64) -> BoxedStrategy<f64> {
    let (a, b) = (lo.min(hi), lo.max(hi));
    if a == b || !(b - a).is_finite() {
        Just(a).boxed()
    } else {
        (a..=b).boxed()
    }
}

/// Where the two particles of a generated pair are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Separation {
    /// Centre distance |r| uniform in [lo, hi].
    Centres(f64, f64),
    /// Surface gap |r| − R_i − R_j uniform in [lo, hi] (negative: overlap).
    Surfaces(f64, f64),
}

/// A space of random pairs: which species meet, their radii and masses (per species), how far
/// apart, how fast and how fast they spin. Its [`PairSpace::strategy`] gives [`Pair`]s with
/// distinct random ids in either order.
///
/// ```
/// use dpd_core::Species;
/// use testkit::{PairSpace, Separation};
/// // Grains of species 1 (radius 2-4.5, mass 30-400) against fluid particles of species 0.
/// let space = PairSpace::new(2)
///     .species(&[Species(1)], &[Species(0)])
///     .radius(Species(1), 2.0, 4.5)
///     .mass(Species(1), 30.0, 400.0)
///     .separation(Separation::Centres(0.01, 7.0))
///     .speed(3.0);
/// # let _ = space.strategy();
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PairSpace {
    species_i: Vec<Species>,
    species_j: Vec<Species>,
    radii: Vec<(f64, f64)>,
    masses: Vec<(f64, f64)>,
    separation: Separation,
    speed: f64,
    spin: f64,
}

impl PairSpace {
    /// Pairs of any two of `species_count` species, radius 0, mass 1, centres 0.01 to 1 apart,
    /// relative velocity components within ±3, no spin.
    pub fn new(species_count: u16) -> Self {
        let all: Vec<Species> = (0..species_count.max(1)).map(Species).collect();
        Self {
            species_i: all.clone(),
            species_j: all,
            radii: vec![(0.0, 0.0); species_count.max(1) as usize],
            masses: vec![(1.0, 1.0); species_count.max(1) as usize],
            separation: Separation::Centres(0.01, 1.0),
            speed: 3.0,
            spin: 0.0,
        }
    }

    /// Particle i from `first`, particle j from `second` (empty lists keep the current ones).
    pub fn species(mut self, first: &[Species], second: &[Species]) -> Self {
        if !first.is_empty() {
            self.species_i = first.to_vec();
        }
        if !second.is_empty() {
            self.species_j = second.to_vec();
        }
        self
    }

    fn set(table: &mut Vec<(f64, f64)>, species: Species, range: (f64, f64), default: (f64, f64)) {
        if table.len() <= species.index() {
            table.resize(species.index() + 1, default);
        }
        table[species.index()] = range;
    }

    /// Radii of `species` uniform in [lo, hi].
    pub fn radius(mut self, species: Species, lo: f64, hi: f64) -> Self {
        Self::set(&mut self.radii, species, (lo, hi), (0.0, 0.0));
        self
    }

    /// Masses of `species` uniform in [lo, hi] (`f64::INFINITY` for walls).
    pub fn mass(mut self, species: Species, lo: f64, hi: f64) -> Self {
        Self::set(&mut self.masses, species, (lo, hi), (1.0, 1.0));
        self
    }

    /// How far apart the particles are.
    pub fn separation(mut self, separation: Separation) -> Self {
        self.separation = separation;
        self
    }

    /// Relative velocity components uniform within ±`speed`.
    pub fn speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }

    /// Angular velocity components of each particle uniform within ±`spin`.
    pub fn spin(mut self, spin: f64) -> Self {
        self.spin = spin;
        self
    }

    fn range(table: &[(f64, f64)], species: Species, default: (f64, f64)) -> (f64, f64) {
        table.get(species.index()).copied().unwrap_or(default)
    }

    /// The strategy that draws pairs from this space (|r| is kept above 1e-9).
    pub fn strategy(&self) -> BoxedStrategy<Pair> {
        let space = self.clone();
        let choose = (0..space.species_i.len(), 0..space.species_j.len());
        choose
            .prop_flat_map(move |(a, b)| {
                let (si, sj) = (space.species_i[a], space.species_j[b]);
                let (ri, rj) = (Self::range(&space.radii, si, (0.0, 0.0)), Self::range(&space.radii, sj, (0.0, 0.0)));
                let (mi, mj) = (Self::range(&space.masses, si, (1.0, 1.0)), Self::range(&space.masses, sj, (1.0, 1.0)));
                let bodies =
                    (Just((si, sj)), value(ri.0, ri.1), value(rj.0, rj.1), value(mi.0, mi.1), value(mj.0, mj.1));
                let motion = (vector(space.speed), vector(space.spin), vector(space.spin));
                let ids = (any::<u32>(), any::<u32>()).prop_filter("distinct ids", |(a, b)| a != b);
                (bodies, unit_vector(), 0.0..=1.0f64, motion, ids, Just(space.separation))
            })
            .prop_map(|(((si, sj), ri, rj, mi, mj), direction, fraction, (v, wi, wj), (id_i, id_j), separation)| {
                let dist = match separation {
                    Separation::Centres(lo, hi) => lo + fraction * (hi - lo),
                    Separation::Surfaces(lo, hi) => ri + rj + lo + fraction * (hi - lo),
                }
                .max(1e-9);
                let site = |index, id, species, mass, radius, angular_velocity| Site {
                    index,
                    id,
                    species,
                    mass,
                    radius,
                    angular_velocity,
                };
                Pair {
                    r: dist * direction,
                    dist,
                    v,
                    i: site(0, id_i, si, mi, ri, wi),
                    j: site(1, id_j, sj, mj, rj, wj),
                }
            })
            .boxed()
    }
}
