//! A run folder's pictures, as `yaks-rs evolve` and Python's `yaks.Evolution` draw them when a
//! run ends: `fitness.svg` from its log and `best.svg`, the best network's path from every
//! start (the paths given, as the run's evaluation drove them). One place, so both write the
//! same bytes.

use std::path::Path;

use super::{FitnessLog, PictureOptions, PlotError, PlotOptions, Trajectory, fitness_svg, world_svg};
use crate::sim::{Body, Model};
use crate::world::World;

/// A picture's title: the world's name, else its file's name.
pub fn world_title(world: &World, path: &Path) -> String {
    world.name.clone().unwrap_or_else(|| {
        path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned())
    })
}

/// Options for a picture of a Khepera II, titled `title` or else by [`world_title`].
pub fn picture_options(world: &World, path: &Path, title: Option<String>) -> PictureOptions {
    PictureOptions {
        title: Some(title.unwrap_or_else(|| world_title(world, path))),
        body_diameter_mm: f64::from(Body::new(Model::KheperaII).diameter_mm),
        ..PictureOptions::default()
    }
}

/// The fitness plot's title for these logs.
pub fn plot_title(logs: &[FitnessLog]) -> String {
    match logs {
        [one] => format!("Fitness per generation: {}", one.label),
        many => format!("Fitness per generation: {} runs", many.len()),
    }
}

/// `fitness.svg` of a run: its log's curves; `None` while the log has no generation.
pub fn run_fitness_svg(log: &FitnessLog) -> Result<Option<String>, PlotError> {
    if log.rows.is_empty() {
        return Ok(None);
    }
    let logs = std::slice::from_ref(log);
    let opts = PlotOptions { title: Some(plot_title(logs)), ..PlotOptions::default() };
    fitness_svg(logs, &opts).map(Some)
}

/// `best.svg` of a run: `paths`, its best network's (evaluated by the evolution), in `world`,
/// read from `world_path`; the title names the network's `generation` (0-based, shown
/// 1-based) and its `fitness`.
pub fn run_best_svg(world: &World, world_path: &Path, generation: u32, fitness: f64, paths: &[Trajectory]) -> String {
    let title = format!(
        "{}: best network, generation {}, fitness {:.3}",
        world_title(world, world_path),
        generation + 1,
        fitness
    );
    world_svg(world, paths, &picture_options(world, world_path, Some(title)))
}
