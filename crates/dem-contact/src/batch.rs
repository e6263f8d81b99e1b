//! The contact law over a batch of pairs, eight at a time in the lanes of AVX-512 registers
//! where the CPU has AVX-512F, four at a time in AVX registers where it has AVX2 (checked at run
//! time), one by one elsewhere: the batch's arrays are loaded a lane group at a time, resolved by
//! the one law of [`crate::contact`], and stored back, so every pair gets bitwise what
//! [`DemKernel::contact`] gives it alone.

use dpd_core::{BatchResults, PairBatch};

use crate::{ContactHistory, DemKernel};

/// Evaluates the pairs of `batch` with `histories` into `results`, as
/// [`dpd_core::evaluate_oriented`] with the kernel's `evaluate` would: in the widest lanes the
/// CPU and the kernel's [`LaneWidth`] allow, else one by one.
pub(crate) fn evaluate(
    kernel: &DemKernel,
    batch: &PairBatch,
    histories: &mut [ContactHistory],
    results: &mut BatchResults,
) {
    #[cfg(target_arch = "x86_64")]
    {
        use crate::LaneWidth;
        let width = kernel.lane_width();
        if width == LaneWidth::Widest && std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            return unsafe { x86::evaluate_avx512(kernel, batch, histories, results) };
        }
        if width != LaneWidth::One && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { x86::evaluate_avx2(kernel, batch, histories, results) };
        }
    }
    dpd_core::evaluate_one_by_one(kernel, batch, histories, results);
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use dpd_core::{BatchResults, PairBatch, Vec3, BATCH_CAPACITY};

    use crate::contact::{resolve, Coefficients, ContactInput, Memory};
    use crate::lanes::{F64x4, F64x8, Lanes, MAX_LANES, V3};
    use crate::{ContactHistory, DemKernel};

    const _: () = assert!(BATCH_CAPACITY.is_multiple_of(MAX_LANES), "a batch is a whole number of lane groups");

    /// [`super::evaluate`] four pairs at a time.
    ///
    /// # Safety
    /// The CPU supports AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn evaluate_avx2(
        kernel: &DemKernel,
        batch: &PairBatch,
        histories: &mut [ContactHistory],
        results: &mut BatchResults,
    ) {
        evaluate_in::<F64x4>(kernel, batch, histories, results);
    }

    /// [`super::evaluate`] eight pairs at a time.
    ///
    /// # Safety
    /// The CPU supports AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn evaluate_avx512(
        kernel: &DemKernel,
        batch: &PairBatch,
        histories: &mut [ContactHistory],
        results: &mut BatchResults,
    ) {
        evaluate_in::<F64x8>(kernel, batch, histories, results);
    }

    /// [`super::evaluate`] in lanes of `L`, inlined into the callers compiled for its
    /// instructions.
    #[inline(always)]
    fn evaluate_in<L: Lanes>(
        kernel: &DemKernel,
        batch: &PairBatch,
        histories: &mut [ContactHistory],
        results: &mut BatchResults,
    ) {
        let count = batch.len().min(histories.len());
        let rule = kernel.step_rule();
        for start in (0..count).step_by(L::LANES) {
            let used = (count - start).min(L::LANES);
            let lanes = |a: &[f64; BATCH_CAPACITY]| L::load(a, start);
            let vector = |a: &[[f64; BATCH_CAPACITY]; 3]| V3::new(lanes(&a[0]), lanes(&a[1]), lanes(&a[2]));
            // The law sees the lower id as i: a pair listed the other way round is evaluated
            // as given with its spring reversed (the law is odd under the exchange).
            let [id_i, id_j] = &batch.id;
            let mirrored =
                L::from_bits((0..L::LANES).fold(0, |bits, l| bits | u32::from(id_i[start + l] > id_j[start + l]) << l));
            // Lanes past the batch's end compute on whatever the batch holds there; their
            // results are not used.
            let memory = gather_memory::<L>(&histories[start..start + used]);
            let memory =
                Memory { displacement: V3::select(mirrored, -memory.displacement, memory.displacement), ..memory };
            let input = ContactInput {
                r: vector(&batch.r),
                dist: lanes(&batch.dist),
                v: vector(&batch.v),
                radius_i: lanes(&batch.radius[0]),
                radius_j: lanes(&batch.radius[1]),
                mass_i: lanes(&batch.mass[0]),
                mass_j: lanes(&batch.mass[1]),
                spin_i: vector(&batch.angular_velocity[0]),
                spin_j: vector(&batch.angular_velocity[1]),
                memory,
                coefficients: gather_coefficients::<L>(kernel, batch, start, used),
            };
            let out = resolve(&input, &rule);
            let force = out.normal_force + out.tangential_force;
            let store_vector = |a: &mut [[f64; BATCH_CAPACITY]; 3], v: V3<L>| {
                v.x.store(&mut a[0], start);
                v.y.store(&mut a[1], start);
                v.z.store(&mut a[2], start);
            };
            store_vector(&mut results.force, force);
            store_vector(&mut results.torque_i, out.torque_i);
            store_vector(&mut results.torque_j, out.torque_j);
            out.energy.store(&mut results.energy, start);
            input.r.dot(force).store(&mut results.virial, start);
            let memory = out.memory;
            let displacement = V3::select(mirrored, -memory.displacement, memory.displacement);
            let column = |v: L| {
                let mut out = [0.0; MAX_LANES];
                v.store(&mut out, 0);
                out
            };
            let (x, y, z) = (column(displacement.x), column(displacement.y), column(displacement.z));
            let (known, approach, force) =
                (L::bits(memory.has_previous), column(memory.previous_approach), column(memory.previous_normal_force));
            for (l, history) in histories[start..start + used].iter_mut().enumerate() {
                *history = ContactHistory {
                    displacement: Vec3::new(x[l], y[l], z[l]),
                    previous_approach: (known >> l & 1 == 1).then_some(approach[l]),
                    previous_normal_force: force[l],
                };
            }
        }
    }

    /// The memory of 1 to `L::LANES` contacts in lanes (lanes past them repeat the last one's,
    /// which is not used), put together in registers.
    #[inline(always)]
    fn gather_memory<L: Lanes>(histories: &[ContactHistory]) -> Memory<L> {
        let last = histories.len() - 1;
        let h = |l: usize| &histories[l.min(last)];
        let known = (0..histories.len()).fold(0, |bits, l| bits | u32::from(h(l).previous_approach.is_some()) << l);
        let displacement = |c: usize| L::from_fn(|l| h(l).displacement[c]);
        Memory {
            displacement: V3::new(displacement(0), displacement(1), displacement(2)),
            has_previous: L::from_bits(known),
            previous_approach: L::from_fn(|l| h(l).previous_approach.unwrap_or(0.0)),
            previous_normal_force: L::from_fn(|l| h(l).previous_normal_force),
        }
    }

    /// The laws of the `used` pairs of `batch` from `start` in lanes (the others repeat the
    /// first's). A group of one species pair, the usual case, reads its law once.
    #[inline(always)]
    fn gather_coefficients<L: Lanes>(
        kernel: &DemKernel,
        batch: &PairBatch,
        start: usize,
        used: usize,
    ) -> Coefficients<L> {
        let [si, sj] = &batch.species;
        let law = |l: usize| kernel.coefficients_of(si[start + l.min(used - 1)], sj[start + l.min(used - 1)]);
        let first = law(0);
        if (1..used).all(|l| si[start + l] == si[start] && sj[start + l] == sj[start]) {
            return splat(first);
        }
        let laws: [Coefficients<f64>; MAX_LANES] = std::array::from_fn(law);
        let value = |f: &dyn Fn(&Coefficients<f64>) -> f64| L::load(&laws.map(|c| f(&c)), 0);
        let flag = |f: &dyn Fn(&Coefficients<f64>) -> bool| {
            L::from_bits(laws.iter().take(L::LANES).enumerate().fold(0, |bits, (l, c)| bits | u32::from(f(c)) << l))
        };
        Coefficients {
            exists: flag(&|c| c.exists),
            immobile_i: flag(&|c| c.immobile_i),
            immobile_j: flag(&|c| c.immobile_j),
            normal_stiffness: value(&|c| c.normal_stiffness),
            tangential_stiffness: value(&|c| c.tangential_stiffness),
            friction: value(&|c| c.friction),
            damping: value(&|c| c.damping),
            by_restitution: flag(&|c| c.by_restitution),
            by_rate: flag(&|c| c.by_rate),
            explicit_tangential_damping: flag(&|c| c.explicit_tangential_damping),
            tangential_damping: value(&|c| c.tangential_damping),
        }
    }

    /// One law in every lane.
    #[inline(always)]
    fn splat<L: Lanes>(c: Coefficients<f64>) -> Coefficients<L> {
        Coefficients {
            exists: L::mask(c.exists),
            immobile_i: L::mask(c.immobile_i),
            immobile_j: L::mask(c.immobile_j),
            normal_stiffness: L::splat(c.normal_stiffness),
            tangential_stiffness: L::splat(c.tangential_stiffness),
            friction: L::splat(c.friction),
            damping: L::splat(c.damping),
            by_restitution: L::mask(c.by_restitution),
            by_rate: L::mask(c.by_rate),
            explicit_tangential_damping: L::mask(c.explicit_tangential_damping),
            tangential_damping: L::splat(c.tangential_damping),
        }
    }
}
