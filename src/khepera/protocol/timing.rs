//! Time on the wire, and reply timeouts derived from it.
//!
//! A character is 1 start bit + 8 data bits + the stop bits, so 11 bit times at 8N2 (the
//! K-Team setting) and 10 at 8N1 (what many clients use). Firmware latency is unknown and
//! is left to the caller's margin.

use std::time::Duration;

use super::command::Command;
use super::framer::MAX_LINE_BYTES;
use super::letter::CommandLetter;

/// Baud rates of the Khepera I (9600, 19200, 38400) and II (also 57600, 115200).
pub const BAUD_RATES: [u32; 5] = [9600, 19200, 38400, 57600, 115200];

/// Stop bits per character.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum StopBits {
    /// 8N1: 10 bit times per byte.
    One,
    /// 8N2, the K-Team setting: 11 bit times per byte.
    #[default]
    Two,
}

impl StopBits {
    /// Bit times per byte: start bit, 8 data bits, stop bits.
    pub fn bits_per_byte(self) -> u32 {
        match self {
            Self::One => 10,
            Self::Two => 11,
        }
    }
}

/// How long `bytes` take on the wire at `baud` (rounded up to the nanosecond).
/// A baud rate of 0 never sends anything: [`Duration::MAX`].
pub fn wire_time(bytes: usize, baud: u32, stop_bits: StopBits) -> Duration {
    if baud == 0 {
        return Duration::MAX;
    }
    let bits = bytes as u128 * u128::from(stop_bits.bits_per_byte());
    let nanos = (bits * 1_000_000_000).div_ceil(u128::from(baud));
    let secs = u64::try_from(nanos / 1_000_000_000).unwrap_or(u64::MAX);
    Duration::new(secs, (nanos % 1_000_000_000) as u32)
}

/// Longest error line the robot may send instead of a reply, with CR LF: `Command not found`
/// is 19 bytes; `z,` messages seen (KiKS, uKOS) are up to 30 (`z,Turret order not supported`).
pub const MAX_ERROR_REPLY_BYTES: usize = 32;

/// Longest version text assumed for `b,<bios>,<protocol>` (seen: `5.02`; not established for
/// every Khepera II).
pub const MAX_VERSION_BYTES: usize = 16;

/// Characters of the widest `i32`, `-2147483648`.
const I32_DIGITS: usize = 11;

impl CommandLetter {
    /// The longest reply to this command, bytes with CR LF, assuming the widest values the
    /// codec accepts (`i32` for speeds, positions and status; 4 digits for readings). `T`
    /// replies are open-ended: the framer's [`MAX_LINE_BYTES`].
    pub fn max_reply_bytes(self) -> usize {
        let line = |values: usize, digits: usize| 1 + values * (1 + digits) + 2;
        match self {
            Self::A | Self::C | Self::D | Self::F | Self::G | Self::J | Self::L | Self::P | Self::W => line(0, 0),
            Self::B => 2 + MAX_VERSION_BYTES + 1 + MAX_VERSION_BYTES + 2,
            Self::E | Self::H => line(2, I32_DIGITS),
            Self::I => line(1, 4),
            Self::K => line(6, I32_DIGITS),
            Self::N | Self::O => line(8, 4),
            Self::R => line(1, 3),
            Self::T => MAX_LINE_BYTES + 2,
        }
    }
}

/// A timeout for the reply to `command`: the wire time of the command and of its longest
/// reply (or of an error line, if longer), at 8N2 (also an upper bound at 8N1), plus `margin`
/// for the robot's latency, which is unknown; clients use 0.1–1 s in total.
pub fn reply_timeout(command: &Command, baud: u32, margin: Duration) -> Duration {
    let command_bytes = command.to_string().len() + 1;
    let reply_bytes = command.letter().max_reply_bytes().max(MAX_ERROR_REPLY_BYTES);
    wire_time(command_bytes + reply_bytes, baud, StopBits::Two).saturating_add(margin)
}
