//! Dead reckoning from the position counters: where the robot is relative to where it
//! started, from what each wheel turned (1 pulse = 1/12 mm), as the simulator moves it (the
//! exact arc of a differential drive, [`advance`]).

use crate::robot::PULSE_MM;
use crate::sim::kinematics::{Pose, advance};

/// The pose relative to the start: x forward (toward the wall), y to the robot's left,
/// heading counter-clockwise, all at the start.
#[derive(Debug, Clone)]
pub struct Odometry {
    wheel_base_mm: f64,
    last: Option<(i32, i32)>,
    pose: Pose,
    /// The heading, not wrapped: how far the robot has turned in all.
    turned_rad: f64,
}

impl Odometry {
    /// At the start, wheels `wheel_base_mm` apart.
    pub fn new(wheel_base_mm: f64) -> Self {
        Self { wheel_base_mm, last: None, pose: Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 }, turned_rad: 0.0 }
    }

    /// Move by what the counters say since the last reading (the first reading sets the
    /// origin; the counters are 32-bit and wrap).
    pub fn update(&mut self, counters: (i32, i32)) {
        if let Some(last) = self.last {
            let left_mm = f64::from(counters.0.wrapping_sub(last.0)) * PULSE_MM;
            let right_mm = f64::from(counters.1.wrapping_sub(last.1)) * PULSE_MM;
            self.pose = advance(self.pose, left_mm, right_mm, self.wheel_base_mm, 1.0);
            self.turned_rad += (right_mm - left_mm) / self.wheel_base_mm;
        }
        self.last = Some(counters);
    }

    /// The pose now, relative to the start.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// How far the robot is behind its start, mm, along the start's heading.
    pub fn back_mm(&self) -> f64 {
        -self.pose.x_mm
    }

    /// The total turn since the start, radians (counter-clockwise positive, not wrapped).
    pub fn turned_rad(&self) -> f64 {
        self.turned_rad
    }
}

/// The pose of every reading of `counters` relative to the first, as [`Odometry`] tracks it.
pub fn poses(counters: impl IntoIterator<Item = (i32, i32)>, wheel_base_mm: f64) -> Vec<Pose> {
    let mut odometry = Odometry::new(wheel_base_mm);
    counters
        .into_iter()
        .map(|c| {
            odometry.update(c);
            odometry.pose()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_turn_in_place_and_a_straight_back_off() {
        // A full turn: each wheel travels π · 53 mm = 1998.1 pulses, in opposite directions.
        let mut o = Odometry::new(53.0);
        o.update((100, -40));
        let half = (std::f64::consts::PI * 53.0 / PULSE_MM / 2.0).round() as i32;
        for k in 1..=20 {
            o.update((100 - half * k / 10, -40 + half * k / 10));
        }
        assert!((o.turned_rad() - std::f64::consts::TAU).abs() < 1e-3, "{}", o.turned_rad());
        assert!(o.pose().x_mm.abs() < 1e-9 && o.pose().y_mm.abs() < 1e-9);
        // Backwards 120 pulses on both wheels: 10 mm behind the start.
        let (l, r) = (100 - 2 * half - 120, -40 + 2 * half - 120);
        o.update((l, r));
        assert!((o.back_mm() - 10.0).abs() < 0.02, "{}", o.back_mm());
        // Counters wrap at 32 bits.
        let p = poses([(i32::MAX - 5, 0), (i32::MIN + 6, 12)], 53.0);
        assert!((p[1].x_mm - 1.0).abs() < 1e-9, "{:?}", p[1]);
    }
}
