//! What can be wrong with a command line or a reply line.

use super::letter::CommandLetter;
use super::reply::Reply;

/// An invalid command: a value out of the reference's ranges, or a line the robot would reject.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// Nothing but line terminators: the robot ignores it (`\r\n` sent as two terminators).
    #[error("empty command line")]
    Empty,
    /// The first token is not one upper-case command letter.
    #[error("unknown command {line:?}")]
    UnknownCommand {
        /// The line, trimmed.
        line: String,
    },
    /// A known letter with too few or too many arguments.
    #[error("{letter} takes {expected} argument(s) ({}), got {found}", letter.argument_names().join(", "))]
    ArgumentCount {
        /// The command.
        letter: CommandLetter,
        /// How many it takes (`T`: an id and a turret command).
        expected: usize,
        /// How many the line has.
        found: usize,
    },
    /// An argument that is not a decimal integer.
    #[error("{field} of {letter} is not a decimal integer: {text:?}")]
    NotANumber {
        /// The command.
        letter: CommandLetter,
        /// The argument's name.
        field: &'static str,
        /// The argument as written.
        text: String,
    },
    /// An argument outside the range the reference gives (or its field's type allows).
    #[error("{field} of {letter} must be in {min}..={max}, got {value}")]
    OutOfRange {
        /// The command.
        letter: CommandLetter,
        /// The argument's name.
        field: &'static str,
        /// The value (saturated if it does not fit an `i64`).
        value: i64,
        /// Smallest allowed value.
        min: i64,
        /// Largest allowed value.
        max: i64,
    },
    /// A turret command that cannot be sent as part of a `T` line.
    #[error("turret command {command:?} is invalid: {reason}")]
    BadTurretCommand {
        /// The turret command.
        command: String,
        /// Why.
        reason: &'static str,
    },
    /// The line is longer than a framer accepts.
    #[error("command line is {len} bytes, more than the {max}-byte line limit")]
    TooLong {
        /// Length without the terminator.
        len: usize,
        /// The limit.
        max: usize,
    },
}

impl CommandError {
    /// What the (fake) robot answers to a line that fails to parse this way: nothing to an
    /// empty line, `Command not found` to an unknown command, and `z,Protocol error` to a
    /// known letter with bad arguments (the KiKS/uKOS convention, unverified on a real
    /// Khepera I/II BIOS).
    pub fn robot_reply(&self) -> Option<Reply> {
        match self {
            Self::Empty => None,
            Self::UnknownCommand { .. } => Some(Reply::CommandNotFound),
            _ => Some(Reply::Error(PROTOCOL_ERROR.to_string())),
        }
    }
}

/// The message of the `z,` line answering bad arguments (KiKS; uKOS adds a full stop).
pub const PROTOCOL_ERROR: &str = "Protocol error";

/// A line that is not a valid reply to the pending command.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// Nothing but blanks and terminators.
    #[error("empty reply line")]
    Empty,
    /// A reply, but to another command (a stale line from an earlier command, or a `T` reply
    /// for another turret or sub-command): the link is out of step, drain and retry.
    #[error("reply {found:?} does not answer {expected:?}: {line:?}")]
    Mismatch {
        /// The key the pending command's reply starts with, e.g. `n` or `t,1,h`.
        expected: String,
        /// The key found.
        found: String,
        /// The whole line (lossy UTF-8).
        line: String,
    },
    /// Not a reply at all: the reset banner, a half line, noise. Drain and retry.
    #[error("unsolicited line {line:?}")]
    Unsolicited {
        /// The whole line (lossy UTF-8).
        line: String,
    },
    /// The right key with too few or too many values (a garbled or truncated line).
    #[error("reply {key} carries {found} value(s), expected {expected}")]
    ValueCount {
        /// The reply letter.
        key: char,
        /// How many the command's reply has.
        expected: usize,
        /// How many the line has.
        found: usize,
    },
    /// A value that is not a decimal integer.
    #[error("value {index} of reply {key} is not a decimal integer: {text:?}")]
    NotANumber {
        /// The reply letter.
        key: char,
        /// 0-based position among the values (for `n` and `o`: the sensor index).
        index: usize,
        /// The value as written (lossy UTF-8).
        text: String,
    },
    /// A value out of range, e.g. a proximity reading of 1024.
    #[error("value {index} of reply {key} must be in {min}..={max}, got {value}")]
    OutOfRange {
        /// The reply letter.
        key: char,
        /// 0-based position among the values.
        index: usize,
        /// The value (saturated if it does not fit an `i64`).
        value: i64,
        /// Smallest allowed value.
        min: i64,
        /// Largest allowed value.
        max: i64,
    },
    /// A text value (version, turret reply) that is empty or not printable ASCII.
    #[error("text of reply {key} is invalid ({reason}): {text:?}")]
    BadText {
        /// The reply letter.
        key: char,
        /// The text (lossy UTF-8).
        text: String,
        /// Why.
        reason: &'static str,
    },
}

impl ProtocolError {
    /// Whether the line belongs to something else (a stale or foreign reply, the banner,
    /// noise) rather than being a damaged answer: the driver should drain until silence and
    /// retry. Damaged answers ([`ProtocolError::ValueCount`] etc.) can be retried directly.
    pub fn is_out_of_step(&self) -> bool {
        matches!(self, Self::Mismatch { .. } | Self::Unsolicited { .. })
    }
}
