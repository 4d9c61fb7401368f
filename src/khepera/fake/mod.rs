//! A fake Khepera: the BIOS protocol on a real pseudo-terminal (and TCP), backed by the
//! simulator, for tests and for users without a robot.
//!
//! * [`FakeKhepera`] interprets command lines over a [`ContinuousRobot`] (a simulated one):
//!   `N` reads the simulated sensors, `D` sets the simulated wheels (up to the real
//!   robot's ±127), `H`/`G` are position counters integrating the wheel speeds, and the
//!   rest answer as the BIOS does.
//! * [`FakeServer`] serves it on a pty and optionally TCP, with faults injected on demand
//!   ([`FaultSpec`]).
//! * [`Team`] is several of them in one world, with the Yaks TCP commands (`*n`, `#E`,
//!   `#G`, `#C`), served by the same server (`yaks-rs serve`); [`team()`] builds it.
//! * [`simulated`] builds the simulated robot exactly as `yaks-rs run` does, so a drive
//!   against a lockstep fake reproduces a `run`.

mod faults;
mod robot;
mod server;
mod team;

pub use faults::{FaultSpec, FaultSpecError, Injector, SPLIT_GAP};
pub use robot::{ANALOG_VALUES, Clock, ContinuousRobot, FAKE_VERSION, FakeKhepera, NO_TURRET, RESET_BANNER};
pub use server::{BUSY_LINE, Brain, FakeServer, STOP_GRACE, ServeOptions};
pub use team::{Member, Team, team};

use crate::robot::MAX_SPEED_LIMIT;
use crate::sim::sensor::SensorModel;
use crate::sim::{Body, Scene, SimConfig, SimRobot, StartChoice, StartError};
use crate::world::World;

/// A fake Khepera over a [`SimRobot`] in `world`, built as `yaks-rs run` builds its robot:
/// the IR model `ir` (what `run --ir` gives; `GeometricIr::default()` without flags), a scene
/// reaching body radius + IR range, then `SimRobot::new(world, scene, ir, config, start, seed)`
/// — except that `config.max_speed` is replaced by the real robot's limit, 127: full speed
/// is a controller's mapping, and the fake is the robot, which takes any speed up to
/// ±127. (The episode is otherwise the same: `max_speed` only ever clamps the wheels, and
/// a driver at full speed 10 sends nothing beyond ±10.)
///
/// The world, its scene and the sensor model are leaked (a few kilobytes, more with sampled
/// tables) so the fake can live on a server thread for as long as the process: meant for
/// `yaks-rs fake-khepera`, which serves until it is killed, and for tests.
pub fn simulated(
    world: World,
    ir: Box<dyn SensorModel>,
    config: SimConfig,
    start: StartChoice,
    seed: u64,
    clock: Clock,
) -> Result<FakeKhepera<SimRobot<'static>>, StartError> {
    let ir: &'static dyn SensorModel = Box::leak(ir);
    let world: &'static World = Box::leak(Box::new(world));
    let scene: &'static Scene = Box::leak(Box::new(Scene::new(world, Body::new(config.model).scene_reach_mm(ir))));
    let config = SimConfig { max_speed: MAX_SPEED_LIMIT, ..config };
    let robot = SimRobot::new(world, scene, ir, config, start, seed)?;
    Ok(FakeKhepera::new(robot, clock))
}
