//! Physical units to DPD units (PHYSICS §5.3), in one place, and the numbers every run reports:
//! the unit table, the DPD parameters, and per solid species its mass, cutoff, a_SL, Stokes
//! velocity and Re, Ma, Pe, St.
//!
//! ```text
//! L   = D / n_ratio (or given)           m per DPD length (fluid r_c = 1)
//! M   = ρ_f L³ / ρ_DPD                   kg per DPD mass (a fluid particle has mass 1)
//! τ   = ν_DPD L² / ν_f                   s per DPD time (viscous matching, ν = η/ρ)
//! g_D = g · speed_up · τ² / L
//! ```

use coupling::fits::{self, Eq19Reading};
use serde::Serialize;

use crate::error::{Result, SedimentationError};
use crate::scenario::{FitName, RepulsionRule, Scenario};

/// Groot & Warren's equation-of-state coefficient: p = ρ k_BT + α a ρ².
pub const GW_ALPHA: f64 = 0.101;

/// Measured viscosity of the ρ = 3, γ = 4.5, k_BT = 1 fluid (Poiseuille, docs/validation.md:
/// 0.8747 ± 0.0156 for a = 25 and 0.8772 ± 0.0102 for a = 95/3).
pub const MEASURED_VISCOSITY: f64 = 0.877;

/// The three base units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UnitTable {
    /// Metres per DPD length.
    pub length: f64,
    /// Kilograms per DPD mass.
    pub mass: f64,
    /// Seconds per DPD time.
    pub time: f64,
}

/// The DPD fluid chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FluidPlan {
    /// Number density ρ.
    pub density: f64,
    /// Repulsion a_LL.
    pub repulsion: f64,
    /// Friction γ.
    pub gamma: f64,
    /// k_BT.
    pub kt: f64,
    /// Viscosity η in DPD units.
    pub viscosity: f64,
    /// Where η comes from.
    pub viscosity_source: String,
    /// Isothermal sound speed √(κ⁻¹ k_BT / m) with Groot & Warren's κ⁻¹ = 1 + 2α a ρ / k_BT.
    pub sound_speed: f64,
}

/// One solid species in DPD units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolidPlan {
    /// Its name.
    pub name: String,
    /// Smallest and largest radius.
    pub radius_range: (f64, f64),
    /// Radius of the typical grain.
    pub typical_radius: f64,
    /// Solid density over the liquid's.
    pub density_ratio: f64,
    /// Mass density in DPD units (ratio × ρ_DPD).
    pub mass_density: f64,
    /// Mass of the typical grain.
    pub typical_mass: f64,
    /// Solid-fluid cutoff of the typical grain (Eq. 20).
    pub cutoff: f64,
    /// Solid-fluid repulsion a_SL.
    pub repulsion: f64,
    /// Where a_SL comes from.
    pub repulsion_source: String,
    /// Stokes settling velocity of the typical grain, (m − ρ_DPD V) g / (6π η r).
    pub stokes_velocity: f64,
    /// Stokes velocity in m/s (with the run's gravity).
    pub stokes_velocity_physical: f64,
    /// Reynolds number ρ U D / η.
    pub reynolds: f64,
    /// Mach number U / c_s.
    pub mach: f64,
    /// Péclet number (m − ρ V) g r / k_BT.
    pub peclet: f64,
    /// Stokes number ρ_s U D / (9 η).
    pub stokes_number: f64,
    /// Normal restitution.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Volume fraction asked for.
    pub volume_fraction: f64,
}

/// The scenario in DPD units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// The unit table.
    pub units: UnitTable,
    /// The fluid.
    pub fluid: FluidPlan,
    /// Gravitational acceleration in DPD units (speed-up included).
    pub gravity: f64,
    /// The run's acceleration over the physical one (the stated speed-up, or the one a
    /// `gravity.dpd_acceleration` implies).
    pub gravity_speed_up: f64,
    /// Box edges (x, y, z).
    pub edges: [f64; 3],
    /// The solid species, in scenario order.
    pub solids: Vec<SolidPlan>,
    /// DEM normal stiffness k_n of each pair of solid species (symmetric, scenario order).
    pub stiffness: Vec<Vec<f64>>,
    /// DEM normal stiffness of each solid species against the walls.
    pub wall_stiffness: Vec<f64>,
    /// Where k_n comes from.
    pub stiffness_source: String,
    /// Warnings about the regime (Ma > 0.3, Re > 1, Pe < 1).
    pub warnings: Vec<String>,
}

/// Kinetic-theory viscosity of a DPD fluid with w_D = (1 − r)² (Marsh; PHYSICS §3.3).
pub fn kinetic_viscosity(density: f64, gamma: f64, kt: f64) -> f64 {
    45.0 * kt / (4.0 * std::f64::consts::PI * gamma) + 2.0 * std::f64::consts::PI * gamma * density * density / 1575.0
}

fn sphere_volume(radius: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

impl Plan {
    /// Converts a validated scenario.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        scenario.validate()?;
        let liquid = &scenario.liquid;
        let dpd = &scenario.dpd;
        let length = match (scenario.resolution.length_unit, scenario.resolution.n_ratio) {
            (Some(l), _) => l,
            (None, Some(n)) => scenario.solids.iter().map(|s| s.diameter.typical()).fold(0.0, f64::max) / n,
            (None, None) => {
                return Err(SedimentationError::field("resolution", "neither given", "length_unit or n_ratio"))
            }
        };
        let (viscosity, viscosity_source) = match dpd.viscosity {
            Some(eta) => (eta, "given (dpd.viscosity)".to_string()),
            None if (dpd.density, dpd.gamma, dpd.kt) == (3.0, 4.5, 1.0) => {
                (MEASURED_VISCOSITY, "measured at rho = 3, gamma = 4.5 (docs/validation.md)".to_string())
            }
            None => (
                kinetic_viscosity(dpd.density, dpd.gamma, dpd.kt),
                "kinetic-theory estimate: measure it with examples/poiseuille and set dpd.viscosity".to_string(),
            ),
        };
        let repulsion = match (liquid.repulsion, liquid.inverse_compressibility) {
            (Some(a), _) => a,
            (None, Some(k)) => (k - 1.0) * dpd.kt / (2.0 * GW_ALPHA * dpd.density),
            (None, None) => {
                return Err(SedimentationError::field(
                    "liquid",
                    "neither given",
                    "repulsion or inverse_compressibility",
                ))
            }
        };
        let mass = liquid.density * length.powi(3) / dpd.density;
        let kinematic_physical = liquid.viscosity / liquid.density;
        let time = viscosity / dpd.density * length * length / kinematic_physical;
        let gravity = scenario
            .gravity
            .dpd_acceleration
            .unwrap_or(scenario.gravity.acceleration * scenario.gravity.speed_up * time * time / length);
        let sound_speed = ((1.0 + 2.0 * GW_ALPHA * repulsion * dpd.density / dpd.kt) * dpd.kt).sqrt();
        let edges = [
            scenario.container.cross_section[0] / length,
            scenario.container.cross_section[1] / length,
            scenario.container.height / length,
        ];
        let mut warnings = Vec::new();
        let mut solids = Vec::with_capacity(scenario.solids.len());
        for (k, s) in scenario.solids.iter().enumerate() {
            let (d_min, d_max) = s.diameter.range();
            let radius_range = (0.5 * d_min / length, 0.5 * d_max / length);
            let typical_radius = 0.5 * s.diameter.typical() / length;
            let field = format!("solid[{k}] ({}).diameter", s.name);
            for r in [radius_range.0, radius_range.1] {
                let (lo, hi) = fits::RADIUS_RANGE;
                if !(lo..=hi).contains(&r) {
                    return Err(SedimentationError::field(
                        field,
                        format!("{r:.3} DPD radii (L = {length:.3e} m)"),
                        format!("radii in [{lo}, {hi}] DPD units, where Eqs. 20-21 hold: change the diameters or resolution"),
                    ));
                }
            }
            let density_ratio = s.density / liquid.density;
            let mass_density = density_ratio * dpd.density;
            let typical_mass = mass_density * sphere_volume(typical_radius);
            let net_mass = (mass_density - dpd.density) * sphere_volume(typical_radius);
            let (repulsion, repulsion_source) = match dpd.solid_repulsion {
                RepulsionRule::Fit(FitName::Eq19) => {
                    (fits::min_repulsion_for_density(dpd.density, Eq19Reading::Amplitude)?, "Eq. 19".to_string())
                }
                RepulsionRule::Fit(FitName::Eq21) => {
                    (fits::min_repulsion_for_radius(radius_range.1)?, "Eq. 21 at the largest radius".to_string())
                }
                RepulsionRule::Value(a) => (a, "given (dpd.solid_repulsion)".to_string()),
            };
            let stokes_velocity = net_mass * gravity / (6.0 * std::f64::consts::PI * viscosity * typical_radius);
            let diameter = 2.0 * typical_radius;
            let plan = SolidPlan {
                name: s.name.clone(),
                radius_range,
                typical_radius,
                density_ratio,
                mass_density,
                typical_mass,
                cutoff: fits::cutoff(typical_radius)?,
                repulsion,
                repulsion_source,
                stokes_velocity,
                stokes_velocity_physical: stokes_velocity * length / time,
                reynolds: dpd.density * stokes_velocity.abs() * diameter / viscosity,
                mach: stokes_velocity.abs() / sound_speed,
                peclet: net_mass.abs() * gravity * typical_radius / dpd.kt,
                stokes_number: mass_density * stokes_velocity.abs() * diameter / (9.0 * viscosity),
                restitution: s.restitution,
                friction: s.friction,
                volume_fraction: s.volume_fraction,
            };
            if plan.mach > 0.3 {
                warnings.push(format!("{}: Mach number {:.3} > 0.3 (compressibility matters)", s.name, plan.mach));
            }
            if plan.reynolds > 1.0 {
                warnings.push(format!("{}: Reynolds number {:.3} > 1 (beyond Stokes flow)", s.name, plan.reynolds));
            }
            if plan.radius_range.1 > EQ19_VALIDATED_RADIUS && plan.repulsion < LARGE_GRAIN_REPULSION {
                warnings.push(format!(
                    "{}: grains up to r_S = {:.2} with a_SL = {:.0}: below {LARGE_GRAIN_REPULSION}, Stokes drag was \
                     measured within 10 % only up to r_S = {EQ19_VALIDATED_RADIUS} (at r_S = 4 with Eq. 19's 775.8 the \
                     grain settled 12-15 ± 5 % too fast, with 1,500 9 ± 7 %: docs/validation.md); set \
                     dpd.solid_repulsion",
                    s.name, plan.radius_range.1, plan.repulsion
                ));
            }
            if plan.peclet < 1.0 {
                warnings.push(format!(
                    "{}: Peclet number {:.3} < 1 (thermal noise dominates; grains diffuse more than they settle)",
                    s.name, plan.peclet
                ));
            }
            solids.push(plan);
        }
        if !scenario.container.side_walls {
            // Minimum image needs periodic edges of at least twice the longest interaction:
            // a DEM contact between the largest grains (with the contact search's 0.05
            // lookahead), the solid-fluid cutoff of the largest grain, or the mean-force
            // correction between the two largest grains.
            let r_max = solids.iter().map(|s| s.radius_range.1).fold(0.0, f64::max);
            let mut range = (2.0 * r_max + 0.05).max(fits::cutoff(r_max)?);
            if scenario.mean_force.correct {
                let typical = solids.iter().map(|s| s.typical_radius).fold(0.0, f64::max);
                range = range.max(2.0 * r_max + crate::calibration::coupling_range(typical, typical)?);
            }
            for axis in 0..2 {
                if edges[axis] < 2.0 * range {
                    return Err(SedimentationError::field(
                        format!("container.cross_section[{axis}]"),
                        scenario.container.cross_section[axis],
                        format!(
                            ">= {:.4e} m with periodic sides (twice the longest interaction, {range:.3} DPD units)",
                            2.0 * range * length
                        ),
                    ));
                }
            }
        }
        let n = solids.len();
        let (stiffness, wall_stiffness, stiffness_source) = match scenario.contact.stiffness {
            Some(k) => (vec![vec![k; n]; n], vec![k; n], "given (contact.stiffness)".to_string()),
            None => {
                let eps = scenario.contact.max_overlap;
                let pressure = bed_pressure(&solids, gravity, edges);
                let fluid_pressure = groot_warren_pressure(dpd.density, repulsion, dpd.kt);
                let pair = |a: &SolidPlan, b: Option<&SolidPlan>| {
                    let needed = automatic_stiffness(a, b, pressure, dpd.kt, eps);
                    needed.max(DEPLETION_MARGIN * depletion_stiffness(a, b, fluid_pressure))
                };
                (
                    solids.iter().map(|a| solids.iter().map(|b| pair(a, Some(b))).collect()).collect(),
                    solids.iter().map(|a| pair(a, None)).collect(),
                    format!(
                        "per pair, the smallest keeping overlaps below {eps} of the smaller diameter, and at least \
                         {DEPLETION_MARGIN} times the fluid's depletion stiffness"
                    ),
                )
            }
        };
        Ok(Self {
            units: UnitTable { length, mass, time },
            fluid: FluidPlan {
                density: dpd.density,
                repulsion,
                gamma: dpd.gamma,
                kt: dpd.kt,
                viscosity,
                viscosity_source,
                sound_speed,
            },
            gravity,
            gravity_speed_up: if gravity > 0.0 {
                gravity * length / (time * time * scenario.gravity.acceleration)
            } else {
                0.0
            },
            edges,
            solids,
            stiffness,
            wall_stiffness,
            stiffness_source,
            warnings,
        })
    }

    /// A human-readable report: unit table, DPD parameters, per-species numbers, warnings.
    pub fn report(&self) -> String {
        let u = &self.units;
        let f = &self.fluid;
        let mut out = format!(
            "units: length {:.4e} m, mass {:.4e} kg, time {:.4e} s\n\
             fluid: rho {} a {:.3} gamma {} kT {} eta {:.4} ({}), c_s {:.3}\n\
             box {:.2} x {:.2} x {:.2}, gravity {:.4e} ({:.4} x physical), k_n {:.4e}-{:.4e} ({})\n",
            u.length,
            u.mass,
            u.time,
            f.density,
            f.repulsion,
            f.gamma,
            f.kt,
            f.viscosity,
            f.viscosity_source,
            f.sound_speed,
            self.edges[0],
            self.edges[1],
            self.edges[2],
            self.gravity,
            self.gravity_speed_up,
            self.stiffness.iter().flatten().chain(&self.wall_stiffness).fold(f64::INFINITY, |a, &b| a.min(b)),
            self.stiffness.iter().flatten().chain(&self.wall_stiffness).fold(0.0, |a: f64, &b| a.max(b)),
            self.stiffness_source
        );
        out +=
            "species   radius      mass      r_cut   a_SL      U_Stokes   U (m/s)    Re       Ma       Pe       St\n";
        for s in &self.solids {
            out += &format!(
                "{:<8} {:.2}-{:.2} {:9.2} {:7.3} {:8.1} {:10.3e} {:10.3e} {:8.3} {:8.4} {:8.3} {:8.4}\n",
                s.name,
                s.radius_range.0,
                s.radius_range.1,
                s.typical_mass,
                s.cutoff,
                s.repulsion,
                s.stokes_velocity,
                s.stokes_velocity_physical,
                s.reynolds,
                s.mach,
                s.peclet,
                s.stokes_number
            );
        }
        for w in &self.warnings {
            out += &format!("warning: {w}\n");
        }
        out
    }
}

/// Pressure at the floor of the dry bed: the grains' full weight over the cross-section.
fn bed_pressure(solids: &[SolidPlan], gravity: f64, edges: [f64; 3]) -> f64 {
    let volume = edges[0] * edges[1] * edges[2];
    solids.iter().map(|s| s.volume_fraction * volume * s.mass_density * gravity).sum::<f64>() / (edges[0] * edges[1])
}

/// The DPD fluid's pressure p = ρ k_BT + α a ρ² (Groot & Warren 1997), DPD units.
fn groot_warren_pressure(density: f64, repulsion: f64, kt: f64) -> f64 {
    density * kt + GW_ALPHA * repulsion * density * density
}

/// How many times the fluid's depletion stiffness ([`depletion_stiffness`]) k_n is at least: the
/// contact's net stiffness k_n − k_dep is then at least 3/4 of k_n, so the peak overlaps stay
/// within 1.15 (impact) and 1.33 (static load) times the aimed-for ones.
const DEPLETION_MARGIN: f64 = 4.0;

/// Upper bound on the rate at which the fluid's depletion attraction between two touching
/// grains of species `a` and `b` (or `a` and a wall) grows as they overlap, force per DPD
/// length: the fluid (pressure `fluid_pressure`) kept out of both exclusion shells (radius
/// r_cut, Eq. 20, of the largest grains) pushes them together with p π ρ², ρ the radius of the
/// circle where the shells meet. The mean-force correction cancels the attraction at rest down
/// to contact and holds its contact value at overlap, so an overlap δ leaves an uncancelled
/// pull of about k_dep δ; a spring no stiffer than that lets the grains sink into each other.
/// Measured mean forces at contact are about half of p π ρ² (the fluid thins gradually
/// inside the shell), so this bounds k_dep from above.
fn depletion_stiffness(a: &SolidPlan, b: Option<&SolidPlan>, fluid_pressure: f64) -> f64 {
    let shell = |s: &SolidPlan| fits::cutoff(s.radius_range.1).unwrap_or(s.cutoff);
    let (r_a, shell_a) = (a.radius_range.1, shell(a));
    match b {
        // Against a plane at distance h from the centre: ρ² = A² − h², dρ²/dh = −2h at h = r_a.
        None => fluid_pressure * std::f64::consts::PI * 2.0 * r_a,
        // Centres d apart: the shells meet at x = (d² + A² − B²) / 2d from a's centre, ρ² = A² −
        // x², dρ²/dd = −x (1 − (A² − B²) / d²) at contact, d = r_a + r_b.
        Some(b) => {
            let (d, shell_b) = (r_a + b.radius_range.1, shell(b));
            let skew = (shell_a * shell_a - shell_b * shell_b) / (d * d);
            let x = 0.5 * d * (1.0 + skew);
            fluid_pressure * std::f64::consts::PI * (x * (1.0 - skew)).max(0.0)
        }
    }
}

/// The smallest k_n keeping the peak overlap of species `a` against `b` (or a wall) below
/// `max_overlap` of the smaller diameter, both on impact of the pair's heaviest grains at the
/// faster of their Stokes and thermal speeds (δ = v √(m_eff / k_n)) and under the dry bed's
/// floor `pressure` (F ≈ p D_a D_b, δ = F / k_n).
fn automatic_stiffness(a: &SolidPlan, b: Option<&SolidPlan>, pressure: f64, kt: f64, max_overlap: f64) -> f64 {
    let heaviest = |s: &SolidPlan| s.mass_density * sphere_volume(s.radius_range.1);
    let speed = |s: &SolidPlan| s.stokes_velocity.abs().max((3.0 * kt / heaviest(s)).sqrt());
    let (m_a, d_a) = (heaviest(a), 2.0 * a.radius_range.1);
    let (effective_mass, v, d_min, d_b) = match b {
        Some(b) => (
            m_a * heaviest(b) / (m_a + heaviest(b)),
            speed(a).max(speed(b)),
            2.0 * a.radius_range.0.min(b.radius_range.0),
            2.0 * b.radius_range.1,
        ),
        None => (m_a, speed(a), 2.0 * a.radius_range.0, d_a),
    };
    let allowed = max_overlap * d_min;
    (effective_mass * v * v / (allowed * allowed)).max(pressure * d_a * d_b / allowed)
}

/// The largest radius at which Eq. 19's a_SL keeps the measured Stokes drag within 10 %
/// (r_S = 2 and 3; docs/validation.md, "Solids in the fluid").
const EQ19_VALIDATED_RADIUS: f64 = 3.0;

/// The a_SL that kept the measured Stokes drag within 10 % at r_S = 4 (1.09 ± 0.07 at Re 3).
const LARGE_GRAIN_REPULSION: f64 = 1500.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    fn plan(name: &str) -> Plan {
        Plan::new(&presets::preset(name).unwrap()).unwrap()
    }

    fn fluid_pressure(plan: &Plan) -> f64 {
        groot_warren_pressure(plan.fluid.density, plan.fluid.repulsion, plan.fluid.kt)
    }

    #[test]
    fn grains_beyond_the_validated_radii_are_warned_of_until_a_sl_is_raised() {
        let warned = |p: &Plan| p.warnings.iter().filter(|w| w.contains("measured within 10 %")).count();
        // Table 2's Al grains reach r_S = 4.5 (D_Al 7-9 DPD units); its HDPE stays at 3.
        let mut table2 = presets::preset("table2").unwrap();
        assert_eq!(warned(&Plan::new(&table2).unwrap()), 1);
        table2.dpd.solid_repulsion = RepulsionRule::Value(LARGE_GRAIN_REPULSION);
        assert_eq!(warned(&Plan::new(&table2).unwrap()), 0);
        // The default preset's grains stay below r_S = 2.
        assert_eq!(warned(&plan("default")), 0);
    }

    #[test]
    fn the_depletion_stiffness_is_p_pi_r_for_equal_grains_and_symmetric() {
        let p = plan("default");
        let pressure = fluid_pressure(&p);
        let (al, hdpe) = (&p.solids[0], &p.solids[1]);
        let pi = std::f64::consts::PI;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        // Equal shells meet half-way: ρ² = A² − d²/4, |dρ²/dd| = d/2 = r.
        assert!(close(depletion_stiffness(al, Some(al), pressure), pressure * pi * al.radius_range.1));
        assert!(close(depletion_stiffness(al, None, pressure), 2.0 * pressure * pi * al.radius_range.1));
        assert!(close(depletion_stiffness(al, Some(hdpe), pressure), depletion_stiffness(hdpe, Some(al), pressure)));
        // Between the two equal-grain values: the smaller grain's shell meets the larger's
        // closer to the smaller's own centre.
        let mixed = depletion_stiffness(al, Some(hdpe), pressure);
        assert!(
            mixed > depletion_stiffness(hdpe, Some(hdpe), pressure)
                && mixed < depletion_stiffness(al, Some(al), pressure)
        );
    }

    #[test]
    fn contacts_are_stiffer_than_the_fluids_depletion_pull() {
        // At n_ratio = 5 the impact and bed-pressure rules alone give k_n = 150 between Al
        // grains, below the depletion stiffness (about 250): touching grains sank into each
        // other (overlap 3.0 of a diameter of 5 after 20,000 settling steps).
        for name in ["coarse-graining-5", "table2", "default", "al-size-50"] {
            let p = plan(name);
            let pressure = fluid_pressure(&p);
            for (a, sa) in p.solids.iter().enumerate() {
                let floor = DEPLETION_MARGIN * depletion_stiffness(sa, None, pressure);
                assert!(p.wall_stiffness[a] >= floor * (1.0 - 1e-12), "{name}: wall stiffness of {}", sa.name);
                for (b, sb) in p.solids.iter().enumerate() {
                    let floor = DEPLETION_MARGIN * depletion_stiffness(sa, Some(sb), pressure);
                    assert!(p.stiffness[a][b] >= floor * (1.0 - 1e-12), "{name}: {}-{}", sa.name, sb.name);
                }
            }
        }
        // Where the impact and pressure rules already give more, they decide: every preset at
        // the default's resolution keeps the springs of those two rules, and so do the two
        // coarsest coarse-graining presets.
        let coarse = ["coarse-graining-1", "coarse-graining-2", "coarse-graining-1-al20"];
        for &name in presets::NAMES.iter().filter(|n| !n.starts_with("coarse") && **n != "table2").chain(&coarse) {
            let p = plan(name);
            let bed = bed_pressure(&p.solids, p.gravity, p.edges);
            let eps = presets::preset(name).unwrap().contact.max_overlap;
            for (a, sa) in p.solids.iter().enumerate() {
                for (b, sb) in p.solids.iter().enumerate() {
                    assert_eq!(p.stiffness[a][b], automatic_stiffness(sa, Some(sb), bed, p.fluid.kt, eps), "{name}");
                }
                assert_eq!(p.wall_stiffness[a], automatic_stiffness(sa, None, bed, p.fluid.kt, eps), "{name}");
            }
        }
        // At n_ratio = 5 the floor decides, and is well above the old springs.
        let p = plan("coarse-graining-5");
        assert!(p.stiffness[0][0] > 6.0 * 150.0, "Al-Al k_n {}", p.stiffness[0][0]);
    }
}
