//! Differential-drive kinematics: the exact arc a two-wheeled robot drives in one step, and
//! dead reckoning from its wheels' counters.

use crate::math;
use crate::robot::PULSE_MM;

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

/// Wrap an angle into (-π, π]. An angle already there comes back unchanged, bit for bit.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The pose after driving the wheels at `left_mm_s` and `right_mm_s` for `dt_s` seconds
/// with the wheels `wheel_base_mm` apart: the exact circular arc (a straight line when
/// both wheels turn at the same speed), not an Euler step.
pub fn advance(pose: Pose, left_mm_s: f64, right_mm_s: f64, wheel_base_mm: f64, dt_s: f64) -> Pose {
    advance_from(pose, math::sin_cos(pose.heading_rad), left_mm_s, right_mm_s, wheel_base_mm, dt_s).0
}

/// [`advance`] from a pose whose heading's sine and cosine are `sin_cos` (exactly
/// `pose.heading_rad.sin_cos()`), with the end heading's sine and cosine when the arc has
/// computed them (exactly `heading_rad.sin_cos()` of the pose returned): a step that starts
/// where the last ended then evaluates them once, not twice.
pub fn advance_from(
    pose: Pose,
    (s0, c0): (f64, f64),
    left_mm_s: f64,
    right_mm_s: f64,
    wheel_base_mm: f64,
    dt_s: f64,
) -> (Pose, Option<(f64, f64)>) {
    let v = (left_mm_s + right_mm_s) / 2.0;
    let omega = (right_mm_s - left_mm_s) / wheel_base_mm;
    let dtheta = omega * dt_s;
    let heading = pose.heading_rad + dtheta;
    let wrapped = wrap_angle(heading);
    let (dx, dy, end) = if dtheta.abs() < 1e-9 {
        (v * dt_s * c0, v * dt_s * s0, (wrapped == pose.heading_rad).then_some((s0, c0)))
    } else {
        let (s1, c1) = math::sin_cos(heading);
        let r = v / omega;
        (r * (s1 - s0), r * (c0 - c1), (wrapped == heading).then_some((s1, c1)))
    };
    (Pose { x_mm: pose.x_mm + dx, y_mm: pose.y_mm + dy, heading_rad: wrapped }, end)
}

/// Dead reckoning from a differential-drive robot's position counters (the Khepera's `H`,
/// encoder pulses of [`PULSE_MM`]): each reading's wheel travel since the last drives the
/// exact arc of [`advance`] from the pose so far. The counters are 32-bit and wrap, as the
/// robot's do. Wheel slip is not counted by encoders, so the estimate drifts from the truth.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    pose: Pose,
    wheel_base_mm: f64,
    /// The last counters read; `None` until the first (which then sets the origin).
    counters: Option<(i32, i32)>,
    /// The heading's change since the start, radians, not wrapped: how far it turned in all.
    turned_rad: f64,
}

impl DeadReckoning {
    /// At `start`, wheels `wheel_base_mm` apart; `counters`, the counters before any motion,
    /// or `None` to take the first [`DeadReckoning::update`]'s as the origin.
    pub fn new(start: Pose, wheel_base_mm: f64, counters: Option<(i32, i32)>) -> Self {
        Self { pose: start, wheel_base_mm, counters, turned_rad: 0.0 }
    }

    /// Move by what the counters say since the last reading; what each wheel turned,
    /// pulses (left, right; 0 at the origin's reading).
    pub fn update(&mut self, counters: (i32, i32)) -> (f64, f64) {
        let last = self.counters.replace(counters).unwrap_or(counters);
        let turned = (f64::from(counters.0.wrapping_sub(last.0)), f64::from(counters.1.wrapping_sub(last.1)));
        let (left_mm, right_mm) = (turned.0 * PULSE_MM, turned.1 * PULSE_MM);
        // Millimetres over one second are millimetres per second: the reading's arc.
        self.pose = advance(self.pose, left_mm, right_mm, self.wheel_base_mm, 1.0);
        self.turned_rad += (right_mm - left_mm) / self.wheel_base_mm;
        turned
    }

    /// The pose now.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The total turn since the start, radians (counter-clockwise positive, not wrapped).
    pub fn turned_rad(&self) -> f64 {
        self.turned_rad
    }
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
    fn dead_reckoning_follows_the_counters_and_their_wrap() {
        // A full turn: each wheel travels π · 53 mm, in opposite directions.
        let mut d = DeadReckoning::new(O, 53.0, None);
        assert_eq!(d.update((100, -40)), (0.0, 0.0), "the first reading is the origin");
        let half = (PI * 53.0 / PULSE_MM / 2.0).round() as i32;
        for k in 1..=20 {
            d.update((100 - half * k / 10, -40 + half * k / 10));
        }
        assert!((d.turned_rad() - std::f64::consts::TAU).abs() < 1e-3, "{}", d.turned_rad());
        assert!(d.pose().x_mm.abs() < 1e-9 && d.pose().y_mm.abs() < 1e-9);
        // 120 pulses back on both wheels: 10 mm behind.
        let turned = d.update((100 - 2 * half - 120, -40 + 2 * half - 120));
        assert_eq!(turned, (-120.0, -120.0));
        assert!((d.pose().x_mm + 10.0).abs() < 0.02, "{:?}", d.pose());
        // Counters wrap at 32 bits.
        let mut w = DeadReckoning::new(O, 53.0, Some((i32::MAX - 5, 0)));
        assert_eq!(w.update((i32::MIN + 6, 12)), (12.0, 12.0));
        assert!((w.pose().x_mm - 1.0).abs() < 1e-9, "{:?}", w.pose());
    }

    #[test]
    fn an_arc_gives_its_end_headings_sine_and_cosine() {
        // Turning, straight, and across ±π: when given, exactly those of the end heading.
        for (from, l, r) in
            [(0.3, 10.0, 30.0), (-0.2, 50.0, 50.0), (3.1, 10.0, 40.0), (-3.1, 40.0, 10.0), (1.0, 0.0, 0.0)]
        {
            let start = Pose { heading_rad: from, ..O };
            let (p, end) = advance_from(start, math::sin_cos(from), l, r, 53.0, 0.1);
            assert_eq!(p, advance(start, l, r, 53.0, 0.1));
            if let Some(sc) = end {
                assert_eq!(sc, math::sin_cos(p.heading_rad), "{from} {l} {r}");
            }
            assert_eq!(end.is_some(), l != r && p.heading_rad.abs() < 3.0 || l == r && from == p.heading_rad);
        }
    }

    #[test]
    fn headings_wrap() {
        assert_eq!(wrap_angle(0.1 + 0.2), 0.1 + 0.2, "a heading in range is kept, bit for bit");
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-12);
    }
}
