//! `yaks-rs transfer` against the real fake on a pty: a fake playing the simulator's own
//! robot gives both columns the same steps and fitness; a fake playing another robot (a
//! floor of 80 on every sensor) gives columns that differ, and the robot's shows the floor;
//! a signal mid-run still stops the motors and reports the steps taken. Every child is
//! killed when its test ends, and every wait is bounded.
#![cfg(feature = "cli")]

// Only the JSON parser is used here.
#[allow(dead_code)]
mod cli_common;
mod khepera_common;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use cli_common::json::{Json, parse_json};
use khepera_common::*;
use yaks::khepera::fake::Clock;

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

/// `transfer --json` of the avoider in the test world from start 0, seed 1, on `port`
/// (lockstep), with `extra` flags; the parsed report.
fn transfer_json(dir: &std::path::Path, port: &str, extra: &[&str]) -> Json {
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let mut cmd = yaks();
    cmd.args(["transfer", world.to_str().expect("utf-8"), "avoid.net", "--port", port])
        .args(["--start", "0", "--seed", "1", "--steps", "150", "--period-ms", "0", "--json"])
        .args(extra)
        .current_dir(dir);
    let out = output_within(cmd, Duration::from_secs(30));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    parse_json(&stdout)
}

#[test]
fn a_fake_playing_the_simulated_robot_gives_the_same_steps_and_fitness() {
    let dir = scratch("transfer-same");
    let robot_file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/khepera2.robot");
    let robot_file = robot_file.to_str().expect("utf-8");
    let world = world_path(WORLD);
    let (_fake, port) = start_fake(&[
        "--world",
        world.to_str().expect("utf-8"),
        "--start",
        "0",
        "--seed",
        "1",
        "--lockstep",
        "--robot-file",
        robot_file,
    ]);
    let report = transfer_json(&dir, &port, &["--robot-file", robot_file]);
    assert_eq!(report.get("motors_stopped"), &Json::Bool(true));
    assert_eq!(report.str("ended"), "done");
    let (sim, robot) = (report.get("simulator"), report.get("robot"));
    assert_eq!(sim.num("steps"), 150.0);
    assert_eq!(robot.num("steps"), 150.0);
    assert!((sim.num("fitness") - robot.num("fitness")).abs() < 1e-9, "{sim:?}\n{robot:?}");
    assert!(sim.num("fitness") > 0.0);
    // The readings and the commands are the simulator's, step for step.
    for key in ["active_share", "max_reading_raw", "mean_wheel_speed", "saturated_steps"] {
        assert_eq!(sim.num(key), robot.num(key), "{key}");
    }
    // The poses are the counters' dead reckoning, without the simulated wheels' slip: close.
    let (a, b) = (sim.num("distance_mm"), robot.num("distance_mm"));
    assert!(a > 100.0 && (a - b).abs() < 0.05 * a, "{a} {b}");
    let (a, b) = (sim.num("net_displacement_mm"), robot.num("net_displacement_mm"));
    assert!((a - b).abs() < 20.0, "{a} {b}");
}

#[test]
fn a_fake_with_another_robot_differs_and_the_robot_column_shows_it() {
    let dir = scratch("transfer-floor");
    let shipped = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds/khepera2.robot"))
        .expect("robot file");
    let floored: String = shipped
        .lines()
        .map(|l| if l.starts_with("sensor-offset-raw") { "sensor-offset-raw 80 80 80 80 80 80 80 80" } else { l })
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(floored, shipped);
    let floor = dir.join("floor80.robot");
    std::fs::write(&floor, floored).expect("robot file");
    let world = world_path(WORLD);
    let (_fake, port) = start_fake(&[
        "--world",
        world.to_str().expect("utf-8"),
        "--start",
        "0",
        "--seed",
        "1",
        "--lockstep",
        "--robot-file",
        floor.to_str().expect("utf-8"),
    ]);
    let report = transfer_json(&dir, &port, &[]);
    assert_eq!(report.get("motors_stopped"), &Json::Bool(true));
    let (sim, robot) = (report.get("simulator"), report.get("robot"));
    assert_eq!((sim.num("steps"), robot.num("steps")), (150.0, 150.0));
    // Every reading of the robot is at least its floor, 80 > 50: every step is active.
    assert_eq!(robot.num("active_share"), 1.0, "{robot:?}");
    assert!(sim.num("active_share") < 0.95, "{sim:?}");
    assert!(robot.num("max_reading_raw") > sim.num("max_reading_raw"), "{sim:?}\n{robot:?}");
    assert!((sim.num("fitness") - robot.num("fitness")).abs() > 0.01, "{sim:?}\n{robot:?}");
}

#[test]
fn a_signal_mid_transfer_stops_the_motors_and_reports_the_steps_taken() {
    let dir = scratch("transfer-signal");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "");
    let world = world_path(WORLD);
    let mut child = ChildGuard(
        yaks()
            .args(["transfer", world.to_str().expect("utf-8"), "avoid.net", "--port", server.pty_path()])
            .args(["--start", "0", "--steps", "3000"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn transfer"),
    );
    // One read of the counters before the first step, then one after each: 3 steps done.
    let reads = |log: &[String]| log.iter().filter(|l| l.as_str() == "H").count() >= 4;
    assert!(server.wait_for(Duration::from_secs(10), reads), "transfer did not drive: {:?}", server.received());
    let killed = Command::new("sh").arg("-c").arg(format!("kill -INT {}", child.0.id())).status().expect("kill");
    assert!(killed.success());
    let status = child.wait_timeout(Duration::from_secs(10)).expect("transfer exits after SIGINT");
    assert_eq!(status.code(), Some(130));
    let received = server.received();
    assert_eq!(received.iter().rev().find(|l| l.starts_with("D,")).map(String::as_str), Some("D,0,0"));
    let mut out = String::new();
    std::io::Read::read_to_string(&mut child.0.stdout.take().expect("stdout"), &mut out).expect("read");
    assert!(out.contains("motors:      stopped (D,0,0 acknowledged)"), "{out}");
    let steps = out.lines().find(|l| l.starts_with("steps ")).expect("steps row");
    let cells: Vec<&str> = steps.split_whitespace().collect();
    assert_eq!(cells[1], cells[2], "both sides over the robot's steps: {out}");
    assert!(cells[1].parse::<u32>().is_ok_and(|n| (3..3000).contains(&n)), "{out}");
    // Every step whose speeds were sent is measured, the one whose wait the signal cut
    // short too: as many steps as motion commands the fake received.
    let driven = motion_commands(&received);
    assert_eq!(cells[1], driven.to_string(), "{driven} motion commands: {out}");
    assert!(out.contains("ended:       after"), "{out}");
}
