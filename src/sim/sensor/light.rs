//! Ambient light: about 500 in the dark, lower near a lamp, down to 50 (the Khepera's
//! convention: lower = brighter). Khepera Simulator 2.0's model, with lamp intensities:
//! each lamp within 250 mm and ±60° of a sensor's axis lowers the reading by
//! `450 · intensity · cos(1.5 β) · (250 − d) / 250`; no occlusion; ±5 % noise.

use parry2d::math::Vector;
use rand::RngExt;

use crate::robot::ProximityRaw;
use crate::sim::{Body, Pose, SimRng};
use crate::world::Light;

const DARK: f32 = 500.0;
const BRIGHTEST: f32 = 50.0;
const LAMP_RANGE_MM: f32 = 250.0;
const LAMP_DEPTH: f32 = 450.0;

/// The 8 ambient-light readings of a robot with `body` at `pose` among `lights`.
pub fn ambient(lights: &[Light], body: &Body, pose: &Pose, rng: &mut SimRng) -> ProximityRaw {
    let (s, c) = (pose.heading_rad as f32).sin_cos();
    let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
    body.sensors.map(|sensor| {
        let p = sensor.position;
        let at = centre + Vector::new(c * p.x - s * p.y, s * p.x + c * p.y);
        let facing = pose.heading_rad as f32 + sensor.direction_rad;
        let mut v = DARK;
        for l in lights {
            let to = Vector::new(l.position.x_mm as f32, l.position.y_mm as f32) - at;
            let d = to.length();
            if d >= LAMP_RANGE_MM {
                continue;
            }
            let beta = crate::sim::kinematics::wrap_angle(f64::from(to.y.atan2(to.x) - facing)) as f32;
            if beta.abs() < 60f32.to_radians() {
                v -= LAMP_DEPTH * l.intensity as f32 * (1.5 * beta).cos() * (LAMP_RANGE_MM - d) / LAMP_RANGE_MM;
            }
        }
        let v = v.max(BRIGHTEST) * (1.0 + rng.random_range(-0.05f32..0.05));
        v.round().clamp(0.0, 1023.0) as u16
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Point;
    use rand::SeedableRng;

    #[test]
    fn dark_without_lamps_and_bright_facing_one() {
        let body = Body::default();
        let mut rng = SimRng::seed_from_u64(1);
        let pose = Pose { x_mm: 100.0, y_mm: 100.0, heading_rad: 0.0 };
        for v in ambient(&[], &body, &pose, &mut rng) {
            assert!((475..=525).contains(&v), "{v}");
        }
        let lamp = [Light { position: Point::new(165.0, 100.0), intensity: 1.0 }];
        let r = ambient(&lamp, &body, &pose, &mut rng);
        assert!(r[2] < 150 && r[3] < 150, "front sensors see the lamp: {r:?}");
        assert!(r[6] > 450 && r[7] > 450, "back sensors do not: {r:?}");
    }
}
