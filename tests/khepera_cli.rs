//! `yaks-rs drive` and `yaks-rs fake-khepera` as separate processes: the equivalence with
//! `yaks-rs run`, Ctrl-C, TCP, input errors and the silent-robot bound. Every child is
//! killed when its test ends, and every wait is bounded.

mod khepera_common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use khepera_common::*;
use yaks::khepera::fake::Clock;

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

/// Run a command to its end, killing it after `timeout`.
fn output_within(mut cmd: Command, timeout: Duration) -> Output {
    let mut child = ChildGuard(cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("spawn"));
    let status = child.wait_timeout(timeout);
    assert!(status.is_some(), "{cmd:?} did not finish within {timeout:?}");
    let mut out = String::new();
    let mut err = String::new();
    use std::io::Read;
    child.0.stdout.take().expect("stdout").read_to_string(&mut out).expect("read");
    child.0.stderr.take().expect("stderr").read_to_string(&mut err).expect("read");
    Output { status: status.expect("status"), stdout: out.into_bytes(), stderr: err.into_bytes() }
}

/// Start `yaks-rs fake-khepera` and read its first line (the pty path, maybe a TCP address).
fn start_fake(args: &[&str]) -> (ChildGuard, String) {
    let mut child = ChildGuard(
        yaks().arg("fake-khepera").args(args).stdout(Stdio::piped()).stderr(Stdio::null()).spawn().expect("spawn"),
    );
    let stdout = child.0.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(10)).expect("the fake prints its pty path");
    (child, line.trim().to_string())
}

/// The `ir0..ir7,left,right` columns of a CSV whose header names them.
fn columns(path: &Path, skip_step_zero: bool) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let wanted: Vec<usize> = ["ir0", "ir1", "ir2", "ir3", "ir4", "ir5", "ir6", "ir7", "left", "right"].map(at).to_vec();
    let step = at("step");
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| !(skip_step_zero && f[step] == "0"))
        .map(|f| wanted.iter().map(|&i| f[i]).collect::<Vec<_>>().join(","))
        .collect()
}

/// The proof that evolved networks run unchanged on the robot: `drive` against a lockstep
/// `fake-khepera` logs the same readings and speeds, step for step, as `run` in process.
/// `run` ends at a hit and the fake robot does not, so the drive runs as many steps as the
/// run lasted (300 unless it hit something; at least 50 for a meaningful test).
#[test]
fn drive_against_a_lockstep_fake_reproduces_run() {
    let dir = scratch("equivalence");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let mut run = yaks();
    run.args(["run", world, "avoid.net", "--start", "0", "--seed", "1", "--steps", "300", "--trajectory", "run.csv"])
        .current_dir(&dir);
    let out = output_within(run, Duration::from_secs(30));
    let run_stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{run_stdout}{}", String::from_utf8_lossy(&out.stderr));
    let expected = columns(&dir.join("run.csv"), true);
    let hit = run_stdout.contains("ended by a hit");
    assert!(expected.len() >= 50, "the run is too short to compare: {run_stdout}");
    let steps = expected.len().to_string();

    // Two processes, and the banner waiting on the pty when the driver opens it (the
    // two-process TCSAFLUSH pitfall of the crates reference).
    let (_fake, first) =
        start_fake(&["--world", world, "--start", "0", "--seed", "1", "--lockstep", "--faults", "banner"]);
    let mut drive = yaks();
    drive
        .args(["drive", "--port", &first, "avoid.net", "--steps", &steps, "--period-ms", "0", "--log", "drive.csv"])
        .current_dir(&dir);
    let out = output_within(drive, Duration::from_secs(30));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains(&format!("steps:       {steps}\n")), "{stdout}");
    assert!(stdout.contains("motors:      stopped"), "{stdout}");

    let got = columns(&dir.join("drive.csv"), false);
    for (i, (e, g)) in expected.iter().zip(&got).enumerate() {
        assert_eq!(e, g, "step {}", i + 1);
    }
    assert_eq!(expected.len(), got.len());
    // Without a hit, the fitness measured on the (fake) robot is the simulator's.
    if !hit {
        let fitness = |text: &str| {
            text.lines()
                .find(|l| l.starts_with("fitness:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .map(str::to_string)
        };
        assert_eq!(fitness(&stdout), fitness(&run_stdout), "{stdout}\n{run_stdout}");
    }
}

/// SIGINT to `drive`: the fake receives `D,0,0` before the program exits.
#[test]
fn sigint_stops_the_motors_before_drive_exits() {
    let dir = scratch("sigint");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "");
    let mut drive = ChildGuard(
        yaks()
            .args(["drive", "--port", server.pty_path(), "avoid.net"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn drive"),
    );
    let moving = |log: &[String]| log.iter().filter(|l| l.starts_with("D,") && *l != "D,0,0").count() >= 3;
    assert!(server.wait_for(Duration::from_secs(10), moving), "drive did not start driving: {:?}", server.received());
    // The shell's own `kill`, so the test needs no procps; the pid is our child's.
    let killed = Command::new("sh").arg("-c").arg(format!("kill -INT {}", drive.0.id())).status().expect("kill -INT");
    assert!(killed.success());
    let status = drive.wait_timeout(Duration::from_secs(5)).expect("drive exits within 5 s of SIGINT");
    // Received before the exit: drive waits for the acknowledgement, which the fake sends
    // after logging the line.
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    let mut out = String::new();
    use std::io::Read;
    drive.0.stdout.take().expect("stdout").read_to_string(&mut out).expect("read");
    assert!(status.success(), "{status:?}: {out}");
    assert!(out.contains("stopped by Ctrl-C") && out.contains("motors:      stopped"), "{out}");
}

#[test]
fn fake_khepera_serves_tcp_too() {
    let dir = scratch("tcp");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let (_fake, first) =
        start_fake(&["--world", world.to_str().expect("utf-8"), "--start", "0", "--lockstep", "--tcp", "127.0.0.1:0"]);
    let mut words = first.split(' ');
    let pty = words.next().expect("pty path");
    let tcp = words.next().expect("tcp address");
    assert!(pty.starts_with("/dev/"), "{first}");
    assert!(tcp.starts_with("tcp:127.0.0.1:"), "{first}");
    let mut drive = yaks();
    drive
        .args(["drive", "--port", tcp, "avoid.net", "--steps", "20", "--period-ms", "0", "--log", "tcp.csv"])
        .current_dir(&dir);
    let out = output_within(drive, Duration::from_secs(20));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<String> = reference_rows(20)
        .iter()
        .map(|(p, (l, r))| format!("{},{l},{r}", p.map(|v| v.to_string()).join(",")))
        .collect();
    assert_eq!(columns(&dir.join("tcp.csv"), false), rows);
}

#[test]
fn drive_in_real_time_keeps_the_period() {
    let dir = scratch("period");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "pace");
    let mut drive = yaks();
    drive
        .args(["drive", "--port", server.pty_path(), "avoid.net", "--steps", "10", "--log", "rt.csv"])
        .current_dir(&dir);
    let t = Instant::now();
    let out = output_within(drive, Duration::from_secs(20));
    let took = t.elapsed();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("late ticks:  0 of 10"), "{stdout}");
    assert!(took >= Duration::from_millis(1000), "{took:?}");
    let times: Vec<f64> = std::fs::read_to_string(dir.join("rt.csv"))
        .expect("log")
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).expect("time_s").parse().expect("number"))
        .collect();
    assert_eq!(times.len(), 10);
    for (k, t) in times.iter().enumerate() {
        assert!((t - 0.1 * k as f64).abs() < 0.03, "step {} read at {t} s", k + 1);
    }
}

#[test]
fn drive_rejects_bad_input_and_reports_missing_ports() {
    let dir = scratch("inputs");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let run = |args: &[&str]| {
        let mut c = yaks();
        c.arg("drive").args(args).current_dir(&dir);
        output_within(c, Duration::from_secs(10))
    };
    let out = run(&["--port", "/dev/null", "avoid.net", "--baud", "12345"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--baud must be one of"));
    let out = run(&["--port", "/dev/null", "missing.net"]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&["--port", "/dev/null", "avoid.net", "--steps", "3", "--duration", "1"]);
    assert_eq!(out.status.code(), Some(2), "--steps and --duration exclude each other");
    let out = run(&["--port", "/dev/ttyYAKS-missing", "avoid.net"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    let out = yaks().args(["fake-khepera", "--world", "x.world", "--faults", "fast"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown fault"));
}

/// With the default timeouts, a robot that never answers is reported well within 10 s.
#[test]
fn drive_reports_a_silent_robot_within_10_s() {
    let dir = scratch("silent");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let server = fake_server(Clock::RealTime, "silent");
    let mut drive = yaks();
    drive.args(["drive", "--port", server.pty_path(), "avoid.net"]).current_dir(&dir);
    let t = Instant::now();
    let out = output_within(drive, Duration::from_secs(10));
    let took = t.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    let want = format!("no Khepera answered on {} at 38400 baud: check the baud-rate jumpers", server.pty_path());
    assert!(stderr.contains(&want), "{stderr}");
    assert!(took < Duration::from_secs(10), "{took:?}");
    eprintln!("drive reported the silent robot in {took:?}");
}
