//! `yaks-rs plot`: fitness curves from one or more `log.csv`, as SVG or PNG.

use std::path::PathBuf;

use clap::Args;

use super::Failure;
use super::render::{picture_kind, write_picture};
use yaks::render::{self, FitnessLog, PlotOptions};

/// Options of `yaks-rs plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// `log.csv` files, or run folders holding one; several runs are drawn as bands.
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
pub(super) fn plot_title(logs: &[FitnessLog]) -> String {
    match logs {
        [one] => format!("Fitness per generation: {}", one.label),
        many => format!("Fitness per generation: {} runs", many.len()),
    }
}

pub(super) fn run(args: PlotArgs) -> Result<(), Failure> {
    picture_kind(&args.output)?;
    if !(args.png_scale.is_finite() && args.png_scale > 0.0 && args.png_scale <= 8.0) {
        return Err(Failure::Input(format!("error: --png-scale must be in (0, 8], not {}", args.png_scale)));
    }
    let logs: Vec<FitnessLog> = args
        .logs
        .iter()
        .map(|p| {
            let file = if p.is_dir() { p.join("log.csv") } else { p.clone() };
            render::read_log(&file).map_err(|e| Failure::Input(format!("error: {e}")))
        })
        .collect::<Result<_, _>>()?;
    let opts =
        PlotOptions { title: Some(args.title.clone().unwrap_or_else(|| plot_title(&logs))), ..PlotOptions::default() };
    let svg = render::fitness_svg(&logs, &opts).map_err(|e| Failure::Input(format!("error: {e}")))?;
    write_picture(&args.output, &svg, args.png_scale)?;
    println!("plot: {} ({} run{})", args.output.display(), logs.len(), if logs.len() == 1 { "" } else { "s" });
    Ok(())
}
