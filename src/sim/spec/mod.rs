//! One description of a Khepera, [`RobotSpec`]: its body, its IR model and the noise on it,
//! its own sensor units (gain and floor of each sensor), its motors (noise, unequal wheels,
//! lag) and the controller's full speed. Every front end builds the simulated robot from it,
//! the fake robot plays it, and `calibrate` measures one on a real robot; it is written and
//! read as a robot file ([`RobotSpec::to_text`], [`RobotSpec::from_text`], see [`mod@file`]).

pub mod file;

use std::path::PathBuf;

use super::motors::{Motors, Variation};
use super::sensor::{GeometricIr, IrCurve, IrNoise, SampleError, SampledIr, SensorModel, SensorUnits};
use super::{Model, SimConfig};
use crate::robot::{DEFAULT_MAX_SPEED, IR_COUNT, MaxSpeedError, check_max_speed};

pub use file::RobotFileError;

/// The default motor noise of a simulated robot: each wheel's speed × (1 ± 5 %) every step.
pub const DEFAULT_MOTOR_NOISE: f64 = 0.05;

/// Which IR proximity model a robot's sensors follow.
#[derive(Debug, Clone, PartialEq)]
pub enum IrSpec {
    /// Rays over each sensor's cone with this response curve ([`GeometricIr`]).
    Geometric(IrCurve),
    /// Look-up in real-robot tables ([`SampledIr`]): the wall table's and the cylinder
    /// table's files.
    Sampled {
        /// The wall table (Evorobot `.sample` format).
        wall_table: PathBuf,
        /// The cylinder table.
        cylinder_table: PathBuf,
    },
}

impl IrSpec {
    /// The model's name as flags, Python keywords and robot files (and so run configs, in
    /// their `robot.ir` line) spell it: `geometric` or `sampled`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Geometric(_) => "geometric",
            Self::Sampled { .. } => "sampled",
        }
    }
}

/// A Khepera as the simulator, the fake robot and the driver see it (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Which Khepera: its body (size, wheel base, sensor layout).
    pub model: Model,
    /// The IR model.
    pub ir: IrSpec,
    /// Noise on every proximity reading.
    pub ir_noise: IrNoise,
    /// Each sensor's gain and floor.
    pub sensors: SensorUnits,
    /// Motor noise: each wheel's speed × (1 + u), u uniform in ±this, every step.
    pub motor_noise: f64,
    /// Wheel gains and the motors' time constant.
    pub motors: Motors,
    /// Full speed, pulse units: what a controller's 0.5 becomes (1..=127).
    pub max_speed: i32,
}

/// Why a robot description cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// Full speed outside 1..=[`MAX_SPEED_LIMIT`](crate::robot::MAX_SPEED_LIMIT).
    #[error(transparent)]
    MaxSpeed(#[from] MaxSpeedError),
    /// Motor noise outside [0, 1).
    #[error("motor noise must be in [0, 1), not {0}")]
    MotorNoise(f64),
    /// A sensor gain that is not a positive number.
    #[error("sensor {sensor}'s gain must be a positive number, not {gain}")]
    SensorGain {
        /// The sensor, Khepera order.
        sensor: usize,
        /// Its gain.
        gain: f32,
    },
    /// A sensor noise scale that is not a number from 0 to 10.
    #[error("sensor {sensor}'s noise scale must be a number from 0 to 10, not {noise}")]
    SensorNoise {
        /// The sensor, Khepera order.
        sensor: usize,
        /// Its noise scale.
        noise: f32,
    },
    /// A sensor offset outside ±1023.
    #[error("sensor {sensor}'s offset must be within ±1023 raw, not {offset}")]
    SensorOffset {
        /// The sensor, Khepera order.
        sensor: usize,
        /// Its offset.
        offset: f32,
    },
    /// A wheel gain outside (0, 2].
    #[error("wheel gains must be in (0, 2], not {0}")]
    WheelGain(f64),
    /// A time constant outside [0, 1] s.
    #[error("the motors' time constant must be 0 to 1 s, not {0}")]
    TimeConstant(f64),
    /// Noise that is not finite, or a multiplicative part outside [0, 1].
    #[error("IR noise must be finite, its relative part 0 to 1 and its additive range low to high")]
    IrNoise,
    /// A response curve that is not finite or positive where it must be.
    #[error("the IR curve's gain, range (> 1 mm) and cone must be positive and every value finite")]
    Curve,
}

impl RobotSpec {
    /// The paper's Khepera II as `yaks-rs` simulates it without flags: the geometric model
    /// fitted to the RoadNarrows calibration less its floor, the calibrated noise, ideal
    /// sensor units, motor noise 5 %, ideal motors, full speed 10.
    pub fn khepera2() -> Self {
        Self::for_model(Model::KheperaII)
    }

    /// The Khepera I, as [`RobotSpec::khepera2`] is the Khepera II.
    pub fn khepera1() -> Self {
        Self::for_model(Model::KheperaI)
    }

    /// The ideal robot of `model` (see [`RobotSpec::khepera2`]).
    pub fn for_model(model: Model) -> Self {
        Self {
            model,
            ir: IrSpec::Geometric(IrCurve::for_model(model)),
            ir_noise: IrNoise::CALIBRATED,
            sensors: SensorUnits::IDEAL,
            motor_noise: DEFAULT_MOTOR_NOISE,
            motors: Motors::IDEAL,
            max_speed: DEFAULT_MAX_SPEED,
        }
    }

    /// This robot with the sampled IR model of the tables `wall_table` and `cylinder_table`,
    /// noise off (the tables hold real readings, noise included): what `--ir sampled`, the
    /// Python keyword `ir="sampled"` and an older run config's `ir = sampled` each mean.
    pub fn with_sampled_ir(self, wall_table: PathBuf, cylinder_table: PathBuf) -> Self {
        Self { ir: IrSpec::Sampled { wall_table, cylinder_table }, ir_noise: IrNoise::NONE, ..self }
    }

    /// This robot with its table paths (if any) absolute, so that they name the same files
    /// from any directory (a path that cannot be made absolute is kept as it is).
    pub fn with_absolute_tables(mut self) -> Self {
        if let IrSpec::Sampled { wall_table, cylinder_table } = &mut self.ir {
            for p in [wall_table, cylinder_table] {
                *p = std::path::absolute(&*p).unwrap_or_else(|_| p.clone());
            }
        }
        self
    }

    /// Whether every value is one a robot can have.
    ///
    /// # Errors
    /// The first value that is not.
    pub fn validate(&self) -> Result<(), SpecError> {
        check_max_speed(self.max_speed)?;
        validate_motor_noise(self.motor_noise)?;
        for s in 0..IR_COUNT {
            let (gain, offset) = (self.sensors.gain[s], self.sensors.offset_raw[s]);
            if !(gain.is_finite() && gain > 0.0) {
                return Err(SpecError::SensorGain { sensor: s, gain });
            }
            if !(offset.is_finite() && offset.abs() <= 1023.0) {
                return Err(SpecError::SensorOffset { sensor: s, offset });
            }
            let noise = self.sensors.noise[s];
            if !(noise.is_finite() && (0.0..=10.0).contains(&noise)) {
                return Err(SpecError::SensorNoise { sensor: s, noise });
            }
        }
        if let Some(&g) = self.motors.gain.iter().find(|g| !(g.is_finite() && **g > 0.0 && **g <= 2.0)) {
            return Err(SpecError::WheelGain(g));
        }
        let tau = self.motors.time_constant_s;
        if !(tau.is_finite() && (0.0..=1.0).contains(&tau)) {
            return Err(SpecError::TimeConstant(tau));
        }
        let n = &self.ir_noise;
        if !(n.relative.is_finite()
            && (0.0..=1.0).contains(&n.relative)
            && n.additive_min_raw.is_finite()
            && n.additive_max_raw.is_finite()
            && n.additive_min_raw <= n.additive_max_raw)
        {
            return Err(SpecError::IrNoise);
        }
        if let IrSpec::Geometric(c) = &self.ir {
            let finite = [c.cone_half_angle_deg, c.weight_sigma_deg, c.gain_raw_mm2, c.threshold_raw, c.range_mm]
                .iter()
                .chain([&c.offset_mm])
                .all(|v| v.is_finite());
            if !finite
                || c.gain_raw_mm2 <= 0.0
                || c.range_mm <= 1.0
                || c.cone_half_angle_deg < 0.0
                || c.weight_sigma_deg < 0.0
                || c.offset_mm < 0.0
            {
                return Err(SpecError::Curve);
            }
        }
        Ok(())
    }

    /// The IR model this robot's sensors follow, built once and shared by every episode
    /// (the sampled model reads its two tables).
    ///
    /// # Errors
    /// A table that cannot be read.
    pub fn sensor_model(&self) -> Result<Box<dyn SensorModel>, SampleError> {
        Ok(match &self.ir {
            IrSpec::Geometric(curve) => Box::new(GeometricIr::new(*curve, self.ir_noise)),
            IrSpec::Sampled { wall_table, cylinder_table } => {
                let mut m = SampledIr::load(wall_table, cylinder_table)?;
                m.noise = self.ir_noise;
                Box::new(m)
            }
        })
    }

    /// The simulator's settings for this robot, with `variation` drawn each episode.
    pub fn sim_config(&self, relocate_zones: bool, variation: Variation) -> SimConfig {
        SimConfig {
            model: self.model,
            max_speed: self.max_speed,
            motor_noise: self.motor_noise,
            relocate_zones,
            sensors: self.sensors,
            motors: self.motors,
            variation,
        }
    }
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self::khepera2()
    }
}

/// Whether `noise` is a motor noise fraction a robot can have, in [0, 1).
///
/// # Errors
/// It is not.
pub fn validate_motor_noise(noise: f64) -> Result<(), SpecError> {
    if (0.0..1.0).contains(&noise) { Ok(()) } else { Err(SpecError::MotorNoise(noise)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ideal_robots_are_what_the_simulator_always_was() {
        let k2 = RobotSpec::khepera2();
        assert_eq!(k2.validate(), Ok(()));
        let c = k2.sim_config(true, Variation::NONE);
        assert_eq!(
            c,
            SimConfig { motor_noise: 0.05, relocate_zones: true, ..SimConfig::default() },
            "only the motor noise differs from the simulator's defaults"
        );
        assert_eq!(RobotSpec::khepera1().sim_config(false, Variation::NONE).model, Model::KheperaI);
    }

    #[test]
    fn the_sampled_model_turns_the_noise_off_and_is_named_as_the_flags_name_it() {
        let k2 = RobotSpec::khepera2();
        assert_eq!(k2.ir.name(), "geometric");
        let s = k2.with_sampled_ir("w.sample".into(), "c.sample".into());
        assert_eq!(s.ir, IrSpec::Sampled { wall_table: "w.sample".into(), cylinder_table: "c.sample".into() });
        assert_eq!((s.ir.name(), s.ir_noise), ("sampled", IrNoise::NONE));
        assert_eq!(s.motor_noise, DEFAULT_MOTOR_NOISE, "the rest is the robot's");
    }

    #[test]
    fn validation_names_the_value() {
        let k2 = RobotSpec::khepera2();
        assert_eq!(RobotSpec { max_speed: 128, ..k2.clone() }.validate(), Err(SpecError::MaxSpeed(MaxSpeedError(128))));
        let mut s = k2.clone();
        s.sensors.gain[3] = 0.0;
        assert_eq!(s.validate(), Err(SpecError::SensorGain { sensor: 3, gain: 0.0 }));
        let mut s = k2.clone();
        s.motors.gain[1] = f64::NAN;
        assert!(matches!(s.validate(), Err(SpecError::WheelGain(_))));
        let mut s = k2.clone();
        s.motors.time_constant_s = -0.1;
        assert_eq!(s.validate(), Err(SpecError::TimeConstant(-0.1)));
        assert_eq!(RobotSpec { motor_noise: 1.0, ..k2 }.validate(), Err(SpecError::MotorNoise(1.0)));
    }
}
