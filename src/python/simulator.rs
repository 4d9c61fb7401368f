//! `yaks.Simulator`: one simulated Khepera stepped from Python, through the library's own
//! episode machinery ([`SimRobot`], [`control_step`]), so its numbers are the CLI's.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PySlice};
use self_cell::self_cell;

use super::robot::PyRobot;
use super::world::PyWorld;
use super::{NewArgs, RobotArgs, RobotKeyword, experiment, value_error, whole, whole_opt};
use crate::controller::{ControlStep, Controller, control_step};
use crate::evolve::fitness::Experiment;
use crate::render::raster::{RobotMark, world_image};
use crate::robot::{Proximity, check_speeds, normalise};
use crate::sim::rays::RayCaster;
use crate::sim::sensor::SensorModel;
use crate::sim::{Body, RobotSpec, Scene, SimConfig, SimRobot, StartChoice};
use crate::world::{Point, World, Zone};

/// What every episode of a simulator reads: the world, its scene, the IR model.
pub(super) struct Shared {
    pub(super) world: Arc<World>,
    pub(super) scene: Arc<Scene>,
    pub(super) ir: Box<dyn SensorModel>,
}

type Robot<'a> = SimRobot<'a>;

self_cell!(
    /// A robot together with the world it borrows, so that a Python object can own both.
    struct Episode {
        owner: Arc<Shared>,
        #[covariant]
        dependent: Robot,
    }
);

/// A controller that asks for the same speeds whatever it senses: the speeds given to
/// `step`, sent through [`control_step`] exactly as a network's would be.
struct Fixed(f32, f32);

impl Controller for Fixed {
    fn speeds(&mut self, _: &Proximity) -> (f32, f32) {
        (self.0, self.1)
    }
}

/// A simulated Khepera in a world. Every random choice of an episode (the start when it is
/// random, sensor and motor noise, zone moves) comes from `seed`, so an episode driven by
/// a network is the one `yaks-rs run WORLD NET --seed SEED [--start K]` runs.
///
/// Readings are the 8 proximity sensors normalised to [0, 1] (raw / 1023), what a network
/// sees; a pose is (x_mm, y_mm, heading_deg), heading counter-clockwise from +x.
///
/// Pickled (and copied by `copy.deepcopy`) whole: its world, robot and options, and the
/// episode so far as its start, seed and the speeds of every step, which the copy replays;
/// since every random draw comes from the seed, the copy is the same episode, number for
/// number, and continues as the original would.
#[pyclass(module = "yaks")]
pub struct Simulator {
    world: Py<PyWorld>,
    spec: RobotSpec,
    experiment: Experiment,
    shared: Arc<Shared>,
    config: SimConfig,
    start: StartChoice,
    seed: u64,
    episode: Tracked,
}

#[pymethods]
impl Simulator {
    /// A robot at its start. `robot_file` (a robot file's path), `robot`, `ir`,
    /// `wall_table`, `cylinder_table`, `max_speed` (pulse units that speed 0.5 becomes) and
    /// `motor_noise` are the CLI's flags of the same names, with its defaults and its rules
    /// (`robot_file` with none of `robot`, `ir`, the tables and `motor_noise`; `max_speed`
    /// defaults to the robot file's, else 10; `variation`, as `evolve --variation` takes it
    /// (None: "none"), draws each episode's robot from the episode's seed, as an evolution
    /// episode's); `start` is the world's start K (None: one at random, chosen
    /// by the seed); `experiment` "maze" moves a visited zone elsewhere, as the maze
    /// evaluation does (default: maze if the world has zones, as `run` chooses).
    #[new]
    #[pyo3(signature = (world, *, robot=None, ir=None, seed=0, start=None, experiment=None,
        max_speed=None, motor_noise=None, wall_table=None, cylinder_table=None, robot_file=None, variation=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: Bound<'_, PyWorld>,
        robot: Option<RobotKeyword>,
        ir: Option<&str>,
        seed: i128,
        start: Option<i128>,
        experiment: Option<&str>,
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
        let reach_mm = Body::new(hardware.config.model).scene_reach_mm(&*hardware.ir);
        let scene = loaded.scene(reach_mm);
        let shared = Arc::new(Shared { world: Arc::clone(&loaded.world), scene, ir: hardware.ir });
        let config = SimConfig { relocate_zones: experiment == Experiment::Maze, ..hardware.config };
        let start = start_choice(start)?;
        let seed = whole("seed", seed)?;
        let episode = Tracked::new(&shared, &config, start, seed)?;
        Ok(Self { world: world.unbind(), spec: hardware.spec, experiment, shared, config, start, seed, episode })
    }

    /// Start the episode again: at start K (None: the simulator's start choice), with
    /// `seed` (None: the simulator's seed, so the same episode again). Returns the readings.
    #[pyo3(signature = (start=None, seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        start: Option<i128>,
        seed: Option<i128>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let start = if start.is_some() { start_choice(start)? } else { self.start };
        let seed = whole_opt("seed", seed)?.unwrap_or(self.seed);
        self.episode = Tracked::new(&self.shared, &self.config, start, seed)?;
        Ok(self.readings(py))
    }

    /// One 100 ms step at wheel speeds (left, right) in [-0.5, 0.5] (0.5 is `max_speed`
    /// units; beyond is clamped; NaN or an infinity is a `ValueError`). Returns (readings,
    /// hit, pose) at the end of the step; `hit` is whether the step ended in contact (the
    /// CLI's episodes end there).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        left: f32,
        right: f32,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, bool, (f64, f64, f64))> {
        let (left, right) = check_speeds(left, right).map_err(value_error)?;
        let hit = self.episode.step(left, right).outcome.hit;
        Ok((self.readings(py), hit, self.pose()))
    }

    /// The current readings, normalised to [0, 1] (float32, shape (8,)).
    #[getter]
    fn readings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &normalise(&self.raw()))
    }

    /// The current readings, raw 0..=1023 (uint16, shape (8,); the trajectory CSV's
    /// ir0..ir7).
    #[getter]
    fn proximity_raw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u16>> {
        PyArray1::from_slice(py, &self.raw())
    }

    /// (x_mm, y_mm, heading_deg) now.
    #[getter]
    fn pose(&self) -> (f64, f64, f64) {
        let p = self.episode.robot().pose();
        (p.x_mm, p.y_mm, p.heading_rad.to_degrees())
    }

    /// Zone visits so far, all zones together.
    #[getter]
    fn zone_visits(&self) -> u32 {
        self.episode.robot().zones().total_visits()
    }

    /// The zones entered in the last step, as (zone index in world order, x_mm, y_mm of its
    /// centre when entered): a relocated zone moves away at once, so this is where it was
    /// visited (the trajectory CSV's `zone_entries` column).
    #[getter]
    fn zones_entered(&self) -> Vec<(usize, f64, f64)> {
        let zones = self.episode.robot().zones();
        zones.entered(0).iter().map(|e| (e.zone, e.center.x_mm, e.center.y_mm)).collect()
    }

    /// Steps taken since the reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.episode.robot().steps()
    }

    /// The world start the episode began at (None: a random free pose).
    #[getter]
    fn start_index(&self) -> Option<usize> {
        self.episode.robot().start_index()
    }

    /// Full speed, pulse units: what a speed of 0.5 becomes (`max_speed`, else the robot
    /// file's, else 10).
    #[getter]
    fn max_speed(&self) -> i32 {
        self.config.max_speed
    }

    /// The wheel speeds last sent, pulse units (the trajectory CSV's left, right).
    #[getter]
    fn speed_units(&self) -> (i32, i32) {
        self.episode.robot().speed_units()
    }

    /// The constructor's arguments for a copy (pickle protocol 2 and later, `copy`): the
    /// world, the robot as a `yaks.Robot` (with its full speed), the options.
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> NewArgs<'py, (Py<PyWorld>,)> {
        let options = PyDict::new(py);
        options.set_item("robot", PyRobot { spec: self.spec.clone() })?;
        options.set_item("seed", self.seed)?;
        options.set_item("start", start_index(self.start))?;
        options.set_item("experiment", self.experiment.name())?;
        options.set_item("variation", self.config.variation.to_string())?;
        Ok(((self.world.clone_ref(py),), options))
    }

    /// The episode so far: (start index or None, seed, speeds of every step as bytes).
    fn __getstate__<'py>(&self, py: Python<'py>) -> EpisodeState<'py> {
        self.episode.state(py)
    }

    /// Replays the episode of `__getstate__`.
    fn __setstate__(&mut self, state: (Option<usize>, u64, Vec<u8>)) -> PyResult<()> {
        self.episode = Tracked::replay(&self.shared, &self.config, state)?;
        Ok(())
    }

    /// The world now, as an H x W x 3 uint8 RGB image (rows from the top; the top row is the
    /// arena's far edge, y = height): obstacles, the zones where they are now, the robot's
    /// body and heading (red once it has touched something this episode) and, with `rays`,
    /// its IR rays cut where they meet an obstacle. The arena's longer side is `size_px`
    /// pixels (1 to 4096). Gymnasium's `render_mode="rgb_array"` frame.
    #[pyo3(signature = (size_px=480, rays=true))]
    fn frame<'py>(&self, py: Python<'py>, size_px: u32, rays: bool) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let robot = self.episode.robot();
        let body = robot.body().clone();
        let pose = robot.pose();
        let zones: Vec<Zone> = robot
            .zones()
            .states()
            .iter()
            .map(|z| Zone { center: Point::new(z.center.x.into(), z.center.y.into()), radius_mm: z.radius_mm.into() })
            .collect();
        let rays_mm = if rays {
            RayCaster::new(&self.shared.world, body.clone(), self.shared.ir.range_mm()).segments_mm(&pose)
        } else {
            Vec::new()
        };
        let mark = RobotMark { pose, diameter_mm: body.diameter_mm.into(), rays_mm, hit: robot.hits() > 0 };
        let image = world_image(&self.shared.world, &zones, &[mark], size_px).map_err(value_error)?;
        let rgba =
            PyArray1::from_vec(py, image.rgba).reshape([image.height_px as usize, image.width_px as usize, 4])?;
        // Alpha dropped by NumPy, fast in a debug build too.
        let rgb = rgba.get_item((PySlice::full(py), PySlice::full(py), PySlice::new(py, 0, 3, 1)))?;
        py.import("numpy")?.call_method1("ascontiguousarray", (rgb,))?.cast_into::<PyArray3<u8>>().map_err(Into::into)
    }
}

impl Simulator {
    fn raw(&self) -> crate::robot::ProximityRaw {
        self.episode.robot().proximity()
    }
}

/// The `start` keyword (a world start's index; None: at random) as the simulator's choice.
pub(super) fn start_choice(start: Option<i128>) -> PyResult<StartChoice> {
    Ok(whole_opt("start", start)?.map_or(StartChoice::Random, StartChoice::Index))
}

/// A start choice as the `start` keyword gives it (None: at random).
pub(super) fn start_index(start: StartChoice) -> Option<usize> {
    match start {
        StartChoice::Index(k) => Some(k),
        StartChoice::Random => None,
    }
}

/// An episode pickled: (start index or None, seed, the speeds of every step, (left, right)
/// as little-endian float32 pairs).
pub(super) type EpisodeState<'py> = (Option<usize>, u64, Bound<'py, PyBytes>);

/// An episode with what makes it again: its start, seed and the speeds of every step since.
/// Every random draw of an episode comes from its seed, so replaying the speeds from the same
/// start and seed gives the same episode, number for number: that is how a simulator is
/// pickled, whatever its state holds (pose, motor lag, sensor and motor noise streams, zones
/// visited and moved). It keeps 8 bytes a step since the episode began. The episode changes
/// only through [`Tracked::step`], so that it is all recorded: a method that drew from the
/// episode's generators otherwise (an ambient reading, say) would have to be recorded too.
pub(super) struct Tracked {
    episode: Episode,
    start: StartChoice,
    seed: u64,
    /// The speeds of every step so far, (left, right) as driven.
    speeds: Vec<(f32, f32)>,
}

impl Tracked {
    /// A new episode at `start` with `seed`.
    pub(super) fn new(shared: &Arc<Shared>, config: &SimConfig, start: StartChoice, seed: u64) -> PyResult<Self> {
        Ok(Self { episode: new_episode(shared, config, start, seed)?, start, seed, speeds: Vec::new() })
    }

    /// The robot now.
    pub(super) fn robot(&self) -> &SimRobot<'_> {
        self.episode.borrow_dependent()
    }

    /// One 100 ms step at wheel speeds (left, right) through [`control_step`], as a network's
    /// would be driven; the callers refuse speeds that are not finite ([`check_speeds`]).
    pub(super) fn step(&mut self, left: f32, right: f32) -> ControlStep {
        self.speeds.push((left, right));
        self.episode.with_dependent_mut(|_, robot| {
            let Ok(s) = control_step(robot, &mut Fixed(left, right));
            s
        })
    }

    /// What makes the episode again (see [`EpisodeState`]).
    pub(super) fn state<'py>(&self, py: Python<'py>) -> EpisodeState<'py> {
        let bytes: Vec<u8> =
            self.speeds.iter().flat_map(|&(l, r)| [l.to_le_bytes(), r.to_le_bytes()]).flatten().collect();
        (start_index(self.start), self.seed, PyBytes::new(py, &bytes))
    }

    /// The episode of a [`Tracked::state`], replayed.
    pub(super) fn replay(
        shared: &Arc<Shared>,
        config: &SimConfig,
        (start, seed, speeds): (Option<usize>, u64, Vec<u8>),
    ) -> PyResult<Self> {
        if speeds.len() % 8 != 0 {
            return Err(value_error(format!("an episode's speeds are pairs of float32, not {} bytes", speeds.len())));
        }
        let floats: Vec<f32> = speeds.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        let mut episode = Self::new(shared, config, start.map_or(StartChoice::Random, StartChoice::Index), seed)?;
        for pair in floats.chunks_exact(2) {
            episode.step(pair[0], pair[1]);
        }
        Ok(episode)
    }
}

fn new_episode(shared: &Arc<Shared>, config: &SimConfig, start: StartChoice, seed: u64) -> PyResult<Episode> {
    Episode::try_new(Arc::clone(shared), |s| {
        SimRobot::new(&s.world, &s.scene, s.ir.as_ref(), config.clone(), start, seed)
    })
    .map_err(|e| value_error(e.to_string()))
}
