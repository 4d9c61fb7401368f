//! `yaks-rs calibrate` against the fake Khepera on a real pty, playing a robot unlike the
//! model's (`--robot-file`): what it measures, how long it takes, its refusals, and Ctrl-C.
//! Every child is killed when its test ends, and every wait is bounded.
#![cfg(feature = "cli")]

mod khepera_common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use khepera_common::{ChildGuard, output_within, scratch, start_fake, world, world_path};
use yaks::calibrate::MAX_STEPS;
use yaks::khepera::fake::{self, Clock, FakeServer, ServeOptions};
use yaks::sim::{RobotSpec, StartChoice, Variation};

/// The robot the fake plays: every sensor its own gain (0.85–1.15) and floor (80 ± 15 raw),
/// unequal wheels, a 40 ms lag; the fake's default noise (±10 % on the readings, ±5 % wheel
/// slip every step, which the counters do not see).
const ROBOT: &str = "# a robot unlike the model's
yaks-robot 1
body khepera2
sensor-gain 0.85 1.15 1.0 0.92 1.08 1.12 0.88 1.03
sensor-offset-raw 80 65 95 72 88 79 91 70
wheel-gain 0.97 1.02
motor-time-constant-s 0.04
";

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

fn read_spec(text: &str) -> RobotSpec {
    RobotSpec::from_text(text, Path::new(".")).expect("robot file")
}

/// The fake in process (so its steps and commands can be counted), in the calibration
/// world at `start`, playing `robot`, with the fake-khepera command's default seed.
fn fake_server(robot: &str, start: usize, clock: Clock) -> FakeServer {
    let spec = read_spec(robot);
    let brain = fake::simulated(
        world("calibration.world"),
        spec.sensor_model().expect("geometric"),
        spec.sim_config(false, Variation::NONE),
        StartChoice::Index(start),
        1,
        clock,
    )
    .expect("start");
    FakeServer::start(brain, ServeOptions::default()).expect("pty")
}

/// `calibrate --port PORT --period-ms 0 -o out.robot EXTRA` in `dir`, run to its end.
fn calibrate(dir: &Path, port: &str, extra: &[&str]) -> std::process::Output {
    let mut cmd = yaks();
    cmd.args(["calibrate", "--port", port, "--period-ms", "0", "-o", "out.robot"]).args(extra).current_dir(dir);
    output_within(cmd, Duration::from_secs(60))
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The measured robot file is the robot the fake played: gains within 5 %, offsets within 5
/// raw, wheel gains within 1 %; the procedure took at most 1200 steps, and the motors were
/// stopped at its end.
#[test]
fn calibrate_measures_the_robot_the_fake_plays() {
    let dir = scratch("calibrate-measures");
    let server = fake_server(ROBOT, 0, Clock::Lockstep);
    let out = calibrate(&dir, server.pty_path(), &["--svg", "fit.svg"]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{stdout}{stderr}");
    // The fake steps at every D: the procedure's, and the stop after it.
    let steps = server.steps() - 1;
    assert!(steps > 0 && steps <= MAX_STEPS as u64, "{steps} steps");
    assert!(stdout.contains(&format!("steps:       {steps} ")), "the fake's count is the command's: {stdout}");
    assert_eq!(server.received().last().map(String::as_str), Some("D,0,0"));
    assert!(stdout.contains("motors:      stopped"), "{stdout}");

    let written = std::fs::read_to_string(dir.join("out.robot")).expect("out.robot");
    assert!(written.starts_with("# Measured by `yaks-rs calibrate` on "), "{written}");
    assert!(written.contains("Fit RMS error per sensor, raw: "), "{written}");
    let got = read_spec(&written);
    let want = read_spec(ROBOT);
    for s in 0..8 {
        let (g, w) = (got.sensors.gain[s], want.sensors.gain[s]);
        assert!((g / w - 1.0).abs() < 0.05, "sensor {s}: gain {g} for {w}\n{stdout}");
        let (g, w) = (got.sensors.offset_raw[s], want.sensors.offset_raw[s]);
        assert!((g - w).abs() < 5.0, "sensor {s}: offset {g} for {w}\n{stdout}");
        // 40 readings of the floor: the noise's scale (the model's, 1) within about a quarter.
        let (g, w) = (got.sensors.noise[s], want.sensors.noise[s]);
        assert!((g / w - 1.0).abs() < 0.3, "sensor {s}: noise scale {g} for {w}\n{stdout}");
    }
    for (g, w) in got.motors.gain.iter().zip(want.motors.gain) {
        assert!((g / w - 1.0).abs() < 0.01, "wheel gain {g} for {w}\n{stdout}");
    }
    assert!((got.motors.time_constant_s - 0.04).abs() < 0.01, "{}", got.motors.time_constant_s);
    // Everything else is the base's (the shipped Khepera II).
    let base = RobotSpec::khepera2();
    assert_eq!((got.ir, got.ir_noise, got.model, got.max_speed), (base.ir, base.ir_noise, base.model, base.max_speed));

    let svg = std::fs::read_to_string(dir.join("fit.svg")).expect("fit.svg");
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    let panels = doc.descendants().filter(|n| n.attribute("class") == Some("sensor")).count();
    assert_eq!(panels, 8, "a panel a sensor");
    let dots = doc.descendants().filter(|n| n.has_tag_name("circle")).count();
    assert!(dots > 100, "{dots} readings drawn");

    // Once written, the file is not replaced without --force, and the robot is not moved.
    let before = server.received().len();
    let again = calibrate(&dir, server.pty_path(), &[]);
    assert_eq!(again.status.code(), Some(2), "{}", text(&again.stderr));
    assert!(text(&again.stderr).contains("out.robot exists") && text(&again.stderr).contains("--force"));
    assert_eq!(server.received().len(), before, "nothing was sent");
    assert_eq!(std::fs::read_to_string(dir.join("out.robot")).expect("out.robot"), written);
}

/// A robot file in `dir`, for `fake-khepera --robot-file`.
fn robot_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("robot file");
    path
}

/// `fake-khepera` (the command) in the calibration world at `start`, playing `robot`; then
/// `calibrate` against it, which must refuse with `message`: exit 1, the motors stopped,
/// nothing written.
fn refused(name: &str, robot: &str, start: &str, message: &str) {
    let dir = scratch(name);
    let file = robot_file(&dir, "x.robot", robot);
    let world = world_path("calibration.world");
    let args = ["--world", world.to_str().expect("utf-8"), "--start", start, "--lockstep"];
    let (_fake, port) = start_fake(&[&args[..], &["--robot-file", file.to_str().expect("utf-8")]].concat());
    let out = calibrate(&dir, &port, &[]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(stderr.contains(message), "{stderr}");
    assert!(stdout.contains("motors:      stopped"), "{stdout}");
    assert!(!dir.join("out.robot").exists(), "nothing is written");
}

/// The robot facing open space (start 1): it does not see the wall, and says where to put it.
#[test]
fn calibrate_refuses_a_robot_that_sees_no_wall() {
    refused("calibrate-no-wall", ROBOT, "1", "the robot does not see the wall");
}

/// Sensors twenty times the model's: still saturated 2 cm back from the start.
#[test]
fn calibrate_refuses_sensors_saturated_everywhere() {
    let robot =
        ROBOT.replace("sensor-gain 0.85 1.15 1.0 0.92 1.08 1.12 0.88 1.03", "sensor-gain 20 20 20 20 20 20 20 20");
    refused("calibrate-saturated", &robot, "0", "the sensors are saturated 21 mm back from the start");
}

/// Motors that hardly turn (a flat battery, a motor not powered): the counters do not
/// change under `D`. (A robot boxed in would not do: the counters count what the wheels
/// turn, and a blocked Khepera's wheels slip, so they still count; the fake plays that too.)
#[test]
fn calibrate_refuses_a_robot_that_does_not_move() {
    let robot = ROBOT.replace("wheel-gain 0.97 1.02", "wheel-gain 0.01 0.01");
    refused("calibrate-stalled", &robot, "0", "the robot does not move");
}

/// Ctrl-C mid-procedure (a real-time fake, calibrate at its 100 ms period): the fake's last
/// command is `D,0,0`, the exit code is 130, and nothing is written.
#[test]
fn ctrl_c_stops_the_motors_mid_procedure() {
    let dir = scratch("calibrate-sigint");
    let server = fake_server(ROBOT, 0, Clock::RealTime);
    let mut child = ChildGuard(
        yaks()
            .args(["calibrate", "--port", server.pty_path(), "-o", "out.robot"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn calibrate"),
    );
    let moving = |log: &[String]| log.iter().filter(|l| l.starts_with("D,") && *l != "D,0,0").count() >= 5;
    assert!(
        server.wait_for(Duration::from_secs(10), moving),
        "calibrate did not start moving: {:?}",
        server.received()
    );
    let killed = Command::new("sh").arg("-c").arg(format!("kill -INT {}", child.0.id())).status().expect("kill");
    assert!(killed.success());
    let status = child.wait_timeout(Duration::from_secs(5)).expect("calibrate exits within 5 s of the signal");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    use std::io::Read;
    let (mut out, mut err) = (String::new(), String::new());
    child.0.stdout.take().expect("stdout").read_to_string(&mut out).expect("read");
    child.0.stderr.take().expect("stderr").read_to_string(&mut err).expect("read");
    assert_eq!(status.code(), Some(130), "{out}{err}");
    assert!(err.contains("stopped by SIGINT"), "{err}");
    assert!(out.contains("motors:      stopped"), "{out}");
    assert!(!dir.join("out.robot").exists(), "nothing is written");
}
