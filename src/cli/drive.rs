//! `yaks-rs drive`: an evolved network on the real Khepera (or a fake one).
//!
//! A plain synchronous loop, no async runtime: every 100 ms read the proximity sensors (`N`),
//! run the network, set the speeds (`D`), then wait for the next tick. The ticker sleeps
//! until absolute deadlines, so the period does not drift, and a Ctrl-C handler wakes it
//! (see `yaks::khepera::ticker`). The motors are stopped with `D,0,0` on every way out: the
//! loop's end, an error, Ctrl-C, and a panic (a panic hook writes `D,0,0` at once; the
//! driver's `Drop` then stops the robot properly while unwinding).

use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Args;

use super::Failure;
use yaks::controller::{NetController, NetFile, control_step};
use yaks::evolve::fitness::{Experiment, Fitness, Normalize};
use yaks::khepera::driver::{DriverConfig, DriverError, EmergencyStop, KheperaRobot};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::khepera::ticker::Interrupt;
use yaks::robot::{IR_COUNT, MAX_SPEED_LIMIT, Robot};

/// The log's header: one row per step.
pub const LOG_HEADER: &str = "step,time_s,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,left,right";

/// Options of `yaks-rs drive`.
#[derive(Debug, Args)]
pub struct DriveArgs {
    /// The serial port (e.g. /dev/ttyS0, /dev/ttyUSB0), or tcp:HOST:PORT for a fake robot's TCP side.
    #[arg(long)]
    port: String,
    /// The network (`best.net` of a run).
    net: PathBuf,
    /// Baud rate: the robot's mode jumpers decide it (Khepera I: up to 38400).
    #[arg(long, default_value_t = 38400)]
    baud: u32,
    /// Use 1 stop bit (8N1) instead of the K-Team 2 (8N2).
    #[arg(long)]
    one_stop_bit: bool,
    /// Stop after N steps (default: run until Ctrl-C).
    #[arg(long, conflicts_with = "duration")]
    steps: Option<u64>,
    /// Stop after S seconds.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Full speed, pulse units (what the network's 0.5 becomes); speeds are clamped to it.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(i32).range(1..=i64::from(MAX_SPEED_LIMIT)))]
    max_speed: i32,
    /// Write one CSV row per step: step,time_s,ir0..ir7,left,right.
    #[arg(long, value_name = "CSV")]
    log: Option<PathBuf>,
    /// Added to the wire time of each exchange to make its reply timeout, milliseconds.
    #[arg(long, default_value_t = 100, value_name = "MS")]
    reply_margin_ms: u64,
    /// Retries of a failed N or D (and the other idempotent commands).
    #[arg(long, default_value_t = 3)]
    retries: u32,
    /// Control period, milliseconds. The network was evolved at 100; 0 runs as fast as the
    /// link allows, which only makes sense against `fake-khepera --lockstep`.
    #[arg(long, default_value_t = 100, value_name = "MS")]
    period_ms: u64,
}

/// Why the loop ended.
enum End {
    Done,
    Interrupted,
    Failed(DriverError),
}

pub(super) fn run(args: DriveArgs) -> Result<(), Failure> {
    if !BAUD_RATES.contains(&args.baud) {
        return Err(Failure::Input(format!("error: --baud must be one of {BAUD_RATES:?}, not {}", args.baud)));
    }
    if let Some(d) = args.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(Failure::Input(format!("error: --duration must be a positive number of seconds, not {d}")));
    }
    let file = NetFile::load(&args.net).map_err(|e| Failure::Input(format!("error: {e}")))?;
    file.check_io(IR_COUNT, 2).map_err(|e| Failure::Input(format!("error: {}: {e}", args.net.display())))?;
    let mut controller =
        NetController::new(file.network).map_err(|e| Failure::Input(format!("error: {}: {e}", args.net.display())))?;
    // Create the log before the robot moves: a bad path must not cost a run.
    let mut log = match &args.log {
        Some(path) => {
            let f = std::fs::File::create(path)
                .map_err(|e| Failure::Input(format!("error: cannot create {}: {e}", path.display())))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "{LOG_HEADER}").map_err(|e| Failure::cannot_write(path, &e))?;
            Some((w, path.clone()))
        }
        None => None,
    };

    let config = DriverConfig {
        baud: args.baud,
        stop_bits: if args.one_stop_bit { StopBits::One } else { StopBits::Two },
        reply_margin: Duration::from_millis(args.reply_margin_ms),
        drain_quiet: Duration::from_millis(args.reply_margin_ms.max(20)),
        retries: args.retries,
        max_speed: args.max_speed,
        period: Duration::from_millis(args.period_ms),
        ..DriverConfig::default()
    };
    let mut robot = KheperaRobot::open(&args.port, config).map_err(|e| Failure::Runtime(format!("error: {e}")))?;
    let (bios, protocol) = robot.version();
    println!("robot:       Khepera BIOS {bios}, protocol {protocol}, on {} at {} baud", args.port, args.baud);

    let interrupt = Interrupt::new();
    robot.set_interrupt(interrupt.clone());
    let estop: Arc<Mutex<Option<EmergencyStop>>> = Arc::new(Mutex::new(robot.emergency_stop().ok()));
    install_ctrl_c(&interrupt, &estop);
    install_panic_hook(&estop);

    let max_speed = robot.max_speed();
    let mut fitness = Fitness::new(Experiment::AvoidWalls);
    let began = Instant::now();
    let limit = args.duration.map(Duration::from_secs_f64);
    let mut steps = 0u64;
    let mut write_error = None;
    robot.restart_clock();
    let end = loop {
        if args.steps.is_some_and(|n| steps >= n) || limit.is_some_and(|d| began.elapsed() >= d) {
            break End::Done;
        }
        if interrupt.is_set() {
            break End::Interrupted;
        }
        let at = began.elapsed();
        let s = match control_step(&mut robot, &mut controller) {
            Ok(s) => s,
            Err(DriverError::Interrupted) => {
                // The step's commands were sent; only its wait was cut short: count it.
                steps += 1;
                break End::Interrupted;
            }
            Err(e) => break End::Failed(e),
        };
        steps += 1;
        let raw = s.raw;
        fitness.step_units(&s.proximity, s.units, max_speed);
        if let Some((w, _)) = &mut log
            && write_error.is_none()
            && let Err(e) = writeln!(w, "{}", log_row(steps, at, &raw, s.units))
        {
            write_error = Some(e);
        }
    };
    let stopped = robot.stop();
    // From here on the driver is idle: the hook may not write into a transaction any more.
    if let Ok(mut e) = estop.lock() {
        e.take();
    }

    let stats = robot.stats();
    let ticks = robot.tick_stats();
    println!("steps:       {steps}");
    println!(
        "retries:     {} ({} timeouts, {} damaged, {} foreign, {} refused replies; {} backlogs)",
        stats.retries, stats.timeouts, stats.damaged, stats.foreign, stats.refused, stats.backlogs
    );
    println!("late ticks:  {} of {} ({} skipped)", ticks.late, ticks.ticks, ticks.skipped);
    println!("jitter:      worst {:.1} ms, p99 {:.1} ms", ms(ticks.worst_jitter), ms(ticks.jitter_quantile(0.99)));
    println!(
        "fitness:     {:.4} (avoid-walls, measured on the robot, over {steps} steps)",
        fitness.finish(Normalize::Taken, steps, 0)
    );
    println!("motors:      {}", if stopped.is_ok() { "stopped (D,0,0 acknowledged)" } else { "STOP NOT CONFIRMED" });
    if let Some((w, path)) = &mut log {
        if let Some(e) = write_error.take().or_else(|| w.flush().err()) {
            return Err(Failure::cannot_write(path, &e));
        }
        println!("log:         {}", path.display());
    }
    match (end, stopped) {
        (End::Failed(e), _) => Err(Failure::Runtime(format!("error: {e}"))),
        (_, Err(e)) => Err(Failure::Runtime(format!("error: the motors may still be running: {e}"))),
        (End::Interrupted, Ok(())) => {
            println!("stopped by Ctrl-C");
            Ok(())
        }
        (End::Done, Ok(())) => Ok(()),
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

/// First Ctrl-C: end the loop (the main thread stops the motors). A second one: the main
/// thread is stuck, so write `D,0,0` from here and exit.
fn install_ctrl_c(interrupt: &Interrupt, estop: &Arc<Mutex<Option<EmergencyStop>>>) {
    let interrupt = interrupt.clone();
    let estop = Arc::clone(estop);
    let result = ctrlc::set_handler(move || {
        if !interrupt.is_set() {
            eprintln!("Ctrl-C: stopping the robot");
            interrupt.trigger();
            return;
        }
        if let Ok(mut guard) = estop.try_lock()
            && let Some(e) = guard.as_mut()
        {
            let _ = e.send();
        }
        eprintln!("second Ctrl-C: sent D,0,0 and gave up");
        std::process::exit(130);
    });
    if let Err(e) = result {
        tracing::warn!(error = %e, "cannot handle Ctrl-C; the robot is still stopped at the end of the run");
    }
}

/// On a panic, write `D,0,0` at once, before anything else can go wrong; unwinding then
/// drops the driver, which stops the robot and reads the acknowledgement.
fn install_panic_hook(estop: &Arc<Mutex<Option<EmergencyStop>>>) {
    let estop = Arc::clone(estop);
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if let Ok(mut guard) = estop.try_lock()
            && let Some(e) = guard.as_mut()
        {
            let _ = e.send();
        }
        previous(info);
    }));
}
