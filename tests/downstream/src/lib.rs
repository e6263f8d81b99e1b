//! A grain adhesion law written against dpdem's public API: an attraction of `strength` at
//! contact that falls linearly to zero at a surface gap of `range` (a crude van der Waals or
//! liquid-bridge cohesion), to be summed with dpdem's DEM contacts.

use dpdem::core::{Pair, PairKernel, PairResult, RadiusCutoff, Species};

/// Adhesion between grains of any of `species` species with radii up to `max_radius`.
#[derive(Debug, Clone, Copy)]
pub struct Adhesion {
    /// Number of species (all of them adhere).
    pub species: u16,
    /// Attraction at contact and in overlap (force units).
    pub strength: f64,
    /// Surface gap at which it ends (length).
    pub range: f64,
    /// The largest grain radius (sets the neighbour cutoff).
    pub max_radius: f64,
}

impl PairKernel for Adhesion {
    type History = ();

    fn species_count(&self) -> u16 {
        self.species
    }

    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(2.0 * self.max_radius + self.range)
    }

    fn radius_cutoff(&self) -> Option<RadiusCutoff> {
        Some(RadiusCutoff { slope: 1.0, offset: self.range })
    }

    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        let gap = pair.dist - pair.i.radius - pair.j.radius;
        if gap >= self.range || pair.dist <= 0.0 {
            return PairResult::default();
        }
        // U(s) = -f0 L/2 (1 - s/L)^2 for 0 <= s < L, continued linearly (constant pull) in overlap.
        let (f0, l) = (self.strength, self.range);
        let (pull, energy) = if gap >= 0.0 {
            (f0 * (1.0 - gap / l), -0.5 * f0 * l * (1.0 - gap / l).powi(2))
        } else {
            (f0, -0.5 * f0 * l + f0 * gap)
        };
        let force = -pull * pair.r / pair.dist;
        PairResult { force, energy, virial: pair.r.dot(force), ..Default::default() }
    }
}
