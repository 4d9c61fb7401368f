//! The Khepera I/II serial protocol ("SerCom", BIOS 5.x), as a pure codec: typed commands
//! and replies, their encodings, validation of a reply against the pending command, a
//! bounded line framer and wire-time arithmetic. No I/O: the serial driver and the fake
//! robot do the reading and writing, and share these definitions.
//!
//! The wire format: a command is an upper-case letter and `,`-separated decimal integers,
//! ended by one LF (`D,5,-5\n`); the reply is the letter in lower case with its values,
//! ended by CR LF (`d\r\n`, `n,12,8,3,0,0,5,40,33\r\n`). Unknown commands get
//! `Command not found`, bad arguments (probably) `z,Protocol error`, and a reset prints a
//! banner. `protocol/README.md` documents every command and what is uncertain.

mod command;
mod decode;
mod error;
mod framer;
mod letter;
mod reply;
mod text;
mod timing;

pub use command::{Command, LedAction, MAX_ANALOG_CHANNEL, MAX_BUS_ADDRESS, MAX_LED, MAX_PWM, MAX_TURRET_ID};
pub use decode::decode_reply;
pub use error::{CommandError, PROTOCOL_ERROR, ProtocolError};
pub use framer::{FrameError, LineFramer, MAX_LINE_BYTES, Terminators};
pub use letter::CommandLetter;
pub use reply::{COMMAND_NOT_FOUND, MAX_READING, MotionStatus, Reply, WheelStatus};
pub use timing::{BAUD_RATES, MAX_ERROR_REPLY_BYTES, MAX_VERSION_BYTES, StopBits, reply_timeout, wire_time};
