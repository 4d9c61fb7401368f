//! Team throughput: robot-steps per second, one thread, for a lone robot ([`SimRobot`]),
//! teams of 1 and 10 in the paper's maze, and a swarm of 1000 in `worlds/swarm.world`
//! (10 x 10 m), every robot driven by the Braitenberg avoider. `cargo bench --bench swarm`.
//!
//! Targets: 10 robots within 25 % of a lone robot's robot-steps/s; the swarm at
//! 1 million robot-steps/s or more.

use std::path::PathBuf;

use divan::counter::ItemsCount;
use yaks::controller::{Braitenberg, control_step};
use yaks::sim::episode::run_team_episode;
use yaks::sim::sensor::{GeometricIr, SensorModel};
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice, Team};
use yaks::world::World;

fn main() {
    divan::main();
}

fn world(name: &str) -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name);
    yaks::world::load(&path).expect("shipped world").0
}

fn config() -> SimConfig {
    SimConfig { motor_noise: 0.05, ..SimConfig::default() }
}

/// A lone robot in `maze.world`, 20,000 steps (as `benches/sim.rs` measures it).
#[divan::bench(sample_count = 10)]
fn lone_maze(bencher: divan::Bencher) {
    let world = world("maze.world");
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    const STEPS: usize = 20_000;
    bencher.counter(ItemsCount::new(STEPS)).bench_local(|| {
        let mut robot = SimRobot::new(&world, &scene, &ir, config(), StartChoice::Random, 7).expect("start");
        let mut c = Braitenberg::default();
        for _ in 0..STEPS {
            let Ok(_) = control_step(&mut robot, &mut c);
        }
        divan::black_box(robot.pose())
    });
}

/// `robots` robots in `name` for `steps` steps: robot-steps.
fn team(bencher: divan::Bencher, name: &str, robots: usize, steps: u64) {
    let world = world(name);
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
    bencher.counter(ItemsCount::new(robots * steps as usize)).bench_local(|| {
        let mut team = Team::new(&world, &scene, &ir, config(), robots, StartChoice::Random, 7).expect("start");
        let mut controllers = vec![Braitenberg::default(); robots];
        let summary = run_team_episode(&mut team, &mut controllers, steps, false, |_, _| {});
        divan::black_box(summary.steps)
    });
}

/// Teams in `maze.world` (1 m², six starts: robots beyond them start on random free poses).
#[divan::bench(args = [1, 10], sample_count = 10)]
fn team_maze(bencher: divan::Bencher, robots: usize) {
    team(bencher, "maze.world", robots, 20_000 / robots as u64);
}

/// Teams in `worlds/swarm.world` (100 m², no starts: random free poses): robots that meet
/// less often than in the 1 m² maze.
#[divan::bench(args = [1, 10], sample_count = 10)]
fn team_hall(bencher: divan::Bencher, robots: usize) {
    team(bencher, "swarm.world", robots, 20_000 / robots as u64);
}

/// 1000 robots in `worlds/swarm.world` (100 m²), 200 steps.
#[divan::bench(sample_count = 5)]
fn swarm_1000(bencher: divan::Bencher) {
    team(bencher, "swarm.world", 1000, 200);
}

/// The IR model against the world alone and with one robot in view, per read: what a
/// robot in view costs.
#[divan::bench(args = [false, true])]
fn ir_read_with_a_robot(bencher: divan::Bencher, robot: bool) {
    let world = world("arena.world");
    let ir = GeometricIr::default();
    let body = Body::default();
    let scene = Scene::new(&world, body.scene_reach_mm(&ir));
    let other = [yaks::sim::scene::Obstacle::disc(parry2d::math::Vector::new(380.0, 300.0), 35.0)];
    let others: &[_] = if robot { &other } else { &[] };
    let pose = yaks::sim::Pose { x_mm: 300.0, y_mm: 300.0, heading_rad: 0.0 };
    let mut rng = <yaks::sim::SimRng as rand::SeedableRng>::seed_from_u64(1);
    bencher.bench_local(|| {
        let mut out = [0; 8];
        ir.proximity_among(&scene, others, &body, &pose, &yaks::sim::sensor::SensorUnits::IDEAL, &mut rng, &mut out);
        divan::black_box(out)
    });
}
