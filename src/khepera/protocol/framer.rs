//! Splitting a byte stream into lines, with bounded memory.
//!
//! Serial reads return fragments, so bytes are accumulated until a terminator. The robot's
//! replies end in CR LF (KSim's piped mode: LF only); hosts end commands with LF, but CR alone
//! also works on the robot (the K-Team FAQ has users type `B` + carriage return, RoadNarrows
//! sends `\r`). Hence two modes: [`Terminators::Lf`] for the host reading replies, and
//! [`Terminators::CrOrLf`] for the fake robot reading commands. No robot is known to end a
//! reply with a bare CR, and treating CR as a terminator on the host side would leave the LF
//! of every CR LF pending, which looks like a backlog to a driver that checks for one.

/// Default longest line, bytes, without the terminator. The longest common reply (`n`/`o`)
/// is 41 bytes, `k` with full-width values 73; turret replies are the only open-ended ones.
pub const MAX_LINE_BYTES: usize = 256;

/// Which bytes end a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Terminators {
    /// LF ends a line; a CR just before it is dropped (CR LF and LF both work). A CR anywhere
    /// else is part of the line.
    Lf,
    /// CR and LF both end a line, so CR LF is a line and an (ignored) empty line.
    CrOrLf,
}

/// A line longer than the limit: it is dropped, up to and including its terminator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("line longer than {max} bytes dropped ({dropped} bytes so far; the rest up to the next terminator follows)")]
pub struct FrameError {
    /// The limit.
    pub max: usize,
    /// Bytes dropped when the limit was passed; the rest of the line is dropped silently.
    pub dropped: usize,
}

/// Accumulates bytes and yields complete lines without their terminators. Empty lines are
/// skipped (so `\r\n` in [`Terminators::CrOrLf`] mode, or a stray terminator, yields nothing).
/// The buffer never holds more than the limit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineFramer {
    buffer: Vec<u8>,
    max_line_bytes: usize,
    terminators: Terminators,
    /// `Lf` mode: a CR was received and is held back in case an LF follows.
    pending_cr: bool,
    /// The current line overflowed: drop bytes until the next terminator.
    dropping: bool,
}

impl LineFramer {
    /// A framer with the given terminators and line limit (bytes, without the terminator).
    pub fn new(terminators: Terminators, max_line_bytes: usize) -> Self {
        Self { buffer: Vec::new(), max_line_bytes, terminators, pending_cr: false, dropping: false }
    }

    /// The host side: reads replies ending in LF or CR LF, lines up to [`MAX_LINE_BYTES`].
    pub fn for_replies() -> Self {
        Self::new(Terminators::Lf, MAX_LINE_BYTES)
    }

    /// The robot side (fake robot): reads commands ending in CR or LF, lines up to
    /// [`MAX_LINE_BYTES`].
    pub fn for_commands() -> Self {
        Self::new(Terminators::CrOrLf, MAX_LINE_BYTES)
    }

    /// The line limit, bytes.
    pub fn max_line_bytes(&self) -> usize {
        self.max_line_bytes
    }

    /// The partial line held so far (without a held-back CR).
    pub fn buffered(&self) -> &[u8] {
        &self.buffer
    }

    /// Whether no partial line is held: every byte pushed so far has been yielded or dropped.
    pub fn is_idle(&self) -> bool {
        self.buffer.is_empty() && !self.pending_cr && !self.dropping
    }

    /// Forget the partial line (when draining the link).
    pub fn clear(&mut self) {
        self.buffer.clear();
        self.pending_cr = false;
        self.dropping = false;
    }

    /// Feed bytes; every complete line, or overflow, in order.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<Result<Vec<u8>, FrameError>> {
        bytes.iter().filter_map(|&b| self.push_byte(b)).collect()
    }

    /// Feed one byte; a line when it completes one, an error when it overflows the limit.
    pub fn push_byte(&mut self, byte: u8) -> Option<Result<Vec<u8>, FrameError>> {
        let ends_line = match self.terminators {
            Terminators::Lf => byte == b'\n',
            Terminators::CrOrLf => byte == b'\n' || byte == b'\r',
        };
        if ends_line {
            // A held-back CR just before the LF is part of the terminator.
            self.pending_cr = false;
            let was_dropping = std::mem::take(&mut self.dropping);
            let line = std::mem::take(&mut self.buffer);
            return (!was_dropping && !line.is_empty()).then_some(Ok(line));
        }
        if self.dropping {
            return None;
        }
        if self.terminators == Terminators::Lf && byte == b'\r' {
            // Hold the CR back; if another byte than LF follows, it was part of the line.
            if !std::mem::replace(&mut self.pending_cr, true) {
                return None;
            }
            return self.append(b'\r');
        }
        if std::mem::take(&mut self.pending_cr)
            && let Some(error) = self.append(b'\r')
        {
            return Some(error);
        }
        self.append(byte)
    }

    /// Append a byte to the line, or start dropping it if that would pass the limit.
    fn append(&mut self, byte: u8) -> Option<Result<Vec<u8>, FrameError>> {
        if self.buffer.len() < self.max_line_bytes {
            self.buffer.push(byte);
            return None;
        }
        let dropped = self.buffer.len() + 1 + usize::from(self.pending_cr);
        self.buffer = Vec::new();
        self.pending_cr = false;
        self.dropping = true;
        Some(Err(FrameError { max: self.max_line_bytes, dropped }))
    }
}
