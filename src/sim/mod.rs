//! The simulated Khepera: body, kinematics, sensors, collisions and zones, behind the
//! [`Robot`](crate::robot::Robot) trait. Pure: no I/O.

pub mod body;
pub mod collision;
pub mod episode;
mod float;
pub mod kinematics;
pub mod motors;
pub mod rays;
mod robot_core;
pub mod scene;
pub mod sensor;
mod simulated;
pub mod spec;
pub mod team;
pub mod zones;

pub use body::{Body, Model};
pub use kinematics::Pose;
pub use motors::{Motors, Variation};
pub use scene::Scene;
pub use simulated::{SimConfig, SimRobot, StartChoice, StartError, starts_numbered};
pub use spec::{IrSpec, RobotSpec};
pub use team::Team;

/// The random generator every episode owns: a named, portable generator, so a seed gives
/// the same episode on every machine and every version of `rand`.
pub type SimRng = rand_pcg::Pcg64Mcg;
