//! Replies, robot to host: typed values and their encoding (the fake robot's side).
//! Decoding and validation against the pending command are in `decode`.

use std::fmt;

use super::letter::CommandLetter;
use crate::robot::ProximityRaw;

/// Largest value of a 10-bit reading: proximity, ambient light, A/D (0–4.096 V).
pub const MAX_READING: u16 = 1023;

/// The text of the robot's answer to an unknown command.
pub const COMMAND_NOT_FOUND: &str = "Command not found";

/// One wheel's part of the `K` status line, values as the robot sends them.
///
/// The flags are kept as raw integers: only 0 and 1 have been seen, and the meaning of the
/// mode flag is ambiguous in the sources (see [`WheelStatus::mode_flag`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct WheelStatus {
    /// 1 when the position target is reached.
    pub target_flag: i32,
    /// Control mode. kMatlab's `kStatus` labels 1 "SPEED", but its own sample session and
    /// KiKS show 1 after `C` and 0 after `D`: most likely 1 = position mode, 0 = speed mode
    /// (unverified on a real robot).
    pub mode_flag: i32,
    /// Current error: speed error in speed mode, position error in position mode (usable
    /// for stall detection).
    pub error: i32,
}

impl WheelStatus {
    /// Whether the target flag is set.
    pub fn target_reached(&self) -> bool {
        self.target_flag == 1
    }
}

/// The `K` status line: `k,Tl,Ml,El,Tr,Mr,Er`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct MotionStatus {
    /// The left wheel (first three values).
    pub left: WheelStatus,
    /// The right wheel (last three values).
    pub right: WheelStatus,
}

/// One reply line. Two-wheel values are left first.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Reply {
    /// The bare lower-case letter acknowledging a setter (`a c d f g j l p w`).
    Ack(CommandLetter),
    /// `b,<bios>,<protocol>`, e.g. `b,5.02,5.01`. Kept as text: the exact Khepera II numbers
    /// are not established and `5.02` is not the same string as `5.2`.
    Version {
        /// BIOS version, e.g. `5.02`.
        bios: String,
        /// Protocol version, e.g. `5.01`.
        protocol: String,
    },
    /// `e,spdL,spdR`: measured speeds, pulses per 10 ms.
    Speed {
        /// Left speed.
        left: i32,
        /// Right speed.
        right: i32,
    },
    /// `h,posL,posR`: position counters, pulses (the robot's counters wrap at 32 bits).
    Position {
        /// Left counter.
        left: i32,
        /// Right counter.
        right: i32,
    },
    /// `i,value`: an A/D reading, 0..=1023 for 0–4.096 V.
    Analog(u16),
    /// `k,...`: the motion controller's status.
    Status(MotionStatus),
    /// `n,v0,...,v7`: proximity, 0..=1023, higher = closer, Khepera sensor order.
    Proximity(ProximityRaw),
    /// `o,v0,...,v7`: ambient light, 0..=1023, lower = brighter.
    Ambient(ProximityRaw),
    /// `r,byte`: a byte read on the extension bus.
    Byte(u8),
    /// `t,id,<turret reply>`; the turret reply starts with the turret command's letter in
    /// lower case, e.g. `t,1,h,128` has id 1 and reply `h,128`.
    Turret {
        /// Turret id.
        id: u8,
        /// The turret's reply, e.g. `h,128`.
        reply: String,
    },
    /// `Command not found`: the robot did not know the command.
    CommandNotFound,
    /// `z,<message>`: the robot rejected the command, e.g. `z,Protocol error` (the message
    /// without `z,`; empty for a bare `z`).
    Error(String),
}

impl Reply {
    /// The bytes the robot sends: the line, then CR LF.
    ///
    /// Not validated, on purpose: a fault-injecting fake robot can send out-of-range values
    /// or broken text, and the driver's decoder must catch them.
    pub fn encode(&self) -> Vec<u8> {
        let mut bytes = self.to_string().into_bytes();
        bytes.extend_from_slice(b"\r\n");
        bytes
    }

    /// Whether this is the robot refusing the command (`Command not found`, `z,...`).
    pub fn is_error(&self) -> bool {
        matches!(self, Self::CommandNotFound | Self::Error(_))
    }
}

fn write_values(f: &mut fmt::Formatter<'_>, key: char, values: &[i64]) -> fmt::Result {
    write!(f, "{key}")?;
    values.iter().try_for_each(|v| write!(f, ",{v}"))
}

/// The line without its terminator.
impl fmt::Display for Reply {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let readings = |r: &ProximityRaw| r.map(i64::from);
        match self {
            Self::Ack(letter) => write!(f, "{}", letter.reply_char()),
            Self::Version { bios, protocol } => write!(f, "b,{bios},{protocol}"),
            Self::Speed { left, right } => write_values(f, 'e', &[(*left).into(), (*right).into()]),
            Self::Position { left, right } => write_values(f, 'h', &[(*left).into(), (*right).into()]),
            Self::Analog(value) => write_values(f, 'i', &[(*value).into()]),
            Self::Status(MotionStatus { left: l, right: r }) => write_values(
                f,
                'k',
                &[l.target_flag, l.mode_flag, l.error, r.target_flag, r.mode_flag, r.error].map(i64::from),
            ),
            Self::Proximity(values) => write_values(f, 'n', &readings(values)),
            Self::Ambient(values) => write_values(f, 'o', &readings(values)),
            Self::Byte(value) => write_values(f, 'r', &[(*value).into()]),
            Self::Turret { id, reply } => write!(f, "t,{id},{reply}"),
            Self::CommandNotFound => f.write_str(COMMAND_NOT_FOUND),
            Self::Error(message) if message.is_empty() => f.write_str("z"),
            Self::Error(message) => write!(f, "z,{message}"),
        }
    }
}
