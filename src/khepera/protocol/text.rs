//! Byte-level helpers shared by the command parser and the reply decoder: trimming, splitting
//! at commas, decimal integers.

/// Strip line terminators (any mix of CR and LF) from the end of a line.
pub(super) fn strip_terminators(line: &[u8]) -> &[u8] {
    let end = line.iter().rposition(|&b| b != b'\r' && b != b'\n').map_or(0, |i| i + 1);
    &line[..end]
}

/// Strip ASCII blanks (space, tab) and line terminators from both ends.
pub(super) fn trim(line: &[u8]) -> &[u8] {
    let is_space = |b: &u8| matches!(b, b' ' | b'\t' | b'\r' | b'\n');
    let start = line.iter().position(|b| !is_space(b)).unwrap_or(line.len());
    let end = line.iter().rposition(|b| !is_space(b)).map_or(start, |i| i + 1);
    &line[start..end]
}

/// Split a line at its first comma: the key (command or reply letter) and what follows, if a
/// comma was there at all (`d` has no values, `d,` has one empty value).
pub(super) fn split_key(line: &[u8]) -> (&[u8], Option<&[u8]>) {
    match line.iter().position(|&b| b == b',') {
        Some(i) => (&line[..i], Some(&line[i + 1..])),
        None => (line, None),
    }
}

/// The comma-separated fields after the key: none without a comma.
pub(super) fn fields(rest: Option<&[u8]>) -> Vec<&[u8]> {
    rest.map_or_else(Vec::new, |r| r.split(|&b| b == b',').collect())
}

/// Why a field is not a usable integer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum IntError {
    /// Not `[+-]?[0-9]+`.
    NotANumber,
    /// A valid integer too large for `i64`; carries the saturated value for messages.
    Overflow(i64),
}

/// A decimal integer: optional sign, then ASCII digits, nothing else (no blanks, no hex).
pub(super) fn parse_int(field: &[u8]) -> Result<i64, IntError> {
    let text = std::str::from_utf8(field).map_err(|_| IntError::NotANumber)?;
    text.parse::<i64>().map_err(|e| match e.kind() {
        std::num::IntErrorKind::PosOverflow => IntError::Overflow(i64::MAX),
        std::num::IntErrorKind::NegOverflow => IntError::Overflow(i64::MIN),
        _ => IntError::NotANumber,
    })
}

/// The line as text for error messages (invalid UTF-8 replaced by U+FFFD).
pub(super) fn lossy(line: &[u8]) -> String {
    String::from_utf8_lossy(line).into_owned()
}

/// Whether every byte is printable ASCII (space to `~`).
pub(super) fn is_printable(text: &[u8]) -> bool {
    text.iter().all(|b| (b' '..=b'~').contains(b))
}

/// Whether every byte is printable ASCII other than space.
pub(super) fn is_graphic(text: &[u8]) -> bool {
    text.iter().all(u8::is_ascii_graphic)
}
