//! Whether a trajectory belongs to the world it is drawn on: a path recorded in another world
//! (or hand-edited) runs through walls or off the arena, and a picture of it would mislead.

use parry2d::math::Vector;

use crate::render::Trajectory;
use crate::sim::Scene;
use crate::world::{Point, World};

/// How many positions of a path do not fit a world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PathFit {
    /// Rows of the path.
    pub positions: usize,
    /// Positions (robot centres) outside the arena.
    pub outside: usize,
    /// Positions inside an obstacle: the robot's centre, which the simulator never lets into
    /// one (the body stops at the surface), so any is a path from elsewhere.
    pub in_obstacles: usize,
}

impl PathFit {
    /// Whether every position lies in the free part of the arena.
    pub fn fits(&self) -> bool {
        self.outside == 0 && self.in_obstacles == 0
    }
}

/// Count the positions of `path` that lie outside `world`'s arena or inside its obstacles.
pub fn path_fit(world: &World, path: &Trajectory) -> PathFit {
    // A small reach is enough: only "inside or not" is asked.
    let scene = Scene::new(world, 1.0);
    let mut fit = PathFit { positions: path.steps.len(), ..PathFit::default() };
    for s in &path.steps {
        if !world.arena.contains(Point::new(s.x_mm, s.y_mm)) {
            fit.outside += 1;
        } else if scene.clearance_mm(Vector::new(s.x_mm as f32, s.y_mm as f32)) <= 0.0 {
            fit.in_obstacles += 1;
        }
    }
    fit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::csv::parse_trajectory;
    use crate::sim::episode::TRAJECTORY_HEADER;
    use crate::world::BoxObstacle;

    fn path(points: &[(f64, f64)]) -> Trajectory {
        let mut text = format!("{TRAJECTORY_HEADER}\n");
        for (i, (x, y)) in points.iter().enumerate() {
            text.push_str(&format!("{i},{:.1},{x},{y},0,0,0,0,0,0,0,0,0,5,5,0,0\n", i as f64 * 0.1));
        }
        parse_trajectory("test.csv", "test".into(), &text).expect("a valid trajectory")
    }

    #[test]
    fn counts_positions_outside_the_arena_and_inside_obstacles() {
        let mut world = World::empty(500.0, 400.0);
        world.boxes.push(BoxObstacle {
            center: Point::new(250.0, 200.0),
            width_mm: 100.0,
            height_mm: 40.0,
            angle_deg: 0.0,
        });
        let free = path(&[(50.0, 50.0), (100.0, 350.0), (450.0, 200.0)]);
        assert!(path_fit(&world, &free).fits());
        let wild = path(&[(50.0, 50.0), (250.0, 200.0), (290.0, 210.0), (600.0, 200.0), (100.0, 5000.0)]);
        assert_eq!(path_fit(&world, &wild), PathFit { positions: 5, outside: 2, in_obstacles: 2 });
    }
}
