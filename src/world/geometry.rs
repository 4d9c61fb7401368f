//! Exact clearance queries on the world model (no acceleration structure): used to validate
//! start locations and to find free places. The simulator has its own fast geometry.

use super::model::{BoxObstacle, Point, World};
use crate::math;

/// Signed distance from `p` to a rectangle centred at `c` with half extents `hw`, `hh`,
/// rotated `angle_deg`: positive outside, negative inside, mm.
pub fn rect_signed_distance_mm(p: Point, c: Point, hw: f64, hh: f64, angle_deg: f64) -> f64 {
    let (s, co) = math::sin_cos(angle_deg.to_radians());
    let (dx, dy) = (p.x_mm - c.x_mm, p.y_mm - c.y_mm);
    // Rotate into the rectangle's frame.
    let lx = (co * dx + s * dy).abs() - hw;
    let ly = (-s * dx + co * dy).abs() - hh;
    let outside = math::hypot(lx.max(0.0), ly.max(0.0));
    outside + lx.max(ly).min(0.0)
}

/// A wall as the rectangle it occupies.
pub fn wall_as_box(a: Point, b: Point, thickness_mm: f64) -> BoxObstacle {
    let (dx, dy) = (b.x_mm - a.x_mm, b.y_mm - a.y_mm);
    BoxObstacle {
        center: Point::new((a.x_mm + b.x_mm) / 2.0, (a.y_mm + b.y_mm) / 2.0),
        width_mm: math::hypot(dx, dy),
        height_mm: thickness_mm,
        angle_deg: math::atan2(dy, dx).to_degrees(),
    }
}

/// Distance from `p` to the nearest obstacle surface or outer wall, mm; zero or negative
/// when `p` is inside an obstacle or outside the arena.
pub fn clearance_mm(world: &World, p: Point) -> f64 {
    let a = world.arena;
    let mut best = p.x_mm.min(p.y_mm).min(a.width_mm - p.x_mm).min(a.height_mm - p.y_mm);
    for w in &world.walls {
        let b = wall_as_box(w.a, w.b, w.thickness_mm);
        best = best.min(box_distance(p, &b));
    }
    for b in &world.boxes {
        best = best.min(box_distance(p, b));
    }
    for c in &world.cylinders {
        let d = math::hypot(p.x_mm - c.center.x_mm, p.y_mm - c.center.y_mm) - c.radius_mm;
        best = best.min(d);
    }
    best
}

fn box_distance(p: Point, b: &BoxObstacle) -> f64 {
    rect_signed_distance_mm(p, b.center, b.width_mm / 2.0, b.height_mm / 2.0, b.angle_deg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::model::World;

    #[test]
    fn rectangle_distance_outside_inside_and_rotated() {
        let c = Point::new(0.0, 0.0);
        assert!((rect_signed_distance_mm(Point::new(5.0, 0.0), c, 2.0, 1.0, 0.0) - 3.0).abs() < 1e-12);
        assert!((rect_signed_distance_mm(Point::new(0.0, 0.0), c, 2.0, 1.0, 0.0) + 1.0).abs() < 1e-12);
        assert!((rect_signed_distance_mm(Point::new(5.0, 5.0), c, 2.0, 1.0, 0.0) - 5.0).abs() < 1e-12);
        // Rotated 90 degrees: the long side is now along y.
        assert!((rect_signed_distance_mm(Point::new(0.0, 5.0), c, 2.0, 1.0, 90.0) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn clearance_counts_outer_walls_and_obstacles() {
        let mut w = World::empty(1000.0, 500.0);
        assert!((clearance_mm(&w, Point::new(100.0, 250.0)) - 100.0).abs() < 1e-12);
        w.walls.push(crate::world::model::Wall {
            a: Point::new(200.0, 0.0),
            b: Point::new(200.0, 400.0),
            thickness_mm: 10.0,
        });
        assert!((clearance_mm(&w, Point::new(150.0, 250.0)) - 45.0).abs() < 1e-9);
        assert!(clearance_mm(&w, Point::new(-1.0, 250.0)) < 0.0);
    }
}
