//! A run folder's pictures, as `yaks-rs evolve` and Python's `yaks.Evolution` draw them when a
//! run ends: `fitness.svg` from its log and `best.svg`, the best network's path from every
//! start. One place, so both write the same bytes.

use std::path::Path;

use super::{FitnessLog, PictureOptions, PlotError, PlotOptions, Trajectory, fitness_svg, world_svg};
use crate::evolve::evaluate::{EvalError, Evaluator};
use crate::evolve::evolution::Best;
use crate::sim::{Body, Model, StartChoice};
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

/// `best.svg` of a run: its best network driving from each start of the evaluator's world
/// (from a random place if it has none, chosen by `seed`), in the world read from `world_path`;
/// a team's (`robots` > 1) one episode from the first start, a path per robot.
pub fn run_best_svg(evaluator: &Evaluator<'_>, world_path: &Path, best: &Best, seed: u64) -> Result<String, EvalError> {
    let world = evaluator.world;
    let starts: Vec<(String, StartChoice)> = match world.starts.len() {
        0 => vec![("random place".into(), StartChoice::Random)],
        n => (0..n).map(|k| (format!("start {k}"), StartChoice::Index(k))).collect(),
    };
    let mut paths = Vec::with_capacity(starts.len());
    if evaluator.config.robots > 1 {
        // A team: one episode from the first start, a path per robot.
        let (name, start) = &starts[0];
        let mut records = vec![Vec::new(); evaluator.config.robots];
        let e = evaluator.team_episode_with(&best.genome, *start, seed, |i, r| records[i].push(*r))?;
        for (i, r) in records.iter().enumerate() {
            paths.push(Trajectory::from_records(format!("robot {i}, {name} (team fitness {:.3})", e.fitness), r));
        }
    } else {
        for (name, start) in starts {
            let mut records = Vec::new();
            let e = evaluator.episode_with(&best.genome, start, seed, |r| records.push(*r))?;
            paths.push(Trajectory::from_records(format!("{name} (fitness {:.3})", e.fitness), &records));
        }
    }
    let title = format!(
        "{}: best network, generation {}, fitness {:.3}",
        world_title(world, world_path),
        best.generation + 1,
        best.fitness
    );
    Ok(world_svg(world, &paths, &picture_options(world, world_path, Some(title))))
}
