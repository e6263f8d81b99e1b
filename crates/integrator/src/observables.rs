//! Observables: temperature, pressure, radial distribution function, velocity profiles, block
//! averages.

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
///
/// ```
/// use integrator::observables::BlockAverage;
/// let mut series = BlockAverage::new();
/// for k in 0..100 {
///     series.push(1.0 + if k % 2 == 0 { 0.1 } else { -0.1 });
/// }
/// let e = series.estimate(5).unwrap();
/// assert!((e.mean - 1.0).abs() < 1e-12 && e.error < 1e-12);
/// ```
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
        self.cells.build(particles, domain, &spec, self.r_max, &mut self.list);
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
        // Pairs per ideal-gas shell: N (N - 1) / V, as LAMMPS `compute rdf` normalises.
        let n = particles.len() as f64;
        self.density_sum += n * (n - 1.0) / domain.volume();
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
    pub fn highest_bin(&self) -> (f64, f64) {
        self.g().into_iter().fold((0.0, 0.0), |best, p| if p.1 > best.1 { p } else { best })
    }

    /// Position and height of the main peak from a least-squares parabola through the bins
    /// within `half_width` of the highest bin (less biased by bin noise than the highest bin).
    pub fn fitted_peak(&self, half_width: f64) -> (f64, f64) {
        let g = self.g();
        let (r_max, g_max) = self.highest_bin();
        let near: Vec<(f64, f64)> = g.into_iter().filter(|(r, _)| (r - r_max).abs() <= half_width).collect();
        // Normal equations of g = c0 + c1 u + c2 u², u = r - r_max.
        let mut m = [[0.0f64; 3]; 3];
        let mut b = [0.0f64; 3];
        for &(r, y) in &near {
            let u = r - r_max;
            let powers = [1.0, u, u * u];
            for row in 0..3 {
                b[row] += powers[row] * y;
                for col in 0..3 {
                    m[row][col] += powers[row] * powers[col];
                }
            }
        }
        match solve3(m, b) {
            Some([c0, c1, c2]) if c2 < 0.0 && near.len() >= 3 => {
                let u = -c1 / (2.0 * c2);
                (r_max + u, c0 + c1 * u + c2 * u * u)
            }
            _ => (r_max, g_max),
        }
    }
}

/// Solves a 3 x 3 linear system by Cramer's rule; `None` if singular.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-300 {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for row in 0..3 {
            mk[row][k] = b[row];
        }
        *xk = det(mk) / d;
    }
    Some(x)
}

/// Samples temperature, pressure and g(r) along a run: the measurement loop of a fluid
/// validation, shared by the examples and the tests.
#[derive(Debug, Clone)]
pub struct ThermoSampler {
    every: u64,
    rdf_every: u64,
    /// Kinetic temperature series.
    pub temperature: BlockAverage,
    /// Pressure series (kinetic + full virial).
    pub pressure: BlockAverage,
    /// Radial distribution function.
    pub rdf: RadialDistribution,
    stepping: std::time::Duration,
}

impl ThermoSampler {
    /// Samples T and p every `every` steps (>= 1) and g(r) every `rdf_every` steps (0 = never).
    pub fn new(every: u64, rdf_every: u64, rdf: RadialDistribution) -> Self {
        Self {
            every: every.max(1),
            rdf_every,
            temperature: BlockAverage::new(),
            pressure: BlockAverage::new(),
            rdf,
            stepping: std::time::Duration::ZERO,
        }
    }

    /// Advances `sim` by `steps` steps, sampling along the way; `progress` is called after every
    /// sample with the number of steps done.
    pub fn run(
        &mut self,
        sim: &mut crate::Simulation,
        steps: u64,
        mut progress: impl FnMut(u64, &crate::Simulation),
    ) -> Result<(), crate::SimError> {
        let mut done = 0;
        while done < steps {
            let chunk = self.every.min(steps - done);
            let t0 = std::time::Instant::now();
            sim.run(chunk)?;
            self.stepping += t0.elapsed();
            done += chunk;
            self.temperature.push(sim.temperature());
            self.pressure.push(sim.pressure());
            if self.rdf_every > 0 && sim.step().is_multiple_of(self.rdf_every) {
                self.rdf.sample(sim.particles(), sim.domain())?;
            }
            progress(done, sim);
        }
        Ok(())
    }

    /// Wall time spent stepping (not sampling) so far.
    pub fn stepping_time(&self) -> std::time::Duration {
        self.stepping
    }
}

/// The mean of one velocity component in slabs along an axis (a flow profile), accumulated over
/// samples.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityProfile {
    component: usize,
    axis: usize,
    sums: Vec<f64>,
    counts: Vec<u64>,
}

impl VelocityProfile {
    /// Velocity component `component` averaged in `bins` (≥ 1) equal slabs along `axis` (axes
    /// 0, 1, 2 = x, y, z).
    pub fn new(component: usize, axis: usize, bins: usize) -> Result<Self, CoreError> {
        if component > 2 || axis > 2 {
            return Err(CoreError::OutOfRange {
                field: "profile axis",
                value: component.max(axis) as f64,
                allowed: "0, 1 or 2",
            });
        }
        if bins == 0 {
            return Err(CoreError::OutOfRange { field: "profile bins", value: 0.0, allowed: ">= 1" });
        }
        Ok(Self { component, axis, sums: vec![0.0; bins], counts: vec![0; bins] })
    }

    /// Adds the particles of the species in `species` to the profile.
    pub fn sample(&mut self, particles: &Particles, domain: &Domain, species: SpeciesSet) {
        let (lo, length) = (domain.lo()[self.axis], domain.lengths()[self.axis]);
        let bins = self.sums.len();
        for ((x, v), s) in particles.positions().iter().zip(particles.velocities()).zip(particles.species()) {
            if species.contains(*s) {
                let u = (domain.wrap(*x)[self.axis] - lo) / length;
                let k = ((u * bins as f64) as usize).min(bins - 1);
                self.sums[k] += v[self.component];
                self.counts[k] += 1;
            }
        }
    }

    /// (slab centre, mean velocity) per slab; slabs never visited give 0.
    pub fn profile(&self, domain: &Domain) -> Vec<(f64, f64)> {
        let (lo, length) = (domain.lo()[self.axis], domain.lengths()[self.axis]);
        let width = length / self.sums.len() as f64;
        self.sums
            .iter()
            .zip(&self.counts)
            .enumerate()
            .map(|(k, (&s, &c))| (lo + (k as f64 + 0.5) * width, if c > 0 { s / c as f64 } else { 0.0 }))
            .collect()
    }
}
