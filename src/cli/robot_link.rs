//! The link to a real Khepera (or a fake one) as the commands that drive one use it (`drive`,
//! `transfer`): the driver's flags, and a [`Session`] that stops the motors on every way out.
//!
//! The motors are stopped with `D,0,0`:
//! * at the end of the command's loop, and after an error of the robot or the link (the
//!   command calls [`KheperaRobot::stop`], then [`Session::release`]);
//! * on SIGINT, SIGTERM, SIGHUP, SIGQUIT (see `super::signals`): the first ends the loop (the
//!   driver's ticker wakes, [`Session::interrupted`] turns true) and the main thread stops
//!   the robot and waits for the acknowledgement, then the command exits with 128 + the
//!   signal's number ([`Session::signal_failure`]); a second one (the main thread is stuck)
//!   writes `D,0,0` from the signal thread and exits at once, with the same code;
//! * STOP in a live view ([`Session::stop_action`]): the same path as SIGINT (exit code 130);
//! * a panic: a panic hook writes `D,0,0` at once; the driver's `Drop` then stops the robot
//!   properly while unwinding.
//!
//! SIGKILL cannot be caught: after it the robot keeps its last speeds.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Args;
use signal_hook::consts::signal::SIGINT;

use super::{Failure, signals};
use yaks::khepera::driver::{DriverConfig, EmergencyStop, KheperaRobot, TCP_PREFIX};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::khepera::ticker::Interrupt;
use yaks::view::StopAction;

/// How to reach the robot and talk to it: the same flags, with the same meaning, on every
/// command that drives a robot.
#[derive(Debug, Args, Clone)]
pub struct LinkFlags {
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
    /// Control period, milliseconds. The network was evolved at 100; 0 runs as fast as the
    /// link allows, which only makes sense against `fake-khepera --lockstep`.
    #[arg(long, default_value_t = 100, value_name = "MS")]
    pub period_ms: u64,
}

impl LinkFlags {
    /// The driver's settings, with full speed `max_speed` pulse units; a baud rate the robot
    /// cannot have is bad input.
    pub fn config(&self, max_speed: i32) -> Result<DriverConfig, Failure> {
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
            period: Duration::from_millis(self.period_ms),
            ..DriverConfig::default()
        })
    }

    /// The link as reports name it: the port, and its baud rate for a serial one.
    pub fn describe(&self) -> String {
        if self.port.starts_with(TCP_PREFIX) {
            self.port.clone()
        } else {
            format!("{} at {} baud", self.port, self.baud)
        }
    }
}

/// What the signal thread and the panic hook share with the control loop.
#[derive(Default)]
struct Shared {
    /// Wakes the ticker and ends the loop.
    interrupt: Interrupt,
    /// The first signal's number (0: none yet); SIGINT for the view's STOP.
    signal: AtomicI32,
    /// Requests to end so far: signals and STOPs together.
    requests: AtomicU32,
    /// The first request was the view's STOP.
    by_view: AtomicBool,
    /// Writes `D,0,0` without the driver while the loop runs (`None` before the robot is open
    /// and once the driver is idle again).
    estop: Mutex<Option<EmergencyStop>>,
}

/// One command's time with a robot: signals caught from [`Session::start`] on, the robot
/// opened and armed by [`Session::open`], disarmed by [`Session::release`] once stopped.
pub struct Session {
    shared: Arc<Shared>,
}

impl Session {
    /// Catch the termination signals (and SIGXFSZ, so a write past a file-size limit fails
    /// instead of killing the process with the robot moving). Call it before the port is
    /// opened, so a signal during the handshake still ends with the robot stopped.
    pub fn start(command: &str) -> Self {
        let shared = Arc::new(Shared::default());
        let watched = Arc::clone(&shared);
        if let Err(e) = signals::watch(move |signal, _| ask_to_end(&watched, signal, false)) {
            tracing::warn!(error = %e, "cannot catch signals; the robot is still stopped at the end of the run");
        }
        if let Err(e) = signals::catch_file_size_limit() {
            tracing::warn!(error = %e, "cannot catch SIGXFSZ; a file-size limit would kill {command} with the robot moving");
        }
        Self { shared }
    }

    /// What a live view's STOP button does: end the run as SIGINT does.
    #[allow(dead_code)]
    pub fn stop_action(&self) -> StopAction {
        let shared = Arc::clone(&self.shared);
        Arc::new(move || ask_to_end(&shared, SIGINT, true))
    }

    /// Open the robot on `flags`' port with `config` and arm the stops: signals wake the
    /// driver's waits, a second signal or a panic writes `D,0,0`.
    pub fn open(&self, flags: &LinkFlags, config: DriverConfig) -> Result<KheperaRobot, Failure> {
        let mut robot = KheperaRobot::open(&flags.port, config).map_err(|e| Failure::Runtime(format!("error: {e}")))?;
        robot.set_interrupt(self.shared.interrupt.clone());
        *lock(&self.shared.estop) = robot.emergency_stop().ok();
        install_panic_hook(&self.shared);
        Ok(robot)
    }

    /// Whether a signal (or the view's STOP) asked the run to end.
    pub fn interrupted(&self) -> bool {
        self.shared.interrupt.is_set()
    }

    /// The first signal's number (SIGINT for the view's STOP; 0 if none came).
    pub fn signal(&self) -> i32 {
        self.shared.signal.load(Ordering::SeqCst)
    }

    /// Whether the first request to end was the view's STOP.
    pub fn by_view(&self) -> bool {
        self.shared.by_view.load(Ordering::SeqCst)
    }

    /// The robot is stopped and the driver idle: from here on the panic hook and a second
    /// signal may not write into a transaction any more.
    pub fn release(&self) {
        lock(&self.shared.estop).take();
    }

    /// The failure of a run that `signal` ended, the robot stopped: exit code 128 + its number.
    pub fn signal_failure(&self, signal: i32) -> Failure {
        let by = if self.by_view() { "STOP in the live view".to_string() } else { signals::name(signal) };
        Failure::Signal { message: format!("stopped by {by}"), signal }
    }
}

/// Which robot answered, and where: its firmware and the link.
pub fn identify(robot: &KheperaRobot, flags: &LinkFlags) -> String {
    let (bios, protocol) = robot.version();
    format!("Khepera BIOS {bios}, protocol {protocol}, on {}", flags.describe())
}

/// Print on standard output, ignoring failure: after SIGHUP the terminal may be gone, and a
/// panic on the `EIO` must not replace the summary's exit code.
pub fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}").and_then(|()| out.flush());
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A termination signal, or the view's STOP (`by_view`, which counts as SIGINT): the first
/// request ends the loop (the main thread stops the motors). A second one, whichever it is:
/// the main thread is stuck, so write `D,0,0` from here and exit.
fn ask_to_end(shared: &Shared, signal: i32, by_view: bool) {
    let count = shared.requests.fetch_add(1, Ordering::SeqCst).saturating_add(1);
    let name = if by_view { "STOP (live view)".to_string() } else { signals::name(signal) };
    if count == 1 {
        shared.by_view.store(by_view, Ordering::SeqCst);
        shared.signal.store(signal, Ordering::SeqCst);
        shared.interrupt.trigger();
        if !super::quiet() {
            signals::note(&format!("{name}: stopping the robot"));
        }
        return;
    }
    let sent = lock(&shared.estop).as_mut().map(|e| e.send().is_ok());
    signals::note(&match sent {
        Some(true) => format!("{name} again: sent D,0,0 and gave up"),
        Some(false) => format!("{name} again: could not send D,0,0; gave up"),
        None => format!("{name} again: gave up"),
    });
    signals::exit(signal);
}

/// On a panic, write `D,0,0` at once, before anything else can go wrong; unwinding then
/// drops the driver, which stops the robot and reads the acknowledgement.
fn install_panic_hook(shared: &Arc<Shared>) {
    let shared = Arc::clone(shared);
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if let Ok(mut guard) = shared.estop.try_lock()
            && let Some(e) = guard.as_mut()
        {
            let _ = e.send();
        }
        previous(info);
    }));
}
