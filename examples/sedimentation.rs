//! The main job: a powder of Al and HDPE grains in ethanol mixed, settled (coupled DPD-DEM),
//! dried (DEM alone) and cut into layers, giving the composition profile of the sediment.
//!
//! ```text
//! cargo run --release --example sedimentation                       # the default preset
//! cargo run --release --example sedimentation -- --preset al-size-50 --out runs/al50
//! cargo run --release --example sedimentation -- --config my.toml --json
//! cargo run --release --example sedimentation -- --resume runs/al50   # after an interruption
//! cargo run --release --example sedimentation -- --preset table2 --print-config > table2.toml
//! ```
//!
//! Files in the output directory: scenario.toml, settling.csv, trajectory.dump (the settling
//! grains) and bed.dump (the dried bed), both LAMMPS `dump custom` that OVITO and MDAnalysis
//! read (`scripts/check_dump.py`), checkpoint.bin, gradation.csv, gradation.svg, summary.json.
//! With `--json`, stdout gets exactly one JSON object (the summary); progress goes to stderr.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Parser;
use dpdem::sedimentation::{presets, run, Observer, Progress, RunOptions, Scenario};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser, Debug)]
#[command(about = "Sedimentation of an Al/HDPE powder in ethanol and the gradation of the dried sediment")]
struct Args {
    /// A preset: default, table2, solid-fraction-10..50, al-size-28/36/42/50,
    /// coarse-graining-1..5, coarse-graining-1-al10/15/20.
    #[arg(long, default_value = "default", conflicts_with = "config")]
    preset: String,
    /// A scenario file (TOML) instead of a preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (default: sedimentation-out/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in this directory from its checkpoint.
    #[arg(long, conflicts_with_all = ["out", "config"])]
    resume: Option<PathBuf>,
    /// Cross-section edge in m (overrides the scenario's, both sides).
    #[arg(long)]
    cross_section: Option<f64>,
    /// Print the scenario as TOML and exit.
    #[arg(long)]
    print_config: bool,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Progress bars on stderr and messages above them; where stderr is not a terminal (a log
/// file), a plain line at each tenth of a stage, and at least every minute, instead.
struct Terminal {
    bar: Option<(&'static str, ProgressBar)>,
    lines: Option<ProgressLines>,
}

/// The plain progress lines of one stage.
struct ProgressLines {
    stage: &'static str,
    started: Instant,
    /// The step the stage was at when this process first saw it (not 0 after a resume).
    first_step: u64,
    /// Tenths of the stage done at the last line.
    tenths: u64,
    last_line: Instant,
}

/// The longest wait between two plain progress lines.
const LINE_INTERVAL: Duration = Duration::from_secs(60);

impl Terminal {
    fn new() -> Self {
        Self { bar: None, lines: None }
    }

    /// A line when `p` has passed another tenth of its stage's steps, or a minute has passed.
    fn log_line(&mut self, p: &Progress) {
        let tenths = (10 * p.step).checked_div(p.steps_max).unwrap_or(0);
        if !matches!(&self.lines, Some(l) if l.stage == p.stage) {
            let now = Instant::now();
            self.lines =
                Some(ProgressLines { stage: p.stage, started: now, first_step: p.step, tenths, last_line: now });
        }
        let Some(lines) = &mut self.lines else { return };
        if tenths <= lines.tenths && lines.last_line.elapsed() < LINE_INTERVAL {
            return;
        }
        (lines.tenths, lines.last_line) = (tenths, Instant::now());
        let elapsed = lines.started.elapsed().as_secs_f64();
        let detail = match p.stage {
            "calibrate" => "species pairs measured".to_string(),
            "relax" => format!("t = {:.3e} s", p.physical_time),
            _ => format!("t = {:.3e} s, settled {:.0} %", p.physical_time, 100.0 * p.settled_fraction),
        };
        let left = match p.step.saturating_sub(lines.first_step) {
            0 => String::new(),
            done => {
                format!(", at most {:.0} s left", elapsed * p.steps_max.saturating_sub(p.step) as f64 / done as f64)
            }
        };
        eprintln!(
            "{}: {}/{} ({} %), {detail}, {elapsed:.0} s elapsed{left}",
            p.stage,
            p.step,
            p.steps_max,
            (100 * p.step).checked_div(p.steps_max).unwrap_or(100)
        );
    }
}

impl Observer for Terminal {
    fn message(&mut self, text: &str) {
        match &self.bar {
            Some((_, bar)) => bar.suspend(|| eprintln!("{}", text.trim_end())),
            None => eprintln!("{}", text.trim_end()),
        }
    }

    fn progress(&mut self, p: &Progress) {
        if !std::io::stderr().is_terminal() {
            self.log_line(p);
            return;
        }
        if !matches!(&self.bar, Some((stage, _)) if *stage == p.stage) {
            if let Some((_, bar)) = self.bar.take() {
                bar.finish_and_clear();
            }
            let bar = ProgressBar::new(p.steps_max);
            bar.set_style(
                ProgressStyle::with_template("{prefix:>6} [{bar:30}] step {pos}/{len} {msg} ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_prefix(p.stage);
            bar.enable_steady_tick(Duration::from_millis(500));
            self.bar = Some((p.stage, bar));
        }
        if let Some((_, bar)) = &self.bar {
            bar.set_position(p.step);
            if p.stage == "calibrate" {
                bar.set_message("species pairs (mean force between grains at rest)");
            } else {
                bar.set_message(format!("t = {:.3e} s, settled {:.0} %", p.physical_time, 100.0 * p.settled_fraction));
            }
        }
    }
}

fn main() {
    let args = Args::parse();
    if let Err(e) = try_main(args) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn try_main(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let (mut scenario, out, resume) = match &args.resume {
        Some(dir) => (Scenario::from_file(&dir.join("scenario.toml"))?, dir.clone(), true),
        None => {
            let scenario = match &args.config {
                Some(path) => Scenario::from_file(path)?,
                None => presets::preset(&args.preset)?,
            };
            let out = args.out.clone().unwrap_or_else(|| PathBuf::from("sedimentation-out").join(&scenario.name));
            (scenario, out, false)
        }
    };
    if let Some(edge) = args.cross_section {
        scenario.container.cross_section = [edge; 2];
        scenario.validate()?;
    }
    if args.print_config {
        print!("{}", scenario.to_toml()?);
        return Ok(());
    }
    let mut terminal = Terminal::new();
    eprintln!("scenario {} -> {}", scenario.name, out.display());
    let summary = run(&scenario, &RunOptions { out_dir: Some(out.clone()), resume }, &mut terminal)?;
    if let Some((_, bar)) = terminal.bar.take() {
        bar.finish_and_clear();
    }
    let names = &summary.gradation.species;
    eprintln!("layer   {}   mixture density (kg/m3)", names.iter().map(|n| format!("{n:>8}")).collect::<String>());
    for (k, l) in summary.gradation.layers.iter().enumerate() {
        let fractions: String = l.fractions.iter().map(|f| format!("{f:>8.3}")).collect();
        eprintln!("{:>5}   {fractions}   {:.1}", k + 1, l.mixture_density);
    }
    eprintln!(
        "overall {} fraction {:.4} (layers: {:.4}); bottom minus top: {:+.3}; {:.0} s; files in {}",
        names[0],
        summary.gradation.overall_fractions[0],
        summary.gradation.layer_weighted_fractions[0],
        summary.gradation.strength(),
        summary.elapsed_seconds,
        out.display()
    );
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    }
    Ok(())
}
