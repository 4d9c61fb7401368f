//! `yaks.Evolution`: the run of `yaks-rs evolve`, one generation at a time, with its
//! evaluations done by the caller (`yaks.evaluate` here, or on Ray workers).
//!
//! Everything but the evaluations is the CLI's own code: the configuration ([`RunConfig`],
//! the flags' defaults, [`RunConfig::validate`]), the GA state and its breeding
//! ([`State::finish`]), the champion's post-evaluation candidates ([`candidates`]), and the
//! run folder with its files and messages ([`RunFolder`]). Since every episode has its own
//! seed, any split of the evaluations gives the CLI's run, file for file (`log.csv`'s
//! `seconds` column aside).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::robot::PyRobot;
use super::world::PyWorld;
use super::{Hardware, RobotArgs, RobotKeyword, Senses, check_robots, experiment, value_error, whole, whole_opt};
use crate::evolve::config::{RunConfig, default_run_dir, world_copy_name};
use crate::evolve::evaluate::Evaluator;
use crate::evolve::evolution::{Champions, State, candidates};
use crate::evolve::fitness::Normalize;
use crate::evolve::ga::GaParams;
use crate::evolve::run_folder::{Resumed, RunFolder, RunFolderError};
use crate::sim::sensor::SensorModel;
use crate::sim::{Body, Scene};

/// A run's best individual for Python: (genome, score, 1-based generation).
type PyBest<'py> = (Bound<'py, PyArray1<f32>>, f64, u32);

fn os_error(message: impl std::fmt::Display) -> PyErr {
    PyOSError::new_err(format!("{message}"))
}

/// A run folder's failure as Python's: a `ValueError` for what the caller asked, an
/// `OSError` for a file that could not be written.
fn folder_error(e: RunFolderError) -> PyErr {
    match e {
        RunFolderError::Refused(m) => value_error(m.to_string()),
        RunFolderError::Files(m) => os_error(m),
    }
}

/// An evolution run in a run folder, exactly as `yaks-rs evolve` runs it, driven from Python:
///
/// ```python
/// evo = yaks.Evolution("worlds/maze.world", "runs/maze-1", seed=1)
/// while not evo.done:
///     genomes = evo.ask()                                   # the generation's population
///     fitness = yaks.evaluate(evo.world, genomes, **evo.evaluate_options)
///     picked = evo.candidates(fitness)                      # post-evaluation, if any
///     scores = yaks.post_evaluate(evo.world, genomes[picked], **evo.post_options) if len(picked) else None
///     evo.tell(fitness, scores)                             # log row, best.net, checkpoint
/// evo.finish()                                              # last.net, fitness.svg, best.svg
/// ```
///
/// The evaluations may be split in any way (`first_individual=` gives a batch's first row):
/// the folder is the CLI's, byte for byte, but for `log.csv`'s `seconds` column.
#[pyclass(module = "yaks")]
pub struct Evolution {
    folder: RunFolder,
    state: State,
    world: Py<PyWorld>,
    ir: Box<dyn SensorModel>,
    scene: Arc<Scene>,
    /// When the current generation was asked for (the `seconds` column counts from there).
    asked: Option<Instant>,
}

impl Evolution {
    /// The run in `folder` at `state`, its files written: the scene is built for the run's
    /// robot.
    fn open(py: Python<'_>, folder: RunFolder, state: State, loaded: PyWorld, hardware: Hardware) -> PyResult<Self> {
        let scene = loaded.scene(Body::new(folder.config().robot.model).scene_reach_mm(&*hardware.ir));
        Ok(Self { folder, state, world: Py::new(py, loaded)?, ir: hardware.ir, scene, asked: None })
    }
}

#[pymethods]
impl Evolution {
    /// A new run of `world` (a world file) in the folder `out` (default: the CLI's
    /// `runs/WORLD-EXPERIMENT-SEED`). The keywords are `yaks-rs evolve`'s flags, with its
    /// defaults (those left None depend on the experiment, as there) and rules (`robot_file`,
    /// a robot file's path, with none of `robot`, `ir`, the tables and `motor_noise`;
    /// `variation`, how far each episode's robot strays, as `--variation` takes it: "none"
    /// (None), "typical" or "gain=F,offset=RAW,wheels=F,lag=F"; kept in the config as
    /// `evolve` keeps it; `init_network`, a `.net` file generation 0 is grown from, as
    /// `--init-network`). Writes the folder's `config`, world copy, robot copy (with
    /// `robot_file`), `log.csv` header and generation-0 checkpoint, as `evolve` does; a folder
    /// that already holds a run is refused.
    #[new]
    #[pyo3(signature = (world, out=None, *, experiment=None, population=150, generations=None,
        elites=2, crossover=0.7, mutation=0.7, mutation_rate=1.0,
        mutation_sigma=None, init_range=1.0, steps=None, trials=None, champions=None,
        champion_trials=None, hidden=vec![4], steepness=1.0, network="feedforward", normalize="max", seed=1, robot=None,
        ir=None, wall_table=None, cylinder_table=None, max_speed=None, motor_noise=None, robots=1, robot_file=None, variation=None,
        inputs=None, robot_lamp=None, robot_lamp_range=None, init_network=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        world: PathBuf,
        out: Option<PathBuf>,
        experiment: Option<&str>,
        population: i128,
        generations: Option<i128>,
        elites: i128,
        crossover: f64,
        mutation: f64,
        mutation_rate: f64,
        mutation_sigma: Option<f32>,
        init_range: f32,
        steps: Option<i128>,
        trials: Option<i128>,
        champions: Option<i128>,
        champion_trials: Option<i128>,
        hidden: Vec<i128>,
        steepness: f32,
        network: &str,
        normalize: &str,
        seed: i128,
        robot: Option<&str>,
        ir: Option<&str>,
        wall_table: Option<PathBuf>,
        cylinder_table: Option<PathBuf>,
        max_speed: Option<i128>,
        motor_noise: Option<f64>,
        robots: i128,
        robot_file: Option<PathBuf>,
        variation: Option<&str>,
        inputs: Option<&str>,
        robot_lamp: Option<f64>,
        robot_lamp_range: Option<f64>,
        init_network: Option<PathBuf>,
    ) -> PyResult<Self> {
        let robots = check_robots(whole("robots", robots)?)?;
        let (population, generations, elites) =
            (whole("population", population)?, whole_opt("generations", generations)?, whole("elites", elites)?);
        let (steps, trials) = (whole_opt("steps", steps)?, whole_opt("trials", trials)?);
        let (champions, champion_trials) =
            (whole_opt("champions", champions)?, whole_opt("champion_trials", champion_trials)?);
        let hidden = hidden.into_iter().map(|h| whole::<usize>("hidden", h)).collect::<PyResult<Vec<_>>>()?;
        let seed = whole("seed", seed)?;
        let loaded = PyWorld::load_path(py, &world)?;
        let experiment = self::experiment(experiment, &loaded.world)?;
        let senses = Senses { inputs, robot_lamp, robot_lamp_range };
        let (inputs, robot_lamp) = (senses.inputs(experiment)?, senses.robot_lamp(&loaded.world)?);
        let defaults = experiment.defaults();
        let network = super::network::network_kind(network)?;
        let ga = GaParams {
            population,
            elites,
            crossover_prob: crossover,
            mutation_prob: mutation,
            mutation_rate,
            mutation_sigma: mutation_sigma.unwrap_or(defaults.mutation_sigma_of(network)),
            init_range,
        };
        let steps = steps.unwrap_or(defaults.steps);
        let trials = trials.unwrap_or(defaults.trials);
        let champions = Champions {
            top: champions.unwrap_or(defaults.champions),
            trials: champion_trials.or(loaded.world.champion_trials).unwrap_or(defaults.champion_trials),
        };
        let normalize = Normalize::from_name(normalize)
            .ok_or_else(|| value_error(format!("normalize must be \"max\" or \"taken\", not {normalize:?}")))?;
        let args = RobotArgs {
            robot_file: robot_file.clone(),
            robot: robot.map(|name| RobotKeyword::Name(name.into())),
            ir,
            wall_table,
            cylinder_table,
            max_speed,
            motor_noise,
            variation,
        };
        let hardware = args.hardware()?;
        let world_copy = world_copy_name(&world);
        let mut config = RunConfig {
            world: world.display().to_string(),
            world_copy: Some(world_copy.clone()),
            experiment,
            ga,
            generations: generations.unwrap_or(defaults.generations),
            steps,
            trials,
            champions,
            hidden: hidden.into_iter().filter(|&h| h > 0).collect(),
            steepness,
            network,
            normalize,
            seed,
            // Tables absolute, so the run resumes from any directory.
            robot: hardware.spec.clone().with_absolute_tables(),
            robots,
            inputs,
            robot_lamp,
            robot_file: None,
            variation: hardware.config.variation,
            evaluate_on: None,
            init_network: None,
        };
        if let Some(path) = &robot_file {
            config.use_robot_file(path);
        }
        let dir = out.unwrap_or_else(|| default_run_dir(&world, experiment, robots, seed));
        let (folder, state) = RunFolder::create(&dir, config, &world, robot_file.as_deref(), init_network.as_deref())
            .map_err(folder_error)?;
        Self::open(py, folder, state, loaded, hardware)
    }

    /// The run in the folder `dir` (written by `yaks-rs evolve`, `yaks.Evolution` or
    /// `yaks.ray_evolve`), continued from its checkpoint as `yaks-rs evolve --resume DIR`
    /// continues it: the same generations follow, so an interrupted run ends exactly as an
    /// uninterrupted one (with the run's robot and `variation`, as its config says).
    /// `generations` lengthens (or shortens) the run, as `--generations` does with `--resume`.
    #[staticmethod]
    #[pyo3(signature = (dir, generations=None))]
    fn resume(py: Python<'_>, dir: PathBuf, generations: Option<i128>) -> PyResult<Self> {
        let generations = whole_opt("generations", generations)?;
        let mut config = RunFolder::read_config(&dir).map_err(folder_error)?;
        if let Some(g) = generations {
            config.generations = g;
        }
        if config.evaluate_on.is_some() {
            return Err(value_error(format!(
                "{}: this run evaluates its individuals on a robot: continue it with `yaks-rs evolve --resume`",
                dir.display()
            )));
        }
        let Resumed { folder, state, .. } =
            RunFolder::resume(&dir, config, generations.is_some()).map_err(folder_error)?;
        let loaded = PyWorld::load_path(py, &RunFolder::world_path(&dir, folder.config()).map_err(folder_error)?)?;
        let hardware = Hardware::of(folder.config().robot.clone(), folder.config().variation)?;
        Self::open(py, folder, state, loaded, hardware)
    }

    /// The run folder.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.folder.dir().to_path_buf()
    }

    /// The run's world (loaded from the file given).
    #[getter]
    fn world(&self, py: Python<'_>) -> Py<PyWorld> {
        self.world.clone_ref(py)
    }

    /// The world's copy in the run folder: the file to send to other machines.
    #[getter]
    fn world_copy(&self) -> PathBuf {
        self.folder.dir().join(self.folder.config().world_copy.as_deref().unwrap_or("world"))
    }

    /// The next generation to evaluate, 0-based (`log.csv` numbers it from 1).
    #[getter]
    fn generation(&self) -> u32 {
        self.state.generation
    }

    /// The generations the run has in all.
    #[getter]
    fn generations(&self) -> u32 {
        self.folder.config().generations
    }

    /// Whether every generation is evaluated.
    #[getter]
    fn done(&self) -> bool {
        self.state.generation >= self.folder.config().generations
    }

    /// The run's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.folder.config().seed
    }

    /// The run's robot (`yaks.Robot`), as its `config` holds it: what the evaluation options
    /// give `yaks.evaluate` as `robot`.
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot { spec: self.folder.config().robot.clone() }
    }

    /// The `config` file's text.
    #[getter]
    fn config(&self) -> String {
        self.folder.config().to_text()
    }

    /// The keywords of `yaks.evaluate` for the current generation (with `seed` and
    /// `generation`; add `first_individual` for a batch that does not start at row 0).
    #[getter]
    fn evaluate_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.common_options(py)?;
        d.set_item("generation", self.state.generation)?;
        d.set_item("trials", self.folder.config().trials)?;
        Ok(d)
    }

    /// The keywords of `yaks.post_evaluate` for the run (the same for every generation).
    #[getter]
    fn post_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.common_options(py)?;
        d.set_item("champion_trials", self.folder.config().champions.trials)?;
        Ok(d)
    }

    /// The current generation's population (N x genes, float32), to evaluate. Its `seconds`
    /// in `log.csv` count from the first `ask` of the generation.
    fn ask<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.asked.get_or_insert_with(Instant::now);
        PyArray2::from_vec2(py, &self.state.population).map_err(|e| value_error(e.to_string()))
    }

    /// The rows of the population to post-evaluate (`yaks.post_evaluate`) given the
    /// generation's fitness, fittest first: empty when the run has no post-evaluation
    /// (`champions=0`).
    fn candidates(&self, fitness: PyReadonlyArray1<'_, f64>) -> PyResult<Vec<usize>> {
        let fitness = fitness.as_slice()?;
        if fitness.len() != self.state.population.len() {
            return Err(value_error(format!(
                "{} fitness values for {} individuals",
                fitness.len(),
                self.state.population.len()
            )));
        }
        Ok(if self.folder.config().champions.top == 0 {
            Vec::new()
        } else {
            candidates(fitness, self.folder.config().champions.top)
        })
    }

    /// End the generation: `fitness` of every individual (in order) and, with
    /// post-evaluation, `scores` of the `candidates(fitness)` (in their order). Chooses the
    /// champion, breeds the next generation, and writes the generation's files as `evolve`
    /// does: the `log.csv` row, `best.net` when the best changed, the checkpoint. Returns the
    /// row's statistics as a dict.
    #[pyo3(signature = (fitness, scores=None))]
    fn tell<'py>(
        &mut self,
        py: Python<'py>,
        fitness: PyReadonlyArray1<'py, f64>,
        scores: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if self.done() {
            return Err(value_error(format!(
                "the run already has its {} generations",
                self.folder.config().generations
            )));
        }
        let fitness = fitness.as_slice()?;
        let scores = match &scores {
            Some(s) => Some(s.as_slice()?),
            None => None,
        };
        if self.folder.config().champions.top > 0 && scores.is_none() {
            return Err(value_error("this run post-evaluates its champions: give the scores of candidates(fitness)"));
        }
        let c = self.folder.config();
        let stats = self
            .state
            .finish(fitness, scores, c.trials, &c.ga, c.champions, c.seed)
            .map_err(|e| value_error(e.to_string()))?;
        let seconds = self.asked.take().map_or(0.0, |t| t.elapsed().as_secs_f64());
        self.folder.save_generation(&stats, seconds, &self.state, stats.generation).map_err(folder_error)?;
        let d = PyDict::new(py);
        d.set_item("generation", stats.generation + 1)?;
        d.set_item("best", stats.best)?;
        d.set_item("mean", stats.mean)?;
        d.set_item("std", stats.std)?;
        d.set_item("min", stats.min)?;
        d.set_item("evaluations", stats.evaluations)?;
        d.set_item("seconds", seconds)?;
        d.set_item("champion", stats.champion)?;
        Ok(d)
    }

    /// The best individual so far: (genome, score, 1-based generation), or None.
    #[getter]
    fn best<'py>(&self, py: Python<'py>) -> Option<PyBest<'py>> {
        self.state.best.as_ref().map(|b| (PyArray1::from_slice(py, &b.genome), b.fitness, b.generation + 1))
    }

    /// Once every generation is done, the end of `evolve`: `last.net` (the last
    /// generation's champion), `fitness.svg` and `best.svg`. Returns `best` (None for a run
    /// of no generations).
    fn finish<'py>(&self, py: Python<'py>) -> PyResult<Option<PyBest<'py>>> {
        if !self.done() {
            return Err(value_error(format!(
                "generation {} of {} is next: finish once the run is done",
                self.state.generation + 1,
                self.folder.config().generations
            )));
        }
        let world = &self.world.get().world;
        let evaluator =
            Evaluator { world, scene: &self.scene, ir: self.ir.as_ref(), config: self.folder.config().eval_config() };
        py.detach(|| self.folder.finish(&self.state, &evaluator)).map_err(folder_error)?;
        Ok(self.best(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "yaks.Evolution({:?}: {}, generation {} of {}, seed {})",
            self.folder.dir().display().to_string(),
            self.folder.config().experiment.name(),
            self.state.generation,
            self.folder.config().generations,
            self.folder.config().seed
        )
    }
}

impl Evolution {
    /// The keywords `evaluate` and `post_evaluate` share: the run's settings.
    fn common_options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.folder.config();
        let d = PyDict::new(py);
        d.set_item("experiment", c.experiment.name())?;
        d.set_item("seed", c.seed)?;
        d.set_item("steps", c.steps)?;
        d.set_item("hidden", c.hidden.clone())?;
        d.set_item("steepness", c.steepness)?;
        d.set_item("network", c.network.name())?;
        d.set_item("normalize", c.normalize.name())?;
        // The run's robot, every setting of it, as its config holds it.
        d.set_item("robot", PyRobot { spec: c.robot.clone() })?;
        d.set_item("variation", c.variation.to_string())?;
        d.set_item("robots", c.robots)?;
        d.set_item("inputs", c.inputs.name())?;
        if let Some(lamp) = c.robot_lamp {
            d.set_item("robot_lamp", lamp.intensity)?;
            d.set_item("robot_lamp_range", lamp.range_mm)?;
        }
        Ok(d)
    }
}

/// The folder `yaks-rs evolve` would choose for a run of `world` (a world file) with this
/// experiment (None: maze if the world has zones), seed and team size:
/// `runs/WORLD-EXPERIMENT-SEED` (`runs/WORLD-EXPERIMENT-teamN-SEED` for a team).
#[pyfunction]
#[pyo3(signature = (world, seed=1, experiment=None, robots=1))]
pub fn default_run_folder(
    py: Python<'_>,
    world: PathBuf,
    seed: i128,
    experiment: Option<&str>,
    robots: i128,
) -> PyResult<PathBuf> {
    let (seed, robots) = (whole("seed", seed)?, check_robots(whole("robots", robots)?)?);
    let loaded = PyWorld::load_path(py, &world)?;
    let experiment = self::experiment(experiment, &loaded.world)?;
    Ok(default_run_dir(&world, experiment, robots, seed))
}
