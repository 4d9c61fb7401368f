//! Ambient light: about 500 in the dark, lower near a lamp, down to 50 (the Khepera's
//! convention: lower = brighter). Khepera Simulator 2.0's model, with lamp intensities:
//! each lamp within reach `R` (250 mm for the world's `light`s) and ±60° of a sensor's axis
//! lowers the reading by `450 · intensity · cos(1.5 β) · (R − d) / R`; ±5 % noise.
//!
//! Lamps are the world's `light`s and the lamps robots carry ([`RobotLamp`], on top of each
//! robot's centre). A lamp lights a sensor only if the segment from the sensor to the lamp
//! crosses no obstacle of the scene and no other robot's body (KSim has no occlusion); a
//! robot never sees its own lamp, and the robot that carries a lamp does not hide it. A
//! carried lamp with a beam (a tail light) lights a sensor only if the sensor lies within
//! the beam's half-angle of the carrier's rear axis, seen from the lamp; within it, as a lamp
//! seen from every side (a hard edge: an LED in a hood, so that a sensor either sees the
//! light or does not; the sensor's own cos(1.5 β) acceptance already grades the reading).

use parry2d::math::Vector;
use parry2d::query::Ray;
use rand::RngExt;

use crate::math;
use crate::robot::ProximityRaw;
use crate::sim::{Body, Pose, Scene, SimRng};
use crate::world::{Light, RobotLamp};

const DARK: f32 = 500.0;
const BRIGHTEST: f32 = 50.0;
const LAMP_RANGE_MM: f32 = 250.0;
const LAMP_DEPTH: f32 = 450.0;

/// What lights a robot's ambient sensors: the world's lights and the other robots, each a
/// body that hides what lies behind it and, with a lamp, a lamp on top of its centre.
#[derive(Debug, Clone, Copy)]
pub struct Lamps<'a> {
    /// The world's lamps.
    pub lights: &'a [Light],
    /// The lamp every robot carries, if any.
    pub robot_lamp: Option<RobotLamp>,
    /// The other robots' centres (never the reading robot's own), mm: every robot that may
    /// light or hide anything within the lamps' reach of the reading robot (more do no harm).
    pub others: &'a [Vector],
    /// The other robots' rear axes, unit vectors (backwards along each one's heading), in
    /// the order of `others`: read only for a tail light ([`RobotLamp::is_tail_light`]),
    /// and then as long as `others`.
    pub backs: &'a [Vector],
    /// The other robots' body radius, mm.
    pub radius_mm: f32,
}

impl<'a> Lamps<'a> {
    /// The world's lights alone, no other robot: a lone robot's sky.
    pub fn lone(lights: &'a [Light]) -> Self {
        Self { lights, robot_lamp: None, others: &[], backs: &[], radius_mm: 0.0 }
    }

    /// The farthest any lamp lights a sensor, mm.
    pub fn reach_mm(&self) -> f32 {
        self.robot_lamp.map_or(LAMP_RANGE_MM, |l| LAMP_RANGE_MM.max(l.range_mm as f32))
    }

    /// Whether the segment from `a` to `b` crosses an obstacle of `scene` or the body of an
    /// other robot but `except` (the one that carries the lamp at `b`).
    fn hidden(&self, scene: &Scene, a: Vector, b: Vector, except: Option<usize>) -> bool {
        let ab = b - a;
        let len2 = ab.length_squared();
        let r2 = self.radius_mm * self.radius_mm;
        let body_between = self.others.iter().enumerate().any(|(k, &c)| {
            let t = if len2 > 0.0 { ((c - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
            Some(k) != except && (a + ab * t - c).length_squared() < r2
        });
        body_between || blocks_segment(scene, a, b)
    }
}

/// Whether the segment from `a` to `b` crosses an obstacle of `scene`: rays cast along it in
/// pieces no longer than the scene's reach (within which [`Scene::cast_ray`] sees every
/// obstacle); a piece that starts inside an obstacle is blocked.
pub fn blocks_segment(scene: &Scene, a: Vector, b: Vector) -> bool {
    let length = a.distance(b);
    if length == 0.0 {
        return scene.cast_ray(&Ray::new(a, Vector::X), 0.0).is_some();
    }
    let dir = (b - a) / length;
    let piece = scene.reach_mm().max(1.0);
    let mut done = 0.0;
    while done < length {
        let step = piece.min(length - done);
        if scene.cast_ray(&Ray::new(a + dir * done, dir), step).is_some() {
            return true;
        }
        done += step;
    }
    false
}

/// The 8 ambient-light readings of a robot with `body` at `pose` in `scene`, lit by `lamps`.
pub fn ambient(scene: &Scene, lamps: &Lamps<'_>, body: &Body, pose: &Pose, rng: &mut SimRng) -> ProximityRaw {
    let (s, c) = math::sin_cos_f32(pose.heading_rad as f32);
    let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
    let carried = lamps.robot_lamp.map(|l| (l.intensity as f32, l.range_mm as f32));
    // The cosine of a tail light's half-angle, if the carried lamps are tail lights.
    let beam_cos = lamps.robot_lamp.filter(RobotLamp::is_tail_light).map(|l| math::cos(l.beam_deg.to_radians()) as f32);
    body.sensors.map(|sensor| {
        let p = sensor.position;
        let at = centre + Vector::new(c * p.x - s * p.y, s * p.x + c * p.y);
        let facing = pose.heading_rad as f32 + sensor.direction_rad;
        // How much a lamp at `to` of `intensity` reaching `range` lowers the reading, before
        // occlusion (0 when out of reach or of the ±60° cone).
        let depth = |lamp: Vector, intensity: f32, range: f32| {
            let to = lamp - at;
            let d = to.length();
            if d >= range {
                return 0.0;
            }
            let beta = crate::sim::kinematics::wrap_angle(f64::from(math::atan2_f32(to.y, to.x) - facing)) as f32;
            if beta.abs() < 60f32.to_radians() {
                LAMP_DEPTH * intensity * math::cos_f32(1.5 * beta) * (range - d) / range
            } else {
                0.0
            }
        };
        let mut v = DARK;
        for l in lamps.lights {
            let lamp = Vector::new(l.position.x_mm as f32, l.position.y_mm as f32);
            let dv = depth(lamp, l.intensity as f32, LAMP_RANGE_MM);
            if dv != 0.0 && !lamps.hidden(scene, at, lamp, None) {
                v -= dv;
            }
        }
        if let Some((intensity, range)) = carried {
            for (j, &lamp) in lamps.others.iter().enumerate() {
                if let Some(cos) = beam_cos {
                    let from_lamp = at - lamp;
                    if from_lamp.dot(lamps.backs[j]) < cos * from_lamp.length() {
                        continue;
                    }
                }
                let dv = depth(lamp, intensity, range);
                if dv != 0.0 && !lamps.hidden(scene, at, lamp, Some(j)) {
                    v -= dv;
                }
            }
        }
        let v = v.max(BRIGHTEST) * (1.0 + rng.random_range(-0.05f32..0.05));
        v.round().clamp(0.0, 1023.0) as u16
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Point, Wall, World};
    use rand::SeedableRng;

    #[test]
    fn dark_without_lamps_and_bright_facing_one() {
        let body = Body::default();
        let scene = Scene::new(&World::empty(400.0, 400.0), 100.0);
        let mut rng = SimRng::seed_from_u64(1);
        let pose = Pose { x_mm: 100.0, y_mm: 100.0, heading_rad: 0.0 };
        for v in ambient(&scene, &Lamps::lone(&[]), &body, &pose, &mut rng) {
            assert!((475..=525).contains(&v), "{v}");
        }
        let lamp = [Light { position: Point::new(165.0, 100.0), intensity: 1.0 }];
        let r = ambient(&scene, &Lamps::lone(&lamp), &body, &pose, &mut rng);
        assert!(r[2] < 150 && r[3] < 150, "front sensors see the lamp: {r:?}");
        assert!(r[6] > 450 && r[7] > 450, "back sensors do not: {r:?}");
    }

    /// Robot 0 at (100, 100) facing +x reads a lamp carried by a robot at (300, 100) heading
    /// `heading_deg`, of intensity 1, reach 800 mm and half-angle `beam_deg`, with noise seed 7.
    fn behind(heading_deg: f32, beam_deg: f64) -> ProximityRaw {
        let scene = Scene::new(&World::empty(1000.0, 400.0), 100.0);
        let lamp = RobotLamp { intensity: 1.0, range_mm: 800.0, beam_deg };
        let h = heading_deg.to_radians();
        let lamps = Lamps {
            lights: &[],
            robot_lamp: Some(lamp),
            others: &[Vector::new(300.0, 100.0)],
            backs: &[Vector::new(-math::cos_f32(h), -math::sin_f32(h))],
            radius_mm: 35.0,
        };
        let pose = Pose { x_mm: 100.0, y_mm: 100.0, heading_rad: 0.0 };
        ambient(&scene, &lamps, &Body::default(), &pose, &mut SimRng::seed_from_u64(7))
    }

    #[test]
    fn a_tail_light_lights_a_sensor_behind_its_robot_and_none_in_front() {
        let dark = ambient(
            &Scene::new(&World::empty(1000.0, 400.0), 100.0),
            &Lamps::lone(&[]),
            &Body::default(),
            &Pose { x_mm: 100.0, y_mm: 100.0, heading_rad: 0.0 },
            &mut SimRng::seed_from_u64(7),
        );
        // Sensor 2 sits at 35 mm, bearing 12.65°, (34.15, 7.66) mm, facing +x: the lamp is
        // 166.03 mm away at β = −2.64°, so it lowers 500 by 450 · cos(3.97°) · (800 − 166.03)
        // / 800 = 355.8, to 144.2: 0.2885 of the dark reading, under the same noise.
        let lit = behind(0.0, 60.0);
        let ratio = f32::from(lit[2]) / f32::from(dark[2]);
        assert!((ratio - 0.2885).abs() < 0.006, "behind the carrier, lit: {lit:?} against {dark:?}");
        assert_eq!(lit, behind(0.0, 180.0), "within the beam, as a lamp seen all around");
        assert_eq!(behind(180.0, 60.0), dark, "in front of the carrier (facing it), dark");
        assert!(behind(180.0, 180.0)[2] < 200, "a lamp seen all around lights it from the front too");
        // From the lamp, sensor 2 lies 177.36° from +x and sensor 3 182.64°: with the carrier
        // at 57° its rear axis is 237°, 59.64° from sensor 2 and 54.36° from sensor 3, both
        // within ±60°; at 58° sensor 2 is 60.64° off, out of the beam, sensor 3 still in it.
        // (Sensor 1, at (25.07, 24.42) mm, is 172.06° from +x, 64.9° off the axis: dark.)
        let all_around = behind(57.0, 180.0);
        let edge_in = behind(57.0, 60.0);
        assert_eq!(edge_in[2..4], all_around[2..4], "both front sensors within the beam's edge");
        assert!(edge_in[1] == dark[1] && all_around[1] < dark[1] - 50, "{edge_in:?} {all_around:?}");
        let edge_out = behind(58.0, 60.0);
        assert_eq!(edge_out[2], dark[2], "sensor 2 just outside the beam: dark");
        assert_eq!(edge_out[3], all_around[3], "sensor 3 still within it: lit");
        assert!(edge_out[3] < 200, "{edge_out:?}");
    }

    #[test]
    fn a_wall_hides_a_light_and_a_segment_test_sees_walls_beyond_the_reach() {
        let body = Body::default();
        let mut world = World::empty(1000.0, 400.0);
        world.walls.push(Wall { a: Point::new(700.0, 0.0), b: Point::new(700.0, 400.0), thickness_mm: 10.0 });
        let scene = Scene::new(&world, 60.0);
        let (a, b) = (Vector::new(100.0, 200.0), Vector::new(900.0, 200.0));
        assert!(blocks_segment(&scene, a, b), "the wall is 600 mm along, ten reaches away");
        assert!(!blocks_segment(&scene, a, Vector::new(690.0, 200.0)));
        let pose = Pose { x_mm: 640.0, y_mm: 200.0, heading_rad: 0.0 };
        let lamp = [Light { position: Point::new(760.0, 200.0), intensity: 1.0 }];
        let r = ambient(&scene, &Lamps::lone(&lamp), &body, &pose, &mut SimRng::seed_from_u64(1));
        assert!(r.iter().all(|&v| v > 450), "behind the wall, dark: {r:?}");
    }
}
