//! `yaks.BatchSimulator`: many simulated Kheperas in one world, all stepped by one call
//! (the GIL released), with the paper's fitness gain of each step as a reward; the engine of
//! `yaks.gym`'s vector environment.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::robot::PyRobot;
use super::simulator::{EpisodeState, Shared, Tracked, start_choice, start_index};
use super::world::PyWorld;
use super::{NewArgs, RobotArgs, RobotKeyword, experiment, value_error, whole, whole_opt};
use crate::evolve::config::InvalidRun;
use crate::evolve::fitness::{Experiment, Fitness};
use crate::robot::{IR_COUNT, Robot, check_speeds, normalise};
use crate::sim::{Body, RobotSpec, SimConfig, StartChoice};

/// The reward of one step: the paper's fitness gain of the step ([`Fitness::gain`] on the
/// readings the controller saw and the wheel speeds driven, pulse units over twice the full
/// speed) over the step limit, plus the zones visited in the step for the maze. Over an
/// episode the rewards add up to the fitness `evaluate` gives it (with `normalize="max"`).
fn reward(experiment: Experiment, seen: &[f32; IR_COUNT], units: (i32, i32), max_speed: i32, steps: u64) -> f64 {
    let full = 2.0 * f64::from(max_speed);
    let gain = Fitness::gain(experiment, seen, f64::from(units.0) / full, f64::from(units.1) / full);
    gain / steps.max(1) as f64
}

/// The reward of a step (see `BatchSimulator.step`): `readings` the 8 normalised readings
/// the step started from, `speed_units` the wheel speeds driven (pulse units, full speed
/// `max_speed`), `steps` the step limit, `new_visits` the zone visits made in the step
/// (counted for the maze only).
#[pyfunction]
#[pyo3(signature = (experiment, readings, speed_units, *, max_speed=10, steps, new_visits=0))]
pub fn step_reward(
    experiment: &str,
    readings: [f32; IR_COUNT],
    speed_units: (i32, i32),
    max_speed: i32,
    steps: u64,
    new_visits: u32,
) -> PyResult<f64> {
    let experiment =
        Experiment::from_name(experiment).ok_or_else(|| value_error(super::unknown_experiment(experiment)))?;
    let zones = if experiment == Experiment::Maze { f64::from(new_visits) } else { 0.0 };
    Ok(reward(experiment, &readings, speed_units, max_speed, steps) + zones)
}

/// `count` simulated Kheperas in one world, each in its own episode, stepped together.
///
/// Each robot is what `yaks.Simulator` is with the same options and seed (the same
/// episode, number for number); `step` moves every robot one 100 ms step and returns
/// `(readings N x 8, rewards N, terminated N, truncated N)`: terminated on a hit, truncated
/// at the step limit `steps` (default: the experiment's, 200 for avoid-walls, 1000 for the
/// maze). A robot keeps its episode until `reset(i, seed)`; robots not `active` stand still.
///
/// Pickled (and copied) whole, as `yaks.Simulator` is: every robot's episode is replayed.
#[pyclass(module = "yaks")]
pub struct BatchSimulator {
    world: Py<PyWorld>,
    spec: RobotSpec,
    shared: Arc<Shared>,
    config: SimConfig,
    experiment: Experiment,
    steps: u64,
    start: StartChoice,
    robots: Vec<Tracked>,
}

#[pymethods]
impl BatchSimulator {
    /// `count` robots, robot i in the episode of seed i until reset. The options are
    /// `yaks.Simulator`'s, plus `steps` (the step limit).
    #[new]
    #[pyo3(signature = (world, count, *, experiment=None, steps=None, robot=None, ir=None, start=None,
        max_speed=None, motor_noise=None, wall_table=None, cylinder_table=None, robot_file=None, variation=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: Bound<'_, PyWorld>,
        count: i128,
        experiment: Option<&str>,
        steps: Option<i128>,
        robot: Option<RobotKeyword>,
        ir: Option<&str>,
        start: Option<i128>,
        max_speed: Option<i128>,
        motor_noise: Option<f64>,
        wall_table: Option<PathBuf>,
        cylinder_table: Option<PathBuf>,
        robot_file: Option<PathBuf>,
        variation: Option<&str>,
    ) -> PyResult<Self> {
        let hardware =
            RobotArgs { robot_file, robot, ir, wall_table, cylinder_table, max_speed, motor_noise, variation }
                .hardware()?;
        let loaded = world.get();
        let experiment = self::experiment(experiment, &loaded.world)?;
        let steps = whole_opt("steps", steps)?.unwrap_or(experiment.defaults().steps);
        if steps == 0 {
            return Err(value_error(InvalidRun::Zero));
        }
        let count: usize = whole("count", count)?;
        let scene = loaded.scene(Body::new(hardware.config.model).scene_reach_mm(&*hardware.ir));
        let shared = Arc::new(Shared { world: Arc::clone(&loaded.world), scene, ir: hardware.ir });
        let config = SimConfig { relocate_zones: experiment == Experiment::Maze, ..hardware.config };
        let start = start_choice(start)?;
        let robots =
            (0..count).map(|i| Tracked::new(&shared, &config, start, i as u64)).collect::<PyResult<Vec<_>>>()?;
        Ok(Self { world: world.unbind(), spec: hardware.spec, shared, config, experiment, steps, start, robots })
    }

    /// The number of robots.
    fn __len__(&self) -> usize {
        self.robots.len()
    }

    /// The step limit of an episode.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// The experiment whose fitness the rewards are.
    #[getter]
    fn experiment(&self) -> &'static str {
        self.experiment.name()
    }

    /// Robot `index` in a new episode of `seed` at start K (None: the simulator's choice).
    /// Returns its readings.
    #[pyo3(signature = (index, seed, start=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        index: i128,
        seed: i128,
        start: Option<i128>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let count = self.robots.len();
        let start = if start.is_some() { start_choice(start)? } else { self.start };
        let (index, seed): (usize, u64) = (whole("index", index)?, whole("seed", seed)?);
        let episode = Tracked::new(&self.shared, &self.config, start, seed)?;
        let slot =
            self.robots.get_mut(index).ok_or_else(|| value_error(format!("robot {index} of {count}: out of range")))?;
        *slot = episode;
        Ok(PyArray1::from_slice(py, &readings(slot)))
    }

    /// Every robot's readings now (float32, N x 8, normalised to [0, 1]).
    #[getter]
    fn readings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        rows(py, self.robots.iter().map(readings))
    }

    /// Every robot's readings now, raw 0..=1023 (uint16, N x 8).
    #[getter]
    fn proximity_raw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u16>> {
        rows(py, self.robots.iter().map(|r| r.robot().proximity()))
    }

    /// Every robot's (x_mm, y_mm, heading_deg).
    #[getter]
    fn poses(&self) -> Vec<(f64, f64, f64)> {
        self.robots
            .iter()
            .map(|r| {
                let p = r.robot().pose();
                (p.x_mm, p.y_mm, p.heading_rad.to_degrees())
            })
            .collect()
    }

    /// Every robot's steps since its reset.
    #[getter]
    fn steps_taken(&self) -> Vec<u64> {
        self.robots.iter().map(|r| r.robot().steps()).collect()
    }

    /// One 100 ms step of every robot (of the `active` ones, if given) at wheel speeds
    /// `actions` (N x 2, float32 or float64, (left, right) in [-0.5, 0.5]; NaN or an infinity is
    /// a `ValueError`, but in an inactive robot's row). Returns
    /// (readings N x 8, rewards N, terminated N, truncated N); an inactive robot's reward is 0
    /// and its flags false.
    #[pyo3(signature = (actions, active=None))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Actions<'py>,
        active: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.robots.len();
        let actions = actions.speeds(n)?;
        let active: Vec<bool> = match &active {
            Some(a) => {
                let a = a.as_slice()?;
                if a.len() != n {
                    return Err(value_error(format!("active must have {n} flags, not {}", a.len())));
                }
                a.to_vec()
            }
            None => vec![true; n],
        };
        for (i, (&(l, r), _)) in actions.iter().zip(&active).enumerate().filter(|(_, (_, on))| **on) {
            check_speeds(l, r).map_err(|e| value_error(format!("actions row {i}: {e}")))?;
        }
        let (experiment, limit) = (self.experiment, self.steps);
        let robots = &mut self.robots;
        let results: Vec<(f64, bool, bool)> = py.detach(|| {
            robots
                .iter_mut()
                .zip(actions.iter().zip(&active))
                .map(
                    |(robot, (&(l, r), &on))| {
                        if on { step_one(robot, l, r, experiment, limit) } else { (0.0, false, false) }
                    },
                )
                .collect()
        });
        let obs = rows(py, self.robots.iter().map(readings));
        Ok((
            obs,
            PyArray1::from_iter(py, results.iter().map(|r| r.0)),
            PyArray1::from_iter(py, results.iter().map(|r| r.1)),
            PyArray1::from_iter(py, results.iter().map(|r| r.2)),
        ))
    }

    /// The constructor's arguments for a copy (pickle protocol 2 and later, `copy`): the
    /// world and the robot count, the robot as a `yaks.Robot`, the options.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> NewArgs<'py, (Py<PyWorld>, usize)> {
        let options = PyDict::new(py);
        options.set_item("robot", PyRobot { spec: self.spec.clone() })?;
        options.set_item("experiment", self.experiment.name())?;
        options.set_item("steps", self.steps)?;
        options.set_item("start", start_index(self.start))?;
        options.set_item("variation", self.config.variation.to_string())?;
        Ok(((self.world.clone_ref(py), self.robots.len()), options))
    }

    /// Every robot's episode so far, as `Simulator.__getstate__` gives one.
    fn __getstate__<'py>(&self, py: Python<'py>) -> Vec<EpisodeState<'py>> {
        self.robots.iter().map(|r| r.state(py)).collect()
    }

    /// Replays the episodes of `__getstate__`.
    fn __setstate__(&mut self, state: Vec<(Option<usize>, u64, Vec<u8>)>) -> PyResult<()> {
        if state.len() != self.robots.len() {
            return Err(value_error(format!("{} episodes for {} robots", state.len(), self.robots.len())));
        }
        self.robots =
            state.into_iter().map(|s| Tracked::replay(&self.shared, &self.config, s)).collect::<PyResult<_>>()?;
        Ok(())
    }
}

/// The wheel speeds of `BatchSimulator.step`, in either float type.
#[derive(FromPyObject)]
enum Actions<'py> {
    /// float32, as the CLI's networks compute.
    Single(PyReadonlyArray2<'py, f32>),
    /// float64, NumPy's default (each converted to the nearest float32).
    Double(PyReadonlyArray2<'py, f64>),
}

impl Actions<'_> {
    /// The (left, right) speeds of `n` robots: refused unless the array is n x 2.
    fn speeds(&self, n: usize) -> PyResult<Vec<(f32, f32)>> {
        let shape = match self {
            Self::Single(a) => a.as_array().shape().to_vec(),
            Self::Double(a) => a.as_array().shape().to_vec(),
        };
        if shape != [n, 2] {
            return Err(value_error(format!("actions must be {n} x 2, not {shape:?}")));
        }
        let rows: Vec<(f32, f32)> = match self {
            Self::Single(a) => a.as_array().rows().into_iter().map(|r| (r[0], r[1])).collect(),
            Self::Double(a) => a.as_array().rows().into_iter().map(|r| (r[0] as f32, r[1] as f32)).collect(),
        };
        Ok(rows)
    }
}

/// One row of 8 readings per robot, as an N x 8 array.
fn rows<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    robots: impl Iterator<Item = [T; IR_COUNT]>,
) -> Bound<'py, PyArray2<T>> {
    numpy::ndarray::Array2::from(robots.collect::<Vec<_>>()).into_pyarray(py)
}

/// A robot's normalised readings.
fn readings(episode: &Tracked) -> [f32; IR_COUNT] {
    normalise(&episode.robot().proximity())
}

/// One step of one robot: (reward, hit, step limit reached without a hit).
fn step_one(episode: &mut Tracked, left: f32, right: f32, experiment: Experiment, limit: u64) -> (f64, bool, bool) {
    let visits = episode.robot().zones().total_visits();
    let s = episode.step(left, right);
    let robot = episode.robot();
    let new_visits = robot.zones().total_visits() - visits;
    let zones = if experiment == Experiment::Maze { f64::from(new_visits) } else { 0.0 };
    let reward = reward(experiment, &s.proximity, s.units, robot.max_speed(), limit) + zones;
    let hit = s.outcome.hit;
    (reward, hit, !hit && robot.steps() >= limit)
}
