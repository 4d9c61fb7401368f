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
    /// Whether the message shows the source line with a caret; not for a problem with the
    /// whole file (a file that is not a world at all, whose lines may be binary junk).
    pub show_source: bool,
}

impl Diagnostic {
    /// A diagnostic over `offset..offset + len`.
    pub fn new(offset: usize, len: usize, message: impl Into<String>) -> Self {
        Self { offset, len, message: message.into(), help: None, show_source: true }
    }

    /// A problem with the whole file, shown as `FILE: error: MESSAGE` without a source line.
    pub fn whole_file(message: impl Into<String>) -> Self {
        Self { show_source: false, ..Self::new(0, 0, message) }
    }

    /// The same diagnostic with a help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
}

/// The problems found in one file, with the text needed to show them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostics {
    /// The file name as the user gave it.
    pub file: String,
    /// The file's text (invalid UTF-8 replaced by U+FFFD).
    pub source: String,
    /// The problems kept, in source order: the parsers keep the first [`MAX_SHOWN_ERRORS`].
    pub items: Vec<Diagnostic>,
    /// Problems found after those and only counted, so that a file of junk costs memory for
    /// its text, not for millions of messages.
    pub not_kept: usize,
}

impl Diagnostics {
    /// The problems in `items`, none left out.
    pub fn new(file: impl Into<String>, source: impl Into<String>, items: Vec<Diagnostic>) -> Self {
        Self { file: file.into(), source: source.into(), items, not_kept: 0 }
    }

    /// 1-based (line, column) of a byte offset; columns count characters.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        line_col(&self.source, offset)
    }

    /// How many problems were found, the ones not kept too.
    pub fn count(&self) -> usize {
        self.items.len() + self.not_kept
    }
}

/// The problems of a file as a parser finds them, in any order: the first
/// [`MAX_SHOWN_ERRORS`] in file order are kept, the others only counted.
#[derive(Debug, Default)]
pub(crate) struct Collected {
    kept: Vec<Diagnostic>,
    found: usize,
}

impl Collected {
    /// Record a problem; once [`MAX_SHOWN_ERRORS`] are kept, it replaces the kept one placed
    /// last in the file if it comes before it, else it is only counted.
    pub(crate) fn push(&mut self, d: Diagnostic) {
        self.found += 1;
        if self.kept.len() < MAX_SHOWN_ERRORS {
            self.kept.push(d);
        } else if let Some(last) = self.kept.iter_mut().max_by_key(|k| k.offset)
            && d.offset < last.offset
        {
            *last = d;
        }
    }

    /// How many problems were recorded, kept or not.
    pub(crate) fn len(&self) -> usize {
        self.found
    }

    /// Whether no problem was recorded.
    pub(crate) fn is_empty(&self) -> bool {
        self.found == 0
    }

    /// The kept problems in file order, with the count of the others.
    pub(crate) fn into_diagnostics(mut self, file: &str, source: &str) -> Diagnostics {
        self.kept.sort_by_key(|d| d.offset);
        let not_kept = self.found - self.kept.len();
        Diagnostics { not_kept, ..Diagnostics::new(file, source, self.kept) }
    }
}

impl Extend<Diagnostic> for Collected {
    fn extend<I: IntoIterator<Item = Diagnostic>>(&mut self, items: I) {
        items.into_iter().for_each(|d| self.push(d));
    }
}

/// Most problems shown for one file: the first ones in file order, then a count of the rest
/// (a file that is not a world at all would otherwise print one error per line).
pub const MAX_SHOWN_ERRORS: usize = 20;

/// 1-based (line, column) of byte `offset` in `source`; columns count characters.
/// Offsets past the end or inside a character are clamped to a valid position.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    LineIndex::new(source).line_col(offset)
}

/// The byte offset of every line's start, built once per text so that locating many
/// offsets takes a binary search each rather than a scan from the start of the file.
pub(crate) struct LineIndex<'a> {
    source: &'a str,
    /// `starts[k]` is the offset of line k + 1's first byte.
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    /// Index the lines of `source`.
    pub(crate) fn new(source: &'a str) -> Self {
        let starts = std::iter::once(0).chain(source.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Self { source, starts }
    }

    /// 0-based line number and start offset of the line holding byte `offset`.
    fn line_of(&self, offset: usize) -> (usize, usize) {
        let k = self.starts.partition_point(|&s| s <= offset).saturating_sub(1);
        (k, self.starts[k])
    }

    /// 1-based (line, column), as [`line_col`].
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(self.source, offset);
        let (k, start) = self.line_of(offset);
        (k + 1, self.source[start..offset].chars().count() + 1)
    }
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
        let index = LineIndex::new(&self.source);
        for (n, d) in self.items.iter().take(MAX_SHOWN_ERRORS).enumerate() {
            if n > 0 {
                writeln!(f)?;
            }
            if !d.show_source {
                writeln!(f, "{}: error: {}", self.file, d.message)?;
                if let Some(help) = &d.help {
                    writeln!(f, "  = help: {help}")?;
                }
                continue;
            }
            let start = floor_char_boundary(&self.source, d.offset);
            let (line, col) = index.line_col(start);
            writeln!(f, "{}:{}:{}: error: {}", self.file, line, col, d.message)?;
            let (_, line_start) = index.line_of(start);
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
        if let Some(more) = self.count().checked_sub(MAX_SHOWN_ERRORS).filter(|&n| n > 0) {
            writeln!(f, "\n… and {more} more error{}", if more == 1 { "" } else { "s" })?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// `text` for a message: at most 40 characters, cut with `…` (a "word" of junk may be a
/// whole megabyte long).
pub(crate) fn clip_text(text: &str) -> String {
    const MAX: usize = 40;
    match text.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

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
        let d = Diagnostics::new("k.world", source, vec![Diagnostic::new(6000, 3, "bad word")]);
        let text = d.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[2].starts_with("1 | …") && lines[2].ends_with('…') && lines[2].contains("bad"), "{text}");
        assert!(lines[2].chars().count() < 110);
        let caret = lines[3].chars().position(|c| c == '^');
        assert_eq!(caret, lines[2].find("bad").map(|b| lines[2][..b].chars().count()));
    }

    #[test]
    fn at_most_twenty_errors_are_shown() {
        let source = "x\n".repeat(30);
        let items = (0..30).map(|i| Diagnostic::new(2 * i, 1, "bad")).collect();
        let text = Diagnostics::new("j", source, items).to_string();
        assert_eq!(text.matches(": error: bad").count(), 20);
        assert!(text.contains("j:20:1: error") && !text.contains("j:21:1"), "{text}");
        assert!(text.trim_end().ends_with("… and 10 more errors"), "{text}");
    }

    #[test]
    fn renders_location_line_and_caret() {
        let d = Diagnostics::new(
            "w.world",
            "arena 10 10\n\tbox 1 x 3 4\r\n",
            vec![Diagnostic::new(19, 1, "bad number `x`").with_help("write a number")],
        );
        let text = d.to_string();
        assert_eq!(
            text,
            "w.world:2:8: error: bad number `x`\n  |\n2 | \tbox 1 x 3 4\n  | \t      ^\n  = help: write a number\n"
        );
    }
}
