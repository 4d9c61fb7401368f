//! Collisions: the body never ends up inside an obstacle. A step's motion is followed in
//! short pieces along its arc; at the first piece that would overlap, the robot is put at
//! the last free point of the arc (found by bisection) and the step counts as a hit.

use parry2d::math::Vector;

use super::{Pose, Scene, kinematics::advance};

/// Longest piece of motion checked at once, mm: far below the scene's reach, so no thin
/// obstacle can be jumped over.
const PIECE_MM: f64 = 4.0;
/// Bisection steps at a contact: resolves the contact point to ~PIECE_MM / 2^12.
const BISECTIONS: u32 = 12;

/// Whether a body of radius `radius_mm` at `pose` overlaps nothing.
#[inline]
pub fn is_free(scene: &Scene, pose: &Pose, radius_mm: f32) -> bool {
    scene.clearance_mm(Vector::new(pose.x_mm as f32, pose.y_mm as f32)) >= radius_mm
}

/// Drive from `from` with wheel speeds `left_mm_s`, `right_mm_s` for `dt_s`; returns the
/// pose reached and whether the motion was stopped by a contact. `from` must be free.
pub fn move_body(
    scene: &Scene,
    from: Pose,
    left_mm_s: f64,
    right_mm_s: f64,
    wheel_base_mm: f64,
    radius_mm: f32,
    dt_s: f64,
) -> (Pose, bool) {
    let to = advance(from, left_mm_s, right_mm_s, wheel_base_mm, dt_s);
    // The centre's path length (arc or straight); a pure rotation needs no check: the body is round.
    let path_mm = (left_mm_s + right_mm_s).abs() / 2.0 * dt_s;
    if path_mm == 0.0 {
        return (to, false);
    }
    let pieces = (path_mm / PIECE_MM).ceil().max(1.0) as u32;
    let at = |t: f64| advance(from, left_mm_s, right_mm_s, wheel_base_mm, dt_s * t);
    let mut free_t = 0.0;
    for n in 1..=pieces {
        let t = f64::from(n) / f64::from(pieces);
        let p = if n == pieces { to } else { at(t) };
        if !is_free(scene, &p, radius_mm) {
            let (mut lo, mut hi) = (free_t, t);
            for _ in 0..BISECTIONS {
                let mid = (lo + hi) / 2.0;
                if is_free(scene, &at(mid), radius_mm) { lo = mid } else { hi = mid }
            }
            return (if lo == 0.0 { from } else { at(lo) }, true);
        }
        free_t = t;
    }
    (to, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    #[test]
    fn driving_into_a_wall_stops_at_contact() {
        let scene = Scene::new(&World::empty(300.0, 300.0), 100.0);
        let from = Pose { x_mm: 250.0, y_mm: 150.0, heading_rad: 0.0 };
        let (p, hit) = move_body(&scene, from, 200.0, 200.0, 53.0, 35.0, 0.1);
        assert!(hit);
        assert!(p.x_mm <= 265.0 + 1e-6 && p.x_mm > 264.99, "{p:?}");
        assert!(is_free(&scene, &p, 35.0));
        // Backing away is free again.
        let (q, hit) = move_body(&scene, p, -100.0, -100.0, 53.0, 35.0, 0.1);
        assert!(!hit && (q.x_mm - (p.x_mm - 10.0)).abs() < 1e-9);
        // Turning in place at the contact is allowed.
        let (r, hit) = move_body(&scene, p, -50.0, 50.0, 53.0, 35.0, 0.1);
        assert!(!hit && r.x_mm == p.x_mm);
    }
}
