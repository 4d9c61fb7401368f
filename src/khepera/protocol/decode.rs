//! Decoding a reply line against the command it should answer.
//!
//! Classification, in order: a line whose key (text before the first comma) is the pending
//! command's reply letter is decoded and validated as data; otherwise a line containing
//! `Command not found` (any case) is [`Reply::CommandNotFound`]; a `z` or `z,...` line is
//! [`Reply::Error`]; a key that is some other command's reply letter is a
//! [`ProtocolError::Mismatch`]; anything else (the reset banner, noise) is
//! [`ProtocolError::Unsolicited`].

use super::command::{Command, MAX_TURRET_ID};
use super::error::ProtocolError;
use super::letter::CommandLetter;
use super::reply::{COMMAND_NOT_FOUND, MAX_READING, MotionStatus, Reply, WheelStatus};
use super::text::{IntError, fields, is_graphic, is_printable, lossy, parse_int, split_key, trim};

/// Decode one reply line (with or without its CR LF; surrounding blanks are ignored) as the
/// answer to `expected`, checking the key letter, the number of values and their ranges.
///
/// `Command not found` and `z,...` lines are `Ok`: they are the robot's answer, an error
/// reply to the pending command ([`Reply::is_error`]). Lines that are not an answer to it
/// are `Err`, see [`ProtocolError::is_out_of_step`].
pub fn decode_reply(expected: &Command, line: &[u8]) -> Result<Reply, ProtocolError> {
    let line = trim(line);
    if line.is_empty() {
        return Err(ProtocolError::Empty);
    }
    let key_char = expected.letter().reply_char();
    let (key, rest) = split_key(line);
    if key.len() == 1 && key[0] == key_char as u8 {
        return decode_data(expected, key_char, rest, line);
    }
    if contains_ignore_case(line, COMMAND_NOT_FOUND.as_bytes()) {
        return Ok(Reply::CommandNotFound);
    }
    if key == b"z" {
        return Ok(Reply::Error(rest.map(lossy).unwrap_or_default()));
    }
    if let [byte] = key
        && CommandLetter::from_reply_byte(*byte).is_some()
    {
        return Err(ProtocolError::Mismatch { expected: key_char.to_string(), found: lossy(key), line: lossy(line) });
    }
    Err(ProtocolError::Unsolicited { line: lossy(line) })
}

fn contains_ignore_case(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w.eq_ignore_ascii_case(needle))
}

/// The values after the right key letter.
fn decode_data(expected: &Command, key: char, rest: Option<&[u8]>, line: &[u8]) -> Result<Reply, ProtocolError> {
    let letter = expected.letter();
    if letter.is_setter() {
        return match rest {
            None => Ok(Reply::Ack(letter)),
            Some(_) => Err(ProtocolError::ValueCount { key, expected: 0, found: fields(rest).len() }),
        };
    }
    let (i32_min, i32_max) = (i64::from(i32::MIN), i64::from(i32::MAX));
    // Every `as` below converts a value already checked to be in the target type's range.
    Ok(match expected {
        Command::ReadVersion => {
            let [bios, protocol] = texts(key, rest)?;
            Reply::Version { bios, protocol }
        }
        Command::ReadSpeed => {
            let [left, right] = ints(key, rest, i32_min, i32_max)?;
            Reply::Speed { left: left as i32, right: right as i32 }
        }
        Command::ReadPosition => {
            let [left, right] = ints(key, rest, i32_min, i32_max)?;
            Reply::Position { left: left as i32, right: right as i32 }
        }
        Command::ReadAnalog { .. } => {
            let [value] = ints(key, rest, 0, MAX_READING.into())?;
            Reply::Analog(value as u16)
        }
        Command::ReadStatus => {
            let v: [i64; 6] = ints(key, rest, i32_min, i32_max)?;
            let wheel =
                |i: usize| WheelStatus { target_flag: v[i] as i32, mode_flag: v[i + 1] as i32, error: v[i + 2] as i32 };
            Reply::Status(MotionStatus { left: wheel(0), right: wheel(3) })
        }
        Command::ReadProximity => Reply::Proximity(ints(key, rest, 0, MAX_READING.into())?.map(|v| v as u16)),
        Command::ReadAmbient => Reply::Ambient(ints(key, rest, 0, MAX_READING.into())?.map(|v| v as u16)),
        Command::ReadByte { .. } => {
            let [value] = ints(key, rest, 0, u8::MAX.into())?;
            Reply::Byte(value as u8)
        }
        Command::Turret { id, command } => decode_turret(*id, command, rest, line)?,
        // Setters were answered above.
        _ => Reply::Ack(letter),
    })
}

/// Exactly `N` decimal integers in `min..=max`.
fn ints<const N: usize>(key: char, rest: Option<&[u8]>, min: i64, max: i64) -> Result<[i64; N], ProtocolError> {
    let fields = fields(rest);
    if fields.len() != N {
        return Err(ProtocolError::ValueCount { key, expected: N, found: fields.len() });
    }
    let mut values = [0; N];
    for (index, (slot, field)) in values.iter_mut().zip(&fields).enumerate() {
        let value = parse_int(field).map_err(|e| match e {
            IntError::NotANumber => ProtocolError::NotANumber { key, index, text: lossy(field) },
            IntError::Overflow(value) => ProtocolError::OutOfRange { key, index, value, min, max },
        })?;
        if !(min..=max).contains(&value) {
            return Err(ProtocolError::OutOfRange { key, index, value, min, max });
        }
        *slot = value;
    }
    Ok(values)
}

/// Exactly `N` non-empty texts of printable ASCII without blanks.
fn texts<const N: usize>(key: char, rest: Option<&[u8]>) -> Result<[String; N], ProtocolError> {
    let fields = fields(rest);
    if fields.len() != N {
        return Err(ProtocolError::ValueCount { key, expected: N, found: fields.len() });
    }
    for field in &fields {
        check_text(key, field, is_graphic(field))?;
    }
    Ok(std::array::from_fn(|i| lossy(fields[i])))
}

fn check_text(key: char, text: &[u8], printable: bool) -> Result<(), ProtocolError> {
    let reason = if text.is_empty() {
        "empty"
    } else if !printable {
        "not printable ASCII"
    } else {
        return Ok(());
    };
    Err(ProtocolError::BadText { key, text: lossy(text), reason })
}

/// `t,<id>,<reply>`: the id must be the command's, and the reply must start with the turret
/// command's letter in lower case (`T,1,H,1` → `t,1,h,...`); anything else answers another
/// turret command.
fn decode_turret(id: u8, command: &str, rest: Option<&[u8]>, line: &[u8]) -> Result<Reply, ProtocolError> {
    let key = 't';
    let sub = command.bytes().next().map(|b| b.to_ascii_lowercase());
    let expected = match sub {
        Some(sub) => format!("t,{id},{}", char::from(sub)),
        None => format!("t,{id}"),
    };
    let rest = rest.ok_or(ProtocolError::ValueCount { key, expected: 2, found: 0 })?;
    let (id_text, reply) = split_key(rest);
    let reply = reply.ok_or(ProtocolError::ValueCount { key, expected: 2, found: 1 })?;
    let [found_id] = ints(key, Some(id_text), 0, MAX_TURRET_ID.into())?;
    let mismatch = |found: String| ProtocolError::Mismatch { expected: expected.clone(), found, line: lossy(line) };
    if found_id != i64::from(id) {
        return Err(mismatch(format!("t,{found_id}")));
    }
    check_text(key, reply, is_printable(reply))?;
    if let (Some(sub), Some(&first)) = (sub, reply.first())
        && first != sub
    {
        return Err(mismatch(format!("t,{id},{}", char::from(first))));
    }
    Ok(Reply::Turret { id, reply: lossy(reply) })
}
