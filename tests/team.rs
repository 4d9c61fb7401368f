//! Several robots in one world: they see each other, bump into each other, and a team of
//! one is the lone robot.

mod data_common;

use std::path::PathBuf;

use yaks::controller::{Braitenberg, control_step};
use yaks::math;
use yaks::sim::episode::run_team_episode;
use yaks::sim::sensor::{GeometricIr, SampledIr, SensorModel};
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice, Team};
use yaks::world::{Halt, Point, RobotLamp, Start, World};

fn shipped(name: &str) -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
    yaks::world::load(&path).expect("shipped world").0
}

fn scene_for(world: &World, ir: &dyn SensorModel) -> Scene {
    Scene::new(world, Body::default().scene_reach_mm(ir))
}

#[test]
fn a_team_of_one_is_the_lone_robot_step_by_step() {
    let ir = GeometricIr::default();
    for (name, relocate) in [("maze.world", true), ("avoid-walls.world", false), ("arena.world", false)] {
        let world = shipped(name);
        let scene = scene_for(&world, &ir);
        for seed in [1, 7, 42] {
            let config = SimConfig { motor_noise: 0.05, relocate_zones: relocate, ..SimConfig::default() };
            let mut lone =
                SimRobot::new(&world, &scene, &ir, config.clone(), StartChoice::Random, seed).expect("start");
            let mut team = Team::new(&world, &scene, &ir, config, 1, StartChoice::Random, seed).expect("start");
            let (mut a, mut b) = (Braitenberg::default(), Braitenberg::default());
            assert_eq!(lone.pose(), team.pose(0));
            for step in 0..600 {
                let Ok(s) = control_step(&mut lone, &mut a);
                let raw = team.proximity(0);
                assert_eq!(raw, s.raw, "{name} seed {seed} step {step}");
                let (l, r) = yaks::controller::Controller::speeds(&mut b, &yaks::robot::normalise(&raw));
                let m = team.max_speed();
                team.set_speed_units(0, yaks::robot::speed_to_units(l, m), yaks::robot::speed_to_units(r, m));
                let hits = team.step();
                assert_eq!(hits, [s.outcome.hit], "{name} seed {seed} step {step}");
                assert_eq!(lone.pose(), team.pose(0), "{name} seed {seed} step {step}");
                assert_eq!(lone.zones().total_visits(), team.zone_visits());
            }
            assert_eq!(lone.distance_mm(), team.distance_mm(0));
            assert_eq!(lone.hits(), team.hits(0));
        }
    }
}

/// An empty 1 m arena with two robots on the line y = 500, facing each other `gap_mm`
/// apart (centre to centre).
fn facing(gap_mm: f64) -> World {
    let mut w = World::empty(1000.0, 1000.0);
    w.starts.push(Start { position: Point::new(500.0 - gap_mm / 2.0, 500.0), heading_deg: 0.0 });
    w.starts.push(Start { position: Point::new(500.0 + gap_mm / 2.0, 500.0), heading_deg: 180.0 });
    w
}

#[test]
fn two_robots_facing_each_other_read_each_other_and_stop_at_contact() {
    let world = facing(400.0);
    for ir in [Box::new(GeometricIr::noise_free()) as Box<dyn SensorModel>, Box::new(GeometricIr::default())] {
        let ir = ir.as_ref();
        let scene = scene_for(&world, ir);
        let mut team = Team::new(&world, &scene, ir, SimConfig::default(), 2, StartChoice::Index(0), 3).expect("start");
        assert_eq!((team.start_index(0), team.start_index(1)), (Some(0), Some(1)));
        // 330 mm between the bodies: nothing in range.
        assert!(team.proximity(0)[2..4].iter().all(|&v| v < 30), "{:?}", team.proximity(0));
        let mut contact_at = None;
        let mut front_seen = [0u16; 2];
        for step in 1..=60 {
            for i in 0..2 {
                team.set_speed_units(i, 5, 5);
            }
            let hits = team.step().to_vec();
            let gap = (team.pose(1).x_mm - team.pose(0).x_mm) - 70.0;
            assert!(gap >= 0.0, "the bodies overlap at step {step}: {gap}");
            for (i, seen) in front_seen.iter_mut().enumerate() {
                let p = team.proximity(i);
                *seen = (*seen).max(p[2].min(p[3]));
            }
            if let Some(at) = contact_at {
                assert!(gap < 0.05, "they stay in contact: {gap} at step {step}");
                if step > at {
                    assert_eq!(hits, [true, true], "both push at step {step}");
                }
            } else if hits.iter().any(|&h| h) {
                assert!(gap < 0.05, "stopped at contact: {gap}");
                contact_at = Some(step);
            }
        }
        // Both front sensors saturate near the other robot, as at a post.
        assert!(front_seen.iter().all(|&v| v > 900), "{front_seen:?}");
        // At 5 units (41.7 mm/s each) the 330 mm close in about 40 steps; then they stay.
        let at = contact_at.expect("contact");
        assert!((38..=42).contains(&at), "{at}");
        assert!((team.pose(0).x_mm - 300.0 - 4.17 * f64::from(at as u32)).abs() < 10.0);
        assert!(team.hits(0) >= 60 - at && team.hits(1) >= 60 - at);
        // A lone robot where robot 0 stands sees nothing ahead.
        let mut lone_world = world.clone();
        lone_world.starts = vec![Start { position: Point::new(team.pose(0).x_mm, 500.0), heading_deg: 0.0 }];
        let lone_scene = scene_for(&lone_world, ir);
        let lone =
            SimRobot::new(&lone_world, &lone_scene, ir, SimConfig::default(), StartChoice::Index(0), 3).expect("start");
        assert!(lone.proximity()[2..4].iter().all(|&v| v < 30), "{:?}", lone.proximity());
    }
}

#[test]
fn the_sampled_model_sees_robots_as_posts() {
    let Some(dir) = data_common::dataset(data_common::Dataset::EvorobotSamples) else { return };
    let ir = SampledIr::load(dir.join("khepera-wall.sample"), dir.join("khepera-cylinder.sample")).expect("tables");
    let world = facing(80.0);
    let scene = scene_for(&world, &ir);
    let team = Team::new(&world, &scene, &ir, SimConfig::default(), 2, StartChoice::Index(0), 3).expect("start");
    assert!(team.proximity(0)[2] > 100 && team.proximity(1)[3] > 100, "{:?}", team.proximity(0));
}

#[test]
fn a_crowd_never_overlaps_and_a_seed_repeats_it() {
    let world = shipped("arena.world");
    let ir = GeometricIr::default();
    let scene = scene_for(&world, &ir);
    let run = || {
        let config = SimConfig { motor_noise: 0.05, ..SimConfig::default() };
        let mut team = Team::new(&world, &scene, &ir, config, 30, StartChoice::Random, 11).expect("start");
        // One on the world's start, the others on random free poses.
        assert_eq!(team.start_index(0), Some(0));
        assert!((1..30).all(|i| team.start_index(i).is_none()));
        let mut controllers = vec![Braitenberg::default(); 30];
        let mut poses = Vec::new();
        let summary = run_team_episode(&mut team, &mut controllers, 300, false, |i, r| poses.push((i, r.pose)));
        for step in poses.chunks(30) {
            for (a, (_, p)) in step.iter().enumerate() {
                for (_, q) in &step[a + 1..] {
                    let d = math::hypot(p.x_mm - q.x_mm, p.y_mm - q.y_mm);
                    assert!(d >= 70.0 - 1e-3, "overlap: {d}");
                }
            }
        }
        (poses.len(), summary, team.pose(29))
    };
    let (a, b) = (run(), run());
    assert_eq!(a.0, 30 * 301);
    assert_eq!(a, b);
    assert!(a.1.hits.iter().sum::<u64>() > 0, "30 robots in 0.36 m² bump into something");
}

#[test]
fn a_scatter_world_spreads_every_team_start_deterministically() {
    use yaks::analysis::group::GroupState;
    let ir = GeometricIr::default();
    let world = shipped("aggregation.world");
    assert_eq!(world.scatter_mm, Some(600.0));
    let mut plain = world.clone();
    plain.scatter_mm = None;
    let (scene, plain_scene) = (scene_for(&world, &ir), scene_for(&plain, &ir));
    let poses = |w: &World, scene: &Scene, seed: u64| {
        let team = Team::new(w, scene, &ir, SimConfig::default(), 5, StartChoice::Random, seed).expect("start");
        (0..5).map(|i| team.pose(i)).collect::<Vec<_>>()
    };
    let (mut kept, mut redrawn) = (0, 0);
    for seed in 1..=30 {
        let spread = poses(&world, &scene, seed);
        assert!(GroupState::of(&spread).expect("robots").radius_mm >= 600.0, "seed {seed}: {spread:?}");
        assert_eq!(spread, poses(&world, &scene, seed), "seed {seed}: the same seed, the same start");
        let first = poses(&plain, &plain_scene, seed);
        if GroupState::of(&first).expect("robots").radius_mm >= 600.0 {
            assert_eq!(spread, first, "seed {seed}: a spread first placement is kept");
            kept += 1;
        } else {
            redrawn += 1;
        }
    }
    assert!(kept > 0 && redrawn > 0, "both cases met: {kept} kept, {redrawn} drawn again");
    // A radius the hall cannot hold is an error, not a hang.
    let mut tight = World::empty(300.0, 300.0);
    tight.scatter_mm = Some(1000.0);
    let scene = scene_for(&tight, &ir);
    let e = Team::new(&tight, &scene, &ir, SimConfig::default(), 3, StartChoice::Random, 1).expect_err("too tight");
    assert!(e.to_string().contains("group radius of 1000 mm"), "{e}");
    // One robot has no group to spread.
    assert!(Team::new(&tight, &scene, &ir, SimConfig::default(), 1, StartChoice::Random, 1).is_ok());
}

/// A world of `starts` (x, y, heading) in a 1000 x 400 arena, optionally with a wall across
/// it at x = `wall_x`, every robot carrying a lamp of intensity 0.5 reaching 400 mm.
fn lit(starts: &[(f64, f64, f64)], wall_x: Option<f64>) -> World {
    let mut w = World::empty(1000.0, 400.0);
    for &(x, y, heading_deg) in starts {
        w.starts.push(Start { position: Point::new(x, y), heading_deg });
    }
    if let Some(x) = wall_x {
        w.walls.push(yaks::world::Wall { a: Point::new(x, 0.0), b: Point::new(x, 400.0), thickness_mm: 10.0 });
    }
    w.robot_lamp = Some(RobotLamp { range_mm: 400.0, ..RobotLamp::new(0.5) });
    w
}

/// Robot 0's ambient readings in `world`, a team of a robot per start, each on its start.
fn ambient_of_robot_0(world: &World) -> [u16; 8] {
    let ir = GeometricIr::default();
    let scene = scene_for(world, &ir);
    let n = world.starts.len();
    let mut team = Team::new(world, &scene, &ir, SimConfig::default(), n, StartChoice::Index(0), 3).expect("start");
    team.ambient_raw(0)
}

#[test]
fn a_robot_facing_another_robots_lamp_reads_bright_unless_a_wall_or_a_robot_is_between() {
    // Robot 0 at x = 300 facing +x, robot 1 (the lamp) 200 mm ahead.
    let pair = [(300.0, 200.0, 0.0), (500.0, 200.0, 180.0)];
    let a = ambient_of_robot_0(&lit(&pair, None));
    assert!(a[2] < 400 && a[3] < 400, "the lamp ahead lights the front sensors: {a:?}");
    assert!(a[6] > 450 && a[7] > 450, "the back sensors see no lamp, their own neither: {a:?}");
    let dark = ambient_of_robot_0(&lit(&pair[..1], None));
    assert!(dark.iter().all(|&v| v > 450), "alone, its own lamp does not light it: {dark:?}");
    let walled = ambient_of_robot_0(&lit(&pair, Some(420.0)));
    assert_eq!(walled, dark, "a wall between: dark, with the same noise");
    // A third robot between them lights robot 0 with its own lamp, and hides robot 1's:
    // robot 0 reads what it reads without robot 1 (the same noise: its own stream).
    let blocker = (400.0, 200.0, 90.0);
    let three = ambient_of_robot_0(&lit(&[pair[0], pair[1], blocker], None));
    let without_1 = ambient_of_robot_0(&lit(&[pair[0], blocker], None));
    assert!(without_1[2] < 450, "the robot between is lit: {without_1:?}");
    assert_eq!(three, without_1, "robot 1's lamp is hidden by the robot between");
    // Aside, it hides nothing: robot 1's lamp adds to its light.
    let aside = (400.0, 320.0, 90.0);
    let three = ambient_of_robot_0(&lit(&[pair[0], pair[1], aside], None));
    let without_1 = ambient_of_robot_0(&lit(&[pair[0], aside], None));
    assert!(three[2] < without_1[2] - 50 && three[3] < without_1[3] - 50, "{three:?} {without_1:?}");
}

#[test]
fn a_team_sees_a_tail_light_only_from_behind_its_robot_as_the_robot_turns() {
    // Robot 1, 200 mm ahead of robot 0, with a tail light of ±60°: robot 0 behind it
    // (robot 1 facing away, +x, or turned 45°) sees it as a lamp seen all around; in front
    // of it (robot 1 facing robot 0, or turned 90°, robot 0 then 90° off its rear axis) not.
    let tail = |heading_deg: f64| {
        let mut w = lit(&[(300.0, 200.0, 0.0), (500.0, 200.0, heading_deg)], None);
        w.robot_lamp = w.robot_lamp.map(|l| RobotLamp { beam_deg: 60.0, ..l });
        w
    };
    let dark = ambient_of_robot_0(&lit(&[(300.0, 200.0, 0.0)], None));
    for heading_deg in [0.0, 45.0] {
        let all_around = ambient_of_robot_0(&lit(&[(300.0, 200.0, 0.0), (500.0, 200.0, heading_deg)], None));
        let a = ambient_of_robot_0(&tail(heading_deg));
        assert!(a[2] < 400 && a == all_around, "behind, heading {heading_deg}: {a:?}");
    }
    for heading_deg in [180.0, 90.0] {
        assert_eq!(ambient_of_robot_0(&tail(heading_deg)), dark, "heading {heading_deg}");
    }
}

/// Drives at a constant speed, whatever it senses.
#[derive(Debug, Clone)]
struct Straight;

impl yaks::controller::Controller for Straight {
    fn speeds(&mut self, _: &yaks::robot::Proximity) -> (f32, f32) {
        (0.3, 0.3)
    }
}

/// Two robots driving head-on into each other, then on into the walls behind: by the
/// paper's rule (`halt all`) both are halted where they meet; with `halt walls` they push
/// against each other, each blocked by the other's body, and go on (here: stay in contact,
/// stepping) until the episode ends, and a robot driving into a wall is halted there.
#[test]
fn halt_walls_halts_a_robot_at_the_world_only() {
    let ir = GeometricIr::noise_free();
    let steps_of = |halt: Halt, world: &World| {
        let world = World { halt, ..world.clone() };
        let scene = scene_for(&world, &ir);
        let mut team =
            Team::new(&world, &scene, &ir, SimConfig::default(), 2, StartChoice::Index(0), 3).expect("start");
        let mut steps = [0u64; 2];
        let summary = run_team_episode(&mut team, &mut [Straight, Straight], 120, true, |i, r| steps[i] = r.step);
        assert!(summary.first_hits.iter().all(Option::is_some), "{halt:?}: both hit");
        (steps, (0..2).map(|i| team.halted(i)).collect::<Vec<_>>())
    };
    // Head-on, 400 mm apart: they meet at step 34.
    let (steps, halted) = steps_of(Halt::All, &facing(400.0));
    assert!(steps == [34, 34] && halted == [true, true], "{steps:?} {halted:?}");
    let (steps, halted) = steps_of(Halt::Walls, &facing(400.0));
    assert!(steps == [120, 120] && halted == [false, false], "{steps:?} {halted:?}");
    // Back to back: each drives into the wall behind it and is halted there by either rule.
    let mut apart = facing(400.0);
    for s in &mut apart.starts {
        s.heading_deg += 180.0;
    }
    for halt in Halt::ALL {
        let (steps, halted) = steps_of(halt, &apart);
        assert!(steps.iter().all(|&s| s < 120) && halted == [true, true], "{halt:?}: {steps:?} {halted:?}");
    }
}
