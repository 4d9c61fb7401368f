//! The flags of the simulated robot, shared by every command that simulates (`sim`, `run`,
//! `evolve`, `fake-khepera`), so that they mean the same everywhere: `--robot`,
//! `--motor-noise`, `--ir`, `--wall-table`, `--cylinder-table`, and for one episode `--start`
//! and `--seed`; and, for the commands that run a controller in the simulator (not
//! `fake-khepera`, which is a robot and takes any speed up to the real ±127), `--max-speed`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::Failure;
use yaks::robot::MAX_SPEED_LIMIT;
use yaks::sim::sensor::{GeometricIr, SampledIr, SensorModel};
use yaks::sim::{Model, SimConfig, StartChoice};

/// Where an episode starts and the seed of its random choices: the same flags, with the
/// same meaning, on `sim`, `run` and `fake-khepera` (so that `drive` against the fake
/// reproduces a `run`).
#[derive(Debug, Args, Clone)]
pub struct EpisodeFlags {
    /// Start at the world's start K (0-based, file order); default: one at random, chosen by --seed.
    #[arg(long, value_name = "K")]
    pub start: Option<usize>,
    /// Seed of every random choice of the episode: the start, sensor and motor noise, zone moves.
    #[arg(long, default_value_t = 1)]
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
    /// Full speed, pulse units (what a network's 0.5 becomes; 1 unit = 8.33 mm/s).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(1..=i64::from(MAX_SPEED_LIMIT)))]
    pub max_speed: i32,
}

/// The simulated robot: which Khepera, its motors and sensors.
#[derive(Debug, Args, Clone)]
pub struct HardwareFlags {
    /// Which Khepera: its body and, with `--ir geometric`, its sensors' calibration.
    #[arg(long, value_enum, default_value_t = RobotKind::Khepera2)]
    pub robot: RobotKind,
    /// Motor noise: each wheel's speed is scaled by 1 + u, u uniform in ±FRACTION, every step.
    #[arg(long, default_value_t = 0.05, value_name = "FRACTION")]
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
    /// Which Khepera.
    pub fn model(&self) -> Model {
        self.hardware.model()
    }

    /// The simulator settings these flags give.
    pub fn sim_config(&self, relocate_zones: bool) -> Result<SimConfig, Failure> {
        self.hardware.sim_config(self.max_speed, relocate_zones)
    }

    /// The IR model these flags give, for this robot.
    pub fn ir_model(&self) -> Result<Box<dyn SensorModel>, Failure> {
        self.hardware.ir_model()
    }
}

impl HardwareFlags {
    /// Which Khepera.
    pub fn model(&self) -> Model {
        self.robot.into()
    }

    /// The simulator settings these flags give, with full speed `max_speed` units.
    pub fn sim_config(&self, max_speed: i32, relocate_zones: bool) -> Result<SimConfig, Failure> {
        if !(0.0..1.0).contains(&self.motor_noise) {
            return Err(Failure::Input(format!("error: --motor-noise must be in [0, 1), not {}", self.motor_noise)));
        }
        Ok(SimConfig { model: self.model(), max_speed, motor_noise: self.motor_noise, relocate_zones })
    }

    /// The IR model these flags give, for this robot.
    pub fn ir_model(&self) -> Result<Box<dyn SensorModel>, Failure> {
        self.ir.model(self.model())
    }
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

impl IrArgs {
    /// The model the flags name for `robot`; a table that cannot be read is bad input.
    pub fn model(&self, robot: Model) -> Result<Box<dyn SensorModel>, Failure> {
        match (self.ir, &self.wall_table, &self.cylinder_table) {
            (IrKind::Sampled, Some(wall), Some(cylinder)) => {
                let m = SampledIr::load(wall, cylinder).map_err(|e| Failure::Input(format!("error: {e}")))?;
                Ok(Box::new(m))
            }
            (IrKind::Sampled, _, _) => {
                Err(Failure::Input("error: --ir sampled needs --wall-table FILE and --cylinder-table FILE".into()))
            }
            (IrKind::Geometric, _, _) => Ok(Box::new(GeometricIr::for_model(robot))),
        }
    }
}
