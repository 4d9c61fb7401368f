//! The link to a real Khepera (or a fake one) as every command that drives one uses it
//! (`drive`, `transfer`, `calibrate`, and `evolve` with `--evaluate-on` or
//! `--robot-champions`): the link's flags ([`LinkFlags`], and [`PortFlags`] with `--port`),
//! opening the robot and saying which one answered ([`open`]), and a [`Stopper`] that stops
//! its motors on every way out.
//!
//! The motors are stopped with `D,0,0`:
//! * at the end of the command's loop, and after an error of the robot or the link (the
//!   command calls [`KheperaRobot::stop`], then [`Stopper::disarm`]);
//! * on SIGINT, SIGTERM, SIGHUP, SIGQUIT (see `super::signals`): the first ends the loop and
//!   the main thread stops the robot and waits for the acknowledgement, then the command
//!   exits with 128 + the signal's number ([`Stopper::signal_failure`]). With
//!   [`Ending::AfterTheStep`] (`drive`, `transfer`, `calibrate`) the loop ends at the step
//!   under way: the driver's wait wakes and no motion command leaves after the signal. With
//!   [`Ending::AfterThe`] (`evolve`) the evaluation (or generation) under way finishes first,
//!   so that the checkpoint counts it. A second signal (the main thread is stuck, or the
//!   user will not wait) writes `D,0,0` from the signal thread and exits at once, with the
//!   same code;
//! * STOP in `drive`'s live view ([`Stopper::stop_action`]): the same path as SIGINT (exit
//!   code 130);
//! * a panic: a panic hook writes `D,0,0` at once; the driver's `Drop` then stops the robot
//!   properly while unwinding.
//!
//! SIGXFSZ is caught too, and SIGPIPE ignored once the robot is open, so that neither kills
//! the process with the motors running: a write past a file-size limit fails (the command
//! stops the robot and reports it), and one into a closed pipe (a standard output whose
//! reader is gone) fails and is ignored ([`say`]). SIGKILL cannot be caught: after it the
//! robot keeps its last speeds.

use std::io::Write;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Args;
use signal_hook::consts::signal::SIGINT;

use super::{Failure, signals};
use yaks::khepera::driver::{DriverConfig, DriverError, EmergencyStop, KheperaRobot, TCP_PREFIX};
use yaks::khepera::protocol::{BAUD_RATES, StopBits};
use yaks::khepera::ticker::Interrupt;
use yaks::view::StopAction;

/// The control period when none is given, milliseconds: the simulator's step, at which the
/// networks are evolved.
pub const DEFAULT_PERIOD_MS: u64 = 100;

/// How to talk to the robot: the same flags, with the same meaning, on every command that
/// drives one. The port is not among them: `drive`, `transfer` and `calibrate` take it as
/// `--port` ([`PortFlags`]), `evolve` as `--evaluate-on` or `--robot-port`.
#[derive(Debug, Args, Clone)]
pub struct LinkFlags {
    /// Baud rate: the robot's mode jumpers decide it (Khepera I: up to 38400).
    #[arg(long, default_value_t = 38400, value_parser = yaks::whole::parse_whole::<u32>)]
    pub baud: u32,
    /// Use 1 stop bit (8N1) instead of the K-Team 2 (8N2).
    #[arg(long)]
    pub one_stop_bit: bool,
    /// Added to the wire time of each exchange to make its reply timeout, milliseconds.
    #[arg(long, default_value_t = 100, value_name = "MS", value_parser = yaks::whole::parse_whole::<u64>)]
    pub reply_margin_ms: u64,
    /// Retries of a failed N or D (and the other idempotent commands).
    #[arg(long, default_value_t = 3, value_parser = yaks::whole::parse_whole::<u32>)]
    pub retries: u32,
    /// Control period, milliseconds [default: 100, the simulator's step, at which networks are
    /// evolved]. 0 runs as fast as the link allows, which only makes sense against
    /// `fake-khepera --lockstep`.
    #[arg(long, value_name = "MS", value_parser = yaks::whole::parse_whole::<u64>)]
    pub period_ms: Option<u64>,
}

impl LinkFlags {
    /// The driver's configuration: these flags, full speed `max_speed` pulse units, and a
    /// control period of `period_ms` milliseconds.
    ///
    /// # Errors
    /// The baud rate is not one a Khepera has (bad input).
    pub fn driver_config(&self, max_speed: i32, period_ms: u64) -> Result<DriverConfig, Failure> {
        if !BAUD_RATES.contains(&self.baud) {
            return Err(Failure::Input(format!("--baud must be one of {BAUD_RATES:?}, not {}", self.baud)));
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

/// The robot's port and the link's flags, for the commands that take the port as `--port`
/// (`drive`, `transfer`, `calibrate`).
#[derive(Debug, Args, Clone)]
pub struct PortFlags {
    /// The serial port (e.g. /dev/ttyS0, /dev/ttyUSB0), or tcp:HOST:PORT for a fake robot's TCP side.
    #[arg(long)]
    pub port: String,
    /// How to talk to the robot there.
    #[command(flatten)]
    pub link: LinkFlags,
}

impl PortFlags {
    /// The control period, milliseconds: `--period-ms`, else [`DEFAULT_PERIOD_MS`].
    pub fn period_ms(&self) -> u64 {
        self.link.period_ms_or(DEFAULT_PERIOD_MS)
    }

    /// The driver's configuration, with full speed `max_speed` pulse units, at
    /// [`PortFlags::period_ms`].
    ///
    /// # Errors
    /// As [`LinkFlags::driver_config`].
    pub fn driver_config(&self, max_speed: i32) -> Result<DriverConfig, Failure> {
        self.link.driver_config(max_speed, self.period_ms())
    }
}

/// Open the robot on `port` and handshake. Returns it with which robot answered, and how
/// (its firmware and the link: see [`robot_line`]).
///
/// # Errors
/// The port does not open (missing, not permitted, busy, not a serial port, a TCP address
/// that refuses: bad input, exit 2) or no Khepera answers there (a runtime failure, exit 1),
/// with the driver's advice.
pub fn open(port: &str, config: DriverConfig) -> Result<(KheperaRobot, String), Failure> {
    let baud = config.baud;
    let robot = KheperaRobot::open(port, config).map_err(|e| match e {
        DriverError::Open(_) => Failure::Input(e.to_string()),
        e => Failure::Runtime(e.to_string()),
    })?;
    let (bios, protocol) = robot.version();
    let link = if port.starts_with(TCP_PREFIX) { port.to_string() } else { format!("{port} at {baud} baud") };
    let answered = format!("Khepera BIOS {bios}, protocol {protocol}, on {link}");
    Ok((robot, answered))
}

/// The status line that says which robot answered ([`open`]'s `answered`).
pub fn robot_line(answered: &str) -> String {
    format!("robot:       {answered}")
}

/// Print on standard output, ignoring failure: after SIGHUP the terminal may be gone, and a
/// panic on the `EIO` must not replace the summary's exit code.
pub fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}").and_then(|()| out.flush());
}

/// What the first request to end does, and so what the notes on standard error say.
pub enum Ending {
    /// End at the step under way (`drive`, `transfer`, `calibrate`): the driver's wait wakes
    /// (it fails with `DriverError::Interrupted`) and no motion command leaves after it.
    AfterTheStep,
    /// Let the unit of work under way finish (`evolve`: `what` is "evaluation" or
    /// "generation"), which the checkpoint then counts; a second signal says how to go on
    /// (`resume`).
    AfterThe {
        /// What finishes first.
        what: &'static str,
        /// How the command goes on from its checkpoint.
        resume: String,
    },
}

/// What the signal thread, the panic hook and the view's STOP share with the command's loop
/// (see the module documentation): one per command, from [`Stopper::watch`] on.
pub struct Stopper {
    ending: Ending,
    /// Wakes the driver's wait and ends the loop.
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

impl Stopper {
    /// Catch the termination signals from now on, and SIGXFSZ; install the panic hook (which
    /// does nothing until a robot is open). Call it before the port is opened, so that a
    /// signal during the handshake still ends with the robot stopped. `command` names the
    /// command in warnings.
    pub fn watch(command: &str, ending: Ending) -> Arc<Self> {
        let stopper = Arc::new(Self {
            ending,
            interrupt: Interrupt::new(),
            signal: AtomicI32::new(0),
            requests: AtomicU32::new(0),
            by_view: AtomicBool::new(false),
            estop: Mutex::new(None),
        });
        let watcher = Arc::clone(&stopper);
        if let Err(e) = signals::watch(move |signal, _| watcher.ask_to_end(signal, false)) {
            tracing::warn!(error = %e, "cannot catch signals: one would end {command} at once, with the robot's motors as they are");
        }
        if let Err(e) = signals::catch_file_size_limit() {
            tracing::warn!(error = %e, "cannot catch SIGXFSZ; a file-size limit would kill {command} with the robot moving");
        }
        let hooked = Arc::clone(&stopper);
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            // On a panic, write `D,0,0` at once, before anything else can go wrong;
            // unwinding then drops the driver, which stops the robot properly.
            if let Ok(mut guard) = hooked.estop.try_lock()
                && let Some(e) = guard.as_mut()
            {
                let _ = e.send();
            }
            previous(info);
        }));
        stopper
    }

    /// What a live view's STOP button does: end the run as SIGINT does.
    pub fn stop_action(self: &Arc<Self>) -> StopAction {
        let stopper = Arc::clone(self);
        Arc::new(move || stopper.ask_to_end(SIGINT, true))
    }

    /// [`open`] the robot and arm the stops on it: from now on a second signal or a panic
    /// writes `D,0,0` to it, with [`Ending::AfterTheStep`] a signal wakes the driver's waits
    /// and refuses its motion commands, and a closed pipe no longer kills the command
    /// (SIGPIPE is ignored: print with [`say`]).
    ///
    /// # Errors
    /// As [`open`].
    pub fn open(&self, port: &str, config: DriverConfig) -> Result<(KheperaRobot, String), Failure> {
        let (mut robot, answered) = open(port, config)?;
        super::ignore_closed_pipe();
        if matches!(self.ending, Ending::AfterTheStep) {
            robot.set_interrupt(self.interrupt.clone());
        }
        *lock(&self.estop) = robot.emergency_stop().ok();
        Ok((robot, answered))
    }

    /// The robot is stopped and the driver idle: from here on the panic hook and a second
    /// signal may not write into a transaction any more.
    pub fn disarm(&self) {
        lock(&self.estop).take();
    }

    /// Whether a signal (or the view's STOP) asked the command to end.
    pub fn interrupted(&self) -> bool {
        self.interrupt.is_set()
    }

    /// The first signal's number (SIGINT for the view's STOP; 0 if none came).
    pub fn signal(&self) -> i32 {
        self.signal.load(Ordering::SeqCst)
    }

    /// Whether the first request to end was the view's STOP.
    pub fn by_view(&self) -> bool {
        self.by_view.load(Ordering::SeqCst)
    }

    /// The failure of a run that `signal` ended, the robot stopped: exit code 128 + its number.
    pub fn signal_failure(&self, signal: i32) -> Failure {
        let by = if self.by_view() { "STOP in the live view".to_string() } else { signals::name(signal) };
        Failure::Signal { message: format!("stopped by {by}"), signal }
    }

    /// A termination signal, or the view's STOP (`by_view`, which counts as SIGINT): the first
    /// request ends the loop (the main thread stops the motors). A second one, whichever it is:
    /// the main thread is stuck, or the user will not wait, so write `D,0,0` from here and exit.
    fn ask_to_end(&self, signal: i32, by_view: bool) {
        let count = self.requests.fetch_add(1, Ordering::SeqCst).saturating_add(1);
        let name = if by_view { "STOP (live view)".to_string() } else { signals::name(signal) };
        if count == 1 {
            self.by_view.store(by_view, Ordering::SeqCst);
            self.signal.store(signal, Ordering::SeqCst);
            self.interrupt.trigger();
            if !super::quiet() {
                signals::note(&match &self.ending {
                    Ending::AfterTheStep => format!("{name}: stopping the robot"),
                    Ending::AfterThe { what, .. } => {
                        format!("{name}: stopping after this {what} (again to quit at once)")
                    }
                });
            }
            return;
        }
        let sent = lock(&self.estop).as_mut().map(|e| e.send().is_ok());
        signals::note(&match &self.ending {
            Ending::AfterTheStep => match sent {
                Some(true) => format!("{name} again: wrote D,0,0, unacknowledged (the motors may still run); gave up"),
                Some(false) => format!("{name} again: could not send D,0,0; gave up"),
                None => format!("{name} again: gave up"),
            },
            Ending::AfterThe { resume, .. } => {
                let sent = match sent {
                    Some(true) => "wrote D,0,0, unacknowledged (the motors may still run), and quit",
                    Some(false) => "could not send D,0,0; quit",
                    None => "quitting",
                };
                format!("{name} again: {sent}; the last checkpoint is saved: {resume}")
            }
        });
        signals::exit(signal);
    }
}

/// The lock, poisoned or not: the stop must be sendable whatever panicked.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}
