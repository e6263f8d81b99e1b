//! Pairs and their results in structure-of-arrays form, for kernels that evaluate several
//! pairs at once ([`crate::PairKernel::evaluate_batch`]): one array per quantity, so a kernel
//! loads the same quantity of consecutive pairs with one vector instruction.

use crate::error::{CoreError, Result};
use crate::pair::{Pair, PairResult, Site};
use crate::particles::Species;
use crate::Vec3;

/// The most pairs a batch holds (a multiple of 8, so groups of 8, 4 or 2 lanes tile it).
pub const BATCH_CAPACITY: usize = 32;

/// Up to [`BATCH_CAPACITY`] pairs, each quantity in its own array (entry k is pair k). Entries
/// from [`PairBatch::len`] to the capacity hold arbitrary values of earlier batches (or zeros):
/// a kernel may compute on them in its vector lanes but must not use the results.
#[derive(Debug, Clone)]
pub struct PairBatch {
    len: usize,
    /// x_i − x_j (minimum image), per component.
    pub r: [[f64; BATCH_CAPACITY]; 3],
    /// |r|.
    pub dist: [f64; BATCH_CAPACITY],
    /// v_i − v_j, per component.
    pub v: [[f64; BATCH_CAPACITY]; 3],
    /// Storage indices of i and j.
    pub index: [[usize; BATCH_CAPACITY]; 2],
    /// Stable ids of i and j.
    pub id: [[u32; BATCH_CAPACITY]; 2],
    /// Species of i and j.
    pub species: [[Species; BATCH_CAPACITY]; 2],
    /// Masses of i and j.
    pub mass: [[f64; BATCH_CAPACITY]; 2],
    /// Radii of i and j.
    pub radius: [[f64; BATCH_CAPACITY]; 2],
    /// Angular velocities of i and j, per component (zero for central kernels).
    pub angular_velocity: [[[f64; BATCH_CAPACITY]; 3]; 2],
}

impl Default for PairBatch {
    fn default() -> Self {
        Self {
            len: 0,
            r: [[0.0; BATCH_CAPACITY]; 3],
            dist: [0.0; BATCH_CAPACITY],
            v: [[0.0; BATCH_CAPACITY]; 3],
            index: [[0; BATCH_CAPACITY]; 2],
            id: [[0; BATCH_CAPACITY]; 2],
            species: [[Species(0); BATCH_CAPACITY]; 2],
            mass: [[0.0; BATCH_CAPACITY]; 2],
            radius: [[0.0; BATCH_CAPACITY]; 2],
            angular_velocity: [[[0.0; BATCH_CAPACITY]; 3]; 2],
        }
    }
}

impl PairBatch {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// The batch of `pairs`, or None if they are more than [`BATCH_CAPACITY`].
    ///
    /// ```
    /// use dpd_core::{Pair, PairBatch, Site, Species, Vec3};
    /// let site = |index, id| Site { index, id, species: Species(0), mass: 1.0, radius: 0.5, angular_velocity: Vec3::ZERO };
    /// let pair = Pair { r: Vec3::X, dist: 1.0, v: Vec3::ZERO, i: site(0, 7), j: site(1, 3) };
    /// let mut batch = PairBatch::of(&[pair, pair.swapped()]).unwrap();
    /// assert_eq!((batch.len(), batch.pair(1)), (2, pair.swapped()));
    /// while batch.push(&pair).is_ok() {}
    /// assert!(batch.is_full() && PairBatch::of(&[pair; 33]).is_none());
    /// ```
    pub fn of(pairs: &[Pair]) -> Option<Self> {
        let mut batch = Self::new();
        for pair in pairs {
            batch.push(pair).ok()?;
        }
        Some(batch)
    }

    /// How many pairs it holds.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether it holds [`BATCH_CAPACITY`] pairs.
    pub fn is_full(&self) -> bool {
        self.len == BATCH_CAPACITY
    }

    /// Empties it.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends `pair`; an error if the batch is full.
    pub fn push(&mut self, pair: &Pair) -> Result<()> {
        if self.is_full() {
            return Err(CoreError::OutOfRange {
                field: "pairs in a PairBatch",
                value: (BATCH_CAPACITY + 1) as f64,
                allowed: "at most BATCH_CAPACITY (32)",
            });
        }
        self.put_parts(self.len, pair.r, pair.dist, pair.v, &pair.i, &pair.j);
        self.len += 1;
        Ok(())
    }

    /// Sets entry `k` to the pair of separation `r`, distance `dist` and relative velocity `v`
    /// between `i` and `j` (a [`Pair`] not made), leaving the length to [`PairBatch::set_len`]
    /// (a loop that fills entries in turn then keeps its count in a register).
    ///
    /// # Panics
    /// If `k` is not below [`BATCH_CAPACITY`].
    #[inline(always)]
    pub(crate) fn put_parts(&mut self, k: usize, r: Vec3, dist: f64, v: Vec3, i: &Site, j: &Site) {
        assert!(k < BATCH_CAPACITY, "PairBatch::put_parts past the capacity");
        (self.r[0][k], self.r[1][k], self.r[2][k]) = (r.x, r.y, r.z);
        self.dist[k] = dist;
        (self.v[0][k], self.v[1][k], self.v[2][k]) = (v.x, v.y, v.z);
        for (side, site) in [i, j].into_iter().enumerate() {
            self.index[side][k] = site.index;
            self.id[side][k] = site.id;
            self.species[side][k] = site.species;
            self.mass[side][k] = site.mass;
            self.radius[side][k] = site.radius;
            let w = site.angular_velocity;
            let spin = &mut self.angular_velocity[side];
            (spin[0][k], spin[1][k], spin[2][k]) = (w.x, w.y, w.z);
        }
    }

    /// Sets the length to `len` (entries below it set by [`PairBatch::put_parts`]).
    ///
    /// # Panics
    /// If `len` is above [`BATCH_CAPACITY`].
    #[inline(always)]
    pub(crate) fn set_len(&mut self, len: usize) {
        assert!(len <= BATCH_CAPACITY, "PairBatch::set_len past the capacity");
        self.len = len;
    }

    /// Pair `k` (below [`PairBatch::len`]).
    ///
    /// # Panics
    /// If `k` is not below the capacity.
    #[inline(always)]
    pub fn pair(&self, k: usize) -> Pair {
        let vector = |a: &[[f64; BATCH_CAPACITY]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
        let site = |side: usize| Site {
            index: self.index[side][k],
            id: self.id[side][k],
            species: self.species[side][k],
            mass: self.mass[side][k],
            radius: self.radius[side][k],
            angular_velocity: vector(&self.angular_velocity[side]),
        };
        Pair { r: vector(&self.r), dist: self.dist[k], v: vector(&self.v), i: site(0), j: site(1) }
    }
}

/// The results of a [`PairBatch`], each quantity in its own array (entry k is pair k's
/// [`PairResult`]).
#[derive(Debug, Clone, Default)]
pub struct BatchResults {
    /// Force on i, per component.
    pub force: [[f64; BATCH_CAPACITY]; 3],
    /// Torque on i, per component.
    pub torque_i: [[f64; BATCH_CAPACITY]; 3],
    /// Torque on j, per component.
    pub torque_j: [[f64; BATCH_CAPACITY]; 3],
    /// Potential energy.
    pub energy: [f64; BATCH_CAPACITY],
    /// Virial r · F.
    pub virial: [f64; BATCH_CAPACITY],
}

impl BatchResults {
    /// Result `k`.
    ///
    /// # Panics
    /// If `k` is not below [`BATCH_CAPACITY`].
    #[inline(always)]
    pub fn get(&self, k: usize) -> PairResult {
        let vector = |a: &[[f64; BATCH_CAPACITY]; 3]| Vec3::new(a[0][k], a[1][k], a[2][k]);
        PairResult {
            force: vector(&self.force),
            torque_i: vector(&self.torque_i),
            torque_j: vector(&self.torque_j),
            energy: self.energy[k],
            virial: self.virial[k],
        }
    }

    /// Sets result `k`.
    ///
    /// # Panics
    /// If `k` is not below [`BATCH_CAPACITY`].
    #[inline(always)]
    pub fn set(&mut self, k: usize, result: &PairResult) {
        let put = |a: &mut [[f64; BATCH_CAPACITY]; 3], v: Vec3| (a[0][k], a[1][k], a[2][k]) = (v.x, v.y, v.z);
        put(&mut self.force, result.force);
        put(&mut self.torque_i, result.torque_i);
        put(&mut self.torque_j, result.torque_j);
        self.energy[k] = result.energy;
        self.virial[k] = result.virial;
    }
}
