//! `yaks-rs serve`: the Yaks TCP protocol driven by a Python client with plain sockets, and
//! a team of one in lockstep reproducing `run` through `drive`.
#![cfg(feature = "cli")]

mod data_common;
mod khepera_common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use khepera_common::*;

/// Start `yaks-rs serve` with `args`; the child and its address (`tcp:HOST:PORT`).
fn start_serve(args: &[&str]) -> (ChildGuard, String) {
    start_yaks("serve", args)
}

/// Run `cmd` to its end within `timeout`; (success, stdout, stderr).
fn finish(cmd: &mut Command, timeout: Duration) -> (bool, String, String) {
    let out = output_within(std::mem::replace(cmd, Command::new("true")), timeout);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Whether python3 runs (under CI it must; without it a test says it skipped).
fn have_python() -> bool {
    if Command::new("python3").arg("--version").output().is_err() {
        data_common::needs("needs python3", data_common::ci());
        return false;
    }
    true
}

/// `tests/yaks_client.py` against `serve`, at `address` (`tcp:HOST:PORT`): success, stdout
/// and stderr.
fn yaks_client(address: &str) -> (bool, String, String) {
    let address = address.strip_prefix("tcp:").expect("tcp: address");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/yaks_client.py");
    finish(Command::new("python3").arg(&script).arg(address), Duration::from_secs(30))
}

/// The README's `serve` command (three robots in the maze, lockstep): the client counts the
/// robots and gives each its speeds, so the world steps.
#[test]
fn the_python_client_works_with_the_readme_serve_command() {
    if !have_python() {
        return;
    }
    let maze = world_path("maze.world");
    let (_serve, address) =
        start_serve(&[maze.to_str().expect("utf-8"), "--tcp", "127.0.0.1:0", "--robots", "3", "--lockstep"]);
    let (ok, out, err) = yaks_client(&address);
    assert!(ok, "{out}{err}");
    assert!(out.starts_with("ground 1 at step ") || out.starts_with("robot 1 reached no zone in 60 steps"), "{out}");
}

/// The ground sensor sees the visit whether the zone stays or, as a maze world's zones do
/// by default, moves away in the step that entered it.
#[test]
fn a_python_client_drives_two_robots_with_star_n_and_reads_the_ground_sensor() {
    if !have_python() {
        return;
    }
    let dir = scratch("serve-python");
    // Robot 0 far from the zone; robot 1 facing it, 300 mm from its centre (the bodies touch
    // at 60 + 35 mm).
    let world = "arena 1000 1000\nstart 200 200 90\nstart 300 600 0\nzone 600 600 60\n";
    std::fs::write(dir.join("zone.world"), world).expect("world");
    let world = dir.join("zone.world");
    for relocate in ["--relocate-zones=true", "--relocate-zones=false"] {
        let (_serve, address) = start_serve(&[
            world.to_str().expect("utf-8"),
            "--tcp",
            "127.0.0.1:0",
            "--robots",
            "2",
            "--lockstep",
            "--start",
            "0",
            "--motor-noise",
            "0",
            relocate,
        ]);
        let (ok, out, err) = yaks_client(&address);
        assert!(ok, "{relocate}: {out}{err}");
        // 205 mm at 10 units (8.33 mm a step): the 25th step enters the zone.
        assert_eq!(out.trim(), "ground 1 at step 25", "{relocate}: {err}");
    }
}

#[test]
fn a_lockstep_team_of_one_gives_the_log_of_run() {
    let dir = scratch("serve-run");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let yaks = || Command::new(env!("CARGO_BIN_EXE_yaks-rs"));
    let (ok, run_out, err) = finish(
        yaks()
            .args([
                "run",
                world,
                "avoid.net",
                "--start",
                "0",
                "--seed",
                "1",
                "--steps",
                "300",
                "--trajectory",
                "run.csv",
            ])
            .current_dir(&dir),
        Duration::from_secs(30),
    );
    assert!(ok, "{run_out}{err}");
    let expected = columns(&dir.join("run.csv"), true);
    assert!(expected.len() >= 50, "the run is too short to compare: {run_out}");
    let steps = expected.len().to_string();
    let (_serve, address) =
        start_serve(&[world, "--tcp", "127.0.0.1:0", "--robots", "1", "--lockstep", "--start", "0", "--seed", "1"]);
    let (ok, out, err) = finish(
        yaks()
            .args([
                "drive",
                "--port",
                &address,
                "avoid.net",
                "--steps",
                &steps,
                "--period-ms",
                "0",
                "--log",
                "drive.csv",
            ])
            .current_dir(&dir),
        Duration::from_secs(30),
    );
    assert!(ok, "{out}{err}");
    let got = columns(&dir.join("drive.csv"), false);
    assert_eq!(got.len(), expected.len());
    for (i, (e, g)) in expected.iter().zip(&got).enumerate() {
        assert_eq!(e, g, "step {}", i + 1);
    }
}

/// One line to a TCP server and its answer.
fn ask(stream: &mut std::net::TcpStream, line: &str) -> String {
    use std::io::{BufRead, BufReader, Write};
    stream.write_all(format!("{line}\n").as_bytes()).expect("write");
    let mut reply = String::new();
    BufReader::new(stream).read_line(&mut reply).expect("a reply");
    reply.trim_end().to_string()
}

/// A plain `drive` against a lockstep team of two would drive robot 0 of a world that never
/// steps: its speeds are refused, it says how to pick a robot, and it exits 1 after no step.
/// With `--robot K`, two drives drive the two robots, the world steps and every robot's
/// position counters move; `--robot` against a single robot is refused.
#[test]
fn drive_selects_its_robot_of_a_lockstep_team_or_is_refused() {
    let dir = scratch("serve-drive-robot");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let yaks = || Command::new(env!("CARGO_BIN_EXE_yaks-rs"));
    let (_serve, address) =
        start_serve(&[world, "--tcp", "127.0.0.1:0", "--robots", "2", "--lockstep", "--start", "0", "--seed", "1"]);
    let drive = |extra: &[&str]| {
        let mut c = yaks();
        c.args(["drive", "--port", &address, "avoid.net", "--steps", "10"]).args(extra).current_dir(&dir);
        c
    };
    let (ok, out, err) = finish(&mut drive(&["--period-ms", "0", "--log", "refused.csv"]), Duration::from_secs(30));
    assert!(!ok, "{out}{err}");
    assert!(err.contains("lockstep team of 2 robots: select one first, *0 to *1 (drive --robot K)"), "{err}");
    assert!(out.contains("steps:       0\n"), "{out}");
    assert!(out.contains("log:         none (refused.csv removed: no step was driven)"), "{out}");
    assert!(!dir.join("refused.csv").exists(), "a header-only log");

    let mut first = drive(&["--robot", "0"]);
    let first = std::thread::spawn(move || finish(&mut first, Duration::from_secs(30)));
    let (ok, out, err) = finish(&mut drive(&["--robot", "1"]), Duration::from_secs(30));
    assert!(ok, "{out}{err}");
    assert!(out.contains(", robot 1 of the team"), "{out}");
    let (ok, out, err) = first.join().expect("drive --robot 0");
    assert!(ok, "{out}{err}");
    let mut watch = std::net::TcpStream::connect(address.strip_prefix("tcp:").expect("tcp:")).expect("connect");
    for k in ["0", "1"] {
        assert_eq!(ask(&mut watch, &format!("*{k}")), format!("*{k}"));
        let h = ask(&mut watch, "H");
        assert!(h.starts_with("h,") && h != "h,0,0", "robot {k}: {h}");
        assert_eq!(ask(&mut watch, "E"), "e,0,0", "robot {k} stopped");
    }

    let (_fake, line) = start_fake(&[world, "--tcp", "127.0.0.1:0"]);
    let tcp = line.split(' ').nth(1).expect("a TCP address").to_string();
    let mut single = yaks();
    single.args(["drive", "--port", &tcp, "avoid.net", "--robot", "0"]).current_dir(&dir);
    let out = output_within(single, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("it is a single robot, not a team server"), "{err}");
}

/// The maze moves its zones in `run` (its experiment's), and so, by default, in `serve` and
/// `fake-khepera`: driven in lockstep, the maze champion's log is `run`'s step for step, past
/// its zone visits.
#[test]
fn a_lockstep_maze_moves_its_zones_as_run_does() {
    let dir = scratch("serve-maze");
    let net = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maze-champion.net");
    let net = net.to_str().expect("utf-8");
    let world = world_path("maze.world");
    let world = world.to_str().expect("utf-8");
    let yaks = || Command::new(env!("CARGO_BIN_EXE_yaks-rs"));
    let episode = ["--start", "0", "--seed", "1"];
    let (ok, run_out, err) = finish(
        yaks().args(["run", world, net, "--steps", "600", "--trajectory", "run.csv"]).args(episode).current_dir(&dir),
        Duration::from_secs(30),
    );
    assert!(ok, "{run_out}{err}");
    assert!(run_out.contains("experiment:  maze") && !run_out.contains("zone visits: 0"), "{run_out}");
    let expected = columns(&dir.join("run.csv"), true);
    let steps = expected.len().to_string();
    for (command, args) in [
        ("serve", &[world, "--tcp", "127.0.0.1:0", "--lockstep"][..]),
        ("fake-khepera", &["--world", world, "--lockstep"][..]),
    ] {
        let (_child, first) = start_yaks(command, &[args, &episode].concat());
        let port = first.split(' ').next().expect("an address");
        let log = format!("{command}.csv");
        let (ok, out, err) = finish(
            yaks()
                .args(["drive", "--port", port, net, "--steps", &steps, "--period-ms", "0", "--log", &log])
                .current_dir(&dir),
            Duration::from_secs(60),
        );
        assert!(ok, "{command}: {out}{err}");
        let got = columns(&dir.join(&log), false);
        assert_eq!(got.len(), expected.len(), "{command}");
        for (i, (e, g)) in expected.iter().zip(&got).enumerate() {
            assert_eq!(e, g, "{command}: step {}", i + 1);
        }
    }
}
