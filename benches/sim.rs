//! Simulator throughput: robot-steps per second for one Khepera II with 8 IR sensors, driven
//! by the Braitenberg avoider, one thread; and the time to load big and bad world files.
//! `cargo bench --bench sim`; `YAKS_SIMD=scalar|sse2|avx2|avx512 cargo bench --bench sim` forces
//! the IR read's SIMD level (a yaks-rs that does not know the variable ignores it).

use std::path::PathBuf;

use divan::counter::ItemsCount;
use yaks::controller::{Braitenberg, control_step};
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::World;

const STEPS: usize = 20_000;

fn main() {
    match std::env::var("YAKS_SIMD") {
        Ok(level) => eprintln!("YAKS_SIMD={level}"),
        Err(_) => eprintln!("YAKS_SIMD unset: the best level the CPU has"),
    }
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
    let scene = Scene::new(&world, Body::default().scene_reach_mm(&ir));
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

/// The shipped worlds (`worlds/`).
const SHIPPED: &[&str] = &["arena", "avoid-walls", "maze"];

/// The worlds shipped with Khepera Simulator 2.0, read from `YAKS_KSIM_WORLDS` (default
/// `../shared/worlds-upstream/ksim2/WORLD`); a missing file is skipped with a message. All 19
/// but `test3`, whose bitmap fills the arena: no robot fits in it.
const KSIM: &[&str] = &[
    "T", "T2", "Y", "chaos", "circle", "first", "home", "labo", "lamp", "lamp2", "lamps", "maze", "maze1", "snail",
    "summer", "teach", "test", "test2",
];

/// A shipped world: `arena` (600 x 600 mm, empty), `avoid-walls` (800 x 670 mm, 4 boxes),
/// `maze` (1000 x 1000 mm, 9 walls).
#[divan::bench(sample_count = 20, args = SHIPPED)]
fn yaks(bencher: divan::Bencher, name: &str) {
    run(bencher, load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("worlds/{name}.world"))));
}

/// A KSim 2.0 world: its bitmap as boxes. KSim worlds have no starts: the robot starts at a
/// random free pose.
#[divan::bench(sample_count = 20, args = KSIM)]
fn ksim(bencher: divan::Bencher, name: &str) {
    let dir = std::env::var_os("YAKS_KSIM_WORLDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/worlds-upstream/ksim2/WORLD"));
    run(bencher, load(dir.join(format!("{name}.world"))));
}

/// A Yaks-style world of `n` small boxes (about 24 bytes a line) in a 10 x 10 m arena.
fn many_boxes(n: usize) -> String {
    let mut text = String::from("arena 10000 10000\nstart 35 35 0\n");
    let mut x: u64 = 12345;
    for _ in 0..n {
        // A fixed linear congruential sequence: the same world every run.
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let (px, py) = (200 + (x >> 33) % 9700, 200 + (x >> 13) % 9700);
        text.push_str(&format!("box {px}.5 {py}.5 12 8\n"));
    }
    text
}

/// 2 MB of lines that are no statements at all.
fn junk_text() -> String {
    let mut text = String::new();
    let mut x: u64 = 7;
    while text.len() < 2_000_000 {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let len = (x >> 58) as usize + 8;
        let line: String =
            (0..len).map(|i| b"qwertyuiop 0123456789.e-#\"\t"[((x >> (i % 50)) % 27) as usize] as char).collect();
        text.push_str(&line);
        text.push('\n');
    }
    text
}

/// Checking a world of 100,000 boxes (2.4 MB; target: well under 1 s).
#[divan::bench(sample_count = 5)]
fn check_100k_boxes(bencher: divan::Bencher) {
    let text = many_boxes(100_000);
    bencher.bench_local(|| divan::black_box(yaks::world::parse_bytes("boxes.world", text.as_bytes()).is_ok()));
}

/// Checking it and building the simulator's scene: what `sim` does before its first step.
#[divan::bench(sample_count = 5)]
fn check_and_scene_100k_boxes(bencher: divan::Bencher) {
    let text = many_boxes(100_000);
    let ir = GeometricIr::default();
    bencher.bench_local(|| {
        let Ok((world, _)) = yaks::world::parse_bytes("boxes.world", text.as_bytes()) else { return 0 };
        Scene::new(&world, Body::default().scene_reach_mm(&ir)).grid_len().1
    });
}

/// Rejecting 2 MB of junk text, and writing the (capped) report (target: under 1 s).
#[divan::bench(sample_count = 5)]
fn reject_2mb_junk(bencher: divan::Bencher) {
    let text = junk_text();
    bencher.bench_local(|| match yaks::world::parse_bytes("junk.world", text.as_bytes()) {
        Ok(_) => 0,
        Err(d) => d.to_string().len(),
    });
}
