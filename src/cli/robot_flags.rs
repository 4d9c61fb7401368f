//! The flags of the simulated robot, shared by every command that simulates (`sim`, `run`,
//! `evolve`, `analyze`, `fake-khepera`, `serve`), so that they mean the same everywhere:
//! `--robot-file`, or `--robot`, `--motor-noise`, `--ir`, `--wall-table`, `--cylinder-table`;
//! for one episode `--start` and `--seed`; and, for the commands that run a controller in
//! the simulator (not `fake-khepera`, which is a robot and takes any speed up to the real
//! ±127), `--max-speed`. Every one of them becomes one [`RobotSpec`].

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};

use super::Failure;
use yaks::robot::check_max_speed;
use yaks::sim::sensor::SensorModel;
use yaks::sim::spec::validate_motor_noise;
use yaks::sim::{Model, RobotSpec, StartChoice};
use yaks::world::limits::robot_lamp_with;
use yaks::world::{RobotLamp, World};

/// Where an episode starts and the seed of its random choices: the same flags, with the
/// same meaning, on `sim`, `run` and `fake-khepera` (so that `drive` against the fake
/// reproduces a `run`).
#[derive(Debug, Args, Clone)]
pub struct EpisodeFlags {
    /// Start at the world's start K (0-based, file order); default: one at random, chosen by --seed.
    #[arg(long, value_name = "K", value_parser = yaks::whole::parse_whole::<usize>)]
    pub start: Option<usize>,
    /// Seed of every random choice of the episode: the start, sensor and motor noise, zone moves.
    #[arg(long, default_value_t = 1, value_parser = yaks::whole::parse_whole::<u64>)]
    pub seed: u64,
}

impl EpisodeFlags {
    /// The start the flags choose.
    pub fn start_choice(&self) -> StartChoice {
        self.start.map_or(StartChoice::Random, StartChoice::Index)
    }
}

/// The simulated robot driven by a controller: the robot, and the controller's full speed.
#[derive(Debug, Args, Clone)]
pub struct RobotFlags {
    /// The robot.
    #[command(flatten)]
    pub hardware: HardwareFlags,
    /// Full speed, pulse units (what a network's 0.5 becomes; 1 unit = 8.33 mm/s) [default:
    /// the robot file's, else 10].
    #[arg(long, value_parser = parse_max_speed)]
    pub max_speed: Option<i32>,
}

/// The simulated robot: which Khepera, its motors and sensors.
#[derive(Debug, Args, Clone)]
pub struct HardwareFlags {
    /// The robot described by a robot file (body, IR model, each sensor's gain and floor,
    /// motors): a shipped one (worlds/khepera2.robot) or one `yaks-rs calibrate` measured.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["robot", "motor_noise", "ir", "wall_table", "cylinder_table"])]
    pub robot_file: Option<PathBuf>,
    /// Which Khepera: its body and, with `--ir geometric`, its sensors' calibration.
    #[arg(long, value_enum, default_value_t = RobotKind::Khepera2)]
    pub robot: RobotKind,
    /// Motor noise: each wheel's speed is scaled by 1 + u, u uniform in ±FRACTION, every step.
    #[arg(long, default_value_t = yaks::sim::spec::DEFAULT_MOTOR_NOISE, value_name = "FRACTION")]
    pub motor_noise: f64,
    /// The IR model.
    #[command(flatten)]
    pub ir: IrArgs,
}

/// The Kheperas, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RobotKind {
    /// Khepera II, 70 mm, IR range about 5 cm (the paper's robot).
    Khepera2,
    /// Khepera I, 55 mm, IR range about 3 cm (the robot of the Evorobot tables).
    Khepera1,
}

impl From<RobotKind> for Model {
    fn from(r: RobotKind) -> Self {
        match r {
            RobotKind::Khepera2 => Model::KheperaII,
            RobotKind::Khepera1 => Model::KheperaI,
        }
    }
}

impl RobotFlags {
    /// The robot these flags describe, with full speed from `--max-speed` if given.
    pub fn spec(&self) -> Result<RobotSpec, Failure> {
        let mut spec = self.hardware.spec()?;
        if let Some(m) = self.max_speed {
            spec.max_speed = m;
        }
        Ok(spec)
    }
}

impl HardwareFlags {
    /// The robot these flags describe: the robot file's, or the flags' ideal Khepera.
    pub fn spec(&self) -> Result<RobotSpec, Failure> {
        if let Some(path) = &self.robot_file {
            return read_robot_file(path);
        }
        validate_motor_noise(self.motor_noise).map_err(|e| Failure::Input(format!("--motor-noise: {e}")))?;
        let spec = RobotSpec { motor_noise: self.motor_noise, ..RobotSpec::for_model(self.robot.into()) };
        if self.ir.ir == IrKind::Geometric {
            return Ok(spec);
        }
        match (&self.ir.wall_table, &self.ir.cylinder_table) {
            (Some(wall), Some(cylinder)) => Ok(spec.with_sampled_ir(wall.clone(), cylinder.clone())),
            _ => Err(Failure::Input("--ir sampled needs --wall-table FILE and --cylinder-table FILE".into())),
        }
    }
}

/// The IR model of `spec`; a table that cannot be read is bad input.
pub fn sensor_model(spec: &RobotSpec) -> Result<Box<dyn SensorModel>, Failure> {
    spec.sensor_model().map_err(|e| Failure::Input(e.to_string()))
}

/// Read a robot file; an error names the file, the line and the column.
pub fn read_robot_file(path: &Path) -> Result<RobotSpec, Failure> {
    RobotSpec::load(path).map_err(|e| Failure::Input(e.to_string()))
}

/// `--max-speed`'s value: a full speed the robot can have ([`check_max_speed`]).
pub fn parse_max_speed(text: &str) -> Result<i32, String> {
    let speed = text.parse::<i32>().map_err(|e| e.to_string())?;
    check_max_speed(speed).map_err(|e| e.to_string())
}

/// Which IR proximity model the simulated robot uses.
#[derive(Debug, Args, Clone)]
pub struct IrArgs {
    /// IR proximity model: rays fitted to the robot's real readings, or the real-robot tables.
    #[arg(long, value_enum, default_value_t = IrKind::Geometric)]
    pub ir: IrKind,
    /// With `--ir sampled`: the wall table (Evorobot `.sample` format, e.g. khepera-wall.sample).
    #[arg(long, value_name = "FILE", required_if_eq("ir", "sampled"))]
    pub wall_table: Option<PathBuf>,
    /// With `--ir sampled`: the cylinder table (e.g. khepera-cylinder.sample).
    #[arg(long, value_name = "FILE", required_if_eq("ir", "sampled"))]
    pub cylinder_table: Option<PathBuf>,
}

/// The IR models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IrKind {
    /// Several rays per sensor over its emission cone, response fitted to the real robot.
    Geometric,
    /// Look-up in real-robot tables (8 sensors x 180 orientations x 20 distances).
    Sampled,
}

/// The lamp every robot carries, on the commands that put several robots in a world
/// (`sim`, `run`, `evolve`, `analyze`, `serve`): it replaces the world file's `robot-lamp`.
#[derive(Debug, Args, Clone, Default)]
pub struct LampFlags {
    /// Every robot carries a lamp of this intensity (1 = a standard lamp) on top of its
    /// centre, which the other robots' ambient sensors see unless a wall or a robot's body
    /// is in the way [default: the world file's `robot-lamp`, else none].
    #[arg(long, value_name = "INTENSITY")]
    pub robot_lamp: Option<f64>,
    /// How far the robots' lamps light an ambient sensor, mm [default: the world file's,
    /// else 250, Khepera Simulator 2.0's reach].
    #[arg(long, value_name = "MM")]
    pub robot_lamp_range: Option<f64>,
}

impl LampFlags {
    /// The lamp the flags give, with what they leave unsaid taken from `world`'s; `None`
    /// when they give none.
    pub fn lamp(&self, world: &World) -> Result<Option<RobotLamp>, Failure> {
        robot_lamp_with(world, self.robot_lamp, self.robot_lamp_range)
            .map_err(|e| Failure::Input(format!("--robot-lamp: {e}")))
    }

    /// `world` with the flags' lamp, if they give one.
    pub fn apply(&self, world: &mut World) -> Result<(), Failure> {
        if let Some(lamp) = self.lamp(world)? {
            world.robot_lamp = Some(lamp);
        }
        Ok(())
    }
}
