//! `yaks-rs run`: an evolved network in the simulator, one evaluation episode.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::evolve::ExperimentArg;
use super::render::{picture_kind, picture_options, write_picture};
use super::{Failure, world::load};
use yaks::analysis::coverage::{Coverage, FreeGrid};
use yaks::controller::{NetFile, Network};
use yaks::evolve::evaluate::{EvalConfig, Evaluator};
use yaks::evolve::fitness::{Experiment, Normalize};
use yaks::math;
use yaks::render::{self, Trajectory, csv::label_for};
use yaks::sim::episode::TrajectoryCsv;
use yaks::sim::{Body, Scene, Variation};
use yaks::view::{Page, Scenery, View};
use yaks::world::World;

/// Options of `yaks-rs run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The world file.
    world: PathBuf,
    /// The network (`best.net` of a run).
    net: PathBuf,
    /// Which fitness to report; default: the one the network was evolved for, else by the world.
    #[arg(long, value_enum)]
    experiment: Option<ExperimentArg>,
    /// Where the episode starts, and its seed.
    #[command(flatten)]
    episode: super::robot_flags::EpisodeFlags,
    /// Step limit (100 ms steps); the episode also ends at the first hit. Default: the
    /// experiment's evaluation length (200 for avoid-walls, 1000 for the maze).
    #[arg(long, value_parser = yaks::whole::parse_whole::<u64>)]
    steps: Option<u64>,
    /// The fitness average's n, as in `evolve`.
    #[arg(long, value_enum, default_value_t = super::evolve::NormalizeArg::Max)]
    normalize: super::evolve::NormalizeArg,
    /// The simulated robot.
    #[command(flatten)]
    robot_flags: super::robot_flags::RobotFlags,
    /// Write one CSV row per step (the `sim` format) to this file.
    #[arg(long, value_name = "CSV")]
    trajectory: Option<PathBuf>,
    /// Draw the world and this episode's path to FILE.svg or FILE.png.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    #[command(flatten)]
    view: super::view_flags::ViewFlags,
    #[command(flatten)]
    pace: super::view_flags::PaceFlag,
    /// Robots in the world, each a clone of the network (a team, scored as `evolve
    /// --robots` scores it): robot 0 where one robot would start, the others on the
    /// world's other starts, then on random free poses.
    #[arg(long, default_value_t = 1, value_parser = super::sim::robots_in_range)]
    robots: usize,
    /// The robots' lamps.
    #[command(flatten)]
    lamps: super::robot_flags::LampFlags,
}

pub(super) fn run(args: RunArgs) -> Result<(), Failure> {
    if let Some(p) = &args.svg {
        picture_kind(p)?;
    }
    let (world, file, experiment) = load_world_and_net(&args.world, &args.net, args.experiment, &args.lamps)?;
    let spec = args.robot_flags.spec()?;
    let sim = spec.sim_config(false, Variation::NONE);
    let ir = super::robot_flags::sensor_model(&spec)?;
    let ir = ir.as_ref();
    let scene = Scene::new(&world, Body::new(sim.model).scene_reach_mm(ir));
    let network = &file.network;
    let evaluator = Evaluator {
        world: &world,
        scene: &scene,
        ir,
        config: EvalConfig {
            experiment,
            steps: args.steps.unwrap_or(experiment.defaults().steps),
            trials: 1,
            normalize: Normalize::from(args.normalize),
            layers: network.layers().to_vec(),
            inputs: file.inputs,
            steepness: network.steepness(),
            network: network.kind(),
            sim,
            robots: args.robots,
        },
    };
    if args.robots > 1 {
        return run_team(&args, &world, &evaluator, &file.network);
    }
    let view = start_view(&args, &evaluator)?;
    let mut publisher = view.as_ref().map(View::publisher);
    let mut last_record = None;
    let pacer = args.pace.pacer();
    let mut rows = String::new();
    let mut distance_mm = 0.0;
    let mut last: Option<(f64, f64)> = None;
    let mut start_at = None;
    let mut records = Vec::new();
    // The maze's evaluation moves its zones: the trajectory says where each was entered.
    let columns = TrajectoryCsv { team: false, zone_entries: experiment == Experiment::Maze };
    let start = args.episode.start_choice();
    let result = evaluator
        .episode_with(network.weights(), start, args.episode.seed, |r| {
            if let Some(p) = &mut publisher {
                p.step(std::slice::from_ref(r));
                last_record = Some(r.clone());
            }
            pacer.wait(r.step);
            if args.trajectory.is_some() {
                rows.push_str(&columns.row(0, r));
                rows.push('\n');
            }
            if args.svg.is_some() {
                records.push(r.clone());
            }
            let p = (r.pose.x_mm, r.pose.y_mm);
            if let Some(q) = last {
                distance_mm += math::hypot(p.0 - q.0, p.1 - q.1);
            } else {
                start_at = Some(r.pose);
            }
            last = Some(p);
        })
        .map_err(|e| Failure::Input(e.to_string()))?;
    if let (Some(p), Some(r)) = (&mut publisher, &last_record) {
        p.last_step(std::slice::from_ref(r));
    }
    if let Some(path) = &args.trajectory {
        let text = format!("{}\n{rows}", columns.header());
        let mut f = std::fs::File::create(path).map_err(|e| Failure::cannot_write(path, &e))?;
        f.write_all(text.as_bytes()).and_then(|()| f.flush()).map_err(|e| Failure::partial_write(path, &e))?;
    }
    if let Some(path) = &args.svg {
        let label = format!("{} (fitness {:.3})", label_for(&args.net), result.fitness);
        let path_drawn = Trajectory::from_records(label, &records);
        let svg =
            render::world_svg(&world, std::slice::from_ref(&path_drawn), &picture_options(&world, &args.world, None));
        write_picture(path, &svg, 1.0)?;
    }
    println!("world:       {}", args.world.display());
    println!("network:     {} ({})", args.net.display(), layers_text(network.layers()));
    if let Some(p) = start_at {
        println!("start:       ({:.0}, {:.0}) mm, heading {:.0} deg", p.x_mm, p.y_mm, p.heading_rad.to_degrees());
    }
    println!("experiment:  {}", experiment.name());
    println!("fitness:     {:.4}", result.fitness);
    println!("steps:       {}{}", result.steps, if result.hit { " (ended by a hit)" } else { "" });
    println!("distance:    {distance_mm:.0} mm");
    println!("zone visits: {}", result.zone_visits);
    if let Some(path) = &args.trajectory {
        println!("trajectory:  {}", path.display());
    }
    if let Some(path) = &args.svg {
        println!("picture:     {}", path.display());
    }
    Ok(())
}

/// The world (with the robots' lamps of `lamps`), the network (checked against the inputs
/// it reads and the robot's 2 wheels) and the experiment: `experiment`, else the one the
/// network was evolved for, else by the world (maze if it has zones). Shared by `run` and
/// `analyze`.
pub(super) fn load_world_and_net(
    world_path: &Path,
    net_path: &Path,
    experiment: Option<ExperimentArg>,
    lamps: &super::robot_flags::LampFlags,
) -> Result<(World, NetFile, Experiment), Failure> {
    let (mut world, _) = load(world_path)?;
    lamps.apply(&mut world)?;
    let file = NetFile::load(net_path).map_err(|e| Failure::Input(e.to_string()))?;
    file.check_io(file.inputs.count(), 2).map_err(|e| Failure::Input(format!("{}: {e}", net_path.display())))?;
    let experiment = match (experiment, file.provenance.experiment) {
        (Some(e), _) => e.into(),
        (None, Some(e)) => e,
        (None, None) => world.intended_experiment(),
    };
    Ok((world, file, experiment))
}

/// `--view`: the page of `run` in the evaluator's world.
fn start_view(args: &RunArgs, evaluator: &Evaluator<'_>) -> Result<Option<View>, Failure> {
    args.view.start(
        || Page {
            title: format!("run: {} in {}", args.net.display(), args.world.display()),
            scenery: Scenery::World {
                world: Box::new(evaluator.world.clone()),
                body: Body::new(evaluator.config.sim.model),
                range_mm: evaluator.ir.range_mm(),
            },
            fitness: false,
        },
        None,
    )
}

/// `run --robots N`, N > 1: the team's episode.
fn run_team(args: &RunArgs, world: &World, evaluator: &Evaluator<'_>, network: &Network) -> Result<(), Failure> {
    let n = args.robots;
    let mut rows = String::new();
    let mut records = vec![Vec::new(); n];
    let columns = TrajectoryCsv { team: true, zone_entries: evaluator.config.experiment == Experiment::Maze };
    let start = args.episode.start_choice();
    let view = start_view(args, evaluator)?;
    let mut show = super::view_flags::TeamShow::new(view.as_ref(), &args.pace);
    let result = evaluator
        .team_episode_with(network.weights(), start, args.episode.seed, |i, r| {
            show.observe(i, r);
            if args.trajectory.is_some() {
                rows.push_str(&columns.row(i, r));
                rows.push('\n');
            }
            records[i].push(r.clone());
        })
        .map_err(|e| Failure::Input(e.to_string()))?;
    show.finish();
    if let Some(path) = &args.trajectory {
        super::sim::write_text(path, &format!("{}\n{rows}", columns.header()))?;
    }
    let drawn: Vec<Trajectory> =
        records.iter().enumerate().map(|(i, r)| Trajectory::from_records(format!("robot {i}"), r)).collect();
    if let Some(path) = &args.svg {
        let svg = render::world_svg(world, &drawn, &picture_options(world, &args.world, None));
        write_picture(path, &svg, 1.0)?;
    }
    let distance_mm: f64 = drawn.iter().map(Trajectory::distance_mm).sum();
    // Coverage as `analyze` measures it (the free space reachable from robot 0's start that
    // came within 70 mm of a path, 10 mm grid), over every robot's path together.
    let coverage = drawn.first().and_then(|t| t.steps.first()).and_then(|s0| {
        let radius_mm = Body::new(evaluator.config.sim.model).radius_mm();
        let grid = FreeGrid::new(evaluator.scene, radius_mm, 10.0);
        let reachable = grid.reachable_from(s0.x_mm, s0.y_mm)?;
        let mut c = Coverage::new(&grid, &reachable, 70.0);
        // Each path filled in along itself: one robot's end is not joined to the next's start.
        for t in &drawn {
            let mut from = None;
            for s in &t.steps {
                c.add_move(from.replace((s.x_mm, s.y_mm)), s.x_mm, s.y_mm);
            }
        }
        Some(c.share())
    });
    println!("world:       {}", args.world.display());
    println!("network:     {} ({})", args.net.display(), layers_text(network.layers()));
    println!("robots:      {n}");
    println!("experiment:  {}", evaluator.config.experiment.name());
    println!("fitness:     {:.4} (team: the mean of the robots')", result.fitness);
    let hit = drawn.iter().filter(|t| t.steps.last().is_some_and(|s| s.hit)).count();
    println!("steps:       {} ({hit} of {n} robots ended by a hit)", result.steps);
    println!("distance:    {distance_mm:.0} mm (all robots)");
    println!("zone visits: {} (the team's)", result.zone_visits);
    if let Some(c) = coverage {
        println!(
            "coverage:    {:.1} % (all robots' paths, within 70 mm, of the free space reachable from robot 0's start)",
            100.0 * c
        );
    }
    if let Some(path) = &args.trajectory {
        println!("trajectory:  {}", path.display());
    }
    if let Some(path) = &args.svg {
        println!("picture:     {}", path.display());
    }
    Ok(())
}

fn layers_text(layers: &[usize]) -> String {
    layers.iter().map(usize::to_string).collect::<Vec<_>>().join("-")
}
