//! The sedimentation workflow: scenario checks, the unit conversion's reference numbers, a
//! reduced run whose sediment must be graded, and a crash-and-resume that must give bitwise the
//! same result.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use dpdem::sedimentation::scenario::{Diameters, Scenario};
use dpdem::sedimentation::{presets, run, Observer, Plan, Progress, Quiet, RunOptions, SedimentationError, Summary};

fn message(result: Result<impl std::fmt::Debug, SedimentationError>) -> String {
    result.expect_err("must be refused").to_string()
}

/// A column small enough for a test: 10 × 10 × 24 DPD units (L = 10 μm), Al 38-45 μm and HDPE
/// 21-28 μm at 6 % each, gravity × 150 so Al settles within the run.
fn small() -> Scenario {
    let mut s = presets::preset("default").unwrap();
    s.name = "small".into();
    s.container.height = 240e-6;
    s.solids[0].volume_fraction = 0.06;
    s.solids[1].volume_fraction = 0.06;
    s.gravity.speed_up = 150.0;
    s.stop.max_time = 2.0e-3;
    s.output.record_every = 250;
    s.output.trajectory_every = 2000;
    s.output.checkpoint_every = 4000;
    s
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dpdem-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn bad_scenarios_name_the_field_and_its_range() {
    let base = presets::preset("default").unwrap();
    let toml = base.to_toml().unwrap();
    let unknown = toml.replacen("[container]", "[container]\ndiameter = 3.0", 1);
    let e = message(Scenario::from_toml(&unknown, "x.toml"));
    assert!(e.contains("x.toml") && e.contains("diameter"), "{e}");

    let mut s = base.clone();
    s.solids[0].volume_fraction = 0.4;
    s.solids[1].volume_fraction = 0.3;
    let e = message(s.validate());
    assert!(e.contains("volume_fraction") && e.contains("0.64"), "{e}");

    let mut s = base.clone();
    s.solids[1].diameter = Diameters::Uniform { min: 30e-6, max: 20e-6 };
    let e = message(s.validate());
    assert!(e.contains("solid[1] (HDPE).diameter.min") && e.contains("<= diameter.max"), "{e}");

    let mut s = base.clone();
    s.container.cross_section[1] = 40e-6;
    let e = message(s.validate());
    assert!(e.contains("container.cross_section[1]") && e.contains("largest grain"), "{e}");
    // Wider than a grain but too narrow for minimum image across the periodic sides.
    s.container.cross_section[1] = 80e-6;
    let e = message(Plan::new(&s));
    assert!(e.contains("container.cross_section[1]") && e.contains("twice the longest interaction"), "{e}");

    let mut s = base.clone();
    s.solids[0].density = -2700.0;
    let e = message(s.validate());
    assert!(e.contains("solid[0] (Al).density") && e.contains("> 0"), "{e}");

    let e = message(presets::preset("chute"));
    assert!(e.contains("\"chute\"") && e.contains("default") && e.contains("al-size-50"), "{e}");

    // Grains too small for the solid-fluid fits at this resolution.
    let mut s = base.clone();
    s.resolution.length_unit = Some(40e-6);
    let e = message(Plan::new(&s));
    assert!(e.contains("solid[0] (Al).diameter") && e.contains("[0.5, 7]"), "{e}");

    for name in presets::NAMES {
        let s = presets::preset(name).unwrap();
        assert_eq!(Scenario::from_toml(&s.to_toml().unwrap(), name).unwrap(), s, "{name} round trip");
    }
}

#[test]
fn the_unit_conversion_gives_the_reference_numbers() {
    // PHYSICS §5.3: an Al grain of radius 4 weighs 2752 fluid masses and an HDPE grain of radius
    // 2.5 weighs 236.4 at ρ_DPD = 3 in ethanol (789 kg/m³).
    let mut s = presets::preset("default").unwrap();
    s.resolution.length_unit = Some(5e-6);
    s.solids[0].diameter = Diameters::Uniform { min: 40e-6, max: 40e-6 };
    s.solids[1].diameter = Diameters::Uniform { min: 25e-6, max: 25e-6 };
    s.container.height = 2e-3;
    let plan = Plan::new(&s).unwrap();
    assert!((plan.solids[0].typical_mass - 2752.0).abs() < 0.5, "{}", plan.solids[0].typical_mass);
    assert!((plan.solids[1].typical_mass - 236.4).abs() < 0.05, "{}", plan.solids[1].typical_mass);
    // τ = ν_D L² / ν_f and g_D = g τ² / L.
    let nu_f = s.liquid.viscosity / s.liquid.density;
    let tau = 0.877 / 3.0 * 25e-12 / nu_f;
    assert!((plan.units.time / tau - 1.0).abs() < 1e-12);
    assert!((plan.gravity / (9.81 * s.gravity.speed_up * tau * tau / 5e-6) - 1.0).abs() < 1e-12);
    // The Stokes velocity is the net weight over 6π η r, and Re = ρ U D / η.
    let al = &plan.solids[0];
    let weight = (al.mass_density - 3.0) * 4.0 / 3.0 * std::f64::consts::PI * 64.0 * plan.gravity;
    assert!((al.stokes_velocity - weight / (6.0 * std::f64::consts::PI * 0.877 * 4.0)).abs() < 1e-12);
    assert!((al.reynolds - 3.0 * al.stokes_velocity * 8.0 / 0.877).abs() < 1e-12);
    // Ethanol's κ⁻¹ = 20.19 gives the seed's a = 95/ρ.
    assert!((plan.fluid.repulsion - 95.0 / 3.0).abs() < 1e-9);
}

fn without_elapsed(summary: &Summary) -> serde_json::Value {
    let mut v = serde_json::to_value(summary).unwrap();
    v.as_object_mut().unwrap().remove("elapsed_seconds");
    v
}

#[test]
fn a_small_column_grades_and_balances() {
    let dir = out_dir("grades");
    let scenario = small();
    let summary = run(&scenario, &RunOptions { out_dir: Some(dir.clone()), resume: false }, &mut Quiet).unwrap();
    let g = &summary.gradation;
    let overall = g.overall_fractions[0];
    let (bottom, top) = (g.layers[0].fractions[0], g.layers[4].fractions[0]);
    assert!(bottom > overall && top < overall, "Al fraction bottom {bottom}, overall {overall}, top {top}");
    assert!((g.layer_weighted_fractions[0] - overall).abs() < 1e-9, "mass balance");
    assert!((overall - 0.5).abs() < 0.01, "realised Al fraction of the solids {overall}");
    assert!(summary.relax.closest_fluid > 0.0, "a fluid particle inside a grain");
    assert!(summary.dry.at_rest);
    for name in ["summary.json", "gradation.csv", "gradation.svg", "settling.csv", "trajectory.dump", "scenario.toml"] {
        assert!(dir.join(name).exists(), "{name} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(json["layers"][0]["al_fraction"].as_f64().unwrap() > json["layers"][4]["al_fraction"].as_f64().unwrap());
    assert!(std::fs::read_to_string(dir.join("gradation.svg")).unwrap().contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Stops the run by unwinding out of it once settling has passed `after` steps.
struct Crash {
    after: u64,
}

impl Observer for Crash {
    fn progress(&mut self, p: &Progress) {
        if p.stage == "settle" && p.step > self.after {
            panic!("simulated crash");
        }
    }
}

#[test]
fn a_crashed_run_resumes_bitwise() {
    let mut scenario = small();
    scenario.stop.max_time = 0.6e-3;
    let whole_dir = out_dir("whole");
    let whole = run(&scenario, &RunOptions { out_dir: Some(whole_dir.clone()), resume: false }, &mut Quiet).unwrap();

    let dir = out_dir("crashed");
    let crashed = catch_unwind(AssertUnwindSafe(|| {
        let _ = run(&scenario, &RunOptions { out_dir: Some(dir.clone()), resume: false }, &mut Crash { after: 5000 });
    }));
    assert!(crashed.is_err(), "the run was meant to crash");
    let resumed = run(&scenario, &RunOptions { out_dir: Some(dir.clone()), resume: true }, &mut Quiet).unwrap();
    assert_eq!(resumed.state_hash, whole.state_hash);
    assert_eq!(without_elapsed(&resumed), without_elapsed(&whole));
    let read = |d: &PathBuf, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(read(&dir, "trajectory.dump"), read(&whole_dir, "trajectory.dump"));
    assert_eq!(read(&dir, "settling.csv"), read(&whole_dir, "settling.csv"));

    // A foreign file in place of the checkpoint is refused, not loaded.
    std::fs::write(dir.join("checkpoint.bin"), b"not a checkpoint at all, just text").unwrap();
    let e = message(run(&scenario, &RunOptions { out_dir: Some(dir.clone()), resume: true }, &mut Quiet));
    assert!(e.contains("checkpoint.bin") && e.contains("magic"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole_dir);
}
