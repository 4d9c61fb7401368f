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
use yaks::controller::{NetController, NetFile};
use yaks::math;
use yaks::sim::episode::run_episode;
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::maze::{MazeSpec, perfect_maze};
use yaks::world::{Point, World};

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

/// The arena's symmetries but the identity: a half turn about its centre and the two mirrors.
#[derive(Debug, Clone, Copy)]
enum Symmetry {
    HalfTurn,
    /// x -> width - x.
    MirrorX,
    /// y -> height - y.
    MirrorY,
}

impl Symmetry {
    const ALL: [Symmetry; 3] = [Symmetry::HalfTurn, Symmetry::MirrorX, Symmetry::MirrorY];

    fn point(self, w: &World, p: Point) -> Point {
        let (x, y) = (w.arena.width_mm - p.x_mm, w.arena.height_mm - p.y_mm);
        match self {
            Symmetry::HalfTurn => Point::new(x, y),
            Symmetry::MirrorX => Point::new(x, p.y_mm),
            Symmetry::MirrorY => Point::new(p.x_mm, y),
        }
    }

    fn heading_deg(self, h: f64) -> f64 {
        match self {
            Symmetry::HalfTurn => h + 180.0,
            Symmetry::MirrorX => 180.0 - h,
            Symmetry::MirrorY => -h,
        }
    }
}

/// The smallest angle between two headings, degrees (0..=180).
fn heading_gap_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

#[test]
fn no_symmetry_maps_the_avoid_walls_world_or_its_starts_onto_themselves() {
    let w = world("avoid-walls.world");
    let scene = Scene::new(&w, 100.0);
    let solid = |p: Point| scene.clearance_mm(parry2d::math::Vector::new(p.x_mm as f32, p.y_mm as f32)) < 0.5;
    // The obstacles on a 5 mm grid (cell centres), and where each symmetry sends them.
    let cell_mm = 5.0;
    let (nx, ny) = ((w.arena.width_mm / cell_mm) as usize, (w.arena.height_mm / cell_mm) as usize);
    let cells: Vec<Point> = (0..nx)
        .flat_map(|i| (0..ny).map(move |j| Point::new((i as f64 + 0.5) * cell_mm, (j as f64 + 0.5) * cell_mm)))
        .collect();
    let solid_cells = cells.iter().filter(|&&p| solid(p)).count();
    assert!(solid_cells > 0);
    for g in Symmetry::ALL {
        let moved = cells.iter().filter(|&&p| solid(p) != solid(g.point(&w, p))).count();
        // A strip along one block's side is not enough: a robot that never goes there
        // cannot tell the two halves apart.
        assert!(
            moved * 5 >= solid_cells,
            "{g:?} maps the obstacles nearly onto themselves: {moved} of {solid_cells} cells differ"
        );
        for (i, s) in w.starts.iter().enumerate() {
            let image = g.point(&w, s.position);
            for (j, t) in w.starts.iter().enumerate().filter(|&(j, _)| j != i) {
                let gap_mm = math::hypot(image.x_mm - t.position.x_mm, image.y_mm - t.position.y_mm);
                let turn_deg = heading_gap_deg(g.heading_deg(s.heading_deg), t.heading_deg);
                assert!(gap_mm >= 40.0 || turn_deg >= 45.0, "{g:?} maps start {i} onto start {j}");
            }
        }
    }
}

#[test]
fn one_network_takes_six_different_paths_from_the_six_avoid_walls_starts() {
    let w = world("avoid-walls.world");
    let ir = GeometricIr::default();
    let scene = Scene::new(&w, Body::default().scene_reach_mm(&ir));
    let net = champion("avoid-walls-champion.net");
    let paths: Vec<Vec<Point>> = (0..w.starts.len())
        .map(|k| {
            let mut robot =
                SimRobot::new(&w, &scene, &ir, SimConfig::default(), StartChoice::Index(k), 7).expect("start");
            let mut c = NetController::new(net.network.clone()).expect("8-4-2");
            let mut path = Vec::new();
            run_episode(&mut robot, &mut c, 200, false, |r| path.push(Point::new(r.pose.x_mm, r.pose.y_mm)));
            path
        })
        .collect();
    let apart_mm = |a: &[Point], b: &[Point], g: Option<Symmetry>| {
        a.iter()
            .zip(b)
            .map(|(p, q)| {
                let q = g.map_or(*q, |g| g.point(&w, *q));
                math::hypot(p.x_mm - q.x_mm, p.y_mm - q.y_mm)
            })
            .fold(0.0, f64::max)
    };
    for (i, a) in paths.iter().enumerate() {
        for (j, b) in paths.iter().enumerate() {
            // The same network from a start and from its half-turn image takes the half-turned
            // path; mirrors are left out, as a mirror swaps the network's sensors.
            assert!(apart_mm(a, b, Some(Symmetry::HalfTurn)) > 50.0, "path {i} is path {j} turned by 180°");
            if i != j {
                assert!(apart_mm(a, b, None) > 50.0, "starts {i} and {j} take the same path");
            }
        }
    }
}
