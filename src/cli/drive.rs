//! `yaks-rs drive`: an evolved network on the real Khepera (or a fake one).
//!
//! A plain synchronous loop, no async runtime: every 100 ms read the proximity sensors (`N`),
//! run the network, set the speeds (`D`), then wait for the next tick. The ticker sleeps
//! until absolute deadlines, so the period does not drift, and a signal wakes it (see
//! `yaks::khepera::ticker`).
//!
//! The motors are stopped with `D,0,0` on every way out (by `super::robot_link`'s
//! [`Stopper`], as in every command that drives a robot):
//! * the loop's end (`--steps`, `--duration`) and an error of the robot or the link;
//! * SIGINT, SIGTERM, SIGHUP, SIGQUIT (see `super::signals`): the first ends the loop and the
//!   main thread stops the robot and waits for the acknowledgement, then the command exits
//!   with 128 + the signal's number; a second one (the main thread is stuck) writes `D,0,0`
//!   from the signal thread and exits at once, with the same code;
//! * STOP in the live view (`--view`): the same path as SIGINT (exit code 130), from the
//!   view's thread;
//! * a failed write of the `--log` file (a full disk, a file-size limit: SIGXFSZ is caught so
//!   the write fails instead of the process dying): the loop ends at that step;
//! * a panic: a panic hook writes `D,0,0` at once; the driver's `Drop` then stops the robot
//!   properly while unwinding.
//!
//! SIGKILL cannot be caught: after it the robot keeps its last speeds.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;

use super::Failure;
use super::robot_link::{Ending, PortFlags, Stopper, robot_line, say};
use yaks::controller::{NetFile, sense_and_act};
use yaks::evolve::fitness::{Experiment, Fitness, Normalize};
use yaks::khepera::driver::DriverError;
use yaks::robot::{IR_COUNT, Robot};
use yaks::sim::sensor::{GeometricIr, SensorModel};
use yaks::sim::{Body, RobotSpec};
use yaks::view::{DriveFrame, Page, Scenery, View};

/// The log's header: one row per step.
pub const LOG_HEADER: &str = "step,time_s,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right";

/// Options of `yaks-rs drive`.
#[derive(Debug, Args)]
pub struct DriveArgs {
    /// The robot's port and the link to it.
    #[command(flatten)]
    link: PortFlags,
    /// The network (`best.net` of a run).
    net: PathBuf,
    /// On a team server (`yaks-rs serve --robots N`), drive robot K (from 0): `*K`, the Yaks
    /// protocol's robot select, is sent after the handshake. A lockstep team of several robots
    /// refuses the speeds of a connection that selected none.
    #[arg(long, value_name = "K", value_parser = yaks::whole::parse_whole::<u32>)]
    robot: Option<u32>,
    /// Stop after N steps (default: run until Ctrl-C or another signal).
    #[arg(long, conflicts_with = "duration", value_parser = yaks::whole::parse_whole::<u64>)]
    steps: Option<u64>,
    /// Stop after S seconds.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Full speed, pulse units (what the network's 0.5 becomes); speeds are clamped to it
    /// [default: the robot file's, else 10].
    #[arg(long, value_parser = super::robot_flags::parse_max_speed)]
    max_speed: Option<i32>,
    /// The robot file the network was evolved with (`evolve --robot-file`): its full speed and
    /// body. The readings go to the network as the robot sends them, floor and all: a network
    /// evolved with this robot's file met the same raw scale in the simulator.
    #[arg(long, value_name = "FILE")]
    robot_file: Option<PathBuf>,
    /// Write one CSV row per step: step,time_s,ir0..ir7,left,right. Each row reaches the file
    /// as its step ends; if a write fails (a full disk), the robot is stopped at once.
    #[arg(long, value_name = "CSV")]
    log: Option<PathBuf>,
    /// The live view has a STOP button: it ends the run as Ctrl-C does.
    #[command(flatten)]
    view: super::view_flags::ViewFlags,
}

/// Why the loop ended.
enum End {
    Done,
    /// A signal (its number).
    Interrupted(i32),
    Failed(DriverError),
    /// The log could not be written.
    LogFailed(std::io::Error),
}

pub(super) fn run(args: DriveArgs) -> Result<(), Failure> {
    let spec = match &args.robot_file {
        Some(path) => super::robot_flags::read_robot_file(path)?,
        None => RobotSpec::khepera2(),
    };
    let config = args.link.driver_config(args.max_speed.unwrap_or(spec.max_speed))?;
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(Failure::Input(format!("--duration must be a positive number of seconds, not {d}")));
    }
    let file = NetFile::load(&args.net).map_err(|e| Failure::Input(e.to_string()))?;
    let mut controller = file.controller().map_err(|e| Failure::Input(format!("{}: {e}", args.net.display())))?;
    // Create the log, header written, before the robot moves: a bad path or a full disk must
    // not cost a run.
    let mut log = args.log.as_deref().map(Log::create).transpose()?;

    // Signals are caught before the port is opened, so one during the handshake still ends
    // with the robot stopped.
    let stopper = Stopper::watch("drive", Ending::AfterTheStep);
    let view = args.view.start(
        || Page {
            title: format!("drive: {} on {}", args.net.display(), args.link.port),
            scenery: Scenery::Robot {
                body: Body::new(spec.model),
                range_mm: spec.sensor_model().map_or(GeometricIr::default().range_mm(), |m| m.range_mm()),
            },
            fitness: false,
        },
        Some(stopper.stop_action()),
    )?;
    let mut publisher = view.as_ref().map(View::publisher);

    // A run that never starts leaves no log behind.
    let opened = stopper.open(&args.link.port, config).and_then(|(mut robot, mut answered)| {
        if let Some(k) = args.robot {
            robot.select_robot(k).map_err(|e| Failure::Input(format!("--robot {k}: {e}")))?;
            answered.push_str(&format!(", robot {k} of the team"));
        }
        Ok((robot, answered))
    });
    let (mut robot, answered) = match opened {
        Ok(opened) => opened,
        Err(e) => {
            if let Some(log) = log {
                let _ = log.remove();
            }
            return Err(e);
        }
    };
    say(&robot_line(&answered));

    let max_speed = robot.max_speed();
    let mut fitness = Fitness::new(Experiment::AvoidWalls);
    let began = Instant::now();
    let limit = args.duration.map(Duration::from_secs_f64);
    let mut steps = 0u64;
    let interrupted = || End::Interrupted(stopper.signal());
    robot.restart_clock();
    let end = loop {
        if args.steps.is_some_and(|n| steps >= n) || limit.is_some_and(|d| began.elapsed() >= d) {
            break End::Done;
        }
        if stopper.interrupted() {
            break interrupted();
        }
        let at = began.elapsed();
        // A signal before the speeds leave refuses them (no `D` after a signal): that step
        // was not driven, and is not counted.
        let s = match sense_and_act(&mut robot, &mut controller) {
            Ok(s) => s,
            Err(DriverError::Interrupted) => break interrupted(),
            Err(e) => break End::Failed(e),
        };
        // The speeds were sent: the step counts, in the summary, the fitness and the log,
        // whatever happens to its wait.
        steps += 1;
        let raw = s.raw;
        if let Some(p) = &mut publisher {
            let (stats, ticks) = (robot.stats(), robot.tick_stats());
            p.drive(&DriveFrame {
                step: steps,
                time_s: at.as_secs_f64(),
                proximity: raw,
                units: s.units,
                retries: stats.retries,
                timeouts: stats.timeouts,
                late_ticks: ticks.late,
                ticks: ticks.ticks,
                skipped_ticks: ticks.skipped,
                worst_jitter_ms: ms(ticks.worst_jitter),
            });
        }
        fitness.step_units(&s.proximity, s.units, max_speed);
        if let Some(log) = &mut log
            && let Err(e) = log.append(&log_row(steps, at, &raw, s.units))
        {
            break End::LogFailed(e);
        }
        match robot.step() {
            Ok(_) => {}
            // Only the wait was cut short.
            Err(DriverError::Interrupted) => break interrupted(),
            Err(e) => break End::Failed(e),
        }
    };
    let stopped = robot.stop();
    stopper.disarm();
    // With the robot stopped, tell a slow robot from a silent one.
    let end = match end {
        End::Failed(e) => End::Failed(robot.explain(e)),
        end => end,
    };

    let stats = robot.stats();
    let ticks = robot.tick_stats();
    let mut summary = vec![
        format!("steps:       {steps}"),
        format!(
            "retries:     {} ({} timeouts, {} damaged, {} foreign, {} refused, {} late replies; {} backlogs)",
            stats.retries, stats.timeouts, stats.damaged, stats.foreign, stats.refused, stats.late, stats.backlogs
        ),
        format!("late ticks:  {} of {} ({} skipped)", ticks.late, ticks.ticks, ticks.skipped),
        format!("jitter:      worst {:.1} ms, p99 {:.1} ms", ms(ticks.worst_jitter), ms(ticks.jitter_quantile(0.99))),
        format!(
            "fitness:     {:.4} (avoid-walls, measured on the robot, over {steps} steps)",
            fitness.finish(Normalize::Taken, steps, 0)
        ),
        format!("motors:      {}", if stopped.is_ok() { "stopped (D,0,0 acknowledged)" } else { "STOP NOT CONFIRMED" }),
    ];
    // No row, no file: a header alone would pass for a run.
    let log = log.and_then(|log| if log.rows == 0 { log.remove() } else { Some(log) });
    if let Some(log) = &log {
        summary.push(format!("log:         {} ({} rows)", log.path.display(), log.rows));
    } else if let Some(path) = &args.log {
        summary.push(format!("log:         none ({} removed: no step was driven)", path.display()));
    }
    say(&summary.join("\n"));
    if stopper.by_view() {
        // The motors are stopped: give the view a moment to answer the STOP that ended the
        // run, so the page (or `curl`) hears "stopping" before the process is gone.
        std::thread::sleep(Duration::from_millis(200));
    }
    drop(view);
    match (end, stopped) {
        (End::Failed(e), _) => Err(Failure::Runtime(e.to_string())),
        (End::LogFailed(e), stopped) => {
            let path = args.log.as_ref().map_or_else(String::new, |p| p.display().to_string());
            let kept = match &log {
                Some(l) => format!("the log keeps the {} rows before", l.rows),
                None => "the log, without a row, was removed".to_string(),
            };
            let robot = match stopped {
                Ok(()) => format!("the robot was stopped at step {steps}"),
                Err(e) => format!("the motors may still be running: {e}"),
            };
            Err(Failure::Runtime(format!("cannot write {path}: {e}; {robot}; {kept}")))
        }
        (_, Err(e)) => Err(Failure::Runtime(format!("the motors may still be running: {e}"))),
        (End::Interrupted(signal), Ok(())) => Err(stopper.signal_failure(signal)),
        (End::Done, Ok(())) => Ok(()),
    }
}

/// The `--log` file, written as the run goes. Each row is handed to the kernel with one
/// `write` as its step ends (no buffer in the program, so "flushed" after every row, ten
/// times a second at the default period): a killed `drive` loses no row already written,
/// and a full disk shows at the row that does not fit, not at the end of the run. (No
/// `fsync`: a power cut may still lose what the kernel had not written out.)
struct Log {
    file: File,
    path: PathBuf,
    /// Bytes of whole lines written.
    whole: u64,
    /// Rows written.
    rows: u64,
}

impl Log {
    /// Create the file and write the header (a full disk fails here, before the robot is
    /// opened).
    fn create(path: &Path) -> Result<Self, Failure> {
        let file = File::create(path).map_err(|e| Failure::Input(format!("cannot create {}: {e}", path.display())))?;
        let mut log = Self { file, path: path.to_path_buf(), whole: 0, rows: 0 };
        log.write_line(LOG_HEADER).map_err(|e| Failure::cannot_write(path, &e))?;
        Ok(log)
    }

    /// Remove the file (a run without a row); `None`, or the log back if it cannot be removed
    /// (then it stays, header only, and the summary says so).
    fn remove(self) -> Option<Self> {
        match std::fs::remove_file(&self.path) {
            Ok(()) => None,
            Err(e) => {
                tracing::warn!(error = %e, path = %self.path.display(), "cannot remove the empty log");
                Some(self)
            }
        }
    }

    /// Append one row.
    fn append(&mut self, row: &str) -> std::io::Result<()> {
        self.write_line(row)?;
        self.rows += 1;
        Ok(())
    }

    /// Write `line` and its newline; on failure cut the file back to its last whole line
    /// (shrinking needs no space), so every row in it stays well-formed.
    fn write_line(&mut self, line: &str) -> std::io::Result<()> {
        let bytes = format!("{line}\n");
        match self.file.write_all(bytes.as_bytes()) {
            Ok(()) => {
                self.whole += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = self.file.set_len(self.whole);
                Err(e)
            }
        }
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

/// One log row: the step (from 1), when its sensors were read (seconds from the start),
/// the raw readings, the speeds sent.
fn log_row(step: u64, at: Duration, raw: &[u16; IR_COUNT], units: (i32, i32)) -> String {
    let ir = raw.iter().map(u16::to_string).collect::<Vec<_>>().join(",");
    format!("{step},{:.3},{ir},{},{}", at.as_secs_f64(), units.0, units.1)
}
