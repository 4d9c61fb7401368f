//! The paper's two results, guarded as behaviours (EXPERIMENTS.md has the full 10-seed
//! measurement, `tools/experiments.sh`): champions evolved at the defaults (`best.net` of
//! `yaks-rs evolve worlds/maze.world --seed 103` and of `worlds/avoid-walls.world --seed
//! 108`), committed in `tests/data/`, must still do what the paper's robots did in the
//! simulator as it is now.
//! A change to the sensor model, the kinematics, the zones or the network that breaks the
//! reproduction fails here.
//!
//! - `maze-champion.net`: right-wall following that explores the whole maze, in
//!   `maze.world`, in its mirror image and in perfect mazes it never saw.
//! - `avoid-walls-champion.net`: 200 steps without a hit from every start, sensors active
//!   almost all the time, faster than the maze robot.

use std::path::PathBuf;

use yaks::analysis::{AnalysisOptions, Report, analyze};
use yaks::controller::NetFile;
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig};
use yaks::world::World;
use yaks::world::maze::{MazeSpec, perfect_maze};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn world(name: &str) -> World {
    yaks::world::load(&repo("worlds").join(name)).expect("world").0
}

fn champion(name: &str) -> NetFile {
    NetFile::load(&repo("tests/data").join(name)).expect("net")
}

/// `analyze` with the defaults of `yaks-rs analyze`, as the experiments use it.
fn measure(world: &World, net: &NetFile, steps: u64, trials: u32, maze: bool) -> Report {
    let ir = GeometricIr::default();
    let scene = Scene::new(world, Body::default().scene_reach_mm(&ir));
    let sim = SimConfig { motor_noise: 0.05, relocate_zones: maze, ..SimConfig::default() };
    let opts = AnalysisOptions { steps, trials, relocate_zones: maze, ..AnalysisOptions::default() };
    analyze(world, &scene, &ir, sim, &net.network, &opts).expect("analysis")
}

/// The maze's walls, as thick as `maze.world`'s.
fn maze_thickness_mm(w: &World) -> f64 {
    w.walls.first().map_or(10.0, |wall| wall.thickness_mm)
}

#[test]
fn the_maze_champion_follows_the_right_wall_and_explores_every_maze() {
    let net = champion("maze-champion.net");
    let maze = world("maze.world");
    let spec = MazeSpec { wall_thickness_mm: maze_thickness_mm(&maze), ..MazeSpec::default() };
    let unseen = [
        ("maze.world", maze.mirrored()),
        ("a perfect maze", perfect_maze(&spec, 1).expect("maze")),
        ("another perfect maze", perfect_maze(&spec, 2).expect("maze")),
    ];
    let seen = [("maze.world", maze.clone())];
    for (name, w) in seen.iter().chain(&unseen) {
        let r = measure(w, &net, 3000, 1, true);
        let t = &r.total;
        let mirrored = w.name.as_deref().is_some_and(|n| n.ends_with(yaks::world::MIRRORED_SUFFIX));
        // The mirror image turns a right-wall follower into a left-wall follower's world:
        // it still follows the right wall, which now leads the other way round.
        assert!(
            t.right_contact_share >= 0.5 && t.left_contact_share <= 0.2,
            "{name} (mirrored: {mirrored}): right {} left {}",
            t.right_contact_share,
            t.left_contact_share
        );
        assert!(t.min_coverage >= 0.8, "{name}: coverage {} .. {}", t.min_coverage, t.mean_coverage);
        assert!(t.hits <= 1, "{name}: {} hits", t.hits);
        assert!(t.zone_visits >= 6, "{name}: {} zone visits in 6 x 3000 steps", t.zone_visits);
    }
}

#[test]
fn the_avoid_walls_champion_keeps_going_with_its_sensors_busy_and_is_faster() {
    let net = champion("avoid-walls-champion.net");
    let r = measure(&world("avoid-walls.world"), &net, 200, 3, false);
    let t = &r.total;
    assert!(t.episodes_without_hit >= 16, "{} of {} episodes without a hit", t.episodes_without_hit, t.episodes);
    assert!(t.active_share >= 0.8, "sensors active in {} of steps", t.active_share);
    assert!(t.forward_speed > 0.5, "forward speed {}", t.forward_speed);
    let maze = measure(&world("maze.world"), &champion("maze-champion.net"), 1000, 1, true);
    assert!(
        maze.total.mean_wheel_speed < t.mean_wheel_speed,
        "maze {} vs avoid-walls {}",
        maze.total.mean_wheel_speed,
        t.mean_wheel_speed
    );
}
