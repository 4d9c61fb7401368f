//! Simulator throughput: robot-steps per second for one Khepera II with 8 IR sensors, driven
//! by the Braitenberg avoider, one thread. `cargo bench --bench sim`.

use std::path::PathBuf;

use divan::counter::ItemsCount;
use yaks::controller::{Braitenberg, control_step};
use yaks::sim::sensor::{GeometricIr, SensorModel};
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::World;

const STEPS: usize = 20_000;

fn main() {
    divan::main();
}

fn load(path: PathBuf) -> Option<World> {
    match yaks::world::load(&path) {
        Ok((w, _)) => Some(w),
        Err(e) => {
            eprintln!("skipping {}: {e}", path.display());
            None
        }
    }
}

fn run(bencher: divan::Bencher, world: Option<World>) {
    let Some(world) = world else { return };
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::default().radius_mm() + ir.range_mm());
    let config = SimConfig { motor_noise: 0.05, ..SimConfig::default() };
    bencher.counter(ItemsCount::new(STEPS)).bench_local(|| {
        let mut robot = SimRobot::new(&world, &scene, &ir, config.clone(), StartChoice::Random, 7).expect("start");
        let mut c = Braitenberg::default();
        for _ in 0..STEPS {
            let Ok(_) = control_step(&mut robot, &mut c);
        }
        divan::black_box(robot.pose())
    });
}

/// `worlds/maze.world`: 1000 x 1000 mm, 9 walls.
#[divan::bench(sample_count = 20)]
fn yaks_maze(bencher: divan::Bencher) {
    run(bencher, load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/maze.world")));
}

/// `worlds/avoid-walls.world`: 800 x 670 mm, 4 boxes.
#[divan::bench(sample_count = 20)]
fn yaks_avoid_walls(bencher: divan::Bencher) {
    run(bencher, load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/avoid-walls.world")));
}

/// KSim 2.0 `maze.world`: its bitmap as 104 boxes.
#[divan::bench(sample_count = 20)]
fn ksim_maze(bencher: divan::Bencher) {
    let dir = std::env::var_os("YAKS_KSIM_WORLDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/worlds-upstream/ksim2/WORLD"));
    // KSim worlds have no starts: the robot starts at a random free pose.
    run(bencher, load(dir.join("maze.world")));
}
