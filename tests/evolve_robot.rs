//! `evolve` with a robot, against the fake Khepera on a real pty (a `fake-khepera --lockstep`
//! process, or the same fake in process where a test looks at what it received):
//! `--evaluate-on` end to end, killed and resumed, interrupted, cut off by a serial fault;
//! `--robot-champions` beside an evolution it leaves unchanged. Every child is killed when
//! its test ends, and every wait is bounded.
#![cfg(feature = "cli")]

mod khepera_common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use khepera_common::*;
use yaks::controller::Network;
use yaks::evolve::checkpoint;
use yaks::evolve::evolution::{Champions, State, log_row};
use yaks::evolve::run_folder::RunFolder;
use yaks::khepera::fake::{Clock, FakeServer, ServeOptions};

fn yaks() -> Command {
    Command::new(env!("CARGO_BIN_EXE_yaks-rs"))
}

/// `evolve --evaluate-on PORT` of a small run (30 steps; population 6 and 2 generations
/// unless `extra` says otherwise) in `dir/out`, with `extra` flags.
fn evolve_on(port: &str, dir: &Path, extra: &[&str]) -> Command {
    let world = world_path(WORLD);
    let mut cmd = yaks();
    cmd.arg("evolve").arg(world).args(["--steps", "30", "--evaluate-on", port, "--out", "out"]);
    for (flag, default) in [("--population", "6"), ("--generations", "2")] {
        if !extra.contains(&flag) {
            cmd.args([flag, default]);
        }
    }
    cmd.args(extra).current_dir(dir);
    cmd
}

/// `evolve_on` a lockstep fake served in process, in a new scratch folder named after `test`,
/// spawned with its standard output and error piped.
fn spawn_on_fake(test: &str, extra: &[&str]) -> (PathBuf, FakeServer, ChildGuard) {
    let dir = scratch(test);
    let server = fake_server(Clock::Lockstep, "");
    let port = server.pty_path().to_string();
    let cmd = evolve_on(&port, &dir, extra).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
    (dir, server, ChildGuard(cmd.expect("spawn")))
}

/// The rows of a CSV file, without its header.
fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path).map_or_else(|_| Vec::new(), |t| t.lines().skip(1).map(str::to_string).collect())
}

/// The log's rows without their `seconds` column (the 7th), which differs between runs.
fn without_seconds(path: &Path) -> Vec<String> {
    rows(path)
        .iter()
        .map(|l| l.split(',').enumerate().filter(|&(i, _)| i != 6).map(|(_, f)| f).collect::<Vec<_>>().join(","))
        .collect()
}

/// Wait until `path` has at least `n` rows.
fn wait_for_rows(path: &Path, n: usize, child: &mut ChildGuard) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while rows(path).len() < n {
        assert!(child.0.try_wait().expect("try_wait").is_none(), "evolve ended before {n} evaluations");
        assert!(Instant::now() < deadline, "no {n} evaluations within 20 s");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn stderr_of(child: &mut ChildGuard) -> String {
    use std::io::Read;
    let mut err = String::new();
    child.0.stderr.take().expect("stderr").read_to_string(&mut err).expect("read");
    err
}

/// A run on the robot, killed (SIGKILL) mid-generation and resumed against the same fake:
/// the evaluations its checkpoint counted are kept as they were, the rest are made, and the
/// generations bred from them are exactly those the GA breeds in process from the same
/// fitness (the random draws do not depend on where the run was cut). Resuming the finished
/// run is a no-op that needs no robot.
#[test]
fn a_run_on_the_robot_survives_a_kill_and_resumes_from_the_next_evaluation() {
    let dir = scratch("evolve-on-kill");
    let world = world_path(WORLD);
    let (fake, port) = start_fake(&["--world", world.to_str().expect("utf-8"), "--lockstep"]);
    // 3 ms a step, so the kill lands mid-run: 60 steps (avoider and network) an evaluation.
    let mut child = ChildGuard(
        evolve_on(&port, &dir, &["--period-ms", "3"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn"),
    );
    let evaluations = dir.join("out/evaluations.csv");
    wait_for_rows(&evaluations, 3, &mut child);
    child.0.kill().expect("SIGKILL");
    child.0.wait().expect("wait");

    let cut = checkpoint::load(&dir.join("out/checkpoint")).expect("the checkpoint reads after a kill");
    let counted = cut.generation as usize * 6 + cut.evaluated.len();
    assert!((2..12).contains(&counted), "killed mid-run: {counted} evaluations counted");
    let before = rows(&evaluations);
    assert!(before.len() == counted || before.len() == counted + 1, "{} rows, {counted} counted", before.len());
    let fitness_before: Vec<f64> = before[cut.generation as usize * 6..counted]
        .iter()
        .map(|r| r.split(',').nth(2).and_then(|f| f.parse().ok()).expect("fitness"))
        .collect();
    assert_eq!(fitness_before, cut.evaluated, "the checkpoint holds the fitness evaluations.csv shows");

    // The config names the port and the period; the resume runs without waiting.
    let mut resume = yaks();
    resume.args(["evolve", "--resume", "out", "--period-ms", "0"]).current_dir(&dir);
    let out = output_within(resume, Duration::from_secs(30));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("motors:      stopped (D,0,0 acknowledged)"), "{stdout}");
    let after = rows(&evaluations);
    assert_eq!(after.len(), 12);
    assert_eq!(after[..counted], before[..counted], "the evaluations counted before the kill are kept");
    let expected: Vec<String> = (1..=2).flat_map(|g| (1..=6).map(move |i| format!("{g},{i}"))).collect();
    let numbered: Vec<String> = after.iter().map(|r| r.split(',').take(2).collect::<Vec<_>>().join(",")).collect();
    assert_eq!(numbered, expected, "each evaluation once, in order");

    // The GA in process, from the fitness the robot measured, breeds the same run.
    let config = RunFolder::read_config(&dir.join("out")).expect("config");
    assert_eq!(config.champions, Champions::NONE);
    let mut state = State::new(&config.ga, Network::weight_count(&config.layers()), config.seed).expect("state");
    let mut log = Vec::new();
    for generation in after.chunks(6) {
        let fitness: Vec<f64> =
            generation.iter().map(|r| r.split(',').nth(2).and_then(|f| f.parse().ok()).expect("fitness")).collect();
        let stats =
            state.finish(&fitness, None, config.trials, &config.ga, Champions::NONE, config.seed).expect("finish");
        let row = log_row(&stats, 0.0);
        log.push(row.split(',').enumerate().filter(|&(i, _)| i != 6).map(|(_, f)| f).collect::<Vec<_>>().join(","));
    }
    let done = checkpoint::load(&dir.join("out/checkpoint")).expect("checkpoint");
    assert_eq!((done.generation, &done.population, &done.best), (2, &state.population, &state.best));
    assert!(done.evaluated.is_empty());
    assert_eq!(without_seconds(&dir.join("out/log.csv")), log);

    // Finished: resuming again changes nothing and does not need the robot.
    drop(fake);
    let files = ["checkpoint", "log.csv", "evaluations.csv", "config", "best.net"];
    let read = || files.map(|f| std::fs::read(dir.join("out").join(f)).expect("file"));
    let finished = read();
    let mut again = yaks();
    again.args(["evolve", "--resume", "out"]).current_dir(&dir);
    let out = output_within(again, Duration::from_secs(30));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(!stdout.contains("robot:"), "{stdout}");
    assert!(read() == finished, "a resume after the end changed the run");
}

/// Ctrl-C (or SIGTERM) during a run on the robot: the evaluation in progress finishes and
/// is saved, the motors are stopped (the fake's last command is `D,0,0`), and the command
/// exits with 128 + the signal's number and says how to resume; the resume finishes the run.
#[test]
fn a_signal_stops_the_run_on_the_robot_after_the_evaluation_with_the_motors_stopped() {
    let (dir, server, mut child) = spawn_on_fake("evolve-on-signal", &["--period-ms", "3"]);
    let evaluations = dir.join("out/evaluations.csv");
    wait_for_rows(&evaluations, 2, &mut child);
    let killed = Command::new("sh").arg("-c").arg(format!("kill -INT {}", child.0.id())).status().expect("kill");
    assert!(killed.success());
    let status = child.wait_timeout(Duration::from_secs(10)).expect("evolve ends after the evaluation");
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("SIGINT (Ctrl-C): stopping after this evaluation"), "{err}");
    assert!(err.contains("the motors are stopped and the checkpoint is saved"), "{err}");
    assert!(err.contains(&format!("yaks-rs evolve --resume {}", dir.join("out").display())), "{err}");
    assert_eq!(server.received().last().map(String::as_str), Some("D,0,0"));
    assert_eq!(server.speeds(), (0, 0));
    let state = checkpoint::load(&dir.join("out/checkpoint")).expect("checkpoint");
    let made = rows(&evaluations).len();
    assert!(made < 12, "interrupted before the end");
    assert_eq!(state.generation as usize * 6 + state.evaluated.len(), made, "every finished evaluation is saved");

    let mut resume = yaks();
    resume.args(["evolve", "--resume", "out", "--period-ms", "0"]).current_dir(&dir);
    let out = output_within(resume, Duration::from_secs(30));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(rows(&evaluations).len(), 12);
    assert_eq!(rows(&dir.join("out/log.csv")).len(), 2);
}

/// A closed standard output (`evolve --evaluate-on … | head -1`, the reader gone before the
/// first line) does not kill a run on the robot, as it would a simulated one: the run goes
/// on to its end, every evaluation written, and stops the motors.
#[test]
fn a_closed_stdout_does_not_kill_a_run_on_the_robot() {
    let (dir, server, mut child) = spawn_on_fake("evolve-on-closed-stdout", &["--period-ms", "0", "--population", "4"]);
    drop(child.0.stdout.take());
    let status = child.wait_timeout(Duration::from_secs(30)).expect("evolve ends");
    assert_eq!(status.code(), Some(0), "{status:?}");
    assert_eq!(rows(&dir.join("out/evaluations.csv")).len(), 8);
    assert_eq!(server.received().last().map(String::as_str), Some("D,0,0"));
    assert_eq!(server.speeds(), (0, 0));
}

/// The robot falls silent mid-evaluation (the fake answers 250 commands a connection: the
/// handshake and two evaluations of 120, `N` and `D` for 30 steps of the avoider and 30 of
/// the network, then part of the third): the command stops the motors (the fake, which still obeys,
/// got `D,0,0`), fails with exit code 1 and the resume command, and keeps the evaluations
/// made; resumed on a new connection, the run goes on from there and ends.
#[test]
fn a_serial_fault_stops_the_motors_and_leaves_a_resumable_run() {
    let dir = scratch("evolve-on-fault");
    let faults = "mute-after=250".parse().expect("faults");
    let server = fake_server_options(Clock::Lockstep, ServeOptions { faults, ..ServeOptions::default() });
    let port = server.pty_path().to_string();
    let quick =
        ["--period-ms", "0", "--reply-margin-ms", "20", "--retries", "1", "--generations", "1", "--population", "4"];
    let out = output_within(evolve_on(&port, &dir, &quick), Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("did not answer"), "{err}");
    assert!(err.contains("the evaluation in progress is lost"), "{err}");
    assert!(err.contains(&format!("continue with:\n  yaks-rs evolve --resume {}", dir.join("out").display())), "{err}");
    assert_eq!(server.received().last().map(String::as_str), Some("D,0,0"));
    assert_eq!(server.speeds(), (0, 0));
    let state = checkpoint::load(&dir.join("out/checkpoint")).expect("checkpoint");
    assert_eq!((state.generation, state.evaluated.len()), (0, 2), "two evaluations fit in 250 commands");
    let made = rows(&dir.join("out/evaluations.csv"));
    assert_eq!(made.len(), 2);

    let mut resume = yaks();
    resume.args(["evolve", "--resume", "out", "--reply-margin-ms", "20"]).current_dir(&dir);
    let out = output_within(resume, Duration::from_secs(30));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let all = rows(&dir.join("out/evaluations.csv"));
    assert_eq!((all.len(), &all[..2]), (4, &made[..]));
    assert_eq!(rows(&dir.join("out/log.csv")).len(), 1);
}

/// `--robot-champions 2` on a small evolution in the simulator: robot.csv gets each
/// generation's two best with their simulator score (the first is the log's champion) and
/// what the robot made of them; the run itself (log, best.net, checkpoint) is the one the same
/// command makes without the robot.
#[test]
fn robot_champions_are_tested_on_the_robot_without_changing_the_run() {
    let dir = scratch("evolve-champions");
    let world = world_path(WORLD);
    let world = world.to_str().expect("utf-8");
    let (_fake, port) = start_fake(&["--world", world, "--lockstep"]);
    let common = ["evolve", world, "--population", "8", "--generations", "3", "--steps", "30", "--champions", "2"];
    let mut with = yaks();
    with.args(common)
        .args(["--champion-trials", "1", "--out", "with", "--robot-champions", "2", "--robot-port", &port])
        .args(["--period-ms", "0"])
        .current_dir(&dir);
    let out = output_within(with, Duration::from_secs(60));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("motors:      stopped (D,0,0 acknowledged)"), "{stdout}");
    let mut without = yaks();
    without.args(common).args(["--champion-trials", "1", "--out", "without"]).current_dir(&dir);
    let out = output_within(without, Duration::from_secs(60));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    for f in ["best.net", "checkpoint"] {
        assert_eq!(
            std::fs::read(dir.join("with").join(f)).expect(f),
            std::fs::read(dir.join("without").join(f)).expect(f),
            "{f}"
        );
    }
    assert_eq!(without_seconds(&dir.join("with/log.csv")), without_seconds(&dir.join("without/log.csv")));
    assert!(!dir.join("without/robot.csv").exists());

    let text = std::fs::read_to_string(dir.join("with/robot.csv")).expect("robot.csv");
    assert_eq!(
        text.lines().next(),
        Some("generation,rank,sim_fitness,robot_fitness,robot_steps,robot_mean_speed_mm_s,robot_max_activity")
    );
    let log = rows(&dir.join("with/log.csv"));
    let robot = rows(&dir.join("with/robot.csv"));
    assert_eq!(robot.len(), 6);
    for (k, row) in robot.iter().enumerate() {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f.len(), 7, "{row}");
        assert_eq!((f[0], f[1]), ((k / 2 + 1).to_string().as_str(), (k % 2 + 1).to_string().as_str()), "{row}");
        let robot_fitness: f64 = f[3].parse().expect("robot fitness");
        assert!((0.0..=1.0).contains(&robot_fitness), "{row}");
        assert_eq!(f[4], "30", "one episode of the run's steps: {row}");
        if k % 2 == 0 {
            // Rank 1 is the generation's champion: its score is the log's champion column.
            assert_eq!(Some(f[2]), log[k / 2].split(',').nth(7), "{row} vs {}", log[k / 2]);
        } else {
            let (first, second): (f64, f64) =
                (robot[k - 1].split(',').nth(2).and_then(|s| s.parse().ok()).expect("sim"), f[2].parse().expect("sim"));
            assert!(first >= second, "ranked by their post-evaluated score: {robot:?}");
        }
    }
}

/// What a robot cannot evaluate is refused before any folder is made.
#[test]
fn a_robot_run_of_the_maze_or_a_team_is_refused() {
    let dir = scratch("evolve-on-refused");
    let maze = world_path("maze.world");
    let out = yaks()
        .args(["evolve", maze.to_str().expect("utf-8"), "--evaluate-on", "/dev/null", "--out", "m"])
        .current_dir(&dir)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("zone visits"), "{err}");
    let world = world_path(WORLD);
    let out = yaks()
        .args(["evolve", world.to_str().expect("utf-8"), "--robots", "2", "--robot-champions", "1"])
        .args(["--robot-port", "/dev/null", "--out", "t"])
        .current_dir(&dir)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--robots"), "{err}");
    assert!(!dir.join("m").exists() && !dir.join("t").exists());
}
