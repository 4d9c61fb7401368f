//! Controllers: sensors in, wheel speeds out. The same controller runs on the simulator
//! and on the real robot, through the [`Robot`] trait.

mod braitenberg;
mod inputs;
mod netfile;
mod network;

pub use braitenberg::Braitenberg;
pub use inputs::{Brightness, Inputs, Senses, brightness};
pub use netfile::{NET_FORMAT_VERSION, NET_MAGIC, NetFile, NetFileError, ParseError, ParseErrorKind, Provenance};
pub use network::{
    DEFAULT_LAYERS, DEFAULT_STEEPNESS, MOTOR_COUNT, NetController, NetState, Network, NetworkError, NetworkKind,
    Scratch, TAU_MAX_S, TAU_MIN_S, output_to_speed, sigmoid, tau_s,
};

use crate::robot::{Proximity, ProximityRaw, Robot, StepOutcome, normalise};

/// A controller: normalised proximity readings in [0, 1] in, wheel speeds (left, right) in
/// [-0.5, 0.5] out, once per 100 ms step. A controller that reads the ambient-light sensors
/// too says so ([`Controller::inputs`]) and takes them in [`Controller::sensed_speeds`]; the
/// others cost nothing more than their proximity readings.
pub trait Controller {
    /// The wheel speeds for these proximity readings (the ambient sensors, if it reads them,
    /// in the dark).
    fn speeds(&mut self, proximity: &Proximity) -> (f32, f32);

    /// Forget what the steps before left behind, as at the start of an episode (a recurrent
    /// network's state back to zero); nothing for a controller without a memory.
    fn reset(&mut self) {}

    /// Which readings it needs: [`Inputs::Ir`] unless it reads the ambient sensors.
    fn inputs(&self) -> Inputs {
        Inputs::Ir
    }

    /// The wheel speeds for these readings (`senses.ambient` is there when
    /// [`Controller::inputs`] asks for it).
    fn sensed_speeds(&mut self, senses: &Senses) -> (f32, f32) {
        self.speeds(&senses.proximity)
    }

    /// The wheel speeds of each of `controllers` for its own readings (`proximity`, in the
    /// same order), into `speeds`: what each one's [`Controller::speeds`] gives. For robots
    /// stepped side by side ([`crate::sim::episode::run_episodes_together`]); a controller
    /// whose work gains from going side by side with others' overrides it (the networks,
    /// four at a time).
    fn speeds_of_each(controllers: &mut [Self], proximity: &[Proximity], speeds: &mut [(f32, f32)])
    where
        Self: Sized,
    {
        for ((c, p), s) in controllers.iter_mut().zip(proximity).zip(speeds) {
            *s = c.speeds(p);
        }
    }
}

/// What one control step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlStep {
    /// The readings as the robot reported them, raw 0..=1023.
    pub raw: ProximityRaw,
    /// The readings the controller saw, normalised (raw / 1023).
    pub proximity: Proximity,
    /// The ambient readings as the robot reported them, raw 0..=1023, when the controller
    /// reads them ([`Controller::inputs`]).
    pub ambient_raw: Option<ProximityRaw>,
    /// The speeds it asked for, in [-0.5, 0.5].
    pub speeds: (f32, f32),
    /// The speeds sent, pulse units.
    pub units: (i32, i32),
    /// What the step did.
    pub outcome: StepOutcome,
}

/// One control step on any robot: read the sensors, run the controller, set the speeds,
/// advance 100 ms.
#[inline(always)]
pub fn control_step<R: Robot + ?Sized, C: Controller + ?Sized>(
    robot: &mut R,
    controller: &mut C,
) -> Result<ControlStep, R::Error> {
    let mut s = sense_and_act(robot, controller)?;
    s.outcome = robot.step()?;
    Ok(s)
}

/// The first half of [`control_step`]: read the sensors (proximity, then ambient if the
/// controller reads it), run the controller, set the speeds,
/// without advancing (`outcome` is the default). For a caller that must keep a step whose
/// speeds were sent even when the wait that follows ([`Robot::step`]) fails: a real robot's
/// driver, whose wait a signal cuts short.
#[inline(always)]
pub fn sense_and_act<R: Robot + ?Sized, C: Controller + ?Sized>(
    robot: &mut R,
    controller: &mut C,
) -> Result<ControlStep, R::Error> {
    let raw = robot.proximity_raw()?;
    let proximity = normalise(&raw);
    // An IR-only controller costs what it did before ambient readings existed.
    let (speeds, ambient_raw) = if controller.inputs().ambient() {
        let raw = robot.ambient_raw()?;
        (controller.sensed_speeds(&Senses { proximity, ambient: Some(brightness(&raw)) }), Some(raw))
    } else {
        (controller.speeds(&proximity), None)
    };
    act(robot, (raw, proximity, ambient_raw), speeds)
}

/// The end of [`sense_and_act`], for a caller whose controller decided elsewhere (robots
/// deciding side by side): `speeds` set on `robot`, and the step so far, with the readings
/// it was decided on (raw, normalised, and the ambient ones if read).
#[inline(always)]
pub fn act<R: Robot + ?Sized>(
    robot: &mut R,
    (raw, proximity, ambient_raw): (ProximityRaw, Proximity, Option<ProximityRaw>),
    speeds: (f32, f32),
) -> Result<ControlStep, R::Error> {
    let units = robot.set_speeds(speeds.0, speeds.1)?;
    Ok(ControlStep { raw, proximity, ambient_raw, speeds, units, outcome: StepOutcome::default() })
}
