//! The simulated Khepera behind the [`Robot`] trait.

use std::convert::Infallible;

use rand::RngExt;

use super::collision::is_free;
use super::motors::{Motors, Variation};
use super::robot_core::RobotCore;
use super::sensor::{Lamps, SensorModel, SensorUnits};
use super::zones::Zones;
use super::{Body, Model, Pose, Scene, SimRng};
use crate::robot::{DEFAULT_MAX_SPEED, ProximityRaw, Robot, STEP_S, StepOutcome, clamp_max_speed};
use crate::world::World;

/// How the simulated robot is set up; the defaults are the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Which Khepera.
    pub model: Model,
    /// Full speed in pulse units (1..=127).
    pub max_speed: i32,
    /// Motor noise: each wheel's speed is scaled by 1 + u, u uniform in ±this, every step.
    pub motor_noise: f64,
    /// Move a zone to a random free place when it is visited (the maze experiment).
    pub relocate_zones: bool,
    /// The robot's own sensor units ([`SensorUnits::IDEAL`]: the model's sensors).
    pub sensors: SensorUnits,
    /// The robot's motors ([`Motors::IDEAL`]: equal wheels, no lag).
    pub motors: Motors,
    /// How far each episode's robot strays from `sensors` and `motors`.
    pub variation: Variation,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            model: Model::KheperaII,
            max_speed: DEFAULT_MAX_SPEED,
            motor_noise: 0.0,
            relocate_zones: false,
            sensors: SensorUnits::IDEAL,
            motors: Motors::IDEAL,
            variation: Variation::NONE,
        }
    }
}

/// Where an episode starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartChoice {
    /// One of the world's starts at random (a random free pose if it has none).
    Random,
    /// The world's start number K (0-based, file order).
    Index(usize),
}

/// How many starts there are and their valid indices, for messages: "6 starts, numbered 0 to
/// 5", "1 start, numbered 0", "no starts".
pub fn starts_numbered(count: usize) -> String {
    match count {
        0 => "no starts".into(),
        1 => "1 start, numbered 0".into(),
        n => format!("{n} starts, numbered 0 to {}", n - 1),
    }
}

/// Why an episode cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StartError {
    /// `--start K` beyond the world's starts.
    #[error("start {index} does not exist: the world has {}", starts_numbered(*.count))]
    NoSuchStart {
        /// The index asked for.
        index: usize,
        /// How many starts the world has.
        count: usize,
    },
    /// No free place for the body was found in a world without starts.
    #[error("no free place for the robot was found: the world has no starts and is too full")]
    NoFreePlace,
    /// No placement of a team reached the world's `scatter` radius.
    #[error(
        "no placement of the team spread to a group radius of {radius_mm} mm was found: the world's `scatter` is too large for its free space"
    )]
    NoScatter {
        /// The world's scatter radius, mm.
        radius_mm: f64,
    },
    /// The chosen start overlaps an obstacle for this body (a Khepera I world used with a Khepera II).
    #[error("start {0} is too close to an obstacle for this robot's body")]
    Blocked(usize),
}

/// A simulated Khepera in a world: an episode's whole state. An episode is a pure function
/// of (world, sensor model, config, controller, seed, start).
#[derive(Debug)]
pub struct SimRobot<'a> {
    scene: &'a Scene,
    world: &'a World,
    ir: &'a dyn SensorModel,
    body: Body,
    config: SimConfig,
    core: RobotCore,
    zones: Zones,
}

/// Most tries at a random free pose.
const POSE_TRIES: u32 = 100_000;

impl<'a> SimRobot<'a> {
    /// Put a robot in `world` (whose scene is `scene`) at the chosen start. `seed` fixes every
    /// random choice of the episode: the start, sensor noise, motor noise, zone moves.
    pub fn new(
        world: &'a World,
        scene: &'a Scene,
        ir: &'a dyn SensorModel,
        config: SimConfig,
        start: StartChoice,
        seed: u64,
    ) -> Result<Self, StartError> {
        let body = Body::new(config.model);
        let mut core = RobotCore::new(seed, &config, scene, |rng| start_pose(world, scene, &body, start, rng))?;
        let zones = Zones::new(&world.zones, config.relocate_zones, &[core.centre], body.radius_mm());
        core.sense(ir, scene, &[], &body);
        let config = SimConfig { max_speed: clamp_max_speed(config.max_speed), ..config };
        Ok(Self { scene, world, ir, body, config, core, zones })
    }

    /// The readings of the step, raw: what [`Robot::proximity_raw`] returns, without `&mut`.
    pub fn proximity(&self) -> ProximityRaw {
        self.core.proximity
    }

    /// The world start the episode began at (`None`: a random free pose).
    pub fn start_index(&self) -> Option<usize> {
        self.core.start_index
    }

    /// The robot's pose now.
    pub fn pose(&self) -> Pose {
        self.core.pose
    }

    /// The wheel speeds set, pulse units (left, right).
    pub fn speed_units(&self) -> (i32, i32) {
        self.core.speed_units
    }

    /// The body.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The zones with their visit counts (and current places).
    pub fn zones(&self) -> &Zones {
        &self.zones
    }

    /// Distance the centre has travelled, mm.
    pub fn distance_mm(&self) -> f64 {
        self.core.distance_mm
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.core.steps
    }

    /// Steps that ended in contact.
    pub fn hits(&self) -> u64 {
        self.core.hits
    }

    /// What the wheels have turned since the start, encoder pulses (left, right): what the
    /// robot's position counters count (the motors' gain and lag, not the slip).
    pub fn wheel_travel_pulses(&self) -> (f64, f64) {
        self.core.travel_pulses
    }

    /// This episode's sensor units and motors (the config's, varied for the episode).
    pub fn hardware(&self) -> (SensorUnits, Motors) {
        (self.core.units, self.core.motors)
    }

    /// Drive the wheels as set for `dt_s` seconds (the simulator's step is [`STEP_S`]; a
    /// real-time fake robot advances by the wall time between commands, in pieces of at
    /// most a step): motor noise drawn once for the piece, the motion and its contacts as in
    /// a step, zones visited. Whether the motion ended in contact.
    ///
    /// Neither senses nor counts a step: [`Robot::step`] is this for [`STEP_S`], then a
    /// step counted and the sensors read.
    pub fn advance_s(&mut self, dt_s: f64) -> bool {
        let core = &mut self.core;
        let wheels = core.wheels_mm_s(self.config.motor_noise, dt_s);
        let (to, hit) = core.motion(self.scene, &[], wheels, &self.body, dt_s);
        core.arrive(to);
        self.zones.update(0, core.centre, self.scene, &mut core.rng);
        hit
    }

    /// A proximity reading taken now, at the current pose, with noise of its own: every
    /// call draws fresh noise, from a stream separate from the episode's, so the steps
    /// (and [`Robot::proximity_raw`], the reading of the step) are the same whether or not
    /// anybody reads, and the n-th reading's noise depends on the seed and n only.
    pub fn read_proximity_raw(&mut self) -> ProximityRaw {
        self.core.read_proximity(self.ir, self.scene, &[], &self.body)
    }
}

pub(super) fn start_pose(
    world: &World,
    scene: &Scene,
    body: &Body,
    start: StartChoice,
    rng: &mut SimRng,
) -> Result<(Pose, Option<usize>), StartError> {
    let count = world.starts.len();
    let index = match start {
        StartChoice::Index(index) if index >= count => return Err(StartError::NoSuchStart { index, count }),
        StartChoice::Index(index) => Some(index),
        StartChoice::Random if count > 0 => Some(rng.random_range(0..count)),
        StartChoice::Random => None,
    };
    if let Some(i) = index {
        let s = world.starts[i];
        let heading_rad = super::kinematics::wrap_angle(s.heading_deg.to_radians());
        let pose = Pose { x_mm: s.position.x_mm, y_mm: s.position.y_mm, heading_rad };
        return if is_free(scene, &pose, body.radius_mm()) { Ok((pose, Some(i))) } else { Err(StartError::Blocked(i)) };
    }
    let (w, h) = (world.arena.width_mm, world.arena.height_mm);
    (0..POSE_TRIES)
        .find_map(|_| {
            let pose = Pose {
                x_mm: rng.random_range(0.0..w),
                y_mm: rng.random_range(0.0..h),
                heading_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            };
            is_free(scene, &pose, body.radius_mm()).then_some((pose, None))
        })
        // Where random tries find nothing, the place `world check` found (it promises one).
        .or_else(|| {
            let p = crate::world::limits::free_place(world)?;
            let pose = Pose { x_mm: p.x_mm, y_mm: p.y_mm, heading_rad: 0.0 };
            is_free(scene, &pose, body.radius_mm()).then_some((pose, None))
        })
        .ok_or(StartError::NoFreePlace)
}

impl Robot for SimRobot<'_> {
    type Error = Infallible;

    fn proximity_raw(&mut self) -> Result<ProximityRaw, Infallible> {
        Ok(self.core.proximity)
    }

    fn ambient_raw(&mut self) -> Result<ProximityRaw, Infallible> {
        Ok(self.core.ambient(self.scene, &Lamps::lone(&self.world.lights), &self.body))
    }

    fn set_speed_units(&mut self, left: i32, right: i32) -> Result<(), Infallible> {
        self.core.set_speed_units(left, right, self.config.max_speed);
        Ok(())
    }

    fn max_speed(&self) -> i32 {
        self.config.max_speed
    }

    fn step(&mut self) -> Result<StepOutcome, Infallible> {
        let hit = self.advance_s(STEP_S);
        self.core.count_step(hit);
        self.core.sense(self.ir, self.scene, &[], &self.body);
        Ok(StepOutcome { hit })
    }
}
