//! Measures of a group of robots at one instant: where its centre is, how spread it is, how
//! well its headings agree, and how many robots stand together.
//!
//! These are the usual measures of collective robotics (aggregation and flocking, e.g.
//! Reynolds' boids and the swarm-robotics literature): the spread is the *group radius*, the
//! radius of the smallest circle around the centroid that holds every robot's centre; the
//! agreement of headings is the *alignment*, the length of the mean of the robots' unit heading
//! vectors (1 when all face the same way, near 0 when they face every way); a *cluster* is a
//! set of robots linked by chains of neighbours closer than a link distance.
//!
//! Pure: functions of poses, used alike by fitness (during evolution) and by `analyze`.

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
        let radius_mm = poses.iter().map(|p| (p.x_mm - centre_mm.0).hypot(p.y_mm - centre_mm.1)).fold(0.0, f64::max);
        let (hx, hy) = poses.iter().fold((0.0, 0.0), |(x, y), p| (x + p.heading_rad.cos(), y + p.heading_rad.sin()));
        let alignment = ((hx / n).hypot(hy / n)).min(1.0);
        Some(Self { centre_mm, radius_mm, alignment })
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
            let d = (poses[i].x_mm - poses[j].x_mm).hypot(poses[i].y_mm - poses[j].y_mm);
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
    fn clusters_link_through_chains_not_just_pairs() {
        // 0-1-2 form a chain of 100 mm links (0 and 2 are 200 apart); 3-4 a pair far away.
        let poses =
            [at(0.0, 0.0, 0.0), at(100.0, 0.0, 0.0), at(200.0, 0.0, 0.0), at(1000.0, 0.0, 0.0), at(1000.0, 120.0, 0.0)];
        assert_eq!(largest_cluster(&poses, DEFAULT_LINK_MM), 3);
        assert_eq!(largest_cluster(&poses, 99.0), 1);
        assert_eq!(largest_cluster(&poses, 800.0), 5);
    }
}
