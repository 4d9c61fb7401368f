//! The IR read as it was before the obstacle-major rewrite (a list of at most [`MAX_NEAR`]
//! nearby obstacles per read, the sensors one after the other, and a slow path of plain ray
//! casts beyond that), kept verbatim as the tests' oracle: the new read must give the same
//! readings, bit for bit.

use parry2d::math::Vector;
use parry2d::query::Ray;
use rand::Rng;

use super::{GeometricIr, NO_FACE, Near, RAYS, perp, to_raw};
use crate::robot::ProximityRaw;
use crate::sim::{Body, Pose, Scene, SimRng};

/// Largest number of obstacles within reach that the old fast path tracked.
pub(super) const MAX_NEAR: usize = 16;

impl GeometricIr {
    /// Light summed over the rays of one sensor at `origin` facing `axis` (unit, world
    /// frame), before gain and threshold.
    ///
    /// Distances are tracked as `1/d²`, which is what the response needs: a ray that hits a
    /// face found by [`Near::of`] costs no division. Everything else goes through
    /// [`Obstacle::cast_local_ray`].
    #[inline]
    fn old_sensor_light(&self, origin: Vector, axis: Vector, near: &[Near<'_>]) -> f32 {
        let range = self.curve.range_mm;
        let dirs = self.offsets.map(|(c, s)| Vector::new(c * axis.x - s * axis.y, s * axis.x + c * axis.y));
        // Per ray: 1/d² of the nearest hit so far (starting at the range) and its incidence
        // cosine (0: no hit).
        let mut best = [self.tail; RAYS];
        let mut cos = [0.0f32; RAYS];
        let mut any = false;
        for n in near {
            // Distance from the sensor to the half-plane; zero or negative when the sensor is
            // already past it (in contact), and then no ray is culled.
            let p = (n.point - origin).dot(n.normal);
            if p >= range {
                continue;
            }
            any = true;
            let tangent = perp(n.normal);
            let (inv_p2, along0) = (1.0 / (p * p), (origin - n.point).dot(tangent));
            let local = n.obstacle.to_local_point(origin);
            for ((dir, best), cos) in dirs.iter().zip(&mut best).zip(&mut cos) {
                if p > 0.0 {
                    let toward = dir.dot(n.normal);
                    if toward <= 0.0 {
                        continue; // heads away from the half-plane
                    }
                    let inv = toward * toward * inv_p2; // 1 / (distance to the half-plane)²
                    if inv <= *best {
                        continue; // meets the half-plane beyond the nearest hit so far
                    }
                    // Where it meets the edge, times `toward` (> 0), along the face.
                    let along = along0 * toward + p * dir.dot(tangent);
                    if n.face.0 * toward <= along && along <= n.face.1 * toward {
                        *best = inv;
                        *cos = toward;
                        continue;
                    }
                }
                let d = n.obstacle.to_local_dir(*dir);
                if let Some(h) = n.obstacle.cast_local_ray(local, d, range)
                    && h.distance_mm * h.distance_mm * *best < 1.0
                {
                    *best = 1.0 / (h.distance_mm * h.distance_mm);
                    *cos = h.normal.dot(d).abs();
                }
            }
        }
        if !any {
            return 0.0;
        }
        // d < 1 mm counts as 1 mm; contact (d = 0) saturates.
        let mut light = 0.0;
        for ((&strength, &best), &cos) in self.strength.iter().zip(&best).zip(&cos) {
            if cos == 0.0 {
                continue;
            }
            // Without an offset the response is 1/d² itself: no square root needed.
            let falloff = if self.curve.offset_mm == 0.0 {
                (best.min(1.0) - self.taper).max(0.0)
            } else {
                self.falloff(best.sqrt().recip())
            };
            light += strength * cos * falloff;
        }
        light
    }

    /// The readings from the obstacles in `near`, which must hold every obstacle within
    /// body radius + range of the centre.
    #[inline]
    fn old_read(&self, near: &[Near<'_>], body: &Body, pose: &Pose, rng: &mut SimRng, out: &mut ProximityRaw) {
        let (sh, ch) = (pose.heading_rad as f32).sin_cos();
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let noisy = !self.noise.is_none();
        for (s, (o, sensor)) in out.iter_mut().zip(&body.sensors).enumerate() {
            let mut v = 0.0;
            if !near.is_empty() {
                let p = sensor.position;
                let origin = centre + Vector::new(ch * p.x - sh * p.y, sh * p.x + ch * p.y);
                let (f, fc, fs) = self.facing[s];
                let (fs, fc) = if f == sensor.direction_rad { (fs, fc) } else { sensor.direction_rad.sin_cos() };
                let axis = Vector::new(ch * fc - sh * fs, sh * fc + ch * fs);
                let light = self.old_sensor_light(origin, axis, near) * self.sensor_gain[s];
                v = (light - self.curve.threshold_raw).max(0.0);
            }
            if noisy {
                v = self.noise.apply(v, rng.next_u64());
            }
            *o = to_raw(v);
        }
    }

    pub(super) fn old_proximity(
        &self,
        scene: &Scene,
        body: &Body,
        pose: &Pose,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let reach = body.radius_mm() + self.curve.range_mm;
        let obstacles = scene.obstacles();
        let candidates = scene.near(centre);
        let Some(first) = obstacles.first() else {
            return self.old_read(&[], body, pose, rng, out);
        };
        let mut near = [Near { obstacle: first, point: Vector::ZERO, normal: Vector::ZERO, face: NO_FACE }; MAX_NEAR];
        let mut count = 0;
        for &i in candidates {
            let Some(n) = Near::of(&obstacles[i as usize], centre, reach) else { continue };
            if count == MAX_NEAR {
                // Crowded: fall back to every candidate, without the half-plane culling.
                return self.read_crowded(scene, body, pose, rng, out);
            }
            near[count] = n;
            count += 1;
        }
        self.old_read(&near[..count], body, pose, rng, out);
    }

    /// The old fast path with no limit on the obstacles within reach: what the new read
    /// computes everywhere (the old read took [`GeometricIr::read_crowded`] beyond [`MAX_NEAR`]).
    pub(super) fn old_unlimited(
        &self,
        scene: &Scene,
        body: &Body,
        pose: &Pose,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let reach = body.radius_mm() + self.curve.range_mm;
        let obstacles = scene.obstacles();
        let near: Vec<Near<'_>> =
            scene.near(centre).iter().filter_map(|&i| Near::of(&obstacles[i as usize], centre, reach)).collect();
        self.old_read(&near, body, pose, rng, out);
    }

    /// The count of obstacles within reach at `pose`, as the old read counted them.
    pub(super) fn old_near_count(&self, scene: &Scene, body: &Body, pose: &Pose) -> usize {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let reach = body.radius_mm() + self.curve.range_mm;
        let obstacles = scene.obstacles();
        scene.near(centre).iter().filter(|&&i| Near::of(&obstacles[i as usize], centre, reach).is_some()).count()
    }

    /// The slow path for more than [`MAX_NEAR`] obstacles within reach: each sensor casts
    /// through [`Scene::cast_ray`].
    pub(super) fn read_crowded(
        &self,
        scene: &Scene,
        body: &Body,
        pose: &Pose,
        rng: &mut SimRng,
        out: &mut ProximityRaw,
    ) {
        let (sh, ch) = (pose.heading_rad as f32).sin_cos();
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let range = self.curve.range_mm.min(scene.reach_mm());
        for (s, (o, sensor)) in out.iter_mut().zip(&body.sensors).enumerate() {
            let p = sensor.position;
            let origin = centre + Vector::new(ch * p.x - sh * p.y, sh * p.x + ch * p.y);
            let (fs, fc) = (pose.heading_rad as f32 + sensor.direction_rad).sin_cos();
            let axis = Vector::new(fc, fs);
            let mut light = 0.0;
            for (&(c, s), &strength) in self.offsets.iter().zip(&self.strength) {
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
