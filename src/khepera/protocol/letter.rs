//! The command letters of the Khepera I/II BIOS and what each one's line looks like.

use std::fmt;

/// One of the 18 base commands of the Khepera I/II BIOS 5.x (K-Team's list, "Appendix A").
///
/// M Q S U V X Y Z are not commands: the robot answers `Command not found`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CommandLetter {
    /// Configure the speed PID.
    A,
    /// Read the software version.
    B,
    /// Set the position to reach.
    C,
    /// Set the speed.
    D,
    /// Read the speed.
    E,
    /// Configure the position PID.
    F,
    /// Set the position counters.
    G,
    /// Read the position counters.
    H,
    /// Read an A/D input.
    I,
    /// Configure the position controller's speed profile.
    J,
    /// Read the motion controller's status.
    K,
    /// Change an LED's state.
    L,
    /// Read the proximity sensors.
    N,
    /// Read the ambient-light sensors.
    O,
    /// Set the motor PWM.
    P,
    /// Read a byte on the extension bus.
    R,
    /// Talk to an extension turret.
    T,
    /// Write a byte on the extension bus.
    W,
}

impl CommandLetter {
    /// Every command letter, in alphabetical order.
    pub const ALL: [CommandLetter; 18] = [
        Self::A,
        Self::B,
        Self::C,
        Self::D,
        Self::E,
        Self::F,
        Self::G,
        Self::H,
        Self::I,
        Self::J,
        Self::K,
        Self::L,
        Self::N,
        Self::O,
        Self::P,
        Self::R,
        Self::T,
        Self::W,
    ];

    /// The upper-case letter the host sends.
    pub fn command_char(self) -> char {
        match self {
            Self::A => 'A',
            Self::B => 'B',
            Self::C => 'C',
            Self::D => 'D',
            Self::E => 'E',
            Self::F => 'F',
            Self::G => 'G',
            Self::H => 'H',
            Self::I => 'I',
            Self::J => 'J',
            Self::K => 'K',
            Self::L => 'L',
            Self::N => 'N',
            Self::O => 'O',
            Self::P => 'P',
            Self::R => 'R',
            Self::T => 'T',
            Self::W => 'W',
        }
    }

    /// The lower-case letter that starts the robot's reply.
    pub fn reply_char(self) -> char {
        self.command_char().to_ascii_lowercase()
    }

    /// The command with this upper-case letter. Lower case is not accepted: the robot expects
    /// upper case, and a lower-case letter is how a reply starts.
    pub fn from_command_byte(byte: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.command_char() as u32 == u32::from(byte))
    }

    /// The command whose reply starts with this lower-case letter.
    pub fn from_reply_byte(byte: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.reply_char() as u32 == u32::from(byte))
    }

    /// Whether the robot answers with the bare lower-case letter (`a c d f g j l p w`).
    pub fn is_setter(self) -> bool {
        matches!(self, Self::A | Self::C | Self::D | Self::F | Self::G | Self::J | Self::L | Self::P | Self::W)
    }

    /// The names of the command's arguments, in wire order; their count is the argument count.
    /// `T` has an id and a free-form turret command that may itself contain commas.
    pub fn argument_names(self) -> &'static [&'static str] {
        match self {
            Self::A | Self::F => &["kp", "ki", "kd"],
            Self::B | Self::E | Self::H | Self::K | Self::N | Self::O => &[],
            Self::C | Self::D | Self::G | Self::P => &["left", "right"],
            Self::I => &["channel"],
            Self::J => &["max_speed_left", "acceleration_left", "max_speed_right", "acceleration_right"],
            Self::L => &["led", "action"],
            Self::R => &["address"],
            Self::T => &["id", "command"],
            Self::W => &["data", "address"],
        }
    }
}

impl fmt::Display for CommandLetter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.command_char())
    }
}
