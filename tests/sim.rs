//! The simulated Khepera through the Robot trait: motion, contact, zones, determinism, and
//! `yaks-rs sim` end to end.
#![cfg(feature = "cli")]

use std::path::PathBuf;
use std::process::Command;

use yaks::controller::{Braitenberg, Controller, NetController, Network};
use yaks::math;
use yaks::robot::{Robot, UNIT_MM_PER_S};
use yaks::sim::episode::{
    Episode, EpisodeSummary, TRAJECTORY_HEADER, run_episode, run_episodes_together, trajectory_row,
};
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice, StartError};
use yaks::world::{Point, Start, World, Zone};

fn shipped(name: &str) -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
    yaks::world::load(&path).expect("shipped world").0
}

fn scene_for(world: &World, ir: &GeometricIr) -> Scene {
    Scene::new(world, Body::default().scene_reach_mm(ir))
}

/// A box with one start at (x, y) facing `heading_deg`.
fn box_world(x: f64, y: f64, heading_deg: f64) -> World {
    let mut w = World::empty(600.0, 400.0);
    w.starts.push(Start { position: Point::new(x, y), heading_deg });
    w
}

#[test]
fn straight_motion_covers_speed_times_time() {
    let w = box_world(100.0, 200.0, 0.0);
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let mut r = SimRobot::new(&w, &scene, &ir, SimConfig::default(), StartChoice::Index(0), 1).expect("start");
    r.set_speed_units(6, 6).expect("speeds");
    for _ in 0..10 {
        assert!(!r.step().expect("step").hit);
    }
    let p = r.pose();
    // 10 steps of 100 ms at 6 units (6 · 8.33 mm/s).
    assert!((p.x_mm - (100.0 + 6.0 * UNIT_MM_PER_S)).abs() < 1e-9, "{p:?}");
    assert!((p.y_mm - 200.0).abs() < 1e-9 && p.heading_rad.abs() < 1e-12);
}

#[test]
fn opposite_wheels_turn_in_place() {
    let w = box_world(300.0, 200.0, 90.0);
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let mut r = SimRobot::new(&w, &scene, &ir, SimConfig::default(), StartChoice::Index(0), 1).expect("start");
    r.set_speed_units(-5, 5).expect("speeds");
    r.step().expect("step");
    let p = r.pose();
    let omega = 2.0 * 5.0 * UNIT_MM_PER_S / 53.0; // rad/s
    assert!((p.heading_rad - (90f64.to_radians() + omega * 0.1)).abs() < 1e-9);
    assert!((p.x_mm - 300.0).abs() < 1e-9 && (p.y_mm - 200.0).abs() < 1e-9);
}

#[test]
fn driven_into_a_wall_the_robot_stops_at_contact_and_reports_the_hit() {
    let w = box_world(500.0, 200.0, 0.0);
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let mut r = SimRobot::new(&w, &scene, &ir, SimConfig::default(), StartChoice::Index(0), 1).expect("start");
    r.set_speed_units(10, 10).expect("speeds");
    let mut hits = Vec::new();
    for _ in 0..20 {
        hits.push(r.step().expect("step").hit);
    }
    let first = hits.iter().position(|&h| h).expect("the robot reaches the wall");
    // 65 mm to go at 8.33 mm per step: contact during step 8 (index 7).
    assert_eq!(first, 7);
    assert!(hits[first..].iter().all(|&h| h), "pushing on stays a hit");
    let p = r.pose();
    assert!(p.x_mm < 565.0 && p.x_mm > 564.98, "stopped at contact, never inside: {p:?}");
    // Front sensors see the wall at contact.
    let raw = r.proximity_raw().expect("read");
    assert!(raw[2] > 800 && raw[3] > 800, "{raw:?}");
}

#[test]
fn zone_visits_count_entries() {
    let mut w = box_world(100.0, 200.0, 0.0);
    w.zones.push(Zone { center: Point::new(250.0, 200.0), radius_mm: 40.0 });
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let mut r = SimRobot::new(&w, &scene, &ir, SimConfig::default(), StartChoice::Index(0), 1).expect("start");
    r.set_speed_units(10, 10).expect("speeds");
    for _ in 0..30 {
        r.step().expect("step");
    }
    assert_eq!(r.zones().total_visits(), 1, "driving through once is one visit");
    r.set_speed_units(-10, -10).expect("speeds");
    for _ in 0..30 {
        r.step().expect("step");
    }
    assert_eq!(r.zones().total_visits(), 2, "and back again is a second");
}

#[test]
fn starts_are_chosen_by_seed_or_index_and_checked() {
    let w = shipped("avoid-walls.world");
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let cfg = SimConfig::default();
    let chosen: Vec<Option<usize>> = (0..40)
        .map(|seed| {
            SimRobot::new(&w, &scene, &ir, cfg.clone(), StartChoice::Random, seed).expect("start").start_index()
        })
        .collect();
    for k in 0..6 {
        assert!(chosen.contains(&Some(k)), "start {k} is drawn: {chosen:?}");
    }
    let r = SimRobot::new(&w, &scene, &ir, cfg.clone(), StartChoice::Index(4), 0).expect("start 4");
    assert_eq!((r.pose().x_mm, r.pose().y_mm), (w.starts[4].position.x_mm, w.starts[4].position.y_mm));
    let e = SimRobot::new(&w, &scene, &ir, cfg.clone(), StartChoice::Index(6), 0).expect_err("no start 6");
    assert_eq!(e, StartError::NoSuchStart { index: 6, count: 6 });
    // Without starts: a random free pose.
    let empty = World::empty(300.0, 300.0);
    let scene = scene_for(&empty, &ir);
    let r = SimRobot::new(&empty, &scene, &ir, cfg, StartChoice::Random, 5).expect("free pose");
    assert!(r.start_index().is_none());
    assert!(scene.clearance_mm(parry2d::math::Vector::new(r.pose().x_mm as f32, r.pose().y_mm as f32)) >= 35.0);
}

fn trajectory(world: &World, seed: u64, noise: f64) -> String {
    let ir = GeometricIr::default();
    let scene = scene_for(world, &ir);
    let cfg = SimConfig { motor_noise: noise, ..SimConfig::default() };
    let mut r = SimRobot::new(world, &scene, &ir, cfg, StartChoice::Random, seed).expect("start");
    let mut out = format!("{TRAJECTORY_HEADER}\n");
    let mut c = Braitenberg::default();
    run_episode(&mut r, &mut c as &mut dyn Controller, 300, false, |s| {
        out.push_str(&trajectory_row(s));
        out.push('\n');
    });
    out
}

/// Episodes run together, 1 to 5 at a time, are each the episode run alone: the same steps
/// (poses, readings, speeds, hits, zones entered) and the same summary, whichever ends first.
#[test]
fn episodes_run_together_are_each_the_episode_alone() {
    use rand::{RngExt, SeedableRng};
    const EPISODES: usize = 7;
    for name in ["avoid-walls.world", "maze.world"] {
        let w = shipped(name);
        let ir = GeometricIr::default();
        let scene = scene_for(&w, &ir);
        let cfg = SimConfig { motor_noise: 0.05, relocate_zones: true, ..SimConfig::default() };
        // Networks of random weights: some turn on the spot, some hit a wall soon, some drive on.
        let mut rng = yaks::sim::SimRng::seed_from_u64(5);
        let controllers: Vec<NetController> = (0..EPISODES)
            .map(|_| {
                let weights = (0..Network::weight_count(&[8, 4, 2])).map(|_| rng.random_range(-4.0..4.0)).collect();
                NetController::new(Network::new(vec![8, 4, 2], 1.0, weights).expect("net")).expect("controller")
            })
            .collect();
        let robot = |k: usize| {
            let start = if k.is_multiple_of(2) { StartChoice::Index(k % w.starts.len()) } else { StartChoice::Random };
            SimRobot::new(&w, &scene, &ir, cfg.clone(), start, 40 + k as u64).expect("start")
        };
        let row = |r: &yaks::sim::episode::StepRecord| format!("{} {:?}", trajectory_row(r), r.zones_entered);
        let alone: Vec<(Vec<String>, EpisodeSummary)> = (0..EPISODES)
            .map(|k| {
                let mut rows = Vec::new();
                let summary = run_episode(&mut robot(k), &mut controllers[k].clone(), 150, true, |r| rows.push(row(r)));
                (rows, summary)
            })
            .collect();
        let lengths: Vec<usize> = alone.iter().map(|(rows, _)| rows.len()).collect();
        assert!(lengths.iter().any(|&n| n < 151) && lengths.contains(&151), "{name}: lengths {lengths:?}");
        for width in [1, 2, 3, 5] {
            let mut together: Vec<Option<(Vec<String>, EpisodeSummary)>> = vec![None; EPISODES];
            let mut pending = 0..EPISODES;
            run_episodes_together(
                width,
                150,
                true,
                || {
                    pending.next().map(|k| Episode {
                        robot: robot(k),
                        controller: controllers[k].clone(),
                        tag: (k, Vec::new()),
                    })
                },
                |(_, rows), r| rows.push(row(r)),
                |(k, rows), summary| together[k] = Some((rows, summary)),
            );
            for (k, (got, want)) in together.iter().zip(&alone).enumerate() {
                assert_eq!(got.as_ref(), Some(want), "{name}, {width} together: episode {k}");
            }
        }
    }
}

#[test]
fn same_seed_same_bytes_different_seed_different() {
    let w = shipped("maze.world");
    let a = trajectory(&w, 42, 0.05);
    assert_eq!(a, trajectory(&w, 42, 0.05));
    assert_ne!(a, trajectory(&w, 43, 0.05));
    assert_eq!(a.lines().count(), 1 + 301);
}

#[test]
fn the_braitenberg_avoider_travels_avoid_walls_without_hits() {
    let w = shipped("avoid-walls.world");
    let ir = GeometricIr::default();
    let scene = scene_for(&w, &ir);
    let mut clean = 0;
    for k in 0..w.starts.len() {
        let cfg = SimConfig { motor_noise: 0.05, ..SimConfig::default() };
        let mut r = SimRobot::new(&w, &scene, &ir, cfg, StartChoice::Index(k), 1).expect("start");
        let s = run_episode(&mut r, &mut Braitenberg::default(), 2000, false, |_| {});
        // It moves: at least a third of full speed on average over 200 s.
        assert!(s.distance_mm > 2000.0 * 8.33 / 3.0, "start {k}: {s:?}");
        clean += usize::from(s.hits == 0);
    }
    assert!(clean >= 4, "most starts run 2000 steps without a hit: {clean} of 6");
}

#[test]
fn sim_command_prints_a_summary_and_writes_the_trajectory() {
    let dir = std::env::temp_dir().join(format!("yaks-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let csv = dir.join("t.csv");
    let world = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/avoid-walls.world");
    let run = |start: &str| {
        Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
            .arg("sim")
            .arg(&world)
            .args(["--controller", "braitenberg", "--steps", "2000", "--start", start, "--trajectory"])
            .arg(&csv)
            .output()
            .expect("run")
    };
    let out = run("2");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("start:      start 2") && stdout.contains("steps:      2000"), "{stdout}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(TRAJECTORY_HEADER));
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|v| v.parse::<f64>().expect("number")).collect()).collect();
    assert_eq!(rows.len(), 2001);
    assert!(rows.iter().all(|r| r.len() == 17));
    let (x0, y0) = (rows[0][2], rows[0][3]);
    let far = rows.iter().map(|r| math::hypot(r[2] - x0, r[3] - y0)).fold(0.0, f64::max);
    assert!(far > 200.0, "the robot moves away from its start: {far} mm");
    // Bad start index: bad input.
    let out = run("9");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("start 9 does not exist: the world has 6 starts, numbered 0 to 5")
    );
    std::fs::remove_dir_all(&dir).ok();
}
