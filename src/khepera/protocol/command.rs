//! Commands, host to robot: typed values, their encoding, and the parser the fake robot uses.

use std::fmt;

use super::error::CommandError;
use super::framer::MAX_LINE_BYTES;
use super::letter::CommandLetter;
use super::text::{IntError, fields, lossy, parse_int, split_key, strip_terminators, trim};

/// Largest LED number (`L`): the Khepera has LEDs 0 and 1.
pub const MAX_LED: u8 = 1;
/// Largest A/D channel (`I`): 0–2 are used by the base, 3–5 are free on the General I/O turret.
pub const MAX_ANALOG_CHANNEL: u8 = 5;
/// Largest turret id (`T`): 0–23 K-Team, 24–31 user turrets.
pub const MAX_TURRET_ID: u8 = 31;
/// Largest relative address on the extension bus (`R`, `W`).
pub const MAX_BUS_ADDRESS: u8 = 63;
/// Largest PWM duty cycle magnitude (`P`), open loop.
pub const MAX_PWM: i16 = 255;

/// What `L` does to an LED.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LedAction {
    /// Switch off (0).
    Off,
    /// Switch on (1).
    On,
    /// Toggle (2). Not idempotent: a driver must not retry it blindly.
    Toggle,
}

impl LedAction {
    /// The number sent on the wire.
    pub fn code(self) -> u8 {
        match self {
            Self::Off => 0,
            Self::On => 1,
            Self::Toggle => 2,
        }
    }

    /// The action with this wire number.
    pub fn from_code(code: i64) -> Option<Self> {
        match code {
            0 => Some(Self::Off),
            1 => Some(Self::On),
            2 => Some(Self::Toggle),
            _ => None,
        }
    }
}

/// One command of the Khepera I/II BIOS. Two-wheel values are always left first.
///
/// Speeds are in pulses per 10 ms (1 unit ≈ 8 mm/s), positions in encoder pulses (1/12 mm).
/// Fields are public, so ranges the reference gives are checked by [`Command::validate`],
/// which [`Command::encode`] and [`Command::parse`] both apply.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Command {
    /// `A,Kp,Ki,Kd` → `a`: configure the speed PID (K-Team default 3800, 800, 100).
    SetSpeedPid {
        /// Proportional gain.
        kp: i32,
        /// Integral gain.
        ki: i32,
        /// Derivative gain.
        kd: i32,
    },
    /// `B` → `b,<bios>,<protocol>`: read the software version.
    ReadVersion,
    /// `C,posL,posR` → `c`: absolute targets in pulses for the position controller (J profile);
    /// switches to position mode.
    SetPositionTarget {
        /// Left target, pulses.
        left: i32,
        /// Right target, pulses.
        right: i32,
    },
    /// `D,spdL,spdR` → `d`: wheel speeds, pulses per 10 ms; switches to speed mode. Not
    /// clamped here (see [`crate::robot::MAX_SPEED_LIMIT`]): clamping is the driver's decision
    /// (it may want ±10 for KSim compatibility), and the fake robot must be able to see what a
    /// driver really sent.
    SetSpeed {
        /// Left speed, pulses per 10 ms.
        left: i32,
        /// Right speed, pulses per 10 ms.
        right: i32,
    },
    /// `E` → `e,spdL,spdR`: measured wheel speeds (noisy).
    ReadSpeed,
    /// `F,Kp,Ki,Kd` → `f`: configure the position PID (K-Team default 3000, 20, 4000).
    SetPositionPid {
        /// Proportional gain.
        kp: i32,
        /// Integral gain.
        ki: i32,
        /// Derivative gain.
        kd: i32,
    },
    /// `G,posL,posR` → `g`: set the position counters (`G,0,0` resets odometry).
    SetPositionCounters {
        /// Left counter, pulses.
        left: i32,
        /// Right counter, pulses.
        right: i32,
    },
    /// `H` → `h,posL,posR`: read the position counters.
    ReadPosition,
    /// `I,ch` → `i,value`: read an A/D channel (0..=[`MAX_ANALOG_CHANNEL`]).
    ReadAnalog {
        /// Channel, 0..=5.
        channel: u8,
    },
    /// `J,maxSpdL,accL,maxSpdR,accR` → `j`: the position controller's speed profile
    /// (K-Team default max speed 20, acceleration 64). Note the order: left pair, right pair.
    SetProfile {
        /// Left maximum speed, pulses per 10 ms.
        max_speed_left: i32,
        /// Left acceleration, about 1/256 pulse per 10 ms per 10 ms.
        acceleration_left: i32,
        /// Right maximum speed, pulses per 10 ms.
        max_speed_right: i32,
        /// Right acceleration, about 1/256 pulse per 10 ms per 10 ms.
        acceleration_right: i32,
    },
    /// `K` → `k,Tl,Ml,El,Tr,Mr,Er`: motion controller status.
    ReadStatus,
    /// `L,led,action` → `l`: change an LED (0..=[`MAX_LED`]).
    SetLed {
        /// LED number, 0 or 1.
        led: u8,
        /// Off, on or toggle.
        action: LedAction,
    },
    /// `N` → `n,v0,...,v7`: the 8 proximity sensors, 0..=1023, higher = closer.
    ReadProximity,
    /// `O` → `o,v0,...,v7`: the 8 ambient-light sensors, 0..=1023, lower = brighter.
    ReadAmbient,
    /// `P,pwmL,pwmR` → `p`: open-loop duty cycle, ±[`MAX_PWM`], bypasses the speed controller.
    SetPwm {
        /// Left duty cycle.
        left: i16,
        /// Right duty cycle.
        right: i16,
    },
    /// `R,addr` → `r,byte`: read a byte on the extension bus (0..=[`MAX_BUS_ADDRESS`]).
    ReadByte {
        /// Relative address, 0..=63 (32 = General I/O).
        address: u8,
    },
    /// `T,id,<turret command>` → `t,id,<turret reply>`: pass a command to a turret
    /// (0..=[`MAX_TURRET_ID`]; 1 gripper, 2 K213 camera, 4 radio). The turret command is the
    /// turret's own line, e.g. `H,1`: an upper-case letter, then printable ASCII without blanks.
    Turret {
        /// Turret id, 0..=31.
        id: u8,
        /// The turret's command, e.g. `H,1`.
        command: String,
    },
    /// `W,data,addr` → `w`: write a byte on the extension bus. Data comes first (kMatlab,
    /// RoadNarrows and uKOS agree).
    WriteByte {
        /// The byte written.
        data: u8,
        /// Relative address, 0..=63.
        address: u8,
    },
}

impl Command {
    /// The command's letter.
    pub fn letter(&self) -> CommandLetter {
        match self {
            Self::SetSpeedPid { .. } => CommandLetter::A,
            Self::ReadVersion => CommandLetter::B,
            Self::SetPositionTarget { .. } => CommandLetter::C,
            Self::SetSpeed { .. } => CommandLetter::D,
            Self::ReadSpeed => CommandLetter::E,
            Self::SetPositionPid { .. } => CommandLetter::F,
            Self::SetPositionCounters { .. } => CommandLetter::G,
            Self::ReadPosition => CommandLetter::H,
            Self::ReadAnalog { .. } => CommandLetter::I,
            Self::SetProfile { .. } => CommandLetter::J,
            Self::ReadStatus => CommandLetter::K,
            Self::SetLed { .. } => CommandLetter::L,
            Self::ReadProximity => CommandLetter::N,
            Self::ReadAmbient => CommandLetter::O,
            Self::SetPwm { .. } => CommandLetter::P,
            Self::ReadByte { .. } => CommandLetter::R,
            Self::Turret { .. } => CommandLetter::T,
            Self::WriteByte { .. } => CommandLetter::W,
        }
    }

    /// Check the ranges the reference gives, the turret command's syntax, and that the line
    /// fits in [`MAX_LINE_BYTES`] (a longer line would be discarded by the robot-side framer).
    pub fn validate(&self) -> Result<(), CommandError> {
        let letter = self.letter();
        let range = |field: &'static str, value: i64, min: i64, max: i64| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(CommandError::OutOfRange { letter, field, value, min, max })
            }
        };
        match self {
            Self::ReadAnalog { channel } => range("channel", (*channel).into(), 0, MAX_ANALOG_CHANNEL.into())?,
            Self::SetLed { led, .. } => range("led", (*led).into(), 0, MAX_LED.into())?,
            Self::SetPwm { left, right } => {
                range("left", (*left).into(), (-MAX_PWM).into(), MAX_PWM.into())?;
                range("right", (*right).into(), (-MAX_PWM).into(), MAX_PWM.into())?;
            }
            Self::ReadByte { address } | Self::WriteByte { address, .. } => {
                range("address", (*address).into(), 0, MAX_BUS_ADDRESS.into())?;
            }
            Self::Turret { id, command } => {
                range("id", (*id).into(), 0, MAX_TURRET_ID.into())?;
                check_turret_command(command)?;
            }
            _ => {}
        }
        // The line without its terminator must fit the framer.
        let len = self.to_string().len();
        if len > MAX_LINE_BYTES {
            return Err(CommandError::TooLong { len, max: MAX_LINE_BYTES });
        }
        Ok(())
    }

    /// The bytes to send: the letter, `,`-separated decimal arguments, exactly one `\n`
    /// (a `\r\n` pair may count as two commands on the robot).
    pub fn encode(&self) -> Result<Vec<u8>, CommandError> {
        self.validate()?;
        let mut bytes = self.to_string().into_bytes();
        bytes.push(b'\n');
        Ok(bytes)
    }

    /// Parse one line as the robot would (used by the fake robot).
    ///
    /// Accepted: trailing CR/LF (any mix), blanks around the whole line, an upper-case letter
    /// of [`CommandLetter`] as the first `,`-separated token, then exactly the command's
    /// arguments as decimal integers (`[+-]?[0-9]+`, no blanks inside). The error tells the
    /// robot's answer apart ([`CommandError::robot_reply`]): an empty line gets none, a first
    /// token that is not one upper-case command letter (`X`, `n`, `list`, a blank line) gets
    /// `Command not found`, and anything wrong after a known letter gets `z,Protocol error`.
    pub fn parse(line: &[u8]) -> Result<Command, CommandError> {
        let line = strip_terminators(line);
        if line.is_empty() {
            return Err(CommandError::Empty);
        }
        let line = trim(line);
        let (key, rest) = split_key(line);
        let letter = match key {
            [byte] => CommandLetter::from_command_byte(*byte),
            _ => None,
        }
        .ok_or_else(|| CommandError::UnknownCommand { line: lossy(line) })?;
        let command = if letter == CommandLetter::T { parse_turret(rest)? } else { parse_fixed(letter, rest)? };
        command.validate()?;
        Ok(command)
    }

    /// Whether the robot acknowledges this command with its bare lower-case letter.
    pub fn is_setter(&self) -> bool {
        self.letter().is_setter()
    }
}

/// A turret command: an upper-case letter (its reply repeats it in lower case), then
/// printable ASCII without blanks.
fn check_turret_command(command: &str) -> Result<(), CommandError> {
    let bad = |reason| Err(CommandError::BadTurretCommand { command: command.to_string(), reason });
    match command.as_bytes() {
        [] => bad("it is empty"),
        [first, ..] if !first.is_ascii_uppercase() => bad("it must start with an upper-case letter"),
        bytes if !bytes.iter().all(u8::is_ascii_graphic) => bad("it must be printable ASCII without blanks"),
        _ => Ok(()),
    }
}

/// `T,id,<turret command>`: the turret command is everything after the second comma.
fn parse_turret(rest: Option<&[u8]>) -> Result<Command, CommandError> {
    let letter = CommandLetter::T;
    let count = |found| CommandError::ArgumentCount { letter, expected: 2, found };
    let rest = rest.ok_or(count(0))?;
    let (id, command) = split_key(rest);
    let command = command.ok_or(count(1))?;
    let id = int_argument(letter, "id", id)?;
    let id = u8::try_from(id).ok().filter(|id| *id <= MAX_TURRET_ID).ok_or(CommandError::OutOfRange {
        letter,
        field: "id",
        value: id,
        min: 0,
        max: MAX_TURRET_ID.into(),
    })?;
    let command = String::from_utf8(command.to_vec())
        .map_err(|_| CommandError::BadTurretCommand { command: lossy(command), reason: "it is not ASCII" })?;
    Ok(Command::Turret { id, command })
}

/// Every command but `T`: a fixed number of integer arguments.
fn parse_fixed(letter: CommandLetter, rest: Option<&[u8]>) -> Result<Command, CommandError> {
    let names = letter.argument_names();
    let fields = fields(rest);
    if fields.len() != names.len() {
        return Err(CommandError::ArgumentCount { letter, expected: names.len(), found: fields.len() });
    }
    let mut values = [0i64; 4];
    for (i, (name, field)) in names.iter().zip(&fields).enumerate() {
        values[i] = int_argument(letter, name, field)?;
    }
    let arg = Args { letter, names, values };
    Ok(match letter {
        CommandLetter::A => Command::SetSpeedPid { kp: arg.get(0)?, ki: arg.get(1)?, kd: arg.get(2)? },
        CommandLetter::B => Command::ReadVersion,
        CommandLetter::C => Command::SetPositionTarget { left: arg.get(0)?, right: arg.get(1)? },
        CommandLetter::D => Command::SetSpeed { left: arg.get(0)?, right: arg.get(1)? },
        CommandLetter::E => Command::ReadSpeed,
        CommandLetter::F => Command::SetPositionPid { kp: arg.get(0)?, ki: arg.get(1)?, kd: arg.get(2)? },
        CommandLetter::G => Command::SetPositionCounters { left: arg.get(0)?, right: arg.get(1)? },
        CommandLetter::H => Command::ReadPosition,
        CommandLetter::I => Command::ReadAnalog { channel: arg.get(0)? },
        CommandLetter::J => Command::SetProfile {
            max_speed_left: arg.get(0)?,
            acceleration_left: arg.get(1)?,
            max_speed_right: arg.get(2)?,
            acceleration_right: arg.get(3)?,
        },
        CommandLetter::K => Command::ReadStatus,
        CommandLetter::L => {
            let action = LedAction::from_code(values[1]).ok_or(CommandError::OutOfRange {
                letter,
                field: "action",
                value: values[1],
                min: 0,
                max: 2,
            })?;
            Command::SetLed { led: arg.get(0)?, action }
        }
        CommandLetter::N => Command::ReadProximity,
        CommandLetter::O => Command::ReadAmbient,
        CommandLetter::P => Command::SetPwm { left: arg.get(0)?, right: arg.get(1)? },
        CommandLetter::R => Command::ReadByte { address: arg.get(0)? },
        CommandLetter::T => return parse_turret(rest),
        CommandLetter::W => Command::WriteByte { data: arg.get(0)?, address: arg.get(1)? },
    })
}

/// Parsed integer arguments, converted to each field's type on demand.
struct Args {
    letter: CommandLetter,
    names: &'static [&'static str],
    values: [i64; 4],
}

impl Args {
    /// Argument `i` as `T`, or out of range for `T` (narrower ranges are [`Command::validate`]'s).
    fn get<T: TryFrom<i64> + Bounded>(&self, i: usize) -> Result<T, CommandError> {
        let value = self.values[i];
        T::try_from(value).map_err(|_| CommandError::OutOfRange {
            letter: self.letter,
            field: self.names.get(i).copied().unwrap_or("argument"),
            value,
            min: T::MIN,
            max: T::MAX,
        })
    }
}

/// The range of an argument's type, for messages.
trait Bounded {
    const MIN: i64;
    const MAX: i64;
}

impl Bounded for i32 {
    const MIN: i64 = i32::MIN as i64;
    const MAX: i64 = i32::MAX as i64;
}

impl Bounded for i16 {
    const MIN: i64 = i16::MIN as i64;
    const MAX: i64 = i16::MAX as i64;
}

impl Bounded for u8 {
    const MIN: i64 = 0;
    const MAX: i64 = u8::MAX as i64;
}

/// One decimal integer argument.
fn int_argument(letter: CommandLetter, field: &'static str, text: &[u8]) -> Result<i64, CommandError> {
    parse_int(text).map_err(|e| match e {
        IntError::NotANumber => CommandError::NotANumber { letter, field, text: lossy(text) },
        IntError::Overflow(value) => CommandError::OutOfRange { letter, field, value, min: i64::MIN, max: i64::MAX },
    })
}

/// The line without its terminator; not validated (so logs can show an invalid command).
impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::SetSpeedPid { kp, ki, kd } => write!(f, "A,{kp},{ki},{kd}"),
            Self::ReadVersion => f.write_str("B"),
            Self::SetPositionTarget { left, right } => write!(f, "C,{left},{right}"),
            Self::SetSpeed { left, right } => write!(f, "D,{left},{right}"),
            Self::ReadSpeed => f.write_str("E"),
            Self::SetPositionPid { kp, ki, kd } => write!(f, "F,{kp},{ki},{kd}"),
            Self::SetPositionCounters { left, right } => write!(f, "G,{left},{right}"),
            Self::ReadPosition => f.write_str("H"),
            Self::ReadAnalog { channel } => write!(f, "I,{channel}"),
            Self::SetProfile { max_speed_left, acceleration_left, max_speed_right, acceleration_right } => {
                write!(f, "J,{max_speed_left},{acceleration_left},{max_speed_right},{acceleration_right}")
            }
            Self::ReadStatus => f.write_str("K"),
            Self::SetLed { led, action } => write!(f, "L,{led},{}", action.code()),
            Self::ReadProximity => f.write_str("N"),
            Self::ReadAmbient => f.write_str("O"),
            Self::SetPwm { left, right } => write!(f, "P,{left},{right}"),
            Self::ReadByte { address } => write!(f, "R,{address}"),
            Self::Turret { id, command } => write!(f, "T,{id},{command}"),
            Self::WriteByte { data, address } => write!(f, "W,{data},{address}"),
        }
    }
}
