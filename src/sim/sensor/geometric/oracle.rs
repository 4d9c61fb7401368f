//! The tests' reference read: plain, obviously correct, slow. Each ray of each sensor is cast
//! through [`Scene::cast_ray`] against every obstacle listed near its sensor, and the light
//! of its first hit summed; no culling, no shortcut, no lanes. The read must stay within 1 raw
//! of it everywhere. And the read without culling, for the culling's tests.

use parry2d::math::Vector;
use parry2d::query::Ray;
use rand::Rng;

use super::{GeometricIr, RAYS, cull, target, to_raw};
use crate::math;
use crate::robot::{IR_COUNT, ProximityRaw};
use crate::sim::sensor::SensorUnits;
use crate::sim::{Body, Pose, Scene, SimRng};

impl GeometricIr {
    /// The read with every obstacle within reach folded into every sensor's rays: what
    /// culling (`cull`, `walk`) must not change a bit of.
    pub(super) fn unculled(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let reach = body.radius_mm() + self.curve.range_mm;
        let mut rays = self.place_sensors((centre, body, pose), &mut [Vector::ZERO; IR_COUNT]);
        let mut seen = false;
        for &i in scene.near(centre) {
            if let Some(t) = target(&scene.obstacles()[i as usize], centre, reach) {
                seen = true;
                self.simd.fold(&mut rays, &t, cull::Wedges::ALL);
            }
        }
        self.readings((seen.then_some(&rays), super::soa::sensor_light::<1>), &SensorUnits::IDEAL, rng, out);
    }

    /// The reference read of `scene` at `pose` (the scene's obstacles only), drawing one
    /// noise sample per sensor as the read does.
    pub(super) fn plain_read(&self, scene: &Scene, body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        let (sh, ch) = math::sin_cos_f32(pose.heading_rad as f32);
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let range = self.curve.range_mm.min(scene.reach_mm());
        for (s, (o, sensor)) in out.iter_mut().zip(&body.sensors).enumerate() {
            let p = sensor.position;
            let origin = centre + Vector::new(ch * p.x - sh * p.y, sh * p.x + ch * p.y);
            let (fs, fc) = math::sin_cos_f32(pose.heading_rad as f32 + sensor.direction_rad);
            let axis = Vector::new(fc, fs);
            let mut light = 0.0;
            for (&(c, s), &strength) in self.offsets.iter().zip(&self.lane_strength[..RAYS]) {
                let dir = Vector::new(c * axis.x - s * axis.y, s * axis.x + c * axis.y);
                if let Some(h) = scene.cast_ray(&Ray::new(origin, dir), range) {
                    // Inside an obstacle parry reports distance 0 with no normal: contact.
                    let cos = if h.distance_mm <= 0.0 { 1.0 } else { (-dir.dot(h.normal)).max(0.0) };
                    light += strength * (cos * self.falloff(h.distance_mm));
                }
            }
            let mut v = (light * self.sensor_gain[s] - self.curve.threshold_raw).max(0.0);
            if !self.noise.is_none() {
                v = self.noise.apply(v, rng.next_u64());
            }
            *o = to_raw(v);
        }
    }
}
