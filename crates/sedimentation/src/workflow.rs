//! The three stages end to end: mix (and relax the fluid), settle under gravity, dry, and cut
//! the dried bed into layers; with records, trajectories, checkpoints and a summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use dpd_core::{Domain, ParticleInit, Particles, Species, Vec3};
use integrator::Simulation;
use serde::{Deserialize, Serialize};

use crate::calibration::{self, PairCalibration};
use crate::checkpoint::{self, SimulationState};
use crate::error::{Result, SedimentationError};
use crate::gradation::{gradation, Gradation};
use crate::mixing::{self, Grid, MixingReport, FLUID};
use crate::model::{self, Stage};
use crate::output;
use crate::scenario::Scenario;
use crate::units::Plan;

/// What a long run tells its caller as it goes.
pub trait Observer {
    /// A line of information (unit table, stage reports, warnings).
    fn message(&mut self, _text: &str) {}
    /// Progress of a stage.
    fn progress(&mut self, _progress: &Progress) {}
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Quiet;

impl Observer for Quiet {}

/// Where a stage is.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// "relax", "settle" or "dry".
    pub stage: &'static str,
    /// Steps done in this stage.
    pub step: u64,
    /// Steps the stage runs at most.
    pub steps_max: u64,
    /// Simulated physical time of the stage in s.
    pub physical_time: f64,
    /// Fraction of grains in the bed (connected to the floor through contacts).
    pub settled_fraction: f64,
}

/// Where files go and whether to resume.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Output directory (created); `None` writes nothing.
    pub out_dir: Option<PathBuf>,
    /// Continue from `out_dir`'s checkpoint.
    pub resume: bool,
}

/// One row of `settling.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Step.
    pub step: u64,
    /// DPD time.
    pub time: f64,
    /// Physical time in s.
    pub time_s: f64,
    /// Fraction of grains in the bed.
    pub settled_fraction: f64,
    /// Kinetic temperature of the fluid.
    pub fluid_temperature: f64,
    /// Centroid height of each species.
    pub centroid: Vec<f64>,
    /// Mean vertical velocity of each species.
    pub mean_vz: Vec<f64>,
    /// Settling front of each species: the height below which 95 % of its grains lie.
    pub front: Vec<f64>,
}

/// How the fluid relaxation went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RelaxReport {
    /// Steps run (gravity off).
    pub steps: u64,
    /// Fluid temperature at the start and at the end.
    pub fluid_temperature: (f64, f64),
    /// Closest a fluid particle came to a grain surface, over the grain radius (> 0: outside).
    pub closest_fluid: f64,
}

/// Why settling ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Every species' centroid descends slower than the set fraction of its Stokes speed.
    Settled,
    /// The time limit.
    TimeLimit,
}

/// The settling stage's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettleReport {
    /// Steps.
    pub steps: u64,
    /// DPD time.
    pub time: f64,
    /// Physical time in s.
    pub time_s: f64,
    /// Why it ended.
    pub stop: StopReason,
    /// The time step.
    pub dt: f64,
    /// The limits the force fields reported (the smallest set the step).
    pub time_step_limits: Vec<(f64, String)>,
    /// Fluid temperature, mean and standard deviation over the records.
    pub fluid_temperature: (f64, f64),
}

/// The drying stage's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DryReport {
    /// Steps.
    pub steps: u64,
    /// The time step.
    pub dt: f64,
    /// Largest and final kinetic energy of the grains (translation and rotation).
    pub kinetic_energy: (f64, f64),
    /// Largest and final kinetic energy of the grains' vertical motion, Σ ½ m v_z², which
    /// `stop.dry_energy_fraction` is judged on.
    pub vertical_energy: (f64, f64),
    /// Whether it came to rest within the step limit.
    pub at_rest: bool,
}

/// What a run gives: its summary (also `summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// The scenario in DPD units.
    pub plan: Plan,
    /// The measured fluid-mediated mean force between grains of each pair of species, cancelled
    /// during the run (empty when `mean_force.correct` is off).
    pub mean_force: Vec<PairCalibration>,
    /// Stage 1.
    pub mixing: MixingReport,
    /// The fluid's relaxation.
    pub relax: RelaxReport,
    /// Stage 2.
    pub settle: SettleReport,
    /// Stage 3.
    pub dry: DryReport,
    /// The dried bed's layers.
    pub gradation: Gradation,
    /// Per layer, bottom first: `<species>_fraction` for every species (lower-case name) and
    /// `mixture_density` in kg/m³.
    pub layers: Vec<serde_json::Map<String, serde_json::Value>>,
    /// Steps of all stages.
    pub steps: u64,
    /// Particles at the start of settling (fluid and grains).
    pub particles: usize,
    /// State hash of the dried bed (hex).
    pub state_hash: String,
    /// Wall-clock seconds of this invocation.
    pub elapsed_seconds: f64,
}

/// The checkpoint's payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct SettleCheckpoint {
    scenario: String,
    state: SimulationState,
    records: Vec<Record>,
    mean_force: Vec<PairCalibration>,
    mixing: MixingReport,
    relax: RelaxReport,
    trajectory_bytes: u64,
}

/// File names inside the output directory.
pub mod files {
    /// The scenario as run.
    pub const SCENARIO: &str = "scenario.toml";
    /// Settling records.
    pub const SETTLING: &str = "settling.csv";
    /// The settling trajectory (LAMMPS `dump custom`, every `output.trajectory_every` steps).
    pub const TRAJECTORY: &str = "trajectory.dump";
    /// The dried bed, one frame of grains (LAMMPS `dump custom`).
    pub const BED: &str = "bed.dump";
    /// Checkpoint.
    pub const CHECKPOINT: &str = "checkpoint.bin";
    /// Layers.
    pub const GRADATION_CSV: &str = "gradation.csv";
    /// Plot.
    pub const GRADATION_SVG: &str = "gradation.svg";
    /// Summary.
    pub const SUMMARY: &str = "summary.json";
}

fn fluid_temperature(p: &Particles) -> f64 {
    let (mut ke, mut n) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.species()[i] == FLUID {
            ke += 0.5 * p.masses()[i] * p.velocities()[i].length_squared();
            n += 1;
        }
    }
    if n > 1 {
        2.0 * ke / (3.0 * (n as f64 - 1.0))
    } else {
        0.0
    }
}

/// Indices of the grains (everything but the fluid).
fn grain_indices(p: &Particles) -> Vec<usize> {
    (0..p.len()).filter(|&i| p.species()[i] != FLUID).collect()
}

/// Fraction of grains connected to the floor (the grains' wall at height `floor`) through
/// contacts (overlaps, the bed being held up by them; a gap of 10⁻³ of the smaller radius
/// still counts).
fn settled_fraction(p: &Particles, domain: &Domain, floor: f64) -> f64 {
    let grains = grain_indices(p);
    if grains.is_empty() {
        return 0.0;
    }
    let r_max = grains.iter().map(|&i| p.radii()[i]).fold(0.0, f64::max);
    let mut grid = Grid::new(domain, 2.2 * r_max);
    for (k, &i) in grains.iter().enumerate() {
        grid.insert(p.positions()[i], k);
    }
    let touching = |a: usize, b: usize| {
        let (i, j) = (grains[a], grains[b]);
        let (ri, rj) = (p.radii()[i], p.radii()[j]);
        domain.minimum_image(p.positions()[i] - p.positions()[j]).length() < ri + rj + 1e-3 * ri.min(rj)
    };
    let mut settled = vec![false; grains.len()];
    let mut stack: Vec<usize> = (0..grains.len())
        .filter(|&k| p.positions()[grains[k]].z - p.radii()[grains[k]] - floor < 1e-3 * p.radii()[grains[k]])
        .collect();
    stack.iter().for_each(|&k| settled[k] = true);
    while let Some(a) = stack.pop() {
        grid.for_near(p.positions()[grains[a]], |b| {
            if !settled[b] && touching(a, b) {
                settled[b] = true;
                stack.push(b);
            }
        });
    }
    settled.iter().filter(|&&s| s).count() as f64 / grains.len() as f64
}

/// The settling record of `sim` now; `floor` is the height of the grains' floor.
fn record(sim: &Simulation, species: usize, time_unit: f64, floor: f64) -> Record {
    let p = sim.particles();
    let mut heights = vec![Vec::new(); species];
    let mut vz = vec![0.0; species];
    for i in grain_indices(p) {
        let k = p.species()[i].index() - 1;
        heights[k].push(p.positions()[i].z);
        vz[k] += p.velocities()[i].z;
    }
    let mut centroid = vec![0.0; species];
    let mut front = vec![0.0; species];
    for k in 0..species {
        let n = heights[k].len().max(1) as f64;
        centroid[k] = heights[k].iter().sum::<f64>() / n;
        vz[k] /= n;
        heights[k].sort_by(f64::total_cmp);
        front[k] = heights[k]
            .get(((heights[k].len() as f64 * 0.95) as usize).min(heights[k].len().saturating_sub(1)))
            .copied()
            .unwrap_or(0.0);
    }
    Record {
        step: sim.step(),
        time: sim.time(),
        time_s: sim.time() * time_unit,
        settled_fraction: settled_fraction(p, sim.domain(), floor),
        fluid_temperature: fluid_temperature(p),
        centroid,
        mean_vz: vz,
        front,
    }
}

fn settling_csv(records: &[Record], names: &[String]) -> String {
    let mut out = String::from("step,time,time_s,settled_fraction,fluid_temperature");
    for n in names {
        out += &format!(",{n}_centroid_z,{n}_mean_vz,{n}_front_z");
    }
    out.push('\n');
    for r in records {
        out +=
            &format!("{},{:.4},{:.6e},{:.4},{:.5}", r.step, r.time, r.time_s, r.settled_fraction, r.fluid_temperature);
        for k in 0..names.len() {
            out += &format!(",{:.5},{:.6e},{:.5}", r.centroid[k], r.mean_vz[k], r.front[k]);
        }
        out.push('\n');
    }
    out
}

/// Whether every species' centroid descended slower than `fraction` of its Stokes speed over
/// the last `window` of time.
fn settled(records: &[Record], plan: &Plan, fraction: f64, window: f64) -> bool {
    if fraction == 0.0 {
        return false;
    }
    let Some(now) = records.last() else { return false };
    let Some(then) = records.iter().rev().find(|r| r.time <= now.time - window) else { return false };
    let span = now.time - then.time;
    plan.solids
        .iter()
        .enumerate()
        .all(|(k, s)| (then.centroid[k] - now.centroid[k]) / span < fraction * s.stokes_velocity)
}

/// Runs the scenario's three stages and the gradation, writing files to `options.out_dir`.
pub fn run(scenario: &Scenario, options: &RunOptions, observer: &mut dyn Observer) -> Result<Summary> {
    let started = Instant::now();
    let plan = Plan::new(scenario)?;
    observer.message(&plan.report());
    let out = options.out_dir.as_deref();
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| SedimentationError::io(dir, e))?;
    }
    let path = |name: &str| out.map(|d| d.join(name));
    let scenario_text = scenario.to_toml()?;
    let names: Vec<String> = scenario.solids.iter().map(|s| s.name.clone()).collect();
    let domain = mixing::domain(scenario, &plan)?;

    // Stage 1 (or the checkpoint that replaces it).
    let mut relax_seconds_per_step = f64::NAN;
    let resumed = match (options.resume, path(files::CHECKPOINT)) {
        (true, Some(file)) => {
            let saved: SettleCheckpoint = checkpoint::read(&file)?;
            if saved.scenario != scenario_text {
                return Err(SedimentationError::Checkpoint {
                    path: file.display().to_string(),
                    problem: "it was written for a different scenario".into(),
                });
            }
            observer.message(&format!("resuming from step {}", saved.state.step));
            Some(saved)
        }
        (true, None) => {
            return Err(SedimentationError::field(
                "resume",
                "no output directory",
                "an output directory to resume from",
            ))
        }
        _ => None,
    };
    let fresh = resumed.is_none();
    let mut ckpt = match resumed {
        Some(saved) => {
            if let Some(file) = path(files::TRAJECTORY) {
                truncate(&file, saved.trajectory_bytes)?;
            }
            saved
        }
        None => {
            if let Some(dir) = out {
                output::write_text(&dir.join(files::SCENARIO), &scenario_text)?;
                for name in [files::TRAJECTORY, files::CHECKPOINT] {
                    let _ = std::fs::remove_file(dir.join(name));
                }
            }
            let mean_force = mean_force_tables(scenario, &plan, observer)?;
            let (particles, mixing) = mixing::mix(scenario, &plan)?;
            observer.message(&format!(
                "mixing: {} grains ({} by random sequential addition, {} pushed apart in {} sweeps, max overlap {:.2e}), {} fluid particles",
                mixing.grains.iter().sum::<usize>(),
                mixing.placed_directly,
                mixing.placed_by_relaxation,
                mixing.relaxation_sweeps,
                mixing.max_overlap,
                mixing.fluid_particles
            ));
            let relax_started = Instant::now();
            let (state, relax) = relax(scenario, &plan, &mean_force, particles, domain.clone(), observer)?;
            relax_seconds_per_step = relax_started.elapsed().as_secs_f64() / relax.steps.max(1) as f64;
            SettleCheckpoint {
                scenario: scenario_text.clone(),
                state,
                records: Vec::new(),
                mean_force,
                mixing,
                relax,
                trajectory_bytes: 0,
            }
        }
    };

    // The relaxed state is the first checkpoint: a run stopped before its first settling
    // checkpoint resumes from it without the calibration, the mixing and the relaxation (the
    // settling stage starts from this state either way, so the trajectory is the same).
    if let (true, true, Some(file)) = (fresh, scenario.output.checkpoint_every > 0, path(files::CHECKPOINT)) {
        checkpoint::write_atomically(&file, &checkpoint::encode(&ckpt)?)?;
    }

    // Stage 2.
    let mut sim = rebuild(scenario, &plan, &ckpt.mean_force, &ckpt.state, &domain, Stage::Settle)?;
    let dt = sim.scheme().dt();
    let floor = model::wall_clearance(&plan)?;
    if ckpt.records.is_empty() {
        ckpt.records.push(record(&sim, names.len(), plan.units.time, floor));
    }
    let first_step = ckpt.records[0].step;
    // The stop criteria are judged at the records, on multiples of `record_every`: the time
    // limit ends the run at the first record at or past it.
    let record_every = scenario.output.record_every;
    let limit_steps = (scenario.stop.max_time / plan.units.time / dt).ceil() as u64;
    let max_steps = (first_step + limit_steps).div_ceil(record_every) * record_every - first_step;
    observer.message(&format!(
        "time step {dt:.4e} (smallest of the fluid's {} and: {}){}; settling runs at most {max_steps} steps{}",
        scenario.time_step.fluid,
        limit_lines(&sim).join(", "),
        match sim.inner_steps() {
            1 => String::new(),
            n => format!(", the grains' forces on {n} inner steps of {:.4e} (r-RESPA)", dt / n as f64),
        },
        if relax_seconds_per_step.is_finite() {
            format!(
                ", estimated wall time at most {:.1} min ({:.2} ms per step)",
                relax_seconds_per_step * max_steps as f64 / 60.0,
                relax_seconds_per_step * 1e3
            )
        } else {
            String::new()
        }
    ));
    let o = &scenario.output;
    let mut stop = None;
    let include_fluid = o.trajectory_fluid;
    let dump_filter = move |s: u16| include_fluid || s != FLUID.0;
    while stop.is_none() {
        let step = sim.step();
        let next = |every: u64| step.checked_div(every).map_or(u64::MAX, |k| (k + 1) * every);
        let target = next(o.record_every).min(next(o.trajectory_every)).min(next(o.checkpoint_every));
        sim.run(target - step)?;
        let step = sim.step();
        if step % o.record_every == 0 {
            let r = record(&sim, names.len(), plan.units.time, floor);
            observer.progress(&Progress {
                stage: "settle",
                step: step - first_step,
                steps_max: max_steps,
                physical_time: r.time_s - ckpt.records[0].time_s,
                settled_fraction: r.settled_fraction,
            });
            ckpt.records.push(r);
            if settled(&ckpt.records, &plan, scenario.stop.settled_speed_fraction, scenario.stop.settled_window) {
                stop = Some(StopReason::Settled);
            } else if step - first_step >= max_steps {
                stop = Some(StopReason::TimeLimit);
            }
        }
        if let (Some(file), true) = (path(files::TRAJECTORY), o.trajectory_every > 0 && step % o.trajectory_every == 0)
        {
            ckpt.trajectory_bytes += output::append_dump_frame(&file, step, &domain, sim.particles(), dump_filter)?;
        }
        if o.checkpoint_every > 0 && step % o.checkpoint_every == 0 && stop.is_none() {
            ckpt.state = SimulationState::capture(&sim);
            if let Some(file) = path(files::CHECKPOINT) {
                checkpoint::write_atomically(&file, &checkpoint::encode(&ckpt)?)?;
                output::write_text(&file.with_file_name(files::SETTLING), &settling_csv(&ckpt.records, &names))?;
            }
            sim = rebuild(scenario, &plan, &ckpt.mean_force, &ckpt.state, &domain, Stage::Settle)?;
        }
    }
    let temperatures: Vec<f64> = ckpt.records.iter().skip(1).map(|r| r.fluid_temperature).collect();
    let settle = SettleReport {
        steps: sim.step() - first_step,
        time: (sim.step() - first_step) as f64 * dt,
        time_s: (sim.step() - first_step) as f64 * dt * plan.units.time,
        stop: stop.unwrap_or(StopReason::TimeLimit),
        dt,
        time_step_limits: sim.time_step_limits().iter().map(|l| (l.dt, l.reason.clone())).collect(),
        fluid_temperature: mean_and_sd(&temperatures),
    };
    observer.message(&format!(
        "settling: {} steps ({:.1} DPD time, {:.3e} s), stopped by {:?}; fluid temperature {:.4} +- {:.4}",
        settle.steps, settle.time, settle.time_s, settle.stop, settle.fluid_temperature.0, settle.fluid_temperature.1
    ));
    if let Some(file) = path(files::SETTLING) {
        output::write_text(&file, &settling_csv(&ckpt.records, &names))?;
    }
    let particles = ckpt.state.particles.len();

    // Stage 3.
    let (dry_sim, dry) = dry(scenario, &plan, &sim, observer)?;
    let end_step = sim.step() + dry.steps;
    if let Some(file) = path(files::BED) {
        truncate(&file, 0)?;
        output::append_dump_frame(&file, end_step, dry_sim.domain(), dry_sim.particles(), |_| true)?;
    }

    // Gradation.
    let p = dry_sim.particles();
    let grains: Vec<(f64, f64, usize)> =
        (0..p.len()).map(|i| (p.positions()[i].z, p.radii()[i], p.species()[i].index() - 1)).collect();
    let densities: Vec<f64> = scenario.solids.iter().map(|s| s.density).collect();
    let area = plan.edges[0] * plan.edges[1];
    let gradation = gradation(&grains, o.layers, &names, &densities).with_area(area);
    let layers = gradation
        .layers
        .iter()
        .map(|l| {
            let mut m = serde_json::Map::new();
            for (name, f) in names.iter().zip(&l.fractions) {
                m.insert(format!("{}_fraction", crate::scenario::summary_key(name)), (*f).into());
            }
            m.insert("mixture_density".into(), l.mixture_density.into());
            m
        })
        .collect();
    let summary = Summary {
        scenario: scenario.name.clone(),
        plan,
        mean_force: ckpt.mean_force,
        mixing: ckpt.mixing,
        relax: ckpt.relax,
        settle,
        dry,
        gradation,
        layers,
        steps: end_step,
        particles,
        state_hash: format!("{:016x}", p.state_hash()),
        elapsed_seconds: started.elapsed().as_secs_f64(),
    };
    if let Some(dir) = out {
        output::write_text(&dir.join(files::GRADATION_CSV), &summary.gradation.to_csv())?;
        output::write_text(
            &dir.join(files::GRADATION_SVG),
            &output::gradation_svg(&summary.gradation, &format!("{}: gradation of the dried bed", scenario.name))?,
        )?;
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| SedimentationError::Io { path: files::SUMMARY.into(), source: std::io::Error::other(e) })?;
        output::write_text(&dir.join(files::SUMMARY), &json)?;
    }
    Ok(summary)
}

/// The time-step limits of `sim`, one "reason Δt" each.
fn limit_lines(sim: &Simulation) -> Vec<String> {
    sim.time_step_limits().iter().map(|l| format!("{} {:.4e}", l.reason, l.dt)).collect()
}

fn mean_and_sd(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (mean, (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt())
}

fn truncate(path: &Path, len: u64) -> Result<()> {
    match std::fs::OpenOptions::new().write(true).open(path) {
        Ok(file) => file.set_len(len).map_err(|e| SedimentationError::io(path, e)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && len == 0 => Ok(()),
        Err(e) => Err(SedimentationError::io(path, e)),
    }
}

/// The mean-force tables of every pair of solid species (none when the correction is off),
/// with a report of the contact values and the time taken.
fn mean_force_tables(scenario: &Scenario, plan: &Plan, observer: &mut dyn Observer) -> Result<Vec<PairCalibration>> {
    if !scenario.mean_force.correct {
        observer.message("mean-force correction off: grains that touch in the fluid will stick (depletion)");
        return Ok(Vec::new());
    }
    let started = Instant::now();
    let tables = calibration::calibrate(plan, &scenario.mean_force, scenario.seed, |done, total| {
        observer.progress(&Progress {
            stage: "calibrate",
            step: done as u64,
            steps_max: total as u64,
            physical_time: 0.0,
            settled_fraction: 0.0,
        })
    })?;
    let contact: Vec<String> = tables
        .iter()
        .map(|c| {
            let (a, b) = c.species;
            let f = c.points.first().map_or(0.0, |p| p.force);
            format!("{}-{} {:.1} (to gap {:.2})", plan.solids[a].name, plan.solids[b].name, f, c.range)
        })
        .collect();
    observer.message(&format!(
        "mean force between grains at rest at contact (cancelled): {}; measured in {:.0} s",
        contact.join(", "),
        started.elapsed().as_secs_f64()
    ));
    Ok(tables)
}

/// A simulation of `stage` from a captured state.
fn rebuild(
    scenario: &Scenario,
    plan: &Plan,
    calibration: &[PairCalibration],
    state: &SimulationState,
    domain: &Domain,
    stage: Stage,
) -> Result<Simulation> {
    let mut sim =
        model::simulation(scenario, plan, calibration, state.particles()?, domain.clone(), stage, state.step)?;
    state.restore_histories(&mut sim);
    Ok(sim)
}

/// The fluid relaxation: the mixture without gravity for `stop.relax_time`, then on until the
/// fluid's temperature is within [`relax_tolerance`] of k_BT or `stop.relax_max_time` is
/// reached; the grains then brought to rest.
fn relax(
    scenario: &Scenario,
    plan: &Plan,
    calibration: &[PairCalibration],
    particles: Particles,
    domain: Domain,
    observer: &mut dyn Observer,
) -> Result<(SimulationState, RelaxReport)> {
    let before = fluid_temperature(&particles);
    let mut sim = model::simulation(scenario, plan, calibration, particles, domain, Stage::Relax, 0)?;
    let dt = sim.scheme().dt();
    let (steps_min, steps_max) =
        ((scenario.stop.relax_time / dt).ceil() as u64, (scenario.stop.relax_max_time / dt).ceil() as u64);
    // Progress (and the temperature check) every twentieth of the minimum, or of a time unit.
    let chunk = (steps_min.max((1.0 / dt).ceil() as u64) / 20).max(1);
    let kt = scenario.dpd.kt;
    let tolerance = relax_tolerance(sim.particles());
    let at_kt = |temperature: f64| (temperature / kt - 1.0).abs() <= tolerance;
    let mut closest = f64::INFINITY;
    let mut temperature = before;
    while sim.step() < steps_min || (sim.step() < steps_max && !at_kt(temperature)) {
        let end = if sim.step() < steps_min { steps_min } else { steps_max };
        sim.run(chunk.min(end - sim.step()))?;
        closest = closest.min(closest_fluid(sim.particles(), sim.domain()));
        temperature = fluid_temperature(sim.particles());
        observer.progress(&Progress {
            stage: "relax",
            step: sim.step(),
            steps_max: end,
            physical_time: sim.time() * plan.units.time,
            settled_fraction: 0.0,
        });
    }
    let steps = sim.step();
    let report = RelaxReport { steps, fluid_temperature: (before, temperature), closest_fluid: closest };
    let reached = if at_kt(temperature) {
        format!("within {:.1} % of k_BT", 100.0 * tolerance)
    } else {
        format!("not within {:.1} % of k_BT by stop.relax_max_time", 100.0 * tolerance)
    };
    observer.message(&format!(
        "relaxation: {} steps ({:.1} time units) without gravity, fluid temperature {:.4} -> {:.4} ({reached}), closest fluid to a grain surface {:.3} radii",
        report.steps,
        sim.time(),
        report.fluid_temperature.0,
        report.fluid_temperature.1,
        report.closest_fluid
    ));
    let mut state = SimulationState::capture(&sim);
    for s in &mut state.particles {
        if s.species != FLUID.0 {
            s.velocity = dpd_core::Vec3::ZERO;
            s.angular_velocity = dpd_core::Vec3::ZERO;
        }
    }
    Ok((state, report))
}

/// How close to k_BT, relatively, the relaxation brings the fluid's temperature: 2 %, or three
/// standard deviations of the temperature of N fluid particles at equilibrium, √(2 / 3N), where
/// that is wider (a small fluid fluctuates by more than 2 %).
fn relax_tolerance(p: &Particles) -> f64 {
    let fluid = p.species().iter().filter(|&&s| s == FLUID).count().max(1);
    (3.0 * (2.0 / (3.0 * fluid as f64)).sqrt()).max(0.02)
}

/// Smallest (distance to a grain centre − its radius) / radius over the fluid (> 0: no fluid
/// particle inside a grain).
fn closest_fluid(p: &Particles, domain: &Domain) -> f64 {
    let grains = grain_indices(p);
    if grains.is_empty() {
        return f64::INFINITY;
    }
    let r_max = grains.iter().map(|&i| p.radii()[i]).fold(0.0, f64::max);
    let mut grid = Grid::new(domain, r_max);
    grains.iter().enumerate().for_each(|(k, &i)| grid.insert(p.positions()[i], k));
    let mut closest = f64::INFINITY;
    for i in 0..p.len() {
        if p.species()[i] == FLUID {
            grid.for_near(p.positions()[i], |k| {
                let g = grains[k];
                let d = domain.minimum_image(p.positions()[i] - p.positions()[g]).length();
                closest = closest.min((d - p.radii()[g]) / p.radii()[g]);
            });
        }
    }
    closest
}

/// Stage 3: the grains of `settled` alone (fluid removed, at rest), packed under their full
/// weight until the kinetic energy of their vertical motion falls below the set fraction of its
/// peak, and stays there for the time to fall two diameters of the smallest grain twice (after
/// at least the time to fall the column's height). The vertical part, not the
/// whole: the contact law has no rolling or twisting resistance (nor has the seed's), so a grain
/// rolling on the floor, or spinning about the normal of its one contact, keeps its energy for
/// ever, while the heights that the layers are cut by no longer change.
fn dry(
    scenario: &Scenario,
    plan: &Plan,
    settled: &Simulation,
    observer: &mut dyn Observer,
) -> Result<(Simulation, DryReport)> {
    let p = settled.particles();
    let mut grains = Particles::new(p.species_count())?;
    for id in 0..p.len() as u32 {
        let Some(i) = p.index_of(id) else { continue };
        if p.species()[i] == FLUID {
            continue;
        }
        let inv = p.inverse_inertias().get(i).copied().unwrap_or(0.0);
        grains.push(
            ParticleInit::new(Species(p.species()[i].0), p.positions()[i])
                .mass(p.masses()[i])
                .radius(p.radii()[i])
                .inertia(if inv > 0.0 { 1.0 / inv } else { 0.0 }),
        )?;
    }
    let mut sim = model::simulation(scenario, plan, &[], grains, settled.domain().clone(), Stage::Dry, 0)?;
    let dt = sim.scheme().dt();
    let g = plan.gravity.max(f64::MIN_POSITIVE);
    let fall_time = (2.0 * plan.edges[2] / g).sqrt();
    // The energy must stay below the threshold this long: a grain in flight gains a vertical
    // speed of g·quiet_time = 2 √(4 r g) within it, so a bounce of any height shows at least
    // 2 m g r of vertical energy at some check, not the near zero of its apex.
    let r_min = sim.particles().radii().iter().copied().fold(f64::INFINITY, f64::min);
    let quiet_time = 2.0 * (4.0 * r_min / g).sqrt();
    let mut quiet_since = None;
    let kinetic = |s: &Simulation| s.particles().kinetic_energy() + s.particles().rotational_energy();
    let vertical = |s: &Simulation| s.particles().kinetic_energy_along(Vec3::Z);
    let (mut peak, mut peak_vertical, mut at_rest) = (0.0f64, 0.0f64, false);
    let max_steps = scenario.stop.dry_max_steps;
    while sim.step() < max_steps {
        sim.run(200.min(max_steps - sim.step()))?;
        peak = peak.max(kinetic(&sim));
        let e = vertical(&sim);
        peak_vertical = peak_vertical.max(e);
        if sim.step() % 5000 == 0 {
            observer.progress(&Progress {
                stage: "dry",
                step: sim.step(),
                steps_max: max_steps,
                physical_time: sim.time() * plan.units.time,
                settled_fraction: settled_fraction(sim.particles(), sim.domain(), 0.0),
            });
        }
        if e > scenario.stop.dry_energy_fraction * peak_vertical {
            quiet_since = None;
        } else if sim.time() > fall_time {
            let since = *quiet_since.get_or_insert(sim.time());
            if sim.time() - since >= quiet_time {
                at_rest = true;
                break;
            }
        }
    }
    let report = DryReport {
        steps: sim.step(),
        dt,
        kinetic_energy: (peak, kinetic(&sim)),
        vertical_energy: (peak_vertical, vertical(&sim)),
        at_rest,
    };
    observer.message(&format!(
        "drying: {} DEM steps (dt {:.3e}), kinetic energy {:.3e} -> {:.3e}, of the vertical motion {:.3e} -> {:.3e}{}",
        report.steps,
        dt,
        peak,
        report.kinetic_energy.1,
        peak_vertical,
        report.vertical_energy.1,
        if at_rest { "" } else { " (step limit reached before rest)" }
    ));
    Ok((sim, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    /// Records every 10 time units with centroids descending at `speed` times each species'
    /// Stokes speed.
    fn records(plan: &Plan, speed: f64) -> Vec<Record> {
        (0..10)
            .map(|k| {
                let time = 10.0 * k as f64;
                Record {
                    step: k,
                    time,
                    time_s: time * plan.units.time,
                    settled_fraction: 0.0,
                    fluid_temperature: 1.0,
                    centroid: plan.solids.iter().map(|s| 20.0 - speed * s.stokes_velocity * time).collect(),
                    mean_vz: vec![0.0; plan.solids.len()],
                    front: vec![0.0; plan.solids.len()],
                }
            })
            .collect()
    }

    #[test]
    fn the_speed_criterion_ends_settling_below_its_fraction_and_never_at_zero() {
        let plan = Plan::new(&presets::preset("default").unwrap()).unwrap();
        // Hindered settling at 3 % of Stokes' speed counts as settled at 5 %, not at 1 %.
        assert!(settled(&records(&plan, 0.03), &plan, 0.05, 40.0));
        assert!(!settled(&records(&plan, 0.03), &plan, 0.01, 40.0));
        // A window longer than the records: not yet.
        assert!(!settled(&records(&plan, 0.03), &plan, 0.05, 200.0));
        // Fraction 0 turns the criterion off, even for grains at rest or rising.
        assert!(!settled(&records(&plan, 0.0), &plan, 0.0, 40.0));
        assert!(!settled(&records(&plan, -0.1), &plan, 0.0, 40.0));
        assert!(settled(&records(&plan, -0.1), &plan, 0.05, 40.0));
    }

    #[test]
    fn drying_ends_although_a_grain_rolls_and_spins_on_the_floor() {
        let mut scenario = presets::preset("default").unwrap();
        let plan = Plan::new(&scenario).unwrap();
        let domain = mixing::domain(&scenario, &plan).unwrap();
        let (r, density) = (plan.solids[0].radius_range.0, plan.solids[0].mass_density);
        let grain = |x: f64, y: f64, z: f64| {
            ParticleInit::new(model::solid_species(0), Vec3::new(x, y, z))
                .radius(r)
                .mass(density * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        };
        let mut grains = Particles::new(scenario.solids.len() as u16 + 2).unwrap();
        // A grain resting on the floor with a second one balanced off-centre on its top: the
        // second rolls off it and then along the floor, where nothing in the law can stop it.
        let (x, y) = (0.3 * domain.lengths().x, 0.5 * domain.lengths().y);
        grains.push(grain(x, y, r)).unwrap();
        let tilt: f64 = 0.3;
        grains.push(grain(x + 2.0 * r * tilt.sin(), y, r + 2.0 * r * tilt.cos())).unwrap();
        let settled = model::simulation(&scenario, &plan, &[], grains, domain, model::Stage::Dry, 0).unwrap();
        let fall_steps = (2.0 * plan.edges[2] / plan.gravity).sqrt() / settled.scheme().dt();
        scenario.stop.dry_max_steps = (20.0 * fall_steps) as u64;
        let (dried, report) = dry(&scenario, &plan, &settled, &mut Quiet).unwrap();
        let p = dried.particles();
        let rolled = p.index_of(1).unwrap();
        assert!(report.at_rest, "{report:?}");
        // The rolling grain kept its energy: a criterion on all of it would not end.
        assert!(
            report.kinetic_energy.1 > 1e3 * scenario.stop.dry_energy_fraction * report.kinetic_energy.0,
            "{report:?}"
        );
        assert!(p.velocities()[rolled].x > 0.0 && p.angular_velocities()[rolled].y > 0.0);
        assert!((p.positions()[rolled].z - r).abs() < 0.01 * r, "{:?}", p.positions()[rolled]);
    }
}
