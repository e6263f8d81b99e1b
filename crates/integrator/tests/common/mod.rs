//! Kernels shared by the integrator's tests.

use dpd_core::{Pair, PairKernel, PairResult, Species};

/// A linear spring of stiffness k between all pairs closer than 2: F = −k r (rest length 0).
pub struct Spring {
    /// Stiffness k.
    pub k: f64,
}

impl PairKernel for Spring {
    type History = ();
    fn species_count(&self) -> u16 {
        1
    }
    fn cutoff(&self, _: Species, _: Species) -> Option<f64> {
        Some(2.0)
    }
    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        PairResult {
            force: -self.k * pair.r,
            energy: 0.5 * self.k * pair.dist * pair.dist,
            virial: -self.k * pair.dist * pair.dist,
            ..Default::default()
        }
    }
}
