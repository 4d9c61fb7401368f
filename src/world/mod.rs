//! The world: model, file formats and validation. Pure: the only I/O is [`load`].
//!
//! Two formats are read, detected from the content:
//! - the Yaks-style text format (documented in `worlds/README.md`), read and written;
//! - Khepera Simulator 2.0 `.world` files, imported.
//!
//! Worlds can also be made: [`maze::perfect_maze`] generates perfect mazes, and
//! [`World::mirrored`] gives a world's mirror image, both for generalisation tests.

mod diagnostic;
pub mod geometry;
pub mod ksim;
pub mod limits;
pub mod maze;
mod mirror;
mod model;
pub mod yaks_style;

pub use diagnostic::{Diagnostic, Diagnostics, MAX_SHOWN_ERRORS, line_col};
pub use mirror::MIRRORED_SUFFIX;
pub use model::*;

use std::path::Path;

/// Diameter of a Khepera II body, mm: starts must leave room for it.
pub const KHEPERA_II_DIAMETER_MM: f64 = 70.0;

/// A world file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The Yaks-style text format.
    Yaks,
    /// Khepera Simulator 2.0.
    Ksim,
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Format::Yaks => "yaks",
            Format::Ksim => "ksim2",
        })
    }
}

/// Why a world could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The file could not be read.
    #[error("cannot read world file {path}: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid world; every problem is listed.
    #[error("{0}")]
    Invalid(Diagnostics),
}

impl WorldError {
    /// The whole user-facing report, as `yaks-rs` prints it (no trailing newline): a missing file in one line, else every located problem with its
    /// source line and caret, then the count. Shared by the CLI and the Python bindings, so
    /// both say the same.
    pub fn report(&self) -> String {
        match self {
            WorldError::Io { path, source } if source.kind() == std::io::ErrorKind::NotFound => {
                format!("world file {path} does not exist")
            }
            WorldError::Io { .. } => self.to_string(),
            WorldError::Invalid(d) if d.items.iter().any(|i| !i.show_source) => d.to_string().trim_end().to_string(),
            WorldError::Invalid(d) => {
                let n = d.count();
                format!("{d}\n{}: {n} error{} found", d.file, if n == 1 { "" } else { "s" })
            }
        }
    }

    /// The file named, and the 1-based (line, column) of the first problem: `None` when the
    /// file could not be read or the problem is with the whole file.
    pub fn location(&self) -> (&str, Option<(usize, usize)>) {
        match self {
            WorldError::Io { path, .. } => (path, None),
            WorldError::Invalid(d) => {
                (&d.file, d.items.first().filter(|i| i.show_source).map(|i| d.line_col(i.offset)))
            }
        }
    }
}

/// Guess the format from the content: a KSim file starts with two comma-separated integers
/// (`HAS_OBJECTS,KIT_SELECTED`); anything else is taken as Yaks-style text.
pub fn detect_format(text: &str) -> Format {
    let first = text.trim_start().lines().next().unwrap_or("");
    let mut parts = first.trim().split(',');
    let is_int =
        |s: Option<&str>| s.is_some_and(|s| !s.trim().is_empty() && s.trim().bytes().all(|b| b.is_ascii_digit()));
    if is_int(parts.next()) && is_int(parts.next()) && parts.next().is_none() { Format::Ksim } else { Format::Yaks }
}

/// Parse a world from bytes in either format. `file` names the source in messages.
/// A leading UTF-8 byte-order mark (as some Windows editors write) is skipped, and
/// locations count from after it. Invalid UTF-8 is an error (located), and the rest of the
/// file is still checked; a file that is plainly not a world (binary data, a CSV table) gets
/// one message saying so.
pub fn parse_bytes(file: &str, bytes: &[u8]) -> Result<(World, Format), Diagnostics> {
    let bytes = bytes.strip_prefix("\u{FEFF}".as_bytes()).unwrap_or(bytes);
    let text = String::from_utf8_lossy(bytes);
    let format = detect_format(&text);
    if let Some(d) = not_a_world(bytes, &text, format) {
        return Err(Diagnostics::new(file, text, vec![d]));
    }
    let mut utf8_error = None;
    if let Err(e) = std::str::from_utf8(bytes) {
        // Map the byte offset in `bytes` to the lossy text: identical up to the first error.
        utf8_error = Some(
            Diagnostic::new(e.valid_up_to(), 1, "the file is not valid UTF-8 text")
                .with_help("save the world file as UTF-8 (plain ASCII is fine)"),
        );
    }
    let result = match format {
        Format::Yaks => yaks_style::parse(file, &text),
        Format::Ksim => ksim::parse(file, &text),
    };
    match (result, utf8_error) {
        (Ok(w), None) => Ok((w, format)),
        (Ok(_), Some(e)) => Err(Diagnostics::new(file, text, vec![e])),
        (Err(mut d), Some(e)) => {
            d.items.insert(0, e);
            d.items.sort_by_key(|d| d.offset);
            if d.items.len() > MAX_SHOWN_ERRORS {
                d.items.truncate(MAX_SHOWN_ERRORS);
                d.not_kept += 1;
            }
            Err(d)
        }
        (Err(d), None) => Err(d),
    }
}

/// How much of a file is looked at to tell binary data from text.
const SNIFF_BYTES: usize = 4096;

/// Whether the file is plainly something else than a world: binary data (a NUL byte, or
/// more than a tenth of its first 4 KiB control characters or invalid UTF-8), or a CSV table
/// (its first statement line holds commas and does not start with a keyword: a trajectory,
/// a `log.csv`). Anything else goes to the parser, which says what is wrong line by line.
fn not_a_world(bytes: &[u8], text: &str, format: Format) -> Option<Diagnostic> {
    let head: String = text.chars().take(SNIFF_BYTES).collect();
    let odd = head.chars().filter(|&c| c == '\u{FFFD}' || (c.is_control() && !"\t\n\r\x0c".contains(c))).count();
    if bytes.contains(&0) || odd * 10 > head.chars().count() {
        return Some(
            Diagnostic::whole_file("this looks like binary data, not a world file")
                .with_help("a world file is text: Yaks-style statements (see worlds/README.md) or a KSim 2.0 world"),
        );
    }
    if format == Format::Ksim {
        return None;
    }
    let first = text.lines().map(str::trim).find(|l| !l.is_empty() && !l.starts_with('#'))?;
    let keyword = first.split([' ', '\t']).next().unwrap_or("");
    if !first.contains(',') || yaks_style::KEYWORDS.contains(&keyword) {
        return None;
    }
    let what = if first.starts_with("step,") {
        "a trajectory CSV file (from `sim` or `run --trajectory`)"
    } else if first.starts_with("generation,") {
        "an evolution log (log.csv)"
    } else {
        "a CSV file"
    };
    Some(Diagnostic::whole_file(format!("this looks like {what}, not a world file")).with_help(
        "a world file holds Yaks-style statements such as `arena 800 600` (see worlds/README.md) or is a KSim 2.0 \
         world; did you swap two arguments?",
    ))
}

/// Read and parse a world file in either format.
pub fn load(path: &Path) -> Result<(World, Format), WorldError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| WorldError::Io { path: shown.clone(), source })?;
    parse_bytes(&shown, &bytes).map_err(WorldError::Invalid)
}
