//! Ready-made scenarios: `default` (small, shows the gradation in minutes), `table2` (the
//! seed's Table 2), `solid-fraction-NN` (Fig. 13, NN = 10-50 % solids) and `al-size-DD`
//! (Fig. 15, D_Al = 28/36/42/50 μm), `coarse-graining-N` (Table 1 and Figs. 4-6: Al alone at
//! n_ratio N = 1-5) and `coarse-graining-1-alPP` (ϕ_Al = 10/15/20 % at n_ratio 1). All use
//! ethanol at 20 °C.

use crate::error::{Result, SedimentationError};
use crate::scenario::*;

/// Aluminium density, kg/m³.
pub const ALUMINIUM_DENSITY: f64 = 2700.0;
/// HDPE density, kg/m³ (930-970; PHYSICS §5.1).
pub const HDPE_DENSITY: f64 = 950.0;
/// Ethanol density at 20 °C, kg/m³.
pub const ETHANOL_DENSITY: f64 = 789.0;
/// Ethanol viscosity at 20 °C, Pa·s.
pub const ETHANOL_VISCOSITY: f64 = 1.144e-3;

/// Names [`preset`] knows.
pub const NAMES: &[&str] = &[
    "default",
    "table2",
    "solid-fraction-10",
    "solid-fraction-20",
    "solid-fraction-30",
    "solid-fraction-40",
    "solid-fraction-50",
    "al-size-28",
    "al-size-36",
    "al-size-42",
    "al-size-50",
    "coarse-graining-1",
    "coarse-graining-2",
    "coarse-graining-3",
    "coarse-graining-4",
    "coarse-graining-5",
    "coarse-graining-1-al10",
    "coarse-graining-1-al15",
    "coarse-graining-1-al20",
];

/// `x` micrometres in metres (a division, so round numbers stay round in TOML).
fn um(x: f64) -> f64 {
    x / 1e6
}

fn ethanol() -> Liquid {
    // a = 95 k_BT / ρ (seed §2.3.1), given as κ⁻¹ = 1 + 2 · 0.101 · 95 = 20.19.
    Liquid {
        name: "ethanol".into(),
        density: ETHANOL_DENSITY,
        viscosity: ETHANOL_VISCOSITY,
        repulsion: None,
        inverse_compressibility: Some(1.0 + 2.0 * crate::units::GW_ALPHA * 95.0),
    }
}

fn solid(name: &str, density: f64, diameter: Diameters, volume_fraction: f64) -> Solid {
    Solid { name: name.into(), density, diameter, volume_fraction, restitution: 0.5, friction: 0.3 }
}

fn gaussian(mean: f64, sd: f64, min: f64, max: f64) -> Diameters {
    Diameters::Gaussian { mean: um(mean), sd: um(sd), min: um(min), max: um(max) }
}

/// The small default: Al 38-45 μm and HDPE 21-28 μm (the experiment's sieve fractions, Gaussian
/// within them), 5 % each by volume, in a 150 × 150 × 480 μm column at L = 12.5 μm (grains
/// 1.7-3.6 DPD units across, about 11,000 fluid particles and 84 grains), gravity × 50 so that
/// Al settles at about 0.2 DPD units per time unit (Re ≈ 2: a warning says so), for at most
/// 12 ms of physical time.
fn default_scenario() -> Scenario {
    Scenario {
        name: "default".into(),
        seed: 2026,
        liquid: ethanol(),
        solids: vec![
            solid("Al", ALUMINIUM_DENSITY, gaussian(41.5, 2.0, 38.0, 45.0), 0.05),
            solid("HDPE", HDPE_DENSITY, gaussian(24.5, 2.0, 21.0, 28.0), 0.05),
        ],
        container: Container { height: um(480.0), cross_section: [um(150.0); 2], side_walls: false },
        resolution: Resolution { length_unit: Some(um(12.5)), n_ratio: None },
        dpd: DpdSettings::default(),
        contact: ContactSettings { max_overlap: 0.02, ..Default::default() },
        mean_force: MeanForceSettings::default(),
        time_step: TimeStepPolicy::default(),
        gravity: GravitySettings { speed_up: 50.0, ..Default::default() },
        stop: StopCriteria { max_time: 12.0e-3, settled_window: 40.0, ..Default::default() },
        output: OutputSettings {
            record_every: 500,
            trajectory_every: 10_000,
            checkpoint_every: 20_000,
            ..Default::default()
        },
    }
}

/// The seed's Table 2: height 300 DPD units at L = 5.2 μm (1.56 mm), D_Al = 7-9 and
/// D_HDPE = 4-6 units (36.4-46.8 μm and 20.8-31.2 μm, uniform), ϕ_Al = 2.5 %, ϕ_HDPE = 7.5 %,
/// a 30 × 30 unit cross-section (set `container.cross_section` for another).
fn table2() -> Scenario {
    let mut s = default_scenario();
    s.name = "table2".into();
    s.solids = vec![
        solid("Al", ALUMINIUM_DENSITY, Diameters::Uniform { min: um(36.4), max: um(46.8) }, 0.025),
        solid("HDPE", HDPE_DENSITY, Diameters::Uniform { min: um(20.8), max: um(31.2) }, 0.075),
    ];
    s.container = Container { height: um(1560.0), cross_section: [um(156.0); 2], side_walls: false };
    s.resolution = Resolution { length_unit: Some(um(5.2)), n_ratio: None };
    s.stop.max_time = 1.0;
    s
}

/// The default for a trend study: settling runs to its time limit. From 20 % solids the
/// suspension settles hindered, its Al at about 5 % of Stokes' speed, so the default's speed
/// criterion (centroids slower than 5 % of Stokes over 40 time units) ended those runs with
/// the grains still spread through the column.
fn trend_study(name: String) -> Scenario {
    let mut s = default_scenario();
    s.name = name;
    s.stop.settled_speed_fraction = 0.0;
    s
}

/// Fig. 13: the default with `percent` % solids, Al:HDPE = 1:3, for the whole 12 ms.
fn solid_fraction(percent: f64) -> Scenario {
    let mut s = trend_study(format!("solid-fraction-{percent}"));
    s.solids[0].volume_fraction = 0.25 * percent / 100.0;
    s.solids[1].volume_fraction = 0.75 * percent / 100.0;
    s
}

/// Fig. 15: D_Al = `diameter` μm (± 1 μm Gaussian, ± 3 μm range), D_HDPE = 24 μm, ϕ_Al = 5 %,
/// ϕ_HDPE = 15 %, in a 170 μm wide column, for 36 ms (in 12 ms the Al falls 1-6 of the
/// column's 38 units at these 20 % solids).
fn al_size(diameter: f64) -> Scenario {
    let mut s = trend_study(format!("al-size-{diameter}"));
    s.stop.max_time = 36.0e-3;
    s.solids[0].diameter = gaussian(diameter, 1.0, diameter - 3.0, diameter + 3.0);
    s.solids[1].diameter = gaussian(24.0, 1.0, 21.0, 27.0);
    s.solids[0].volume_fraction = 0.05;
    s.solids[1].volume_fraction = 0.15;
    // Wide enough for the mean-force correction between the largest Al grains (53 μm).
    s.container.cross_section = [um(170.0); 2];
    s
}

/// Al grain diameter of the coarse-graining study, m (the default's mean; one size, so that
/// n_ratio = D_Al / L holds for every grain).
const COARSE_GRAINING_DIAMETER: f64 = 41.5e-6;

/// Table 1 and Figs. 4-6: Al grains alone (ϕ_Al = `percent` %) at n_ratio = `n` (L = D_Al / n),
/// the seed's g_DPD = 0.202 / n³ (PHYSICS §5.4) and suspension height 200 n DPD units (8.3 mm
/// for every n), in a 5 D_Al wide periodic cross-section (the least the mean-force correction
/// allows at n_ratio = 1).
fn coarse_graining(n: u32, percent: f64) -> Scenario {
    let mut s = default_scenario();
    s.name = if percent == 5.0 { format!("coarse-graining-{n}") } else { format!("coarse-graining-{n}-al{percent}") };
    let d = COARSE_GRAINING_DIAMETER;
    s.solids = vec![solid("Al", ALUMINIUM_DENSITY, Diameters::Uniform { min: d, max: d }, percent / 100.0)];
    s.resolution = Resolution { length_unit: None, n_ratio: Some(n as f64) };
    s.container = Container { height: 200.0 * d, cross_section: [5.0 * d; 2], side_walls: false };
    s.gravity = GravitySettings { dpd_acceleration: Some(0.202 / (n as f64).powi(3)), ..Default::default() };
    s.stop.max_time = 1.0;
    s
}

/// The preset called `name` (see [`NAMES`]).
pub fn preset(name: &str) -> Result<Scenario> {
    let number = |prefix: &str| name.strip_prefix(prefix).and_then(|n| n.parse::<f64>().ok());
    let scenario = match name {
        "default" => default_scenario(),
        "table2" => table2(),
        _ if NAMES.contains(&name) && name.starts_with("solid-fraction-") => {
            solid_fraction(number("solid-fraction-").unwrap_or(10.0))
        }
        _ if NAMES.contains(&name) && name.starts_with("al-size-") => al_size(number("al-size-").unwrap_or(28.0)),
        _ if NAMES.contains(&name) && name.starts_with("coarse-graining-1-al") => {
            coarse_graining(1, number("coarse-graining-1-al").unwrap_or(5.0))
        }
        _ if NAMES.contains(&name) && name.starts_with("coarse-graining-") => {
            coarse_graining(number("coarse-graining-").unwrap_or(1.0) as u32, 5.0)
        }
        _ => return Err(SedimentationError::UnknownPreset { name: name.into(), known: NAMES.join(", ") }),
    };
    scenario.validate()?;
    Ok(scenario)
}
