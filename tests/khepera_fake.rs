//! The fake Khepera as a robot, over real ptys: speeds up to the real ±127 taken and
//! reported, odometry that follows the wall clock in real-time mode, fresh sensor noise on
//! every read, and lockstep mode as it was. Each test sleeps at most 0.5 s.
#![cfg(feature = "cli")]

mod khepera_common;

use std::io::{Read, Write};
use std::process::Command;
use std::time::{Duration, Instant};

use serialport::SerialPort;

use khepera_common::*;
use yaks::khepera::fake::Clock;

/// A raw line exchange on a pty, timed.
struct Wire(Box<dyn SerialPort>);

/// A reply and when the exchange began and ended.
struct Timed {
    reply: String,
    sent: Instant,
    answered: Instant,
}

impl Wire {
    fn open(path: &str) -> Self {
        Self(serialport::new(path, 38400).timeout(Duration::from_secs(2)).open().expect("open pty"))
    }

    fn timed(&mut self, line: &str) -> Timed {
        let sent = Instant::now();
        self.0.write_all(format!("{line}\n").as_bytes()).expect("write");
        let mut got = Vec::new();
        let mut byte = [0u8; 1];
        while !got.ends_with(b"\r\n") {
            self.0.read_exact(&mut byte).expect("a reply within 2 s");
            got.push(byte[0]);
        }
        let answered = Instant::now();
        Timed { reply: String::from_utf8_lossy(&got).trim_end().to_string(), sent, answered }
    }

    fn say(&mut self, line: &str) -> String {
        self.timed(line).reply
    }
}

/// The two numbers of a reply like `h,250,-250`.
fn pair(reply: &str, key: &str) -> (i64, i64) {
    let v: Vec<i64> = reply
        .strip_prefix(key)
        .unwrap_or_else(|| panic!("{reply:?} is not a {key:?} reply"))
        .split(',')
        .map(|s| s.parse().expect("integer"))
        .collect();
    assert_eq!(v.len(), 2, "{reply}");
    (v[0], v[1])
}

/// `yaks-rs fake-khepera` in the test world, and its pty path.
fn fake_process(extra: &[&str]) -> (ChildGuard, String) {
    let world = world_path(WORLD);
    let mut args = vec![world.to_str().expect("utf-8"), "--start", "0"];
    args.extend_from_slice(extra);
    let (child, line) = start_fake(&args);
    let path = line.split(' ').next().expect("a path").to_string();
    (child, path)
}

/// `D,12,-12` then `E` gives `e,12,-12` (a fake that clamped to a full speed of 10 gave
/// `e,10,-10`). The process, as a user runs it.
#[test]
fn fake_khepera_takes_and_reports_speeds_up_to_127() {
    for mode in [&[][..], &["--lockstep"][..]] {
        let (_fake, pty) = fake_process(mode);
        let mut wire = Wire::open(&pty);
        assert_eq!(wire.say("D,12,-12"), "d");
        assert_eq!(wire.say("E"), "e,12,-12", "{mode:?}");
        // A client that scales to ±127 gets the robot it expects.
        assert_eq!(wire.say("D,127,-64"), "d");
        assert_eq!(wire.say("E"), "e,127,-64", "{mode:?}");
        // Beyond the limit: acknowledged, saturated at ±127.
        assert_eq!(wire.say("D,300,-1000"), "d");
        assert_eq!(wire.say("E"), "e,127,-127", "{mode:?}");
        assert_eq!(wire.say("D,0,0"), "d");
    }
}

/// Full speed is the controller's (drive --max-speed), not the robot's.
#[test]
fn fake_khepera_has_no_max_speed() {
    let out = Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
        .args(["fake-khepera", "--world", "x.world", "--max-speed", "10"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-speed"));
}

/// `G,0,0`, `D,5,5`, 0.5 s, `H`: about 250 pulses, exactly what the wall clock allows.
#[test]
fn real_time_odometry_agrees_with_elapsed_time() {
    let server = fake_server(Clock::RealTime, "");
    let mut wire = Wire::open(server.pty_path());
    assert_eq!(wire.say("G,0,0"), "g");
    let d = wire.timed("D,5,-5");
    std::thread::sleep(Duration::from_millis(500));
    let h = wire.timed("H");
    let (left, right) = pair(&h.reply, "h,");
    // The fake dates each line when it reads it, between our write and its reply: the
    // counters must lie between 5 pulses per 10 ms over the shortest and the longest span
    // (±1 for rounding). Scheduling delays widen the bounds, never break them.
    let pulses = |span: Duration| 5.0 * span.as_secs_f64() / 0.01;
    let (low, high) = (pulses(h.sent - d.answered) - 1.0, pulses(h.answered - d.sent) + 1.0);
    assert!((low..=high).contains(&(left as f64)), "{left} not in {low:.1}..{high:.1}");
    assert_eq!(right, -left);
    eprintln!("H after 0.5 s at 5 units: {left} pulses (bounds {low:.1}..{high:.1})");
    // Not in 100 ms jumps: two reads 20 ms apart differ by about 10 pulses.
    let a = wire.timed("H");
    std::thread::sleep(Duration::from_millis(20));
    let b = wire.timed("H");
    let gap = pair(&b.reply, "h,").0 - pair(&a.reply, "h,").0;
    let (low, high) = (pulses(b.sent - a.answered) - 1.0, pulses(b.answered - a.sent) + 1.0);
    assert!((low..=high).contains(&(gap as f64)), "{gap} not in {low:.1}..{high:.1}");
    // G mid-motion: the counters go on from the new values.
    assert_eq!(wire.say("G,1000,1000"), "g");
    let (l, r) = pair(&wire.say("H"), "h,");
    assert!(l >= 1000 && r <= 1000 && l - 1000 < 50, "{l},{r}");
    assert_eq!(wire.say("D,0,0"), "d");
}

/// Two `N` in a row differ in real-time mode; a seed gives the same readings for the same reads.
#[test]
fn real_time_reads_draw_fresh_noise() {
    let reads = |n: usize| {
        let server = fake_server(Clock::RealTime, "");
        let mut wire = Wire::open(server.pty_path());
        (0..n).map(|_| wire.say("N")).collect::<Vec<_>>()
    };
    let first = reads(6);
    for two in first.windows(2) {
        assert_ne!(two[0], two[1], "{first:?}");
    }
    // The robot stands still, so the timing of the reads does not matter.
    assert_eq!(reads(6), first);
}

/// Lockstep mode as it was: `N` is the step's reading until the next `D`, which steps once.
#[test]
fn lockstep_reads_repeat_within_a_step() {
    let server = fake_server(Clock::Lockstep, "");
    let mut wire = Wire::open(server.pty_path());
    let n = wire.say("N");
    assert_eq!(wire.say("N"), n);
    assert_eq!(wire.say("D,5,5"), "d");
    assert_eq!(server.steps(), 1);
    assert_eq!(wire.say("H"), "h,50,50");
    std::thread::sleep(Duration::from_millis(150));
    assert_eq!(wire.say("H"), "h,50,50", "the clock does not move a lockstep world");
    assert_eq!(server.steps(), 1);
}

/// A host that writes a motion and a stop and closes the port at once (a `drive` killed by a
/// second signal): the fake executes both before it notices the hang-up, every time.
#[test]
fn a_stop_written_just_before_the_host_hangs_up_is_executed() {
    let server = fake_server(Clock::RealTime, "");
    for attempt in 1..=30 {
        {
            let mut port = Wire::open(server.pty_path());
            port.0.write_all(b"D,10,10\nD,0,0\n").expect("write");
        }
        let hung_up = |log: &[String]| log.len() >= 2 * attempt;
        assert!(server.wait_for(Duration::from_secs(2), hung_up), "attempt {attempt}: {:?}", server.received());
        // The hang-up is noticed within a poll of the server; wait for it before the next open.
        std::thread::sleep(Duration::from_millis(30));
        let log = server.received();
        assert_eq!(log[log.len() - 2..], ["D,10,10", "D,0,0"], "attempt {attempt}");
        assert_eq!(server.speeds(), (0, 0), "attempt {attempt}");
    }
}

/// One line from a TCP stream (up to its LF), or `None` at the end of the stream.
fn tcp_line(stream: &mut std::net::TcpStream) -> Option<String> {
    let mut got = Vec::new();
    let mut byte = [0u8; 1];
    while !got.ends_with(b"\n") {
        if stream.read(&mut byte).expect("read within 2 s") == 0 {
            return None;
        }
        got.push(byte[0]);
    }
    Some(String::from_utf8_lossy(&got).trim_end().to_string())
}

/// The fake serves one TCP host at a time: a second one is told so at once and disconnected,
/// and a host silent for longer than the idle timeout is told so and dropped, which frees the
/// robot for the next.
#[test]
fn a_busy_fake_refuses_a_second_tcp_host_and_drops_an_idle_one() {
    use std::net::TcpStream;
    use yaks::khepera::fake::{BUSY_LINE, FaultSpec, ServeOptions};
    let options = ServeOptions {
        faults: FaultSpec::default(),
        tcp: Some("127.0.0.1:0".parse().expect("address")),
        tcp_idle: Some(Duration::from_millis(400)),
        ..ServeOptions::default()
    };
    let server = fake_server_options(Clock::RealTime, options);
    let address = server.tcp_addr().expect("tcp");
    let connect = || {
        let s = TcpStream::connect(address).expect("connect");
        s.set_read_timeout(Some(Duration::from_secs(2))).expect("timeout");
        s
    };
    let mut holder = connect();
    holder.write_all(b"B\n").expect("write");
    assert_eq!(tcp_line(&mut holder).as_deref(), Some("b,5.02,5.01"));
    let mut second = connect();
    assert_eq!(tcp_line(&mut second).as_deref(), Some(BUSY_LINE));
    assert_eq!(tcp_line(&mut second), None, "and disconnected");
    // The holder says nothing for 0.4 s.
    assert_eq!(tcp_line(&mut holder).as_deref(), Some("z,idle for 0.4 s: disconnected"));
    assert_eq!(tcp_line(&mut holder), None);
    let mut next = connect();
    next.write_all(b"B\n").expect("write");
    assert_eq!(tcp_line(&mut next).as_deref(), Some("b,5.02,5.01"));
}
