//! The peer benchmark's layouts (`examples/enki_layout.rs`, read by `tools/enki-bench/`) are
//! the shipped worlds: read back, every rectangle and post is where the world puts an
//! obstacle, and the robots are where `yaks-rs sim` starts them; and Enki's side builds and
//! steps them (it needs g++ and `libenki-dev`: without them, a SKIPPED line outside CI).

mod data_common;

use std::path::PathBuf;
use std::process::Command;

use data_common::{ci, needs};

use yaks::math;
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::geometry::clearance_mm;
use yaks::world::{BoxObstacle, Cylinder, Point, World};

#[path = "../tools/enki-bench/layout.rs"]
mod layout;

fn shipped(name: &str) -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
    yaks::world::load(&path).expect("shipped world").0
}

/// The layout text read back as a world of boxes and cylinders, and its robots' poses
/// (x mm, y mm, heading degrees).
fn read_back(text: &str) -> (World, Vec<[f64; 3]>) {
    let mut world = World::empty(0.0, 0.0);
    let mut robots = Vec::new();
    for line in text.lines() {
        let mut words = line.split(' ');
        let kind = words.next().expect("a statement");
        let n: Vec<f64> = words.map(|w| w.parse().expect("a number")).collect();
        match (kind, n.as_slice()) {
            ("arena", &[w, h]) => world = World::empty(w, h),
            ("rect", &[x, y, w, h, a]) => {
                world.boxes.push(BoxObstacle { center: Point::new(x, y), width_mm: w, height_mm: h, angle_deg: a })
            }
            ("cylinder", &[x, y, r]) => world.cylinders.push(Cylinder { center: Point::new(x, y), radius_mm: r }),
            ("robot", &[x, y, h]) => robots.push([x, y, h]),
            _ => panic!("not a layout statement: {line}"),
        }
    }
    (world, robots)
}

/// The obstacles read back fill the same places as the world's: the same clearance, to the
/// bit, on a grid of 200 x 200 points over the arena and its borders.
fn assert_same_obstacles(world: &World, back: &World) {
    assert_eq!(back.arena, world.arena);
    assert_eq!(back.boxes.len(), world.walls.len() + world.boxes.len());
    assert_eq!(back.cylinders, world.cylinders);
    let (w, h) = (world.arena.width_mm, world.arena.height_mm);
    for i in -2..=202 {
        for j in -2..=202 {
            let p = Point::new(w * f64::from(i) / 200.0 + 0.5, h * f64::from(j) / 200.0 + 0.25);
            assert_eq!(clearance_mm(back, p).to_bits(), clearance_mm(world, p).to_bits(), "at {p:?}");
        }
    }
}

#[test]
fn one_robot_layouts_are_the_worlds_and_start_where_sim_does() {
    for name in ["arena.world", "avoid-walls.world", "maze.world"] {
        let world = shipped(name);
        let (back, robots) = read_back(&layout::layout(&world, 1, 7).expect("layout"));
        assert_same_obstacles(&world, &back);
        let ir = GeometricIr::default();
        let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
        let sim = SimRobot::new(&world, &scene, &ir, SimConfig::default(), StartChoice::Random, 7).expect("start");
        let p = sim.pose();
        assert_eq!(robots, vec![[p.x_mm, p.y_mm, p.heading_rad.to_degrees()]], "{name}");
        assert!(world.starts.iter().any(|s| s.position == Point::new(p.x_mm, p.y_mm)), "{name}: a start of the world");
    }
}

#[test]
fn the_hall_layout_holds_1000_robots_apart_and_clear_of_obstacles() {
    let world = shipped("swarm.world");
    let (back, robots) = read_back(&layout::layout(&world, 1000, 7).expect("layout"));
    assert_same_obstacles(&world, &back);
    assert_eq!(robots.len(), 1000);
    let radius_mm = f64::from(Body::default().radius_mm());
    for (i, a) in robots.iter().enumerate() {
        assert!(clearance_mm(&world, Point::new(a[0], a[1])) >= radius_mm, "robot {i} at {a:?}");
        for b in &robots[..i] {
            assert!(math::hypot(a[0] - b[0], a[1] - b[1]) >= 2.0 * radius_mm, "robots at {a:?} and {b:?}");
        }
    }
}

/// `tools/enki-bench/enki_bench.cpp` built, or `None` (after a SKIPPED line) where it cannot be.
fn enki_bench() -> Option<PathBuf> {
    let exe = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("enki-bench");
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tools/enki-bench/enki_bench.cpp");
    match Command::new("g++").arg("-o").arg(&exe).arg(&src).arg("-lenki").output() {
        Ok(o) if o.status.success() => return Some(exe),
        Ok(o) => needs(
            &format!(
                "enki-bench does not build (apt-get install -y libenki-dev): {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            ci(),
        ),
        Err(e) => needs(&format!("no g++ to build enki-bench: {e}"), ci()),
    }
    None
}

#[test]
fn enki_bench_steps_every_layout_and_refuses_a_bad_line() {
    let Some(exe) = enki_bench() else { return };
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    for (name, robots) in [("avoid-walls.world", 1), ("maze.world", 1), ("swarm.world", 1000)] {
        let path = dir.join(format!("{name}.layout"));
        std::fs::write(&path, layout::layout(&shipped(name), robots, 7).expect("layout")).expect("write");
        let out = Command::new(&exe).arg(&path).arg("30").output().expect("run enki-bench");
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let words: Vec<&str> = text.split_whitespace().collect();
        let field = |key: &str| -> f64 {
            let i = words.iter().position(|w| *w == key).unwrap_or_else(|| panic!("{name}: no {key} in {text}"));
            words[i + 1].parse().expect("a number")
        };
        assert_eq!(field("robots"), robots as f64, "{name}");
        assert_eq!(field("steps"), 30.0, "{name}");
        // 3 s at the avoider's cruise speed (67 mm/s) is 200 mm; robots that turn cover less.
        let travel_mm = field("mean_travel_mm");
        assert!((20.0..=210.0).contains(&travel_mm), "{name}: {travel_mm} mm");
    }
    let bad = dir.join("bad.layout");
    std::fs::write(&bad, "arena 100 100\nbox 50 50 10 10\n").expect("write");
    let out = Command::new(&exe).arg(&bad).arg("10").output().expect("run enki-bench");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 2: not a layout statement: box 50 50 10 10"), "{err}");
}
