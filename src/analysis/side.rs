//! Which side of the robot a wall is on, measured from the geometry, not from the sensors:
//! the sensor model (fitted rays or real-robot tables) must not decide what the robot did.
//!
//! A side is a 90° sector: the right side spans bearings 45°..135° clockwise from the
//! heading, the left side the same counter-clockwise. The side is *in contact* when an
//! obstacle's nearest point to the robot's centre lies within the contact distance of the
//! body's edge and in that side's sector. Exact (every obstacle is convex, so its nearest
//! point is one point), and a wall straight ahead is on neither side: a fan of rays over the
//! same sectors would see a wall the body presses head-on against within 15 mm of the body
//! at ±45° and call it contact on both sides. A wall beside the robot counts as long as the
//! robot runs along it within 45° (its nearest point is then within 45° of abeam).

use parry2d::math::Vector;

use crate::math;
use crate::sim::kinematics::wrap_angle;
use crate::sim::{Pose, Scene};

/// Where a side's sector begins, degrees of bearing from the heading (towards that side).
pub const SIDE_FROM_DEG: f64 = 45.0;

/// Where a side's sector ends, degrees of bearing from the heading (towards that side).
pub const SIDE_TO_DEG: f64 = 135.0;

/// Which sides have an obstacle within the contact distance of the body's edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SideContact {
    /// The right side (clockwise from the heading).
    pub right: bool,
    /// The left side (counter-clockwise from the heading).
    pub left: bool,
}

/// The side-contact probe of one body in one scene.
#[derive(Debug, Clone)]
pub struct SideProbe<'a> {
    scene: &'a Scene,
    /// Body radius + contact distance: how far from the centre an obstacle counts, mm.
    look_mm: f32,
    /// Whether the scene's grid lists every obstacle within `look_mm` (else all are tried).
    grid_suffices: bool,
}

impl<'a> SideProbe<'a> {
    /// A probe for a body of `radius_mm` that counts obstacles within `contact_mm` of its edge.
    /// Any contact distance works: beyond the scene's reach the probe tries every obstacle.
    pub fn new(scene: &'a Scene, radius_mm: f32, contact_mm: f64) -> Self {
        let look_mm = radius_mm + contact_mm as f32;
        Self { scene, look_mm, grid_suffices: scene.reach_mm() >= look_mm }
    }

    /// The sides in contact for a body at `pose`.
    pub fn contact(&self, pose: &Pose) -> SideContact {
        let centre = Vector::new(pose.x_mm as f32, pose.y_mm as f32);
        let obstacles = self.scene.obstacles();
        let mut out = SideContact::default();
        let mut check = |i: usize| {
            let o = &obstacles[i];
            if o.distance_mm(centre) > self.look_mm {
                return;
            }
            let d = o.nearest_point(centre) - centre;
            let bearing_deg = wrap_angle(math::atan2(f64::from(d.y), f64::from(d.x)) - pose.heading_rad).to_degrees();
            let abeam = (SIDE_FROM_DEG..=SIDE_TO_DEG).contains(&bearing_deg.abs());
            out.right |= abeam && bearing_deg < 0.0;
            out.left |= abeam && bearing_deg > 0.0;
        };
        if self.grid_suffices {
            // Nothing within the look distance at all: the common case, one query.
            if self.scene.clearance_mm(centre) > self.look_mm {
                return out;
            }
            self.scene.near(centre).iter().for_each(|&i| check(i as usize));
        } else {
            (0..obstacles.len()).for_each(check);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Point, Wall, World};

    fn corridor() -> Scene {
        // A wall along y = 300 (295..305) across the arena.
        let mut w = World::empty(1000.0, 600.0);
        w.walls.push(Wall { a: Point::new(0.0, 300.0), b: Point::new(1000.0, 300.0), thickness_mm: 10.0 });
        Scene::new(&w, 85.0)
    }

    #[test]
    fn a_wall_on_the_right_is_right_contact() {
        let scene = corridor();
        let probe = SideProbe::new(&scene, 35.0, 30.0);
        // Heading west just above the wall: the wall (top face y 305) is on the left; heading
        // east it is on the right. Gap: 360 − 305 − 35 = 20 mm.
        let east = Pose { x_mm: 500.0, y_mm: 360.0, heading_rad: 0.0 };
        assert_eq!(probe.contact(&east), SideContact { right: true, left: false });
        let west = Pose { heading_rad: std::f64::consts::PI, ..east };
        assert_eq!(probe.contact(&west), SideContact { right: false, left: true });
        // Pressing head-on against the wall: it is ahead, on neither side.
        let south = Pose { y_mm: 340.0, heading_rad: -std::f64::consts::FRAC_PI_2, ..east };
        assert_eq!(probe.contact(&south), SideContact::default());
        // Running along it at 40° towards it still counts; at 50°, no longer.
        let at = |deg: f64| Pose { heading_rad: -deg.to_radians(), ..east };
        assert_eq!(probe.contact(&at(40.0)), SideContact { right: true, left: false });
        assert_eq!(probe.contact(&at(50.0)), SideContact::default());
        // 40 mm from the edge is not contact at 30 mm, and is at 45 mm (beyond the scene's
        // reach, through the all-obstacles path).
        let far = Pose { y_mm: 380.0, ..east };
        assert_eq!(probe.contact(&far), SideContact::default());
        let wide = SideProbe::new(&scene, 35.0, 60.0);
        assert_eq!(wide.contact(&far), SideContact { right: true, left: false });
    }
}
