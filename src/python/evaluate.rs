//! `yaks.evaluate`: a batch of genomes scored in Rust on all cores, the GIL released, by the
//! CLI evolution's own [`Evaluator`] and episode seeds.

use std::path::PathBuf;

use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;

use super::world::PyWorld;
use super::{RobotArgs, RobotKeyword, Senses, check_robots, experiment, value_error, whole, whole_opt};
use crate::controller::Network;
use crate::evolve::config::check_champion_trials;
use crate::evolve::evaluate::{EvalConfig, Evaluator};
use crate::evolve::evolution::post_score;
use crate::evolve::fitness::Normalize;
use crate::sim::Body;
use crate::sim::sensor::SensorModel;
use crate::world::{RobotLamp, World};

/// The settings of `evaluate` and `post_evaluate`, as `evolve`'s flags give them.
struct Setup {
    config: EvalConfig,
    /// The lamp the keywords give, replacing the world's.
    lamp: Option<RobotLamp>,
    ir: Box<dyn SensorModel>,
    rows: Vec<Vec<f32>>,
    pool: Option<rayon::ThreadPool>,
}

impl Setup {
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &PyWorld,
        genomes: &PyReadonlyArray2<'_, f32>,
        experiment: Option<&str>,
        trials: Option<i128>,
        steps: Option<i128>,
        hidden: Vec<i128>,
        steepness: f32,
        network: &str,
        normalize: &str,
        robot: RobotArgs<'_>,
        senses: Senses<'_>,
        robots: i128,
        threads: Option<i128>,
    ) -> PyResult<Self> {
        let experiment = self::experiment(experiment, &world.world)?;
        let (inputs, lamp) = (senses.inputs(experiment)?, senses.robot_lamp(&world.world)?);
        let robots = check_robots(whole("robots", robots)?)?;
        let (trials, steps) = (whole_opt::<u32>("trials", trials)?, whole_opt::<u64>("steps", steps)?);
        let hidden = hidden.into_iter().map(|h| whole::<usize>("hidden", h)).collect::<PyResult<Vec<_>>>()?;
        let threads = whole_opt::<usize>("threads", threads)?;
        let hardware = robot.hardware()?;
        let normalize = Normalize::from_name(normalize)
            .ok_or_else(|| value_error(format!("normalize must be \"max\" or \"taken\", not {normalize:?}")))?;
        let mut layers = vec![inputs.count()];
        layers.extend(hidden.into_iter().filter(|&h| h > 0));
        layers.push(2);
        let defaults = experiment.defaults();
        let config = EvalConfig {
            experiment,
            steps: steps.unwrap_or(defaults.steps),
            trials: trials.unwrap_or(defaults.trials),
            normalize,
            layers,
            inputs,
            steepness,
            network: super::network::network_kind(network)?,
            sim: hardware.config,
            robots,
        };
        config.validate().map_err(value_error)?;
        let genes = config.network.weight_count(&config.layers);
        let view = genomes.as_array();
        if view.ncols() != genes {
            return Err(value_error(format!(
                "genomes have {} genes, the layers {:?} need {genes}{}",
                view.ncols(),
                config.layers,
                if config.network.is_recurrent() { format!(" ({})", config.network) } else { String::new() }
            )));
        }
        let rows: Vec<Vec<f32>> = view.rows().into_iter().map(|r| r.to_vec()).collect();
        for (i, row) in rows.iter().enumerate() {
            Network::check_weights(row).map_err(|e| value_error(format!("genome {i}: {e}")))?;
        }
        // A pool of its own only for an explicit thread count; else rayon's global one, as the CLI.
        let pool = match threads {
            Some(n) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| value_error(format!("cannot start the evaluation threads: {e}")))?,
            ),
            None => None,
        };
        Ok(Self { config, lamp, ir: hardware.ir, rows, pool })
    }

    /// `score(evaluator, row index, genome)` for every row, on the pool, the GIL released.
    fn run(
        self,
        py: Python<'_>,
        world: &PyWorld,
        score: impl Fn(&Evaluator<'_>, usize, &[f32]) -> f64 + Sync,
    ) -> Vec<f64> {
        let Self { config, lamp, ir, rows, pool } = self;
        let scene = world.scene(Body::new(config.sim.model).scene_reach_mm(&*ir));
        // A lamp changes no obstacle: the world's scene serves.
        let lit = lamp.map(|l| World { robot_lamp: Some(l), ..(*world.world).clone() });
        let world = lit.as_ref().unwrap_or(&world.world);
        py.detach(|| {
            let evaluator = Evaluator { world, scene: &scene, ir: ir.as_ref(), config };
            let run = || -> Vec<f64> { rows.par_iter().enumerate().map(|(i, g)| score(&evaluator, i, g)).collect() };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        })
    }
}

/// The fitness of every row of `genomes` (N x genes, float32), as `yaks-rs evolve` computes
/// it for individual `first_individual + i` of `generation` in a run of `seed`: the mean over
/// `trials` episodes, each seeded by (seed, generation, individual, trial). The other keywords
/// are `evolve`'s flags with its defaults and rules (`robot_file`, a robot file's path, with
/// none of `robot`, `ir`, the tables and `motor_noise`; `variation` as `--variation` takes it,
/// None: "none") (`steps`, `trials` by the experiment; `hidden` the
/// hidden layer sizes; `robots` > 1 scores a team of clones, as `evolve --robots`). Results
/// do not depend on `threads` (default: all cores).
#[pyfunction]
#[pyo3(signature = (world, genomes, *, experiment=None, seed=1, generation=0, first_individual=0, trials=None,
    steps=None, hidden=vec![4], steepness=1.0, network="feedforward", normalize="max", robot=None, ir=None,
    wall_table=None, cylinder_table=None, max_speed=None, motor_noise=None, robots=1, threads=None, robot_file=None, variation=None, inputs=None, robot_lamp=None, robot_lamp_range=None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    world: &PyWorld,
    genomes: PyReadonlyArray2<'py, f32>,
    experiment: Option<&str>,
    seed: i128,
    generation: i128,
    first_individual: i128,
    trials: Option<i128>,
    steps: Option<i128>,
    hidden: Vec<i128>,
    steepness: f32,
    network: &str,
    normalize: &str,
    robot: Option<RobotKeyword>,
    ir: Option<&str>,
    wall_table: Option<PathBuf>,
    cylinder_table: Option<PathBuf>,
    max_speed: Option<i128>,
    motor_noise: Option<f64>,
    robots: i128,
    threads: Option<i128>,
    robot_file: Option<PathBuf>,
    variation: Option<&str>,
    inputs: Option<&str>,
    robot_lamp: Option<f64>,
    robot_lamp_range: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let setup = Setup::new(
        world,
        &genomes,
        experiment,
        trials,
        steps,
        hidden,
        steepness,
        network,
        normalize,
        RobotArgs { robot_file, robot, ir, wall_table, cylinder_table, max_speed, motor_noise, variation },
        Senses { inputs, robot_lamp, robot_lamp_range },
        robots,
        threads,
    )?;
    let (seed, generation) = (whole::<u64>("seed", seed)?, whole::<u64>("generation", generation)?);
    let first_individual = whole::<u64>("first_individual", first_individual)?;
    let fitness = setup.run(py, world, |e, i, g| e.evaluate(g, seed, generation, first_individual + i as u64));
    Ok(PyArray1::from_vec(py, fitness))
}

/// The post-evaluation score of every row of `genomes`, as `yaks-rs evolve --seed SEED
/// --champions K --champion-trials T` scores a generation's candidates: the mean fitness over
/// one episode from every start of the world (six random starts in a world without any),
/// `champion_trials` times each, on episodes fixed for the whole run. The other keywords are
/// `evaluate`'s (`trials` is not used).
#[pyfunction]
#[pyo3(signature = (world, genomes, *, champion_trials, experiment=None, seed=1, trials=None,
    steps=None, hidden=vec![4], steepness=1.0, network="feedforward", normalize="max", robot=None, ir=None,
    wall_table=None, cylinder_table=None, max_speed=None, motor_noise=None, robots=1, threads=None, robot_file=None, variation=None, inputs=None, robot_lamp=None, robot_lamp_range=None))]
#[allow(clippy::too_many_arguments)]
pub fn post_evaluate<'py>(
    py: Python<'py>,
    world: &PyWorld,
    genomes: PyReadonlyArray2<'py, f32>,
    champion_trials: i128,
    experiment: Option<&str>,
    seed: i128,
    trials: Option<i128>,
    steps: Option<i128>,
    hidden: Vec<i128>,
    steepness: f32,
    network: &str,
    normalize: &str,
    robot: Option<RobotKeyword>,
    ir: Option<&str>,
    wall_table: Option<PathBuf>,
    cylinder_table: Option<PathBuf>,
    max_speed: Option<i128>,
    motor_noise: Option<f64>,
    robots: i128,
    threads: Option<i128>,
    robot_file: Option<PathBuf>,
    variation: Option<&str>,
    inputs: Option<&str>,
    robot_lamp: Option<f64>,
    robot_lamp_range: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let champion_trials = whole::<u32>("champion_trials", champion_trials)?;
    check_champion_trials(champion_trials).map_err(value_error)?;
    let seed = whole::<u64>("seed", seed)?;
    let setup = Setup::new(
        world,
        &genomes,
        experiment,
        trials,
        steps,
        hidden,
        steepness,
        network,
        normalize,
        RobotArgs { robot_file, robot, ir, wall_table, cylinder_table, max_speed, motor_noise, variation },
        Senses { inputs, robot_lamp, robot_lamp_range },
        robots,
        threads,
    )?;
    let scores = setup.run(py, world, |e, _, g| post_score(e, g, &e.post_episodes(seed, champion_trials)));
    Ok(PyArray1::from_vec(py, scores))
}

/// The seed of one evolution episode: (run seed, generation, individual, trial) hashed, as
/// `yaks-rs evolve` seeds every episode; `yaks.Simulator(world, seed=...)` replays one.
#[pyfunction]
pub fn episode_seed(seed: u64, generation: u64, individual: u64, trial: u64) -> u64 {
    crate::seed::stream_seed(seed, crate::seed::Stream::Evolution { generation, individual, trial })
}
