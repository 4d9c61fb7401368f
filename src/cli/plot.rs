//! `yaks-rs plot`: fitness curves from one or more `log.csv`, as SVG or PNG.
//!
//! Runs of different experiments, worlds or team sizes are never averaged into one band:
//! their fitness means different things (the maze score counts zones; avoid-walls is at most
//! 1; a team's zones are found by all its robots). Each run's `config` beside its `log.csv`
//! names its experiment, world and robots; logs are grouped by them and each group gets its
//! own picture.

use std::path::{Path, PathBuf};

use clap::Args;

use super::Failure;
use super::render::{picture_kind, write_picture};
use yaks::evolve::run_folder::RunFolder;
use yaks::render::{self, FitnessLog, PlotOptions};

/// Options of `yaks-rs plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// `log.csv` files, or run folders holding one; several runs are drawn as bands (runs of
    /// different experiments, worlds or team sizes as separate pictures,
    /// FILE-EXPERIMENT-WORLD.svg, FILE-EXPERIMENT-WORLD-teamN.svg for teams of N robots).
    #[arg(required = true, value_name = "LOG")]
    logs: Vec<PathBuf>,
    /// The picture: FILE.svg or FILE.png.
    #[arg(short, long, value_name = "FILE", default_value = "fitness.svg")]
    output: PathBuf,
    /// Title above the plot (default: the run's folder, or the number of runs).
    #[arg(long)]
    title: Option<String>,
    /// A PNG is this many times the SVG's size.
    #[arg(long, default_value_t = 1.0, value_name = "FACTOR")]
    png_scale: f32,
}

/// The default title of a plot of `logs`.
pub(super) use yaks::render::plot_title;

/// What a log's runs have in common for averaging: the experiment and the world's file stem,
/// from the run's `config`, e.g. "avoid-walls-arena", said once when they are the same
/// ("maze" for the maze experiment on `maze.world`), and for a team its size ("maze-team3");
/// `None` for a bare CSV with no config beside it.
fn run_kind(log_file: &Path) -> Option<String> {
    let config = RunFolder::read_config(log_file.parent()?).ok()?;
    let world = Path::new(&config.world).file_stem()?.to_string_lossy().into_owned();
    let experiment = config.experiment.name();
    let kind = if world == experiment { world } else { format!("{experiment}-{world}") };
    Some(if config.robots > 1 { format!("{kind}-team{}", config.robots) } else { kind })
}

/// `fitness.svg` for kind `maze` becomes `fitness-maze.svg`.
fn output_for(output: &Path, kind: &str) -> PathBuf {
    let stem = output.file_stem().map_or_else(|| "fitness".into(), |s| s.to_string_lossy().into_owned());
    let ext = output.extension().map_or_else(|| "svg".into(), |e| e.to_string_lossy().into_owned());
    output.with_file_name(format!("{stem}-{kind}.{ext}"))
}

pub(super) fn run(args: PlotArgs) -> Result<(), Failure> {
    picture_kind(&args.output)?;
    if !(args.png_scale.is_finite() && args.png_scale > 0.0 && args.png_scale <= 8.0) {
        return Err(Failure::Input(format!("--png-scale must be in (0, 8], not {}", args.png_scale)));
    }
    // Groups in the order their first log was given.
    let mut groups: Vec<(Option<String>, Vec<FitnessLog>)> = Vec::new();
    for p in &args.logs {
        let file = if p.is_dir() { p.join("log.csv") } else { p.clone() };
        let log = render::read_log(&file).map_err(|e| Failure::Input(e.to_string()))?;
        let kind = run_kind(&file);
        match groups.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, logs)) => logs.push(log),
            None => groups.push((kind, vec![log])),
        }
    }
    let several = groups.len() > 1;
    for (kind, logs) in &groups {
        let output = match (several, kind) {
            (true, Some(k)) => output_for(&args.output, k),
            (true, None) => output_for(&args.output, "other"),
            (false, _) => args.output.clone(),
        };
        let title = match (&args.title, several, kind) {
            (Some(t), _, _) => t.clone(),
            (None, true, Some(k)) => format!("{} ({k})", plot_title(logs)),
            (None, _, _) => plot_title(logs),
        };
        let opts = PlotOptions { title: Some(title), ..PlotOptions::default() };
        let svg = render::fitness_svg(logs, &opts).map_err(|e| Failure::Input(format!("{}: {e}", output.display())))?;
        write_picture(&output, &svg, args.png_scale)?;
        println!("plot: {} ({} run{})", output.display(), logs.len(), if logs.len() == 1 { "" } else { "s" });
    }
    Ok(())
}
