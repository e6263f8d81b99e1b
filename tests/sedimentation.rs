//! The sedimentation workflow: scenario checks, the unit conversion's reference numbers, a
//! reduced run whose sediment must be graded, and a crash-and-resume that must give bitwise the
//! same result.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use dpdem::sedimentation::scenario::{Diameters, Scenario};
use dpdem::sedimentation::{
    mixing, presets, run, Observer, Plan, Progress, Quiet, RunOptions, SedimentationError, Summary,
};

fn message(result: Result<impl std::fmt::Debug, SedimentationError>) -> String {
    result.expect_err("must be refused").to_string()
}

/// A column small enough for a test: 12 × 12 × 12.8 DPD units (L = 12.5 μm), Al 38-45 μm and
/// HDPE 21-28 μm at 6 % each, gravity × 150 so Al settles within the run, and a coarse, short
/// mean-force calibration.
fn small() -> Scenario {
    let mut s = presets::preset("default").unwrap();
    s.name = "small".into();
    s.container.height = 160e-6;
    s.solids[0].volume_fraction = 0.06;
    s.solids[1].volume_fraction = 0.06;
    s.gravity.speed_up = 150.0;
    s.mean_force.gap_step = 0.35;
    s.mean_force.equilibrate_time = 1.0;
    s.mean_force.sample_time = 4.0;
    s.stop.max_time = 1.5e-3;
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

    // Species names key the output columns: a repeated one (in any case) or one that is not a
    // single CSV field is refused.
    let mut s = base.clone();
    s.solids[1].name = "al".to_string();
    let e = message(s.validate());
    assert!(e.contains("solid[1] (al).name") && e.contains("solid[0]'s \"Al\""), "{e}");
    s.solids[1].name = "HDPE, coarse".to_string();
    let e = message(s.validate());
    assert!(e.contains("solid[1] (HDPE, coarse).name") && e.contains("letters, digits"), "{e}");

    let mut s = base.clone();
    s.stop.relax_max_time = 0.5 * s.stop.relax_time;
    let e = message(s.validate());
    assert!(e.contains("stop.relax_max_time") && e.contains(">= stop.relax_time"), "{e}");
    // A scenario written before the field existed still reads, with its default.
    let old = toml.replace("relax_max_time = 50.0\n", "");
    assert!(!old.contains("relax_max_time"), "the preset's TOML names the field");
    assert_eq!(Scenario::from_toml(&old, "old.toml").unwrap(), base);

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
        // Every preset converts: its grains fit the fits' range and its box the interactions.
        Plan::new(&s).unwrap_or_else(|e| panic!("preset {name}: {e}"));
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

/// Column `name` of settling.csv, as numbers.
fn settling_column(dir: &std::path::Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("settling.csv")).unwrap();
    let mut lines = text.lines();
    let k = lines.next().unwrap().split(',').position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// A bed this thin (about one Al diameter) cannot show five graded layers: the full default
/// preset does (docs/validation.md). What the small column asserts is the mechanism, Al
/// overtaking HDPE at a hindered Stokes speed, and that every grain arrives in the bed.
#[test]
fn a_small_column_segregates_and_balances() {
    let dir = out_dir("segregates");
    let scenario = small();
    let mut progress = SettleProgress::default();
    let summary = run(&scenario, &RunOptions { out_dir: Some(dir.clone()), resume: false }, &mut progress).unwrap();
    // Stopped by its time limit, settling ran exactly the steps its progress announced, and no
    // fewer than the limit asks for.
    let settle = &summary.settle;
    assert_eq!(settle.stop, dpdem::sedimentation::workflow::StopReason::TimeLimit);
    assert!(progress.0.iter().all(|&(_, max)| max == settle.steps), "announced {:?}, ran {}", progress.0, settle.steps);
    assert!(settle.time_s >= scenario.stop.max_time && settle.time_s < scenario.stop.max_time * 1.1, "{settle:?}");
    let (time, al, hdpe) = (
        settling_column(&dir, "time"),
        settling_column(&dir, "Al_centroid_z"),
        settling_column(&dir, "HDPE_centroid_z"),
    );
    // Al's centroid over the first third of the run, before the bed stops it.
    let third = time.len() / 3;
    let al_speed = (al[0] - al[third]) / (time[third] - time[0]);
    let stokes = summary.plan.solids[0].stokes_velocity;
    let (al_drop, hdpe_drop) = (al[0] - al[al.len() - 1], hdpe[0] - hdpe[hdpe.len() - 1]);
    println!("Al settles at {:.3} of Stokes; centroid drops: Al {al_drop:.2}, HDPE {hdpe_drop:.2}", al_speed / stokes);
    assert!(al_speed > 0.1 * stokes && al_speed < 1.1 * stokes, "Al at {al_speed} against Stokes {stokes}");
    assert!(hdpe_drop < 0.3 * al_drop, "HDPE centroid fell {hdpe_drop}, Al's {al_drop}");

    // Every grain of the mixture is in the dried bed, with its volume: the layers' mean equals
    // the mixture's Al fraction of the solids.
    let g = &summary.gradation;
    let mixed = summary.mixing.volume_fractions[0] / summary.mixing.volume_fractions.iter().sum::<f64>();
    assert!((g.overall_fractions[0] - mixed).abs() < 1e-9, "bed {} vs mixture {mixed}", g.overall_fractions[0]);
    assert!((g.layer_weighted_fractions[0] - g.overall_fractions[0]).abs() < 1e-9, "mass balance over the layers");
    assert!((mixed - 0.5).abs() < 0.05, "realised Al fraction of the solids {mixed}");
    assert!(summary.relax.closest_fluid > 0.0, "a fluid particle inside a grain");
    // The relaxation ends with the fluid at k_BT: within 2 %, or three standard deviations of
    // the temperature of its fluid particles where that is wider.
    let fluid = summary.mixing.fluid_particles as f64;
    let tolerance = (3.0 * (2.0 / (3.0 * fluid)).sqrt()).max(0.02);
    let (before, after) = summary.relax.fluid_temperature;
    println!("relaxation: {} steps, fluid temperature {before:.4} -> {after:.4}", summary.relax.steps);
    assert!((after - 1.0).abs() <= tolerance, "fluid at {after} after the relaxation (tolerance {tolerance})");
    assert!(summary.dry.at_rest);
    assert_eq!(summary.mean_force.len(), 3, "Al-Al, Al-HDPE and HDPE-HDPE tables");
    for name in [
        "summary.json",
        "gradation.csv",
        "gradation.svg",
        "settling.csv",
        "trajectory.dump",
        "bed.dump",
        "scenario.toml",
    ] {
        assert!(dir.join(name).exists(), "{name} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let layers = json["layers"].as_array().unwrap();
    assert_eq!(layers.len(), 5);
    for l in layers {
        let (al, hdpe) = (l["al_fraction"].as_f64().unwrap(), l["hdpe_fraction"].as_f64().unwrap());
        assert!((al + hdpe - 1.0).abs() < 1e-9 && l["mixture_density"].as_f64().unwrap() > 900.0);
    }
    assert!(std::fs::read_to_string(dir.join("gradation.svg")).unwrap().contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The settling stage's progress reports: (step, steps at most).
#[derive(Default)]
struct SettleProgress(Vec<(u64, u64)>);

impl Observer for SettleProgress {
    fn progress(&mut self, p: &Progress) {
        if p.stage == "settle" {
            self.0.push((p.step, p.steps_max));
        }
    }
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

/// Runs `scenario` whole, and again crashed after settling step `crash_after` (past a
/// checkpoint) and resumed: the two give the same summary, state and files.
fn crash_and_resume(name: &str, scenario: &Scenario, crash_after: u64) {
    let whole_dir = out_dir(&format!("{name}-whole"));
    let whole = run(scenario, &RunOptions { out_dir: Some(whole_dir.clone()), resume: false }, &mut Quiet).unwrap();

    let dir = out_dir(&format!("{name}-crashed"));
    let crashed = catch_unwind(AssertUnwindSafe(|| {
        let _ =
            run(scenario, &RunOptions { out_dir: Some(dir.clone()), resume: false }, &mut Crash { after: crash_after });
    }));
    assert!(crashed.is_err(), "the run was meant to crash");
    let resumed = run(scenario, &RunOptions { out_dir: Some(dir.clone()), resume: true }, &mut Quiet).unwrap();
    assert_eq!(resumed.state_hash, whole.state_hash);
    assert_eq!(without_elapsed(&resumed), without_elapsed(&whole));
    let read = |d: &PathBuf, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(read(&dir, "trajectory.dump"), read(&whole_dir, "trajectory.dump"));
    assert_eq!(read(&dir, "bed.dump"), read(&whole_dir, "bed.dump"));
    assert_eq!(read(&dir, "settling.csv"), read(&whole_dir, "settling.csv"));

    // A foreign file in place of the checkpoint is refused, not loaded.
    std::fs::write(dir.join("checkpoint.bin"), b"not a checkpoint at all, just text").unwrap();
    let e = message(run(scenario, &RunOptions { out_dir: Some(dir.clone()), resume: true }, &mut Quiet));
    assert!(e.contains("checkpoint.bin") && e.contains("magic"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole_dir);
}

/// The small column, short, with a coarse calibration: only bitwise identity matters for a
/// resume (the calibration is part of the checkpoint).
fn short() -> Scenario {
    let mut scenario = small();
    scenario.stop.max_time = 0.75e-3;
    scenario.mean_force.gap_step = 0.7;
    scenario.mean_force.sample_time = 2.0;
    scenario
}

#[test]
fn a_crashed_run_resumes_bitwise() {
    crash_and_resume("plain", &short(), 5000);
}

#[test]
fn a_run_crashed_before_its_first_settling_checkpoint_resumes_from_the_relaxed_state() {
    // The crash comes at the first record, long before the first checkpoint of settling: the
    // run resumes from the relaxed state it checkpointed before its first step.
    crash_and_resume("relaxed", &short(), 0);
}

#[test]
fn a_crashed_run_with_inner_steps_resumes_bitwise() {
    // r-RESPA: the grains' forces on 4 inner steps, whose contact history counts inner steps.
    let mut scenario = short();
    scenario.time_step.inner_steps = 4;
    scenario.output.record_every = 50;
    scenario.output.trajectory_every = 400;
    scenario.output.checkpoint_every = 800;
    crash_and_resume("respa", &scenario, 1000);
}

#[test]
fn mixing_reaches_the_seeds_densest_case_without_overlap() {
    let scenario = presets::preset("solid-fraction-50").unwrap();
    let plan = Plan::new(&scenario).unwrap();
    let (particles, report) = mixing::mix(&scenario, &plan).unwrap();
    let reached: f64 = report.volume_fractions.iter().sum();
    assert!((reached - 0.5).abs() < 0.005, "solid volume fraction {reached}");
    println!(
        "{} grains: {} by random sequential addition, {} pushed apart in {} sweeps",
        report.grains.iter().sum::<usize>(),
        report.placed_directly,
        report.placed_by_relaxation,
        report.relaxation_sweeps
    );
    // Checked here pair by pair, not through the placement's own grid.
    let domain = mixing::domain(&scenario, &plan).unwrap();
    let grains: Vec<usize> = (0..particles.len()).filter(|&i| particles.species()[i] != mixing::FLUID).collect();
    let (x, r) = (particles.positions(), particles.radii());
    for (k, &i) in grains.iter().enumerate() {
        for &j in &grains[k + 1..] {
            let overlap = r[i] + r[j] - domain.minimum_image(x[i] - x[j]).length();
            assert!(overlap <= 1e-3 * r[i].min(r[j]) * 2.0, "grains {i} and {j} overlap by {overlap}");
        }
    }

    // Beyond what spheres can be packed to by placement, a clear error with what was reached.
    let mut dense = scenario.clone();
    dense.solids[0].volume_fraction = 0.31;
    dense.solids[1].volume_fraction = 0.31;
    dense.solids[1].diameter = dense.solids[0].diameter;
    match Plan::new(&dense).and_then(|plan| mixing::mix(&dense, &plan)) {
        Ok((_, report)) => panic!("62 % of equal spheres placed: {report:?}"),
        Err(e) => assert!(e.to_string().contains("reached"), "{e}"),
    }
}

#[test]
fn mixing_spreads_every_species_evenly_through_the_column() {
    for name in ["default", "solid-fraction-20"] {
        let scenario = presets::preset(name).unwrap();
        let plan = Plan::new(&scenario).unwrap();
        let (particles, _) = mixing::mix(&scenario, &plan).unwrap();
        let height = plan.edges[2];
        for k in 0..scenario.solids.len() {
            let z: Vec<f64> = (0..particles.len())
                .filter(|&i| particles.species()[i].index() == k + 1)
                .map(|i| particles.positions()[i].z)
                .collect();
            let centroid = z.iter().sum::<f64>() / z.len() as f64;
            // Uniform sampling of ~30-170 grains would scatter this by 1-2 DPD units (1σ).
            assert!(
                (centroid - 0.5 * height).abs() < 0.01 * height,
                "{name} species {k}: centroid {centroid} of {height}"
            );
            // Each fifth of the column holds a fifth of the species' grains, within one grain.
            for layer in 0..5 {
                let inside = z
                    .iter()
                    .filter(|&&h| h >= layer as f64 * height / 5.0 && h < (layer + 1) as f64 * height / 5.0)
                    .count();
                assert!(
                    (inside as f64 - z.len() as f64 / 5.0).abs() <= 1.0 + 0.05 * z.len() as f64,
                    "{name} species {k} layer {layer}: {inside} of {}",
                    z.len()
                );
            }
        }
    }
}
