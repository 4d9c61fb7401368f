//! Measures of a group of robots at one instant: where its centre is, how spread it is, how
//! well its headings agree, and how many robots stand together.
//!
//! These are the usual measures of collective robotics (aggregation and flocking, e.g.
//! Reynolds' boids and the swarm-robotics literature): the spread is the *group radius*, the
//! radius of the smallest circle around the centroid that holds every robot's centre; the
//! agreement of headings is the *alignment*, the length of the mean of the robots' unit heading
//! vectors (1 when all face the same way, near 0 when they face every way); a *cluster* is a
//! set of robots linked by chains of neighbours closer than a link distance. How fast the
//! group travels is its *centre's travel* ([`CentreTravel`]): the centroid's displacement over
//! the last few seconds, not its path, so that robots circling in place, whose centroid
//! jitters but goes nowhere, do not count as travelling.
//!
//! Pure: functions of poses, used alike by fitness (during evolution) and by `analyze`.

use std::collections::VecDeque;

use crate::math;
use crate::sim::Pose;

/// Default link distance of [`largest_cluster`], mm, centre to centre: two Khepera II body
/// diameters (2 × 70 mm), so two robots with a gap of at most one body between them stand
/// together, as close as their IR sensors see each other clearly.
pub const DEFAULT_LINK_MM: f64 = 140.0;

/// One instant of a group: its centre, spread and alignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupState {
    /// The centroid of the robots' centres, mm.
    pub centre_mm: (f64, f64),
    /// The largest distance of a robot's centre from [`GroupState::centre_mm`], mm: every
    /// robot is within this radius of the centre. 0 for one robot.
    pub radius_mm: f64,
    /// The length of the mean unit heading vector, in [0, 1]: 1 when every robot faces the
    /// same way. 1 for one robot.
    pub alignment: f64,
}

impl GroupState {
    /// The state of the group of robots at `poses`; `None` for no robots.
    pub fn of(poses: &[Pose]) -> Option<Self> {
        if poses.is_empty() {
            return None;
        }
        let n = poses.len() as f64;
        let (sx, sy) = poses.iter().fold((0.0, 0.0), |(x, y), p| (x + p.x_mm, y + p.y_mm));
        let centre_mm = (sx / n, sy / n);
        let radius_mm =
            poses.iter().map(|p| math::hypot(p.x_mm - centre_mm.0, p.y_mm - centre_mm.1)).fold(0.0, f64::max);
        let (hx, hy) =
            poses.iter().fold((0.0, 0.0), |(x, y), p| (x + math::cos(p.heading_rad), y + math::sin(p.heading_rad)));
        let alignment = math::hypot(hx / n, hy / n).min(1.0);
        Some(Self { centre_mm, radius_mm, alignment })
    }
}

/// The window of `analyze`'s `centre_speed`, steps: the centre's speed is its displacement over
/// the last 50 steps (5 s of 100 ms steps): long next to a robot circling in place, whose
/// centroid comes back where it was, short next to a group's journey across a hall (a Khepera
/// at full speed, 80 mm/s, crosses 2 m in 25 s).
pub const CENTRE_WINDOW_STEPS: usize = 50;

/// A window longer than a lap, steps (20 s): the window of `analyze`'s `centre_speed_20s`. A
/// team circling in step on circles of 250 to 330 mm (a lap of 10 to 14 s at 0.65 to 0.85 of
/// full speed) moves its centre at most a circle's diameter over it, under 0.21 of the 1600 mm
/// full speed covers; a group that travels keeps its speed.
pub const LONG_CENTRE_WINDOW_STEPS: usize = 200;

/// The speed of a group's centre, step by step: after step t with centre c_t,
/// S_t = ‖c_t − c_{t−w}‖ / (w · v · Δt), w = min(t, W) with W the window (e.g.
/// [`CENTRE_WINDOW_STEPS`]), v · Δt the distance of a step at full speed: the centroid's mean
/// speed over the last w steps as a share of full speed (1 for a group that moved as one body
/// at full speed straight ahead over them; near 0 for one that stays, whatever its robots do).
#[derive(Debug, Clone, PartialEq)]
pub struct CentreTravel {
    /// v · Δt, mm.
    full_step_mm: f64,
    /// W, steps (at least 1).
    window_steps: usize,
    /// c_{t−w} .. c_{t−1}, oldest first (c_0 the start's).
    centres_mm: VecDeque<(f64, f64)>,
}

impl CentreTravel {
    /// A group whose centre starts at `start_mm` (c_0), full speed `full_step_mm` per step, its
    /// speed taken over windows of `window_steps` steps (0 counts as 1).
    pub fn new(start_mm: (f64, f64), full_step_mm: f64, window_steps: usize) -> Self {
        let window_steps = window_steps.max(1);
        let mut centres_mm = VecDeque::with_capacity(window_steps + 1);
        centres_mm.push_back(start_mm);
        Self { full_step_mm, window_steps, centres_mm }
    }

    /// S_t of the next step t, whose centre is `centre_mm` (≥ 0; may exceed 1 only if the
    /// centroid outran full speed; 0 when full speed is 0).
    pub fn step(&mut self, centre_mm: (f64, f64)) -> f64 {
        let w = self.centres_mm.len();
        let base = self.centres_mm.front().copied().unwrap_or(centre_mm);
        if w == self.window_steps {
            self.centres_mm.pop_front();
        }
        self.centres_mm.push_back(centre_mm);
        let full_mm = self.full_step_mm * w as f64;
        if full_mm > 0.0 { math::hypot(centre_mm.0 - base.0, centre_mm.1 - base.1) / full_mm } else { 0.0 }
    }
}

/// The number of robots in the largest cluster: robots are linked when their centres are at
/// most `link_mm` apart, and a cluster is a set linked by chains of such links (single
/// linkage). 0 for no robots, 1 when no two robots are linked.
pub fn largest_cluster(poses: &[Pose], link_mm: f64) -> usize {
    // Union-find over at most a few hundred robots: O(n²) pairs is nothing next to a step.
    let mut parent: Vec<usize> = (0..poses.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in 0..poses.len() {
        for j in i + 1..poses.len() {
            let d = math::hypot(poses[i].x_mm - poses[j].x_mm, poses[i].y_mm - poses[j].y_mm);
            if d <= link_mm {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    let mut sizes = vec![0usize; poses.len()];
    for i in 0..poses.len() {
        let r = root(&mut parent, i);
        sizes[r] += 1;
    }
    sizes.into_iter().max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn at(x_mm: f64, y_mm: f64, heading_rad: f64) -> Pose {
        Pose { x_mm, y_mm, heading_rad }
    }

    #[test]
    fn no_robots_have_no_state_and_no_cluster() {
        assert_eq!(GroupState::of(&[]), None);
        assert_eq!(largest_cluster(&[], DEFAULT_LINK_MM), 0);
    }

    #[test]
    fn one_robot_is_its_own_aligned_group() {
        let g = GroupState::of(&[at(10.0, 20.0, 1.0)]).unwrap();
        assert_eq!(g.centre_mm, (10.0, 20.0));
        assert_eq!(g.radius_mm, 0.0);
        assert!((g.alignment - 1.0).abs() < 1e-12);
    }

    #[test]
    fn radius_is_the_farthest_robot_from_the_centroid() {
        // A square of side 200 centred on (100, 100), plus its centre: the corners are
        // 100·√2 from the centroid.
        let poses =
            [at(0.0, 0.0, 0.0), at(200.0, 0.0, 0.0), at(0.0, 200.0, 0.0), at(200.0, 200.0, 0.0), at(100.0, 100.0, 0.0)];
        let g = GroupState::of(&poses).unwrap();
        assert!((g.centre_mm.0 - 100.0).abs() < 1e-9 && (g.centre_mm.1 - 100.0).abs() < 1e-9);
        assert!((g.radius_mm - 100.0 * 2f64.sqrt()).abs() < 1e-9);
        assert!((g.alignment - 1.0).abs() < 1e-12, "all face +x");
    }

    #[test]
    fn opposite_headings_cancel_and_a_spread_is_in_between() {
        let g = GroupState::of(&[at(0.0, 0.0, 0.0), at(0.0, 0.0, PI)]).unwrap();
        assert!(g.alignment < 1e-12);
        let four = [0.0, PI / 2.0, PI, -PI / 2.0].map(|h| at(0.0, 0.0, h));
        assert!(GroupState::of(&four).unwrap().alignment < 1e-12);
        // Two at 0 and one at π/2: mean vector (2/3, 1/3).
        let g = GroupState::of(&[at(0.0, 0.0, 0.0), at(0.0, 0.0, 0.0), at(0.0, 0.0, PI / 2.0)]).unwrap();
        assert!((g.alignment - (5f64).sqrt() / 3.0).abs() < 1e-12);
    }

    #[test]
    fn the_centre_travel_is_a_displacement_over_the_window_not_a_path() {
        let w = CENTRE_WINDOW_STEPS;
        // A centre that jumps 8 mm back and forth (t odd: at y = 8): S_t = 8 / (8 t) at odd
        // t ≤ W (its base is still c_0), 0 at even t; from t = W + 1 the base c_{t−W} is where
        // the centre is again.
        let mut jitter = CentreTravel::new((0.0, 0.0), 8.0, w);
        for t in 1..=3 * w {
            let s = jitter.step((0.0, if t % 2 == 1 { 8.0 } else { 0.0 }));
            let expected = if t % 2 == 1 && t <= w { 1.0 / t as f64 } else { 0.0 };
            assert!((s - expected).abs() < 1e-12, "step {t}: {s} vs {expected}");
        }
        // Half speed straight on: 1/2 at every step, within the window and beyond it.
        let mut travel = CentreTravel::new((10.0, 0.0), 8.0, w);
        for t in 1..=2 * w {
            assert!((travel.step((10.0 + 4.0 * t as f64, 0.0)) - 0.5).abs() < 1e-12);
        }
        // A circle of 50 steps at full speed: back at its start after W steps.
        let r_mm = 8.0 * w as f64 / (2.0 * PI);
        let mut circle = CentreTravel::new((r_mm, 0.0), 8.0, w);
        let mut s = 0.0;
        for t in 1..=w {
            let a = 2.0 * PI * t as f64 / w as f64;
            s = circle.step((r_mm * math::cos(a), r_mm * math::sin(a)));
        }
        assert!(s < 1e-9, "{s}");
        assert_eq!(CentreTravel::new((0.0, 0.0), 0.0, w).step((5.0, 0.0)), 0.0);
    }

    #[test]
    fn a_window_longer_than_a_lap_pays_a_circling_centre_nothing() {
        // A centre on a circle of radius 100 mm, a lap every 100 steps: over 50 steps it moves
        // half a lap, the diameter; over 200, two laps, nothing. A straight path keeps its speed.
        let lap = 100;
        let on_circle = |t: usize| {
            let a = 2.0 * PI * t as f64 / lap as f64;
            (100.0 * math::cos(a), 100.0 * math::sin(a))
        };
        let mut short = CentreTravel::new(on_circle(0), 8.0, CENTRE_WINDOW_STEPS);
        let mut long = CentreTravel::new(on_circle(0), 8.0, LONG_CENTRE_WINDOW_STEPS);
        let mut straight = CentreTravel::new((0.0, 0.0), 8.0, LONG_CENTRE_WINDOW_STEPS);
        for t in 1..=3 * LONG_CENTRE_WINDOW_STEPS {
            let (s, l) = (short.step(on_circle(t)), long.step(on_circle(t)));
            let ahead = straight.step((6.0 * t as f64, 0.0));
            assert!((ahead - 0.75).abs() < 1e-12, "step {t}: {ahead}");
            if t >= LONG_CENTRE_WINDOW_STEPS {
                assert!((s - 200.0 / (8.0 * 50.0)).abs() < 1e-9, "step {t}: {s}");
                assert!(l < 1e-9, "step {t}: {l}");
            }
        }
        // A window of 0 steps is one of 1: the last step's displacement.
        let mut one = CentreTravel::new((0.0, 0.0), 8.0, 0);
        assert_eq!((one.step((4.0, 0.0)), one.step((4.0, 0.0))), (0.5, 0.0));
    }

    #[test]
    fn clusters_link_through_chains_not_just_pairs() {
        // 0-1-2 form a chain of 100 mm links (0 and 2 are 200 apart); 3-4 a pair far away.
        let poses =
            [at(0.0, 0.0, 0.0), at(100.0, 0.0, 0.0), at(200.0, 0.0, 0.0), at(1000.0, 0.0, 0.0), at(1000.0, 120.0, 0.0)];
        assert_eq!(largest_cluster(&poses, DEFAULT_LINK_MM), 3);
        assert_eq!(largest_cluster(&poses, 99.0), 1);
        assert_eq!(largest_cluster(&poses, 800.0), 5);
    }
}
