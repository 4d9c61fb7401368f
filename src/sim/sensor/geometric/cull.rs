//! Which sensors an obstacle can matter to, decided before the obstacle is looked at
//! closely: a KSim bitmap puts a hundred or more small boxes within reach of the robot, and
//! most of them lie outside a given sensor's cone or beyond its range.
//!
//! Every ray of a sensor is a segment from the sensor of the sensor's range, and the rays
//! fan out over the cone, so all of them lie in the wedge between the outermost two rays,
//! within the range of the sensor. An obstacle whose bounding disc, grown by
//! [`CULL_MARGIN_MM`], lies wholly outside that wedge or beyond that range meets none of the
//! rays, so folding it into that sensor's rays changes nothing: not a comparison that could
//! come out otherwise, since the margin is far above f32 rounding at arena coordinates
//! (about 10⁻⁴ mm). Skipping it gives the same reading, bit for bit.

use parry2d::math::Vector;

use super::RAYS;
use super::soa::Rays;
use crate::robot::IR_COUNT;
use crate::sim::scene::Obstacle;

/// Margin of the culling, mm: far above f32 rounding at arena coordinates (≈ 10⁻⁴ mm).
pub(super) const CULL_MARGIN_MM: f32 = 0.05;

/// The eight sensors' wedges of one read, laid out lane by lane so that the test of one
/// obstacle against all of them is one short loop the compiler can vectorise.
pub(super) struct Wedges {
    /// Sensor positions (world frame, mm).
    ox: [f32; IR_COUNT],
    oy: [f32; IR_COUNT],
    /// Direction of each sensor's first ray (the cone's clockwise edge), unit.
    lox: [f32; IR_COUNT],
    loy: [f32; IR_COUNT],
    /// Direction of each sensor's last ray (the cone's counter-clockwise edge), unit.
    hix: [f32; IR_COUNT],
    hiy: [f32; IR_COUNT],
    /// Range of the rays, mm.
    range_mm: f32,
}

impl Wedges {
    /// The wedges of sensors at `origins` with the rays `rays` (unit directions, each
    /// sensor's fanned out from its first ray to its last counter-clockwise, as
    /// [`super::GeometricIr`] places them), `range_mm` long. A cone wider than a half turn is
    /// not convex: then only the range is used.
    #[inline(always)]
    pub(super) fn new(origins: &[Vector; IR_COUNT], rays: &Rays, range_mm: f32, cone_half_angle_deg: f32) -> Self {
        let mut w = Self {
            ox: [0.0; IR_COUNT],
            oy: [0.0; IR_COUNT],
            lox: [0.0; IR_COUNT],
            loy: [0.0; IR_COUNT],
            hix: [0.0; IR_COUNT],
            hiy: [0.0; IR_COUNT],
            range_mm,
        };
        let convex = cone_half_angle_deg.abs() <= 90.0;
        for (s, o) in origins.iter().enumerate() {
            (w.ox[s], w.oy[s]) = (o.x, o.y);
            if convex {
                let (lo, hi) = (s * RAYS, s * RAYS + RAYS - 1);
                (w.lox[s], w.loy[s], w.hix[s], w.hiy[s]) = (rays.dx[lo], rays.dy[lo], rays.dx[hi], rays.dy[hi]);
            }
        }
        w
    }

    /// Every sensor set (see [`Wedges::mask`]).
    pub(super) const ALL: u64 = (1 << IR_COUNT) - 1;

    /// Bit `s` set: `obstacle` may meet a ray of sensor `s`; clear: it meets none of them.
    /// A whole number, so that "no sensor" is one comparison.
    #[inline(always)]
    pub(super) fn mask(&self, obstacle: &Obstacle) -> u64 {
        let c = obstacle.center();
        let b = obstacle.bounding_radius_mm() + CULL_MARGIN_MM;
        let far = (self.range_mm + b) * (self.range_mm + b);
        // Lane by lane, without branches, so that it compiles to a few vector instructions:
        // the least of the room left inside each edge (the wedge is convex: the intersection
        // of the two half-planes, each grown by `b`) and within the range, non-negative just
        // where all three are (a sum with `b > 0`, or a difference, is negative exactly
        // where the comparison with the other term fails).
        let mut room = [0.0f32; IR_COUNT];
        for (s, room) in room.iter_mut().enumerate() {
            let (vx, vy) = (c.x - self.ox[s], c.y - self.oy[s]);
            let inside_lo = self.lox[s] * vy - self.loy[s] * vx + b;
            let inside_hi = vx * self.hiy[s] - vy * self.hix[s] + b;
            let within = far - (vx * vx + vy * vy);
            let inside = if inside_lo < inside_hi { inside_lo } else { inside_hi };
            *room = if inside < within { inside } else { within };
        }
        // Through memory: the eight rooms are then worked out in one vector, where as values
        // the compiler pairs the x and y of the centre and goes four sensors at a time.
        super::simd::non_negative_bits(&std::hint::black_box(room))
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::super::{GeometricIr, IrCurve, IrNoise};
    use crate::robot::IR_COUNT;
    use crate::sim::sensor::SensorModel;
    use crate::sim::{Body, Model, Pose, Scene, SimRng};
    use crate::world::{BoxObstacle, Cylinder, Point, World};

    /// A field of small boxes and posts, as cluttered as a KSim bitmap: many obstacles
    /// outside each cone, many at its edges.
    fn clutter() -> World {
        let mut w = World::empty(600.0, 600.0);
        let mut rng = SimRng::seed_from_u64(8);
        for _ in 0..400 {
            let center = Point::new(rng.random_range(0.0..600.0), rng.random_range(0.0..600.0));
            if rng.random_range(0..4) == 0 {
                w.cylinders.push(Cylinder { center, radius_mm: rng.random_range(1.0..8.0) });
            } else {
                let angle_deg = if rng.random_range(0..2) == 0 { 0.0 } else { rng.random_range(-90.0..90.0) };
                let (width_mm, height_mm) = (rng.random_range(2.0..30.0), rng.random_range(2.0..30.0));
                w.boxes.push(BoxObstacle { center, width_mm, height_mm, angle_deg });
            }
        }
        w
    }

    #[test]
    fn culled_obstacles_change_no_reading() {
        // Against the read that folds every obstacle within reach into every sensor:
        // the default cone, a narrow one, one wider than a half turn (no wedge test) and a
        // single ray, with noise so that the draws are compared too.
        let narrow = IrCurve { cone_half_angle_deg: 20.0, ..IrCurve::KHEPERA_II };
        let wide = IrCurve { cone_half_angle_deg: 120.0, ..IrCurve::KHEPERA_II };
        let models = [
            (Body::default(), GeometricIr::default()),
            (Body::new(Model::KheperaI), GeometricIr::khepera1()),
            (Body::default(), GeometricIr::new(narrow, IrNoise::CALIBRATED)),
            (Body::default(), GeometricIr::new(wide, IrNoise::NONE)),
        ];
        let world = clutter();
        let mut rng = SimRng::seed_from_u64(21);
        let mut lit = 0;
        for (body, m) in &models {
            let scene = Scene::new(&world, body.scene_reach_mm(m));
            for _ in 0..3000 {
                let pose = Pose {
                    x_mm: rng.random_range(-10.0..610.0),
                    y_mm: rng.random_range(-10.0..610.0),
                    heading_rad: rng.random_range(-3.2..3.2),
                };
                let (mut new, mut old) = ([0; IR_COUNT], [0; IR_COUNT]);
                let mut a = SimRng::seed_from_u64(rng.random());
                let mut b = a.clone();
                m.proximity(&scene, body, &pose, &mut a, &mut new);
                m.unculled(&scene, body, &pose, &mut b, &mut old);
                assert_eq!(new, old, "{pose:?}");
                assert_eq!(a.random::<u64>(), b.random::<u64>(), "the same draws");
                lit += usize::from(new.iter().filter(|&&v| v > 20).count() >= 2);
            }
        }
        assert!(lit > 2_000, "{lit}");
    }
}
