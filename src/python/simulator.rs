//! `yaks.Simulator`: one simulated Khepera stepped from Python, through the library's own
//! episode machinery ([`SimRobot`], [`control_step`]), so its numbers are the CLI's.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PySlice;
use self_cell::self_cell;

use super::world::PyWorld;
use super::{RobotArgs, RobotKeyword, experiment, value_error, whole, whole_opt};
use crate::controller::{Controller, control_step};
use crate::evolve::fitness::Experiment;
use crate::render::raster::{RobotMark, world_image};
use crate::robot::{Proximity, check_speeds, normalise};
use crate::sim::rays::RayCaster;
use crate::sim::sensor::SensorModel;
use crate::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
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
    pub(super) struct Episode {
        owner: Arc<Shared>,
        #[covariant]
        dependent: Robot,
    }
);

/// A controller that asks for the same speeds whatever it senses: the speeds given to
/// `step`, sent through [`control_step`] exactly as a network's would be.
pub(super) struct Fixed(pub(super) f32, pub(super) f32);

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
#[pyclass(module = "yaks")]
pub struct Simulator {
    shared: Arc<Shared>,
    config: SimConfig,
    start: StartChoice,
    seed: u64,
    episode: Episode,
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
        world: &PyWorld,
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
        let experiment = self::experiment(experiment, &world.world)?;
        let reach_mm = Body::new(hardware.config.model).scene_reach_mm(&*hardware.ir);
        let scene = world.scene(reach_mm);
        let shared = Arc::new(Shared { world: Arc::clone(&world.world), scene, ir: hardware.ir });
        let config = SimConfig { relocate_zones: experiment == Experiment::Maze, ..hardware.config };
        let start = start_choice(start)?;
        let seed = whole("seed", seed)?;
        let episode = new_episode(&shared, &config, start, seed)?;
        Ok(Self { shared, config, start, seed, episode })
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
        self.episode = new_episode(&self.shared, &self.config, start, seed)?;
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
        let hit = self.episode.with_dependent_mut(|_, robot| {
            let Ok(s) = control_step(robot, &mut Fixed(left, right));
            s.outcome.hit
        });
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
        let p = self.episode.borrow_dependent().pose();
        (p.x_mm, p.y_mm, p.heading_rad.to_degrees())
    }

    /// Zone visits so far, all zones together.
    #[getter]
    fn zone_visits(&self) -> u32 {
        self.episode.borrow_dependent().zones().total_visits()
    }

    /// The zones entered in the last step, as (zone index in world order, x_mm, y_mm of its
    /// centre when entered): a relocated zone moves away at once, so this is where it was
    /// visited (the trajectory CSV's `zone_entries` column).
    #[getter]
    fn zones_entered(&self) -> Vec<(usize, f64, f64)> {
        let zones = self.episode.borrow_dependent().zones();
        zones.entered(0).iter().map(|e| (e.zone, e.center.x_mm, e.center.y_mm)).collect()
    }

    /// Steps taken since the reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.episode.borrow_dependent().steps()
    }

    /// The world start the episode began at (None: a random free pose).
    #[getter]
    fn start_index(&self) -> Option<usize> {
        self.episode.borrow_dependent().start_index()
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
        self.episode.borrow_dependent().speed_units()
    }

    /// The world now, as an H x W x 3 uint8 RGB image (rows from the top; the top row is the
    /// arena's far edge, y = height): obstacles, the zones where they are now, the robot's
    /// body and heading (red once it has touched something this episode) and, with `rays`,
    /// its IR rays cut where they meet an obstacle. The arena's longer side is `size_px`
    /// pixels (1 to 4096). Gymnasium's `render_mode="rgb_array"` frame.
    #[pyo3(signature = (size_px=480, rays=true))]
    fn frame<'py>(&self, py: Python<'py>, size_px: u32, rays: bool) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let robot = self.episode.borrow_dependent();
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
        self.episode.borrow_dependent().proximity()
    }
}

/// The `start` keyword (a world start's index; None: at random) as the simulator's choice.
pub(super) fn start_choice(start: Option<i128>) -> PyResult<StartChoice> {
    Ok(whole_opt("start", start)?.map_or(StartChoice::Random, StartChoice::Index))
}

pub(super) fn new_episode(
    shared: &Arc<Shared>,
    config: &SimConfig,
    start: StartChoice,
    seed: u64,
) -> PyResult<Episode> {
    Episode::try_new(Arc::clone(shared), |s| {
        SimRobot::new(&s.world, &s.scene, s.ir.as_ref(), config.clone(), start, seed)
    })
    .map_err(|e| value_error(e.to_string()))
}
