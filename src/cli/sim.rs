//! `yaks-rs sim`: one episode of a controller in a world.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};

use super::render::{picture_kind, picture_options, write_picture};
use super::{Failure, world::load};
use yaks::controller::{Braitenberg, Controller};
use yaks::render::{self, PictureOptions, Trajectory};
use yaks::sim::episode::{TrajectoryCsv, run_episode, run_team_episode};
use yaks::sim::sensor::SensorModel;
use yaks::sim::team::check_robots;
use yaks::sim::{Body, Model, Scene, SimConfig, SimRobot, StartChoice, Team};
use yaks::view::{Page, Scenery, View};
use yaks::world::World;

/// Options of `yaks-rs sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// The world file (Yaks-style or KSim 2.0).
    world: PathBuf,
    /// Which controller drives the robot.
    #[arg(long, value_enum, default_value_t = ControllerKind::Braitenberg)]
    controller: ControllerKind,
    /// Where the episode starts, and its seed.
    #[command(flatten)]
    episode: super::robot_flags::EpisodeFlags,
    /// Number of 100 ms steps.
    #[arg(long, default_value_t = 200, value_parser = yaks::whole::parse_whole::<u64>)]
    steps: u64,
    /// Stop at the first contact (as an evaluation during evolution does).
    #[arg(long)]
    stop_on_hit: bool,
    /// Move a zone to a random free place when it is visited (the maze experiment).
    #[arg(long)]
    relocate_zones: bool,
    /// The simulated robot.
    #[command(flatten)]
    robot_flags: super::robot_flags::RobotFlags,
    /// Robots in the world, each driven by its own controller: robot 0 where one robot
    /// would start, the others on the world's other starts, then on random free poses.
    #[arg(long, default_value_t = 1, value_parser = robots_in_range)]
    robots: usize,
    /// Write one CSV row per step (step 0 is the start) to this file.
    #[arg(long, value_name = "CSV")]
    trajectory: Option<PathBuf>,
    /// Draw the world and this episode's path to FILE.svg or FILE.png.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    #[command(flatten)]
    view: super::view_flags::ViewFlags,
    #[command(flatten)]
    pace: super::view_flags::PaceFlag,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ControllerKind {
    /// The hand-written Braitenberg obstacle avoider.
    Braitenberg,
}

/// `--robots`: 1 up to [`MAX_ROBOTS`](yaks::sim::team::MAX_ROBOTS).
pub(super) fn robots_in_range(s: &str) -> Result<usize, String> {
    let n: usize = s.parse().map_err(|_| format!("`{s}` is not a number of robots"))?;
    check_robots(n).map_err(|e| e.to_string())
}

pub(super) fn run(args: SimArgs) -> Result<(), Failure> {
    if let Some(p) = &args.svg {
        picture_kind(p)?;
    }
    let (world, _) = load(&args.world)?;
    let spec = args.robot_flags.spec()?;
    let model = spec.model;
    let config = spec.sim_config(args.relocate_zones, yaks::sim::Variation::NONE);
    let ir = super::robot_flags::sensor_model(&spec)?;
    let ir = ir.as_ref();
    let scene = Scene::new(&world, Body::new(model).scene_reach_mm(ir));
    let start = args.episode.start_choice();
    if args.robots > 1 {
        return run_team(&args, &world, &scene, ir, config, start);
    }
    let mut robot = SimRobot::new(&world, &scene, ir, config, start, args.episode.seed)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let mut controller: Box<dyn Controller> = match args.controller {
        ControllerKind::Braitenberg => Box::new(Braitenberg::default()),
    };

    let columns = TrajectoryCsv { team: false, zone_entries: args.relocate_zones };
    let mut csv = match &args.trajectory {
        Some(path) => {
            let f = std::fs::File::create(path)
                .map_err(|e| Failure::Runtime(format!("cannot create {}: {e}", path.display())))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "{}", columns.header()).map_err(|e| Failure::partial_write(path, &e))?;
            Some((w, path.clone()))
        }
        None => None,
    };
    let view = start_view(&args, &world, model, ir)?;
    let mut publisher = view.as_ref().map(View::publisher);
    let mut last = None;
    let mut write_error = None;
    let mut records = Vec::new();
    let began = Instant::now();
    let pacer = args.pace.pacer();
    tracing::info!(
        start = ?robot.start_index(),
        seed = args.episode.seed,
        steps = args.steps,
        "episode starts"
    );
    let summary = run_episode(&mut robot, controller.as_mut(), args.steps, args.stop_on_hit, |r| {
        let p = &r.pose;
        tracing::debug!(
            step = r.step,
            x_mm = p.x_mm,
            y_mm = p.y_mm,
            heading_deg = p.heading_rad.to_degrees(),
            left = r.units.0,
            right = r.units.1,
            proximity = ?r.proximity,
            hit = r.hit,
            "step"
        );
        if r.hit {
            tracing::info!(step = r.step, x_mm = p.x_mm, y_mm = p.y_mm, "hit");
        }
        if let Some(p) = &mut publisher {
            p.step(std::slice::from_ref(r));
            last = Some(r.clone());
        }
        pacer.wait(r.step);
        if args.svg.is_some() {
            records.push(r.clone());
        }
        if let Some((w, _)) = &mut csv
            && write_error.is_none()
            && let Err(e) = writeln!(w, "{}", columns.row(0, r))
        {
            write_error = Some(e);
        }
    });
    let seconds = began.elapsed().as_secs_f64();
    if let (Some(p), Some(r)) = (&mut publisher, &last) {
        p.last_step(std::slice::from_ref(r));
    }
    if let Some((mut w, path)) = csv
        && let Some(e) = write_error.take().or_else(|| w.flush().err())
    {
        return Err(Failure::partial_write(&path, &e));
    }

    if let Some(path) = &args.svg {
        let body = Body::new(model);
        let drawn = Trajectory::from_records(format!("{:?} controller", args.controller).to_lowercase(), &records);
        let opts = PictureOptions {
            body_diameter_mm: f64::from(body.diameter_mm),
            ..picture_options(&world, &args.world, None)
        };
        write_picture(path, &render::world_svg(&world, std::slice::from_ref(&drawn), &opts), 1.0)?;
    }
    let start_text = robot.start_index().map_or("a random free pose".to_string(), |k| format!("start {k}"));
    let hit_text = match summary.first_hit {
        Some(s) => format!("{} (first at step {s})", summary.hits),
        None => "0".to_string(),
    };
    let zones = summary.zone_visits.iter().map(u32::to_string).collect::<Vec<_>>().join(" + ");
    println!("world:      {}", args.world.display());
    println!("start:      {start_text}");
    println!("steps:      {}", summary.steps);
    println!("hits:       {hit_text}");
    println!("distance:   {:.0} mm", summary.distance_mm);
    println!(
        "zone visits: {}{}",
        summary.zone_visits.iter().sum::<u32>(),
        if summary.zone_visits.len() > 1 { format!(" ({zones})") } else { String::new() }
    );
    println!("time:       {seconds:.3} s ({:.0} steps/s)", summary.steps as f64 / seconds.max(1e-9));
    if let Some(path) = &args.trajectory {
        println!("trajectory: {}", path.display());
    }
    if let Some(path) = &args.svg {
        println!("picture:    {}", path.display());
    }
    Ok(())
}

/// `--view`: the page of `sim` in `world`.
fn start_view(args: &SimArgs, world: &World, model: Model, ir: &dyn SensorModel) -> Result<Option<View>, Failure> {
    args.view.start(
        || Page {
            title: format!("sim: {}", args.world.display()),
            scenery: Scenery::World { world: Box::new(world.clone()), body: Body::new(model), range_mm: ir.range_mm() },
            fitness: false,
        },
        None,
    )
}

/// `sim --robots N`, N > 1: a team, one controller per robot.
fn run_team(
    args: &SimArgs,
    world: &World,
    scene: &Scene,
    ir: &dyn SensorModel,
    config: SimConfig,
    start: StartChoice,
) -> Result<(), Failure> {
    let model = config.model;
    let columns = TrajectoryCsv { team: true, zone_entries: config.relocate_zones };
    let mut team = Team::new(world, scene, ir, config, args.robots, start, args.episode.seed)
        .map_err(|e| Failure::Input(format!("{}: {e}", args.world.display())))?;
    let mut controllers = match args.controller {
        ControllerKind::Braitenberg => vec![Braitenberg::default(); args.robots],
    };
    let mut rows = String::new();
    let mut records = vec![Vec::new(); args.robots];
    let view = start_view(args, world, model, ir)?;
    let mut show = super::view_flags::TeamShow::new(view.as_ref(), &args.pace);
    let began = Instant::now();
    let summary = run_team_episode(&mut team, &mut controllers, args.steps, args.stop_on_hit, |i, r| {
        show.observe(i, r);
        if args.svg.is_some() {
            records[i].push(r.clone());
        }
        if args.trajectory.is_some() {
            rows.push_str(&columns.row(i, r));
            rows.push('\n');
        }
    });
    let seconds = began.elapsed().as_secs_f64();
    show.finish();
    if let Some(path) = &args.trajectory {
        write_text(path, &format!("{}\n{rows}", columns.header()))?;
    }
    if let Some(path) = &args.svg {
        let body = Body::new(model);
        let name = format!("{:?}", args.controller).to_lowercase();
        let drawn: Vec<Trajectory> = records
            .iter()
            .enumerate()
            .map(|(i, r)| Trajectory::from_records(format!("robot {i} ({name})"), r))
            .collect();
        let opts = PictureOptions {
            body_diameter_mm: f64::from(body.diameter_mm),
            ..picture_options(world, &args.world, None)
        };
        write_picture(path, &render::world_svg(world, &drawn, &opts), 1.0)?;
    }
    let from_starts = (0..team.len()).filter(|&i| team.start_index(i).is_some()).count();
    let hits: u64 = summary.hits.iter().sum();
    let robot_steps: u64 = (0..team.len()).map(|i| team.steps(i)).sum();
    let zones = summary.zone_visits.iter().map(u32::to_string).collect::<Vec<_>>().join(" + ");
    println!("world:      {}", args.world.display());
    println!(
        "robots:     {} ({from_starts} on world starts, {} on random free poses)",
        team.len(),
        team.len() - from_starts
    );
    println!("steps:      {}", summary.steps);
    println!(
        "hits:       {hits} ({} robots touched something)",
        summary.first_hits.iter().filter(|h| h.is_some()).count()
    );
    println!("distance:   {:.0} mm (all robots)", summary.distances_mm.iter().sum::<f64>());
    println!(
        "zone visits: {}{}",
        summary.zone_visits.iter().sum::<u32>(),
        if summary.zone_visits.len() > 1 { format!(" ({zones})") } else { String::new() }
    );
    println!("time:       {seconds:.3} s ({:.0} robot-steps/s)", robot_steps as f64 / seconds.max(1e-9));
    if let Some(path) = &args.trajectory {
        println!("trajectory: {}", path.display());
    }
    if let Some(path) = &args.svg {
        println!("picture:    {}", path.display());
    }
    Ok(())
}

/// Write `text` to `path` (a CSV).
pub(super) fn write_text(path: &std::path::Path, text: &str) -> Result<(), Failure> {
    let mut f = std::fs::File::create(path).map_err(|e| Failure::cannot_write(path, &e))?;
    f.write_all(text.as_bytes()).and_then(|()| f.flush()).map_err(|e| Failure::partial_write(path, &e))
}
