//! The Khepera serial-protocol codec: exact encodings, round trips, validation, the line
//! framer, wire time, and replay of the example sessions in `protocol/sessions/`.

use std::time::Duration;

use proptest::prelude::*;
use yaks::khepera::protocol::{
    COMMAND_NOT_FOUND, Command, CommandError, CommandLetter, LedAction, LineFramer, MAX_LINE_BYTES, MotionStatus,
    ProtocolError, Reply, StopBits, Terminators, WheelStatus, decode_reply, reply_timeout, wire_time,
};

// ---------------------------------------------------------------------------------------
// Helpers

fn encoded(command: &Command) -> String {
    String::from_utf8(command.encode().expect("valid command")).expect("ASCII")
}

fn parse(line: &str) -> Result<Command, CommandError> {
    Command::parse(line.as_bytes())
}

fn decode(command: &Command, line: &str) -> Result<Reply, ProtocolError> {
    decode_reply(command, line.as_bytes())
}

/// One command of each letter, in alphabetical order.
fn one_of_each() -> Vec<Command> {
    vec![
        Command::SetSpeedPid { kp: 3800, ki: 800, kd: 100 },
        Command::ReadVersion,
        Command::SetPositionTarget { left: 1200, right: -1200 },
        Command::SetSpeed { left: 5, right: -5 },
        Command::ReadSpeed,
        Command::SetPositionPid { kp: 3000, ki: 20, kd: 4000 },
        Command::SetPositionCounters { left: 0, right: 0 },
        Command::ReadPosition,
        Command::ReadAnalog { channel: 2 },
        Command::SetProfile { max_speed_left: 20, acceleration_left: 64, max_speed_right: 20, acceleration_right: 64 },
        Command::ReadStatus,
        Command::SetLed { led: 1, action: LedAction::Toggle },
        Command::ReadProximity,
        Command::ReadAmbient,
        Command::SetPwm { left: 255, right: -255 },
        Command::ReadByte { address: 32 },
        Command::Turret { id: 1, command: "H,1".into() },
        Command::WriteByte { data: 255, address: 32 },
    ]
}

// ---------------------------------------------------------------------------------------
// Commands

#[test]
fn every_command_encodes_exactly_and_parses_back() {
    let expected = [
        "A,3800,800,100\n",
        "B\n",
        "C,1200,-1200\n",
        "D,5,-5\n",
        "E\n",
        "F,3000,20,4000\n",
        "G,0,0\n",
        "H\n",
        "I,2\n",
        "J,20,64,20,64\n",
        "K\n",
        "L,1,2\n",
        "N\n",
        "O\n",
        "P,255,-255\n",
        "R,32\n",
        "T,1,H,1\n",
        "W,255,32\n",
    ];
    let commands = one_of_each();
    assert_eq!(commands.len(), CommandLetter::ALL.len());
    for ((command, bytes), letter) in commands.iter().zip(expected).zip(CommandLetter::ALL) {
        assert_eq!(command.letter(), letter);
        assert_eq!(encoded(command), bytes, "{command:?}");
        assert_eq!(parse(bytes).as_ref(), Ok(command), "{bytes:?}");
        assert_eq!(command.is_setter(), letter.is_setter());
    }
}

#[test]
fn led_actions_and_other_simple_encodings() {
    assert_eq!(encoded(&Command::SetLed { led: 0, action: LedAction::Off }), "L,0,0\n");
    assert_eq!(encoded(&Command::SetLed { led: 1, action: LedAction::On }), "L,1,1\n");
    assert_eq!(encoded(&Command::ReadProximity), "N\n");
    assert_eq!(encoded(&Command::Turret { id: 4, command: "F".into() }), "T,4,F\n");
    assert_eq!(encoded(&Command::Turret { id: 1, command: "E,165".into() }), "T,1,E,165\n");
}

#[test]
fn speeds_are_not_clamped_by_the_codec() {
    let fast = Command::SetSpeed { left: 1000, right: -1000 };
    assert_eq!(encoded(&fast), "D,1000,-1000\n");
    assert_eq!(parse("D,1000,-1000"), Ok(fast));
    let extreme = Command::SetSpeed { left: i32::MIN, right: i32::MAX };
    assert_eq!(parse(&encoded(&extreme)), Ok(extreme));
}

#[test]
fn command_parse_trims_terminators_and_blanks() {
    let d = Command::SetSpeed { left: 5, right: -5 };
    for line in ["D,5,-5", "D,5,-5\n", "D,5,-5\r", "D,5,-5\r\n", " D,5,-5 \t\r\n", "D,+5,-5", "D,005,-05"] {
        assert_eq!(parse(line).as_ref(), Ok(&d), "{line:?}");
    }
    assert_eq!(parse("N\r\n"), Ok(Command::ReadProximity));
}

#[test]
fn command_parse_tells_unknown_from_bad_arguments() {
    for line in ["X", "M", "Q", "S,1", "Z", "n", "d,1,1", "list", "LIST", "DD,1,1", "*1", "#E", " ", "\t\n", "\u{e9}"] {
        let error = parse(line).expect_err(line);
        assert!(matches!(error, CommandError::UnknownCommand { .. }), "{line:?}: {error:?}");
        assert_eq!(error.robot_reply(), Some(Reply::CommandNotFound), "{line:?}");
    }
    let protocol_error = Some(Reply::Error("Protocol error".into()));
    for line in [
        "D",
        "D,1",
        "D,1,2,3",
        "D,",
        "D,,1",
        "D,a,b",
        "D,1.5,2",
        "D, 1,2",
        "D,0x10,1",
        "N,1",
        "B,",
        "A,1,2",
        "J,1,2",
        "L,2,1",
        "L,0,3",
        "L,0,-1",
        "I,6",
        "I,-1",
        "P,256,0",
        "P,0,-256",
        "R,64",
        "W,256,32",
        "W,1,64",
        "T",
        "T,1",
        "T,32,B",
        "T,1,",
        "T,1,h",
        "T,1,H 1",
        "T,x,H",
        "D,99999999999,0",
        "D,99999999999999999999999,0",
    ] {
        let error = parse(line).expect_err(line);
        assert!(!matches!(error, CommandError::UnknownCommand { .. } | CommandError::Empty), "{line:?}: {error:?}");
        assert_eq!(error.robot_reply(), protocol_error, "{line:?}: {error:?}");
    }
    for line in ["", "\n", "\r\n", "\r\r\n"] {
        assert_eq!(parse(line), Err(CommandError::Empty), "{line:?}");
        assert_eq!(CommandError::Empty.robot_reply(), None);
    }
}

#[test]
fn command_parse_reports_what_is_wrong() {
    assert_eq!(parse("D,1"), Err(CommandError::ArgumentCount { letter: CommandLetter::D, expected: 2, found: 1 }));
    assert_eq!(
        parse("L,2,1"),
        Err(CommandError::OutOfRange { letter: CommandLetter::L, field: "led", value: 2, min: 0, max: 1 })
    );
    assert_eq!(
        parse("D,a,1"),
        Err(CommandError::NotANumber { letter: CommandLetter::D, field: "left", text: "a".into() })
    );
    assert_eq!(parse("X,1"), Err(CommandError::UnknownCommand { line: "X,1".into() }));
    let message = parse("J,1").expect_err("J takes 4").to_string();
    assert!(message.contains("J takes 4 argument"), "{message}");
}

#[test]
fn command_validation_rejects_out_of_range_values() {
    let invalid = [
        Command::SetLed { led: 2, action: LedAction::On },
        Command::ReadAnalog { channel: 6 },
        Command::SetPwm { left: 256, right: 0 },
        Command::SetPwm { left: 0, right: -256 },
        Command::ReadByte { address: 64 },
        Command::WriteByte { data: 0, address: 64 },
        Command::Turret { id: 32, command: "B".into() },
        Command::Turret { id: 1, command: String::new() },
        Command::Turret { id: 1, command: "h".into() },
        Command::Turret { id: 1, command: "H 1".into() },
        Command::Turret { id: 1, command: "H,1\n".into() },
        Command::Turret { id: 1, command: "H,\u{e9}".into() },
        Command::Turret { id: 1, command: format!("S,{}", "1".repeat(MAX_LINE_BYTES)) },
    ];
    for command in invalid {
        assert!(command.validate().is_err(), "{command:?}");
        assert!(command.encode().is_err(), "{command:?}");
    }
    let longest_turret = Command::Turret { id: 31, command: format!("S{}", "1".repeat(MAX_LINE_BYTES - 6)) };
    assert_eq!(longest_turret.encode().map(|b| b.len()), Ok(MAX_LINE_BYTES + 1));
}

// ---------------------------------------------------------------------------------------
// Replies

/// Every reply kind with a command it answers and its line.
fn reply_examples() -> Vec<(Command, Reply, &'static str)> {
    let status = MotionStatus {
        left: WheelStatus { target_flag: 1, mode_flag: 1, error: 0 },
        right: WheelStatus { target_flag: 0, mode_flag: 1, error: -150 },
    };
    let mut examples = vec![
        (Command::ReadVersion, Reply::Version { bios: "5.02".into(), protocol: "5.01".into() }, "b,5.02,5.01"),
        (Command::ReadSpeed, Reply::Speed { left: 5, right: -5 }, "e,5,-5"),
        (Command::ReadPosition, Reply::Position { left: 1200, right: 1187 }, "h,1200,1187"),
        (Command::ReadPosition, Reply::Position { left: i32::MIN, right: i32::MAX }, "h,-2147483648,2147483647"),
        (Command::ReadAnalog { channel: 0 }, Reply::Analog(1023), "i,1023"),
        (Command::ReadStatus, Reply::Status(status), "k,1,1,0,0,1,-150"),
        (Command::ReadProximity, Reply::Proximity([12, 8, 3, 0, 0, 5, 40, 33]), "n,12,8,3,0,0,5,40,33"),
        (
            Command::ReadAmbient,
            Reply::Ambient([1023, 0, 480, 475, 490, 488, 501, 499]),
            "o,1023,0,480,475,490,488,501,499",
        ),
        (Command::ReadByte { address: 32 }, Reply::Byte(255), "r,255"),
        (Command::Turret { id: 1, command: "H,1".into() }, Reply::Turret { id: 1, reply: "h,200".into() }, "t,1,h,200"),
        (Command::Turret { id: 4, command: "F".into() }, Reply::Turret { id: 4, reply: "f".into() }, "t,4,f"),
        (Command::ReadProximity, Reply::CommandNotFound, "Command not found"),
        (Command::SetSpeed { left: 1, right: 1 }, Reply::Error("Protocol error".into()), "z,Protocol error"),
        (Command::ReadVersion, Reply::Error(String::new()), "z"),
    ];
    for command in one_of_each().into_iter().filter(Command::is_setter) {
        let letter = command.letter();
        let line: &'static str = Box::leak(letter.reply_char().to_string().into_boxed_str());
        examples.push((command, Reply::Ack(letter), line));
    }
    examples
}

#[test]
fn every_reply_kind_encodes_and_decodes_back() {
    let examples = reply_examples();
    assert_eq!(examples.iter().filter(|(_, r, _)| matches!(r, Reply::Ack(_))).count(), 9);
    for (command, reply, line) in examples {
        let bytes = reply.encode();
        assert_eq!(bytes, format!("{line}\r\n").into_bytes(), "{reply:?}");
        assert_eq!(decode_reply(&command, &bytes), Ok(reply.clone()), "{line:?} for {command}");
        // The terminator is optional for the decoder (the framer strips it).
        assert_eq!(decode(&command, line), Ok(reply.clone()), "{line:?} for {command}");
        assert_eq!(decode(&command, &format!("{line}\n")), Ok(reply), "{line:?} for {command}");
    }
}

#[test]
fn decode_rejects_wrong_value_counts() {
    let cases = [
        (Command::ReadProximity, "n,1,2,3,4,5,6,7", 8, 7),
        (Command::ReadProximity, "n,1,2,3,4,5,6,7,8,9", 8, 9),
        (Command::ReadProximity, "n", 8, 0),
        (Command::ReadAmbient, "o,1", 8, 1),
        (Command::ReadPosition, "h,1", 2, 1),
        (Command::ReadSpeed, "e,1,2,3", 2, 3),
        (Command::ReadStatus, "k,0,0,0,0,0", 6, 5),
        (Command::ReadAnalog { channel: 1 }, "i", 1, 0),
        (Command::ReadByte { address: 1 }, "r,1,2", 1, 2),
        (Command::ReadVersion, "b,0", 2, 1),
        (Command::SetSpeed { left: 0, right: 0 }, "d,0", 0, 1),
        (Command::SetSpeed { left: 0, right: 0 }, "d,", 0, 1),
        (Command::Turret { id: 1, command: "H,1".into() }, "t,1", 2, 1),
        (Command::Turret { id: 1, command: "H,1".into() }, "t", 2, 0),
    ];
    for (command, line, expected, found) in cases {
        let key = command.letter().reply_char();
        assert_eq!(decode(&command, line), Err(ProtocolError::ValueCount { key, expected, found }), "{line:?}");
    }
}

#[test]
fn decode_rejects_out_of_range_values() {
    let range = |key, index, value, min, max| Err(ProtocolError::OutOfRange { key, index, value, min, max });
    assert_eq!(decode(&Command::ReadProximity, "n,0,0,0,0,0,0,0,1024"), range('n', 7, 1024, 0, 1023));
    assert_eq!(decode(&Command::ReadProximity, "n,-1,0,0,0,0,0,0,0"), range('n', 0, -1, 0, 1023));
    assert_eq!(decode(&Command::ReadAmbient, "o,0,0,5000,0,0,0,0,0"), range('o', 2, 5000, 0, 1023));
    assert_eq!(decode(&Command::ReadAnalog { channel: 3 }, "i,1024"), range('i', 0, 1024, 0, 1023));
    assert_eq!(decode(&Command::ReadByte { address: 3 }, "r,256"), range('r', 0, 256, 0, 255));
    let (min, max) = (i64::from(i32::MIN), i64::from(i32::MAX));
    assert_eq!(decode(&Command::ReadPosition, "h,2147483648,0"), range('h', 0, 2147483648, min, max));
    assert_eq!(decode(&Command::ReadSpeed, "e,0,99999999999999999999"), range('e', 1, i64::MAX, min, max));
    assert_eq!(decode(&Command::Turret { id: 1, command: "H".into() }, "t,99,h"), range('t', 0, 99, 0, 31));
}

#[test]
fn decode_rejects_non_numeric_values_and_bad_text() {
    let not_a_number = |key, index, text: &str| Err(ProtocolError::NotANumber { key, index, text: text.into() });
    assert_eq!(decode(&Command::ReadProximity, "n,1,2,3,4,x,6,7,8"), not_a_number('n', 4, "x"));
    assert_eq!(decode(&Command::ReadProximity, "n,1,2,3,4,,6,7,8"), not_a_number('n', 4, ""));
    assert_eq!(decode(&Command::ReadProximity, "n,1,2,3,4, 5,6,7,8"), not_a_number('n', 4, " 5"));
    assert_eq!(decode(&Command::ReadSpeed, "e,1.5,2"), not_a_number('e', 0, "1.5"));
    assert_eq!(decode(&Command::ReadAnalog { channel: 0 }, "i,\u{e9}"), not_a_number('i', 0, "\u{e9}"));
    assert!(matches!(decode(&Command::ReadVersion, "b,,5.01"), Err(ProtocolError::BadText { key: 'b', .. })));
    assert!(matches!(decode(&Command::ReadVersion, "b,5 02,5.01"), Err(ProtocolError::BadText { key: 'b', .. })));
    let turret = Command::Turret { id: 1, command: "H,1".into() };
    assert!(matches!(decode(&turret, "t,1,"), Err(ProtocolError::BadText { key: 't', .. })));
    assert!(matches!(decode_reply(&turret, b"t,1,h\x01"), Err(ProtocolError::BadText { key: 't', .. })));
}

#[test]
fn decode_reports_mismatched_key_letters() {
    let mismatch = |command: &Command, line: &str, expected: &str, found: &str| {
        assert_eq!(
            decode(command, line),
            Err(ProtocolError::Mismatch { expected: expected.into(), found: found.into(), line: line.into() }),
            "{line:?} for {command}"
        );
        assert!(decode(command, line).expect_err(line).is_out_of_step());
    };
    mismatch(&Command::ReadProximity, "b,5.02,5.01", "n", "b");
    mismatch(&Command::ReadAmbient, "n,12,8,3,0,0,5,40,33", "o", "n");
    mismatch(&Command::SetPositionCounters { left: 0, right: 0 }, "d", "g", "d");
    mismatch(&Command::ReadVersion, "d", "b", "d");
    mismatch(&Command::SetSpeed { left: 0, right: 0 }, "h,1,2", "d", "h");
    let gripper = Command::Turret { id: 1, command: "H,1".into() };
    mismatch(&gripper, "t,2,h,1", "t,1,h", "t,2");
    mismatch(&gripper, "t,1,e,0", "t,1,h", "t,1,e");
    mismatch(&gripper, "n,1,2,3,4,5,6,7,8", "t", "n");
}

#[test]
fn decode_recognises_error_replies() {
    for command in one_of_each() {
        for line in ["Command not found", "command not found", "COMMAND NOT FOUND\r\n", "z,Command not found"] {
            assert_eq!(decode(&command, line), Ok(Reply::CommandNotFound), "{line:?} for {command}");
        }
        assert_eq!(decode(&command, "z,Protocol error\r\n"), Ok(Reply::Error("Protocol error".into())));
        assert_eq!(decode(&command, "z,Protocol error."), Ok(Reply::Error("Protocol error.".into())));
        assert_eq!(decode(&command, "z"), Ok(Reply::Error(String::new())));
        assert!(decode(&command, "z,x").expect("error reply").is_error());
    }
    assert_eq!(Reply::CommandNotFound.encode(), format!("{COMMAND_NOT_FOUND}\r\n").into_bytes());
}

#[test]
fn decode_classifies_banner_and_junk_as_unsolicited() {
    let lines: [&[u8]; 8] = [
        b"ROM of minirobot KHEPERA, Edoardo Franzi K-Team S.A. October 22, 1998 Rev. 5.01",
        b"Serial Communication Protocol",
        b"N",
        b"x,1,2",
        b"zz,1",
        b"\xff\xfe\x00",
        b"unrecognized command: Q",
        b"#e,0.5",
    ];
    for command in one_of_each() {
        for line in lines {
            let error = decode_reply(&command, line).expect_err("not a reply");
            assert!(matches!(error, ProtocolError::Unsolicited { .. }), "{line:?} for {command}: {error:?}");
            assert!(error.is_out_of_step());
        }
        assert_eq!(decode_reply(&command, b" \r\n"), Err(ProtocolError::Empty));
        assert!(!ProtocolError::Empty.is_out_of_step());
    }
}

// ---------------------------------------------------------------------------------------
// Framer

fn lines(results: Vec<Result<Vec<u8>, yaks::khepera::protocol::FrameError>>) -> Vec<String> {
    results.into_iter().map(|r| String::from_utf8(r.expect("a line")).expect("ASCII")).collect()
}

#[test]
fn framer_assembles_lines_from_fragments() {
    let mut framer = LineFramer::for_replies();
    assert!(framer.push(b"n,12,8,").is_empty());
    assert_eq!(framer.buffered(), b"n,12,8,");
    assert!(framer.push(b"3,0,0,5,40,33\r").is_empty());
    assert!(!framer.is_idle(), "the CR is held back");
    assert_eq!(lines(framer.push(b"\nd\r\nh,1,")), ["n,12,8,3,0,0,5,40,33", "d"]);
    assert_eq!(lines(framer.push(b"2\n")), ["h,1,2"]);
    assert!(framer.is_idle());
}

#[test]
fn framer_for_replies_ends_lines_at_lf_only() {
    let mut framer = LineFramer::for_replies();
    // KSim's piped mode ends replies with LF only; a lone CR stays in the line.
    assert_eq!(lines(framer.push(b"d\na\rb\r\r\n\r\n\n\nz,x\n")), ["d", "a\rb\r", "z,x"]);
}

#[test]
fn framer_for_commands_accepts_cr_and_lf() {
    let mut framer = LineFramer::for_commands();
    assert_eq!(lines(framer.push(b"B\rD,1,1\nN\r\n\r\nO\n")), ["B", "D,1,1", "N", "O"]);
    assert!(framer.is_idle());
}

#[test]
fn framer_drops_overlong_lines_and_recovers() {
    let mut framer = LineFramer::new(Terminators::Lf, 8);
    assert_eq!(lines(framer.push(b"12345678\n")), ["12345678"]);
    let results = framer.push(b"123456789abcdef\r\nd\r\n");
    assert_eq!(results.len(), 2, "{results:?}");
    let error = results[0].clone().expect_err("too long");
    assert_eq!((error.max, error.dropped), (8, 9));
    assert_eq!(results[1], Ok(b"d".to_vec()));
    // The CR of CR LF does not count against the limit.
    assert_eq!(lines(framer.push(b"12345678\r\n")), ["12345678"]);
    // Endless garbage without a terminator: one error, bounded memory.
    let mut framer = LineFramer::for_commands();
    let errors = framer.push(&[b'x'; 10_000]);
    assert_eq!(errors.len(), 1);
    assert!(framer.buffered().is_empty());
    assert_eq!(lines(framer.push(b"\nN\n")), ["N"]);
    framer.push(b"partial");
    framer.clear();
    assert!(framer.is_idle());
    assert_eq!(framer.max_line_bytes(), MAX_LINE_BYTES);
}

// ---------------------------------------------------------------------------------------
// Timing

#[test]
fn wire_time_matches_the_reference_table() {
    let ms = |d: Duration| d.as_secs_f64() * 1000.0;
    // `N` round trip: 2 bytes out, 43 back, at 8N2 (reference §6).
    for (baud, expected_ms) in [(9600, 51.6), (19200, 25.8), (38400, 12.9), (57600, 8.6), (115200, 4.3)] {
        let got = ms(wire_time(45, baud, StopBits::Two));
        assert!((got - expected_ms).abs() < 0.05, "{baud}: {got} ms");
    }
    assert_eq!(wire_time(1, 9600, StopBits::One), Duration::from_nanos(1_041_667));
    assert_eq!(wire_time(960, 9600, StopBits::One), Duration::from_secs(1));
    assert_eq!(wire_time(0, 9600, StopBits::Two), Duration::ZERO);
    assert_eq!(wire_time(10, 0, StopBits::Two), Duration::MAX);
    assert_eq!(StopBits::default(), StopBits::Two);
}

#[test]
fn reply_timeout_covers_the_longest_reply_plus_margin() {
    let margin = Duration::from_millis(50);
    // N: 2 bytes out, at most 43 back.
    assert_eq!(reply_timeout(&Command::ReadProximity, 9600, margin), wire_time(45, 9600, StopBits::Two) + margin);
    // A setter's longest answer is an error line (32 bytes), not its 3-byte acknowledgement.
    let d = Command::SetSpeed { left: -10, right: 10 };
    assert_eq!(reply_timeout(&d, 38400, Duration::ZERO), wire_time(9 + 32, 38400, StopBits::Two));
    assert_eq!(CommandLetter::N.max_reply_bytes(), 43);
    assert_eq!(CommandLetter::D.max_reply_bytes(), 3);
    assert_eq!(CommandLetter::T.max_reply_bytes(), MAX_LINE_BYTES + 2);
    // Every reply the codec accepts fits its bound.
    for (command, reply, _) in reply_examples().into_iter().filter(|(_, r, _)| !r.is_error()) {
        assert!(reply.encode().len() <= command.letter().max_reply_bytes(), "{reply:?}");
    }
    assert_eq!(reply_timeout(&d, 0, margin), Duration::MAX);
}

// ---------------------------------------------------------------------------------------
// Sessions

/// What a session line expects.
fn outcome_of(result: &Result<Reply, ProtocolError>) -> &'static str {
    match result {
        Ok(Reply::CommandNotFound) => "command-not-found",
        Ok(Reply::Error(_)) => "error",
        Ok(_) => "ok",
        Err(ProtocolError::Mismatch { .. }) => "mismatch",
        Err(ProtocolError::Unsolicited { .. }) => "unsolicited",
        Err(ProtocolError::Empty) => "empty",
        Err(_) => "invalid",
    }
}

/// Replay one session file; returns how many lines were checked.
fn replay(name: &str, text: &str) -> usize {
    // The pending command, or the parse error of the last `>` line.
    let mut pending: Option<Result<Command, CommandError>> = None;
    let mut checked = 0;
    for (n, raw) in text.lines().enumerate() {
        let at = format!("{name}:{}", n + 1);
        if raw.trim().is_empty() || raw.starts_with('#') {
            continue;
        }
        let (direction, rest) = raw.split_at_checked(2).unwrap_or_else(|| panic!("{at}: short line"));
        let (line, expected) = match rest.rsplit_once(" = ") {
            Some((line, expected)) => (line, expected.trim()),
            None => (rest, "ok"),
        };
        match direction {
            "> " => {
                let parsed = parse(line);
                match (&parsed, expected) {
                    (Ok(command), "ok") => {
                        assert_eq!(encoded(command), format!("{line}\n"), "{at}: re-encoding");
                    }
                    (Err(e @ CommandError::UnknownCommand { .. }), "unknown") => {
                        assert_eq!(e.robot_reply(), Some(Reply::CommandNotFound), "{at}");
                    }
                    (Err(e), "protocol-error") if !matches!(e, CommandError::UnknownCommand { .. }) => {
                        assert!(matches!(e.robot_reply(), Some(Reply::Error(_))), "{at}");
                    }
                    _ => panic!("{at}: {line:?} expected {expected}, got {parsed:?}"),
                }
                pending = Some(parsed);
            }
            "< " => {
                let bytes = format!("{line}\r\n");
                match &pending {
                    Some(Ok(command)) => {
                        let result = decode_reply(command, bytes.as_bytes());
                        assert_eq!(outcome_of(&result), expected, "{at}: {line:?} for {command}: {result:?}");
                        if let Ok(reply) = result
                            && expected == "ok"
                        {
                            assert_eq!(reply.encode(), bytes.as_bytes(), "{at}: re-encoding");
                        }
                    }
                    Some(Err(error)) => {
                        // The robot's answer to a line it could not parse.
                        let reply = error.robot_reply().unwrap_or_else(|| panic!("{at}: no answer expected"));
                        assert_eq!(reply.encode(), bytes.as_bytes(), "{at}");
                        assert_eq!(outcome_of(&Ok(reply)), expected, "{at}");
                    }
                    None => {
                        // Before any command: must be unsolicited whatever the driver sends first.
                        assert_eq!(expected, "unsolicited", "{at}: a reply before any command");
                        for command in one_of_each() {
                            let result = decode_reply(&command, bytes.as_bytes());
                            assert_eq!(outcome_of(&result), expected, "{at}: for {command}");
                        }
                    }
                }
            }
            _ => panic!("{at}: a line starts with `> `, `< `, or `#`"),
        }
        checked += 1;
    }
    checked
}

#[test]
fn sessions_replay() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("protocol/sessions");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("protocol/sessions")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    let mut seen_commands = std::collections::BTreeSet::new();
    let mut seen_outcomes = std::collections::BTreeSet::new();
    for path in &files {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let text = std::fs::read_to_string(path).expect("session file");
        assert!(replay(&name, &text) > 0, "{name} checks nothing");
        for line in text.lines() {
            if let Some(command) = line.strip_prefix("> ").and_then(|l| parse(l).ok()) {
                seen_commands.insert(command.letter());
            }
            if let Some((_, outcome)) = line.strip_prefix("< ").and_then(|l| l.rsplit_once(" = ")) {
                seen_outcomes.insert(outcome.trim().to_string());
            }
        }
    }
    assert_eq!(seen_commands.into_iter().collect::<Vec<_>>(), CommandLetter::ALL, "every command in a session");
    let outcomes = ["command-not-found", "error", "invalid", "mismatch", "ok", "unsolicited"];
    assert_eq!(seen_outcomes.iter().map(String::as_str).collect::<Vec<_>>(), outcomes);
}

// ---------------------------------------------------------------------------------------
// Properties

fn arb_command() -> impl Strategy<Value = Command> {
    let pair = || (any::<i32>(), any::<i32>());
    let triple = || (any::<i32>(), any::<i32>(), any::<i32>());
    let action = prop_oneof![Just(LedAction::Off), Just(LedAction::On), Just(LedAction::Toggle)];
    prop_oneof![
        triple().prop_map(|(kp, ki, kd)| Command::SetSpeedPid { kp, ki, kd }),
        Just(Command::ReadVersion),
        pair().prop_map(|(left, right)| Command::SetPositionTarget { left, right }),
        pair().prop_map(|(left, right)| Command::SetSpeed { left, right }),
        Just(Command::ReadSpeed),
        triple().prop_map(|(kp, ki, kd)| Command::SetPositionPid { kp, ki, kd }),
        pair().prop_map(|(left, right)| Command::SetPositionCounters { left, right }),
        Just(Command::ReadPosition),
        (0u8..=5).prop_map(|channel| Command::ReadAnalog { channel }),
        (pair(), pair()).prop_map(|((a, b), (c, d))| Command::SetProfile {
            max_speed_left: a,
            acceleration_left: b,
            max_speed_right: c,
            acceleration_right: d
        }),
        Just(Command::ReadStatus),
        (0u8..=1, action).prop_map(|(led, action)| Command::SetLed { led, action }),
        Just(Command::ReadProximity),
        Just(Command::ReadAmbient),
        (-255i16..=255, -255i16..=255).prop_map(|(left, right)| Command::SetPwm { left, right }),
        (0u8..=63).prop_map(|address| Command::ReadByte { address }),
        (0u8..=31, "[A-Z][!-~]{0,40}").prop_map(|(id, command)| Command::Turret { id, command }),
        (any::<u8>(), 0u8..=63).prop_map(|(data, address)| Command::WriteByte { data, address }),
    ]
}

/// A valid reply to `command` (its data reply, or an error line).
fn arb_reply_for(command: Command) -> BoxedStrategy<(Command, Reply)> {
    let readings = || prop::array::uniform8(0u16..=1023);
    let data: BoxedStrategy<Reply> = match &command {
        c if c.is_setter() => Just(Reply::Ack(c.letter())).boxed(),
        Command::ReadVersion => ("[!-+\\--~]{1,16}", "[!-+\\--~]{1,16}")
            .prop_map(|(bios, protocol)| Reply::Version { bios, protocol })
            .boxed(),
        Command::ReadSpeed => any::<(i32, i32)>().prop_map(|(left, right)| Reply::Speed { left, right }).boxed(),
        Command::ReadPosition => any::<(i32, i32)>().prop_map(|(left, right)| Reply::Position { left, right }).boxed(),
        Command::ReadAnalog { .. } => (0u16..=1023).prop_map(Reply::Analog).boxed(),
        Command::ReadStatus => any::<[i32; 6]>()
            .prop_map(|v| {
                Reply::Status(MotionStatus {
                    left: WheelStatus { target_flag: v[0], mode_flag: v[1], error: v[2] },
                    right: WheelStatus { target_flag: v[3], mode_flag: v[4], error: v[5] },
                })
            })
            .boxed(),
        Command::ReadProximity => readings().prop_map(Reply::Proximity).boxed(),
        Command::ReadAmbient => readings().prop_map(Reply::Ambient).boxed(),
        Command::ReadByte { .. } => any::<u8>().prop_map(Reply::Byte).boxed(),
        Command::Turret { id, command } => {
            let id = *id;
            let sub = command.chars().next().map(|c| c.to_ascii_lowercase()).unwrap_or('a');
            proptest::string::string_regex(&format!("{sub}([ -~]{{0,40}}[!-~])?"))
                .expect("valid regex")
                .prop_map(move |reply| Reply::Turret { id, reply })
                .boxed()
        }
        _ => unreachable!("setters are matched first"),
    };
    let error = "[A-Za-y.]([ -~]{0,30}[!-~])?"
        .prop_filter("not `Command not found`", |m| !m.to_ascii_lowercase().contains("command not found"))
        .prop_map(Reply::Error);
    prop_oneof![8 => data, 1 => error, 1 => Just(Reply::CommandNotFound)]
        .prop_map(move |reply| (command.clone(), reply))
        .boxed()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn prop_commands_round_trip(command in arb_command()) {
        let bytes = command.encode().expect("valid");
        prop_assert_eq!(bytes.iter().filter(|&&b| b == b'\n').count(), 1);
        prop_assert_eq!(bytes.last(), Some(&b'\n'));
        prop_assert!(!bytes.contains(&b'\r'));
        prop_assert!(bytes.len() <= MAX_LINE_BYTES + 1);
        prop_assert_eq!(Command::parse(&bytes), Ok(command.clone()));
        // The fake robot's framer sees the same line.
        let mut framer = LineFramer::for_commands();
        let framed = framer.push(&bytes);
        prop_assert_eq!(framed.len(), 1);
        prop_assert_eq!(Command::parse(framed[0].as_ref().expect("a line")), Ok(command));
    }

    #[test]
    fn prop_replies_round_trip((command, reply) in arb_command().prop_flat_map(arb_reply_for)) {
        let bytes = reply.encode();
        prop_assert!(bytes.ends_with(b"\r\n"));
        if !reply.is_error() {
            prop_assert!(bytes.len() <= command.letter().max_reply_bytes());
        }
        prop_assert_eq!(decode_reply(&command, &bytes), Ok(reply.clone()));
        let mut framer = LineFramer::for_replies();
        let framed = framer.push(&bytes);
        prop_assert_eq!(framed.len(), 1);
        prop_assert_eq!(decode_reply(&command, framed[0].as_ref().expect("a line")), Ok(reply));
    }

    #[test]
    fn prop_decoders_never_panic(command in arb_command(), line in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode_reply(&command, &line);
        let _ = Command::parse(&line);
    }

    #[test]
    fn prop_decoders_never_panic_on_near_misses(command in arb_command(), line in "[a-zA-Z,0-9 +-]{0,60}") {
        let _ = decode_reply(&command, line.as_bytes());
        if let Err(error) = Command::parse(line.as_bytes()) {
            let _ = error.robot_reply();
        }
    }

    #[test]
    fn prop_framer_never_holds_more_than_its_limit(
        max in 0usize..40,
        lf_only in any::<bool>(),
        chunks in prop::collection::vec(prop::collection::vec(prop_oneof![any::<u8>(), Just(b'\r'), Just(b'\n')], 0..80), 0..20),
    ) {
        let terminators = if lf_only { Terminators::Lf } else { Terminators::CrOrLf };
        let mut framer = LineFramer::new(terminators, max);
        for chunk in chunks {
            for result in framer.push(&chunk) {
                match result {
                    Ok(line) => {
                        prop_assert!(!line.is_empty() && line.len() <= max);
                        prop_assert!(!line.contains(&b'\n'));
                    }
                    Err(error) => prop_assert!(error.dropped > max),
                }
            }
            prop_assert!(framer.buffered().len() <= max);
        }
    }

    #[test]
    fn prop_framer_recovers_lines_however_they_are_split(
        lines in prop::collection::vec("[ -~]{1,30}", 0..10),
        cuts in prop::collection::vec(any::<prop::sample::Index>(), 0..10),
    ) {
        let stream: Vec<u8> = lines.iter().flat_map(|l| format!("{l}\r\n").into_bytes()).collect();
        let mut cuts: Vec<usize> = cuts.iter().map(|i| i.index(stream.len() + 1)).collect();
        cuts.sort_unstable();
        let mut framer = LineFramer::for_replies();
        let mut got = Vec::new();
        let mut from = 0;
        for to in cuts.into_iter().chain([stream.len()]) {
            got.extend(framer.push(&stream[from..to]).into_iter().map(|r| r.expect("short line")));
            from = to;
        }
        let expected: Vec<Vec<u8>> = lines.into_iter().map(String::into_bytes).collect();
        prop_assert_eq!(got, expected);
        prop_assert!(framer.is_idle());
    }
}
