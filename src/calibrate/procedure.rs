//! The guided procedure on the robot: what it does, step by step, and what it records.
//!
//! Each step sends one speed command (`D`), waits for the end of the 100 ms step, then reads
//! the eight proximity sensors (`N`) and the two position counters (`H`). The decisions
//! (how far to back off, when a turn is complete) are taken on the counters alone, by dead
//! reckoning, so the same plan runs in real time on a robot and step by step on a lockstep
//! fake robot, where each `D` is one simulated step. The robot is reached through a
//! [`Rig`]; this module does no I/O itself.

use std::f64::consts::TAU;

use crate::robot::{IR_RAW_MAX, ProximityRaw};
use crate::sim::kinematics::wrap_angle;

use crate::sim::kinematics::{DeadReckoning, Pose};

/// Most steps (speed commands, 100 ms each) the procedure may take: two minutes of robot time.
pub const MAX_STEPS: usize = 1200;

/// The fastest the procedure drives a wheel, pulse units (5 units ≈ 42 mm/s).
pub const MAX_SPEED: i32 = 5;

/// How far the robot backs away from where it started, mm: with the wall about 1 cm in
/// front at the start, the end is beyond the IR range (a Khepera II reads nothing from
/// 120 mm), where each sensor's floor is measured.
pub const BACK_OFF_MM: f64 = 150.0;

/// Backed off this far (mm from the start), the front sensors must have left saturation.
pub const UNSATURATED_BY_MM: f64 = 20.0;

/// At the start, the front sensors must read at least this much (raw) above the back ones,
/// which face away from the wall: the wall is seen.
pub const WALL_MARGIN_RAW: u16 = 100;

/// A wheel under a speed command must count at least this fraction of the commanded pulses
/// over the first [`STALL_STEPS`] steps of a motion, else the robot does not move.
pub const STALL_FRACTION: f64 = 0.3;

/// Steps of a motion after which [`STALL_FRACTION`] is checked.
pub const STALL_STEPS: usize = 5;

/// Sensors 2 and 3, front left and front right: the ones that face the wall at the start.
const FRONT: [usize; 2] = [2, 3];

/// Sensors 6 and 7, back right and back left: they face away from the wall at the start.
const BACK: [usize; 2] = [6, 7];

/// Pulses a wheel at speed 1 turns in a 100 ms step (1 unit = 1 pulse per 10 ms).
const PULSES_PER_UNIT_STEP: f64 = 10.0;

/// The robot as the procedure uses it: a Khepera behind the serial driver, a simulated one
/// in tests. One step is [`Rig::drive`], [`Rig::wait`], then [`Rig::sense`].
pub trait Rig {
    /// What can go wrong talking to the robot (a signal that asks to stop is one of them).
    type Error: std::error::Error + Send + Sync + 'static;

    /// The proximity readings (raw, Khepera order) and the position counters (pulses, left
    /// and right), read now.
    fn sense(&mut self) -> Result<(ProximityRaw, (i32, i32)), Self::Error>;

    /// Set the wheel speeds, pulse units (at most [`MAX_SPEED`] here).
    fn drive(&mut self, left: i32, right: i32) -> Result<(), Self::Error>;

    /// Wait for the end of the 100 ms step (a lockstep fake has taken it at the `D`).
    fn wait(&mut self) -> Result<(), Self::Error>;

    /// Seconds since the procedure began, on the robot's clock (the wall clock on a robot;
    /// 0.1 s a step on a lockstep fake).
    fn now_s(&self) -> f64;

    /// A new stage begins, `moved_mm` back from the start: for progress messages.
    fn stage(&mut self, _stage: Stage, _moved_mm: f64) {}
}

/// What the robot was doing when a sample was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Standing at the start, motors stopped (whatever ran before is stopped).
    Settle,
    /// Backing away from the wall in a straight line.
    BackOff,
    /// Driving toward the wall in a straight line (never closer than the start).
    Approach,
    /// Turning a full turn in place, so every sensor faces the wall in turn.
    Turn,
    /// Standing after a motion, so the wheels settle (the counters show the motors' lag).
    Pause,
    /// Standing beyond the IR range: each sensor's floor and noise.
    Floor,
    /// Spinning in place at full speed and stopping, beyond the IR range: wheel gains and lag.
    MotorTest,
}

impl Stage {
    /// What the robot does, for a person watching it.
    pub fn describe(self) -> &'static str {
        match self {
            Stage::Settle => "standing at the start",
            Stage::BackOff => "backing away from the wall",
            Stage::Approach => "driving back toward the wall",
            Stage::Turn => "turning a full turn in place",
            Stage::Pause => "pausing",
            Stage::Floor => "standing in open space (sensor floors)",
            Stage::MotorTest => "spinning in place (wheel gains and lag)",
        }
    }
}

/// What the robot reported after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// When it was read, seconds on the robot's clock.
    pub time_s: f64,
    /// The proximity readings, raw, Khepera order.
    pub raw: ProximityRaw,
    /// The position counters, pulses (left, right), as the robot reports them.
    pub counters: (i32, i32),
    /// What the robot was doing.
    pub stage: Stage,
}

/// A speed command sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCommand {
    /// When it was sent, seconds on the robot's clock.
    pub time_s: f64,
    /// Left wheel, pulse units.
    pub left: i32,
    /// Right wheel, pulse units.
    pub right: i32,
}

/// Everything the procedure saw and did: samples (the first taken before any command, one
/// after each step) and the speed commands, in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// One sample before the first command, then one after each step.
    pub samples: Vec<Sample>,
    /// One command a step.
    pub commands: Vec<SpeedCommand>,
}

impl Recording {
    /// Steps taken (speed commands sent).
    pub fn steps(&self) -> usize {
        self.commands.len()
    }
}

/// Why the procedure stopped before its end. Each refusal says what to do.
#[derive(Debug, thiserror::Error)]
pub enum ProcedureError<E: std::error::Error + 'static> {
    /// The front sensors do not read much more than the back ones at the start.
    #[error(
        "the robot does not see the wall: at the start its front sensors read {front:?} and its back sensors \
         {back:?} (raw), less than {WALL_MARGIN_RAW} apart; place it facing a flat white wall, about 1 cm from it, \
         with 25 cm free behind, and start again"
    )]
    NoWall {
        /// Sensors 2 and 3 at the start, raw.
        front: [u16; 2],
        /// Sensors 6 and 7 at the start, raw.
        back: [u16; 2],
    },
    /// Every sensor at the start, or the front sensors some way back, read 1023.
    #[error(
        "the sensors are saturated {when}: the front sensors read {front:?} (1023 is the ceiling); the robot may \
         be pressed against something, or the wall is too reflective (glossy paint, metal, a mirror) for a model \
         of white paper: use a flat matte white wall, place the robot about 1 cm from it, and start again"
    )]
    Saturated {
        /// Where it was seen.
        when: String,
        /// Sensors 2 and 3 then, raw.
        front: [u16; 2],
    },
    /// A wheel counted far fewer pulses than commanded.
    #[error(
        "the robot does not move: over {steps} steps its position counters changed by {counted:?} pulses \
         (left, right) for about {expected:?} commanded; check that the motors are powered (battery charged, \
         the robot's mode switch on the serial mode) and that nothing holds the wheels, then start again"
    )]
    NotMoving {
        /// Steps of the motion.
        steps: usize,
        /// Pulses counted, left and right.
        counted: (i32, i32),
        /// Pulses commanded, left and right.
        expected: (i32, i32),
    },
    /// The plan did not end within [`MAX_STEPS`].
    #[error(
        "the procedure did not end within {MAX_STEPS} steps (two minutes): the robot moves far slower than \
         commanded or slips; check the wheels and the floor, then start again"
    )]
    TooLong,
    /// The robot or the link failed, or a signal asked to stop.
    #[error(transparent)]
    Robot(E),
}

/// One item of the plan.
#[derive(Debug, Clone, Copy)]
enum Item {
    /// Stand still for `steps` steps.
    Stand { stage: Stage, steps: usize },
    /// Back away from the wall, heading held square to it, until `to_mm` from the start.
    BackOff { to_mm: f64, speed: i32 },
    /// Drive toward the wall, heading held square to it, until `to_mm` from the start.
    Approach { to_mm: f64, speed: i32 },
    /// Turn counter-clockwise in place by a full turn, wheels at ∓`speed`.
    Turn { speed: i32 },
    /// Spin in place for `steps` steps, wheels at ∓`speed` (negative: clockwise).
    Spin { steps: usize, speed: i32 },
    /// The wall is seen and not everything is saturated (on the last sample).
    CheckWall,
    /// The front sensors have left saturation (on the last sample).
    CheckUnsaturated,
}

/// Steps a pause lasts: long enough for the wheels' lag to settle (see the fit).
const PAUSE: usize = 8;

/// The plan: about 1000 steps (100 s) on a robot with ideal wheels. First a straight,
/// slow back-off to 4 cm: the front sensors over the distances where their readings change
/// fastest, before any turn has let the dead reckoning drift. Then back toward the wall,
/// with a full turn at 14, 7 and 2 mm back from the start (about 24, 17 and 12 mm from the
/// wall), slowly (a sample every 1.8°): every sensor faces the wall close up, where a gap
/// error shows most. Then away again, beyond the IR range: the floors, and the motors.
const PLAN: &[Item] = &[
    Item::Stand { stage: Stage::Settle, steps: 3 },
    Item::CheckWall,
    Item::BackOff { to_mm: UNSATURATED_BY_MM, speed: 1 },
    Item::CheckUnsaturated,
    Item::BackOff { to_mm: 40.0, speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Approach { to_mm: 14.0, speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Turn { speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Approach { to_mm: 7.0, speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Turn { speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Approach { to_mm: 2.0, speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Turn { speed: 1 },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::BackOff { to_mm: 40.0, speed: 1 },
    Item::BackOff { to_mm: BACK_OFF_MM, speed: 2 },
    Item::Stand { stage: Stage::Floor, steps: 40 },
    Item::Spin { steps: 10, speed: MAX_SPEED },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Spin { steps: 10, speed: -MAX_SPEED },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Spin { steps: 10, speed: MAX_SPEED },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
    Item::Spin { steps: 10, speed: -MAX_SPEED },
    Item::Stand { stage: Stage::Pause, steps: PAUSE },
];

/// Largest heading error the back-off lets pass before steering, radians (1°).
const HEADING_DEADBAND_RAD: f64 = 1.0_f64 * std::f64::consts::PI / 180.0;

/// Run the whole procedure on `rig` (the robot facing a wall about 1 cm away, see the
/// module documentation of [`super`]); the motors are stopped at its end. On an error the
/// motors may be running: the caller stops them.
///
/// # Errors
/// A refusal ([`ProcedureError::NoWall`], [`ProcedureError::Saturated`],
/// [`ProcedureError::NotMoving`], [`ProcedureError::TooLong`]) or the robot's own error.
pub fn run<R: Rig>(rig: &mut R, wheel_base_mm: f64) -> Result<Recording, ProcedureError<R::Error>> {
    let mut runner =
        Runner { rig, recording: Recording::default(), odometry: DeadReckoning::new(ORIGIN, wheel_base_mm, None) };
    runner.sense(Stage::Settle)?;
    let mut last = None;
    for item in PLAN {
        let stage = match item {
            Item::Stand { stage, .. } => Some(*stage),
            Item::BackOff { .. } => Some(Stage::BackOff),
            Item::Approach { .. } => Some(Stage::Approach),
            Item::Turn { .. } => Some(Stage::Turn),
            Item::Spin { .. } => Some(Stage::MotorTest),
            Item::CheckWall | Item::CheckUnsaturated => None,
        };
        if let Some(stage) = stage
            && last != Some(stage)
        {
            let moved = back_mm(&runner.odometry);
            runner.rig.stage(stage, moved);
            last = Some(stage);
        }
        runner.item(*item)?;
    }
    Ok(runner.recording)
}

struct Runner<'a, R> {
    rig: &'a mut R,
    recording: Recording,
    odometry: DeadReckoning,
}

impl<R: Rig> Runner<'_, R> {
    fn sense(&mut self, stage: Stage) -> Result<(), ProcedureError<R::Error>> {
        let (raw, counters) = self.rig.sense().map_err(ProcedureError::Robot)?;
        let time_s = self.rig.now_s();
        self.odometry.update(counters);
        self.recording.samples.push(Sample { time_s, raw, counters, stage });
        Ok(())
    }

    /// One step: the command, the wait, the sample.
    fn step(&mut self, stage: Stage, left: i32, right: i32) -> Result<(), ProcedureError<R::Error>> {
        if self.recording.commands.len() >= MAX_STEPS {
            return Err(ProcedureError::TooLong);
        }
        let (left, right) = (left.clamp(-MAX_SPEED, MAX_SPEED), right.clamp(-MAX_SPEED, MAX_SPEED));
        let time_s = self.rig.now_s();
        self.rig.drive(left, right).map_err(ProcedureError::Robot)?;
        self.recording.commands.push(SpeedCommand { time_s, left, right });
        self.rig.wait().map_err(ProcedureError::Robot)?;
        self.sense(stage)
    }

    fn last(&self) -> &Sample {
        // `run` takes a sample before any item.
        &self.recording.samples[self.recording.samples.len() - 1]
    }

    fn item(&mut self, item: Item) -> Result<(), ProcedureError<R::Error>> {
        match item {
            Item::Stand { stage, steps } => {
                for _ in 0..steps {
                    self.step(stage, 0, 0)?;
                }
            }
            Item::BackOff { to_mm, speed } => {
                let mut motion = Motion::start(self);
                while back_mm(&self.odometry) < to_mm {
                    // Backing (both wheels negative), a heading turned counter-clockwise is
                    // brought back by slowing the left wheel, and the other way round.
                    let error = wrap_angle(self.odometry.pose().heading_rad);
                    let (left, right) = if error > HEADING_DEADBAND_RAD {
                        (-(speed - 1), -speed)
                    } else if error < -HEADING_DEADBAND_RAD {
                        (-speed, -(speed - 1))
                    } else {
                        (-speed, -speed)
                    };
                    self.step(Stage::BackOff, left, right)?;
                    motion.check(self)?;
                }
            }
            Item::Approach { to_mm, speed } => {
                let mut motion = Motion::start(self);
                while back_mm(&self.odometry) > to_mm {
                    // Forward, a heading turned counter-clockwise is brought back by slowing
                    // the right wheel, and the other way round.
                    let error = wrap_angle(self.odometry.pose().heading_rad);
                    let (left, right) = if error > HEADING_DEADBAND_RAD {
                        (speed, speed - 1)
                    } else if error < -HEADING_DEADBAND_RAD {
                        (speed - 1, speed)
                    } else {
                        (speed, speed)
                    };
                    self.step(Stage::Approach, left, right)?;
                    motion.check(self)?;
                }
            }
            Item::Turn { speed } => {
                let mut motion = Motion::start(self);
                let from = self.odometry.turned_rad();
                while self.odometry.turned_rad() - from < TAU {
                    self.step(Stage::Turn, -speed, speed)?;
                    motion.check(self)?;
                }
            }
            Item::Spin { steps, speed } => {
                let mut motion = Motion::start(self);
                for _ in 0..steps {
                    self.step(Stage::MotorTest, -speed, speed)?;
                    motion.check(self)?;
                }
            }
            Item::CheckWall => {
                let raw = self.last().raw;
                if raw.iter().all(|&r| r >= IR_RAW_MAX) {
                    return Err(ProcedureError::Saturated {
                        when: "at the start, every one of them".into(),
                        front: FRONT.map(|s| raw[s]),
                    });
                }
                let front = FRONT.map(|s| raw[s]);
                let back = BACK.map(|s| raw[s]);
                let least_front = front.iter().copied().min().unwrap_or(0);
                let most_back = back.iter().copied().max().unwrap_or(0);
                if least_front < most_back.saturating_add(WALL_MARGIN_RAW) {
                    return Err(ProcedureError::NoWall { front, back });
                }
            }
            Item::CheckUnsaturated => {
                let raw = self.last().raw;
                let front = FRONT.map(|s| raw[s]);
                if front.iter().any(|&r| r >= IR_RAW_MAX) {
                    return Err(ProcedureError::Saturated {
                        when: format!("{:.0} mm back from the start", back_mm(&self.odometry)),
                        front,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The stall watch of one motion: the counters and the commanded pulses since it began.
struct Motion {
    /// The counters when it began.
    from: (i32, i32),
    /// The sample count when it began.
    first: usize,
    /// Whether the check was made.
    done: bool,
}

impl Motion {
    fn start<R: Rig>(runner: &Runner<'_, R>) -> Self {
        Self { from: runner.last().counters, first: runner.recording.commands.len(), done: false }
    }

    /// After [`STALL_STEPS`] steps, each wheel must have counted [`STALL_FRACTION`] of what
    /// was commanded.
    fn check<R: Rig>(&mut self, runner: &Runner<'_, R>) -> Result<(), ProcedureError<R::Error>> {
        let commands = &runner.recording.commands[self.first..];
        if self.done || commands.len() < STALL_STEPS {
            return Ok(());
        }
        self.done = true;
        let now = runner.last().counters;
        let counted = (now.0.wrapping_sub(self.from.0), now.1.wrapping_sub(self.from.1));
        let pulses = |speed: fn(&SpeedCommand) -> i32| -> i32 {
            (commands.iter().map(|c| f64::from(speed(c).abs())).sum::<f64>() * PULSES_PER_UNIT_STEP) as i32
        };
        let expected = (pulses(|c| c.left), pulses(|c| c.right));
        let short =
            |counted: i32, expected: i32| f64::from(counted.unsigned_abs()) < STALL_FRACTION * f64::from(expected);
        if short(counted.0, expected.0) || short(counted.1, expected.1) {
            return Err(ProcedureError::NotMoving { steps: commands.len(), counted, expected });
        }
        Ok(())
    }
}

/// Where dead reckoning starts: the start's pose, x forward (toward the wall), y to the
/// robot's left.
const ORIGIN: Pose = Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 };

/// How far the robot is behind its start, mm, along the start's heading.
fn back_mm(odometry: &DeadReckoning) -> f64 {
    -odometry.pose().x_mm
}
