//! Checks of one pair: each function evaluates the kernel on the pair (and on transformed
//! copies of it) and returns the first property broken.
//!
//! Kernels with history are evaluated twice in a row where it matters, the second time with
//! the history the first evaluation left, so a history kept in the wrong frame is caught too.
//! The tolerances are rounding-level ([`ROUNDING`]) except for the finite-difference gradient
//! ([`potential`]).

use dpd_core::{evaluate_oriented, BatchResults, Pair, PairBatch, PairKernel, PairResult, Quat, Vec3, BATCH_CAPACITY};

use crate::violation::Violation;

/// Relative tolerance of the identities that hold exactly in real arithmetic.
pub const ROUNDING: f64 = 1e-9;

/// What a law claims about itself, which decides the checks [`check_pair`] runs.
/// The default claims only non-negative dissipation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claims {
    /// The force is along r and there are no torques.
    pub central: bool,
    /// With the pair at rest (no relative velocity, no spin) the force is −∇U of the energy
    /// the kernel reports: only for laws without noise (a stochastic law with k_BT = 0).
    pub potential: bool,
    /// The velocity-dependent part of the force does no positive work: true for laws that are
    /// functions of the instantaneous state (a dashpot, DPD's dissipative force). Not for a law
    /// averaged over the time step (DEM's `ContactTiming::WithinStep`: its spring acts over the
    /// part of the step in contact, which depends on the velocity), nor with a stored elastic
    /// history (a tangential spring may release its energy): check those with a fresh contact.
    pub dissipative: bool,
    /// The Coulomb bound |F_t| ≤ μ |F_n| with this μ.
    pub friction: Option<f64>,
}

impl Default for Claims {
    fn default() -> Self {
        Self { central: false, potential: false, dissipative: true, friction: None }
    }
}

impl Claims {
    /// A central law with an energy (DPD conservative part, Lennard-Jones, Morse, ...).
    pub fn central_potential() -> Self {
        Self { central: true, potential: true, ..Self::default() }
    }

    /// A central law whose force is not the gradient of its energy (it has noise or friction).
    pub fn central() -> Self {
        Self { central: true, ..Self::default() }
    }
}

/// Runs every check the law claims: always [`third_law`], [`angular_momentum`], [`cutoff`],
/// [`rotation_invariance`] (by a fixed, generic rotation), [`storage_independence`] and
/// [`batch_consistency`] (the pair from both sides in one batch);
/// [`dissipation`], [`central`], [`potential`] and [`coulomb`] when claimed; [`central`] and
/// [`spin_independence`] also whenever the kernel declares [`PairKernel::CENTRAL`], and
/// [`exact_exchange`] whenever it declares [`PairKernel::ODD_UNDER_EXCHANGE`].
pub fn check_pair<K: PairKernel>(
    kernel: &K,
    pair: &Pair,
    history: &K::History,
    claims: &Claims,
) -> Result<(), Violation> {
    third_law(kernel, pair, history)?;
    angular_momentum(kernel, pair, history)?;
    cutoff(kernel, pair, history)?;
    let turn = Quat::from_axis_angle(Vec3::new(0.36, -0.48, 0.8), 2.1);
    rotation_invariance(kernel, pair, history, turn)?;
    storage_independence(kernel, pair, history)?;
    if claims.dissipative {
        dissipation(kernel, pair, history)?;
    }
    if claims.central || K::CENTRAL {
        central(kernel, pair, history)?;
    }
    if K::CENTRAL {
        spin_independence(kernel, pair, history)?;
    }
    if K::ODD_UNDER_EXCHANGE {
        exact_exchange(kernel, pair, history)?;
    }
    if claims.potential {
        potential(kernel, pair, history)?;
    }
    if let Some(mu) = claims.friction {
        coulomb(kernel, pair, history, mu)?;
    }
    // The pair seen from either side, in a batch of several lane groups with a partial last one.
    let (pairs, histories): (Vec<Pair>, Vec<K::History>) = (0..11)
        .map(|k| if k % 2 == 0 { (*pair, *history) } else { (pair.swapped(), kernel.mirror_history(history)) })
        .unzip();
    batch_consistency(kernel, &pairs, &histories)
}

/// The batch entry point against one pair at a time: [`PairKernel::evaluate_batch`] on
/// `pairs` (at most [`BATCH_CAPACITY`]; the rest are not checked) with `histories` gives,
/// bit for bit, the results of [`evaluate_oriented`] on each pair in turn, and equal histories.
///
/// ```
/// use dpd_core::{BatchResults, Pair, PairBatch, PairKernel, PairResult, Site, Species, Vec3};
/// /// A spring that counts its evaluations, with a batch entry that forgets to count.
/// struct Counting;
/// impl PairKernel for Counting {
///     type History = u32;
///     fn species_count(&self) -> u16 { 1 }
///     fn cutoff(&self, _: Species, _: Species) -> Option<f64> { Some(1.0) }
///     fn evaluate(&self, pair: &Pair, calls: &mut u32) -> PairResult {
///         *calls += 1;
///         PairResult { force: (1.0 - pair.dist) * pair.r / pair.dist, ..Default::default() }
///     }
///     fn evaluate_batch(&self, batch: &PairBatch, _: &mut [u32], results: &mut BatchResults) {
///         for k in 0..batch.len() {
///             results.set(k, &self.evaluate(&batch.pair(k), &mut 0));
///         }
///     }
/// }
/// let site = |index, id| Site { index, id, species: Species(0), mass: 1.0, radius: 0.5, angular_velocity: Vec3::ZERO };
/// let pair = Pair { r: 0.5 * Vec3::X, dist: 0.5, v: Vec3::ZERO, i: site(0, 1), j: site(1, 2) };
/// let broken = testkit::pair::batch_consistency(&Counting, &[pair], &[3]).unwrap_err();
/// assert!(broken.detail.contains("history"), "{broken}");
/// ```
pub fn batch_consistency<K: PairKernel>(kernel: &K, pairs: &[Pair], histories: &[K::History]) -> Result<(), Violation> {
    const CHECK: &str = "batch consistency (PairKernel::evaluate_batch)";
    let count = pairs.len().min(histories.len()).min(BATCH_CAPACITY);
    let Some(batch) = PairBatch::of(&pairs[..count]) else { return Ok(()) };
    let mut batched = histories[..count].to_vec();
    let mut results = BatchResults::default();
    kernel.evaluate_batch(&batch, &mut batched, &mut results);
    let bits = |r: &PairResult| {
        let mut out = vec![r.energy.to_bits(), r.virial.to_bits()];
        out.extend([r.force, r.torque_i, r.torque_j].iter().flat_map(|v| v.to_array().map(f64::to_bits)));
        out
    };
    for (k, (pair, history)) in pairs.iter().zip(histories).take(count).enumerate() {
        let mut alone = *history;
        let want = evaluate_oriented(kernel, pair, &mut alone);
        let got = results.get(k);
        if bits(&got) != bits(&want) {
            let detail = format!("pair {k} of {count}: F = {} in the batch, {} alone", got.force, want.force);
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
        if batched[k] != alone {
            let detail = format!("pair {k} of {count}: the batch left another history than the pair alone");
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
    }
    Ok(())
}

fn size(res: &PairResult) -> f64 {
    res.force.length() + res.torque_i.length() + res.torque_j.length()
}

fn close(a: Vec3, b: Vec3, scale: f64) -> bool {
    (a - b).length() <= ROUNDING * scale
}

fn close_scalar(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= ROUNDING * (scale + a.abs().max(b.abs()))
}

fn evaluate<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> PairResult {
    kernel.evaluate(pair, &mut { *history })
}

/// `pair` with the same direction at distance `dist`.
fn at_distance(pair: &Pair, dist: f64) -> Pair {
    Pair { r: pair.r * (dist / pair.dist), dist, ..*pair }
}

/// `pair` with no relative velocity and no spin.
fn at_rest(pair: &Pair) -> Pair {
    let mut p = *pair;
    p.v = Vec3::ZERO;
    p.i.angular_velocity = Vec3::ZERO;
    p.j.angular_velocity = Vec3::ZERO;
    p
}

const AGAIN: [&str; 2] = ["", " (second evaluation, with the history the first one left)"];

/// The first quantity in which `got` differs from `expected` beyond rounding, described.
fn mismatch(expected: &PairResult, got: &PairResult, dist: f64) -> Option<String> {
    let scale = size(expected) + size(got);
    let work = (expected.force.length() + got.force.length()) * dist;
    let vectors = [
        ("force on i", expected.force, got.force),
        ("torque on i", expected.torque_i, got.torque_i),
        ("torque on j", expected.torque_j, got.torque_j),
    ];
    for (what, want, have) in vectors {
        if !close(want, have, scale) {
            return Some(format!("{what} {have}, expected {want} (difference {})", have - want));
        }
    }
    for (what, want, have) in [("energy", expected.energy, got.energy), ("virial", expected.virial, got.virial)] {
        if !close_scalar(want, have, work) {
            return Some(format!("{what} {have}, expected {want}"));
        }
    }
    None
}

/// Newton's third law: seen from j (i and j exchanged, history by
/// [`PairKernel::mirror_history`]) the force is the opposite, the torques are exchanged, and
/// energy and virial are the same; twice in a row for kernels with history.
pub fn third_law<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    let (mut h_ij, mut h_ji) = (*history, kernel.mirror_history(history));
    for when in AGAIN {
        let ij = kernel.evaluate(pair, &mut h_ij);
        let seen_from_j = kernel.evaluate(&pair.swapped(), &mut h_ji).swapped();
        if let Some(difference) = mismatch(&ij, &seen_from_j, pair.dist) {
            let detail = format!("evaluated from j, the {difference}{when}");
            return Err(Violation::for_pair("Newton's third law", pair, detail));
        }
    }
    Ok(())
}

/// What a kernel declaring [`PairKernel::ODD_UNDER_EXCHANGE`] promises, to the bit: seen from j
/// (i and j exchanged, history mirrored) the force is exactly the opposite, the torques are
/// exchanged, energy and virial are equal, and the history left is exactly the mirror of the one
/// left from i; twice in a row. (`PairField` then evaluates a pair listed from the higher id as
/// given, with its history mirrored, instead of swapping it.)
pub fn exact_exchange<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    const CHECK: &str = "exact exchange (PairKernel::ODD_UNDER_EXCHANGE)";
    let (mut h_ij, mut h_ji) = (*history, kernel.mirror_history(history));
    for when in AGAIN {
        let ij = kernel.evaluate(pair, &mut h_ij);
        let seen_from_j = kernel.evaluate(&pair.swapped(), &mut h_ji).swapped();
        if ij != seen_from_j {
            let detail = format!("F = {} from i, {} from j{when}", ij.force, seen_from_j.force);
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
        if kernel.mirror_history(&h_ji) != h_ij {
            let detail = format!("the history left from j is not the mirror of the one left from i{when}");
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
    }
    Ok(())
}

/// Angular momentum balance: with the force on j the opposite of that on i, the pair's forces
/// and torques exert no net torque, r × F + T_i + T_j = 0 (a torque needs a lever arm).
///
/// ```
/// use dpd_core::{Pair, PairKernel, PairResult, Site, Species, Vec3};
/// /// A spin drag on i alone: a torque with no lever arm and no reaction.
/// struct SpinDrag;
/// impl PairKernel for SpinDrag {
///     type History = ();
///     fn species_count(&self) -> u16 { 1 }
///     fn cutoff(&self, _: Species, _: Species) -> Option<f64> { Some(1.0) }
///     fn evaluate(&self, pair: &Pair, _: &mut ()) -> PairResult {
///         if pair.dist >= 1.0 { return PairResult::default(); }
///         PairResult { torque_i: -0.5 * pair.i.angular_velocity, ..Default::default() }
///     }
/// }
/// let site = |id, spin| Site { index: 0, id, species: Species(0), mass: 1.0, radius: 0.5, angular_velocity: spin };
/// let pair = Pair { r: Vec3::X * 0.8, dist: 0.8, v: Vec3::ZERO, i: site(1, Vec3::Z), j: site(2, Vec3::ZERO) };
/// let v = testkit::pair::angular_momentum(&SpinDrag, &pair, &()).unwrap_err();
/// assert_eq!(v.check, "angular momentum balance");
/// ```
pub fn angular_momentum<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    let res = evaluate(kernel, pair, history);
    let net = pair.r.cross(res.force) + res.torque_i + res.torque_j;
    let scale = res.force.length() * pair.dist + res.torque_i.length() + res.torque_j.length();
    if net.length() > ROUNDING * scale {
        let detail = format!(
            "r × F + T_i + T_j = {net} (r × F = {}, T_i = {}, T_j = {})",
            pair.r.cross(res.force),
            res.torque_i,
            res.torque_j
        );
        return Err(Violation::for_pair("angular momentum balance", pair, detail));
    }
    Ok(())
}

/// A central force: F parallel to r, no torques, virial r · F.
pub fn central<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    const CHECK: &str = "central force";
    let res = evaluate(kernel, pair, history);
    let f = res.force.length();
    let off_axis = res.force.cross(pair.r).length() / pair.dist;
    if off_axis > ROUNDING * f {
        return Err(Violation::for_pair(CHECK, pair, format!("F = {} has a part {off_axis} across r", res.force)));
    }
    if res.torque_i != Vec3::ZERO || res.torque_j != Vec3::ZERO {
        let detail = format!("torques {} and {} from a central force", res.torque_i, res.torque_j);
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    if !close_scalar(res.virial, pair.r.dot(res.force), f * pair.dist) {
        let detail = format!("virial {} but r · F = {}", res.virial, pair.r.dot(res.force));
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    Ok(())
}

/// The force and energy do not change when both spins are set to zero: what a kernel declaring
/// [`PairKernel::CENTRAL`] promises (`PairField` hands it zero spins).
pub fn spin_independence<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    const CHECK: &str = "spin independence (PairKernel::CENTRAL)";
    let still = |s: &dpd_core::Site| dpd_core::Site { angular_velocity: Vec3::ZERO, ..*s };
    let resting = Pair { i: still(&pair.i), j: still(&pair.j), ..*pair };
    let (spun, rest) = (evaluate(kernel, pair, history), evaluate(kernel, &resting, history));
    if spun.force != rest.force || spun.energy != rest.energy {
        let detail = format!("F = {} with the spins, {} without", spun.force, rest.force);
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    Ok(())
}

/// The distance beyond which the kernel must give nothing: its species cutoff, shortened by its
/// radius rule (`None` when the species do not interact).
pub fn effective_cutoff<K: PairKernel>(kernel: &K, pair: &Pair) -> Option<f64> {
    let species = kernel.cutoff(pair.i.species, pair.j.species)?;
    Some(match kernel.radius_cutoff() {
        Some(rule) => species.min(rule.distance(pair.i.radius, pair.j.radius)),
        None => species,
    })
}

/// Zero beyond the cutoff, and continuous at it: beyond [`effective_cutoff`] (from 1 + 10⁻⁹
/// of it; the adapters evaluate only pairs strictly inside) the result is zero and the history
/// is reset; approaching it at rest from inside (with no history, as a
/// pair arrives from outside) the force goes to zero (|F| at 1 − 10⁻⁷ of the cutoff below 5 %
/// of |F| at 1 − 10⁻³), so the energy does not jump when pairs cross it.
pub fn cutoff<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    const CHECK: &str = "cutoff";
    let Some(reach) = effective_cutoff(kernel, pair) else { return Ok(()) };
    for factor in [1.0 + 1e-9, 1.5, 3.0] {
        let far = at_distance(pair, reach * factor);
        let mut h = *history;
        let res = kernel.evaluate(&far, &mut h);
        if res != PairResult::default() {
            let detail = format!("{res:?} at |r| = {} beyond the cutoff {reach}", far.dist);
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
        if h != K::History::default() {
            let detail = format!("history kept at |r| = {} beyond the cutoff {reach}", far.dist);
            return Err(Violation::for_pair(CHECK, pair, detail));
        }
    }
    let still = at_rest(pair);
    let near = |eta: f64| evaluate(kernel, &at_distance(&still, reach * (1.0 - eta)), &K::History::default());
    let (outer, inner) = (near(1e-3).force.length(), near(1e-7).force.length());
    if inner > 0.05 * outer {
        let detail = format!(
            "the force does not vanish at the cutoff {reach}: |F| = {outer} at 1 - 1e-3 of it, {inner} at 1 - 1e-7"
        );
        return Err(Violation::for_pair(CHECK, pair, detail));
    }
    Ok(())
}

/// F = −∇U: at rest (no relative velocity or spin; history copied for each evaluation) the force
/// matches the central finite-difference gradient of the reported energy, step 10⁻⁶ |r|, within
/// 10⁻⁵ of |F| + |U|/|r|. Only for laws without noise. A pair within two steps of the
/// [`effective_cutoff`] passes untested: there the stencil straddles the cutoff, where U″ may
/// jump, and the difference measures that jump, not the law ([`cutoff`] covers that shell).
pub fn potential<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    let h = 1e-6 * pair.dist;
    if effective_cutoff(kernel, pair).is_some_and(|reach| (pair.dist - reach).abs() <= 2.0 * h) {
        return Ok(());
    }
    let still = at_rest(pair);
    let energy_at = |r: Vec3| {
        let p = Pair { r, dist: r.length(), ..still };
        evaluate(kernel, &p, history).energy
    };
    let res = evaluate(kernel, &still, history);
    let gradient = Vec3::new(
        energy_at(still.r + h * Vec3::X) - energy_at(still.r - h * Vec3::X),
        energy_at(still.r + h * Vec3::Y) - energy_at(still.r - h * Vec3::Y),
        energy_at(still.r + h * Vec3::Z) - energy_at(still.r - h * Vec3::Z),
    ) / (2.0 * h);
    let scale = res.force.length() + res.energy.abs() / pair.dist;
    if (res.force + gradient).length() > 1e-5 * scale {
        let detail = format!("F = {} but −∇U = {} (U = {})", res.force, -gradient, res.energy);
        return Err(Violation::for_pair("F = -dU/dr", pair, detail));
    }
    Ok(())
}

/// Rotation invariance: turning the pair (r, v, both spins, and the history by
/// [`PairKernel::rotate_history`]) turns force and torques the same way and leaves energy and
/// virial; twice in a row for kernels with history.
pub fn rotation_invariance<K: PairKernel>(
    kernel: &K,
    pair: &Pair,
    history: &K::History,
    rotation: Quat,
) -> Result<(), Violation> {
    let mut turned = *pair;
    turned.r = rotation * pair.r;
    turned.v = rotation * pair.v;
    turned.i.angular_velocity = rotation * pair.i.angular_velocity;
    turned.j.angular_velocity = rotation * pair.j.angular_velocity;
    let (mut h, mut h_turned) = (*history, kernel.rotate_history(history, rotation));
    for when in AGAIN {
        let res = kernel.evaluate(pair, &mut h);
        let expected = PairResult {
            force: rotation * res.force,
            torque_i: rotation * res.torque_i,
            torque_j: rotation * res.torque_j,
            ..res
        };
        let got = kernel.evaluate(&turned, &mut h_turned);
        if let Some(difference) = mismatch(&expected, &got, pair.dist) {
            let detail = format!("turned by {rotation}, the {difference} (the original turned){when}");
            return Err(Violation::for_pair("rotation invariance", pair, detail));
        }
    }
    Ok(())
}

/// Translation invariance and independence of storage: a kernel sees only r = x_i − x_j (so
/// translations cannot change it), but it must not depend on where the particles are stored
/// (storage indices change at every re-sort): other indices give bitwise the same result and
/// history. [`crate::field::invariance`] checks translations of a whole system.
pub fn storage_independence<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    let mut moved = *pair;
    moved.i.index = pair.i.index.wrapping_mul(7).wrapping_add(1013);
    moved.j.index = pair.j.index.wrapping_mul(11).wrapping_add(57);
    let (mut h, mut h_moved) = (*history, *history);
    let (res, res_moved) = (kernel.evaluate(pair, &mut h), kernel.evaluate(&moved, &mut h_moved));
    if res != res_moved || h != h_moved {
        let detail = format!(
            "storage indices ({}, {}) give {res:?}, indices ({}, {}) give {res_moved:?}",
            pair.i.index, pair.j.index, moved.i.index, moved.j.index
        );
        return Err(Violation::for_pair("storage independence", pair, detail));
    }
    Ok(())
}

/// Non-negative dissipation: the velocity-dependent part of the law does no positive work.
/// The power of the pair's forces on the relative motion, F · v + T_i · ω_i + T_j · ω_j, minus
/// that of the same pair at rest (same history, same noise), is ≤ 0.
pub fn dissipation<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History) -> Result<(), Violation> {
    let moving = evaluate(kernel, pair, history);
    let rest = evaluate(kernel, &at_rest(pair), history);
    let (wi, wj) = (pair.i.angular_velocity, pair.j.angular_velocity);
    let power = (moving.force - rest.force).dot(pair.v)
        + (moving.torque_i - rest.torque_i).dot(wi)
        + (moving.torque_j - rest.torque_j).dot(wj);
    let motion = pair.v.length() + (wi.length() + wj.length()) * (pair.i.radius + pair.j.radius + pair.dist);
    if power > ROUNDING * (size(&moving) + size(&rest)) * motion {
        let detail = format!(
            "the velocity-dependent force {} (torques {}, {}) feeds power {power} into the relative motion",
            moving.force - rest.force,
            moving.torque_i - rest.torque_i,
            moving.torque_j - rest.torque_j
        );
        return Err(Violation::for_pair("non-negative dissipation", pair, detail));
    }
    Ok(())
}

/// The Coulomb bound: the force across r is at most `mu` times the force along it.
pub fn coulomb<K: PairKernel>(kernel: &K, pair: &Pair, history: &K::History, mu: f64) -> Result<(), Violation> {
    let res = evaluate(kernel, pair, history);
    let e = pair.r / pair.dist;
    let normal = res.force.dot(e);
    let tangential = (res.force - normal * e).length();
    if tangential > mu * normal.abs() * (1.0 + ROUNDING) + ROUNDING * res.force.length() {
        let detail = format!("|F_t| = {tangential} above mu |F_n| = {mu} x {}", normal.abs());
        return Err(Violation::for_pair("Coulomb bound", pair, detail));
    }
    Ok(())
}
