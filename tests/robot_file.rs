//! The robot file end to end: the shipped ideal robot is the simulator's default bit for bit;
//! a robot's own floor, gains, wheels and motor lag reach the readings, the motion and the
//! fake's counters; `drive --robot-file` against a fake playing that robot reproduces `run
//! --robot-file` (one raw scale in both); evolve keeps the robot in its run folder and
//! resumes with it; bad files are refused with FILE:LINE:COL.
#![cfg(feature = "cli")]

mod khepera_common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use khepera_common::*;
use yaks::math;
use yaks::robot::Robot;
use yaks::sim::{RobotSpec, Scene, SimRobot, StartChoice, Variation};

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

/// A robot unlike the ideal one: a floor of 80 ± 15 raw, gains 0.85..1.15, unequal wheels
/// and a 40 ms motor lag.
const ODD_ROBOT: &str = "# a robot unlike the ideal one
body khepera2
sensor-gain 0.85 1.1 1.15 0.9 1.0 0.95 1.05 0.88
sensor-offset-raw 80 65 95 72 88 80 70 90
wheel-gain 0.97 1.02
motor-time-constant-s 0.04
";

fn odd() -> RobotSpec {
    RobotSpec::from_text(ODD_ROBOT, Path::new(".")).expect("the odd robot reads")
}

#[test]
fn a_leading_byte_order_mark_is_skipped() {
    let bom = format!("\u{FEFF}{ODD_ROBOT}");
    assert_eq!(RobotSpec::from_text(&bom, Path::new(".")).expect("with a BOM"), odd());
}

fn ok(mut cmd: Command, dir: &Path) -> String {
    cmd.current_dir(dir);
    let what = format!("{cmd:?}");
    let out = output_within(cmd, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{what}: {stdout}{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

#[test]
fn the_shipped_khepera2_file_is_the_default_robot_bit_for_bit() {
    let dir = scratch("robot-file-default");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let file = world_path("khepera2.robot");
    for (name, extra) in [("plain.csv", vec![]), ("file.csv", vec!["--robot-file", file.to_str().expect("utf-8")])] {
        let mut c = yaks();
        c.args(["sim", world, "--steps", "400", "--start", "2", "--seed", "5", "--trajectory", name]).args(extra);
        ok(c, &dir);
    }
    let a = std::fs::read(dir.join("plain.csv")).expect("csv");
    assert_eq!(a, std::fs::read(dir.join("file.csv")).expect("csv"));
}

#[test]
fn a_robots_floor_gains_wheels_and_lag_reach_its_episode() {
    let spec = odd();
    let ir = spec.sensor_model().expect("model");
    // Far from every wall, the readings sit at each sensor's floor (noise ±10 %, −10..+12).
    let mut open = yaks::world::World::empty(2000.0, 2000.0);
    open.starts.push(yaks::world::Start { position: yaks::world::Point::new(1000.0, 1000.0), heading_deg: 0.0 });
    let open_scene = Scene::new(&open, yaks::sim::Body::default().scene_reach_mm(&*ir));
    let config = spec.sim_config(false, Variation::NONE);
    let mut robot =
        SimRobot::new(&open, &open_scene, ir.as_ref(), config.clone(), StartChoice::Index(0), 3).expect("start");
    let mut sums = [0.0f64; 8];
    for _ in 0..200 {
        robot.set_speed_units(0, 0).expect("sim");
        robot.step().expect("sim");
        for (s, r) in sums.iter_mut().zip(robot.proximity()) {
            *s += f64::from(r);
        }
    }
    for (s, (sum, floor)) in sums.iter().zip(spec.sensors.offset_raw).enumerate() {
        let mean = sum / 200.0;
        assert!((mean - f64::from(floor) - 1.0).abs() < 3.0, "sensor {s}: mean {mean} against floor {floor}");
    }
    // Driving straight from rest: the lag costs the first step 40 % × (1 − e^−2.5) of its
    // travel, and the faster right wheel turns the robot to its left.
    let ideal = RobotSpec { motor_noise: 0.0, ..RobotSpec::khepera2() };
    let still = RobotSpec { motor_noise: 0.0, ..spec.clone() };
    let go = |spec: &RobotSpec| {
        let mut r = SimRobot::new(
            &open,
            &open_scene,
            ir.as_ref(),
            spec.sim_config(false, Variation::NONE),
            StartChoice::Index(0),
            3,
        )
        .expect("start");
        r.set_speed_units(10, 10).expect("sim");
        r.step().expect("sim");
        let first = r.wheel_travel_pulses();
        for _ in 0..9 {
            r.step().expect("sim");
        }
        (first, r.wheel_travel_pulses(), r.pose())
    };
    let (first, after, pose) = go(&ideal);
    assert_eq!((first, after), ((100.0, 100.0), (1000.0, 1000.0)));
    assert_eq!(pose.heading_rad, 0.0);
    let (first, after, pose) = go(&still);
    let lagged = 100.0 * (1.0 - 0.4 * (1.0 - math::exp(-2.5f64)));
    assert!((first.0 - 0.97 * lagged).abs() < 1e-9 && (first.1 - 1.02 * lagged).abs() < 1e-9, "{first:?}");
    // In all, the lag costs τ × the speed: 40 ms × 1000 pulses/s (less e^−25 of it).
    let steady = |g: f64| g * (1000.0 - 40.0 * (1.0 - math::exp(-25.0f64)));
    assert!((after.0 - steady(0.97)).abs() < 1e-6 && (after.1 - steady(1.02)).abs() < 1e-6, "{after:?}");
    assert!(pose.heading_rad > 0.0, "the faster right wheel turns it left: {pose:?}");
}

#[test]
fn a_fake_playing_a_robot_file_counts_what_its_wheels_turn() {
    let dir = scratch("robot-file-fake");
    std::fs::write(dir.join("odd.robot"), ODD_ROBOT).expect("robot");
    // D steps in lockstep, H reads the counters.
    let (_fake, port) = start_fake(&[
        "--world",
        world_path(WORLD).to_str().expect("utf-8"),
        "--start",
        "1",
        "--lockstep",
        "--robot-file",
        dir.join("odd.robot").to_str().expect("utf-8"),
    ]);
    let mut robot = yaks::khepera::driver::KheperaRobot::open(&port, quick(100)).expect("open");
    robot.set_position(0, 0).expect("G");
    for _ in 0..10 {
        // A reading between the D's: a D repeated with nothing between is a retry, not a step.
        robot.proximity_raw().expect("N");
        robot.set_speed_units(8, 8).expect("D");
    }
    let (l, r) = robot.read_position().expect("H");
    let steady = |g: f64| (g * (800.0 - 32.0 * (1.0 - math::exp(-25.0f64)))).round() as i32;
    assert_eq!((l, r), (steady(0.97), steady(1.02)));
    robot.stop().expect("stop");
}

#[test]
fn drive_with_a_robot_file_sees_what_run_with_it_sees() {
    let dir = scratch("robot-file-drive");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    std::fs::write(dir.join("odd.robot"), ODD_ROBOT).expect("robot");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let mut run = yaks();
    run.args(["run", world, "avoid.net", "--start", "3", "--seed", "2", "--steps", "120"]).args([
        "--trajectory",
        "run.csv",
        "--robot-file",
        "odd.robot",
    ]);
    ok(run, &dir);
    let expected = columns(&dir.join("run.csv"), true);
    assert!(expected.len() >= 50, "too short to compare");
    // The floor is in the readings the network met.
    let min_reading = expected
        .iter()
        .flat_map(|row| row.split(',').take(8).map(|v| v.parse::<u16>().expect("reading")))
        .min()
        .expect("rows");
    assert!(min_reading >= 40, "every reading sits on a floor of 65..95: {min_reading}");
    let robot = dir.join("odd.robot");
    let (_fake, port) = start_fake(&[
        "--world",
        world,
        "--start",
        "3",
        "--seed",
        "2",
        "--lockstep",
        "--robot-file",
        robot.to_str().expect("utf-8"),
    ]);
    let steps = expected.len().to_string();
    let mut drive = yaks();
    drive.args(["drive", "--port", &port, "avoid.net", "--steps", &steps, "--period-ms", "0", "--log", "drive.csv"]);
    drive.args(["--robot-file", "odd.robot"]);
    let stdout = ok(drive, &dir);
    assert!(stdout.contains("motors:      stopped"), "{stdout}");
    assert_eq!(columns(&dir.join("drive.csv"), false), expected);
}

#[test]
fn evolve_keeps_its_robot_and_resumes_with_it() {
    let dir = scratch("robot-file-evolve");
    std::fs::write(dir.join("odd.robot"), ODD_ROBOT).expect("robot");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let small = ["--population", "8", "--steps", "40", "--champions", "2", "--champion-trials", "1", "--seed", "4"];
    let mut whole = yaks();
    whole.args(["-q", "evolve", world, "--robot-file", "odd.robot", "--generations", "3", "--out", "whole"]);
    whole.args(small).args(["--variation", "typical"]);
    ok(whole, &dir);
    let copy = std::fs::read_to_string(dir.join("whole/odd.robot")).expect("the run keeps a copy");
    assert_eq!(RobotSpec::from_text(&copy, &dir).expect("copy reads"), odd());
    let config = std::fs::read_to_string(dir.join("whole/config")).expect("config");
    assert!(config.contains("robot-file = odd.robot\n") && config.contains("variation = gain=0.15,"), "{config}");
    // Two generations, the robot file gone from where it was, then one more from the copy.
    let mut part = yaks();
    part.args(["-q", "evolve", world, "--robot-file", "odd.robot", "--generations", "2", "--out", "part"]);
    part.args(small).args(["--variation", "typical"]);
    ok(part, &dir);
    std::fs::remove_file(dir.join("odd.robot")).expect("rm");
    let mut more = yaks();
    more.args(["-q", "evolve", "--resume", "part", "--generations", "3"]);
    ok(more, &dir);
    for f in ["best.net", "last.net", "checkpoint"] {
        assert_eq!(std::fs::read(dir.join("whole").join(f)).ok(), std::fs::read(dir.join("part").join(f)).ok(), "{f}");
    }
    // Variation changes the run; the ideal robot's file with no variation is the flags' run.
    let text = std::fs::read_to_string(dir.join("whole/best.net")).expect("net");
    assert!(text.contains("yaks-net"), "{text}");
}

#[test]
fn bad_robot_files_are_refused_with_their_place() {
    let dir = scratch("robot-file-bad");
    std::fs::write(dir.join("bad.robot"), "body khepera2\nsensor-gain 1 1 1 1 1 1 1 zero\n").expect("robot");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    for args in [
        vec!["sim", world, "--robot-file", "bad.robot"],
        vec!["evolve", world, "--robot-file", "bad.robot", "--out", "r"],
        vec!["fake-khepera", "--world", world, "--robot-file", "bad.robot"],
    ] {
        let mut c = yaks();
        c.args(&args).current_dir(&dir);
        let out = output_within(c, Duration::from_secs(20));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("bad.robot:2:27: expected a number, found `zero`"), "{args:?}: {stderr}");
    }
    assert!(!dir.join("r").exists(), "a refused evolve leaves no run folder");
    let mut c = yaks();
    c.args(["sim", world, "--robot-file", "bad.robot", "--robot", "khepera1"]).current_dir(&dir);
    let out = output_within(c, Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot be used with"), "the file says which robot");
}

#[test]
fn variation_draws_a_robot_per_episode_and_none_draws_nothing() {
    let world = world(WORLD);
    let spec = RobotSpec::khepera2();
    let ir = spec.sensor_model().expect("model");
    let scene = Scene::new(&world, yaks::sim::Body::default().scene_reach_mm(&*ir));
    let hardware = |v: Variation, seed| {
        SimRobot::new(&world, &scene, ir.as_ref(), spec.sim_config(false, v), StartChoice::Index(0), seed)
            .expect("start")
            .hardware()
    };
    assert_eq!(hardware(Variation::NONE, 1), (spec.sensors, spec.motors));
    let (a, b) = (hardware(Variation::TYPICAL, 1), hardware(Variation::TYPICAL, 2));
    assert_ne!(a, b, "each episode its own robot");
    assert_eq!(a, hardware(Variation::TYPICAL, 1), "the same seed, the same robot");
}

/// A small `.sample` table (8 sensors, 4 orientations, 3 gaps of 5 + 10k mm), its readings
/// growing as the gap shrinks.
fn tiny_table() -> String {
    let mut t = String::from("8 4 3 5 10\n");
    for k in 0..3 {
        t.push_str(&format!("TURN {k}\n"));
        for i in 0..4 {
            let row: Vec<String> =
                (0..8).map(|s| format!("{}", if s / 2 == i { 0.8 / (k + 1) as f32 } else { 0.0 })).collect();
            t.push_str(&(row.join(" ") + "\n"));
        }
    }
    t + "END\n"
}

/// A run's robot, every setting of it (sampled IR and its tables, sensor units), is the one
/// it was created with, in its config and again after `evolve --resume` rewrote that config,
/// whether it came from a robot file or from the flags; table paths with a blank included.
#[test]
fn a_resumed_run_has_the_robot_it_was_created_with() {
    use yaks::evolve::run_folder::RunFolder;
    let dir = scratch("robot-file-resumed");
    std::fs::create_dir_all(dir.join("my tables")).expect("tables dir");
    for name in ["w.sample", "c.sample"] {
        std::fs::write(dir.join("my tables").join(name), tiny_table()).expect("table");
    }
    std::fs::write(
        dir.join("sampled.robot"),
        "body khepera1\nmax-speed 9\nir sampled \"my tables/w.sample\" \"my tables/c.sample\"\n\
         sensor-gain 1 1.1 0.9 1 1.05 0.95 1 1\nsensor-offset-raw 30 25 40 35 30 20 15 15\nwheel-gain 1 0.95\n",
    )
    .expect("robot");
    let from_file = RobotSpec::load(&dir.join("sampled.robot")).expect("the robot reads");
    assert!(from_file.sensors.offset_raw[2] == 40.0 && from_file.ir.name() == "sampled");
    let tables = ["--wall-table", "my tables/w.sample", "--cylinder-table", "my tables/c.sample"];
    let from_flags = RobotSpec { max_speed: 12, motor_noise: 0.02, ..RobotSpec::khepera1() }
        .with_sampled_ir(dir.join("my tables/w.sample"), dir.join("my tables/c.sample"));
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let small = ["--population", "6", "--steps", "30", "--champions", "0", "--seed", "3", "--generations", "1"];
    let runs: [(&str, Vec<&str>, &RobotSpec); 2] = [
        ("file", vec!["--robot-file", "sampled.robot"], &from_file),
        (
            "flags",
            [&["--robot", "khepera1", "--ir", "sampled", "--max-speed", "12", "--motor-noise", "0.02"][..], &tables]
                .concat(),
            &from_flags,
        ),
    ];
    for (out, robot, expected) in runs {
        let mut start = yaks();
        start.args(["-q", "evolve", world, "--out", out]).args(small).args(&robot);
        ok(start, &dir);
        let run = dir.join(out);
        assert_eq!(&RunFolder::read_config(&run).expect("config").robot, expected, "{out}: created");
        // Resumed from elsewhere, for a generation more: the config rewritten from the robot read back.
        let mut more = yaks();
        more.args(["-q", "evolve", "--resume", run.to_str().expect("utf-8"), "--generations", "2"]);
        ok(more, Path::new("/"));
        let config = RunFolder::read_config(&run).expect("config");
        assert_eq!(&config.robot, expected, "{out}: resumed");
        let log = std::fs::read_to_string(run.join("log.csv")).expect("log");
        assert_eq!(log.lines().count(), 3, "{out}: two generations in all: {log}");
        // The same run as an older yaks-rs wrote its config: the robot's keys (and, for a
        // robot file, the copy) instead of its lines; it resumes with the same robot.
        let text = std::fs::read_to_string(run.join("config")).expect("config");
        let mut old: String = text.lines().filter(|l| !l.starts_with("robot.")).map(|l| format!("{l}\n")).collect();
        let r = expected;
        old += &format!("max-speed = {}\nmotor-noise = {}\nrobot = khepera1\n", r.max_speed, r.motor_noise);
        if out == "flags" {
            let (w, c) = (dir.join("my tables/w.sample"), dir.join("my tables/c.sample"));
            old += &format!("ir = sampled\nwall-table = {}\ncylinder-table = {}\n", w.display(), c.display());
        }
        std::fs::write(run.join("config"), old).expect("old config");
        assert_eq!(&RunFolder::read_config(&run).expect("old config").robot, expected, "{out}: old config");
        let mut again = yaks();
        again.args(["-q", "evolve", "--resume", run.to_str().expect("utf-8"), "--generations", "3"]);
        ok(again, Path::new("/"));
        assert_eq!(&RunFolder::read_config(&run).expect("config").robot, expected, "{out}: resumed from an old config");
    }
}
