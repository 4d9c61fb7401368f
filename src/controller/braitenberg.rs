//! A hand-written Braitenberg obstacle avoider: the baseline an evolved network must beat.

use super::Controller;
use crate::robot::Proximity;

/// Braitenberg-style avoider: each wheel slows down (and reverses) with the readings of the
/// sensors on the opposite side, so the robot turns away from what it sees. Weights are per
/// sensor, Khepera order. The front-right sensor weighs more on the left wheel than the
/// front-left one on the right wheel, so a wall met head-on still turns the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Braitenberg {
    /// Speed with nothing in sight, in [-0.5, 0.5].
    pub cruise: f32,
    /// Per-sensor weights on the left wheel.
    pub left: [f32; 8],
    /// Per-sensor weights on the right wheel.
    pub right: [f32; 8],
}

impl Default for Braitenberg {
    fn default() -> Self {
        Self {
            cruise: 0.4,
            left: [0.3, 0.5, 0.7, -1.6, -1.0, -0.5, 0.0, 0.0],
            right: [-0.5, -1.0, -1.4, 0.7, 0.5, 0.3, 0.0, 0.0],
        }
    }
}

impl Controller for Braitenberg {
    fn speeds(&mut self, p: &Proximity) -> (f32, f32) {
        let dot = |w: &[f32; 8]| w.iter().zip(p).map(|(w, s)| w * s).sum::<f32>();
        ((self.cruise + dot(&self.left)).clamp(-0.5, 0.5), (self.cruise + dot(&self.right)).clamp(-0.5, 0.5))
    }
}
