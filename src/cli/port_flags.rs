//! What every command that drives a robot over a serial port shares (`drive`, `calibrate`):
//! the link's flags, opening the robot, and stopping it on every way out.
//!
//! The motors are stopped with `D,0,0`:
//! * at the command's end and on an error of the robot or the link (the command calls
//!   [`KheperaRobot::stop`]);
//! * on SIGINT, SIGTERM, SIGHUP, SIGQUIT (see `super::signals`): the first ends the
//!   command's loop (the [`Interrupt`] wakes a waiting step, and no motion command leaves
//!   after it) and the main thread stops the robot and waits for the acknowledgement; a
//!   second one (the main thread is stuck) writes `D,0,0` from the signal thread and exits at
//!   once, with 128 + the signal's number;
//! * on a request to end from elsewhere (`drive`'s live view STOP): as SIGINT;
//! * on a panic: a panic hook writes `D,0,0` at once; the driver's `Drop` then stops the robot
//!   properly while unwinding.
//!
//! SIGKILL cannot be caught: after it the robot keeps its last speeds.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Args;

use super::{Failure, signals};
use yaks::khepera::driver::{DriverConfig, EmergencyStop, KheperaRobot, TCP_PREFIX};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::khepera::ticker::Interrupt;

/// How to reach the robot.
#[derive(Debug, Args, Clone)]
pub struct PortFlags {
    /// The serial port (e.g. /dev/ttyS0, /dev/ttyUSB0), or tcp:HOST:PORT for a fake robot's TCP side.
    #[arg(long)]
    pub port: String,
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
    /// Control period, milliseconds: one step of the robot (the simulator's is 100). 0 runs
    /// as fast as the link allows, which only makes sense against `fake-khepera --lockstep`.
    #[arg(long, default_value_t = 100, value_name = "MS")]
    pub period_ms: u64,
}

impl PortFlags {
    /// Refuse a baud rate the robot cannot have (before anything is opened).
    pub fn check(&self) -> Result<(), Failure> {
        if BAUD_RATES.contains(&self.baud) {
            Ok(())
        } else {
            Err(Failure::Input(format!("error: --baud must be one of {BAUD_RATES:?}, not {}", self.baud)))
        }
    }

    /// The driver's settings, with speeds clamped to `max_speed` units.
    pub fn driver_config(&self, max_speed: i32) -> DriverConfig {
        DriverConfig {
            baud: self.baud,
            stop_bits: if self.one_stop_bit { StopBits::One } else { StopBits::Two },
            reply_margin: Duration::from_millis(self.reply_margin_ms),
            drain_quiet: Duration::from_millis(self.reply_margin_ms.max(20)),
            retries: self.retries,
            max_speed,
            period: Duration::from_millis(self.period_ms),
            ..DriverConfig::default()
        }
    }

    /// Open the robot and handshake, speeds clamped to `max_speed` units.
    pub fn open(&self, max_speed: i32) -> Result<KheperaRobot, Failure> {
        KheperaRobot::open(&self.port, self.driver_config(max_speed))
            .map_err(|e| Failure::Runtime(format!("error: {e}")))
    }

    /// The link, for a status line: the TCP address, or the device and its baud rate.
    pub fn describe(&self) -> String {
        if self.port.starts_with(TCP_PREFIX) {
            self.port.clone()
        } else {
            format!("{} at {} baud", self.port, self.baud)
        }
    }
}

/// What the signal thread, the panic hook and a request to end share with the command's loop
/// (see the module documentation).
#[derive(Default)]
pub struct Stopper {
    /// Wakes the ticker and ends the loop.
    interrupt: Interrupt,
    /// The first signal's number (0: none yet); SIGINT for a request from elsewhere.
    signal: AtomicI32,
    /// Requests to end so far: signals and other requests together.
    requests: AtomicU32,
    /// The first request came from elsewhere than a signal (`drive`'s view).
    by_request: AtomicBool,
    /// Writes `D,0,0` without the driver while the loop runs (`None` before the robot is open
    /// and once the driver is idle again).
    estop: Mutex<Option<EmergencyStop>>,
}

impl Stopper {
    /// Catch the termination signals from now (before the port is opened, so one during the
    /// handshake still ends with the robot stopped), and SIGXFSZ (a write past a file-size
    /// limit then fails instead of killing the command with the motors running).
    pub fn watch() -> Arc<Self> {
        let stopper = Arc::new(Self::default());
        let watcher = Arc::clone(&stopper);
        if let Err(e) = signals::watch(move |signal, _| watcher.ask_to_end(signal, false)) {
            tracing::warn!(error = %e, "cannot catch signals; the robot is still stopped at the end of the run");
        }
        if let Err(e) = signals::catch_file_size_limit() {
            tracing::warn!(error = %e, "cannot catch SIGXFSZ; a file-size limit would kill the command with the robot moving");
        }
        stopper
    }

    /// The robot is open: a signal now interrupts its steps, and a second one or a panic
    /// writes `D,0,0` to it directly.
    pub fn arm(self: &Arc<Self>, robot: &mut KheperaRobot) {
        robot.set_interrupt(self.interrupt.clone());
        *lock(&self.estop) = robot.emergency_stop().ok();
        let stopper = Arc::clone(self);
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if let Ok(mut guard) = stopper.estop.try_lock()
                && let Some(e) = guard.as_mut()
            {
                let _ = e.send();
            }
            previous(info);
        }));
    }

    /// The robot is stopped and the driver idle: nobody may write into a transaction any more.
    pub fn disarm(&self) {
        lock(&self.estop).take();
    }

    /// Whether an end was asked for.
    #[allow(dead_code)]
    pub fn is_set(&self) -> bool {
        self.interrupt.is_set()
    }

    /// The first signal's number (SIGINT for a request from elsewhere; 0: none).
    pub fn signal(&self) -> i32 {
        self.signal.load(Ordering::SeqCst)
    }

    /// Whether the first request came from elsewhere than a signal.
    #[allow(dead_code)]
    pub fn by_request(&self) -> bool {
        self.by_request.load(Ordering::SeqCst)
    }

    /// A termination signal, or a request from elsewhere (`by_request`, which counts as
    /// `signal`): the first ends the loop (the main thread stops the motors). A second one,
    /// whichever it is: the main thread is stuck, so write `D,0,0` from here and exit.
    pub fn ask_to_end(&self, signal: i32, by_request: bool) {
        let count = self.requests.fetch_add(1, Ordering::SeqCst).saturating_add(1);
        let name = if by_request { "STOP (live view)".to_string() } else { signals::name(signal) };
        if count == 1 {
            self.by_request.store(by_request, Ordering::SeqCst);
            self.signal.store(signal, Ordering::SeqCst);
            self.interrupt.trigger();
            if !super::quiet() {
                signals::note(&format!("{name}: stopping the robot"));
            }
            return;
        }
        let sent = lock(&self.estop).as_mut().map(|e| e.send().is_ok());
        signals::note(&match sent {
            Some(true) => format!("{name} again: sent D,0,0 and gave up"),
            Some(false) => format!("{name} again: could not send D,0,0; gave up"),
            None => format!("{name} again: gave up"),
        });
        signals::exit(signal);
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
