//! Located error messages for world files: `FILE:LINE:COL: error: MESSAGE`, the source
//! line, and a caret under the offending text.
//!
//! Positions are byte offsets into the source text; lines and columns are 1-based and
//! columns count characters, so a message points at the same place an editor does.

use std::fmt;

/// One problem in a source text, located by a byte range.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Byte offset of the start of the offending text.
    pub offset: usize,
    /// Length of the offending text in bytes (0 points between two characters).
    pub len: usize,
    /// What is wrong, one line, no trailing full stop.
    pub message: String,
    /// What to do about it, if there is something useful to say.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic over `offset..offset + len`.
    pub fn new(offset: usize, len: usize, message: impl Into<String>) -> Self {
        Self { offset, len, message: message.into(), help: None }
    }

    /// The same diagnostic with a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// All the problems found in one file, with the text needed to show them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostics {
    /// The file name as the user gave it.
    pub file: String,
    /// The file's text (invalid UTF-8 replaced by U+FFFD).
    pub source: String,
    /// The problems, in source order.
    pub items: Vec<Diagnostic>,
}

impl Diagnostics {
    /// 1-based (line, column) of a byte offset; columns count characters.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        line_col(&self.source, offset)
    }
}

/// 1-based (line, column) of byte `offset` in `source`; columns count characters.
/// Offsets past the end or inside a character are clamped to a valid position.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(source, offset);
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = source[line_start..offset].chars().count() + 1;
    (line, col)
}

fn floor_char_boundary(s: &str, offset: usize) -> usize {
    let mut i = offset.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, d) in self.items.iter().enumerate() {
            if n > 0 {
                writeln!(f)?;
            }
            let start = floor_char_boundary(&self.source, d.offset);
            let (line, col) = line_col(&self.source, start);
            writeln!(f, "{}:{}:{}: error: {}", self.file, line, col, d.message)?;
            let line_start = self.source[..start].rfind('\n').map_or(0, |i| i + 1);
            let line_end = self.source[start..].find('\n').map_or(self.source.len(), |i| start + i);
            let text = self.source[line_start..line_end].trim_end_matches('\r');
            let end = floor_char_boundary(&self.source, (start + d.len).min(line_end));
            let width = self.source[start..end.max(start)].chars().count().max(1);
            let (shown, caret_col) = clip(text, col - 1, width);
            let gutter = " ".repeat(line.to_string().len());
            writeln!(f, "{gutter} |")?;
            writeln!(f, "{line} | {shown}")?;
            // Keep tabs in the caret line so the caret lines up under the text.
            let pad: String = shown.chars().take(caret_col).map(|c| if c == '\t' { '\t' } else { ' ' }).collect();
            writeln!(f, "{gutter} | {pad}{}", "^".repeat(width.min(MAX_SHOWN)))?;
            if let Some(help) = &d.help {
                writeln!(f, "{gutter} = help: {help}")?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Longest part of a source line shown, in characters (KSim bitmap lines are 16,000 long).
const MAX_SHOWN: usize = 100;

/// The part of `line` to show around a caret at character `col` spanning `width` characters,
/// and the caret's column in it: long lines are cut around the caret, marked with `…`.
fn clip(line: &str, col: usize, width: usize) -> (String, usize) {
    let n = line.chars().count();
    if n <= MAX_SHOWN {
        return (line.to_string(), col);
    }
    let from = col.saturating_sub(MAX_SHOWN / 3);
    let to = (from + MAX_SHOWN).max(col + width.min(MAX_SHOWN)).min(n);
    let mut shown: String = line.chars().skip(from).take(to - from).collect();
    let mut caret = col - from;
    if from > 0 {
        shown.insert(0, '…');
        caret += 1;
    }
    if to < n {
        shown.push('…');
    }
    (shown, caret)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let src = "a\nbé c\n\tx";
        assert_eq!(line_col(src, 0), (1, 1));
        assert_eq!(line_col(src, 2), (2, 1));
        assert_eq!(line_col(src, 6), (2, 4)); // 'c' after a 2-byte 'é'
        assert_eq!(line_col(src, 9), (3, 2));
        assert_eq!(line_col(src, 99), (3, 3));
    }

    #[test]
    fn long_lines_are_cut_around_the_caret() {
        let source = format!("{}bad{}", "a,".repeat(3000), ",b".repeat(3000));
        let d = Diagnostics { file: "k.world".into(), source, items: vec![Diagnostic::new(6000, 3, "bad word")] };
        let text = d.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[2].starts_with("1 | …") && lines[2].ends_with('…') && lines[2].contains("bad"), "{text}");
        assert!(lines[2].chars().count() < 110);
        let caret = lines[3].chars().position(|c| c == '^');
        assert_eq!(caret, lines[2].find("bad").map(|b| lines[2][..b].chars().count()));
    }

    #[test]
    fn renders_location_line_and_caret() {
        let d = Diagnostics {
            file: "w.world".into(),
            source: "arena 10 10\n\tbox 1 x 3 4\r\n".into(),
            items: vec![Diagnostic::new(19, 1, "bad number `x`").with_help("write a number")],
        };
        let text = d.to_string();
        assert_eq!(
            text,
            "w.world:2:8: error: bad number `x`\n  |\n2 | \tbox 1 x 3 4\n  | \t      ^\n  = help: write a number\n"
        );
    }
}
