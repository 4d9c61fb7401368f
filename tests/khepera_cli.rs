//! `yaks-rs drive` and `yaks-rs fake-khepera` as separate processes: the equivalence with
//! `yaks-rs run`, Ctrl-C, TCP, input errors and the silent-robot bound. Every child is
//! killed when its test ends, and every wait is bounded.
#![cfg(feature = "cli")]

mod khepera_common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use khepera_common::*;
use yaks::controller::{NetFile, Network, NetworkKind};
use yaks::khepera::fake::Clock;

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

/// The proof that evolved networks run unchanged on the robot: `drive` against a lockstep
/// `fake-khepera` logs the same readings and speeds, step for step, as `run` in process.
/// `run` ends at a hit and the fake robot does not, so the drive runs as many steps as the
/// run lasted (300 unless it hit something; at least 50 for a meaningful test).
#[test]
fn drive_against_a_lockstep_fake_reproduces_run() {
    drive_reproduces_run("equivalence", AVOIDER_NET);
}

/// The same with a recurrent network: its state goes on from step to step on the robot as in
/// the simulator (an Elman version of the avoider, its context weights strong enough to
/// change what it does: it drives otherwise than the reactive avoider).
#[test]
fn a_recurrent_network_driven_in_lockstep_equals_run() {
    let reactive = NetFile::parse(AVOIDER_NET).expect("net").network;
    let (layers, weights) = (reactive.layers().to_vec(), reactive.weights());
    let mut elman = Vec::new();
    for (j, row) in weights[..36].chunks(9).enumerate() {
        elman.extend_from_slice(row);
        elman.extend((0..4).map(|k| if k == j { 3.0 } else { -1.0 }));
    }
    elman.extend_from_slice(&weights[36..]);
    let net = Network::with_kind(NetworkKind::Elman, layers, 1.0, elman).expect("elman");
    let text = NetFile::new(net).write();
    assert!(text.starts_with("yaks-net 2\n") && text.contains("network elman\n"), "{text}");
    assert_ne!(
        drive_reproduces_run("equivalence-elman", &text),
        drive_reproduces_run("equivalence-reactive", AVOIDER_NET),
        "the context changes the drive"
    );
}

/// `run` the network of `net_text` in process, then `drive` it on a lockstep fake robot with
/// the same start and seed, in the folder `name`: the same readings and speeds step for
/// step. Returns the logged steps.
fn drive_reproduces_run(name: &str, net_text: &str) -> Vec<String> {
    let dir = scratch(name);
    std::fs::write(dir.join("avoid.net"), net_text).expect("net");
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
    let (_fake, first) = start_fake(&[world, "--start", "0", "--seed", "1", "--lockstep", "--faults", "banner"]);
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
    got
}

/// `drive` on `port` (the in-process fake's), in real time, with a log; stdout and stderr piped.
fn spawn_drive(port: &str, dir: &Path, extra: &[&str]) -> ChildGuard {
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    ChildGuard(
        yaks()
            .args(["drive", "--port", port, "avoid.net", "--log", "d.csv"])
            .args(extra)
            .current_dir(dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn drive"),
    )
}

/// Wait until the fake has received `n` motion commands (`D` with a speed not zero).
fn wait_until_driving(server: &yaks::khepera::fake::FakeServer, n: usize) {
    let moving = |log: &[String]| log.iter().filter(|l| l.starts_with("D,") && *l != "D,0,0").count() >= n;
    assert!(server.wait_for(Duration::from_secs(10), moving), "drive did not start driving: {:?}", server.received());
}

/// Send `signal` (a name for the shell's `kill`, so the test needs no procps) to the child.
fn send_signal(child: &ChildGuard, signal: &str) {
    let killed = Command::new("sh").arg("-c").arg(format!("kill -{signal} {}", child.0.id())).status().expect("kill");
    assert!(killed.success(), "kill -{signal}");
}

/// The child's stdout and stderr, once it has exited.
fn outputs(child: &mut ChildGuard) -> (String, String) {
    use std::io::Read;
    let (mut out, mut err) = (String::new(), String::new());
    child.0.stdout.take().expect("stdout").read_to_string(&mut out).expect("read");
    child.0.stderr.take().expect("stderr").read_to_string(&mut err).expect("read");
    (out, err)
}

/// The log's rows, checked: the header, then whole rows of 12 numbers, steps 1, 2, 3...
fn log_rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).expect("log");
    assert!(text.is_empty() || text.ends_with('\n'), "a partial last row: {text:?}");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("step,time_s,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right"));
    let mut rows = 0;
    for (i, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 12, "row {}: {line}", i + 1);
        assert_eq!(fields[0], (i + 1).to_string(), "{line}");
        assert!(fields[1].parse::<f64>().is_ok_and(f64::is_finite), "{line}");
        for f in &fields[2..10] {
            assert!(f.parse::<u16>().is_ok_and(|v| v <= 1023), "{line}");
        }
        for f in &fields[10..] {
            assert!(f.parse::<i32>().is_ok(), "{line}");
        }
        rows += 1;
    }
    rows
}

/// A signal to a driving `drive`: the fake's last command is `D,0,0` (received before the
/// exit: drive waits for the acknowledgement, which the fake sends after logging the line),
/// the exit code is 128 + the signal's number, and the log holds a row for every step driven:
/// as many as the summary's steps and the motion commands the fake received.
fn a_signal_stops_the_motors(signal: &str, code: i32) {
    let dir = scratch(&format!("signal-{signal}"));
    let server = fake_server(Clock::RealTime, "");
    let mut drive = spawn_drive(server.pty_path(), &dir, &[]);
    // About a second of driving at the default 100 ms period.
    wait_until_driving(&server, 10);
    send_signal(&drive, signal);
    let status = drive.wait_timeout(Duration::from_secs(5)).expect("drive exits within 5 s of the signal");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    let (out, err) = outputs(&mut drive);
    assert_eq!(status.code(), Some(code), "{status:?}: {out}{err}");
    assert!(out.contains("motors:      stopped"), "{out}");
    assert!(err.contains(&format!("stopped by SIG{signal}")), "{err}");
    let rows = log_rows(&dir.join("d.csv"));
    let driven = motion_commands(&log);
    assert!(rows >= 9, "{rows} rows");
    assert_eq!(rows, driven, "{rows} rows for {driven} motion commands");
    assert!(out.contains(&format!("steps:       {rows}\n")), "{out}");
    assert!(out.contains(&format!("over {rows} steps")), "{out}");
    assert!(out.contains(&format!("log:         d.csv ({rows} rows)")), "{out}");
    // Every step read the sensors first; a signal between N and D leaves one N unanswered by
    // a D (the step not driven, not counted).
    let reads = log.iter().filter(|l| *l == "N").count();
    assert!(reads == rows || reads == rows + 1, "{reads} N for {rows} steps");
}

#[test]
fn sigint_stops_the_motors_before_drive_exits() {
    a_signal_stops_the_motors("INT", 130);
}

/// `timeout`, `kill`, `systemctl stop`.
#[test]
fn sigterm_stops_the_motors_before_drive_exits() {
    a_signal_stops_the_motors("TERM", 143);
}

/// A closed terminal or ssh session.
#[test]
fn sighup_stops_the_motors_before_drive_exits() {
    a_signal_stops_the_motors("HUP", 129);
}

/// Ctrl-\.
#[test]
fn sigquit_stops_the_motors_before_drive_exits() {
    a_signal_stops_the_motors("QUIT", 131);
}

/// A second signal while the main thread is still stopping the robot (a slow robot: 300 ms
/// per reply): the signal thread writes `D,0,0` itself and drive exits at once, saying that
/// the stop was written but not acknowledged. The fake executes it: over TCP it reads what
/// drive wrote after drive has exited; on a pty it reads what is left after the hang-up.
fn a_second_signal_writes_the_stop_itself_and_exits(tcp: bool) {
    let dir = scratch(&format!("second-signal-{tcp}"));
    let server = fake_server_with(Clock::RealTime, "delay=300", tcp.then(|| "127.0.0.1:0".parse().expect("address")));
    let port = match server.tcp_addr() {
        Some(addr) => format!("tcp:{addr}"),
        None => server.pty_path().to_string(),
    };
    let mut drive = spawn_drive(&port, &dir, &["--reply-margin-ms", "1000"]);
    wait_until_driving(&server, 2);
    send_signal(&drive, "TERM");
    std::thread::sleep(Duration::from_millis(100));
    send_signal(&drive, "TERM");
    let status = drive.wait_timeout(Duration::from_secs(5)).expect("drive exits at the second signal");
    let (out, err) = outputs(&mut drive);
    assert_eq!(status.code(), Some(143), "{out}{err}");
    assert!(err.contains("SIGTERM again: wrote D,0,0, unacknowledged (the motors may still run); gave up"), "{err}");
    // The fake reads the stop after the replies it is still delaying.
    let stopped = |l: &[String]| l.last().is_some_and(|l| l == "D,0,0");
    assert!(server.wait_for(Duration::from_secs(5), stopped), "{:?}", server.received());
    assert_eq!(server.speeds(), (0, 0));
}

#[test]
fn a_second_signal_writes_the_stop_itself_and_exits_over_tcp() {
    a_second_signal_writes_the_stop_itself_and_exits(true);
}

#[test]
fn a_second_signal_writes_the_stop_itself_and_exits_on_a_pty() {
    a_second_signal_writes_the_stop_itself_and_exits(false);
}

/// A robot that stops answering mid-run: an error (exit 1), the motors stopped (the fake
/// still executes what it receives), the rows so far in the log.
#[test]
fn an_error_mid_run_stops_the_motors() {
    let dir = scratch("mute");
    let server = fake_server(Clock::RealTime, "mute-after=30");
    let mut drive = spawn_drive(server.pty_path(), &dir, &[]);
    let status = drive.wait_timeout(Duration::from_secs(15)).expect("drive gives up");
    let (out, err) = outputs(&mut drive);
    assert_eq!(status.code(), Some(1), "{out}{err}");
    assert!(err.contains("did not answer") && !err.contains("too late"), "{err}");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    let rows = log_rows(&dir.join("d.csv"));
    assert!(rows >= 10, "{rows} rows");
}

/// A log on a full disk: the header cannot be written, so drive fails before it even opens
/// the robot (exit 1, naming the file).
#[test]
fn a_log_on_a_full_disk_fails_before_the_robot_moves() {
    let dir = scratch("dev-full");
    let server = fake_server(Clock::RealTime, "");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let mut drive = yaks();
    drive.args(["drive", "--port", server.pty_path(), "avoid.net", "--log", "/dev/full"]).current_dir(&dir);
    let out = output_within(drive, Duration::from_secs(10));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write /dev/full: No space left on device"), "{err}");
    assert!(!server.received().iter().any(|l| l.starts_with('D')), "{:?}", server.received());
}

/// The log fills up mid-run (a file-size limit, which fails a write as a full disk does: the
/// shell's `ulimit -f`, in 512-byte blocks for sh, 1024 for bash): the robot is stopped at that
/// step, the error names the file, and the log keeps whole rows only.
#[test]
fn a_log_write_failing_mid_run_stops_the_motors_at_once() {
    let dir = scratch("fsize");
    let server = fake_server(Clock::RealTime, "");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let mut drive = ChildGuard(
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -f 2 && exec \"$0\" \"$@\"")
            .arg(env!("CARGO_BIN_EXE_yaks-rs"))
            .args(["drive", "--port", server.pty_path(), "avoid.net", "--log", "d.csv"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn"),
    );
    let status = drive.wait_timeout(Duration::from_secs(15)).expect("drive stops when the log is full");
    let (out, err) = outputs(&mut drive);
    assert_eq!(status.code(), Some(1), "{out}{err}");
    assert!(err.contains("error: cannot write d.csv: File too large"), "{err}");
    assert!(err.contains("the robot was stopped at step"), "{err}");
    let log = server.received();
    assert_eq!(log.last().map(String::as_str), Some("D,0,0"), "{log:?}");
    assert_eq!(server.speeds(), (0, 0));
    let size = std::fs::metadata(dir.join("d.csv")).expect("log").len();
    assert!(size <= 2048, "{size} bytes");
    let rows = log_rows(&dir.join("d.csv"));
    assert!(rows > 5, "{rows} rows");
    assert!(err.contains(&format!("the log keeps the {rows} rows before")), "{err}");
    // Stopped at the first row that did not fit: one motion command more than rows logged.
    let driven = motion_commands(&log);
    assert!(driven <= rows + 1, "{driven} motion commands for {rows} rows");
}

#[test]
fn fake_khepera_serves_tcp_too() {
    let dir = scratch("tcp");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    let world = world_path(WORLD);
    let (_fake, first) =
        start_fake(&[world.to_str().expect("utf-8"), "--start", "0", "--lockstep", "--tcp", "127.0.0.1:0"]);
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
    // A port that does not open is bad input too; no log is left behind.
    for port in ["/dev/ttyYAKS-missing", "/dev/null", "tcp:127.0.0.1:1"] {
        let out = run(&["--port", port, "avoid.net", "--log", "never.csv"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{port}: {err}");
        assert!(err.starts_with("error: ") && err.contains(port.trim_start_matches("tcp:")), "{port}: {err}");
        assert!(!dir.join("never.csv").exists(), "{port}: a log without a run");
    }
    let out = run(&["--port", "/dev/ttyYAKS-missing", "avoid.net"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    // fake-khepera takes the world as every other command does; --world still works.
    for args in [&["x.world", "--faults", "fast"][..], &["--world", "x.world", "--faults", "fast"]] {
        let out = yaks().arg("fake-khepera").args(args).output().expect("run");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("unknown fault"), "{args:?}");
    }
    let help = yaks().args(["fake-khepera", "--help"]).output().expect("run");
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("[WORLD]") && !help.contains("--world"), "{help}");
    assert!(help.contains("--tcp-idle-timeout-s <S>") && help.contains("[default: 60]"), "{help}");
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

/// A robot that answers, but 250 ms late: reported as late, naming the flag that fixes it,
/// without the serial hints (baud rate, jumpers, cable) on `tcp:`; with the margin it
/// suggests, the same robot drives.
#[test]
fn a_late_robot_is_reported_as_late_with_the_flag_that_fixes_it() {
    let dir = scratch("late");
    std::fs::write(dir.join("avoid.net"), AVOIDER_NET).expect("net");
    // 20 steps: with retries a few steps may limp through on replies that came for earlier
    // tries; 20 do not.
    let drive = |port: &str, extra: &[&str]| {
        let mut c = yaks();
        c.args(["drive", "--port", port, "avoid.net"]).args(extra).current_dir(&dir);
        output_within(c, Duration::from_secs(30))
    };
    let tcp = Some("127.0.0.1:0".parse().expect("address"));
    let late_server = fake_server_with(Clock::RealTime, "delay=250", tcp);
    let late_tcp = format!("tcp:{}", late_server.tcp_addr().expect("tcp"));
    let out = drive(&late_tcp, &["--steps", "20"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("answers, but too late") && err.contains("--reply-margin-ms"), "{err}");
    for serial_hint in ["baud", "jumper", "cable", "garbage"] {
        assert!(!err.contains(serial_hint), "{serial_hint}: {err}");
    }
    let suggested: String = err
        .split("--reply-margin-ms ")
        .nth(1)
        .expect("a suggested margin")
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    assert!(suggested.parse::<u64>().is_ok_and(|ms| ms >= 300), "{err}");

    // Late on a serial port (the pty) too: late, not a wrong baud rate.
    let pty_server = fake_server(Clock::RealTime, "delay=250");
    let out = drive(pty_server.pty_path(), &["--steps", "20", "--reply-margin-ms", "20"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("answers, but too late") && !err.contains("wrong baud rate"), "{err}");

    // The suggested margin works.
    let patient = fake_server_with(Clock::RealTime, "delay=250", tcp);
    let port = format!("tcp:{}", patient.tcp_addr().expect("tcp"));
    let out = drive(&port, &["--reply-margin-ms", &suggested, "--duration", "1.5"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("retries:     0 (") && !stdout.contains("baud"), "{stdout}");

    // A silent robot on TCP: no serial hints either.
    let silent = fake_server_with(Clock::RealTime, "silent", tcp);
    let out = drive(&format!("tcp:{}", silent.tcp_addr().expect("tcp")), &["--steps", "20"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("no Khepera answered on tcp:"), "{err}");
    for serial_hint in ["baud", "jumper", "cable"] {
        assert!(!err.contains(serial_hint), "{serial_hint}: {err}");
    }
}
