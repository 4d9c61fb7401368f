//! Line lexer for the Yaks-style format, written with nom: a line is a sequence of tokens
//! separated by spaces or tabs, optionally followed by a `#` comment.

use nom::{
    IResult, Parser,
    branch::alt,
    bytes::complete::{take_while, take_while1},
    character::complete::{char, none_of, one_of},
    combinator::{map, opt},
    multi::many0,
    sequence::{delimited, preceded},
};

use crate::world::Diagnostic;

/// One token of a line.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Token<'a> {
    /// The token as written (for strings: with quotes and escapes).
    pub raw: &'a str,
    /// Byte offset of the token in the whole file.
    pub offset: usize,
    /// The unescaped contents of a quoted string; `None` for a bare word.
    pub string: Option<String>,
}

impl Token<'_> {
    /// A diagnostic spanning the token.
    pub fn error(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(self.offset, self.raw.len(), message)
    }
}

fn is_blank(c: char) -> bool {
    c == ' ' || c == '\t'
}

fn blanks(i: &str) -> IResult<&str, &str> {
    take_while(is_blank).parse(i)
}

fn bare_word(i: &str) -> IResult<&str, &str> {
    take_while1(|c: char| !is_blank(c) && c != '#' && c != '"').parse(i)
}

fn escape(i: &str) -> IResult<&str, char> {
    preceded(
        char('\\'),
        map(one_of("\"\\nrt"), |c| match c {
            'n' => '\n',
            'r' => '\r',
            't' => '\t',
            other => other,
        }),
    )
    .parse(i)
}

/// A double-quoted string with `\"`, `\\`, `\n`, `\r` and `\t` escapes.
fn quoted(i: &str) -> IResult<&str, String> {
    delimited(char('"'), map(many0(alt((escape, none_of("\\\"")))), |cs| cs.into_iter().collect()), char('"')).parse(i)
}

/// Split one line (without its line terminator) into tokens. `base` is the line's byte
/// offset in the file. A string that does not close is reported and ends the line.
pub(super) fn lex_line<'a>(line: &'a str, base: usize) -> (Vec<Token<'a>>, Option<Diagnostic>) {
    let mut tokens = Vec::new();
    let mut rest = line;
    loop {
        // `blanks` cannot fail: it accepts the empty string.
        rest = blanks(rest).map_or(rest, |(r, _)| r);
        let offset = base + (line.len() - rest.len());
        if rest.is_empty() || rest.starts_with('#') {
            return (tokens, None);
        }
        if rest.starts_with('"') {
            match quoted(rest) {
                Ok((after, s)) => {
                    let raw = &rest[..rest.len() - after.len()];
                    tokens.push(Token { raw, offset, string: Some(s) });
                    rest = after;
                    // A string must be followed by a blank, a comment or the end of the line.
                    if let Ok((_, glued)) = opt(bare_word).parse(rest)
                        && let Some(glued) = glued
                    {
                        let at = base + (line.len() - rest.len());
                        let d = Diagnostic::new(at, glued.len(), format!("unexpected `{glued}` right after a string"))
                            .with_help("separate fields with a space or a tab");
                        return (tokens, Some(d));
                    }
                }
                Err(_) => {
                    let d = unterminated_or_bad_escape(rest, offset);
                    return (tokens, Some(d));
                }
            }
        } else {
            // `rest` is non-empty and starts with neither a blank, `#` nor `"`.
            let Ok((after, word)) = bare_word(rest) else {
                return (tokens, None);
            };
            tokens.push(Token { raw: word, offset, string: None });
            rest = after;
        }
    }
}

/// Explain why a string starting at `s` (at file offset `offset`) does not parse.
fn unterminated_or_bad_escape(s: &str, offset: usize) -> Diagnostic {
    let mut chars = s.char_indices().skip(1);
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => break,
            '\\' => match chars.next() {
                Some((_, '"' | '\\' | 'n' | 'r' | 't')) => {}
                Some((j, e)) => {
                    return Diagnostic::new(
                        offset + i,
                        j + e.len_utf8() - i,
                        format!("unknown escape `\\{e}` in a string"),
                    )
                    .with_help("the escapes are \\\" \\\\ \\n \\r \\t");
                }
                None => break,
            },
            _ => {}
        }
    }
    Diagnostic::new(offset, 1, "this string is not closed").with_help("end the string with `\"` on the same line")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raws(line: &str) -> Vec<String> {
        lex_line(line, 0).0.into_iter().map(|t| t.raw.to_string()).collect()
    }

    #[test]
    fn splits_on_spaces_and_tabs_and_drops_comments() {
        assert_eq!(raws("wall 1\t2  3 4 # a comment"), ["wall", "1", "2", "3", "4"]);
        assert_eq!(raws("   # only a comment"), Vec::<String>::new());
        assert_eq!(raws("box 1 2#comment"), ["box", "1", "2"]);
    }

    #[test]
    fn strings_unescape_and_may_hold_hashes() {
        let (t, e) = lex_line(r#"name "A \"big\" # maze\\" # c"#, 10);
        assert!(e.is_none());
        assert_eq!(t[1].string.as_deref(), Some(r#"A "big" # maze\"#));
        assert_eq!(t[1].offset, 15);
    }

    #[test]
    fn string_errors_are_located() {
        let (_, e) = lex_line(r#"name "open"#, 0);
        assert_eq!(e.map(|d| (d.offset, d.message)), Some((5, "this string is not closed".into())));
        let (_, e) = lex_line(r#"name "a\qb""#, 0);
        assert_eq!(e.map(|d| (d.offset, d.len)), Some((7, 2)));
        let (_, e) = lex_line(r#"name "a"b"#, 0);
        assert_eq!(e.map(|d| d.offset), Some(8));
    }
}
