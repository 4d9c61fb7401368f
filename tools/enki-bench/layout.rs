//! A world as the peer benchmark (`tools/enki-bench/`) builds it: the arena, every wall and
//! box as a rotated rectangle, every cylinder, and the robots' first poses as `yaks-rs sim
//! WORLD --robots N --seed S` places them. Shared by `examples/enki_layout.rs`, which prints
//! it, and `tests/enki_layout.rs`, which checks it against the world model.
//!
//! One statement a line; millimetres, and degrees counter-clockwise from +x; y up, origin at
//! the arena's bottom-left corner (the world model's conventions):
//!
//! ```text
//! arena WIDTH HEIGHT
//! rect CENTRE_X CENTRE_Y WIDTH HEIGHT ANGLE_DEG   (a wall: WIDTH its length, HEIGHT its thickness)
//! cylinder CENTRE_X CENTRE_Y RADIUS
//! robot X Y HEADING_DEG
//! ```
//!
//! Numbers are written as Rust writes an `f64` (the shortest text that reads back the same
//! value). Lights and zones are left out: the peer's robots see neither.

use std::fmt::Write;

use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig, StartChoice, StartError, Team};
use yaks::world::World;
use yaks::world::geometry::wall_as_box;

/// The layout text of `world` with `robots` robots placed by `seed` (see the module docs):
/// walls first, then boxes, then cylinders, each in file order, then the robots in team order.
pub fn layout(world: &World, robots: usize, seed: u64) -> Result<String, StartError> {
    let ir = GeometricIr::default();
    let scene = Scene::new(world, Body::default().scene_reach_mm(&ir));
    let team = Team::new(world, &scene, &ir, SimConfig::default(), robots, StartChoice::Random, seed)?;
    let mut out = format!("arena {} {}\n", world.arena.width_mm, world.arena.height_mm);
    let walls = world.walls.iter().map(|w| wall_as_box(w.a, w.b, w.thickness_mm));
    for r in walls.chain(world.boxes.iter().copied()) {
        let _ =
            writeln!(out, "rect {} {} {} {} {}", r.center.x_mm, r.center.y_mm, r.width_mm, r.height_mm, r.angle_deg);
    }
    for c in &world.cylinders {
        let _ = writeln!(out, "cylinder {} {} {}", c.center.x_mm, c.center.y_mm, c.radius_mm);
    }
    for i in 0..team.len() {
        let p = team.pose(i);
        let _ = writeln!(out, "robot {} {} {}", p.x_mm, p.y_mm, p.heading_rad.to_degrees());
    }
    Ok(out)
}
