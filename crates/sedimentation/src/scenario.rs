//! A sedimentation scenario in physical units (SI: m, kg/m³, Pa·s, s), read from TOML or built
//! in Rust. Unknown fields are rejected with their name; [`Scenario::validate`] checks every
//! value against its allowed range and names the field that is off.
//!
//! ```
//! let scenario = sedimentation::presets::preset("default").unwrap();
//! let text = scenario.to_toml().unwrap();
//! let back = sedimentation::Scenario::from_toml(&text, "default.toml").unwrap();
//! assert_eq!(scenario, back);
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Result, SedimentationError};

/// Densest random packing a mixture of spheres can reach; solid volume fractions at or above it
/// are refused.
pub const PACKING_LIMIT: f64 = 0.64;

/// Everything a sedimentation run needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for the run (goes into the summary).
    pub name: String,
    /// Master seed: placement, fluid and thermal noise all derive from it.
    pub seed: u64,
    /// The liquid.
    pub liquid: Liquid,
    /// The solid species (at least one); the first is called "Al" in the gradation's columns
    /// only if it is named so: columns use each species' name.
    #[serde(rename = "solid")]
    pub solids: Vec<Solid>,
    /// The column.
    pub container: Container,
    /// The DPD length unit.
    pub resolution: Resolution,
    /// DPD parameters of the fluid.
    #[serde(default)]
    pub dpd: DpdSettings,
    /// DEM contact stiffness.
    #[serde(default)]
    pub contact: ContactSettings,
    /// The correction of the fluid-mediated mean force between grains.
    #[serde(default)]
    pub mean_force: MeanForceSettings,
    /// How the time step is chosen.
    #[serde(default)]
    pub time_step: TimeStepPolicy,
    /// Gravity.
    #[serde(default)]
    pub gravity: GravitySettings,
    /// When each stage ends.
    #[serde(default)]
    pub stop: StopCriteria,
    /// What is written.
    #[serde(default)]
    pub output: OutputSettings,
}

/// The liquid (ethanol in the seed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Liquid {
    /// Name, e.g. "ethanol".
    pub name: String,
    /// Mass density in kg/m³.
    pub density: f64,
    /// Dynamic viscosity in Pa·s.
    pub viscosity: f64,
    /// DPD repulsion a_LL in k_BT/r_c (give this or `inverse_compressibility`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repulsion: Option<f64>,
    /// Dimensionless inverse compressibility κ⁻¹ = 1/(n k_BT κ_T) (about 20 for ethanol, 16 for
    /// water); a_LL = (κ⁻¹ − 1) k_BT / (2 · 0.101 ρ) (Groot & Warren 1997).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inverse_compressibility: Option<f64>,
}

/// One solid species.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    /// Name, e.g. "Al" or "HDPE".
    pub name: String,
    /// Mass density in kg/m³.
    pub density: f64,
    /// Diameter distribution in m.
    pub diameter: Diameters,
    /// Volume fraction of the suspension this species takes.
    pub volume_fraction: f64,
    /// Normal restitution coefficient e_n of contacts between these grains (pairs of species
    /// use the mean of their two values; walls the species' own).
    pub restitution: f64,
    /// Coulomb friction coefficient μ (pairs use the mean).
    pub friction: f64,
}

/// A grain-diameter distribution, in m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Diameters {
    /// Uniform in [min, max].
    Uniform {
        /// Smallest diameter.
        min: f64,
        /// Largest diameter.
        max: f64,
    },
    /// Gaussian of `mean` and standard deviation `sd`, truncated to [min, max].
    Gaussian {
        /// Mean of the untruncated Gaussian.
        mean: f64,
        /// Its standard deviation.
        sd: f64,
        /// Smallest diameter kept.
        min: f64,
        /// Largest diameter kept.
        max: f64,
    },
}

impl Diameters {
    /// The smallest and largest diameter a grain can have.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            Self::Uniform { min, max } | Self::Gaussian { min, max, .. } => (min, max),
        }
    }

    /// The mean diameter of the uniform distribution, or the Gaussian's `mean` clamped to its
    /// range (the typical grain, used for the dimensionless numbers).
    pub fn typical(&self) -> f64 {
        match *self {
            Self::Uniform { min, max } => 0.5 * (min + max),
            Self::Gaussian { mean, min, max, .. } => mean.clamp(min, max),
        }
    }
}

/// The column: x and y across, z up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Container {
    /// Height of the suspension in m (walls at the bottom and the top).
    pub height: f64,
    /// Cross-section (x, y) in m.
    pub cross_section: [f64; 2],
    /// Whether the sides are walls too (default: periodic sides).
    #[serde(default)]
    pub side_walls: bool,
}

/// The DPD length unit L (the fluid's cutoff r_c = 1 in DPD units): give one of the two.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// L in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_unit: Option<f64>,
    /// n_ratio = D / L with D the largest typical diameter of the solid species (seed §2.3.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_ratio: Option<f64>,
}

/// DPD parameters of the fluid, in DPD units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DpdSettings {
    /// Number density ρ (particles per r_c³).
    pub density: f64,
    /// Friction γ (fluid-fluid and solid-fluid).
    pub gamma: f64,
    /// k_BT.
    pub kt: f64,
    /// The fluid's measured viscosity η in DPD units, which sets the time unit. Default: the
    /// measured 0.877 (docs/validation.md, Poiseuille) at ρ = 3, γ = 4.5, k_BT = 1; the
    /// kinetic-theory estimate elsewhere (measure it with `examples/poiseuille` and set it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// Solid-fluid repulsion a_SL: `eq19` (Eq. 19 at ρ, the default), `eq21` (Eq. 21 at each
    /// species' largest radius) or a number.
    #[serde(default)]
    pub solid_repulsion: RepulsionRule,
}

impl Default for DpdSettings {
    fn default() -> Self {
        Self { density: 3.0, gamma: 4.5, kt: 1.0, viscosity: None, solid_repulsion: RepulsionRule::default() }
    }
}

/// The correction of the fluid-mediated (depletion) mean force between grains
/// (`coupling::mean_force`), measured for each pair of species at the start of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeanForceSettings {
    /// Measure and cancel it (default); off, grains that touch in the fluid stick together.
    pub correct: bool,
    /// Spacing of the measured surface gaps, DPD lengths.
    pub gap_step: f64,
    /// Fluid equilibration before each gap is sampled, DPD time.
    pub equilibrate_time: f64,
    /// Sampling per gap, DPD time.
    pub sample_time: f64,
}

impl Default for MeanForceSettings {
    fn default() -> Self {
        Self { correct: true, gap_step: 0.2, equilibrate_time: 3.0, sample_time: 12.0 }
    }
}

/// How a_SL is chosen: `"eq19"`, `"eq21"` or a number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RepulsionRule {
    /// Eq. 19 or Eq. 21, by name.
    Fit(FitName),
    /// A value (may be below a_min).
    Value(f64),
}

impl Default for RepulsionRule {
    /// Eq. 19.
    fn default() -> Self {
        Self::Fit(FitName::Eq19)
    }
}

/// The Yang-Yin fits by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitName {
    /// Eq. 19, in the fluid density.
    Eq19,
    /// Eq. 21, in the solid radius.
    Eq21,
}

/// DEM contact stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSettings {
    /// k_n in DPD units; default: the smallest that keeps overlaps below `max_overlap` of the
    /// smallest diameter, both on impact at the fastest Stokes speed and under the dry bed's
    /// weight, and at least 4 times the fluid's depletion stiffness (the rate at which the
    /// attraction of two touching grains' exclusion shells grows as they overlap, about p π r;
    /// softer springs let grains sink into each other at fine resolutions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// Largest overlap aimed for, as a fraction of the smallest diameter.
    pub max_overlap: f64,
}

impl Default for ContactSettings {
    fn default() -> Self {
        Self { stiffness: None, max_overlap: 0.01 }
    }
}

/// How the time step is chosen: the smallest of the fluid's step, the solid-fluid limit and
/// the DEM limit t_c / steps_per_contact; with `inner_steps` n > 1, the grains' forces (DEM
/// contacts and walls, the solid-fluid force, the mean-force correction, gravity) run on an
/// inner step of Δt / n (r-RESPA), so their limits bound n Δt instead of Δt, while the fluid's
/// own forces (DPD, fluid walls) are evaluated once a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeStepPolicy {
    /// The fluid's own step in DPD time (0.04 at most for ρ = 3).
    pub fluid: f64,
    /// Steps per DEM contact duration.
    pub steps_per_contact: f64,
    /// Inner steps of the grains' forces per fluid step (1 = one step for everything).
    #[serde(default = "one_inner_step")]
    pub inner_steps: u32,
}

fn one_inner_step() -> u32 {
    1
}

impl Default for TimeStepPolicy {
    fn default() -> Self {
        Self { fluid: 0.02, steps_per_contact: 50.0, inner_steps: 1 }
    }
}

/// Gravity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySettings {
    /// Physical acceleration in m/s².
    pub acceleration: f64,
    /// Factor the acceleration is multiplied by in the run (1 = physical). Physical gravity
    /// makes micrometre grains settle over millions of DPD steps and gives Péclet numbers below
    /// 1; a stated speed-up keeps Re < 1 while making the run affordable.
    pub speed_up: f64,
    /// Also act on the fluid (off by default: PHYSICS §8 — the fluid's excluded volume is
    /// larger than the grain, so buoyancy would come out too large; by default each grain
    /// feels its net weight (ρ_s − ρ_f) V g instead).
    #[serde(default)]
    pub on_fluid: bool,
    /// The acceleration in DPD units, overriding `acceleration × speed_up` (e.g. the seed's
    /// Table 1 g_DPD = 0.202 / n_ratio³, whose unit convention PHYSICS §5.4 cannot pin down);
    /// the speed-up it implies is reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dpd_acceleration: Option<f64>,
}

impl Default for GravitySettings {
    fn default() -> Self {
        Self { acceleration: 9.81, speed_up: 1.0, on_fluid: false, dpd_acceleration: None }
    }
}

/// The name under which a species' per-layer entries appear in the summary
/// (`<key>_fraction`): its name lower-cased. Two species must not share one.
pub fn summary_key(name: &str) -> String {
    name.to_lowercase()
}

/// When the stages end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopCriteria {
    /// Fluid relaxation before settling, in DPD time: at least this long ...
    pub relax_time: f64,
    /// ... then on until the fluid's temperature is within 2 % of k_BT (or three standard
    /// deviations of its thermal fluctuation, √(2 / 3N) k_BT for N fluid particles, where that
    /// is wider), at most this long in all (the fluid pushed out of the grains' shells heats it
    /// while it rearranges; `relax_max_time = relax_time` relaxes for a fixed time).
    #[serde(default = "default_relax_max_time")]
    pub relax_max_time: f64,
    /// Settling ends when every species' centroid descends slower than this fraction of its
    /// Stokes speed over `settled_window` (0: never; settling then runs to `max_time`. Dense
    /// suspensions settle hindered, at a few per cent of Stokes' speed, so a fraction of 0.05
    /// can end their settling long before a bed forms)...
    pub settled_speed_fraction: f64,
    /// ... the window, in DPD time.
    pub settled_window: f64,
    /// ... or at this physical time in s: settling ends at the first record (every
    /// `output.record_every` steps) at or past it.
    pub max_time: f64,
    /// Drying ends when the kinetic energy of the grains' vertical motion (Σ ½ m v_z²) falls
    /// below this fraction of its peak (grains rolling on the floor or spinning in place keep
    /// energy the contact law cannot take, and do not change the layers) ...
    pub dry_energy_fraction: f64,
    /// ... or after this many DEM steps.
    pub dry_max_steps: u64,
}

/// The default of [`StopCriteria::relax_max_time`], in DPD time.
fn default_relax_max_time() -> f64 {
    50.0
}

impl Default for StopCriteria {
    fn default() -> Self {
        Self {
            relax_time: 5.0,
            relax_max_time: default_relax_max_time(),
            settled_speed_fraction: 0.05,
            settled_window: 50.0,
            max_time: 1.0,
            dry_energy_fraction: 1e-6,
            dry_max_steps: 2_000_000,
        }
    }
}

/// What the run writes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// Layers the dried bed is cut into.
    pub layers: usize,
    /// Steps between rows of `settling.csv`.
    pub record_every: u64,
    /// Steps between frames of `trajectory.dump` (0: no trajectory).
    pub trajectory_every: u64,
    /// Whether the fluid goes into the trajectory too (large).
    #[serde(default)]
    pub trajectory_fluid: bool,
    /// Steps between checkpoints of the settling stage (0: none); the relaxed state before its
    /// first step is checkpointed too.
    pub checkpoint_every: u64,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self { layers: 5, record_every: 500, trajectory_every: 5000, trajectory_fluid: false, checkpoint_every: 10_000 }
    }
}

impl Scenario {
    /// Parses TOML; `source_name` names the text in errors.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self> {
        let scenario: Self = toml::from_str(text)
            .map_err(|e| SedimentationError::Parse { source_name: source_name.into(), message: e.to_string() })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads and validates a TOML file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| SedimentationError::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self)
            .map_err(|e| SedimentationError::Parse { source_name: self.name.clone(), message: e.to_string() })
    }

    /// Total solid volume fraction.
    pub fn solid_fraction(&self) -> f64 {
        self.solids.iter().map(|s| s.volume_fraction).sum()
    }

    /// The largest diameter of any species, in m.
    pub fn largest_diameter(&self) -> f64 {
        self.solids.iter().map(|s| s.diameter.range().1).fold(0.0, f64::max)
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<()> {
        let liquid = &self.liquid;
        positive("liquid.density", liquid.density)?;
        positive("liquid.viscosity", liquid.viscosity)?;
        match (liquid.repulsion, liquid.inverse_compressibility) {
            (Some(a), None) => positive("liquid.repulsion", a).map(drop)?,
            (None, Some(k)) => {
                if !(k.is_finite() && k > 1.0) {
                    return Err(SedimentationError::field("liquid.inverse_compressibility", k, "finite and > 1"));
                }
            }
            _ => {
                return Err(SedimentationError::field(
                    "liquid.repulsion / liquid.inverse_compressibility",
                    "both or neither",
                    "exactly one of the two",
                ))
            }
        }
        if self.solids.is_empty() {
            return Err(SedimentationError::field("solid", "none", "at least one [[solid]] species"));
        }
        for (k, s) in self.solids.iter().enumerate() {
            let name = |f: &str| format!("solid[{k}] ({}).{f}", s.name);
            // The name keys the species' columns in settling.csv and gradation.csv and its
            // `<name>_fraction` entries in the summary (lower-cased), so it must be one CSV
            // field and differ from every other species' name in any case.
            let plain = |c: char| c.is_alphanumeric() || matches!(c, '-' | '_' | '.');
            if s.name.is_empty() || !s.name.chars().all(plain) {
                return Err(SedimentationError::field(
                    name("name"),
                    format!("{:?}", s.name),
                    "non-empty: letters, digits, '-', '_' and '.' only",
                ));
            }
            if let Some(other) = self.solids[..k].iter().position(|o| summary_key(&o.name) == summary_key(&s.name)) {
                return Err(SedimentationError::field(
                    name("name"),
                    format!("{:?}", s.name),
                    format!(
                        "different from solid[{other}]'s {:?} (names key the output columns, in any case)",
                        self.solids[other].name
                    ),
                ));
            }
            positive(&name("density"), s.density)?;
            let (min, max) = s.diameter.range();
            positive(&name("diameter.min"), min)?;
            positive(&name("diameter.max"), max)?;
            if min > max {
                return Err(SedimentationError::field(name("diameter.min"), min, format!("<= diameter.max = {max}")));
            }
            if let Diameters::Gaussian { mean, sd, .. } = s.diameter {
                positive(&name("diameter.mean"), mean)?;
                positive(&name("diameter.sd"), sd)?;
            }
            in_range(&name("volume_fraction"), s.volume_fraction, 0.0, PACKING_LIMIT, "in (0, 0.64)", true)?;
            in_range(&name("restitution"), s.restitution, 0.0, 1.0, "in (0, 1]", false)?;
            in_range(&name("friction"), s.friction, 0.0, 10.0, "in [0, 10]", false)?;
        }
        let phi = self.solid_fraction();
        if phi >= PACKING_LIMIT {
            return Err(SedimentationError::field(
                "sum of solid[*].volume_fraction",
                phi,
                format!("< {PACKING_LIMIT} (random close packing)"),
            ));
        }
        let c = &self.container;
        positive("container.height", c.height)?;
        positive("container.cross_section[0]", c.cross_section[0])?;
        positive("container.cross_section[1]", c.cross_section[1])?;
        let largest = self.largest_diameter();
        for (axis, width) in c.cross_section.iter().enumerate() {
            if *width <= largest {
                return Err(SedimentationError::field(
                    format!("container.cross_section[{axis}]"),
                    width,
                    format!("> the largest grain diameter {largest}"),
                ));
            }
        }
        if c.height <= 2.0 * largest {
            return Err(SedimentationError::field(
                "container.height",
                c.height,
                format!("> twice the largest grain diameter {largest}"),
            ));
        }
        match (self.resolution.length_unit, self.resolution.n_ratio) {
            (Some(l), None) => positive("resolution.length_unit", l).map(drop)?,
            (None, Some(n)) => positive("resolution.n_ratio", n).map(drop)?,
            _ => {
                return Err(SedimentationError::field(
                    "resolution.length_unit / resolution.n_ratio",
                    "both or neither",
                    "exactly one of the two",
                ))
            }
        }
        let d = &self.dpd;
        in_range("dpd.density", d.density, 2.5, 10.0, "in [2.5, 10] (where Eq. 19 holds)", false)?;
        non_negative("dpd.gamma", d.gamma)?;
        positive("dpd.kt", d.kt)?;
        if let Some(eta) = d.viscosity {
            positive("dpd.viscosity", eta)?;
        }
        if let RepulsionRule::Value(a) = d.solid_repulsion {
            positive("dpd.solid_repulsion", a)?;
        }
        if let Some(k) = self.contact.stiffness {
            positive("contact.stiffness", k)?;
        }
        in_range("contact.max_overlap", self.contact.max_overlap, 0.0, 0.1, "in (0, 0.1]", true)?;
        in_range("time_step.fluid", self.time_step.fluid, 0.0, 0.06, "in (0, 0.06]", true)?;
        in_range("time_step.steps_per_contact", self.time_step.steps_per_contact, 10.0, 1e6, "in [10, 1e6]", false)?;
        in_range("time_step.inner_steps", self.time_step.inner_steps as f64, 1.0, 100.0, "1 to 100", false)?;
        non_negative("gravity.acceleration", self.gravity.acceleration)?;
        positive("gravity.speed_up", self.gravity.speed_up)?;
        positive("mean_force.gap_step", self.mean_force.gap_step)?;
        non_negative("mean_force.equilibrate_time", self.mean_force.equilibrate_time)?;
        positive("mean_force.sample_time", self.mean_force.sample_time)?;
        if let Some(g) = self.gravity.dpd_acceleration {
            non_negative("gravity.dpd_acceleration", g)?;
        }
        let s = &self.stop;
        non_negative("stop.relax_time", s.relax_time)?;
        if !(s.relax_max_time.is_finite() && s.relax_max_time >= s.relax_time) {
            return Err(SedimentationError::field("stop.relax_max_time", s.relax_max_time, ">= stop.relax_time"));
        }
        non_negative("stop.settled_speed_fraction", s.settled_speed_fraction)?;
        positive("stop.settled_window", s.settled_window)?;
        positive("stop.max_time", s.max_time)?;
        in_range("stop.dry_energy_fraction", s.dry_energy_fraction, 0.0, 1.0, "in (0, 1)", true)?;
        let o = &self.output;
        if !(1..=1000).contains(&o.layers) {
            return Err(SedimentationError::field("output.layers", o.layers, "in [1, 1000]"));
        }
        if o.record_every == 0 {
            return Err(SedimentationError::field("output.record_every", 0, ">= 1"));
        }
        Ok(())
    }
}

fn positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SedimentationError::field(field, value, "finite and > 0"))
    }
}

fn non_negative(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(SedimentationError::field(field, value, "finite and >= 0"))
    }
}

/// `value` in [lo, hi], or in (lo, hi] when `open_below`.
fn in_range(field: &str, value: f64, lo: f64, hi: f64, allowed: &str, open_below: bool) -> Result<f64> {
    let above = if open_below { value > lo } else { value >= lo };
    if value.is_finite() && above && value <= hi {
        Ok(value)
    } else {
        Err(SedimentationError::field(field, value, allowed))
    }
}
