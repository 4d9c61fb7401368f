//! Helpers shared by the `khepera_*` tests: a fake robot on a pty, the reference run in
//! process, a hand-made network, children that cannot outlive a test.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use yaks::controller::{NetController, NetFile, control_step};
use yaks::khepera::driver::{DriverConfig, DriverError, KheperaRobot, LinkStats};
use yaks::khepera::fake::{self, Clock, FakeServer, FaultSpec, ServeOptions};
use yaks::robot::ProximityRaw;
use yaks::sim::sensor::GeometricIr;
use yaks::sim::{Body, Model, Scene, SimConfig, SimRobot, StartChoice};
use yaks::world::World;

/// A hand-made obstacle avoider (8-4-2): hidden 0 sees the left sensors, hidden 1 the right
/// ones, and each pushes the wheel on its side. In `avoid-walls.world` from start 0 with
/// seed 1 it drove 300 steps without a hit (with the IR model of December 2026); the tests
/// do not depend on that: a hit ends `run`'s log, and only that prefix is compared.
pub const AVOIDER_NET: &str = "yaks-net 1
# hand-made obstacle avoider for the driver tests
layers 8 4 2
weights
-2 20 20 20 0 0 0 0 0
-2 0 0 0 20 20 20 0 0
0 0 0 0 0 0 0 0 0
0 0 0 0 0 0 0 0 0
0.5 3 -3 0 0
0.5 -3 3 0 0
";

/// The world the equivalence tests use, and its start and seed.
pub const WORLD: &str = "avoid-walls.world";
pub const START: usize = 0;
pub const SEED: u64 = 1;

/// One control step as both logs record it: raw readings and the speeds sent.
pub type Row = (ProximityRaw, (i32, i32));

pub fn world_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds").join(name)
}

pub fn world(name: &str) -> World {
    let path = world_path(name);
    let bytes = std::fs::read(&path).expect("world file");
    yaks::world::parse_bytes(name, &bytes).expect("world parses").0
}

/// What `yaks-rs run` simulates by default: motor noise 0.05, full speed 10.
pub fn run_config() -> SimConfig {
    SimConfig { max_speed: 10, motor_noise: 0.05, ..SimConfig::default() }
}

pub fn controller() -> NetController {
    NetController::new(NetFile::parse(AVOIDER_NET).expect("net parses").network).expect("8-4-2")
}

/// A fake robot in the test world on a pty.
pub fn fake_server(clock: Clock, faults: &str) -> FakeServer {
    fake_server_with(clock, faults, None)
}

pub fn fake_server_with(clock: Clock, faults: &str, tcp: Option<std::net::SocketAddr>) -> FakeServer {
    let faults: FaultSpec = faults.parse().expect("fault spec");
    fake_server_options(clock, ServeOptions { faults, tcp, ..ServeOptions::default() })
}

/// A fake robot in the test world, served with `options`.
pub fn fake_server_options(clock: Clock, options: ServeOptions) -> FakeServer {
    let brain = fake::simulated(
        world(WORLD),
        Box::new(GeometricIr::default()),
        run_config(),
        StartChoice::Index(START),
        SEED,
        clock,
    )
    .expect("start");
    FakeServer::start(brain, options).expect("pty")
}

/// The reference: `steps` control steps in process, as `yaks-rs run` takes them (but going
/// on after a hit, as the fake robot does).
pub fn reference_rows(steps: u64) -> Vec<Row> {
    let world = world(WORLD);
    let ir = GeometricIr::default();
    let scene = Scene::new(&world, Body::new(Model::KheperaII).scene_reach_mm(&ir));
    let mut robot = SimRobot::new(&world, &scene, &ir, run_config(), StartChoice::Index(START), SEED).expect("start");
    let mut c = controller();
    (0..steps)
        .map(|_| {
            let Ok(s) = control_step(&mut robot, &mut c);
            (s.raw, s.units)
        })
        .collect()
}

/// Drive `steps` control steps through the serial driver.
pub fn drive_rows(port: &str, config: DriverConfig, steps: u64) -> Result<(Vec<Row>, LinkStats), DriverError> {
    let mut robot = KheperaRobot::open(port, config)?;
    let mut c = controller();
    let mut rows = Vec::new();
    for _ in 0..steps {
        let s = control_step(&mut robot, &mut c)?;
        rows.push((s.raw, s.units));
    }
    robot.stop()?;
    Ok((rows, robot.stats()))
}

/// A driver configuration for tests: short margin and drain, no waiting between steps.
pub fn quick(margin_ms: u64) -> DriverConfig {
    DriverConfig { period: Duration::ZERO, ..DriverConfig::quick(Duration::from_millis(margin_ms)) }
}

/// A scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("yaks-khepera-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// A child process killed (by its handle) when the test ends, however it ends.
pub struct ChildGuard(pub Child);

impl ChildGuard {
    /// Wait for the exit at most `timeout`; `None` if it is still running.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.0.try_wait().expect("try_wait") {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start `yaks-rs fake-khepera ARGS` and read its first line (the pty path, maybe a TCP address).
pub fn start_fake(args: &[&str]) -> (ChildGuard, String) {
    start_yaks("fake-khepera", args)
}

/// Start `yaks-rs SUBCOMMAND ARGS` and read the first line it prints (the address it serves).
pub fn start_yaks(subcommand: &str, args: &[&str]) -> (ChildGuard, String) {
    let mut child = ChildGuard(
        Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
            .arg(subcommand)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn"),
    );
    let stdout = child.0.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(10)).unwrap_or_else(|_| panic!("{subcommand} prints its address"));
    (child, line.trim().to_string())
}

/// Run a command to its end, killing it after `timeout`.
pub fn output_within(mut cmd: Command, timeout: Duration) -> Output {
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

/// The `ir0..ir7,left,right` columns of a CSV whose header names them (without step 0 when
/// asked).
pub fn columns(path: &std::path::Path, skip_step_zero: bool) -> Vec<String> {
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

/// The motion commands the fake received: every `D` but the stops at the end.
pub fn motion_commands(log: &[String]) -> usize {
    let d: Vec<&String> = log.iter().filter(|l| l.starts_with("D,")).collect();
    d.len() - d.iter().rev().take_while(|l| **l == "D,0,0").count()
}
