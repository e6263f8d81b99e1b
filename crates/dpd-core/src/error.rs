//! The error type of dpd-core: every constructor and every step that can fail on user input
//! returns one of these, naming the bad field and its allowed range.

use crate::Vec3;

/// Errors raised by dpd-core constructors, neighbour searches and force fields.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// A scalar parameter lies outside its allowed range.
    #[error("{field} = {value} is out of range: must be {allowed}")]
    OutOfRange {
        /// Name of the parameter, as the user spells it.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range in words, e.g. "> 0".
        allowed: &'static str,
    },
    /// A species index that the system does not know.
    #[error("unknown species {species}: {context} has {count} species (valid indices 0..{count})")]
    UnknownSpecies {
        /// The rejected species index.
        species: u16,
        /// How many species the receiving object knows.
        count: u16,
        /// Which object rejected it.
        context: &'static str,
    },
    /// A particle's state holds NaN or infinity.
    #[error("particle id {id}: {field} is not finite ({value})")]
    NonFinite {
        /// Stable id of the particle.
        id: u32,
        /// Which per-particle quantity (position, velocity, mass, ...).
        field: &'static str,
        /// The offending value.
        value: Vec3,
    },
    /// A periodic box edge is too short for an interaction range (minimum image would break).
    #[error(
        "box length {length} along {axis} is smaller than twice the interaction range {range}: \
         a periodic axis needs length >= 2 x cutoff"
    )]
    BoxTooSmall {
        /// Axis name: 'x', 'y' or 'z'.
        axis: char,
        /// Box edge along that axis.
        length: f64,
        /// The interaction range that does not fit.
        range: f64,
    },
    /// A particle sits outside the box along a closed (non-periodic) axis.
    #[error("particle id {id} at {axis} = {coordinate} lies outside the closed box [{lo}, {hi}]")]
    OutsideBox {
        /// Stable id of the particle.
        id: u32,
        /// Axis name.
        axis: char,
        /// The particle's coordinate along the axis.
        coordinate: f64,
        /// Lower box bound.
        lo: f64,
        /// Upper box bound.
        hi: f64,
    },
    /// Two particle groups of a cross-group neighbour channel share a species.
    #[error("neighbour channel groups overlap: species {species} is in both groups of a Between channel")]
    OverlappingGroups {
        /// A species found in both groups.
        species: u16,
    },
    /// A force field needs a different number of neighbour channels than it was handed.
    #[error("force field {field} expects {expected} neighbour channels, got {got}")]
    ChannelMismatch {
        /// Force-field name.
        field: String,
        /// Channels it declared.
        expected: usize,
        /// Channels it was handed.
        got: usize,
    },
    /// A force field that scans its pair list slot by slot got a list without the row of each
    /// slot (its channel asks for them: [`crate::ChannelSpec::slot_rows`]).
    #[error("force field {field} scans its pair list slot by slot, but the list does not note each slot's row (ChannelSpec::slot_rows)")]
    MissingSlotRows {
        /// Force-field name.
        field: String,
    },
    /// A particle that interacts with a wall is on the wall's far side (or exactly on it).
    #[error("particle id {id} is {distance} from wall {wall}: it must stay on the wall's inner side (> 0)")]
    BehindWall {
        /// Stable id of the particle.
        id: u32,
        /// Index of the wall in its field.
        wall: usize,
        /// Signed distance from the wall (≤ 0).
        distance: f64,
    },
    /// The time step is above a force law's stability limit.
    #[error("time step {dt} is above the stable limit {limit} of {context}")]
    TimeStepTooLarge {
        /// The time step asked for.
        dt: f64,
        /// The largest stable time step.
        limit: f64,
        /// Which law sets the limit and why, e.g. "DEM contacts of species 0-0 (t_c/50)".
        context: String,
    },
    /// A grain's radius lies outside the range its species was declared with.
    #[error("particle id {id} has radius {radius}: its species' grains must have radii in [{min}, {max}]")]
    GrainRadius {
        /// Stable id of the particle.
        id: u32,
        /// Its radius.
        radius: f64,
        /// Smallest radius declared for the species.
        min: f64,
        /// Largest radius declared for the species.
        max: f64,
    },
    /// A grain is fixed where its species is mobile in the DEM kernel, or the other way round.
    #[error(
        "particle id {id} of species {species} is {}, but the DEM kernel declares the species {} (push the grains of a fixed species, and only those, with ParticleInit::fixed)",
        if *declared_fixed { "mobile" } else { "fixed" },
        if *declared_fixed { "fixed (with_fixed_grains)" } else { "mobile (with_grains)" }
    )]
    FixedGrain {
        /// Stable id of the particle.
        id: u32,
        /// Its species.
        species: u16,
        /// Whether the kernel declares the species fixed.
        declared_fixed: bool,
    },
    /// Two particles start overlapping more than a force law allows.
    #[error("particles {a} and {b} start with overlap {overlap}, more than the allowed {limit}")]
    InitialOverlap {
        /// Stable id of one particle.
        a: u32,
        /// Stable id of the other (u32::MAX − k for wall k of a `PlaneWalls`).
        b: u32,
        /// Their overlap R_a + R_b − distance.
        overlap: f64,
        /// The largest overlap allowed.
        limit: f64,
    },
}

/// Shorthand for results with [`CoreError`].
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// Returns `Ok(value)` if `value` is finite and `value > 0`, else an [`CoreError::OutOfRange`].
pub fn require_positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange { field, value, allowed: "finite and > 0" })
    }
}

/// Returns `Ok(value)` if `value` is finite and `value >= 0`, else an [`CoreError::OutOfRange`].
pub fn require_non_negative(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange { field, value, allowed: "finite and >= 0" })
    }
}

/// Returns `Ok(value)` if `value` is finite, else an [`CoreError::OutOfRange`].
pub fn require_finite(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::OutOfRange { field, value, allowed: "finite" })
    }
}
