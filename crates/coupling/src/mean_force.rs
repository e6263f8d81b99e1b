//! Cancelling the fluid-mediated mean force between grains.
//!
//! Each grain keeps the fluid out of a shell r_S < r < r_cut (Eq. 20: 0.67 thick at r_S = 1.2,
//! 0.89 at r_S = 2.07). When two shells overlap, the fluid pushes the grains together with about
//! its pressure times the overlap's cross-section: a depletion attraction of the DPD model that
//! the real liquid, whose molecules are ångströms across, does not have. For two HDPE grains of
//! r_S = 1.2 at contact in the seed's ethanol (a = 95/3, ρ = 3, a_SL = 775.8) it is 85 k_BT per
//! DPD length, 900 times the grain's buoyant weight in the default preset: grains that touch
//! stay together, and the suspension settles as flocs (docs/physics.md).
//!
//! [`MeanForceCorrection`] adds, between grains, the opposite of that static mean force as
//! measured with two grains held fixed in the fluid (a [`MeanForceTable`] per species pair, in
//! the surface gap s = d − r_i − r_j). It is conservative and central; the fluid's dynamic
//! forces (drag, lubrication through the dissipative force) are untouched, as the table holds
//! only the mean force between grains at rest. Grains of other sizes than the table's get the
//! table scaled by the Derjaguin factor R_i R_j / (R_i + R_j) relative to the table's own.

use std::sync::Arc;

use dpd_core::error::{require_positive, CoreError, Result};
use dpd_core::{Pair, PairKernel, PairResult, RadiusCutoff, Species};

/// The mean force the fluid exerts between two grains at rest against their surface gap:
/// positive pushes them apart. Linear between nodes, zero beyond the last node, and the first
/// node's value below it (overlapping grains).
#[derive(Debug, Clone, PartialEq)]
pub struct MeanForceTable {
    gaps: Vec<f64>,
    forces: Vec<f64>,
    /// Energy of the opposite force (the correction) at each node: ∫ from the node to the end.
    energies: Vec<f64>,
    reduced_radius: f64,
}

impl MeanForceTable {
    /// A table of `forces` (DPD force units) at increasing surface `gaps` (≥ 0, DPD lengths),
    /// measured for grains of radii `radii`; the force at the last gap must be 0 (pass the gap
    /// where the fluid no longer couples the grains, typically the two shells plus one fluid
    /// cutoff), so that the correction vanishes continuously at its range.
    pub fn new(gaps: Vec<f64>, forces: Vec<f64>, radii: (f64, f64)) -> Result<Self> {
        let (a, b) = (require_positive("table radius", radii.0)?, require_positive("table radius", radii.1)?);
        if gaps.len() < 2 || gaps.len() != forces.len() {
            return Err(CoreError::OutOfRange {
                field: "mean-force table length",
                value: gaps.len() as f64,
                allowed: ">= 2, as many forces as gaps",
            });
        }
        if !gaps.iter().all(|g| g.is_finite()) || gaps[0] < 0.0 || gaps.windows(2).any(|w| w[1] <= w[0]) {
            return Err(CoreError::OutOfRange {
                field: "mean-force table gap",
                value: gaps[0],
                allowed: "finite, >= 0 and strictly increasing",
            });
        }
        if let Some(f) = forces.iter().find(|f| !f.is_finite()) {
            return Err(CoreError::OutOfRange { field: "mean-force table force", value: *f, allowed: "finite" });
        }
        if forces[forces.len() - 1] != 0.0 {
            return Err(CoreError::OutOfRange {
                field: "mean-force table force at the last gap",
                value: forces[forces.len() - 1],
                allowed: "0 (the correction must vanish at its range)",
            });
        }
        // The correction's force is −F; its energy at s is ∫_s^end (−F) ds'.
        let mut energies = vec![0.0; gaps.len()];
        for k in (0..gaps.len() - 1).rev() {
            energies[k] = energies[k + 1] - 0.5 * (forces[k] + forces[k + 1]) * (gaps[k + 1] - gaps[k]);
        }
        Ok(Self { gaps, forces, energies, reduced_radius: a * b / (a + b) })
    }

    /// The gaps of the nodes.
    pub fn gaps(&self) -> &[f64] {
        &self.gaps
    }

    /// The mean forces at the nodes.
    pub fn forces(&self) -> &[f64] {
        &self.forces
    }

    /// The gap beyond which the table is zero.
    pub fn range(&self) -> f64 {
        self.gaps[self.gaps.len() - 1]
    }

    /// The mean force at gap `s` and the energy of its opposite (the correction's potential).
    pub fn force_and_correction_energy(&self, s: f64) -> (f64, f64) {
        let (first, last) = (self.gaps[0], self.range());
        if s.is_nan() || s >= last {
            return (0.0, 0.0);
        }
        if s <= first {
            // Constant force below the first node: the energy grows linearly into the overlap.
            return (self.forces[0], self.energies[0] + self.forces[0] * (s - first));
        }
        let k = self.gaps.partition_point(|&g| g <= s) - 1;
        let (s0, s1) = (self.gaps[k], self.gaps[k + 1]);
        let (f0, f1) = (self.forces[k], self.forces[k + 1]);
        let t = (s - s0) / (s1 - s0);
        let force = f0 + t * (f1 - f0);
        // Energy of −F from s to s1 plus the energy at s1.
        let energy = self.energies[k + 1] - 0.5 * (force + f1) * (s1 - s);
        (force, energy)
    }
}

/// The opposite of the measured fluid-mediated mean force between grains, per species pair.
///
/// ```
/// use coupling::mean_force::{MeanForceCorrection, MeanForceTable};
/// use dpd_core::Species;
/// // An attraction of 80 at contact fading to 0 at a gap of 1, for grains of radius 1.2.
/// let table = MeanForceTable::new(vec![0.0, 1.0], vec![-80.0, 0.0], (1.2, 1.2)).unwrap();
/// let correction = MeanForceCorrection::new(2)
///     .unwrap()
///     .with_table(Species(1), Species(1), table, (1.4, 1.4))
///     .unwrap();
/// // At a gap of 0.5 it pushes two such grains apart with 40.
/// assert!((correction.push(Species(1), Species(1), 0.5, 1.2, 1.2) - 40.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct MeanForceCorrection {
    species_count: u16,
    tables: Vec<Option<Arc<MeanForceTable>>>,
    cutoffs: Vec<Option<f64>>,
    range: f64,
}

impl MeanForceCorrection {
    /// A correction for `species_count` species with no tables yet (no pair corrected).
    pub fn new(species_count: u16) -> Result<Self> {
        if species_count == 0 || species_count > 64 {
            return Err(CoreError::OutOfRange {
                field: "species_count",
                value: species_count as f64,
                allowed: "1 to 64",
            });
        }
        let n = species_count as usize;
        Ok(Self { species_count, tables: vec![None; n * n], cutoffs: vec![None; n * n], range: 0.0 })
    }

    /// Corrects pairs of species `a` and `b` (either order) with `table`; `largest_radii` are
    /// the largest grains of the two species in the run (they set the neighbour range).
    pub fn with_table(
        mut self,
        a: Species,
        b: Species,
        table: MeanForceTable,
        largest_radii: (f64, f64),
    ) -> Result<Self> {
        let reach = require_positive("largest radius", largest_radii.0)?
            + require_positive("largest radius", largest_radii.1)?
            + table.range();
        let n = self.species_count as usize;
        for s in [a, b] {
            if s.index() >= n {
                return Err(CoreError::OutOfRange {
                    field: "mean-force correction species",
                    value: s.index() as f64,
                    allowed: "below the kernel's species_count",
                });
            }
        }
        self.range = self.range.max(table.range());
        let table = Arc::new(table);
        self.tables[a.index() * n + b.index()] = Some(table.clone());
        self.tables[b.index() * n + a.index()] = Some(table);
        self.cutoffs[a.index() * n + b.index()] = Some(reach);
        self.cutoffs[b.index() * n + a.index()] = Some(reach);
        Ok(self)
    }

    /// The table of a species pair, if corrected.
    pub fn table(&self, a: Species, b: Species) -> Option<&MeanForceTable> {
        let n = self.species_count as usize;
        self.tables.get(a.index() * n + b.index())?.as_deref()
    }

    /// The correction's push (positive: apart) between grains of species `a`, `b` with radii
    /// `r_i`, `r_j` at surface gap `s` (0 for uncorrected pairs).
    pub fn push(&self, a: Species, b: Species, s: f64, r_i: f64, r_j: f64) -> f64 {
        self.table(a, b).map_or(0.0, |t| -t.force_and_correction_energy(s).0 * scale(t, r_i, r_j))
    }
}

/// The Derjaguin factor of radii `a`, `b` against the table's own.
fn scale(table: &MeanForceTable, a: f64, b: f64) -> f64 {
    a * b / ((a + b) * table.reduced_radius)
}

impl PairKernel for MeanForceCorrection {
    type History = ();
    const CENTRAL: bool = true;

    fn species_count(&self) -> u16 {
        self.species_count
    }

    /// The largest grains' radii plus the table's range; the adapter's radius rule cuts each
    /// pair at R_i + R_j + the longest table's range.
    fn cutoff(&self, a: Species, b: Species) -> Option<f64> {
        let n = self.species_count as usize;
        *self.cutoffs.get(a.index() * n + b.index())?
    }

    fn radius_cutoff(&self) -> Option<RadiusCutoff> {
        Some(RadiusCutoff { slope: 1.0, offset: self.range })
    }

    fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
        let Some(table) = self.table(pair.i.species, pair.j.species) else { return PairResult::default() };
        if pair.dist.is_nan() || pair.dist <= 0.0 {
            return PairResult::default();
        }
        let s = pair.dist - pair.i.radius - pair.j.radius;
        let (mean, energy) = table.force_and_correction_energy(s);
        let k = scale(table, pair.i.radius, pair.j.radius);
        let push = -mean * k;
        PairResult {
            force: push * pair.r / pair.dist,
            energy: energy * k,
            virial: push * pair.dist,
            ..Default::default()
        }
    }
}
