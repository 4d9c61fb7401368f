//! The Khepera's body: size, wheel base and where its eight IR sensors sit.
//!
//! Robot frame: x forward, y to the robot's left, mm; angles counter-clockwise from forward.

use parry2d::math::Vector;

use crate::math;
use crate::robot::IR_COUNT;

/// Which Khepera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Model {
    /// Khepera I: 55 mm.
    KheperaI,
    /// Khepera II: 70 mm (the paper's robot).
    #[default]
    KheperaII,
}

/// One IR sensor: emitter/receiver position on the body and the direction it faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrSensor {
    /// Position in the robot frame, mm (on the body's edge).
    pub position: Vector,
    /// Facing direction, radians counter-clockwise from forward.
    pub direction_rad: f32,
}

/// The robot's physical layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Which Khepera.
    pub model: Model,
    /// Body diameter, mm.
    pub diameter_mm: f32,
    /// Distance between the wheels' contact points, mm.
    pub wheel_base_mm: f32,
    /// The IR sensors, Khepera order.
    pub sensors: [IrSensor; IR_COUNT],
}

/// Bearing of each sensor's mounting point from the centre, degrees, and its facing
/// direction, degrees: from Khepera Simulator 2.0's layout (sensor 0 at (9.5, 23) mm facing
/// +90°, ..., sensor 7 at (-23, 9.5) facing 180°), which matches K-Team's drawings.
const LAYOUT_DEG: [(f32, f32); IR_COUNT] = [
    (67.56, 90.0),
    (44.19, 45.0),
    (12.65, 0.0),
    (-12.65, 0.0),
    (-44.19, -45.0),
    (-67.56, -90.0),
    (-157.56, 180.0),
    (157.56, 180.0),
];

impl Body {
    /// The body of `model`, sensors on the body's edge.
    pub fn new(model: Model) -> Self {
        let diameter_mm = match model {
            Model::KheperaI => 55.0,
            Model::KheperaII => 70.0,
        };
        let r = diameter_mm / 2.0;
        let sensors = LAYOUT_DEG.map(|(bearing, facing)| {
            let b = bearing.to_radians();
            IrSensor {
                position: Vector::new(r * math::cos_f32(b), r * math::sin_f32(b)),
                direction_rad: facing.to_radians(),
            }
        });
        Self { model, diameter_mm, wheel_base_mm: 53.0, sensors }
    }

    /// Body radius, mm.
    pub fn radius_mm(&self) -> f32 {
        self.diameter_mm / 2.0
    }

    /// How far from the robot's centre anything can touch or be seen by it, mm: the body's
    /// radius plus the IR model's range. A [`Scene`](super::Scene) for this robot is built with
    /// this reach (or more).
    pub fn scene_reach_mm(&self, ir: &dyn super::sensor::SensorModel) -> f32 {
        self.radius_mm() + ir.range_mm()
    }
}

impl Default for Body {
    fn default() -> Self {
        Self::new(Model::KheperaII)
    }
}
