//! The robot's IR rays as drawn (the live view's and `yaks`' frames): each sensor's cone cast
//! from the pose alone, so a picture costs the simulation nothing. Pure.

use parry2d::math::Vector;
use parry2d::query::Ray;

use crate::math;
use crate::robot::IR_COUNT;
use crate::sim::sensor::{GeometricIr, RAYS};
use crate::sim::{Body, Pose, Scene};
use crate::world::World;

/// Rays drawn per robot: [`RAYS`] per sensor, sensor by sensor.
pub const DRAWN_RAYS: usize = IR_COUNT * RAYS;

/// The robot's IR rays in a world: each sensor's [`RAYS`] rays, spread over the geometric
/// model's cone as that model casts them (from the sensor's place on the body, the middle
/// ray along the sensor's facing), cut at the first obstacle or at the model's range.
#[derive(Debug)]
pub struct RayCaster {
    scene: Scene,
    body: Body,
    /// How far a ray reaches from the body's edge, mm.
    range_mm: f32,
    /// Each ray's angle off its sensor's axis, radians counter-clockwise.
    offsets_rad: [f32; RAYS],
}

impl RayCaster {
    /// Rays of `body` in `world`, `range_mm` long at most (the sensor model's range); the
    /// cone is the geometric model's for the body's Khepera.
    pub fn new(world: &World, body: Body, range_mm: f32) -> Self {
        let half = GeometricIr::for_model(body.model).curve().cone_half_angle_deg.to_radians();
        let offsets_rad =
            std::array::from_fn(|j| if RAYS > 1 { half * (2.0 * j as f32 / (RAYS - 1) as f32 - 1.0) } else { 0.0 });
        let range_mm = if range_mm.is_finite() { range_mm.max(0.0) } else { 0.0 };
        let scene = Scene::new(world, body.radius_mm() + range_mm);
        Self { scene, body, range_mm, offsets_rad }
    }

    /// Each ray's angle off its sensor's axis, radians counter-clockwise.
    pub fn offsets_rad(&self) -> &[f32; RAYS] {
        &self.offsets_rad
    }

    /// The longest ray, mm.
    pub fn range_mm(&self) -> f32 {
        self.range_mm
    }

    /// The body whose rays these are.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// The length of every ray of a robot at `pose`, mm, sensor by sensor ([`DRAWN_RAYS`]);
    /// full length at a pose that is not finite.
    pub fn lengths_mm(&self, pose: &Pose) -> [f32; DRAWN_RAYS] {
        let mut out = [self.range_mm; DRAWN_RAYS];
        self.cast(pose, |i, _, _, length| out[i] = length);
        out
    }

    /// Every ray of a robot at `pose` as a segment `[x0_mm, y0_mm, x1_mm, y1_mm]` from its
    /// sensor to where it stops, sensor by sensor; none at a pose that is not finite.
    pub fn segments_mm(&self, pose: &Pose) -> Vec<[f32; 4]> {
        let mut out = Vec::with_capacity(DRAWN_RAYS);
        self.cast(pose, |_, origin, dir, length| {
            let end = origin + dir * length;
            out.push([origin.x, origin.y, end.x, end.y]);
        });
        out
    }

    /// Calls `f(index, origin, direction, length_mm)` for every ray of a robot at `pose`
    /// (none if the pose is not finite).
    fn cast(&self, pose: &Pose, mut f: impl FnMut(usize, Vector, Vector, f32)) {
        if !(pose.x_mm.is_finite() && pose.y_mm.is_finite() && pose.heading_rad.is_finite()) {
            return;
        }
        let heading = pose.heading_rad as f32;
        let (sh, ch) = math::sin_cos_f32(heading);
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let max = self.range_mm.min(self.scene.reach_mm());
        for (k, sensor) in self.body.sensors.iter().enumerate() {
            let p = sensor.position;
            let origin = centre + Vector::new(ch * p.x - sh * p.y, sh * p.x + ch * p.y);
            for (j, off) in self.offsets_rad.iter().enumerate() {
                let (s, c) = math::sin_cos_f32(heading + sensor.direction_rad + off);
                let dir = Vector::new(c, s);
                let length = self
                    .scene
                    .cast_ray(&Ray::new(origin, dir), max)
                    .map_or(self.range_mm, |hit| hit.distance_mm.clamp(0.0, max));
                f(k * RAYS + j, origin, dir, length);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Model;

    fn arena() -> World {
        crate::world::parse_bytes("t.world", b"arena 500 500\n").expect("world").0
    }

    #[test]
    fn a_ray_facing_a_wall_is_cut_at_the_wall() {
        let caster = RayCaster::new(&arena(), Body::new(Model::KheperaII), 50.0);
        // Facing +x, 60 mm from the right wall: the front sensors (2, 3) sit on the body's
        // edge, 34 mm ahead of the centre, so their middle rays meet the wall within reach.
        let pose = Pose { x_mm: 440.0, y_mm: 250.0, heading_rad: 0.0 };
        let lengths = caster.lengths_mm(&pose);
        let middle = RAYS / 2;
        let front = lengths[2 * RAYS + middle];
        let edge_x = 440.0 + f64::from(Body::new(Model::KheperaII).sensors[2].position.x);
        assert!((f64::from(front) - (500.0 - edge_x)).abs() < 0.01, "front ray {front}");
        // The back sensors see nothing within range: full length.
        assert_eq!(lengths[6 * RAYS + middle], 50.0);
    }

    #[test]
    fn segments_are_the_rays_from_their_sensors() {
        let caster = RayCaster::new(&arena(), Body::new(Model::KheperaII), 50.0);
        let pose = Pose { x_mm: 440.0, y_mm: 250.0, heading_rad: 0.0 };
        let segments = caster.segments_mm(&pose);
        let lengths = caster.lengths_mm(&pose);
        assert_eq!(segments.len(), DRAWN_RAYS);
        for (i, [x0, y0, x1, y1]) in segments.iter().enumerate() {
            let sensor = Body::new(Model::KheperaII).sensors[i / RAYS].position;
            assert!((x0 - (440.0 + sensor.x)).abs() < 1e-3 && (y0 - (250.0 + sensor.y)).abs() < 1e-3);
            assert!((math::hypot_f32(x1 - x0, y1 - y0) - lengths[i]).abs() < 1e-3, "ray {i}");
        }
        assert!(caster.segments_mm(&Pose { x_mm: f64::NAN, ..pose }).is_empty());
    }
}
