//! `yaks-rs evolve`: the paper's genetic algorithm, with progress, logs, checkpoints and resume;
//! its individuals evaluated in the simulator, or on a robot ([`on_robot`]: `--evaluate-on`),
//! and the simulator's champions tested on a robot (`--robot-champions`).

mod on_robot;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};

use super::render::write_picture;
use super::robot_link::{self, DEFAULT_PERIOD_MS, Ending, LinkFlags, Stopper};
use super::{Failure, world::load};
use yaks::controller::Network;
use yaks::evolve::checkpoint::{self, CheckpointError, write_atomically};
use yaks::evolve::config::{OnRobot, RunConfig, default_run_dir, shell_quote, world_copy_name};
use yaks::evolve::evaluate::Evaluator;
use yaks::evolve::evolution::{Champions, GenerationStats, LOG_HEADER, State, log_row, log_up_to};
use yaks::evolve::fitness::{Experiment, Normalize};
use yaks::evolve::ga::GaParams;
use yaks::render;
use yaks::sim::sensor::SensorModel;
use yaks::sim::{Body, IrSpec, Scene, StartChoice, Variation};
use yaks::view::{GenPoint, Page, Publisher, Scenery, View};
use yaks::world::World;

/// Options of `yaks-rs evolve`.
#[derive(Debug, Args)]
#[command(mut_arg("period_ms", |a| a.help(PERIOD_HELP)))]
pub struct EvolveArgs {
    /// The world file (Yaks-style or KSim 2.0). Not needed with --resume.
    #[arg(required_unless_present = "resume")]
    world: Option<PathBuf>,
    /// Which fitness; default: maze if the world has zones, else avoid-walls.
    #[arg(long, value_enum)]
    experiment: Option<ExperimentArg>,
    /// Individuals per generation (N).
    #[arg(long, default_value_t = 150)]
    population: usize,
    /// Generations (G_max). With --resume: run until this many generations in all.
    #[arg(long)]
    generations: Option<u32>,
    /// Best individuals copied unchanged into the next generation (E; the paper gives none).
    #[arg(long, default_value_t = GaParams::default().elites)]
    elites: usize,
    /// Crossover probability per pair (p_c).
    #[arg(long, default_value_t = 0.7)]
    crossover: f64,
    /// Mutation probability per chromosome (p_m).
    #[arg(long, default_value_t = 0.7)]
    mutation: f64,
    /// Probability that a gene of a mutated chromosome changes.
    #[arg(long, default_value_t = GaParams::default().mutation_rate)]
    mutation_rate: f64,
    /// Standard deviation of the Gaussian noise added to a mutated weight. Default: 0.75 for
    /// avoid-walls, 1.5 for the maze (see EXPERIMENTS.md).
    #[arg(long)]
    mutation_sigma: Option<f32>,
    /// Initial weights are uniform in [-R, R].
    #[arg(long, default_value_t = GaParams::default().init_range, value_name = "R")]
    init_range: f32,
    /// Step limit of an evaluation (100 ms steps); a hit ends it earlier. Default: the
    /// paper's 200 for avoid-walls, 1000 for the maze (see EXPERIMENTS.md).
    #[arg(long)]
    steps: Option<u64>,
    /// Episodes averaged per evaluation, each from a random start. Default: the paper's 1
    /// for avoid-walls, 2 for the maze (see EXPERIMENTS.md).
    #[arg(long)]
    trials: Option<u32>,
    /// Post-evaluation: re-evaluate the K fittest of each generation from every start; the
    /// best of them is the generation's champion (`last.net`, and `best.net` over the run).
    /// 0: the champion is the single highest fitness. Default: 10 for avoid-walls, 5 for
    /// the maze.
    #[arg(long, value_name = "K")]
    champions: Option<usize>,
    /// Post-evaluation episodes per start and champion. Default: 5 for avoid-walls, 2 for
    /// the maze.
    #[arg(long, value_name = "T")]
    champion_trials: Option<u32>,
    /// Hidden layer sizes, e.g. 4 or 6,4 (0 for none).
    #[arg(long, default_value = "4", value_delimiter = ',')]
    hidden: Vec<usize>,
    /// Sigmoid steepness t.
    #[arg(long, default_value_t = 1.0)]
    steepness: f32,
    /// The fitness average's n: steps taken, or the step limit.
    #[arg(long, value_enum, default_value_t = NormalizeArg::Max)]
    normalize: NormalizeArg,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The simulated robot.
    #[command(flatten)]
    robot_flags: super::robot_flags::RobotFlags,
    /// Robots in the world: a homogeneous team, every robot a clone of the genome, scored
    /// by the mean of its robots' fitness with the zones the team found.
    #[arg(long, default_value_t = 1, value_parser = super::sim::robots_in_range)]
    robots: usize,
    /// How far each episode's robot strays from the robot described, so champions do not
    /// depend on one exact robot: `none`, `typical` (sensor gains ±15 %, offsets ±15 raw,
    /// wheels ±3 %, the motors' lag ±50 %: for a robot whose calibration is old or
    /// uncertain) or `gain=F,offset=RAW,wheels=F,lag=F`.
    #[arg(long, default_value = "none", value_parser = Variation::parse)]
    variation: Variation,
    /// Evaluation threads (default: all cores). Results are the same for any number.
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluate every individual ON THE ROBOT behind this serial port (or tcp:HOST:PORT)
    /// instead of in the simulator: in real time, one after another, each episode after
    /// about 3 s of a built-in obstacle avoider that drives the robot to a fresh place (a
    /// real robot is not reset). A checkpoint after every evaluation: --resume goes on from
    /// the next one (on the port the run names, or on the one given again here). No
    /// post-evaluation, far too costly on a robot: the champion (best.net, last.net) is the
    /// individual with the best robot fitness. Avoid-walls only (a robot sees no zones), one
    /// robot, no hit ends an episode (a robot reports none).
    #[arg(long, value_name = "PORT", conflicts_with_all = ["champions", "champion_trials", "robot_champions"])]
    evaluate_on: Option<String>,
    /// After each generation, test its K best (by their post-evaluated score, or their
    /// fitness with --champions 0) on the robot behind --robot-port: one episode each of the
    /// run's step count, in real time, each after about 3 s of a built-in avoider; robot.csv
    /// gets the simulator's and the robot's fitness. The simulator's fitness still selects:
    /// the run is the same with or without it. Not kept in the run: give it again with
    /// --resume to go on testing.
    #[arg(long, value_name = "K", requires = "robot_port", value_parser = clap::value_parser!(u32).range(1..))]
    robot_champions: Option<u32>,
    /// The robot of --robot-champions: a serial port (e.g. /dev/ttyUSB0) or tcp:HOST:PORT.
    #[arg(long, value_name = "PORT", requires = "robot_champions")]
    robot_port: Option<String>,
    /// The link to the robot (with --evaluate-on or --robot-champions).
    #[command(flatten)]
    link: LinkFlags,
    /// Run folder (default: runs/WORLD-EXPERIMENT-SEED/, or runs/WORLD-SEED/ when the world
    /// file is named after the experiment, as worlds/maze.world is).
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Continue the run in this folder from its checkpoint.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    #[command(flatten)]
    view: super::view_flags::ViewFlags,
}

/// `--period-ms` as evolve takes it: a resumed run keeps the period it was started with.
const PERIOD_HELP: &str = "Control period, milliseconds [default: 100, the step networks are evolved at; `evolve \
                           --resume` keeps its run's]. 0 runs as fast as the link allows, which only makes sense \
                           against `fake-khepera --lockstep`";

/// The experiments, on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ExperimentArg {
    /// Paper §4.1: fast, straight, away from walls.
    AvoidWalls,
    /// Paper §4.2: away from walls, plus zone visits.
    Maze,
}

impl From<ExperimentArg> for Experiment {
    fn from(e: ExperimentArg) -> Self {
        match e {
            ExperimentArg::AvoidWalls => Experiment::AvoidWalls,
            ExperimentArg::Maze => Experiment::Maze,
        }
    }
}

/// The fitness normalisations, on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum NormalizeArg {
    /// n = the steps actually taken.
    Taken,
    /// n = the step limit.
    Max,
}

impl From<NormalizeArg> for Normalize {
    fn from(n: NormalizeArg) -> Self {
        match n {
            NormalizeArg::Taken => Normalize::Taken,
            NormalizeArg::Max => Normalize::Max,
        }
    }
}

const DEFAULT_GENERATIONS: u32 = 150;

fn input(m: impl std::fmt::Display) -> Failure {
    Failure::Input(format!("error: {m}"))
}

fn runtime(m: impl std::fmt::Display) -> Failure {
    Failure::Runtime(format!("error: {m}"))
}

/// A run ready to go on: its configuration, folder and state, with the world and IR model
/// it names, each loaded once.
struct Setup {
    config: RunConfig,
    dir: PathBuf,
    state: State,
    world: World,
    ir: Box<dyn SensorModel>,
}

pub(super) fn run(args: EvolveArgs) -> Result<(), Failure> {
    let Setup { config, dir, state, world, ir } = match &args.resume {
        Some(dir) => resume(dir, &args)?,
        None => fresh(&args)?,
    };
    let ir = ir.as_ref();
    let body = Body::new(config.model);
    let scene = Scene::new(&world, body.scene_reach_mm(ir));
    let evaluator = Evaluator { world: &world, scene: &scene, ir, config: config.eval_config() };
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().map_err(|e| runtime(format!("cannot start the evaluation threads: {e}")))?;

    // The first SIGINT, SIGTERM, SIGHUP or SIGQUIT asks for a clean stop after the generation,
    // or the evaluation on a robot (its number is kept for the exit code); a second one
    // quits at once, the checkpoint of the last finished generation (or evaluation) being
    // already on disk, after writing `D,0,0` to a robot, as `drive` does (see
    // `super::robot_link`). SIGXFSZ is caught too: a write past a file-size limit fails and
    // is reported, with the robot stopped, instead of killing the run.
    let what = if config.evaluate_on.is_some() { "evaluation" } else { "generation" };
    let resume = format!("continue with `yaks-rs evolve --resume {}`", dir.display());
    let stopper = Stopper::watch("evolve", Ending::AfterThe { what, resume });
    let view = args.view.start(
        || Page {
            title: format!("evolve: {} ({})", config.world, config.experiment.name()),
            scenery: Scenery::World { world: Box::new(world.clone()), body: body.clone(), range_mm: ir.range_mm() },
            fitness: true,
        },
        None,
    )?;
    let publisher = view.as_ref().map(View::publisher);
    if let Some(on) = &config.evaluate_on {
        let run = on_robot::Run { config: &config, dir: &dir, evaluator: &evaluator, stopper: &stopper };
        return run.evolve(state, on, &args.link, publisher);
    }
    let bench = match (args.robot_champions, &args.robot_port) {
        (Some(k), Some(port)) if state.generation < config.generations => {
            Some(on_robot::Bench::open(&config, &dir, &state, k as usize, port, &args.link, &stopper)?)
        }
        _ => None,
    };
    evolve_loop(&config, &dir, state, &evaluator, &pool, &stopper, publisher, bench)
}

/// What a run on a robot cannot do: the maze (a robot does not see the zones its fitness
/// counts) and a team (one robot); with --robot-champions, more champions than are
/// post-evaluated (the others have no comparable simulator score).
fn check_robot_run(config: &RunConfig) -> Result<(), Failure> {
    if config.experiment != Experiment::AvoidWalls {
        return Err(input(format!(
            "a robot cannot evaluate the {} experiment: its fitness counts zone visits, which a robot does not \
             see; only avoid-walls is evaluated on a robot",
            config.experiment.name()
        )));
    }
    if config.robots > 1 {
        return Err(input("a team (--robots) is evaluated in the simulator only: there is one robot on the port"));
    }
    Ok(())
}

/// The run's IR model, as its configuration names it.
pub(super) fn ir_model(config: &RunConfig) -> Result<Box<dyn SensorModel>, Failure> {
    super::robot_flags::sensor_model(&config.robot_spec())
}

/// A new run: its configuration from the flags, a new folder.
fn fresh(args: &EvolveArgs) -> Result<Setup, Failure> {
    let world_path = args.world.clone().ok_or_else(|| input("a world file is needed (or --resume DIR)"))?;
    let (world, _) = load(&world_path)?;
    let experiment = args.experiment.map(Experiment::from).unwrap_or(if world.zones.is_empty() {
        Experiment::AvoidWalls
    } else {
        Experiment::Maze
    });
    let defaults = experiment.defaults();
    let ga = GaParams {
        population: args.population,
        elites: args.elites,
        crossover_prob: args.crossover,
        mutation_prob: args.mutation,
        mutation_rate: args.mutation_rate,
        mutation_sigma: args.mutation_sigma.unwrap_or(defaults.mutation_sigma),
        init_range: args.init_range,
    };
    ga.validate().map_err(input)?;
    let steps = args.steps.unwrap_or(defaults.steps);
    let trials = args.trials.unwrap_or(defaults.trials);
    // On a robot, post-evaluation would cost more than the evolution itself.
    let champions = if args.evaluate_on.is_some() {
        Champions::NONE
    } else {
        Champions {
            top: args.champions.unwrap_or(defaults.champions),
            trials: args.champion_trials.unwrap_or(defaults.champion_trials),
        }
    };
    if let Some(k) = args.robot_champions
        && champions.top > 0
        && k as usize > champions.top
    {
        return Err(input(format!(
            "--robot-champions {k} is more than the {} champions post-evaluated (--champions): only those have a \
             simulator score to compare with the robot's",
            champions.top
        )));
    }
    let evaluate_on = match &args.evaluate_on {
        Some(port) => Some(OnRobot { port: config_port(port)?, period_ms: args.link.period_ms_or(DEFAULT_PERIOD_MS) }),
        None => None,
    };
    if steps == 0 || trials == 0 || champions.trials == 0 {
        return Err(input("--steps, --trials and --champion-trials must be at least 1"));
    }
    let spec = args.robot_flags.spec()?;
    if !(args.steepness.is_finite() && args.steepness > 0.0) {
        return Err(input(format!("--steepness must be positive, not {}", args.steepness)));
    }
    let hidden: Vec<usize> = args.hidden.iter().copied().filter(|&h| h > 0).collect();
    let world_copy = world_copy_name(&world_path);
    let mut config = RunConfig {
        world: world_path.display().to_string(),
        world_copy: Some(world_copy.clone()),
        experiment,
        ga,
        generations: args.generations.unwrap_or(DEFAULT_GENERATIONS),
        steps,
        trials,
        champions,
        hidden,
        steepness: args.steepness,
        normalize: args.normalize.into(),
        seed: args.seed,
        max_speed: spec.max_speed,
        motor_noise: spec.motor_noise,
        model: spec.model,
        ir_tables: match &spec.ir {
            // Absolute, so the run resumes from any directory.
            IrSpec::Sampled { wall_table, cylinder_table } => {
                let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
                Some((absolute(wall_table).display().to_string(), absolute(cylinder_table).display().to_string()))
            }
            IrSpec::Geometric(_) => None,
        },
        robots: args.robots,
        robot_file: None,
        robot: None,
        variation: args.variation,
        evaluate_on,
    };
    if let Some(path) = &args.robot_flags.hardware.robot_file {
        config.use_robot_file(path, spec.clone());
    }
    if config.evaluate_on.is_some() || args.robot_champions.is_some() {
        check_robot_run(&config)?;
    }
    // Before the folder exists: a bad table path must not leave an empty run behind.
    let ir = ir_model(&config)?;
    let dir = args.out.clone().unwrap_or_else(|| default_run_dir(&world_path, experiment, args.seed));
    if dir.join("checkpoint").exists() {
        return Err(input(format!(
            "{} already holds a run: continue it with `yaks-rs evolve --resume {}`, or choose another --out",
            dir.display(),
            dir.display()
        )));
    }
    std::fs::create_dir_all(&dir).map_err(|e| runtime(format!("cannot create {}: {e}", dir.display())))?;
    // The run keeps its own copy of the world: it resumes from any directory, and the world
    // cannot change under it.
    let bytes = std::fs::read(&world_path).map_err(|e| input(format!("cannot read {}: {e}", world_path.display())))?;
    let copy = dir.join(&world_copy);
    write_atomically(&copy, bytes).map_err(|e| Failure::cannot_write(&copy, &e))?;
    // And of its robot, as this yaks-rs reads it (every setting written out).
    if let Some(path) = &args.robot_flags.hardware.robot_file
        && let Some((name, text)) = config.robot_copy(path)
    {
        let copy = dir.join(name);
        write_atomically(&copy, text).map_err(|e| Failure::cannot_write(&copy, &e))?;
    }
    write_atomically(&dir.join("config"), config.to_text())
        .map_err(|e| Failure::cannot_write(&dir.join("config"), &e))?;
    write_atomically(&dir.join("log.csv"), format!("{LOG_HEADER}\n"))
        .map_err(|e| Failure::cannot_write(&dir.join("log.csv"), &e))?;
    let genes = Network::weight_count(&config.layers());
    let state = State::new(&config.ga, genes, config.seed).map_err(input)?;
    checkpoint::save(&dir.join("checkpoint"), &state).map_err(runtime)?;
    Ok(Setup { config, dir, state, world, ir })
}

/// Where an older run folder's file is: `given` as it stands (relative to here), else
/// relative to the run folder or a folder above it (the default run folder is `runs/NAME`
/// under the directory the run was started in, which is what `given` was relative to).
fn locate_old(dir: &Path, given: &str) -> Option<PathBuf> {
    let given = Path::new(given);
    if given.is_file() || given.is_absolute() {
        return Some(given.to_path_buf());
    }
    let dir = std::path::absolute(dir).ok()?;
    dir.ancestors().map(|a| a.join(given)).find(|p| p.is_file())
}

/// The world file a run evolves in: its copy in the run folder, or in a run folder from
/// before the copy, the world it names, found by [`locate_old`].
fn run_world(dir: &Path, config: &RunConfig) -> Result<PathBuf, Failure> {
    match &config.world_copy {
        Some(copy) => Ok(dir.join(copy)),
        None => locate_old(dir, &config.world).ok_or_else(|| {
            input(format!(
                "{}: the world `{}` is not found; this run folder was written by an older yaks-rs, \
                 which named the world relative to the directory the run was started in: resume from there",
                dir.join("config").display(),
                config.world
            ))
        }),
    }
}

/// A new folder beside the run folder `dir` for redoing its run: `NAME-again`.
fn again_dir(dir: &Path) -> PathBuf {
    // Without `.` and trailing slashes; `.` or `..` by its real name.
    let mut d: PathBuf = dir.components().collect();
    if d.file_name().is_none() {
        d = std::fs::canonicalize(dir).unwrap_or(d);
    }
    match d.file_name() {
        Some(name) => d.with_file_name(format!("{}-again", name.to_string_lossy())),
        None => d.join("again"),
    }
}

/// An interrupted or finished run, from its folder (any directory: the folder holds a copy
/// of its world, and table paths are absolute).
fn resume(dir: &Path, args: &EvolveArgs) -> Result<Setup, Failure> {
    let config_path = dir.join("config");
    let text = std::fs::read_to_string(&config_path).map_err(|e| {
        input(format!("{} is not a run folder: cannot read {}: {e}", dir.display(), config_path.display()))
    })?;
    let mut config = RunConfig::from_text(&text).map_err(|e| input(format!("{}: {e}", config_path.display())))?;
    let on_robot_before = config.evaluate_on.clone();
    if let Some(g) = args.generations {
        config.generations = g;
    }
    match (&mut config.evaluate_on, &args.evaluate_on) {
        (Some(on), port) => {
            if let Some(port) = port {
                on.port = config_port(port)?;
            }
            on.period_ms = args.link.period_ms_or(on.period_ms);
            if args.robot_champions.is_some() {
                return Err(input(format!(
                    "{} evaluates its individuals on the robot: there is no simulator fitness for \
                     --robot-champions to compare",
                    dir.display()
                )));
            }
        }
        (None, Some(_)) => {
            return Err(input(format!(
                "{} evaluates its individuals in the simulator: --evaluate-on starts a new run on a robot \
                 (with --resume it only names the port of a run that was started so)",
                dir.display()
            )));
        }
        (None, None) => {}
    }
    let rewrite = args.generations.is_some() || config.evaluate_on != on_robot_before;
    if config.evaluate_on.is_some() || args.robot_champions.is_some() {
        check_robot_run(&config)?;
    }
    if let Some(k) = args.robot_champions
        && config.champions.top > 0
        && k as usize > config.champions.top
    {
        return Err(input(format!(
            "--robot-champions {k} is more than the run's {} post-evaluated champions: only those have a \
             simulator score to compare with the robot's",
            config.champions.top
        )));
    }
    let world_path = run_world(dir, &config)?;
    if config.world_copy.is_none()
        && let Some((w, c)) = &config.ir_tables
    {
        let found = |t: &String| locate_old(dir, t).map_or_else(|| t.clone(), |p| p.display().to_string());
        config.ir_tables = Some((found(w), found(c)));
    }
    let checkpoint_path = dir.join("checkpoint");
    let saved = checkpoint::read(&checkpoint_path).map_err(|e| match e {
        CheckpointError::Io { ref source, .. } if source.kind() != std::io::ErrorKind::NotFound => input(e),
        e => {
            let again = again_dir(dir).display().to_string();
            input(format!(
                "{e}\nThe run cannot continue from this checkpoint (its log.csv and best.net are left as they are). \
                 A run is a function of its settings, so this command redoes it from the start, exactly, in a new folder:\n  {}",
                config.command_line(&world_path.display().to_string(), &again)
            ))
        }
    })?;
    if saved.version < checkpoint::FORMAT_VERSION && !super::quiet() {
        eprintln!(
            "note: {} has no checksum (an older yaks-rs wrote it): it is read as it is, and rewritten with one \
             after the next generation",
            checkpoint_path.display()
        );
    }
    let state = saved.state;
    let (world, _) = load(&world_path)?;
    config.attach_robot_copy(dir).map_err(input)?;
    let ir = ir_model(&config)?;
    let genes = Network::weight_count(&config.layers());
    if state.population.iter().any(|g| g.len() != genes) {
        return Err(input(format!("{}: the checkpoint does not match the config's network", dir.display())));
    }
    // Keep exactly the log rows of the generations the checkpoint has: a crash between the
    // log and the checkpoint must not leave a row twice.
    let log_path = dir.join("log.csv");
    let log = std::fs::read_to_string(&log_path).unwrap_or_default();
    write_atomically(&log_path, log_up_to(&log, state.generation))
        .map_err(|e| stopped_by_write(format!("cannot write {}: {e}", log_path.display()), dir, state.generation))?;
    if rewrite {
        // The config says how long the run is, so the run can be repeated from it (and, on a
        // robot, where the robot is and at which period it runs).
        write_atomically(&config_path, config.to_text()).map_err(|e| {
            stopped_by_write(format!("cannot write {}: {e}", config_path.display()), dir, state.generation)
        })?;
    }
    if !super::quiet() {
        eprintln!("resuming {} at generation {} of {}", dir.display(), state.generation, config.generations);
    }
    Ok(Setup { config, dir: dir.to_path_buf(), state, world, ir })
}

#[allow(clippy::too_many_arguments)]
fn evolve_loop(
    config: &RunConfig,
    dir: &Path,
    mut state: State,
    evaluator: &Evaluator<'_>,
    pool: &rayon::ThreadPool,
    stopper: &Stopper,
    mut view: Option<Publisher>,
    mut bench: Option<on_robot::Bench<'_>>,
) -> Result<(), Failure> {
    let mut files = RunFiles::open(config, dir, &state)?;
    let total = config.generations;
    let bar = (std::io::stderr().is_terminal() && !super::quiet()).then(|| {
        let bar = indicatif::ProgressBar::new(u64::from(total));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} generations  {msg}  ETA {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_position(u64::from(state.generation));
        bar
    });
    say(&format!(
        "evolving {} ({}): population {}, {} generations, {} steps, seed {}, {} threads -> {}",
        config.world,
        config.experiment.name(),
        config.ga.population,
        total,
        config.steps,
        config.seed,
        pool.current_num_threads(),
        dir.display()
    ));
    let began = Instant::now();
    let mut replayed = None;
    let keep = bench.as_ref().map_or(0, on_robot::Bench::champions);
    while state.generation < total {
        if stopper.interrupted() {
            break;
        }
        let t = Instant::now();
        let saved = state.generation;
        let (stats, ranked) = pool
            .install(|| state.advance_ranked(evaluator, &config.ga, config.champions, config.seed, keep))
            .map_err(runtime)?;
        let seconds = t.elapsed().as_secs_f64();
        files.save_generation(&stats, seconds, &state, saved)?;
        tracing::info!(
            generation = stats.generation + 1,
            best = stats.best,
            mean = stats.mean,
            std = stats.std,
            min = stats.min,
            champion = ?stats.champion,
            evaluations = stats.evaluations,
            seconds,
            "generation done"
        );
        if let Some(v) = &mut view {
            show(v, config, &state, &stats, evaluator, &mut replayed);
        }
        let line = format!("best {:.4}  mean {:.4}", stats.best, stats.mean);
        match &bar {
            Some(bar) => {
                bar.set_message(line);
                bar.set_position(u64::from(state.generation));
            }
            None => say(&format!("generation {}/{total}: {line} ({seconds:.2} s)", stats.generation + 1)),
        }
        if let Some(bench) = &mut bench {
            let lines = bench.test(stats.generation, &ranked)?;
            let print = || lines.iter().for_each(|line| say(line));
            match &bar {
                Some(bar) => bar.suspend(print),
                None => print(),
            }
        }
    }
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let tested = bench.is_some();
    if let Some(bench) = bench {
        bench.close()?;
    }
    let elapsed = began.elapsed().as_secs_f64();
    if state.generation < total {
        let motors = if tested { "the motors are stopped and " } else { "" };
        return Err(Failure::Signal {
            message: format!(
                "interrupted after generation {} of {total}; {motors}the checkpoint is saved: continue with `yaks-rs evolve --resume {}`",
                state.generation,
                dir.display()
            ),
            signal: stopper.signal(),
        });
    }
    finish_run(config, dir, &state, evaluator, elapsed)
}

/// The files a run keeps up to date after each generation: `log.csv`, `best.net` and the
/// checkpoint.
struct RunFiles<'a> {
    config: &'a RunConfig,
    dir: &'a Path,
    log: std::fs::File,
    log_path: PathBuf,
    /// The fitness of the network in `best.net`.
    best_saved: Option<f64>,
}

impl<'a> RunFiles<'a> {
    fn open(config: &'a RunConfig, dir: &'a Path, state: &State) -> Result<Self, Failure> {
        let log_path = dir.join("log.csv");
        let log = std::fs::OpenOptions::new()
            .append(true)
            .open(&log_path)
            .map_err(|e| runtime(format!("cannot open {}: {e}", log_path.display())))?;
        Ok(Self { config, dir, log, log_path, best_saved: state.best.as_ref().map(|b| b.fitness) })
    }

    /// The generation's files: the log row, best.net, then the checkpoint of `state` (which
    /// has just finished the generation `saved`). If one cannot be written (a full disk),
    /// the log loses the row again, so the folder is as the last good checkpoint left it,
    /// and resuming redoes this generation exactly.
    fn save_generation(
        &mut self,
        stats: &GenerationStats,
        seconds: f64,
        state: &State,
        saved: u32,
    ) -> Result<(), Failure> {
        let log_len =
            self.log.metadata().map_err(|e| runtime(format!("cannot read {}: {e}", self.log_path.display())))?.len();
        let written = (|| {
            writeln!(self.log, "{}", log_row(stats, seconds))
                .and_then(|()| self.log.flush())
                .map_err(|e| format!("cannot write {}: {e}", self.log_path.display()))?;
            if let Some(b) = &state.best
                && self.best_saved != Some(b.fitness)
            {
                save_best(self.config, self.dir, &b.genome, b.fitness, b.generation).map_err(|e| e.to_string())?;
                self.best_saved = Some(b.fitness);
            }
            checkpoint::save(&self.dir.join("checkpoint"), state).map_err(|e| format!("cannot write {e}"))
        })();
        written.map_err(|what| {
            let _ = self.log.set_len(log_len);
            stopped_by_write(what, self.dir, saved)
        })
    }
}

/// The end of a run that has all its generations: `last.net`, the pictures, the result line.
fn finish_run(
    config: &RunConfig,
    dir: &Path,
    state: &State,
    evaluator: &Evaluator<'_>,
    elapsed: f64,
) -> Result<(), Failure> {
    if let Some(b) = &state.last_best {
        save_net(config, &dir.join("last.net"), &b.genome, b.fitness, b.generation)?;
    }
    write_pictures(config, dir, state, evaluator)?;
    robot_link::say(&match &state.best {
        Some(b) => format!(
            "done in {elapsed:.1} s: champion score {:.4} (generation {}), written to {}",
            b.fitness,
            b.generation + 1,
            dir.join("best.net").display()
        ),
        None => format!("nothing to do: the run already has {} generations", config.generations),
    });
    Ok(())
}

/// A port as a run's `config` can keep it: one line, no comment sign, no edge spaces.
fn config_port(port: &str) -> Result<String, Failure> {
    if port.is_empty() || port.trim() != port || port.contains(['#', '\n', '\r']) {
        return Err(input(format!(
            "--evaluate-on {port:?}: a port name must be one line without `#` or leading and trailing spaces \
             (the run's config keeps it)"
        )));
    }
    Ok(port.to_string())
}

/// The live view's share of a generation: its fitness, and the best network so far
/// replayed in the world when it has changed and a page is watching (one more episode,
/// a pure function of the genome, start and seed: the run is the same without it).
fn show(
    view: &mut Publisher,
    config: &RunConfig,
    state: &State,
    stats: &GenerationStats,
    evaluator: &Evaluator<'_>,
    replayed: &mut Option<f64>,
) {
    view.generation(GenPoint {
        generation: stats.generation + 1,
        best: stats.best,
        mean: stats.mean,
        champion: stats.champion,
    });
    let Some(best) = &state.best else { return };
    if !view.watched() || *replayed == Some(best.fitness) {
        return;
    }
    let start = if evaluator.world.starts.is_empty() { StartChoice::Random } else { StartChoice::Index(0) };
    let mut records = Vec::new();
    if evaluator.episode_with(&best.genome, start, config.seed, |r| records.push(*r)).is_ok() {
        let label = format!("best network: generation {}, fitness {:.4}", best.generation + 1, best.fitness);
        view.champion(label, records);
        *replayed = Some(best.fitness);
    }
}

/// `fitness.svg` (the run's log) and `best.svg` (the best network from each start, or from a
/// random place in a world without starts), so a finished run can be judged by eye.
fn write_pictures(config: &RunConfig, dir: &Path, state: &State, evaluator: &Evaluator<'_>) -> Result<(), Failure> {
    let log = render::read_log(&dir.join("log.csv")).map_err(runtime)?;
    if let Some(svg) = render::run_fitness_svg(&log).map_err(runtime)? {
        write_picture(&dir.join("fitness.svg"), &svg, 1.0)?;
    }
    let Some(best) = &state.best else { return Ok(()) };
    let svg = render::run_best_svg(evaluator, Path::new(&config.world), best, config.seed).map_err(runtime)?;
    write_picture(&dir.join("best.svg"), &svg, 1.0)?;
    say(&format!("pictures: {} and {}", dir.join("fitness.svg").display(), dir.join("best.svg").display()));
    Ok(())
}

/// A progress or status line on stdout, left out under `-q` (the final result line is not).
/// A failed write is ignored, as `drive`'s are: with a robot open, a closed stdout must not
/// end the run before its motors are stopped (without one, SIGPIPE ends it quietly).
fn say(line: &str) {
    if !super::quiet() {
        robot_link::say(line);
    }
}

fn save_best(
    config: &RunConfig,
    dir: &Path,
    genome: &[f32],
    fitness: f64,
    generation: u32,
) -> Result<(), yaks::controller::NetFileError> {
    let file = config.net_file(genome, fitness, generation).map_err(|e| yaks::controller::NetFileError::Write {
        path: dir.join("best.net").display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })?;
    file.save(&dir.join("best.net"))
}

/// A file of the run could not be written: what failed, and how the run continues from its
/// last good checkpoint (which holds `saved` generations).
fn stopped_by_write(what: String, dir: &Path, saved: u32) -> Failure {
    Failure::Runtime(format!(
        "error: {what}\nThe run stopped; its checkpoint ({saved} generations done) and its log are intact \
         (nothing partial is left). Once there is room, continue with:\n  yaks-rs evolve --resume {}",
        shell_quote(&dir.display().to_string())
    ))
}

fn save_net(config: &RunConfig, path: &Path, genome: &[f32], fitness: f64, generation: u32) -> Result<(), Failure> {
    config.net_file(genome, fitness, generation).map_err(runtime)?.save(path).map_err(runtime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_run_folders_do_not_repeat_themselves() {
        let dir = |w: &str, e, seed| default_run_dir(Path::new(w), e, seed);
        assert_eq!(dir("worlds/avoid-walls.world", Experiment::AvoidWalls, 1), Path::new("runs/avoid-walls-1"));
        assert_eq!(dir("worlds/maze.world", Experiment::Maze, 2), Path::new("runs/maze-2"));
        assert_eq!(dir("worlds/maze.world", Experiment::AvoidWalls, 3), Path::new("runs/maze-avoid-walls-3"));
        assert_eq!(dir("arena.world", Experiment::AvoidWalls, 1), Path::new("runs/arena-avoid-walls-1"));
    }

    #[test]
    fn a_run_is_redone_beside_its_folder() {
        assert_eq!(again_dir(Path::new("runs/maze-2/")), Path::new("runs/maze-2-again"));
        assert_eq!(again_dir(Path::new("./r/")), Path::new("./r-again"));
        let here = std::env::current_dir().expect("cwd");
        assert_eq!(
            again_dir(Path::new(".")),
            here.with_file_name(format!("{}-again", here.file_name().expect("name").to_string_lossy()))
        );
    }
}
