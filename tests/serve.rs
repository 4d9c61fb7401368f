//! `yaks-rs serve`: the Yaks TCP protocol driven by a Python client with plain sockets, and
//! a team of one in lockstep reproducing `run` through `drive`.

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

#[test]
fn a_python_client_drives_two_robots_with_star_n_and_reads_the_ground_sensor() {
    if Command::new("python3").arg("--version").output().is_err() {
        data_common::needs("needs python3", data_common::ci());
        return;
    }
    let dir = scratch("serve-python");
    // Robot 0 far from the zone; robot 1 facing it, 300 mm from its centre (the bodies touch
    // at 60 + 35 mm).
    let world = "arena 1000 1000\nstart 200 200 90\nstart 300 600 0\nzone 600 600 60\n";
    std::fs::write(dir.join("zone.world"), world).expect("world");
    let world = dir.join("zone.world");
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
    ]);
    let address = address.strip_prefix("tcp:").expect("tcp: address");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/yaks_client.py");
    let (ok, out, err) = finish(Command::new("python3").arg(&script).arg(address), Duration::from_secs(30));
    assert!(ok, "{out}{err}");
    // 205 mm at 10 units (8.33 mm a step): the 25th step enters the zone.
    assert_eq!(out.trim(), "ground 1 at step 25", "{err}");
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
