//! The serial backend of [`Robot`]: a real Khepera I/II (or the fake one) over a [`Link`].
//!
//! Rules, from the reference's driver chapter (`protocol/README.md` §12 has the numbers):
//!
//! * **Open:** drain whatever the robot printed (reset banner, stale replies) until the line
//!   is quiet, then handshake with `B`, a few times, and keep the firmware version. Nothing
//!   else is sent: in particular no `D`, so a lockstep fake robot (which advances its world
//!   at each `D`) stays in step with an in-process simulation.
//! * **One command in flight**, and every reply is read, setters' acknowledgements too:
//!   an unread `d` would be taken for the answer to the next command.
//! * **Reply timeout** = the wire time of the command and of its longest reply at the baud
//!   rate, plus a margin for the robot's latency ([`reply_timeout`]).
//! * **On a timeout, a damaged line, a foreign line or an error reply:** drain until quiet
//!   (so a late reply cannot be taken for the answer to the retry), then retry, but only the
//!   idempotent commands N O D E H G B, at most [`DriverConfig::retries`] times; every retry
//!   is counted. Then a clear error.
//! * **Speeds** are clamped to the configured maximum before they are sent.
//! * **Stopping:** whatever ends the program sends `D,0,0` (bounded: two short tries):
//!   [`KheperaRobot::stop`] on a normal end, `Drop` on an error or a panic that unwinds, and
//!   [`EmergencyStop`] for a panic hook or a second signal, where the driver itself may be
//!   mid-transaction.
//!
//! A robot that never answers is reported by the handshake within about two seconds with the
//! defaults (5 tries of ≈ 0.1 s plus a drain each, then a second's listening for a late
//! reply), far inside 10 s (`tests/khepera_cli.rs` holds it to that).
//!
//! **Messages fit the link.** A robot that answers, but after the reply timeout, is reported
//! as late ([`DriverError::Late`]), with the margin that would do: every try that times out is
//! remembered, and a valid reply to it that turns up later (in a drain, as a backlog, or in
//! place of another command's reply) is proof of a slow robot or link rather than a wrong
//! baud rate. On `tcp:` ports the messages speak of the server and the connection, not of
//! baud rates, jumpers and cables.

use std::io::{self, Write};
use std::time::{Duration, Instant};

use tracing::{debug, info, warn};

use super::link::{Link, OpenError, SerialLink, TcpLink};
use super::protocol::{
    Command, LedAction, LineFramer, MAX_ERROR_REPLY_BYTES, ProtocolError, Reply, StopBits, reply_timeout, wire_time,
};
use super::ticker::{Interrupt, TickStats, Ticker};
use crate::robot::{DEFAULT_MAX_SPEED, ProximityRaw, Robot, STEP_S, StepOutcome, clamp_max_speed};

/// The prefix of a `--port` that names a TCP address instead of a device: `tcp:HOST:PORT`.
pub const TCP_PREFIX: &str = "tcp:";

/// How the driver talks to the robot. The defaults suit a Khepera at 38400 baud.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverConfig {
    /// Baud rate (one of [`BAUD_RATES`](super::protocol::BAUD_RATES)); also what the wire-time
    /// part of every timeout is computed from.
    pub baud: u32,
    /// Stop bits: 2 is the K-Team setting (8N2), 1 works with many robots (8N1).
    pub stop_bits: StopBits,
    /// Added to the wire time of every exchange: the robot's latency, unknown, and the OS's.
    pub reply_margin: Duration,
    /// Retries of an idempotent command (N O D E H G B) after its first try.
    pub retries: u32,
    /// Silence that ends a drain. It must outlast a late reply, so it defaults to the margin.
    pub drain_quiet: Duration,
    /// Longest drain: a device still talking after this is not behaving like a Khepera.
    pub drain_limit: Duration,
    /// `B` tries at open before giving up with "no Khepera answered".
    pub handshake_tries: u32,
    /// After the last `B` try failed (and after a command failed, in
    /// [`KheperaRobot::explain`]), how long to listen for a late reply before saying that
    /// nothing answered: a robot slower than the reply timeout is then reported as late, with
    /// the margin it needs, rather than as absent.
    pub late_grace: Duration,
    /// Full speed, pulse units (1..=127): what a speed of 0.5 becomes, and the clamp on `D`.
    pub max_speed: i32,
    /// The control period [`Robot::step`] waits for; zero does not wait (for a lockstep fake).
    pub period: Duration,
}

impl Default for DriverConfig {
    fn default() -> Self {
        Self {
            baud: 38400,
            stop_bits: StopBits::Two,
            reply_margin: Duration::from_millis(100),
            retries: 3,
            drain_quiet: Duration::from_millis(100),
            drain_limit: Duration::from_secs(2),
            handshake_tries: 5,
            late_grace: Duration::from_secs(1),
            max_speed: DEFAULT_MAX_SPEED,
            period: Duration::from_secs_f64(STEP_S),
        }
    }
}

impl DriverConfig {
    /// The defaults with a shorter margin, drain and grace, for tests against a fake on a pty.
    pub fn quick(margin: Duration) -> Self {
        Self { reply_margin: margin, drain_quiet: margin, late_grace: margin, ..Self::default() }
    }
}

/// Counters of what the link did, for the run summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Commands answered.
    pub commands: u64,
    /// Retries (tries after a command's first).
    pub retries: u64,
    /// Tries that timed out.
    pub timeouts: u64,
    /// Tries answered by a damaged line (wrong value count, non-numbers, out of range).
    pub damaged: u64,
    /// Tries answered by a foreign line (another command's reply, the banner, noise).
    pub foreign: u64,
    /// Tries refused by the robot (`Command not found`, `z,...`).
    pub refused: u64,
    /// Times unread bytes were waiting before a command (a reply arrived after its timeout).
    pub backlogs: u64,
    /// Valid replies that came after their command's timeout (a slow robot or link).
    pub late: u64,
    /// Bytes thrown away by drains.
    pub drained_bytes: u64,
}

/// What went wrong talking to the robot.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    /// The port could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
    /// Nothing answered the handshake.
    #[error("{}", no_khepera(port, *.baud, *.garbage_bytes, *.tcp))]
    NoKhepera {
        /// The port.
        port: String,
        /// The baud rate tried.
        baud: u32,
        /// Bytes received that made no valid reply (a wrong baud rate looks like this).
        garbage_bytes: u64,
        /// Whether the port is a TCP connection (no baud rate, no jumpers).
        tcp: bool,
    },
    /// The robot answers, but after the reply timeout: the margin is too short for it.
    #[error("{}", late_message(port, command, *.timeout, late, *.margin))]
    Late {
        /// The port.
        port: String,
        /// The command that got no reply in time, as sent.
        command: String,
        /// Its reply timeout.
        timeout: Duration,
        /// The latest of the late replies seen.
        late: LateReply,
        /// The reply margin in use ([`DriverConfig::reply_margin`]).
        margin: Duration,
    },
    /// The robot stopped answering, or kept answering wrongly, after the retries.
    #[error("the robot on {port} did not answer {command} correctly after {tries} tr{}: {last}", if *.tries == 1 { "y" } else { "ies" })]
    NoAnswer {
        /// The port.
        port: String,
        /// The command, as sent.
        command: String,
        /// Tries made.
        tries: u32,
        /// The last failure (boxed: it is large and rare, and keeps every `Result` small).
        last: Box<TryFailure>,
    },
    /// The device never fell quiet.
    #[error(
        "{port} keeps sending data ({bytes} bytes in {secs:.1} s without a pause): {}",
        if *.tcp { "is a Khepera's server at this address?".to_string() } else { format!("is a Khepera at {baud} baud on this port?") },
        secs = .limit.as_secs_f64()
    )]
    Babbling {
        /// The port.
        port: String,
        /// The baud rate.
        baud: u32,
        /// Bytes read.
        bytes: u64,
        /// The drain limit.
        limit: Duration,
        /// Whether the port is a TCP connection.
        tcp: bool,
    },
    /// Reading or writing failed (the port vanished, the other side hung up).
    #[error(
        "the link to {port} failed: {source} ({})",
        if *.tcp { "did the robot's server close the connection?" } else { "was the cable or adapter unplugged?" }
    )]
    Io {
        /// The port.
        port: String,
        /// The I/O error.
        source: io::Error,
        /// Whether the port is a TCP connection.
        tcp: bool,
    },
    /// A command that cannot be encoded (a bug in the caller: values out of range).
    #[error("invalid command: {0}")]
    InvalidCommand(#[from] super::protocol::CommandError),
    /// The answer had the right key but not the expected kind (cannot happen with the codec's
    /// decoder; kept so no reply is ever silently misread).
    #[error("unexpected reply {reply} to {command}")]
    Unexpected {
        /// The command.
        command: String,
        /// The reply.
        reply: String,
    },
    /// A signal (or another [`Interrupt`]) ended the run.
    #[error("interrupted")]
    Interrupted,
    /// `*n` ([`KheperaRobot::select_robot`]) did not select the robot.
    #[error("{}", not_selected(port, *.robot, reply.as_deref()))]
    NotSelected {
        /// The port.
        port: String,
        /// The robot asked for.
        robot: u32,
        /// The answer, if a line came back in time.
        reply: Option<String>,
    },
}

/// `*robot` got `reply` (or nothing) instead of `*robot`.
fn not_selected(port: &str, robot: u32, reply: Option<&str>) -> String {
    match reply {
        None => format!("nothing on {port} answered *{robot} (the robot select of a team server) in time"),
        Some(r) if r.eq_ignore_ascii_case(super::protocol::COMMAND_NOT_FOUND) => format!(
            "the robot on {port} does not know *{robot}: it is a single robot, not a team server (yaks-rs serve); \
             drive it without --robot"
        ),
        Some(r) => format!("the team server on {port} did not select robot {robot}: it answered {r}"),
    }
}

/// Nothing answered `B`: on a serial port the usual causes are the baud rate (the mode
/// jumpers), the cable and the power; on TCP, the server behind the address.
fn no_khepera(port: &str, baud: u32, garbage_bytes: u64, tcp: bool) -> String {
    if tcp {
        let garbage = match garbage_bytes {
            0 => String::new(),
            n => format!(" ({n} bytes came back, none of them a valid reply)"),
        };
        return format!(
            "no Khepera answered on {port}{garbage}: the connection is open, but check that the server behind \
             it (fake-khepera --tcp, or a serial bridge) serves a robot that is switched on"
        );
    }
    let garbage = match garbage_bytes {
        0 => String::new(),
        n => format!(" (only {n} bytes of garbage came back: wrong baud rate?)"),
    };
    format!(
        "no Khepera answered on {port} at {baud} baud{garbage}: check the baud-rate jumpers (the robot's mode) \
         and the cable, and that the robot is switched on"
    )
}

/// A reply that came, valid, after its command's timeout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LateReply {
    /// The command it answered, as sent.
    pub command: String,
    /// How long after the command was written it arrived. The latest one seen is kept: a
    /// margin that catches it catches the others. (Each late reply is matched to the oldest
    /// timed-out try it answers; a robot that answers in order makes that the right one, or,
    /// when a reply taken for a retry's answer was an older try's, one sent earlier still.)
    pub after: Duration,
}

impl LateReply {
    /// A reply margin that would have caught it, with room to spare: half as long again,
    /// rounded up to 50 ms.
    pub fn suggested_margin(&self) -> Duration {
        let ms = self.after.as_millis().saturating_mul(3).div_ceil(2);
        Duration::from_millis(u64::try_from(ms.div_ceil(50) * 50).unwrap_or(u64::MAX))
    }
}

fn late_message(port: &str, command: &str, timeout: Duration, late: &LateReply, margin: Duration) -> String {
    format!(
        "the robot on {port} answers, but too late: {command} got no reply within its {} ms timeout, and a \
         reply to {} came {} ms after its command; give the robot more time with --reply-margin-ms {} \
         (the margin now is {} ms)",
        timeout.as_millis(),
        late.command,
        late.after.as_millis(),
        late.suggested_margin().as_millis(),
        margin.as_millis()
    )
}

/// How many timed-out tries are remembered for spotting their late replies.
const OVERDUE_KEPT: usize = 8;

/// Why one try of a command failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TryFailure {
    /// Nothing complete arrived in time.
    #[error("no reply within {} ms", .0.as_millis())]
    Timeout(Duration),
    /// A line that is not an answer to the command.
    #[error("{0}")]
    Protocol(#[from] ProtocolError),
    /// A line longer than the framer's limit (noise without terminators).
    #[error("a line longer than {0} bytes (noise?)")]
    Overlong(usize),
    /// The robot answered with an error line.
    #[error("the robot refused it: {0}")]
    Refused(String),
}

/// The commands the driver retries: idempotent, and the ones yaks-rs's commands send
/// (the handshake, the sensors, the speeds, the position counters). The reference lists more
/// idempotent ones (A C F J P W); the driver does not retry them, a documented limit
/// (`protocol/README.md` §12).
pub fn is_retryable(command: &Command) -> bool {
    matches!(
        command,
        Command::ReadProximity
            | Command::ReadAmbient
            | Command::SetSpeed { .. }
            | Command::ReadSpeed
            | Command::ReadPosition
            | Command::SetPositionCounters { .. }
            | Command::ReadVersion
    )
}

/// `D,0,0`.
const STOP: Command = Command::SetSpeed { left: 0, right: 0 };

/// Writes `D,0,0` to the robot from outside the driver (a panic hook, a signal handler),
/// without waiting for the reply: best effort when the driver cannot be trusted to run.
pub struct EmergencyStop {
    writer: Box<dyn Write + Send>,
}

impl std::fmt::Debug for EmergencyStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("EmergencyStop")
    }
}

impl EmergencyStop {
    /// Send `D,0,0` (the reply, if any, is left for whoever reads next).
    pub fn send(&mut self) -> io::Result<()> {
        self.writer.write_all(b"D,0,0\n")?;
        self.writer.flush()
    }
}

/// A Khepera behind a link: the [`Robot`] implementation for the real robot.
pub struct KheperaRobot {
    link: Box<dyn Link>,
    port: String,
    config: DriverConfig,
    framer: LineFramer,
    version: (String, String),
    stats: LinkStats,
    ticker: Ticker,
    interrupt: Option<Interrupt>,
    /// Whether the motors may be turning: set before any motion command is sent (it may have
    /// been executed even if its reply was lost), cleared by an acknowledged `D,0,0`.
    may_move: bool,
    /// Round-trip time of every answered command, in order (for the benchmark).
    round_trips: Vec<(Command, Duration)>,
    record_round_trips: bool,
    /// Every byte read, drained or not.
    received_bytes: u64,
    /// Whether the port is `tcp:` (for messages).
    tcp: bool,
    /// The latest tries that timed out, with when they were written: a valid reply to one of
    /// them arriving later means a slow robot.
    overdue: Vec<(Command, Instant)>,
    /// The latest late reply seen so far.
    late: Option<LateReply>,
}

impl std::fmt::Debug for KheperaRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KheperaRobot")
            .field("port", &self.port)
            .field("version", &self.version)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl KheperaRobot {
    /// Open `port` (a device path, or `tcp:HOST:PORT`), drain it and handshake.
    pub fn open(port: &str, config: DriverConfig) -> Result<Self, DriverError> {
        let link: Box<dyn Link> = match port.strip_prefix(TCP_PREFIX) {
            Some(address) => Box::new(TcpLink::connect(address)?),
            None => Box::new(SerialLink::open(port, config.baud, config.stop_bits)?),
        };
        Self::connect(link, port, config)
    }

    /// Drain and handshake on a link opened elsewhere; `port` names it in messages.
    pub fn connect(link: Box<dyn Link>, port: &str, config: DriverConfig) -> Result<Self, DriverError> {
        let max_speed = clamp_max_speed(config.max_speed);
        let config = DriverConfig { max_speed, ..config };
        let mut robot = Self {
            link,
            port: port.to_string(),
            ticker: Ticker::new(config.period),
            config,
            framer: LineFramer::for_replies(),
            version: (String::new(), String::new()),
            stats: LinkStats::default(),
            interrupt: None,
            may_move: false,
            round_trips: Vec::new(),
            record_round_trips: false,
            received_bytes: 0,
            tcp: port.starts_with(TCP_PREFIX),
            overdue: Vec::new(),
            late: None,
        };
        let drained = robot.drain()?;
        if drained > 0 {
            info!(bytes = drained, "discarded what the robot printed before the handshake");
        }
        robot.handshake()?;
        Ok(robot)
    }

    /// `B` until a version comes back, draining after every failure.
    fn handshake(&mut self) -> Result<(), DriverError> {
        let command = Command::ReadVersion;
        let bytes = command.encode()?;
        let timeout = reply_timeout(&command, self.config.baud, self.config.reply_margin);
        let received_before = self.received_bytes;
        let late_before = self.stats.late;
        for attempt in 0..self.config.handshake_tries.max(1) {
            if attempt > 0 {
                self.stats.retries += 1;
                self.drain()?;
            }
            self.write(&bytes)?;
            let sent = Instant::now();
            match self.await_reply(&command, timeout)? {
                Ok(Reply::Version { bios, protocol }) => {
                    info!(%bios, %protocol, port = %self.port, "Khepera answered");
                    self.version = (bios, protocol);
                    self.stats.commands += 1;
                    // Whatever the last program left the motors doing is unknown.
                    self.may_move = true;
                    return Ok(());
                }
                Ok(other) => debug!(reply = %other, "handshake: not a version"),
                Err(failure) => {
                    debug!(%failure, "handshake try failed");
                    if let TryFailure::Timeout(_) = failure {
                        self.overdue(&command, sent);
                    }
                }
            }
        }
        self.drain()?;
        if self.stats.late == late_before {
            self.listen_for_late(self.config.late_grace)?;
        }
        if let Some(e) = self.late_error(late_before, &command, timeout) {
            return Err(e);
        }
        // No version came back, so every byte received was garbage.
        let garbage = self.received_bytes - received_before;
        Err(DriverError::NoKhepera {
            port: self.port.clone(),
            baud: self.config.baud,
            garbage_bytes: garbage,
            tcp: self.tcp,
        })
    }

    /// The firmware's `B` answer: (BIOS version, protocol version), e.g. ("5.02", "5.01").
    pub fn version(&self) -> (&str, &str) {
        (&self.version.0, &self.version.1)
    }

    /// The port, as given.
    pub fn port(&self) -> &str {
        &self.port
    }

    /// The configuration in use (with `max_speed` clamped to 1..=127).
    pub fn config(&self) -> &DriverConfig {
        &self.config
    }

    /// What the link did so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// How well [`Robot::step`] kept the period.
    pub fn tick_stats(&self) -> &TickStats {
        self.ticker.stats()
    }

    /// Let `interrupt` cut [`Robot::step`]'s wait short (it then fails with
    /// [`DriverError::Interrupted`]); once it is set, motion commands fail the same way
    /// without being sent, so nothing but a stop follows a signal.
    pub fn set_interrupt(&mut self, interrupt: Interrupt) {
        self.interrupt = Some(interrupt);
    }

    /// Count control periods from now (call just before the control loop).
    pub fn restart_clock(&mut self) {
        self.ticker.restart();
    }

    /// Record the round-trip time of every answered command ([`KheperaRobot::round_trips`]).
    pub fn record_round_trips(&mut self, on: bool) {
        self.record_round_trips = on;
    }

    /// The recorded round trips: each command with the time from its first byte written to
    /// its reply decoded (retries included).
    pub fn round_trips(&self) -> &[(Command, Duration)] {
        &self.round_trips
    }

    /// A handle that can write `D,0,0` from a panic hook or signal handler.
    pub fn emergency_stop(&self) -> Result<EmergencyStop, DriverError> {
        let writer = self.link.writer().map_err(|source| self.io_error(source))?;
        Ok(EmergencyStop { writer })
    }

    /// Stop the motors: `D,0,0`, two tries, no more than about two reply timeouts and drains.
    pub fn stop(&mut self) -> Result<(), DriverError> {
        let retries = std::mem::replace(&mut self.config.retries, 1);
        let result = self.command(&STOP);
        self.config.retries = retries;
        result.map(|_| ())
    }

    /// The error to report for `error`, a failure of this robot: a [`DriverError::NoAnswer`]
    /// whose last try timed out becomes [`DriverError::Late`] if late replies have been seen,
    /// or turn up while listening for up to [`DriverConfig::late_grace`]. Call it after
    /// [`KheperaRobot::stop`], so that the listening does not delay the stop.
    pub fn explain(&mut self, error: DriverError) -> DriverError {
        let DriverError::NoAnswer { command, last, tries, port } = error else { return error };
        let TryFailure::Timeout(timeout) = *last else {
            return DriverError::NoAnswer { command, last, tries, port };
        };
        if self.late.is_none() {
            // Errors here are the link's; the failure being explained is the one to report.
            let _ = self.listen_for_late(self.config.late_grace);
        }
        match self.late.clone() {
            Some(late) => DriverError::Late { port, command, timeout, late, margin: self.config.reply_margin },
            None => DriverError::NoAnswer { command, last, tries, port },
        }
    }

    /// Whether the motors may still be turning (a motion command was sent and no `D,0,0` has
    /// been acknowledged since).
    pub fn may_be_moving(&self) -> bool {
        self.may_move
    }

    /// Send one command and return its reply, with the retry policy of the module
    /// documentation. Error replies (`Command not found`, `z,...`) are failures too.
    pub fn command(&mut self, command: &Command) -> Result<Reply, DriverError> {
        let bytes = command.encode()?;
        let timeout = reply_timeout(command, self.config.baud, self.config.reply_margin);
        let tries = if is_retryable(command) { 1 + self.config.retries } else { 1 };
        let moves = match command {
            Command::SetSpeed { left, right } => *left != 0 || *right != 0,
            Command::SetPositionTarget { .. } => true,
            Command::SetPwm { left, right } => *left != 0 || *right != 0,
            _ => false,
        };
        // Once a stop is asked for (a signal), no motion command leaves: the next is `D,0,0`.
        if moves && self.interrupt.as_ref().is_some_and(Interrupt::is_set) {
            return Err(DriverError::Interrupted);
        }
        if moves {
            self.may_move = true;
        }
        let began = Instant::now();
        let late_before = self.stats.late;
        let mut last = TryFailure::Timeout(timeout);
        for attempt in 0..tries {
            if attempt > 0 {
                self.stats.retries += 1;
                warn!(command = %command, attempt, failure = %last, "retrying");
                self.drain()?;
            } else {
                self.discard_backlog()?;
            }
            self.write(&bytes)?;
            let sent = Instant::now();
            match self.await_reply(command, timeout)? {
                Ok(reply) if reply.is_error() => {
                    self.stats.refused += 1;
                    last = TryFailure::Refused(reply.to_string());
                }
                Ok(reply) => {
                    self.stats.commands += 1;
                    if *command == STOP {
                        self.may_move = false;
                    }
                    if self.record_round_trips {
                        self.round_trips.push((command.clone(), began.elapsed()));
                    }
                    return Ok(reply);
                }
                Err(failure) => {
                    match failure {
                        TryFailure::Timeout(_) => {
                            self.stats.timeouts += 1;
                            self.overdue(command, sent);
                        }
                        TryFailure::Protocol(ref e) if e.is_out_of_step() => self.stats.foreign += 1,
                        _ => self.stats.damaged += 1,
                    }
                    last = failure;
                }
            }
        }
        // Leave the link quiet for whatever comes next (the stop, most likely).
        self.drain()?;
        if let Some(e) = self.late_error(late_before, command, timeout) {
            return Err(e);
        }
        Err(DriverError::NoAnswer {
            port: self.port.clone(),
            command: command.to_string(),
            tries,
            last: Box::new(last),
        })
    }

    fn io_error(&self, source: io::Error) -> DriverError {
        DriverError::Io { port: self.port.clone(), source, tcp: self.tcp }
    }

    /// Remember a try that timed out, for spotting its reply if it comes late.
    fn overdue(&mut self, command: &Command, sent: Instant) {
        if self.overdue.len() == OVERDUE_KEPT {
            self.overdue.remove(0);
        }
        self.overdue.push((command.clone(), sent));
    }

    /// A line that is not the answer awaited (drained, a backlog, another command's reply):
    /// if it validly answers a try that timed out, that reply was late.
    fn observe_line(&mut self, line: &[u8]) {
        let answers = |c: &Command| super::protocol::decode_reply(c, line).is_ok_and(|r| !r.is_error());
        let Some(i) = self.overdue.iter().position(|(c, _)| answers(c)) else { return };
        let (command, sent) = self.overdue.remove(i);
        let after = sent.elapsed();
        self.stats.late += 1;
        debug!(command = %command, after_ms = after.as_millis(), "a reply came after its timeout");
        if self.late.as_ref().is_none_or(|l| after > l.after) {
            self.late = Some(LateReply { command: command.to_string(), after });
        }
    }

    /// Feed bytes that were not awaited (a drain, a backlog) through the framer, watching for
    /// late replies.
    fn observe(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            if let Some(Ok(line)) = self.framer.push_byte(byte) {
                self.observe_line(&line);
            }
        }
    }

    /// If late replies turned up since `late_before` (the count when `command` was first
    /// tried), the failure to report is lateness, with the margin that would do.
    fn late_error(&self, late_before: u64, command: &Command, timeout: Duration) -> Option<DriverError> {
        if self.stats.late == late_before {
            return None;
        }
        let late = self.late.clone()?;
        Some(DriverError::Late {
            port: self.port.clone(),
            command: command.to_string(),
            timeout,
            late,
            margin: self.config.reply_margin,
        })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), DriverError> {
        self.link.write_all_bytes(bytes).map_err(|e| self.io_error(e))
    }

    /// Read lines until one that is not empty, or the timeout. The outer `Result` is the
    /// link failing; the inner one is this try's outcome.
    fn await_reply(&mut self, command: &Command, timeout: Duration) -> Result<Result<Reply, TryFailure>, DriverError> {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 256];
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(Err(TryFailure::Timeout(timeout)));
            }
            let n = self.link.read_within(&mut buf, left).map_err(|e| self.io_error(e))?;
            self.received_bytes += n as u64;
            for (i, &byte) in buf[..n].iter().enumerate() {
                let Some(line) = self.framer.push_byte(byte) else { continue };
                let outcome = match line {
                    Err(e) => Err(TryFailure::Overlong(e.max)),
                    Ok(line) => match super::protocol::decode_reply(command, &line) {
                        Err(ProtocolError::Empty) => continue,
                        Ok(reply) => Ok(reply),
                        Err(e) => {
                            self.observe_line(&line);
                            Err(TryFailure::Protocol(e))
                        }
                    },
                };
                let rest = (n - i - 1) as u64;
                if rest > 0 || !self.framer.is_idle() {
                    // Bytes after this line: after an answer, a backlog (something came
                    // unasked); after a failure, the rest of the mess, which the retry drains.
                    debug!(bytes = rest, "bytes after the line, discarded");
                    self.framer.clear();
                    self.stats.backlogs += u64::from(outcome.is_ok());
                    self.stats.drained_bytes += rest;
                }
                return Ok(outcome);
            }
        }
    }

    /// If bytes are waiting before a command is sent, an earlier reply came late: drain them.
    fn discard_backlog(&mut self) -> Result<(), DriverError> {
        let mut buf = [0u8; 256];
        let n = self.link.read_within(&mut buf, Duration::ZERO).map_err(|e| self.io_error(e))?;
        self.received_bytes += n as u64;
        if n > 0 || !self.framer.is_idle() {
            self.observe(&buf[..n]);
            self.stats.backlogs += 1;
            self.stats.drained_bytes += n as u64;
            let more = self.drain()?;
            warn!(bytes = n as u64 + more, "unread bytes before a command (a late reply?): discarded");
        }
        Ok(())
    }

    /// Listen for up to `window`, until a late reply turns up (see [`Self::observe_line`]);
    /// everything read is discarded.
    fn listen_for_late(&mut self, window: Duration) -> Result<(), DriverError> {
        let until = Instant::now() + window;
        let before = self.stats.late;
        let mut buf = [0u8; 256];
        while self.stats.late == before {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            let n = self.link.read_within(&mut buf, left).map_err(|e| self.io_error(e))?;
            self.received_bytes += n as u64;
            self.stats.drained_bytes += n as u64;
            self.observe(&buf[..n]);
        }
        self.framer.clear();
        Ok(())
    }

    /// Read and discard until the link has been quiet for `drain_quiet`; the bytes discarded
    /// (watched for late replies on the way: a partial line left from before may complete).
    fn drain(&mut self) -> Result<u64, DriverError> {
        let quiet = self.config.drain_quiet;
        let began = Instant::now();
        let mut total = 0u64;
        let mut buf = [0u8; 256];
        loop {
            let n = self.link.read_within(&mut buf, quiet).map_err(|e| self.io_error(e))?;
            self.received_bytes += n as u64;
            if n == 0 {
                self.framer.clear();
                self.stats.drained_bytes += total;
                return Ok(total);
            }
            self.observe(&buf[..n]);
            total += n as u64;
            if began.elapsed() > self.config.drain_limit {
                self.framer.clear();
                return Err(DriverError::Babbling {
                    port: self.port.clone(),
                    baud: self.config.baud,
                    bytes: total,
                    limit: self.config.drain_limit,
                    tcp: self.tcp,
                });
            }
        }
    }

    fn unexpected(command: &Command, reply: &Reply) -> DriverError {
        DriverError::Unexpected { command: command.to_string(), reply: reply.to_string() }
    }

    /// `E`: the measured wheel speeds, pulse units.
    pub fn read_speed(&mut self) -> Result<(i32, i32), DriverError> {
        match self.command(&Command::ReadSpeed)? {
            Reply::Speed { left, right } => Ok((left, right)),
            r => Err(Self::unexpected(&Command::ReadSpeed, &r)),
        }
    }

    /// `H`: the position counters, pulses (1/12 mm).
    pub fn read_position(&mut self) -> Result<(i32, i32), DriverError> {
        match self.command(&Command::ReadPosition)? {
            Reply::Position { left, right } => Ok((left, right)),
            r => Err(Self::unexpected(&Command::ReadPosition, &r)),
        }
    }

    /// `G`: set the position counters.
    pub fn set_position(&mut self, left: i32, right: i32) -> Result<(), DriverError> {
        self.command(&Command::SetPositionCounters { left, right }).map(|_| ())
    }

    /// `*n`, the robot select of the Yaks simulator's TCP protocol (`yaks-rs serve`,
    /// `protocol/README.md` §14): from now on this connection drives robot `n` (from 0) of
    /// the team, its answer `*n`. Not a Khepera command (a robot answers `Command not
    /// found`), so one try, its timeout that of a line and an error line at the baud rate
    /// plus the margin.
    pub fn select_robot(&mut self, n: u32) -> Result<(), DriverError> {
        let select = format!("*{n}");
        let bytes = select.len() + 1 + MAX_ERROR_REPLY_BYTES;
        let timeout =
            wire_time(bytes, self.config.baud, self.config.stop_bits).saturating_add(self.config.reply_margin);
        self.discard_backlog()?;
        self.write(format!("{select}\n").as_bytes())?;
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 1];
        let reply = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break None;
            }
            if self.link.read_within(&mut buf, left).map_err(|e| self.io_error(e))? == 0 {
                continue;
            }
            self.received_bytes += 1;
            match self.framer.push_byte(buf[0]) {
                Some(Ok(line)) if line.iter().all(u8::is_ascii_whitespace) => {}
                Some(Ok(line)) => break Some(String::from_utf8_lossy(&line).trim().to_string()),
                Some(Err(_)) => break Some("a line too long".to_string()),
                None => {}
            }
        };
        if reply.as_deref() == Some(select.as_str()) {
            return Ok(());
        }
        self.drain()?;
        Err(DriverError::NotSelected { port: self.port.clone(), robot: n, reply })
    }

    /// `L`: switch an LED. A toggle is not retried (it would toggle twice).
    pub fn set_led(&mut self, led: u8, action: LedAction) -> Result<(), DriverError> {
        self.command(&Command::SetLed { led, action }).map(|_| ())
    }
}

impl Drop for KheperaRobot {
    /// The robot must not keep driving: if it may be moving, send `D,0,0` (bounded).
    fn drop(&mut self) {
        if self.may_move {
            match self.stop() {
                Ok(()) => debug!("motors stopped on drop"),
                Err(e) => warn!(error = %e, "could not confirm that the motors stopped"),
            }
        }
    }
}

impl Robot for KheperaRobot {
    type Error = DriverError;

    fn proximity_raw(&mut self) -> Result<ProximityRaw, DriverError> {
        match self.command(&Command::ReadProximity)? {
            Reply::Proximity(values) => Ok(values),
            r => Err(Self::unexpected(&Command::ReadProximity, &r)),
        }
    }

    fn ambient_raw(&mut self) -> Result<ProximityRaw, DriverError> {
        match self.command(&Command::ReadAmbient)? {
            Reply::Ambient(values) => Ok(values),
            r => Err(Self::unexpected(&Command::ReadAmbient, &r)),
        }
    }

    fn set_speed_units(&mut self, left: i32, right: i32) -> Result<(), DriverError> {
        let m = self.config.max_speed;
        self.command(&Command::SetSpeed { left: left.clamp(-m, m), right: right.clamp(-m, m) }).map(|_| ())
    }

    fn max_speed(&self) -> i32 {
        self.config.max_speed
    }

    /// Wait for the end of the control period (the robot itself moves on its own; it cannot
    /// tell about contacts, so `hit` is always false).
    fn step(&mut self) -> Result<StepOutcome, DriverError> {
        self.ticker.wait(self.interrupt.as_ref()).map_err(|_| DriverError::Interrupted)?;
        Ok(StepOutcome::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_reply_suggests_half_again_its_delay_in_50_ms_steps() {
        let late = |ms| LateReply { command: "N".into(), after: Duration::from_millis(ms) };
        assert_eq!(late(250).suggested_margin(), Duration::from_millis(400));
        assert_eq!(late(396).suggested_margin(), Duration::from_millis(600));
        assert_eq!(late(1).suggested_margin(), Duration::from_millis(50));
        let text =
            late_message("tcp:127.0.0.1:4000", "N", Duration::from_millis(112), &late(250), Duration::from_millis(100));
        assert!(text.contains("too late") && text.contains("--reply-margin-ms 400"), "{text}");
    }

    #[test]
    fn tcp_messages_have_no_serial_hints() {
        for garbage in [0, 13] {
            let text = no_khepera("tcp:127.0.0.1:4000", 38400, garbage, true);
            assert!(!text.contains("baud") && !text.contains("jumper") && !text.contains("cable"), "{text}");
            let text = no_khepera("/dev/ttyS0", 38400, garbage, false);
            assert!(text.contains("38400 baud") && text.contains("jumpers"), "{text}");
        }
        let e = DriverError::Io { port: "tcp:h:1".into(), source: io::ErrorKind::BrokenPipe.into(), tcp: true };
        assert!(e.to_string().contains("server close the connection"), "{e}");
    }
}
