//! Checks of a stochastic kernel's random force, over many steps of its noise.
//!
//! Each sample is one step: the kernel's [`PairKernel::begin_step`] is called with that step
//! number (same seed and Δt), then the pair is evaluated with no history.

use dpd_core::{Domain, Pair, PairKernel, StepContext, Vec3};

use crate::violation::Violation;

/// The noise of one run: time step, seed and how many steps to sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseRun {
    /// Time step handed to the kernel.
    pub dt: f64,
    /// Master seed handed to the kernel.
    pub seed: u64,
    /// Steps sampled (0, 1, ..., steps − 1).
    pub steps: u64,
}

impl Default for NoiseRun {
    /// Δt = 0.01, seed 1, 4,000 steps (variance within ~±13 %, 6 standard errors).
    fn default() -> Self {
        Self { dt: 0.01, seed: 1, steps: 4000 }
    }
}

/// The force along r of `pair` at each step of `run`, and across it.
fn series<K: PairKernel>(kernel: &mut K, pair: &Pair, run: &NoiseRun) -> Result<Vec<(f64, Vec3)>, Violation> {
    let domain = Domain::periodic_cube(1.0).map_err(|e| Violation::for_pair("noise run", pair, e.to_string()))?;
    let e = pair.r / pair.dist;
    Ok((0..run.steps)
        .map(|step| {
            kernel.begin_step(&StepContext::new(step, run.dt, run.seed, &domain));
            let f = kernel.evaluate(pair, &mut K::History::default()).force;
            (f.dot(e), f)
        })
        .collect())
}

/// The force along r at each step.
fn along<K: PairKernel>(kernel: &mut K, pair: &Pair, run: &NoiseRun) -> Result<Vec<f64>, Violation> {
    Ok(series(kernel, pair, run)?.into_iter().map(|(a, _)| a).collect())
}

fn mean_and_variance(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (mean, x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0))
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let ((ma, va), (mb, vb)) = (mean_and_variance(a), mean_and_variance(b));
    let n = a.len().min(b.len());
    let covariance = (0..n).map(|k| (a[k] - ma) * (b[k] - mb)).sum::<f64>() / (n as f64 - 1.0);
    covariance / (va * vb).sqrt().max(f64::MIN_POSITIVE)
}

/// Noise symmetry: at every step of `run`, the pair seen from j (i and j exchanged, so the
/// noise is drawn with the ids in the other order) feels exactly the opposite force; and the
/// force does change from step to step (the kernel is stochastic at all).
pub fn noise_symmetry<K: PairKernel>(kernel: &mut K, pair: &Pair, run: &NoiseRun) -> Result<(), Violation> {
    const CHECK: &str = "noise symmetry";
    let forward = series(kernel, pair, run)?;
    let backward = series(kernel, &pair.swapped(), run)?;
    for (step, ((_, f_ij), (_, f_ji))) in forward.iter().zip(&backward).enumerate() {
        if (*f_ij + *f_ji).length() > crate::pair::ROUNDING * (f_ij.length() + f_ji.length()) {
            let detail = format!("at step {step} the force on i is {f_ij} but the force on j is {f_ji}");
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
    }
    let changes = forward.windows(2).filter(|w| w[0].1 != w[1].1).count();
    if changes * 2 < forward.len().saturating_sub(1) {
        let detail = format!("the force changed at only {changes} of {} steps: no noise", run.steps);
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    Ok(())
}

/// Noise statistics: over the steps of `run`, the force along r of `pair` has the variance
/// `expected_variance` (σ² w_R(r)² / Δt for DPD-type noise) within six standard errors
/// (√(2/N), exact for Gaussian noise, conservative for uniform); it is uncorrelated between
/// successive steps, and uncorrelated with the noise of a pair sharing particle i but not j
/// (|correlation| below 6/√N in both).
///
/// ```
/// use dpd_core::dpd::{DpdKernel, DpdPair};
/// use dpd_core::{Pair, Site, Species, Vec3};
/// use testkit::noise::{noise_statistics, NoiseRun};
/// let mut dpd = DpdKernel::fluid(DpdPair::new(25.0, 4.5, 1.0).unwrap(), 1.0).unwrap();
/// let site = |id| Site { index: id as usize, id, species: Species(0), mass: 1.0, radius: 0.0, angular_velocity: Vec3::ZERO };
/// let pair = Pair { r: Vec3::new(0.4, 0.0, 0.0), dist: 0.4, v: Vec3::ZERO, i: site(1), j: site(2) };
/// let run = NoiseRun::default();
/// // sigma^2 w_R^2 / dt with sigma^2 = 2 gamma k_BT and w_R = 1 - r / r_c.
/// let expected = 2.0 * 4.5 * 1.0 * 0.6f64.powi(2) / run.dt;
/// noise_statistics(&mut dpd, &pair, &run, expected).unwrap();
/// // A kernel with half the variance is caught.
/// assert!(noise_statistics(&mut dpd, &pair, &run, 2.0 * expected).is_err());
/// ```
pub fn noise_statistics<K: PairKernel>(
    kernel: &mut K,
    pair: &Pair,
    run: &NoiseRun,
    expected_variance: f64,
) -> Result<(), Violation> {
    const CHECK: &str = "noise statistics";
    let along_r = along(kernel, pair, run)?;
    if along_r.len() < 3 {
        return Err(Violation::for_pair(CHECK, pair, format!("{} steps are too few for statistics", along_r.len())));
    }
    let n = along_r.len() as f64;
    let (_, variance) = mean_and_variance(&along_r);
    if ((variance / expected_variance) - 1.0).abs() > 6.0 * (2.0 / n).sqrt() {
        let detail = format!("variance of the force along r {variance} over {n} steps, expected {expected_variance}");
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    let limit = 6.0 / n.sqrt();
    let lag = correlation(&along_r[1..], &along_r[..along_r.len() - 1]);
    if lag.abs() > limit {
        return Err(Violation::for_pair(CHECK, pair, format!("correlation {lag} between successive steps")));
    }
    let mut other = *pair;
    other.j.id = if pair.j.id ^ 1 == pair.i.id { pair.j.id ^ 2 } else { pair.j.id ^ 1 };
    let shared = correlation(&along_r, &along(kernel, &other, run)?);
    if shared.abs() > limit {
        let detail = format!(
            "correlation {shared} between the noise of pair ({}, {}) and pair ({}, {})",
            pair.i.id, pair.j.id, other.i.id, other.j.id
        );
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    Ok(())
}
