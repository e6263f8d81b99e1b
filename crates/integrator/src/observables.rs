//! Observables: temperature, pressure, radial distribution function, block averages.

use dpd_core::neighbor::{CellList, ChannelSpec, PairList, SpeciesSet};
use dpd_core::{CoreError, Domain, Particles};

/// Kinetic temperature k_BT = 2K / (3N - 3): the total momentum is conserved, so three degrees of
/// freedom are removed (LAMMPS `compute temp` convention). Zero for fewer than two particles.
pub fn kinetic_temperature(particles: &Particles) -> f64 {
    let n = particles.len();
    if n < 2 {
        return 0.0;
    }
    2.0 * particles.kinetic_energy() / (3.0 * (n as f64 - 1.0))
}

/// Virial pressure p = (2K + W) / 3V from kinetic energy K and virial W = Σ r_ij · F_ij.
pub fn virial_pressure(kinetic_energy: f64, virial: f64, volume: f64) -> f64 {
    (2.0 * kinetic_energy + virial) / (3.0 * volume)
}

/// A mean with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Sample mean.
    pub mean: f64,
    /// Standard error of the mean.
    pub error: f64,
}

/// A time series whose mean gets an error bar by block averaging: the series is cut into
/// `blocks` equal consecutive blocks and the error is the standard deviation of the block means
/// over √blocks (valid when a block is much longer than the correlation time).
#[derive(Debug, Clone, Default)]
pub struct BlockAverage {
    samples: Vec<f64>,
}

impl BlockAverage {
    /// An empty series.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a sample.
    pub fn push(&mut self, x: f64) {
        self.samples.push(x);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The samples.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// Mean and block-averaged standard error with `blocks` blocks (>= 2; samples beyond a
    /// multiple of the block length are dropped from the error, not the mean).
    pub fn estimate(&self, blocks: usize) -> Result<Estimate, CoreError> {
        let n = self.samples.len();
        if blocks < 2 || n < blocks {
            return Err(CoreError::OutOfRange {
                field: "block count",
                value: blocks as f64,
                allowed: ">= 2 and <= the number of samples",
            });
        }
        let mean = self.samples.iter().sum::<f64>() / n as f64;
        let len = n / blocks;
        let means: Vec<f64> =
            self.samples[..len * blocks].chunks(len).map(|c| c.iter().sum::<f64>() / len as f64).collect();
        let m = means.iter().sum::<f64>() / blocks as f64;
        let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (blocks as f64 - 1.0);
        Ok(Estimate { mean, error: (var / blocks as f64).sqrt() })
    }
}

/// Radial distribution function g(r) accumulated over snapshots, from a linked-cell pair search.
#[derive(Debug, Clone)]
pub struct RadialDistribution {
    r_max: f64,
    counts: Vec<f64>,
    density_sum: f64,
    samples: usize,
    cells: CellList,
    list: PairList,
}

impl RadialDistribution {
    /// `bins` bins on (0, r_max).
    pub fn new(r_max: f64, bins: usize) -> Result<Self, CoreError> {
        dpd_core::error::require_positive("r_max", r_max)?;
        if bins == 0 {
            return Err(CoreError::OutOfRange { field: "bins", value: 0.0, allowed: ">= 1" });
        }
        Ok(Self {
            r_max,
            counts: vec![0.0; bins],
            density_sum: 0.0,
            samples: 0,
            cells: CellList::new(),
            list: PairList::default(),
        })
    }

    /// Adds one snapshot (all particles, all species).
    pub fn sample(&mut self, particles: &Particles, domain: &Domain) -> Result<(), CoreError> {
        let spec = ChannelSpec::within(SpeciesSet::ALL, self.r_max);
        spec.validate(domain)?;
        self.cells.build(particles.positions(), particles.species(), domain, &spec, self.r_max, &mut self.list);
        let x = particles.positions();
        let bins = self.counts.len();
        let scale = bins as f64 / self.r_max;
        for (i, j) in self.list.iter() {
            let r = domain.minimum_image(x[i as usize] - x[j as usize]).length();
            let b = (r * scale) as usize;
            if b < bins {
                self.counts[b] += 2.0;
            }
        }
        let n = particles.len() as f64;
        self.density_sum += n * n / domain.volume();
        self.samples += 1;
        Ok(())
    }

    /// (bin centre r, g(r)) for every bin.
    pub fn g(&self) -> Vec<(f64, f64)> {
        let dr = self.r_max / self.counts.len() as f64;
        self.counts
            .iter()
            .enumerate()
            .map(|(b, &c)| {
                let (r0, r1) = (b as f64 * dr, (b + 1) as f64 * dr);
                let shell = 4.0 / 3.0 * std::f64::consts::PI * (r1.powi(3) - r0.powi(3));
                let ideal = self.density_sum * shell;
                (0.5 * (r0 + r1), if ideal > 0.0 { c / ideal } else { 0.0 })
            })
            .collect()
    }

    /// Position and height of the highest bin.
    pub fn first_peak(&self) -> (f64, f64) {
        self.g().into_iter().fold((0.0, 0.0), |best, p| if p.1 > best.1 { p } else { best })
    }
}
