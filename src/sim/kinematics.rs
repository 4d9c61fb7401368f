//! Differential-drive kinematics: the exact arc a two-wheeled robot drives in one step.

/// The robot's pose in the world: centre in mm (x right, y up), heading in radians
/// counter-clockwise from +x. f64, so thousands of steps do not accumulate rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Heading, radians counter-clockwise from +x, kept in (-π, π].
    pub heading_rad: f64,
}

/// Wrap an angle into (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The pose after driving the wheels at `left_mm_s` and `right_mm_s` for `dt_s` seconds
/// with the wheels `wheel_base_mm` apart: the exact circular arc (a straight line when
/// both wheels turn at the same speed), not an Euler step.
pub fn advance(pose: Pose, left_mm_s: f64, right_mm_s: f64, wheel_base_mm: f64, dt_s: f64) -> Pose {
    let v = (left_mm_s + right_mm_s) / 2.0;
    let omega = (right_mm_s - left_mm_s) / wheel_base_mm;
    let dtheta = omega * dt_s;
    let (s0, c0) = pose.heading_rad.sin_cos();
    let (dx, dy) = if dtheta.abs() < 1e-9 {
        (v * dt_s * c0, v * dt_s * s0)
    } else {
        let (s1, c1) = (pose.heading_rad + dtheta).sin_cos();
        let r = v / omega;
        (r * (s1 - s0), r * (c0 - c1))
    };
    Pose { x_mm: pose.x_mm + dx, y_mm: pose.y_mm + dy, heading_rad: wrap_angle(pose.heading_rad + dtheta) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    const O: Pose = Pose { x_mm: 0.0, y_mm: 0.0, heading_rad: 0.0 };

    #[test]
    fn straight_line() {
        let p = advance(Pose { heading_rad: FRAC_PI_2, ..O }, 80.0, 80.0, 53.0, 0.1);
        assert!(p.x_mm.abs() < 1e-12 && (p.y_mm - 8.0).abs() < 1e-12 && (p.heading_rad - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn rotation_in_place() {
        // Wheels ±v: ω = 2v / b; the centre does not move.
        let p = advance(O, -26.5, 26.5, 53.0, 0.1);
        assert!(p.x_mm.abs() < 1e-12 && p.y_mm.abs() < 1e-12);
        assert!((p.heading_rad - 0.1).abs() < 1e-12);
    }

    #[test]
    fn arc_matches_the_circle() {
        // Left wheel still: the robot pivots about the left wheel, radius b/2 for the centre.
        let b = 53.0;
        let quarter = b / 2.0 * FRAC_PI_2 * 2.0; // right wheel travels a quarter of a circle of radius b
        let p = advance(O, 0.0, quarter, b, 1.0);
        assert!((p.heading_rad - FRAC_PI_2).abs() < 1e-12);
        assert!((p.x_mm - b / 2.0).abs() < 1e-9 && (p.y_mm - b / 2.0).abs() < 1e-9);
        // Many small steps give the same end point as one big step.
        let mut q = O;
        for _ in 0..1000 {
            q = advance(q, 10.0, 30.0, b, 0.01);
        }
        let one = advance(O, 10.0, 30.0, b, 10.0);
        assert!((q.x_mm - one.x_mm).abs() < 1e-6 && (q.y_mm - one.y_mm).abs() < 1e-6);
    }

    #[test]
    fn headings_wrap() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
    }
}
