//! The flags of the link to a real (or fake) Khepera, shared by the commands that drive one
//! (`drive`, and `evolve` with `--evaluate-on` or `--robot-champions`), so that they mean the
//! same everywhere; and what those commands do alike with the robot: open it, say which
//! robot answered, and stop its motors from a panic hook.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Args;

use super::Failure;
use yaks::khepera::driver::{DriverConfig, EmergencyStop, KheperaRobot, TCP_PREFIX};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};

/// The control period when none is given, milliseconds: the simulator's step, at which the
/// networks are evolved.
pub const DEFAULT_PERIOD_MS: u64 = 100;

/// How to talk to the robot.
#[derive(Debug, Args, Clone)]
pub struct LinkFlags {
    /// Baud rate: the robot's mode jumpers decide it (Khepera I: up to 38400).
    #[arg(long, default_value_t = 38400)]
    pub baud: u32,
    /// Use 1 stop bit (8N1) instead of the K-Team 2 (8N2).
    #[arg(long)]
    pub one_stop_bit: bool,
    /// Added to the wire time of each exchange to make its reply timeout, milliseconds.
    #[arg(long, default_value_t = 100, value_name = "MS")]
    pub reply_margin_ms: u64,
    /// Retries of a failed N or D (and the other idempotent commands).
    #[arg(long, default_value_t = 3)]
    pub retries: u32,
    /// Control period, milliseconds [default: 100, the step networks are evolved at; `evolve
    /// --resume` keeps its run's]. 0 runs as fast as the link allows, which only makes sense
    /// against `fake-khepera --lockstep`.
    #[arg(long, value_name = "MS")]
    pub period_ms: Option<u64>,
}

/// Where the driver's stop for a panic hook or a second signal is kept: `None` before the
/// robot is open and once the driver is idle again.
pub type SharedStop = Arc<Mutex<Option<EmergencyStop>>>;

impl LinkFlags {
    /// The driver's configuration: these flags, full speed `max_speed` pulse units, and a
    /// control period of `period_ms` milliseconds.
    ///
    /// # Errors
    /// The baud rate is not one a Khepera has.
    pub fn driver_config(&self, max_speed: i32, period_ms: u64) -> Result<DriverConfig, Failure> {
        if !BAUD_RATES.contains(&self.baud) {
            return Err(Failure::Input(format!("error: --baud must be one of {BAUD_RATES:?}, not {}", self.baud)));
        }
        Ok(DriverConfig {
            baud: self.baud,
            stop_bits: if self.one_stop_bit { StopBits::One } else { StopBits::Two },
            reply_margin: Duration::from_millis(self.reply_margin_ms),
            drain_quiet: Duration::from_millis(self.reply_margin_ms.max(20)),
            retries: self.retries,
            max_speed,
            period: Duration::from_millis(period_ms),
            ..DriverConfig::default()
        })
    }

    /// The period the flags give, else `default` (milliseconds).
    pub fn period_ms_or(&self, default: u64) -> u64 {
        self.period_ms.unwrap_or(default)
    }
}

/// Open the robot on `port` and handshake; returns it with the line that says which robot
/// answered, and how.
///
/// # Errors
/// The port does not open or no Khepera answers (a runtime failure, with the driver's advice).
pub fn open(port: &str, config: DriverConfig) -> Result<(KheperaRobot, String), Failure> {
    let baud = config.baud;
    let robot = KheperaRobot::open(port, config).map_err(|e| Failure::Runtime(format!("error: {e}")))?;
    let (bios, protocol) = robot.version();
    let link = if port.starts_with(TCP_PREFIX) { port.to_string() } else { format!("{port} at {baud} baud") };
    let line = format!("robot:       Khepera BIOS {bios}, protocol {protocol}, on {link}");
    Ok((robot, line))
}

/// The lock, poisoned or not: the stop must be sendable whatever panicked.
pub fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// On a panic, write `D,0,0` at once, before anything else can go wrong; unwinding then
/// drops the driver, which stops the robot and reads the acknowledgement.
pub fn stop_on_panic(estop: &SharedStop) {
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
