//! The fake Khepera's BIOS: the command interpreter over a simulated robot.
//!
//! Pure apart from the clock it is handed: every answer is a function of the command line,
//! the state and (in real-time mode) the time. The servers in `server.rs` move bytes.
//!
//! The fake is the robot, not a controller: it takes wheel speeds up to the BIOS's
//! practical limit ([`MAX_SPEED_LIMIT`](crate::robot::MAX_SPEED_LIMIT), ±127 pulses per 10 ms, ≈ 1 m/s) as sent and
//! reports them with `E`. The 10-unit "full speed" of Yaks and KSim is a controller's
//! mapping (`drive --max-speed`), which the robot knows nothing of.

use std::time::{Duration, Instant};

use tracing::debug;

use crate::khepera::protocol::{Command, LedAction, MAX_BUS_ADDRESS, MAX_LED, MotionStatus, Reply, WheelStatus};
use crate::robot::{ProximityRaw, Robot, SPEED_UNIT_S, STEP_S};
use crate::sim::SimRobot;

/// The version the fake reports to `B`: a BIOS 5.0x example from the K-Team FAQ.
pub const FAKE_VERSION: (&str, &str) = ("5.02", "5.01");

/// The reset banner the BIOS prints at power-up (K-Team FAQ), two lines.
pub const RESET_BANNER: [&str; 2] = [
    "ROM of minirobot KHEPERA, Edoardo Franzi K-Team S.A. October 22, 1998 Rev. 5.01",
    "Serial Communication Protocol",
];

/// The answer to `T` with no turret fitted (KiKS's wording; unverified on a real BIOS).
pub const NO_TURRET: &str = "Turret order not supported";

/// A/D readings of the fake's channels 0..=5, 10 bits (invented: the base's channels at
/// mid-scale, the free General I/O channels at 0).
pub const ANALOG_VALUES: [u16; 6] = [512, 512, 512, 0, 0, 0];

/// The 10-ms slices in a step: a step at speed v adds `10 · v` pulses.
const SLICES_PER_STEP: f64 = STEP_S / SPEED_UNIT_S;

/// One step of the simulated world, the longest piece a real-time fake advances at once.
const STEP: Duration = Duration::from_millis(100);

/// What the fake needs from its robot beyond [`Robot`] in real-time mode: motion over any
/// span of time (the world moves continuously between commands, not in 100 ms jumps) and
/// readings taken at any moment (each with fresh noise, as a real sensor gives).
pub trait ContinuousRobot: Robot {
    /// Drive the wheels as set for `dt_s` seconds, at most a step ([`STEP_S`]), with the
    /// motion of a step.
    fn advance_s(&mut self, dt_s: f64) -> Result<(), Self::Error>;

    /// The proximity sensors read now, with fresh noise.
    fn read_proximity_raw(&mut self) -> Result<ProximityRaw, Self::Error>;

    /// What the wheels have turned since the start, encoder pulses (left, right): what the
    /// position counters count.
    fn wheel_travel_pulses(&self) -> (f64, f64);
}

impl ContinuousRobot for SimRobot<'_> {
    fn advance_s(&mut self, dt_s: f64) -> Result<(), Self::Error> {
        SimRobot::advance_s(self, dt_s);
        Ok(())
    }

    fn read_proximity_raw(&mut self) -> Result<ProximityRaw, Self::Error> {
        Ok(SimRobot::read_proximity_raw(self))
    }

    fn wheel_travel_pulses(&self) -> (f64, f64) {
        SimRobot::wheel_travel_pulses(self)
    }
}

/// When the simulated world moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// With the wall clock: before each command is answered, the world (pose, position
    /// counters) is advanced by the wall time elapsed since the previous command, in pieces
    /// of at most a step, the last one fractional; `N` reads the sensors then, with fresh
    /// noise on every read.
    RealTime,
    /// One 100 ms step at each `D` (a `D` that repeats the previous line exactly, with
    /// nothing in between, is a driver's retry after a lost reply, and does not step again).
    Lockstep,
}

/// How the wheels are driven.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Control {
    /// `D`: constant speeds.
    Speed,
    /// `C`: toward position targets, pulses, with the `J` profile's maximum speed.
    Position { left: f64, right: f64 },
    /// `P`: open loop; modelled as the speed a duty cycle gives (255 ≈ 127 units).
    Pwm,
}

/// A fake Khepera over a simulated robot (normally a [`SimRobot`]).
#[derive(Debug)]
pub struct FakeKhepera<R> {
    robot: R,
    clock: Clock,
    origin: Instant,
    /// Whole steps taken (lockstep mode).
    steps: u64,
    /// The wall time since `origin` the world has been advanced to (real-time mode).
    advanced: Duration,
    control: Control,
    /// Wheel speeds in effect, pulse units (clamped to ±[`MAX_SPEED_LIMIT`](crate::robot::MAX_SPEED_LIMIT)).
    speeds: (i32, i32),
    /// The position counters minus what the wheels have turned ([`ContinuousRobot::
    /// wheel_travel_pulses`]), pulses: `G` sets it. The counters follow the wheels, so they
    /// move when the world does, and only then (in a team, when another robot's `D` steps it).
    counter_offset: (f64, f64),
    speed_pid: [i32; 3],
    position_pid: [i32; 3],
    /// Max speed left, acc left, max speed right, acc right.
    profile: [i32; 4],
    leds: [bool; 2],
    bus: [u8; MAX_BUS_ADDRESS as usize + 1],
    /// The last line executed, to recognise a retried `D` in lockstep mode.
    last: Option<Command>,
    /// The proximity readings of the last `N` answered in real-time mode.
    last_read: Option<ProximityRaw>,
}

impl<R: ContinuousRobot> FakeKhepera<R> {
    /// A fake robot with the K-Team power-up defaults (speed mode, stopped, counters 0).
    pub fn new(robot: R, clock: Clock) -> Self {
        Self {
            robot,
            clock,
            origin: Instant::now(),
            steps: 0,
            advanced: Duration::ZERO,
            control: Control::Speed,
            speeds: (0, 0),
            counter_offset: (0.0, 0.0),
            speed_pid: [3800, 800, 100],
            position_pid: [3000, 20, 4000],
            profile: [20, 64, 20, 64],
            leds: [false; 2],
            bus: [0; MAX_BUS_ADDRESS as usize + 1],
            last: None,
            last_read: None,
        }
    }

    /// The robot underneath.
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// Steps the world has taken: in real-time mode, whole 100 ms of simulated time.
    pub fn steps(&self) -> u64 {
        match self.clock {
            Clock::Lockstep => self.steps,
            Clock::RealTime => (self.advanced.as_nanos() / STEP.as_nanos()) as u64,
        }
    }

    /// The proximity readings the host last got, raw, in real-time mode: each `N` reads the
    /// sensors afresh (the robot's own step reading is not updated between steps). `None`
    /// before the first `N`, and in lockstep mode, where `N` answers the step's reading.
    pub fn last_read(&self) -> Option<ProximityRaw> {
        self.last_read
    }

    /// The wheel speeds in effect, pulse units.
    pub fn speeds(&self) -> (i32, i32) {
        self.speeds
    }

    /// The clock mode.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// A host hung up: forget the last line (a new host's first `D` is not a retry).
    pub fn hang_up(&mut self) {
        self.last = None;
    }

    /// The answer to one command line received at `now` (without its terminator or with it);
    /// `None` for an empty line, which the BIOS ignores.
    pub fn answer(&mut self, line: &[u8], now: Instant) -> Result<Option<Reply>, R::Error> {
        if self.clock == Clock::RealTime {
            self.catch_up(now)?;
        }
        let command = match Command::parse(line) {
            Ok(c) => c,
            Err(e) => {
                if e.robot_reply().is_some() {
                    self.last = None;
                }
                return Ok(e.robot_reply());
            }
        };
        let retry = self.last.as_ref() == Some(&command);
        let reply = self.execute(&command, retry)?;
        self.last = Some(command);
        Ok(Some(reply))
    }

    /// In real-time mode, run the world up to `now` without answering anything (a team's
    /// server moves every robot, not only the one a command is for); in lockstep mode,
    /// nothing.
    pub fn catch_up_to(&mut self, now: Instant) -> Result<(), R::Error> {
        if self.clock == Clock::RealTime { self.catch_up(now) } else { Ok(()) }
    }

    /// Run the world up to `now` (real-time mode): pieces of a step, the last one
    /// fractional, so the pose and the counters are where the wall clock says.
    fn catch_up(&mut self, now: Instant) -> Result<(), R::Error> {
        let due = now.saturating_duration_since(self.origin);
        while self.advanced < due {
            let piece = (due - self.advanced).min(STEP);
            let dt_s = piece.as_secs_f64();
            self.drive_wheels(dt_s / SPEED_UNIT_S)?;
            self.robot.advance_s(dt_s)?;
            self.advanced += piece;
        }
        Ok(())
    }

    /// One 100 ms step (lockstep mode): drive the wheels as the control mode says.
    fn step_world(&mut self) -> Result<(), R::Error> {
        self.drive_wheels(SLICES_PER_STEP)?;
        self.robot.step()?;
        self.steps += 1;
        Ok(())
    }

    /// Set the wheels for the next `slices` 10-ms slices: in position mode, the speed that
    /// reaches the targets in that time, within the `J` profile's maximum.
    fn drive_wheels(&mut self, slices: f64) -> Result<(), R::Error> {
        let m = self.speed_limit();
        if let Control::Position { left, right } = self.control {
            let toward = |target: f64, at: f64, max: i32| {
                let max = i64::from(max.clamp(0, m));
                (((target - at) / slices).round() as i64).clamp(-max, max) as i32
            };
            let at = self.counters();
            self.speeds = (toward(left, at.0, self.profile[0]), toward(right, at.1, self.profile[2]));
        }
        self.robot.set_speed_units(self.speeds.0, self.speeds.1)
    }

    /// The position counters, pulses: what the wheels have turned since the last `G` (the
    /// encoders count the motors, gain and lag included; with ideal motors, the speeds in
    /// effect times the 10-ms slices), plus the value `G` set.
    fn counters(&self) -> (f64, f64) {
        let turned = self.robot.wheel_travel_pulses();
        (turned.0 + self.counter_offset.0, turned.1 + self.counter_offset.1)
    }

    /// The largest wheel speed the fake runs, pulse units: the BIOS's practical limit (or
    /// the robot underneath's, if lower; [`super::simulated`] makes it 127).
    fn speed_limit(&self) -> i32 {
        crate::robot::MAX_SPEED_LIMIT.min(self.robot.max_speed())
    }

    /// `D` (and `P`): speeds as sent, up to the limit. What a real BIOS does beyond ±127 is
    /// undocumented (hosts clamp); the fake acknowledges and saturates, so `E` then says
    /// what it drives.
    fn set_speeds(&mut self, left: i32, right: i32) -> Result<(), R::Error> {
        let m = self.speed_limit();
        let speeds = (left.clamp(-m, m), right.clamp(-m, m));
        if speeds != (left, right) {
            debug!(left, right, limit = m, "speeds beyond the limit saturated");
        }
        self.speeds = speeds;
        self.robot.set_speed_units(self.speeds.0, self.speeds.1)
    }

    /// Counters as the robot prints them: 32-bit, wrapping.
    fn counter(value: f64) -> i32 {
        (value.round() as i64) as i32
    }

    fn wheel_status(target: Option<f64>, at: f64) -> WheelStatus {
        match target {
            Some(t) => WheelStatus {
                target_flag: i32::from((t - at).abs() < 0.5),
                mode_flag: 1,
                error: (t - at).round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32,
            },
            // In speed mode the (perfect) controller has no error; the target flag is 0.
            None => WheelStatus { target_flag: 0, mode_flag: 0, error: 0 },
        }
    }

    fn execute(&mut self, command: &Command, retry: bool) -> Result<Reply, R::Error> {
        let ack = Reply::Ack(command.letter());
        Ok(match *command {
            Command::SetSpeedPid { kp, ki, kd } => {
                self.speed_pid = [kp, ki, kd];
                ack
            }
            Command::ReadVersion => {
                Reply::Version { bios: FAKE_VERSION.0.to_string(), protocol: FAKE_VERSION.1.to_string() }
            }
            Command::SetPositionTarget { left, right } => {
                self.control = Control::Position { left: f64::from(left), right: f64::from(right) };
                ack
            }
            Command::SetSpeed { left, right } => {
                self.control = Control::Speed;
                self.set_speeds(left, right)?;
                if self.clock == Clock::Lockstep && !retry {
                    self.step_world()?;
                }
                ack
            }
            Command::ReadSpeed => Reply::Speed { left: self.speeds.0, right: self.speeds.1 },
            Command::SetPositionPid { kp, ki, kd } => {
                self.position_pid = [kp, ki, kd];
                ack
            }
            Command::SetPositionCounters { left, right } => {
                let turned = self.robot.wheel_travel_pulses();
                self.counter_offset = (f64::from(left) - turned.0, f64::from(right) - turned.1);
                ack
            }
            Command::ReadPosition => {
                let at = self.counters();
                Reply::Position { left: Self::counter(at.0), right: Self::counter(at.1) }
            }
            Command::ReadAnalog { channel } => Reply::Analog(ANALOG_VALUES[usize::from(channel.min(5))]),
            Command::SetProfile { max_speed_left, acceleration_left, max_speed_right, acceleration_right } => {
                self.profile = [max_speed_left, acceleration_left, max_speed_right, acceleration_right];
                ack
            }
            Command::ReadStatus => {
                let (tl, tr) = match self.control {
                    Control::Position { left, right } => (Some(left), Some(right)),
                    _ => (None, None),
                };
                let at = self.counters();
                Reply::Status(MotionStatus { left: Self::wheel_status(tl, at.0), right: Self::wheel_status(tr, at.1) })
            }
            Command::SetLed { led, action } => {
                let slot = &mut self.leds[usize::from(led.min(MAX_LED))];
                *slot = match action {
                    LedAction::Off => false,
                    LedAction::On => true,
                    LedAction::Toggle => !*slot,
                };
                ack
            }
            Command::ReadProximity => Reply::Proximity(match self.clock {
                // Lockstep: the step's reading, as `run` sees it.
                Clock::Lockstep => self.robot.proximity_raw()?,
                Clock::RealTime => {
                    let read = self.robot.read_proximity_raw()?;
                    self.last_read = Some(read);
                    read
                }
            }),
            Command::ReadAmbient => Reply::Ambient(self.robot.ambient_raw()?),
            Command::SetPwm { left, right } => {
                self.control = Control::Pwm;
                let units = |pwm: i16| (f64::from(pwm) * 127.0 / 255.0).round() as i32;
                self.set_speeds(units(left), units(right))?;
                ack
            }
            Command::ReadByte { address } => Reply::Byte(self.bus[usize::from(address.min(MAX_BUS_ADDRESS))]),
            Command::WriteByte { data, address } => {
                self.bus[usize::from(address.min(MAX_BUS_ADDRESS))] = data;
                ack
            }
            Command::Turret { .. } => Reply::Error(NO_TURRET.to_string()),
        })
    }

    /// The LEDs (0, 1): on or off.
    pub fn leds(&self) -> [bool; 2] {
        self.leds
    }

    /// The speed PID, position PID and profile last set.
    pub fn settings(&self) -> ([i32; 3], [i32; 3], [i32; 4]) {
        (self.speed_pid, self.position_pid, self.profile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::sensor::GeometricIr;
    use crate::sim::{SimConfig, StartChoice};

    /// A fake in an empty 1 m arena, facing +x from its centre, without motor noise, built
    /// with a controller's full speed of 10 (which the fake must not take for its limit).
    fn fake(clock: Clock, seed: u64) -> FakeKhepera<SimRobot<'static>> {
        let text = "arena 1000 1000\nstart 500 500 0\n";
        let world = crate::world::parse_bytes("t", text.as_bytes()).expect("world").0;
        let config = SimConfig { max_speed: 10, ..SimConfig::default() };
        super::super::simulated(world, Box::new(GeometricIr::default()), config, StartChoice::Index(0), seed, clock)
            .expect("start")
    }

    /// The reply to `line` at `at_ms` after the fake was made, as text.
    fn at(f: &mut FakeKhepera<SimRobot<'static>>, line: &str, at_ms: u64) -> String {
        let now = f.origin + Duration::from_millis(at_ms);
        let Ok(reply) = f.answer(line.as_bytes(), now);
        String::from_utf8_lossy(&reply.expect("a reply").encode()).trim_end().to_string()
    }

    #[test]
    fn speeds_up_to_the_real_limit_are_taken_as_sent() {
        for clock in [Clock::RealTime, Clock::Lockstep] {
            let mut f = fake(clock, 1);
            assert_eq!(at(&mut f, "D,12,-12", 0), "d");
            assert_eq!(at(&mut f, "E", 0), "e,12,-12");
            assert_eq!(at(&mut f, "D,-127,127", 0), "d");
            assert_eq!(at(&mut f, "E", 0), "e,-127,127");
            // Beyond: acknowledged and saturated (undocumented on the BIOS; hosts clamp).
            assert_eq!(at(&mut f, "D,128,-2147483648", 0), "d");
            assert_eq!(at(&mut f, "E", 0), "e,127,-127");
            // PWM 255 is about 127 units, no longer cut to a controller's 10.
            assert_eq!(at(&mut f, "P,255,-128", 0), "p");
            assert_eq!(at(&mut f, "E", 0), "e,127,-64");
        }
    }

    #[test]
    fn real_time_counters_and_pose_follow_the_clock_between_steps() {
        let mut f = fake(Clock::RealTime, 1);
        assert_eq!(at(&mut f, "G,0,0", 20), "g");
        assert_eq!(at(&mut f, "D,5,5", 20), "d");
        // 5 pulses per 10 ms: 37 ms later, 18.5 pulses (printed rounded), not a 100 ms jump.
        assert_eq!(at(&mut f, "H", 57), "h,19,19");
        let x0 = f.robot().pose().x_mm;
        assert_eq!(at(&mut f, "H", 520), "h,250,250");
        // The pose moved with the counters: 500 ms at 5 units is 250 pulses of 1/12 mm.
        let moved_mm = f.robot().pose().x_mm - 500.0;
        assert!((moved_mm - 250.0 / 12.0).abs() < 1e-9, "{moved_mm}");
        assert!(f.robot().pose().x_mm > x0);
        // G resets the counters mid-motion; they go on from there.
        assert_eq!(at(&mut f, "G,1000,-1000", 520), "g");
        assert_eq!(at(&mut f, "D,-3,3", 520), "d");
        assert_eq!(at(&mut f, "H", 1_234), "h,786,-786");
        assert_eq!(f.steps(), 12, "whole 100 ms of simulated time");
    }

    #[test]
    fn pieces_of_a_step_drive_the_arc_of_the_step() {
        let (mut pieces, mut whole) = (fake(Clock::RealTime, 3), fake(Clock::Lockstep, 3));
        at(&mut pieces, "D,7,-2", 0);
        for ms in [13, 40, 41, 77, 100] {
            at(&mut pieces, "E", ms);
        }
        at(&mut whole, "D,7,-2", 0);
        let (p, w) = (pieces.robot().pose(), whole.robot().pose());
        assert!((p.x_mm - w.x_mm).abs() < 1e-9 && (p.y_mm - w.y_mm).abs() < 1e-9, "{p:?} {w:?}");
        assert!((p.heading_rad - w.heading_rad).abs() < 1e-12);
        assert_eq!(at(&mut pieces, "H", 100), at(&mut whole, "H", 100));
    }

    #[test]
    fn real_time_reads_draw_fresh_noise_and_a_seed_repeats_them() {
        let reads = |f: &mut FakeKhepera<SimRobot<'static>>, times: &[u64]| -> Vec<String> {
            times.iter().map(|&ms| at(f, "N", ms)).collect()
        };
        let mut a = fake(Clock::RealTime, 9);
        let first = reads(&mut a, &[5, 5, 5, 6, 250]);
        for pair in first.windows(2) {
            assert_ne!(pair[0], pair[1], "two reads, the same noise: {first:?}");
        }
        // The same seed and the same reads (at other times: the robot stands still) give
        // the same readings; another seed others.
        assert_eq!(reads(&mut fake(Clock::RealTime, 9), &[1, 70, 71, 300, 301]), first);
        assert_ne!(reads(&mut fake(Clock::RealTime, 10), &[5, 5, 5, 6, 250]), first);
        // Lockstep: the step's reading, the same until the next D.
        let mut l = fake(Clock::Lockstep, 9);
        assert_eq!(at(&mut l, "N", 0), at(&mut l, "N", 500));
    }
}
