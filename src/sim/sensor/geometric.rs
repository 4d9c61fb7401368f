//! The geometric IR model: rays over each sensor's emission cone against the scene.

use parry2d::math::Vector;
use parry2d::query::Ray;
use rand::RngExt;

use super::SensorModel;
use crate::robot::{IR_RAW_MAX, ProximityRaw};
use crate::sim::{Body, Pose, Scene, SimRng};

/// Ray-cast IR model (provisional response: linear fall-off to the range).
#[derive(Debug, Clone)]
pub struct GeometricIr {
    /// Sensing range from the sensor, mm.
    pub range_mm: f32,
    /// Uniform noise amplitude, raw units.
    pub noise_raw: f32,
}

impl Default for GeometricIr {
    fn default() -> Self {
        Self { range_mm: 50.0, noise_raw: 10.0 }
    }
}

impl SensorModel for GeometricIr {
    fn proximity(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        let (s, c) = (pose.heading_rad as f32).sin_cos();
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let nearby = scene.nearby(centre, body.radius_mm() + self.range_mm);
        for (o, sensor) in out.iter_mut().zip(&body.sensors) {
            let p = sensor.position;
            let origin = centre + Vector::new(c * p.x - s * p.y, s * p.x + c * p.y);
            let (ds, dc) = sensor.direction_rad.sin_cos();
            let dir = Vector::new(c * dc - s * ds, s * dc + c * ds);
            let d = if nearby.is_empty() {
                self.range_mm
            } else {
                scene
                    .cast_ray_among(&nearby, &Ray::new(origin, dir), self.range_mm)
                    .map_or(self.range_mm, |h| h.distance_mm)
            };
            let v = f32::from(IR_RAW_MAX) * (1.0 - d / self.range_mm) + rng.random_range(-1.0f32..1.0) * self.noise_raw;
            *o = v.clamp(0.0, f32::from(IR_RAW_MAX)) as u16;
        }
    }

    fn range_mm(&self) -> f32 {
        self.range_mm
    }
}
