//! Collisions: the body never ends up inside an obstacle. A step's motion follows its arc
//! by conservative advancement: from a point whose clearance is c, the body can move c − r
//! along the arc without touching anything. When the free space left shrinks below
//! [`CONTACT_MM`] before the arc's end, the robot stops there, in contact, and the step
//! counts as a hit.

use crate::math;
use parry2d::math::Vector;

use super::{Pose, Scene, kinematics::advance_from};

/// Gap at which the body counts as touching, mm.
pub const CONTACT_MM: f32 = 0.01;
/// How far a touching body tries to move to see whether it is leaving the contact, mm.
const PROBE_MM: f64 = 0.05;
/// Most advancement steps in one motion (the gap shrinks geometrically near a contact).
const MAX_ADVANCES: u32 = 64;

/// Whether a body of radius `radius_mm` at `pose` overlaps nothing.
#[inline]
pub fn is_free(scene: &Scene, pose: &Pose, radius_mm: f32) -> bool {
    clearance(scene, pose) >= radius_mm
}

#[inline]
fn clearance(scene: &Scene, pose: &Pose) -> f32 {
    scene.clearance_mm(Vector::new(pose.x_mm as f32, pose.y_mm as f32))
}

/// Drive from `from` with wheel speeds `left_mm_s`, `right_mm_s` for `dt_s`; returns the
/// pose reached and whether the motion was stopped by a contact. `from` must be free, and
/// `from_clearance_mm` is its clearance ([`Scene::clearance_mm`]): when the whole path is
/// shorter than the free space around the body, no further query is needed.
#[allow(clippy::too_many_arguments)]
pub fn move_body(
    scene: &Scene,
    from: Pose,
    from_clearance_mm: f32,
    left_mm_s: f64,
    right_mm_s: f64,
    wheel_base_mm: f64,
    radius_mm: f32,
    dt_s: f64,
) -> (Pose, bool) {
    let moved = move_body_among(
        |p: &Pose| clearance(scene, p),
        from,
        math::sin_cos(from.heading_rad),
        from_clearance_mm,
        left_mm_s,
        right_mm_s,
        wheel_base_mm,
        radius_mm,
        dt_s,
    );
    (moved.to, moved.hit)
}

/// Where a motion ended ([`move_body_among`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moved {
    /// The pose reached.
    pub to: Pose,
    /// Whether the motion was stopped by a contact.
    pub hit: bool,
    /// The sine and cosine of `to`'s heading when the motion computed them (exactly
    /// `to.heading_rad.sin_cos()`), for the next motion.
    pub to_sin_cos: Option<(f64, f64)>,
}

/// [`move_body`] against any obstacles: `clearance` gives the distance from a pose's centre
/// to the nearest obstacle, mm, as [`Scene::clearance_mm`] does for the world's (a team adds
/// the other robots' bodies). `from_clearance_mm` is `clearance(&from)`, `from_sin_cos`
/// exactly `from.heading_rad.sin_cos()` (see [`advance_from`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn move_body_among(
    clearance: impl Fn(&Pose) -> f32,
    from: Pose,
    from_sin_cos: (f64, f64),
    from_clearance_mm: f32,
    left_mm_s: f64,
    right_mm_s: f64,
    wheel_base_mm: f64,
    radius_mm: f32,
    dt_s: f64,
) -> Moved {
    let advance = |dt_s: f64| advance_from(from, from_sin_cos, left_mm_s, right_mm_s, wheel_base_mm, dt_s);
    let (to, to_sin_cos) = advance(dt_s);
    let whole = Moved { to, hit: false, to_sin_cos };
    // The centre's path length along the arc; a pure rotation needs no check (round body).
    let path_mm = (left_mm_s + right_mm_s).abs() / 2.0 * dt_s;
    let mut gap = f64::from(from_clearance_mm - radius_mm);
    if path_mm <= gap {
        return whole;
    }
    let (mut done_mm, mut at) = (0.0, from);
    for _ in 0..MAX_ADVANCES {
        if gap < f64::from(CONTACT_MM) {
            // Touching: go on only if the motion leads away from the contact.
            let probe_mm = (done_mm + PROBE_MM).min(path_mm);
            let probe = advance(dt_s * probe_mm / path_mm).0;
            let probe_gap = f64::from(clearance(&probe) - radius_mm);
            if probe_gap <= gap {
                break;
            }
            (done_mm, at, gap) = (probe_mm, probe, probe_gap);
            if done_mm >= path_mm {
                return whole;
            }
            continue;
        }
        // Stop half the contact distance short: f32 rounding never puts the body inside.
        done_mm += gap - f64::from(CONTACT_MM) / 2.0;
        if done_mm >= path_mm {
            return whole;
        }
        at = advance(dt_s * done_mm / path_mm).0;
        gap = f64::from(clearance(&at) - radius_mm);
        if gap >= path_mm - done_mm {
            return whole;
        }
    }
    Moved { to: at, hit: true, to_sin_cos: None }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    #[test]
    fn sliding_along_a_wall_is_free_and_fast_motion_cannot_tunnel() {
        let mut w = World::empty(1000.0, 300.0);
        w.walls.push(crate::world::Wall {
            a: crate::world::Point::new(500.0, 0.0),
            b: crate::world::Point::new(500.0, 300.0),
            thickness_mm: 1.0,
        });
        let scene = Scene::new(&w, 100.0);
        let c = |p: &Pose| scene.clearance_mm(Vector::new(p.x_mm as f32, p.y_mm as f32));
        // 2 mm from the outer wall, driving along it.
        let from = Pose { x_mm: 200.0, y_mm: 37.0, heading_rad: 0.0 };
        let (p, hit) = move_body(&scene, from, c(&from), 83.0, 83.0, 53.0, 35.0, 0.1);
        assert!(!hit && (p.x_mm - 208.3).abs() < 1e-9);
        // 1 m/s at a 1 mm wall: stops at it, not behind it.
        let from = Pose { x_mm: 400.0, y_mm: 150.0, heading_rad: 0.0 };
        let (p, hit) = move_body(&scene, from, c(&from), 1000.0, 1000.0, 53.0, 35.0, 0.1);
        assert!(hit && p.x_mm < 464.5 && p.x_mm > 464.4, "{p:?}");
    }

    #[test]
    fn driving_into_a_wall_stops_at_contact() {
        let scene = Scene::new(&World::empty(300.0, 300.0), 100.0);
        let from = Pose { x_mm: 250.0, y_mm: 150.0, heading_rad: 0.0 };
        let c = |p: &Pose| scene.clearance_mm(Vector::new(p.x_mm as f32, p.y_mm as f32));
        let (p, hit) = move_body(&scene, from, c(&from), 200.0, 200.0, 53.0, 35.0, 0.1);
        assert!(hit);
        assert!(p.x_mm < 265.0 && p.x_mm > 264.98, "{p:?}");
        assert!(is_free(&scene, &p, 35.0));
        // Backing away is free again.
        let (q, hit) = move_body(&scene, p, c(&p), -100.0, -100.0, 53.0, 35.0, 0.1);
        assert!(!hit && (q.x_mm - (p.x_mm - 10.0)).abs() < 1e-9);
        // Turning in place at the contact is allowed.
        let (r, hit) = move_body(&scene, p, c(&p), -50.0, 50.0, 53.0, 35.0, 0.1);
        assert!(!hit && r.x_mm == p.x_mm);
    }
}
